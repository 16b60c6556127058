"""The field-response bit-rock law (docs/model.md M8b, M10b; ``params.FIELD_RESPONSE``) against
the targets of issue 14: a critical table speed below 200 rpm at every length and WOB, from rest
and from a kicked steady start; the critical speed rising with WOB and not falling with length;
each at +-30 % of every parameter the paper does not give (the law's own and
``params.UNCERTAIN_PARAMETERS``).

    python benchmarks/field_response.py            # writes benchmarks/field_response.out.txt

Ideal rotary table, the paper's Table 1 otherwise, 300 s runs with statistics over the second
half (shorter than the report's 1000 s map: this is a screening grid; the slowest torsional
roots need longer runs to stick from a kick). Takes a few minutes on 2 cores.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from drill_env import dynamics
from drill_env.dynamics import MapConfig, stability_map
from drill_env.params import DEVIATED_WELL, FIELD_RESPONSE, RPM, UNCERTAIN_SPREAD, ModelParams, uncertain_defaults

LENGTHS_M = (1000.0, 2500.0, 4000.0, 7000.0)
WOBS_N = (20e3, 45e3, 70e3)
RPMS = (20, 40, 60, 80, 120, 160, 200)
DURATION_S = 300.0


def critical_rpm(stuck: list[list[float]], j: int) -> int | None:
    """:func:`drill_env.dynamics.critical_rpm` on this grid's speeds :data:`RPMS` (WOB column j), as an int."""
    r = dynamics.critical_rpm(stuck, RPMS, j)
    return None if r is None else int(r)


def one_map(fields: dict[str, float], lengths: tuple[float, ...]) -> tuple[list[str], dict[str, bool]]:
    """Rows of text and the target checks of one parameter set."""
    cfg = MapConfig(lengths, tuple(r * RPM for r in RPMS), WOBS_N, DURATION_S)
    m = stability_map(cfg, fields)
    rows, crit = [], {}
    for mp in m["maps"]:
        L = mp["length_m"]
        for j, w in enumerate(WOBS_N):
            cr, cs = critical_rpm(mp["stuck_rest"], j), critical_rpm(mp["stuck_steady"], j)
            crit[(L, w)] = None if cr is None or cs is None else max(cr, cs)
            cells = " ".join(f"{r}:{mp['stuck_rest'][k][j]:.2f}/{mp['stuck_steady'][k][j]:.2f}" for k, r in enumerate(RPMS))
            rows.append(f"  {L:6.0f} m {w / 1e3:3.0f} kN  critical rpm rest {cr}, kicked {cs}   stuck rest/kicked: {cells}")
    return rows, dynamics.critical_speed_targets(crit, lengths, WOBS_N)["checks"]


def main() -> None:
    t0 = time.time()
    out = [__doc__.strip().splitlines()[0], "", f"FIELD_RESPONSE = {FIELD_RESPONSE}", f"DEVIATED_WELL = {DEVIATED_WELL}",
           f"founder point in 60 MPa rock: {ModelParams().with_(**FIELD_RESPONSE).rock.founder_wob_n / 1e3:.1f} kN", ""]
    variants: list[tuple[str, dict[str, float], tuple[float, ...]]] = [
        ("nominal", dict(FIELD_RESPONSE), LENGTHS_M),
        ("with DEVIATED_WELL", {**FIELD_RESPONSE, **DEVIATED_WELL}, LENGTHS_M),
    ]
    # every parameter the paper does not give: the law's own and the model's (params.UNCERTAIN_PARAMETERS)
    for name, value in {**FIELD_RESPONSE, **uncertain_defaults()}.items():
        for f in (1 - UNCERTAIN_SPREAD, 1 + UNCERTAIN_SPREAD):
            variants.append((f"{name} x{f:.1f}", {**FIELD_RESPONSE, name: value * f}, (1000.0, 4000.0, 7000.0)))
    for label, fields, lengths in variants:
        rows, checks = one_map(fields, lengths)
        out.append(f"{label}: " + "; ".join(f"{k}: {'yes' if v else 'NO'}" for k, v in checks.items()))
        if label in ("nominal", "with DEVIATED_WELL"):
            out.extend(rows)
        out.append("")
    out.append(f"({time.time() - t0:.0f} s)")
    text = "\n".join(out) + "\n"
    Path(__file__).with_suffix(".out.txt").write_text(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
