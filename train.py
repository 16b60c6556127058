"""Train a Stable-Baselines3 agent on DrillString-v0 (RL Baselines3 Zoo conventions).

    python train.py --algo ppo --env DrillString-v0 -n 30000 --seed 0 -f logs

Hyperparameters come from ``hyperparams/<algo>.yml`` (key: the env id), overridable with
``--hyperparams key:value ...``; env keywords with ``--env-kwargs key:value ...``.
A run writes ``<log-folder>/<algo>/<env>_<k>/``:

* ``model.zip`` (final model) and ``best_model.zip`` (best by the EvalCallback),
* ``vecnormalize.pkl`` (observation/reward statistics, saved beside the model),
* ``config.yml`` (algo, env, env_kwargs, hyperparameters, seed), ``evaluations.npz``,
* ``checkpoints/`` (CheckpointCallback), ``tb/`` (TensorBoard logs), ``monitor/`` (episode CSVs).

Evaluation during training uses ``VecNormalize(training=False, norm_reward=False)``.
Every file is written to a temporary name and renamed, so none is left half written.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

import drill_env  # noqa: F401  (registers DrillString-v0)
from agents.sb3 import ALGOS, algo_class, batched_vec_env
from drill_env.io import atomic_output, write_text_atomic

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
_META_KEYS = ("n_timesteps", "policy", "n_envs", "normalize", "noise_type", "noise_std")
VEC_ENVS = ("batched", "dummy", "subproc")


def parse_kv(items: list[str] | None, what: str) -> dict[str, Any]:
    """Parse ``key:value`` pairs; values are Python/YAML literals (numbers, strings, lists, dicts)."""
    out: dict[str, Any] = {}
    for item in items or []:
        if ":" not in item:
            raise ValueError(f"{what}: expected key:value, got {item!r}")
        key, raw = item.split(":", 1)
        try:
            value = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            value = yaml.safe_load(raw)
        out[key.strip()] = value
    return out


def load_hyperparams(algo: str, env_id: str, overrides: dict[str, Any]) -> dict[str, Any]:
    """Hyperparameters of ``algo`` for ``env_id`` from hyperparams/<algo>.yml plus overrides."""
    path = HYPERPARAMS_DIR / f"{algo}.yml"
    if not path.is_file():
        raise ValueError(f"algo: no hyperparameter file {path}")
    table = yaml.safe_load(path.read_text()) or {}
    key = env_id.split(":")[-1]
    if key not in table:
        raise ValueError(f"env: {path.name} has no entry for {key!r}; entries: {sorted(table)}")
    hp = dict(table[key])
    hp.update(overrides)
    return hp


def next_run_dir(log_folder: Path, algo: str, env_id: str) -> Path:
    """``<log_folder>/<algo>/<env>_<k>`` with the next free k (Zoo layout)."""
    base = log_folder / algo
    base.mkdir(parents=True, exist_ok=True)
    name = env_id.split(":")[-1]
    k = 1 + max([int(p.name.rsplit("_", 1)[1]) for p in base.glob(f"{name}_*") if p.name.rsplit("_", 1)[1].isdigit()] or [0])
    return base / f"{name}_{k}"


def save_model_atomic(model: Any, path: Path) -> None:
    """``model.save`` to a temporary zip beside ``path``, then rename onto it."""
    with atomic_output(path, suffix=".zip") as tmp:
        model.save(tmp)


def save_vecnormalize_atomic(venv: Any, path: Path) -> None:
    """``VecNormalize.save`` through a temporary file and a rename."""
    with atomic_output(path) as tmp:
        venv.save(tmp)


def make_envs(env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any], vec_env: str, monitor_dir: Path | None):
    """SB3 vectorised envs: ``batched`` (all envs in one compiled call), ``dummy`` (in process,
    one env at a time) or ``subproc`` (one process per env)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec-env must be one of {list(VEC_ENVS)}, got {vec_env!r}")
    if vec_env == "batched":
        if env_id.split(":")[-1] != "DrillString-v0":
            raise ValueError(f"vec-env 'batched' needs DrillString-v0, got {env_id!r}")
        filename = str(monitor_dir / "monitor.csv") if monitor_dir else None
        return VecMonitor(batched_vec_env(n_envs, seed, env_kwargs), filename=filename)
    # subprocess workers import nothing of ours: the module-qualified id registers the env there
    full_id = env_id if ":" in env_id else f"drill_env:{env_id}"
    cls = SubprocVecEnv if vec_env == "subproc" else DummyVecEnv
    return make_vec_env(full_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs, vec_env_cls=cls,
                        monitor_dir=str(monitor_dir) if monitor_dir else None)


def train(args: argparse.Namespace) -> Path:
    """Run one training; returns the run directory."""
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    if args.algo not in ALGOS:
        raise ValueError(f"algo must be one of {list(ALGOS)}, got {args.algo!r}")
    env_kwargs = parse_kv(args.env_kwargs, "env-kwargs")
    hp = load_hyperparams(args.algo, args.env, parse_kv(args.hyperparams, "hyperparams"))
    n_timesteps = int(args.n_timesteps if args.n_timesteps is not None else hp["n_timesteps"])
    if n_timesteps <= 0:
        raise ValueError(f"n-timesteps must be > 0, got {n_timesteps}")
    n_envs = int(args.n_envs if args.n_envs is not None else hp.get("n_envs", 1))
    normalize = bool(hp.get("normalize", True))
    policy = hp.get("policy", "MlpPolicy")
    algo_kwargs = {k: v for k, v in hp.items() if k not in _META_KEYS}

    set_random_seed(args.seed)
    run_dir = next_run_dir(Path(args.log_folder), args.algo, args.env)
    (run_dir / "monitor").mkdir(parents=True)
    config = {
        "algo": args.algo,
        "env": args.env,
        "env_kwargs": env_kwargs,
        "seed": args.seed,
        "n_timesteps": n_timesteps,
        "n_envs": n_envs,
        "normalize": normalize,
        "policy": policy,
        "hyperparams": algo_kwargs,
        "command": " ".join(sys.argv),
    }
    write_text_atomic(run_dir / "config.yml", yaml.safe_dump(config, sort_keys=False))

    venv = make_envs(args.env, n_envs, args.seed, env_kwargs, args.vec_env, run_dir / "monitor")
    # the eval env is wrapped like the training env (EvalCallback syncs VecNormalize through the wrappers)
    eval_env = make_envs(args.env, 1, args.seed + 10_000, env_kwargs, "batched" if args.vec_env == "batched" else "dummy", None)
    if normalize:
        venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=float(algo_kwargs.get("gamma", 0.99)))
        eval_env = VecNormalize(eval_env, norm_obs=True, norm_reward=False, training=False)
    if hp.get("noise_type") == "normal":
        n_act = venv.action_space.shape[0]
        algo_kwargs["action_noise"] = NormalActionNoise(np.zeros(n_act), float(hp.get("noise_std", 0.1)) * np.ones(n_act))

    tb = None if args.no_tensorboard else str(run_dir / "tb")
    model = algo_class(args.algo)(policy, venv, seed=args.seed, verbose=args.verbose, tensorboard_log=tb,
                                  device="cpu", **algo_kwargs)
    eval_freq = max(1, int(args.eval_freq) // n_envs)
    callbacks = [
        EvalCallback(eval_env, best_model_save_path=str(run_dir), log_path=str(run_dir), eval_freq=eval_freq,
                     n_eval_episodes=args.eval_episodes, deterministic=True, verbose=args.verbose),
        CheckpointCallback(save_freq=max(1, int(args.save_freq) // n_envs), save_path=str(run_dir / "checkpoints"),
                           name_prefix="model", save_vecnormalize=normalize),
    ]
    t0 = time.perf_counter()
    model.learn(total_timesteps=n_timesteps, callback=callbacks, progress_bar=args.progress)
    wall = time.perf_counter() - t0
    save_model_atomic(model, run_dir / "model.zip")
    if normalize:
        save_vecnormalize_atomic(venv, run_dir / "vecnormalize.pkl")
    summary = {"n_timesteps": n_timesteps, "wall_s": wall, "steps_per_s": n_timesteps / wall}
    write_text_atomic(run_dir / "train_summary.json", json.dumps(summary, indent=2))
    venv.close()
    eval_env.close()
    print(f"trained {args.algo} for {n_timesteps} steps in {wall:.1f} s ({n_timesteps / wall:.0f} steps/s): {run_dir}")
    return run_dir


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--algo", default="ppo", choices=ALGOS, help="RL algorithm (default ppo)")
    ap.add_argument("--env", default="DrillString-v0", help="Gymnasium env id (default DrillString-v0)")
    ap.add_argument("-n", "--n-timesteps", type=int, default=None, help="training steps (default: hyperparams file)")
    ap.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    ap.add_argument("-f", "--log-folder", default="logs", help="log folder (default logs)")
    ap.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: hyperparams file)")
    ap.add_argument("--vec-env", default="batched", choices=VEC_ENVS,
                    help="batched: every env in one compiled call (default); dummy / subproc: SB3's VecEnvs")
    ap.add_argument("--env-kwargs", nargs="*", help="env keywords as key:value (e.g. observation_mode:'downhole')")
    ap.add_argument("--hyperparams", nargs="*", help="hyperparameter overrides as key:value (e.g. learning_rate:1e-4)")
    ap.add_argument("--eval-freq", type=int, default=5000, help="evaluate every this many steps (default 5000)")
    ap.add_argument("--eval-episodes", type=int, default=3, help="episodes per evaluation (default 3)")
    ap.add_argument("--save-freq", type=int, default=10000, help="checkpoint every this many steps (default 10000)")
    ap.add_argument("--no-tensorboard", action="store_true", help="do not write TensorBoard logs")
    ap.add_argument("--progress", action="store_true", help="show SB3's progress bar")
    ap.add_argument("-v", "--verbose", type=int, default=0, help="SB3 verbosity (default 0)")
    return ap


def main(argv: list[str] | None = None) -> Path:
    args = build_parser().parse_args(argv)
    try:
        return train(args)
    except ValueError as e:
        raise SystemExit(f"train.py: error: {e}") from None


if __name__ == "__main__":
    main()
