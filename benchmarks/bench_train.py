"""Training speed (PPO steps/s) for thread settings, idle and with every core busy (prints; not a test).

    .venv/bin/python benchmarks/bench_train.py [--steps 3000] [--settings default pinned library]

Each setting runs in a fresh interpreter (thread settings must precede numba's and torch's
OpenMP start-up), training PPO with the project's hyperparameters (hyperparams/ppo.yml: 4
batched envs, n_steps 256, 10 epochs, 64x64 MLP) for ``--steps`` steps after a warm-up; only
``learn()`` is timed. "busy" starts one busy-loop process per core (``os.cpu_count()``) before
the run and stops them after it.

Settings:

* ``default``: the project's (agents.threads): ``OMP_WAIT_POLICY=PASSIVE``, torch 1 thread,
  numba one thread per core;
* ``pinned``: ``NUMBA_NUM_THREADS=1`` and torch 1 thread (OpenMP wait policy unset: spinning);
* ``library``: nothing chosen (torch and numba defaults: both pools spin), the old behaviour.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

from _common import cores_busy  # noqa: E402  (benchmarks/ is the script's folder)

SETTINGS: dict[str, dict[str, str]] = {
    "default": {"DRILL_TORCH_THREADS": "1"},
    "pinned": {"NUMBA_NUM_THREADS": "1", "DRILL_TORCH_THREADS": "1", "OMP_WAIT_POLICY": ""},
    "library": {"DRILL_TORCH_THREADS": "0", "OMP_WAIT_POLICY": ""},
}
"""Environment of each setting's interpreter (an empty value: the variable is removed)."""


def child(steps: int) -> None:
    """Train in this interpreter and print one JSON line (steps/s and the threads in use)."""
    if os.environ.get("OMP_WAIT_POLICY", None) is None and os.environ.get("BENCH_CONFIGURE", "1") == "1":
        from agents.threads import configure_threads

        configure_threads()
    from agents.threads import set_torch_threads, thread_report

    set_torch_threads()
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from agents.sb3 import BatchedVecEnv

    venv = VecNormalize(VecMonitor(BatchedVecEnv(4, {}, seed=0)), gamma=0.98)
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=128, n_epochs=10, gamma=0.98, gae_lambda=0.95,
                learning_rate=3e-4, policy_kwargs={"net_arch": [64, 64]}, seed=0, device="cpu")
    model.learn(1024)  # warm-up: numba compile / cache load, torch first calls
    t0 = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    wall = time.perf_counter() - t0
    print(json.dumps({"steps_per_s": steps / wall, "wall_s": wall, "threads": thread_report()}))


def run_setting(name: str, steps: int, busy: bool) -> dict:
    """One setting in a fresh interpreter, optionally with every core busy."""
    env = dict(os.environ)
    for k, v in SETTINGS[name].items():
        if v:
            env[k] = v
        else:
            env.pop(k, None)
    env["BENCH_CONFIGURE"] = "1" if name == "default" else "0"
    env["PYTHONPATH"] = os.pathsep.join([os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                         env.get("PYTHONPATH", "")])
    with cores_busy(busy):
        out = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", "--steps", str(steps)],
                             env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000, help="timed training steps per run (default 3000)")
    ap.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.steps)
        return
    print(f"PPO training steps/s, {args.steps} steps per run, {os.cpu_count()} cores ({os.uname().nodename})")
    for load in ("idle", "busy"):
        for name in args.settings:
            r = run_setting(name, args.steps, busy=load == "busy")
            print(f"{load:4s}  {name:8s} {r['steps_per_s']:8.0f} steps/s  ({r['wall_s']:.1f} s; {r['threads']})", flush=True)


if __name__ == "__main__":
    main()
