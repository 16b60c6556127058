"""The paper report's "Distributed string model" section (issue 15): the stability map of the distributed
string beside the lumped model's, issue 14's field-response targets on both, and the transfer of the
shipped rules and agents, rendered from ``results["distributed"]``
(:func:`drill_env.paper.distributed_study.distributed_study`). Every number comes from the committed
outputs or the live check; none is typed here.

Units: SI (m, s, N), speeds in rpm, depth of cut in mm, stuck and bounce as fractions of time.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..dynamics import critical_rpm
from ..params import RPM
from . import dynamics_sections  # noqa: F401  (registers the lumped map's sections first: this one follows them)
from .render import ReportSection, register_section

__all__ = ["distributed_section", "paired_rows", "map_lines", "field_lines", "doc_lines", "transfer_lines", "TRANSFER_COLUMNS"]

TRANSFER_COLUMNS = ("return", "stuck", "bounce m s")
"""The transfer metrics shown (labels of ``benchmarks/transfer_distributed.out.txt``)."""


def _cell(text: str) -> str:
    """A committed cell with its padding collapsed (the numbers verbatim)."""
    return " ".join(text.split())


def _r(x: float | None, none: str = "none") -> str:
    """A critical speed in rpm, ``none`` where the bit sticks up to the top speed."""
    return none if x is None else f"{x:.0f}"


def paired_rows(lumped: dict[str, Any], dist: dict[str, Any]) -> list[dict[str, Any]]:
    """Per (length, WOB) of two maps on the same grid: the critical speed (rpm) of each model from the
    kicked steady start (``dynamics.stability_map``'s) and from rest (the same rule on the rest map)."""
    rpms = [om / RPM for om in lumped["speeds_rad_s"]]
    rows = []
    for ml, md in zip(lumped["maps"], dist["maps"]):
        for j, w in enumerate(lumped["wobs_n"]):
            kl, kd = (m["critical_speed_rad_s"][j] for m in (ml, md))
            rows.append({"length_m": ml["length_m"], "wob_n": w,
                         "lumped_kicked": None if kl is None else kl / RPM, "distributed_kicked": None if kd is None else kd / RPM,
                         "lumped_rest": critical_rpm(ml["stuck_rest"], rpms, j),
                         "distributed_rest": critical_rpm(md["stuck_rest"], rpms, j)})
    return rows


def _compare(rows: Sequence[dict[str, Any]], start: str) -> str:
    """'lower at n, equal at n, higher at n of N' for the distributed critical speed against the lumped one
    (``none``, sticking to the top speed, counts as above every grid speed)."""
    def key(x: float | None) -> float:
        return float("inf") if x is None else x

    lo = sum(key(r[f"distributed_{start}"]) < key(r[f"lumped_{start}"]) for r in rows)
    hi = sum(key(r[f"distributed_{start}"]) > key(r[f"lumped_{start}"]) for r in rows)
    return f"lower at {lo}, equal at {len(rows) - lo - hi}, higher at {hi} of {len(rows)} (length, WOB) points"


def map_lines(maps: dict[str, Any]) -> list[str]:
    """The paired full map: agreement of the starts, the largest stuck fractions and the paired table."""
    lm, dm = maps["lumped"], maps["distributed"]
    rows = paired_rows(lm, dm)
    top = max(lm["speeds_rad_s"]) / RPM
    lines = [f"**Stability map, both models on the same grid** ({len(lm['lengths_m'])} lengths "
             f"{lm['lengths_m'][0]:.0f}-{lm['lengths_m'][-1]:.0f} m x {len(lm['speeds_rad_s'])} table speeds to {top:.0f} rpm x "
             f"{len(lm['wobs_n'])} WOB {lm['wobs_n'][0] / 1e3:.0f}-{lm['wobs_n'][-1] / 1e3:.0f} kN, second half of "
             f"{lm['duration_s']:.0f} s runs from rest and from steady drilling with a {lm['kick_rad']:g} rad twist kick; "
             f"wall time {lm['wall_s']:.0f} s lumped, {dm['wall_s']:.0f} s distributed).", ""]
    for name, m in (("lumped", lm), ("distributed", dm)):
        kicked = max(max(max(r) for r in mp["stuck_steady"]) for mp in m["maps"])
        rest = max(max(max(r) for r in mp["stuck_rest"]) for mp in m["maps"])
        lines.append(f"- {name}: the two starts agree within 0.1 at {100 * m['agreement']:.0f} % of the grid points; "
                     f"largest stuck fraction {kicked:.2f} from the kicked start, {rest:.2f} from rest.")
    lines += [f"- The distributed critical speed against the lumped one: from the kicked start {_compare(rows, 'kicked')}; "
              f"from rest {_compare(rows, 'rest')}.", "",
              "| length | WOB | critical rpm, kicked: lumped | distributed | critical rpm, from rest: lumped | distributed |",
              "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['length_m']:.0f} m | {r['wob_n'] / 1e3:.0f} kN | {_r(r['lumped_kicked'])} | {_r(r['distributed_kicked'])} "
                     f"| {_r(r['lumped_rest'])} | {_r(r['distributed_rest'])} |")
    lines += ["", "Critical speed: the lowest grid speed from which every faster grid speed drills without sticking "
              "(second half of the run); 'none': the bit sticks at the top speed."]
    return lines


def _live_lines(live: dict[str, Any]) -> list[str]:
    """The reduced live map of both models, point by point."""
    lm, dm = live["lumped"], live["distributed"]
    lines = ["", f"**Live check** (run by this report, a reduced grid: {lm['duration_s']:.0f} s runs; "
             f"{lm['wall_s']:.1f} s lumped, {dm['wall_s']:.1f} s distributed): stuck fraction of the second half, "
             "kicked steady start / from rest.", "",
             "| length | table speed | WOB | lumped | distributed |", "|---|---|---|---|---|"]
    for ml, md in zip(lm["maps"], dm["maps"]):
        for i, om in enumerate(lm["speeds_rad_s"]):
            for j, w in enumerate(lm["wobs_n"]):
                lines.append(f"| {ml['length_m']:.0f} m | {om / RPM:.0f} rpm | {w / 1e3:.0f} kN "
                             f"| {ml['stuck_steady'][i][j]:.3f} / {ml['stuck_rest'][i][j]:.3f} "
                             f"| {md['stuck_steady'][i][j]:.3f} / {md['stuck_rest'][i][j]:.3f} |")
    return lines


def _stuck_at(p: dict[str, Any], key: str, rpms: Sequence[float]) -> str:
    """'20 rpm 0.08, 40 rpm 0.004' over the grid speeds where the start ``key`` sticks."""
    return ", ".join(f"{r:g} rpm {s:.2g}" for r, s in zip(rpms, p[key]) if s > 0) or "none"


def _cause(p: dict[str, Any]) -> str:
    """Which start sets a point's critical speed: ``"smooth"`` (neither sticks at any grid speed),
    ``"rest"`` (the start from rest sticks faster than the kicked start) or ``"kicked"``."""
    if not any(p["stuck_rest"]) and not any(p["stuck_steady"]):
        return "smooth"
    if p["rest_rpm"] is not None and p["kicked_rpm"] is not None and p["rest_rpm"] > p["kicked_rpm"]:
        return "rest"
    return "kicked"


def _why(p: dict[str, Any], rpms: Sequence[float]) -> str:
    """Which start sets a point's critical speed, and what that says (from the point's stuck fractions)."""
    cause = _cause(p)
    if cause == "smooth":
        return "smooth at every grid speed from both starts (the critical speed is the lowest grid speed)"
    if cause == "rest":
        return (f"set by the start from rest ({_r(p['rest_rpm'])} rpm; the kicked steady start is smooth from "
                f"{_r(p['kicked_rpm'])} rpm): steady drilling is stable there and a stick-slip cycle entered from rest "
                f"persists (bistability; stuck from rest at {_stuck_at(p, 'stuck_rest', rpms)})")
    return (f"set by the kicked steady start ({_r(p['kicked_rpm'])} rpm): steady drilling is unstable up to there "
            f"(self-excited; stuck from the kicked start at {_stuck_at(p, 'stuck_steady', rpms)})")


def _cause_summary(field: dict[str, Any]) -> str:
    """Why the failing comparisons fail: how many hinge on a critical speed set by the start from rest, and
    at how many the order holds on the kicked steady start alone (self-excited stick-slip only)."""
    pts = {(p["length_m"], p["wob_n"]): p for p in field["points"]}
    pairs = [(pts[(f["length_m"], f["wob_low_n"])], pts[(f["length_m"], f["wob_high_n"])]) for f in field["wob_falls"]]
    pairs += [(pts[(f["length_short_m"], f["wob_n"])], pts[(f["length_long_m"], f["wob_n"])]) for f in field["length_falls"]]
    if not pairs:
        return ""

    def inf(x: float | None) -> float:
        return float("inf") if x is None else x

    n_rest = sum(_cause(a) == "rest" for a, _ in pairs)
    n_kicked = sum(inf(a["kicked_rpm"]) <= inf(b["kicked_rpm"]) for a, b in pairs)
    return (f"  - Why: in {n_rest} of these {len(pairs)} failures the critical speed that breaks the order is set by the "
            "start from rest (a stick-slip cycle coexisting with stable steady drilling: bistability, not "
            f"self-excitation); compared on the kicked steady start alone (self-excited stick-slip only) the order "
            f"holds at {n_kicked} of the {len(pairs)}.")


def field_lines(field: dict[str, Any]) -> list[str]:
    """The field-response targets of one model: the checks, and where one fails, where and why."""
    pts = {(p["length_m"], p["wob_n"]): p for p in field["points"]}
    rpms = field["rpms"]
    lines = [f"- **{field['string_model']}**: " + "; ".join(f"{k}: {'yes' if v else '**NO**'}" for k, v in field["checks"].items())
             + ". Critical rpm (the larger of rest and kicked) per length, "
             + ", ".join(f"{w / 1e3:.0f}" for w in field["wobs_n"]) + " kN: "
             + "; ".join(f"{L:.0f} m " + "/".join(_r(pts[(L, w)]["critical_rpm"]) for w in field["wobs_n"]) for L in field["lengths_m"])
             + "."]
    for f in field["wob_falls"]:
        lo, hi = pts[(f["length_m"], f["wob_low_n"])], pts[(f["length_m"], f["wob_high_n"])]
        lines.append(f"  - falls with WOB at {f['length_m']:.0f} m: {_r(f['rpm_low'])} rpm at {f['wob_low_n'] / 1e3:.0f} kN, "
                     f"{_r(f['rpm_high'])} rpm at {f['wob_high_n'] / 1e3:.0f} kN; the lower WOB's is {_why(lo, rpms)}; "
                     f"the higher WOB's is {_why(hi, rpms)}.")
    for f in field["length_falls"]:
        sh = pts[(f["length_short_m"], f["wob_n"])]
        lines.append(f"  - falls with length at {f['wob_n'] / 1e3:.0f} kN: {_r(f['rpm_short'])} rpm at "
                     f"{f['length_short_m']:.0f} m, {_r(f['rpm_long'])} rpm at {f['length_long_m']:.0f} m; the shorter "
                     f"string's is {_why(sh, rpms)}.")
    summary = _cause_summary(field)
    return lines + ([summary] if summary else [])


def doc_lines(doc: dict[str, Any]) -> list[str]:
    """The depth-of-cut check of both models."""
    lines = ["", f"Depth of cut per revolution under the field law in stick-slip ({doc['lumped']['duration_s']:.0f} s from "
             "rest; bound n delta_e; the RGD law, without the exposure, for comparison):", "",
             "| model | length | WOB | rpm | stuck | largest depth of cut (mm) | bound (mm) | largest body force (kN) "
             "| RGD law: largest depth of cut (mm) |", "|---|---|---|---|---|---|---|---|---|"]
    for model in ("lumped", "distributed"):
        for r in doc[model]["rows"]:
            lines.append(f"| {model} | {r['length_m']:.0f} m | {r['wob_n'] / 1e3:.0f} kN | {r['rpm']:.0f} | {r['stuck_fraction']:.2f} "
                         f"| {1e3 * r['max_depth_of_cut_m']:.3f} | {1e3 * r['bound_m']:.3f} | {r['max_body_force_n'] / 1e3:.1f} "
                         f"| {1e3 * r['rgd_max_depth_of_cut_m']:.1f} |")
    lines += ["", "Bounded depth of cut: " + "; ".join(f"{m} {'yes' if doc[m]['bounded'] else '**NO**'}" for m in ("lumped", "distributed"))
              + " (the cutters' exposure caps the chip, the bit body bears the rest of the WOB, on either string)."]
    return lines


def transfer_lines(tr: dict[str, Any], source: str) -> list[str]:
    """The committed transfer study: a summary sentence computed from it and its table, cells verbatim."""
    pols = tr["policies"]
    rules = [p for p in pols if p["runs"] == 1]
    agents = [p for p in pols if p["runs"] > 1]
    less = [p for p in rules if p["metrics"]["stuck"]["diff"] < 0]
    less_sig = [p for p in less if p["metrics"]["stuck"]["excludes_zero"]]
    more = [p["name"] for p in rules if p["metrics"]["stuck"]["diff"] >= 0]
    errors = sum(p["errors"] for p in pols)
    lines = ["", f"**Transfer** (committed `{source}`, {tr['header']}; not rerun by this report): every rule of the policy "
             "report and the shipped SB3 runs, tuned or trained on the lumped string, on `DrillString-v1` (lumped) and "
             "`DrillStringDistributed-v1` over the same scenarios; per metric the mean on each model and the paired "
             "difference distributed - lumped [95 % bootstrap interval] (* where it excludes 0).", "",
             f"- Simulation errors: {errors} over {len(pols)} policies.",
             f"- The rules stick less on the distributed string: {len(less)} of {len(rules)} (the interval excluding 0 for "
             f"{len(less_sig)})" + (f"; not {', '.join(more)}." if more else ".")]
    for a in agents:
        lines.append(f"- {a['name']} ({a['runs']} runs): return {_cell(a['metrics']['return']['text'])}.")
    lines += ["", "| policy | runs | " + " | ".join(TRANSFER_COLUMNS) + " |", "|---|---|" + "---|" * len(TRANSFER_COLUMNS)]
    for p in pols:
        lines.append(f"| {p['name']} | {p['runs']} | " + " | ".join(_cell(p["metrics"][c]["text"]) for c in TRANSFER_COLUMNS) + " |")
    for s in tr["soft_speed"]:
        lines.append(f"\nSoft-speed gain `{s['pair']}` (soft rig minus stiff rig, paired: lumped; distributed; distributed gain "
                     f"minus lumped gain): return {s['metrics']['return']}; stuck {s['metrics']['stuck']}.")
    return lines


@register_section
def distributed_section(results: dict[str, Any]) -> ReportSection | None:
    """The distributed string model: the committed full map and field targets beside the lumped model's,
    a live reduced check, and the committed transfer study."""
    d = results.get("distributed")
    if not d:
        return None
    full, live, tr = d.get("committed"), d.get("live"), d.get("transfer")
    lines = ["The distributed string (`string_model=\"distributed\"`, docs/model.md Section 13: torsional and axial waves "
             "along the pipe, the BHA lumped at its bottom, the same bit-rock law and rig) against the lumped two-DOF model. "
             "The full map is expensive (the distributed model runs at a fraction of the lumped one's speed), so this "
             f"section reads the **committed output** `{d['map_json']}` of `python benchmarks/stability_map_distributed.py`"
             + (f" (written {full['written']})" if full else "")
             + " in every mode, and runs a reduced live check of both models itself.", ""]
    if full and full.get("maps", {}).get("distributed"):
        lines += map_lines(full["maps"])
    else:
        lines.append(f"(`{d['map_json']}` is missing or incomplete: run the benchmark.)")
    if live:
        lines += _live_lines(live)
    fld = d.get("field")
    if fld and fld.get("field", {}).get("distributed"):
        lines += ["", f"**Issue 14's field-response targets** (committed `{d['field_json']}` of "
                  f"`python benchmarks/field_response_distributed.py`, written {fld['written']}; `params.FIELD_RESPONSE`, "
                  f"the grid of benchmarks/field_response.py: {fld['field']['lumped']['duration_s']:.0f} s runs, from rest "
                  "and from the kicked steady start; the target's critical speed is the larger of the two):", ""]
        for model in ("lumped", "distributed"):
            lines += field_lines(fld["field"][model])
        lines += doc_lines(fld["depth_of_cut"])
    else:
        lines.append(f"\n(`{d.get('field_json')}` is missing: run `python benchmarks/field_response_distributed.py`.)")
    if tr:
        lines += transfer_lines(tr, d["transfer_out"])
    return ReportSection("Distributed string model: stability map, field targets, transfer", "\n".join(lines))
