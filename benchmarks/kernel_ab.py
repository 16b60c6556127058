"""Interleaved A/B timing of the compiled kernel against the kernel of another git revision
(prints figures; not a test).

    .venv/bin/python benchmarks/kernel_ab.py REV [--reps 21]

This VM's speed drifts by up to a factor 2 within minutes, so figures from separate runs do
not compare. Here both kernels run in one process, alternating, each on the same inputs:
the Table 2 case (30 s, one thread), the env's 64 scenarios after 30 random-action steps
(3 vector steps at the same setpoints, one thread and numba's threads), and the same 64 with
new random setpoints every vector step (``REPLAY_STEPS``, one thread: the violent regime of
training). Printed: the minimum over the repetitions
and the ratio of the medians. The kernel of REV is loaded from ``git show REV:drill_env/kernel.py``
as a temporary module of the package (removed on exit); it must use the same schema.
"""

from __future__ import annotations

import argparse
import importlib
import math
import subprocess
import sys
import time
import uuid
from pathlib import Path

import gymnasium as gym
import numpy as np

import drill_env as de
from drill_env import BatchSimulator, ModelParams, OperatingPoint
from drill_env import kernel as current

REPLAY_STEPS = 10
"""Vector steps of random actions replayed (new setpoints every control interval, as in training)."""


def _inputs() -> dict[str, tuple[np.ndarray, ...]]:
    venv = gym.make_vec("DrillString-v0", num_envs=64, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(30):
        venv.step(rng.uniform(-1, 1, (64, venv.single_action_space.shape[0])).astype(np.float32))
    sim = venv.unwrapped._batch.sim
    env = (sim.p.copy(), sim.state.copy(), sim.hist.copy(), sim.setpoints.copy())
    # setpoints of random actions over the next steps, as the env maps them (replayed below)
    batch = venv.unwrapped._batch
    sps = np.stack([batch.action_to_setpoints(rng.uniform(-1, 1, (64, 2))) for _ in range(REPLAY_STEPS)])
    venv.close()
    one = BatchSimulator([ModelParams.paper(4000)], [OperatingPoint(40e3, math.pi / 3)])
    one.advance(10)
    return {"table2": (one.p.copy(), one.state.copy(), one.hist.copy(), one.setpoints.copy()), "env64": env,
            "env64_random": (*env[:3], sps)}


def _run(k, case: tuple[np.ndarray, ...], n_steps: int, calls: int, parallel: bool) -> float:
    p, s, h, sp = case
    s, h = s.copy(), h.copy()
    stats = np.zeros((p.shape[0], k.N_STATS))
    rec = np.zeros((p.shape[0], 1, k.N_REC))
    k.reset_stats(stats)
    fn = k.advance_batch if parallel else k.advance_batch_serial
    t = time.perf_counter()
    for c in range(calls):
        fn(p, s, h, sp[c] if sp.ndim == 3 else sp, n_steps, de.DEFAULT_DT_S, stats, rec, 0)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev", help="git revision whose drill_env/kernel.py is the baseline")
    ap.add_argument("--reps", type=int, default=21)
    args = ap.parse_args()
    root = Path(__file__).resolve().parents[1]
    src = subprocess.run(["git", "show", f"{args.rev}:drill_env/kernel.py"], cwd=root, capture_output=True, text=True)
    if src.returncode != 0:
        sys.exit(f"rev: cannot read drill_env/kernel.py at {args.rev!r}: {src.stderr.strip()}")
    name = f"_kernel_ab_{uuid.uuid4().hex[:8]}"
    path = Path(de.__file__).with_name(f"{name}.py")
    path.write_text(src.stdout)
    try:
        base = importlib.import_module(f"drill_env.{name}")
        inputs = _inputs()
        n1 = int(round(30.0 / de.DEFAULT_DT_S))
        cases = [("Table 2, 1 thread, ns/step", "table2", n1, 1, False, n1),
                 ("env64, 1 thread, ns/step", "env64", 400, 3, False, 3 * 64 * 400),
                 ("env64, numba threads, ms per vector step", "env64", 400, 3, True, 3),
                 ("env64 random actions, 1 thread, ns/step", "env64_random", 400, REPLAY_STEPS, False, REPLAY_STEPS * 64 * 400)]
        kernels = [("base " + args.rev, base), ("current", current)]
        for _, k in kernels:  # compile / warm
            for _, key, n, _c, par, _ in cases:
                _run(k, inputs[key], n, 1, par)
        times = np.zeros((2, len(cases), args.reps))
        for r in range(args.reps):
            order = (0, 1) if r % 2 == 0 else (1, 0)
            for j in order:
                for c, (_, key, n, calls, par, _) in enumerate(cases):
                    times[j, c, r] = _run(kernels[j][1], inputs[key], n, calls, par)
        for c, (label, *_, per) in enumerate(cases):
            scale = 1e9 / per if "ns/step" in label else 1e3 / per
            b, cur = times[0, c] * scale, times[1, c] * scale
            print(f"{label:42s} base {b.min():8.2f}  current {cur.min():8.2f}  base/current (medians) {np.median(b) / np.median(cur):.2f}")
    finally:
        path.unlink(missing_ok=True)
        for f in path.parent.joinpath("__pycache__").glob(f"{name}*"):
            f.unlink(missing_ok=True)


if __name__ == "__main__":
    main()
