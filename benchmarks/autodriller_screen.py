"""The auto-driller's time constant against issue 14's targets: the stability grid of
``benchmarks/field_response.py`` (4 lengths x 3 WOB x 9 table speeds, ideal rotary table,
from rest and from a kicked steady start) for the paper's law and for ``FIELD_RESPONSE``, at
several ``autodriller_time_s`` (tau_ad, docs/model.md M15; the paper holds the WOB constant and
gives no auto-driller, so tau_ad = 2 s is a chosen value, D15), with the linear torsional growth
rate beside it.

    python benchmarks/autodriller_screen.py        # writes benchmarks/autodriller_screen.out.txt

1000 s runs, statistics over the second half. About 15 min on 2 busy cores.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import field_response as fr  # noqa: E402  (the grid and its target checks: one copy)
from _common import recorded  # noqa: E402

from drill_env.linear_stability import stability  # noqa: E402
from drill_env.params import FIELD_RESPONSE, RPM, ModelParams, OperatingPoint  # noqa: E402

TAUS_S = (2.0, 10.0, 20.0)
RPMS = (10, 20, 30, 40, 60, 80, 120, 160, 200)
DURATION_S = 1000.0


def linear_lines(tau_s: float) -> list[str]:
    """Torsional growth rates (1/s) of the paper's law at 60 and 200 rpm, per length and WOB."""
    out = []
    for length in fr.LENGTHS_M:
        p = ModelParams().with_(length_m=length, autodriller_time_s=tau_s)
        cells = []
        for w in fr.WOBS_N:
            g = [stability(p, OperatingPoint(wob_n=w, table_speed_rad_s=r * RPM)).torsional_growth_1_s for r in (60, 200)]
            cells.append(f"{w / 1e3:.0f} kN {g[0]:+.4f}/{g[1]:+.4f}")
        out.append(f"    {length:6.0f} m  " + "   ".join(cells))
    return out


def main() -> None:
    fr.RPMS, fr.DURATION_S = RPMS, DURATION_S
    t0 = time.time()
    print(__doc__.strip().splitlines()[0] + "\n")
    for law, base in (("paper law", {}), ("FIELD_RESPONSE", dict(FIELD_RESPONSE))):
        for tau in TAUS_S:
            rows, checks = fr.one_map({**base, "autodriller_time_s": tau}, fr.LENGTHS_M)
            print(f"{law}, tau_ad = {tau:g} s: " + "; ".join(f"{k}: {'yes' if v else 'NO'}" for k, v in checks.items()))
            print("\n".join(rows) + "\n", flush=True)
    print("linear torsional growth rate (1/s) of the paper's law at 60/200 rpm (drill_env/linear_stability.py):")
    for tau in TAUS_S:
        print(f"  tau_ad = {tau:g} s")
        print("\n".join(linear_lines(tau)))
    print(f"({time.time() - t0:.0f} s)")


if __name__ == "__main__":
    with recorded(__file__):
        main()
