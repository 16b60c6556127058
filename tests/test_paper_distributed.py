"""The paper report's distributed-model section (issue 15): its numbers are the committed outputs'
(benchmarks/stability_map_distributed.json, field_response_distributed.json, transfer_distributed.out.txt),
and the map it shows runs the distributed string, not the lumped one."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from drill_env import distributed
from drill_env import dynamics as D
from drill_env import paper as P
from drill_env.paper import distributed_section as DSec
from drill_env.paper import distributed_study as DS
from drill_env.params import RPM, ModelParams, OperatingPoint

ROOT = Path(__file__).resolve().parents[1]
MAP_JSON = ROOT / "benchmarks" / "stability_map_distributed.json"
FIELD_JSON = ROOT / "benchmarks" / "field_response_distributed.json"
TRANSFER = ROOT / "benchmarks" / "transfer_distributed.out.txt"
LUMPED_OUT = ROOT / "benchmarks" / "stability_map.out.txt"


def _committed() -> dict[str, Any]:
    return {"committed": json.loads(MAP_JSON.read_text()), "field": json.loads(FIELD_JSON.read_text()),
            "transfer": DS.read_transfer(TRANSFER), "live": None, "map_json": "benchmarks/stability_map_distributed.json",
            "field_json": "benchmarks/field_response_distributed.json",
            "transfer_out": "benchmarks/transfer_distributed.out.txt"}


@pytest.fixture(scope="module")
def section() -> str:
    """The section rendered from the committed outputs (no live check)."""
    sec = DSec.distributed_section({"distributed": _committed()})
    assert sec is not None
    return sec.markdown


def _crit(stuck: list[list[float]], rpms: list[float], j: int) -> float | None:
    """Lowest grid speed from which no faster grid speed sticks (written out again, not imported)."""
    for k in range(len(rpms)):
        if max(stuck[m][j] for m in range(k, len(rpms))) == 0.0:
            return rpms[k]
    return None


def test_the_report_reads_the_committed_outputs(monkeypatch: pytest.MonkeyPatch) -> None:
    """The registered study carries the committed JSONs and the transfer text as they are, in quick mode
    too, and its section follows the lumped stability map's."""
    monkeypatch.setattr(DS, "live_check", lambda quick=False: {"quick": quick})
    res = DS.distributed_study(P.study_config(quick=True))
    assert res["committed"] == json.loads(MAP_JSON.read_text())
    assert res["field"] == json.loads(FIELD_JSON.read_text())
    assert res["transfer"] == DS.read_transfer(TRANSFER) and res["live"] == {"quick": True}
    assert P.EXTRA_STUDIES["distributed"] is DS.distributed_study
    builders = P.SECTION_BUILDERS
    assert builders.index(DSec.distributed_section) > builders.index(P.dynamics_sections.stability_section)


def test_paired_table_is_the_committed_map(section: str) -> None:
    """Every (length, WOB) row of the paired table holds the committed maps' critical speeds (kicked and
    rest, lumped and distributed), recomputed here from the stuck fractions."""
    maps = json.loads(MAP_JSON.read_text())["maps"]
    lm, dm = maps["lumped"], maps["distributed"]
    assert lm["duration_s"] == 1000.0 and len(lm["lengths_m"]) * len(lm["speeds_rad_s"]) * len(lm["wobs_n"]) == 280
    rpms = [om / RPM for om in lm["speeds_rad_s"]]
    fmt = lambda x: "none" if x is None else f"{x:.0f}"  # noqa: E731
    for ml, md in zip(lm["maps"], dm["maps"]):
        for j, w in enumerate(lm["wobs_n"]):
            cells = [_crit(m[k], rpms, j) for k in ("stuck_steady",) for m in (ml, md)]
            cells += [_crit(m["stuck_rest"], rpms, j) for m in (ml, md)]
            row = f"| {ml['length_m']:.0f} m | {w / 1e3:.0f} kN | " + " | ".join(fmt(c) for c in cells) + " |"
            assert row in section
    assert f"lumped: the two starts agree within 0.1 at {100 * lm['agreement']:.0f} %" in section
    assert f"distributed: the two starts agree within 0.1 at {100 * dm['agreement']:.0f} %" in section


def test_committed_lumped_map_is_the_reports_lumped_map() -> None:
    """The lumped half of the pair is the lumped report's map: its critical speeds per length are the
    committed benchmarks/stability_map.out.txt's (same code, same grid, deterministic)."""
    lm = json.loads(MAP_JSON.read_text())["maps"]["lumped"]
    text = LUMPED_OUT.read_text()
    for mp in lm["maps"]:
        crit = ", ".join("none" if c is None else f"{c / RPM:.0f}" for c in mp["critical_speed_rad_s"])
        assert f"| {mp['length_m']:.0f} m | {crit} |" in text


def test_committed_lumped_field_targets_are_field_responses() -> None:
    """The lumped half of the field targets is benchmarks/field_response.out.txt's nominal map (same law,
    grid and code): the same critical speeds from rest and kicked at every (length, WOB)."""
    text = (ROOT / "benchmarks" / "field_response.out.txt").read_text()
    nominal = text[text.index("\nnominal:"):text.index("\nwith DEVIATED_WELL:")]
    for p in json.loads(FIELD_JSON.read_text())["field"]["lumped"]["points"]:
        fmt = lambda x: "None" if x is None else f"{x:.0f}"  # noqa: E731
        assert (f"{p['length_m']:6.0f} m {p['wob_n'] / 1e3:3.0f} kN  critical rpm rest {fmt(p['rest_rpm'])}, "
                f"kicked {fmt(p['kicked_rpm'])}") in nominal


def test_committed_distributed_map_is_not_the_lumped_one() -> None:
    """The distributed half ran the distributed string: labelled so, and its stuck fractions differ from
    the lumped ones at most grid points (reading the lumped model by mistake would make them equal)."""
    maps = json.loads(MAP_JSON.read_text())["maps"]
    assert maps["lumped"]["string_model"] == "lumped" and maps["distributed"]["string_model"] == "distributed"
    for start in ("stuck_steady", "stuck_rest"):
        a = np.array([mp[start] for mp in maps["lumped"]["maps"]])
        b = np.array([mp[start] for mp in maps["distributed"]["maps"]])
        stuck = (a > 0) | (b > 0)
        assert np.mean(a[stuck] != b[stuck]) > 0.9


def test_a_short_map_point_runs_the_distributed_model() -> None:
    """A 60 s map point (1000 m, 20 rpm, 70 kN) with string_model="distributed" is the distributed
    simulator's own run (stuck fraction of the second half, each start) and not the lumped model's."""
    cfg = D.MapConfig((1000.0,), (20 * RPM,), (70e3,), 60.0)
    dist = D.stability_map(cfg, {"string_model": "distributed"})["maps"][0]
    lump = D.stability_map(cfg)["maps"][0]
    p = ModelParams.paper(1000.0).with_(string_model="distributed")
    for start, key in (("steady", "stuck_steady"), ("rest", "stuck_rest")):
        tr = distributed.simulate(p, OperatingPoint(70e3, 20 * RPM), 60.0, start=start, sample_dt_s=0.0025,
                                  perturb={"twist_rad": D.KICK_RAD} if start == "steady" else None)
        direct = float(tr.stuck[len(tr.stuck) // 2:].mean())
        assert dist[key][0][0] == pytest.approx(direct, abs=2e-3)
    assert lump["stuck_steady"][0][0] > 2 * dist["stuck_steady"][0][0] > 0.05  # 0.17 against 0.065
    with pytest.raises(ValueError, match="all lumped or all distributed"):
        D._late_stats_distributed([p, ModelParams.paper(1000.0)], [OperatingPoint(70e3, 2.0)] * 2, 1.0, "rest")


def test_the_live_check_runs_both_models(monkeypatch: pytest.MonkeyPatch) -> None:
    """The report's live check maps each model on its own (a one-point grid here): the distributed
    map's point is the distributed model's and differs from the lumped one's."""
    monkeypatch.setattr(DS, "LIVE_CONFIG", D.MapConfig((1000.0,), (20 * RPM,), (70e3,), 200.0, True))
    monkeypatch.setattr(DS, "LIVE_QUICK_DURATION_S", 60.0)
    live = DS.live_check(quick=True)
    ref = D.stability_map(D.MapConfig((1000.0,), (20 * RPM,), (70e3,), 60.0), {"string_model": "distributed"})
    assert live["distributed"]["maps"] == ref["maps"] and live["distributed"]["duration_s"] == 60.0
    assert live["lumped"]["maps"][0]["stuck_steady"] != live["distributed"]["maps"][0]["stuck_steady"]


def test_field_targets_follow_from_their_points(section: str) -> None:
    """The committed field-target checks follow from the critical speeds per (length, WOB), and the
    section names every place a target fails."""
    fld = json.loads(FIELD_JSON.read_text())["field"]
    assert fld["lumped"]["string_model"] == "lumped" and fld["distributed"]["string_model"] == "distributed"
    assert [p["stuck_rest"] for p in fld["lumped"]["points"]] != [p["stuck_rest"] for p in fld["distributed"]["points"]]
    for model in ("lumped", "distributed"):
        f = fld[model]
        crit = {(p["length_m"], p["wob_n"]): p["critical_rpm"] for p in f["points"]}
        for p in f["points"]:
            cr, cs = (_crit([[s] for s in p[k]], f["rpms"], 0) for k in ("stuck_rest", "stuck_steady"))
            assert p["critical_rpm"] == (None if cr is None or cs is None else max(cr, cs))
        Ls, Ws = f["lengths_m"], f["wobs_n"]
        rises = all(crit[(L, Ws[i])] <= crit[(L, Ws[i + 1])] for L in Ls for i in range(len(Ws) - 1))
        no_fall = all(crit[(Ls[i], w)] <= crit[(Ls[i + 1], w)] for w in Ws for i in range(len(Ls) - 1))
        assert f["checks"]["rises with WOB"] == rises and f["checks"]["does not fall with length"] == no_fall
        verdicts = "; ".join(f"{k}: {'yes' if v else '**NO**'}" for k, v in f["checks"].items())
        assert f"- **{model}**: {verdicts}." in section
        for v in f["length_falls"]:
            assert (f"falls with length at {v['wob_n'] / 1e3:.0f} kN: {v['rpm_short']:.0f} rpm at {v['length_short_m']:.0f} m, "
                    f"{v['rpm_long']:.0f} rpm at {v['length_long_m']:.0f} m") in section
        for v in f["wob_falls"]:
            assert (f"falls with WOB at {v['length_m']:.0f} m: {v['rpm_low']:.0f} rpm at {v['wob_low_n'] / 1e3:.0f} kN, "
                    f"{v['rpm_high']:.0f} rpm at {v['wob_high_n'] / 1e3:.0f} kN") in section


def test_depth_of_cut_is_bounded_on_both_strings(section: str) -> None:
    """The committed depth-of-cut check: within n delta_e under the field law on both strings, far beyond
    it under the RGD law, and the section says so."""
    doc = json.loads(FIELD_JSON.read_text())["depth_of_cut"]
    for model in ("lumped", "distributed"):
        rows = doc[model]["rows"]
        assert all(r["max_depth_of_cut_m"] <= r["bound_m"] * (1 + 1e-12) for r in rows) == doc[model]["bounded"]
        assert all(r["rgd_max_depth_of_cut_m"] > 2 * r["bound_m"] for r in rows)
    verdict = "; ".join(f"{m} {'yes' if doc[m]['bounded'] else '**NO**'}" for m in ("lumped", "distributed"))
    assert f"Bounded depth of cut: {verdict}" in section


def test_transfer_rows_are_the_committed_text(section: str) -> None:
    """Each policy's row holds its return, stuck and bounce cells as transfer_distributed.out.txt prints
    them (parsed here again), and the summary counts follow from them."""
    lines = TRANSFER.read_text().splitlines()
    head = re.compile(r"^(\S.*) \((\d+) runs?; simulation errors: (\d+)\)$")
    n_rules = n_less = 0
    names = []
    for i, ln in enumerate(lines):
        m = head.match(ln)
        if m is None:
            continue
        cells = {lines[k][2:13].strip(): " ".join(lines[k][13:].split()) for k in range(i + 1, i + 7)}
        row = f"| {m.group(1)} | {m.group(2)} | {cells['return']} | {cells['stuck']} | {cells['bounce m s']} |"
        assert row in section
        names.append(m.group(1))
        if m.group(2) == "1":
            n_rules += 1
            n_less += cells["stuck"].split("(")[1].startswith("-")
        else:
            assert f"- {m.group(1)} ({m.group(2)} runs): return {cells['return']}." in section
    assert n_rules == 13 and len(names) == n_rules + 5  # the rules, then ppo, ppo_lstm and sac per observation mode
    assert f"The rules stick less on the distributed string: {n_less} of {n_rules}" in section
    for pair in ("soft_speed_nominal - nominal", "soft_speed_max - higher_rpm_and_wob"):
        k = lines.index(pair)
        ret, stuck = (" ".join(lines[k + j][13:].split()) for j in (1, 2))
        assert lines[k + 1].strip().startswith("return") and lines[k + 2].strip().startswith("stuck")
        assert f"Soft-speed gain `{pair}`" in section and f"return {ret}; stuck {stuck}." in section
