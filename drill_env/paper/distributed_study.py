"""The distributed string model (``string_model="distributed"``, docs/model.md Section 13) in the paper
report: its stability map beside the lumped model's, issue 14's field-response targets on it, and the
transfer of the shipped rules and agents (issue 15).

The full map (1000-7000 m x 10-200 rpm x 10-70 kN, 1000 s runs, from rest and from a kicked steady
start) costs about half an hour on 2 cores, so the report does not run it: it reads the committed output
of ``benchmarks/stability_map_distributed.py`` (:data:`MAP_JSON`, written by :func:`full_study`) and
runs a reduced live check of both models (:func:`live_check`, a few seconds). The transfer study is read
from the committed ``benchmarks/transfer_distributed.out.txt`` (:func:`read_transfer`), never rerun here.

Units: SI (m, s, N, rad/s), speeds in rpm in labels, depth of cut in m.
"""

from __future__ import annotations

import json
import math
import re
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import dynamics as D
from ..params import FIELD_RESPONSE, RPM, ModelParams, OperatingPoint
from ..simulator import simulate
from .studies import StudyConfig, register_study

__all__ = ["BENCHMARKS", "MAP_JSON", "FIELD_JSON", "TRANSFER_OUT", "LIVE_CONFIG", "FIELD_LENGTHS_M", "FIELD_WOBS_N", "FIELD_RPMS",
           "FIELD_DURATION_S", "DOC_CASES", "LIVE_QUICK_DURATION_S", "field_targets", "depth_of_cut", "paired_maps", "live_check",
           "full_study", "field_study", "load_committed", "read_transfer", "distributed_study"]

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"
"""The repository's benchmarks/ folder (the committed outputs)."""
MAP_JSON = BENCHMARKS / "stability_map_distributed.json"
"""Committed output of ``benchmarks/stability_map_distributed.py`` (:func:`full_study`)."""
FIELD_JSON = BENCHMARKS / "field_response_distributed.json"
"""Committed output of ``benchmarks/field_response_distributed.py`` (the field targets, both models)."""
TRANSFER_OUT = BENCHMARKS / "transfer_distributed.out.txt"
"""Committed output of ``benchmarks/transfer_distributed.py``."""

LIVE_CONFIG = D.MapConfig((1000.0, 7000.0), (20 * RPM, 100 * RPM), (70e3,), 100.0, True)
"""The report's live reduced check: 2 lengths x 2 speeds at 70 kN, 100 s runs, both starts, both models
(a few CPU seconds: the quickstart's paper report must stay cheap)."""
LIVE_QUICK_DURATION_S = 40.0
"""The live check's run length in ``--quick`` reports, s (the same grid)."""

FIELD_LENGTHS_M = (1000.0, 2500.0, 4000.0, 7000.0)
"""Lengths of the field-response target grid, m (``benchmarks/field_response.py``'s)."""
FIELD_WOBS_N = (20e3, 45e3, 70e3)
"""WOBs of the field-response target grid, N."""
FIELD_RPMS = (20, 40, 60, 80, 120, 160, 200)
"""Table speeds of the field-response target grid, rpm."""
FIELD_DURATION_S = 300.0
"""Run length of the field-response grid, s (statistics over the second half)."""
DOC_CASES = ((1000.0, 70e3, 20), (4000.0, 70e3, 20), (7000.0, 70e3, 20))
"""(length m, WOB N, rpm) of the depth-of-cut check: stick-slip at high WOB, from rest."""
DOC_DURATION_S = 120.0
"""Run length of the depth-of-cut check, s."""


def field_targets(string_model: str, lengths_m: Sequence[float] = FIELD_LENGTHS_M, wobs_n: Sequence[float] = FIELD_WOBS_N,
                  rpms: Sequence[float] = FIELD_RPMS, duration_s: float = FIELD_DURATION_S) -> dict[str, Any]:
    """Issue 14's critical-speed targets under the field-response law (``params.FIELD_RESPONSE``) on one
    string model, as ``benchmarks/field_response.py`` checks them for the lumped one: per (length, WOB)
    the critical speed (rpm) from rest and from the kicked steady start and their larger (the target's);
    ``checks``: a critical speed <= the top grid speed everywhere, rising (not falling) with WOB, not
    falling with length; ``wob_falls`` / ``length_falls``: where the last two fail."""
    cfg = D.MapConfig(tuple(lengths_m), tuple(r * RPM for r in rpms), tuple(wobs_n), duration_s)
    m = D.stability_map(cfg, {**FIELD_RESPONSE, "string_model": string_model})
    points, crit = [], {}
    for mp in m["maps"]:
        L = mp["length_m"]
        for j, w in enumerate(wobs_n):
            cr, cs = D.critical_rpm(mp["stuck_rest"], rpms, j), D.critical_rpm(mp["stuck_steady"], rpms, j)
            crit[(L, w)] = None if cr is None or cs is None else max(cr, cs)
            points.append({"length_m": L, "wob_n": w, "rest_rpm": cr, "kicked_rpm": cs, "critical_rpm": crit[(L, w)],
                           "stuck_rest": [mp["stuck_rest"][k][j] for k in range(len(rpms))],
                           "stuck_steady": [mp["stuck_steady"][k][j] for k in range(len(rpms))]})
    return {"string_model": string_model, "lengths_m": list(lengths_m), "wobs_n": list(wobs_n), "rpms": list(rpms),
            "duration_s": duration_s, "points": points, **D.critical_speed_targets(crit, lengths_m, wobs_n)}


def depth_of_cut(string_model: str, cases: Sequence[tuple[float, float, float]] = DOC_CASES,
                 duration_s: float = DOC_DURATION_S) -> dict[str, Any]:
    """The depth of cut per revolution under the field law in stick-slip (runs from rest): its largest
    recorded value against the exposure's bound n delta_e (m), and the same run with the RGD law
    (``cutter_exposure_m`` = inf), whose depth of cut nothing bounds. ``bounded``: every field run within
    n delta_e."""
    rows = []
    for L, w, rpm in cases:
        op = OperatingPoint(w, rpm * RPM)
        p = ModelParams.paper(L).with_(**FIELD_RESPONSE, string_model=string_model)
        tr = simulate(p, op, duration_s)
        free = simulate(p.with_(cutter_exposure_m=math.inf), op, duration_s)
        bound = p.rock.blades * p.rock.cutter_exposure_m
        rows.append({"length_m": L, "wob_n": w, "rpm": rpm, "bound_m": bound, "max_depth_of_cut_m": float(tr.depth_of_cut_m.max()),
                     "stuck_fraction": float(tr.stuck.mean()), "max_body_force_n": float(tr.body_force_n.max()),
                     "rgd_max_depth_of_cut_m": float(free.depth_of_cut_m.max())})
    return {"string_model": string_model, "duration_s": duration_s, "rows": rows,
            "bounded": all(r["max_depth_of_cut_m"] <= r["bound_m"] * (1 + 1e-12) for r in rows)}


def paired_maps(cfg: D.MapConfig) -> dict[str, Any]:
    """The stability map (:func:`drill_env.dynamics.stability_map`) of both string models on one grid,
    with each map's wall time (s)."""
    out: dict[str, Any] = {}
    for model in ("lumped", "distributed"):
        t0 = time.perf_counter()
        out[model] = D.stability_map(cfg, {"string_model": model})
        out[model]["wall_s"] = time.perf_counter() - t0
    return out


def live_check(quick: bool = False) -> dict[str, Any]:
    """The reduced live map of both models (:data:`LIVE_CONFIG`; ``quick``: its runs
    :data:`LIVE_QUICK_DURATION_S` long), run by every report."""
    cfg = LIVE_CONFIG
    if quick:
        cfg = D.MapConfig(cfg.lengths_m, cfg.speeds_rad_s, cfg.wobs_n, LIVE_QUICK_DURATION_S, True)
    return paired_maps(cfg)


def full_study() -> dict[str, Any]:
    """What ``benchmarks/stability_map_distributed.py`` commits (:data:`MAP_JSON`): the paired full maps
    (``dynamics.map_config()``), each with its wall time (s)."""
    return {"maps": paired_maps(D.map_config())}


def field_study() -> dict[str, Any]:
    """What ``benchmarks/field_response_distributed.py`` commits (:data:`FIELD_JSON`): the field-response
    targets (:func:`field_targets`, with its wall time, s) and the depth-of-cut check (:func:`depth_of_cut`)
    on both models."""
    out: dict[str, Any] = {"field": {}, "depth_of_cut": {}}
    for model in ("lumped", "distributed"):
        t0 = time.perf_counter()
        out["field"][model] = field_targets(model)
        out["field"][model]["wall_s"] = time.perf_counter() - t0
        out["depth_of_cut"][model] = depth_of_cut(model)
    return out


def load_committed(path: Path = MAP_JSON) -> dict[str, Any] | None:
    """A committed JSON output (:data:`MAP_JSON`, :data:`FIELD_JSON`), None when the file is absent."""
    if not path.is_file():
        return None
    return json.loads(path.read_text())


_CELL = re.compile(r"^(\S+) ->\s+(\S+) \(([+-]\S+) \[(\S+), (\S+)\]( \*)?\)$")
_HEAD = re.compile(r"^(\S.*) \((\d+) runs?; simulation errors: (\d+)\)$")
_LABEL_END = 13
"""A metric line of the transfer output: two spaces, the label padded to 11, a space, the cell."""


def read_transfer(path: Path = TRANSFER_OUT) -> dict[str, Any] | None:
    """The committed transfer study, parsed from its text: ``{"header": first line, "policies": [{name,
    runs, errors, metrics: {label: {lumped, distributed, diff, low, high, excludes_zero, text}}}],
    "soft_speed": [{pair, metrics: {label: text}}], "wall_s"}`` (None when the file is absent). ``text``
    is the committed cell verbatim, so the report never retypes a number."""
    if not path.is_file():
        return None
    lines = path.read_text().splitlines()
    out: dict[str, Any] = {"header": lines[0].lstrip("# "), "policies": [], "soft_speed": [], "wall_s": None}
    block: dict[str, Any] | None = None
    in_soft = False
    for ln in lines[1:]:
        label, cell = ln[2:_LABEL_END].strip(), ln[_LABEL_END:].strip()
        if (h := _HEAD.match(ln)) is not None:
            block = {"name": h.group(1), "runs": int(h.group(2)), "errors": int(h.group(3)), "metrics": {}}
            out["policies"].append(block)
            in_soft = False
        elif ln.startswith("soft-speed gain"):
            in_soft, block = True, None
        elif ln.startswith("wall time"):
            out["wall_s"] = float(ln.split()[2])
        elif in_soft and ln and not ln.startswith(" "):
            block = {"pair": ln.strip(), "metrics": {}}
            out["soft_speed"].append(block)
        elif block is not None and in_soft and ln.startswith("  "):
            block["metrics"][label] = cell
        elif block is not None and ln.startswith("  ") and (c := _CELL.match(cell)) is not None:
            block["metrics"][label] = {
                "lumped": float(c.group(1)), "distributed": float(c.group(2)), "diff": float(c.group(3)),
                "low": float(c.group(4)), "high": float(c.group(5)), "excludes_zero": c.group(6) is not None,
                "text": cell}
    return out


def _sanitize(x: Any) -> Any:
    """JSON-ready copy: numpy scalars to Python, tuples to lists."""
    if isinstance(x, dict):
        return {str(k): _sanitize(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_sanitize(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


@register_study("distributed")
def distributed_study(cfg: StudyConfig) -> dict[str, Any]:
    """The distributed-model section's data: the committed full map and field targets (:func:`load_committed`
    of :data:`MAP_JSON` and :data:`FIELD_JSON`), the committed transfer study (:func:`read_transfer`) and a reduced live map of both models
    (:func:`live_check`, in every mode: a few seconds; shorter runs in quick mode). The full map is the
    committed output in every mode."""
    return _sanitize({"committed": load_committed(), "field": load_committed(FIELD_JSON), "transfer": read_transfer(),
                      "live": live_check(cfg.quick), "field_json": str(FIELD_JSON.relative_to(BENCHMARKS.parent)),
                      "map_json": str(MAP_JSON.relative_to(BENCHMARKS.parent)),
                      "transfer_out": str(TRANSFER_OUT.relative_to(BENCHMARKS.parent))})
