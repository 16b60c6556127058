"""The shipped rules and agents on the lumped and on the distributed string, over the same scenarios
(issue 15, transfer; a script that prints, not a test).

Every rule of the policy report (``agents.leaderboard.rule_specs``: the paper's heuristics, the
stick-slip mitigation, start-up and soft-torque rules, the soft-speed constants, the tuned controllers)
and, unless ``--no-sb3``, every shipped SB3 run of ``models/`` (trained on the lumped ``DrillString-v0``)
drive ``DrillString-v1`` (lumped) and ``DrillStringDistributed-v1`` (the same env on the distributed
string: docs/model.md Section 13.3) on the same scenarios: ``--n-random`` seeded draws of the default
distribution (seeds 0..n-1) and the named cases of ``agents.episodes.NAMED_CASES``. Both tasks have reward
version 1. For each policy: the mean of each metric on each model and the paired difference distributed
minus lumped, scenario by scenario, with its 95 % bootstrap interval (``agents.stats.paired_difference``;
the SB3 runs of one algorithm pooled as rows). Writes benchmarks/transfer_distributed.out.txt.

Run: ``.venv/bin/python benchmarks/transfer_distributed.py [--n-random 24] [--no-sb3]``
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from _common import recorded  # noqa: E402  (benchmarks/ is the script's folder)

from agents.episodes import NAMED_CASES, PolicySpec, evaluate_policy
from agents.leaderboard import rule_specs
from agents.stats import paired_difference

TASKS = ("DrillString-v1", "DrillStringDistributed-v1")
"""(lumped, distributed): the same keywords but ``string_model``."""
METRICS = (("return", "return", 1.0), ("stuck_fraction", "stuck", 1.0), ("ssi", "SSI", 1.0),
           ("bounce_area_m_s", "bounce m s", 1.0), ("rop_m_h", "ROP m/h", 1.0), ("mse_mpa", "MSE MPa", 1.0))
"""(episode metric, column label, scale) of the table."""
MODELS = Path(__file__).resolve().parents[1] / "models"


def sb3_specs() -> list[tuple[str, PolicySpec]]:
    """(group, spec) of every shipped SB3 run (``models/<algo>/<env>_<seed>``), group = algorithm and
    observation mode, as the leaderboards name them (``ppo[surface]``)."""
    import torch

    from agents.sb3 import SB3Policy

    torch.set_num_threads(1)                    # small MLPs: threads only contend on a shared machine
    out = []
    for run in sorted(MODELS.glob("*/*_*"), key=lambda p: (p.parent.name, int(p.name.rsplit("_", 1)[1]))):
        pol = SB3Policy.load(run, name=f"{run.parent.name}_{run.name.rsplit('_', 1)[1]}")
        mode = pol.env_kwargs.get("observation_mode", "surface")
        out.append((f"{run.parent.name}[{mode}]", PolicySpec(pol, pol.env_kwargs)))
    return out


def scores(spec: PolicySpec, n_random: int) -> dict[str, dict[str, np.ndarray]]:
    """{task: {metric: values over the scenarios}} of one policy (scenario order fixed: seeds, then names)."""
    out = {}
    for task in TASKS:
        res = evaluate_policy(spec, {}, seed=0, n_random=n_random, named=NAMED_CASES, env_id=task)
        out[task] = {m: np.array([r.metrics[m] for r in res]) for m, _, _ in METRICS}
        out[task]["errors"] = np.array([r.termination_reason == "simulation_error" for r in res])
    return out


def _cell(lump: np.ndarray, dist: np.ndarray) -> str:
    """'lumped -> distributed (diff [lo, hi])' of one metric, the interval of the paired mean."""
    ok = np.isfinite(lump).all(axis=0) & np.isfinite(dist).all(axis=0)
    ci = paired_difference(dist[:, ok], lump[:, ok])
    return f"{lump[:, ok].mean():8.3g} -> {dist[:, ok].mean():8.3g} ({ci.estimate:+.3g} [{ci.low:+.3g}, {ci.high:+.3g}]{' *' if ci.excludes_zero else ''})"


def table(rows: Sequence[tuple[str, list[dict[str, dict[str, np.ndarray]]]]]) -> list[str]:
    """One block per policy (or group of runs): each metric's means and paired difference."""
    lines = []
    for name, runs in rows:
        errs = sum(int(r[t]["errors"].sum()) for r in runs for t in TASKS)
        lines.append(f"{name} ({len(runs)} run{'s' if len(runs) > 1 else ''}; simulation errors: {errs})")
        for m, label, _ in METRICS:
            lump = np.stack([r[TASKS[0]][m] for r in runs])
            dist = np.stack([r[TASKS[1]][m] for r in runs])
            lines.append(f"  {label:11s} {_cell(lump, dist)}")
    return lines


SOFT_SPEED_PAIRS = (("soft_speed_nominal", "nominal"), ("soft_speed_max", "higher_rpm_and_wob"))
"""(soft-speed rule, the stiff-rig rule with the same setpoints): pi rad/s and 40 kN; 7 pi/3 rad/s and 70 kN."""


def soft_speed_gain(results: dict[str, dict[str, dict[str, np.ndarray]]]) -> list[str]:
    """Soft-speed's gain on each model (soft minus stiff rig at the same constant setpoints, paired over
    the scenarios) and the change of that gain from the lumped to the distributed string (the paired
    difference of the two differences)."""
    lines = ["soft-speed gain: soft rig minus stiff rig at the same setpoints, lumped; distributed; "
             "distributed gain minus lumped gain (paired means [95 % bootstrap interval]; * where it excludes 0)"]
    for soft, stiff in SOFT_SPEED_PAIRS:
        lines.append(f"{soft} - {stiff}")
        for m, label, _ in METRICS:
            gain = [results[soft][t][m] - results[stiff][t][m] for t in TASKS]
            ok = np.isfinite(gain[0]) & np.isfinite(gain[1])
            cis = [paired_difference(g[ok][None, :], np.zeros((1, int(ok.sum())))) for g in gain]
            cis.append(paired_difference(gain[1][ok][None, :], gain[0][ok][None, :]))
            lines.append(f"  {label:11s} " + "; ".join(f"{c.estimate:+.3g} [{c.low:+.3g}, {c.high:+.3g}]"
                                                       f"{' *' if c.excludes_zero else ''}" for c in cis))
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-random", type=int, default=24, help="seeded scenarios of the default distribution")
    ap.add_argument("--no-sb3", action="store_true", help="the rules only")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    n_sc = args.n_random + len(NAMED_CASES)
    with recorded(__file__):
        print(f"{TASKS[0]} (lumped) -> {TASKS[1]} (distributed), the same {n_sc} scenarios (seeds 0..{args.n_random - 1} "
              f"and {', '.join(NAMED_CASES)}), 180 s episodes")
        print("per metric: mean lumped -> mean distributed (paired mean difference distributed - lumped "
              "[95 % bootstrap interval]; * where it excludes 0)", flush=True)
        results = {}
        for spec in rule_specs():
            results[spec.name] = scores(spec, args.n_random)
            print("\n".join(table([(spec.name, [results[spec.name]])])), flush=True)
        print("\n".join(soft_speed_gain(results)), flush=True)
        if not args.no_sb3:
            groups: dict[str, list[dict[str, dict[str, np.ndarray]]]] = {}
            for group, spec in sb3_specs():
                groups.setdefault(f"{group} (SB3, trained on DrillString-v0)", []).append(scores(spec, args.n_random))
            print("\n".join(table(list(groups.items()))))
        print(f"wall time {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
