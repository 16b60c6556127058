"""Accuracy of the default integration step over a scenario ensemble (prints a table; not a test).

Single trajectories of the irregular low-speed regimes do not converge point-wise with the
step (docs/model.md Sec. 10), so the step is judged where the environment's rewards look: the
mean over scenarios of the interval statistics. For ``--scenarios`` random scenarios (length
1000-7000 m, WOB 10-70 kN, table speed 10-70 rpm, from rest; 50 s discarded, 150 s measured),
each statistic's ensemble mean at each step, and the paired difference against the finest
step with a 95 % bootstrap interval (scipy.stats.bootstrap over scenarios).

Run: ``.venv/bin/python benchmarks/step_size.py [--scenarios 48]``
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from scipy.stats import bootstrap

import drill_env as de
from drill_env import BatchSimulator, ModelParams, OperatingPoint
from drill_env.metrics import rop_m_h
from drill_env.schema import ST


def _statistics(params, ops, dt_s: float, warm_s: float, measure_s: float) -> dict[str, np.ndarray]:
    sim = BatchSimulator(params, ops, dt_s=dt_s)
    sim.advance(int(round(warm_s / dt_s)))
    sim.advance(int(round(measure_s / dt_s)))
    st = sim.stats
    t = st[:, ST.TIME]
    return {
        "stuck fraction": st[:, ST.STUCK_TIME] / t,
        "stick onsets / s": st[:, ST.ONSETS] / t,
        "ROP (m/h)": rop_m_h(st[:, ST.SURF_END] - st[:, ST.SURF_START], t),
        "bounce area (mm s / s)": st[:, ST.BOUNCE_AREA] / t * 1e3,
        "bit speed std (rad/s)": np.sqrt(np.maximum(st[:, ST.OM_SQ] / t - (st[:, ST.OM_INT] / t) ** 2, 0.0)),
        "surface torque std (kN m)": np.sqrt(np.maximum(st[:, ST.TS_SQ] / t - (st[:, ST.TS_INT] / t) ** 2, 0.0)) / 1e3,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=48)
    ap.add_argument("--steps", type=float, nargs="+", default=[de.DEFAULT_DT_S, 1e-3, 5e-4, 2.5e-4],
                    help="steps to compare, s; the last is the reference")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    params, ops = [], []
    for _ in range(args.scenarios):
        params.append(ModelParams.paper(float(rng.uniform(1000, 7000))))
        ops.append(OperatingPoint(float(rng.uniform(10e3, 70e3)), float(rng.uniform(10, 70)) * math.pi / 30))
    runs = {dt: _statistics(params, ops, dt, 50.0, 150.0) for dt in args.steps}
    ref_dt = args.steps[-1]
    ref = runs[ref_dt]
    print(f"{args.scenarios} scenarios; ensemble mean, and [mean difference to dt = {ref_dt * 1e3:g} ms, 95 % bootstrap interval]")
    header = "| statistic | " + " | ".join(f"dt = {dt * 1e3:g} ms" for dt in args.steps) + " |"
    print(header)
    print("|" + "---|" * (len(args.steps) + 1))
    for name in ref:
        cells = []
        for dt in args.steps:
            v = runs[dt][name]
            if dt == ref_dt:
                cells.append(f"{v.mean():.4g}")
                continue
            d = v - ref[name]
            ci = bootstrap((d,), np.mean, confidence_level=0.95, n_resamples=2000, random_state=0).confidence_interval
            cells.append(f"{v.mean():.4g} [{d.mean():+.2g}, {ci.low:+.2g} to {ci.high:+.2g}]")
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
