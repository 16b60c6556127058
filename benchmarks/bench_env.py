"""Speed of DrillString-v0: env steps per second (prints figures; not a test).

    .venv/bin/python benchmarks/bench_env.py [--seconds 5]

* one env through ``gymnasium.make`` (all default wrappers), random actions, 1 s interval;
* the vector env (``make_vec``, vector_entry_point) with 64 scenarios, one compiled call per step.
Targets: >= 1,000 steps/s (single) and >= 10,000 env steps/s (vector, 64) on 2 cores.

Measured 2026-12-15 on the 2-core dev machine while it was shared with other jobs (load 2.7-4),
best of 3 runs of ``--seconds 3`` interleaved with the code before the lean step (in brackets):
single env 1,037 steps/s (780); vector env 4,544 env steps/s surface (4,231), 4,702 downhole
(3,882). At that load the compiled kernel alone took 10-19 ms per vector step (64 x 400
steps, 2 numba threads, workqueue layer), i.e. at most about 6,400 env steps/s; the env's
Python work per vector step is now a few tenths of a millisecond (sensor-noise draws, one per
sub-env generator, are the largest part).
"""

from __future__ import annotations

import argparse
import os

import gymnasium as gym
from gymnasium.utils.performance import benchmark_step, benchmark_vector_step

import drill_env  # noqa: F401  (registers DrillString-v0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="duration of each benchmark, s")
    ap.add_argument("--num-envs", type=int, default=64)
    args = ap.parse_args()
    print(f"cores: {os.cpu_count()}")
    env = gym.make("DrillString-v0")
    env.reset(seed=0)
    env.step(env.action_space.sample())  # compile / warm caches outside the timing
    sps = benchmark_step(env, target_duration=args.seconds, seed=0)
    print(f"single env (gymnasium.make, 1 s interval = {env.unwrapped.config.substeps} steps of the kernel): {sps:,.0f} steps/s (target >= 1,000)")
    env.close()
    for mode in ("surface", "downhole"):
        venv = gym.make_vec(
            "DrillString-v0", num_envs=args.num_envs, vectorization_mode="vector_entry_point", observation_mode=mode
        )
        vsps = benchmark_vector_step(venv, target_duration=args.seconds, seed=0)
        print(f"vector env ({args.num_envs} scenarios, {mode}): {vsps:,.0f} env steps/s (target >= 10,000)")
        venv.close()


if __name__ == "__main__":
    main()
