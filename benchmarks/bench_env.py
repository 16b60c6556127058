"""Speed of DrillString-v0: env steps per second (prints figures; not a test).

    .venv/bin/python benchmarks/bench_env.py [--seconds 5] [--busy]

* one env through ``gymnasium.make`` (all default wrappers), random actions, 1 s interval;
* the vector env (``make_vec``, vector_entry_point) with 64 scenarios, one compiled call per step;
* where a vector step's time goes: the compiled kernel on numba's threads and on one thread,
  and the env's own Python work;
* where a single env step's time goes: the compiled kernel and the rest (Python).
Targets: >= 1,000 steps/s (single) and >= 10,000 env steps/s (vector, 64) on 2 cores; Python
<= 50 % of a single env step at the default interval.

``--busy`` runs the same figures with one busy-loop process per core (``os.cpu_count()``), as on a
machine where training or another job runs, and writes ``bench_env_busy.out.txt`` instead of
``bench_env.out.txt``.

Measured figures: docs/speed.md (one copy).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
from collections.abc import Iterator

import gymnasium as gym
import numba
import numpy as np
from _common import cores_busy, recorded  # noqa: E402  (benchmarks/ is the script's folder)
from gymnasium.utils.performance import benchmark_step, benchmark_vector_step

import drill_env  # noqa: F401  (registers DrillString-v0)
from drill_env import simulator


@contextlib.contextmanager
def kernel_timed(name: str) -> Iterator[list[float]]:
    """Replace the kernel entry point ``simulator.K.<name>`` by a wrapper that adds each call's wall
    time (s) to the yielded one-element list; restored on exit."""
    kern = getattr(simulator.K, name)
    spent = [0.0]

    def timed(*a):
        t = time.perf_counter()
        kern(*a)
        spent[0] += time.perf_counter() - t

    setattr(simulator.K, name, timed)
    try:
        yield spent
    finally:
        setattr(simulator.K, name, kern)


def vector_step_split(num_envs: int, steps: int, threads: int) -> tuple[float, float]:
    """(kernel, rest) milliseconds per vector step with ``threads`` numba threads: random
    actions, the kernel call timed inside the env's step."""
    old = numba.get_num_threads()
    numba.set_num_threads(threads)
    venv = gym.make_vec("DrillString-v0", num_envs=num_envs, vectorization_mode="vector_entry_point")
    try:
        venv.reset(seed=0)
        rng = np.random.default_rng(0)
        acts = rng.uniform(-1, 1, (steps + 5, num_envs, venv.single_action_space.shape[0])).astype(np.float32)
        for a in acts[:5]:
            venv.step(a)
        with kernel_timed("advance_batch") as spent:
            t0 = time.perf_counter()
            for a in acts[5:]:
                venv.step(a)
            total = time.perf_counter() - t0
    finally:
        numba.set_num_threads(old)
        venv.close()
    return spent[0] / steps * 1e3, (total - spent[0]) / steps * 1e3


def single_step_split(steps: int) -> tuple[float, float]:
    """(kernel, rest) microseconds per step of one env through ``gymnasium.make`` at the default
    interval: random actions, the serial kernel's call timed inside the env's step (resets
    between episodes are not counted)."""
    env = gym.make("DrillString-v0")
    try:
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        acts = rng.uniform(-1, 1, (steps + 20, env.action_space.shape[0])).astype(np.float32)
        for a in acts[:20]:
            if any(env.step(a)[2:4]):
                env.reset()
        total = 0.0
        with kernel_timed("advance_batch_serial") as spent:
            for a in acts[20:]:
                t0 = time.perf_counter()
                out = env.step(a)
                total += time.perf_counter() - t0
                if out[2] or out[3]:
                    env.reset()
    finally:
        env.close()
    return spent[0] / steps * 1e6, (total - spent[0]) / steps * 1e6


def main(args: argparse.Namespace) -> None:
    with cores_busy(args.busy):
        measure(args)


def measure(args: argparse.Namespace) -> None:
    """Print every figure of the module docstring."""
    print(
        f"cores: {os.cpu_count()}"
        + (f", {os.cpu_count()} busy-loop processes beside" if args.busy else ", no other work started")
    )
    env = gym.make("DrillString-v0")
    env.reset(seed=0)
    env.step(env.action_space.sample())  # compile / warm caches outside the timing
    sps = benchmark_step(env, target_duration=args.seconds, seed=0)
    print(
        f"single env (gymnasium.make, 1 s interval = {env.unwrapped.config.substeps} steps of the kernel): {sps:,.0f} steps/s (target >= 1,000)"
    )
    env.close()
    k_us, py_us = single_step_split(2000)
    print(
        f"single env step split (2,000 steps): kernel {k_us:.0f} us, Python {py_us:.0f} us"
        f" ({100 * py_us / (k_us + py_us):.0f} % of a step; target <= 50 %)"
    )
    for mode in ("surface", "downhole"):
        venv = gym.make_vec(
            "DrillString-v0", num_envs=args.num_envs, vectorization_mode="vector_entry_point", observation_mode=mode
        )
        vsps = benchmark_vector_step(venv, target_duration=args.seconds, seed=0)
        print(f"vector env ({args.num_envs} scenarios, {mode}): {vsps:,.0f} env steps/s (target >= 10,000)")
        venv.close()
    n_thr = numba.config.NUMBA_NUM_THREADS
    k_n, py_n = vector_step_split(args.num_envs, 100, n_thr)
    k_1, _ = vector_step_split(args.num_envs, 100, 1)
    print(
        f"vector step split (surface, 100 steps): kernel {k_n:.2f} ms on {n_thr} threads ({k_1:.2f} ms on 1:"
        f" speed-up {k_1 / k_n:.2f}), env's own Python work {py_n:.2f} ms"
    )


def parse(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="duration of each benchmark, s")
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--busy", action="store_true", help="one busy-loop process per core during the timing")
    return ap.parse_args(argv)


if __name__ == "__main__":
    cli = parse(sys.argv[1:])
    with recorded(__file__.replace(".py", "_busy.py") if cli.busy else __file__):
        main(cli)
