"""Stable-Baselines3 agents behind the common policy interface.

A trained run directory (written by ``train.py``) holds ``model.zip``, ``vecnormalize.pkl``
(observation statistics, if the run normalised observations) and ``config.yml``.
:class:`SB3Policy` loads them and acts deterministically, normalising observations with the
saved statistics (``training=False``; rewards are never normalised at evaluation).
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from drill_env.envs.config import EnvConfig

__all__ = ["ALGOS", "SB3Policy", "algo_class"]

ALGOS = ("ppo", "sac", "td3", "a2c", "ddpg")
"""Algorithms ``train.py`` offers (SB3 names, lower case)."""


def algo_class(algo: str) -> Any:
    """The SB3 class for ``algo`` (imports SB3 lazily: it is an optional dependency)."""
    import stable_baselines3 as sb3

    table = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3, "a2c": sb3.A2C, "ddpg": sb3.DDPG}
    if algo not in table:
        raise ValueError(f"algo must be one of {list(ALGOS)}, got {algo!r}")
    return table[algo]


class SB3Policy:
    """A trained SB3 model as a policy.

    Args:
        model: an SB3 model (``predict(obs, deterministic=True)``).
        obs_rms: ``RunningMeanStd`` of observations from ``VecNormalize`` (or None).
        clip_obs: VecNormalize's observation clip.
        epsilon: VecNormalize's epsilon.
        name: label in reports.
        env_kwargs: env keyword arguments the model was trained with (informational).
    """

    def __init__(self, model: Any, obs_rms: Any = None, clip_obs: float = 10.0, epsilon: float = 1e-8,
                 name: str = "sb3", env_kwargs: dict[str, Any] | None = None) -> None:
        self.model = model
        self.obs_rms = obs_rms
        self.clip_obs = float(clip_obs)
        self.epsilon = float(epsilon)
        self.name = name
        self.env_kwargs = dict(env_kwargs or {})
        self.description = "a trained Stable-Baselines3 model, deterministic actions."

    @classmethod
    def load(cls, run_dir: str | Path, name: str | None = None, best: bool = False) -> SB3Policy:
        """Load a ``train.py`` run directory (``best=True``: the EvalCallback's best model)."""
        run_dir = Path(run_dir)
        cfg_path = run_dir / "config.yml"
        if not cfg_path.is_file():
            raise ValueError(f"run_dir: {run_dir} has no config.yml (not a train.py run directory)")
        cfg = yaml.safe_load(cfg_path.read_text())
        algo = cfg["algo"]
        model_path = run_dir / ("best_model.zip" if best else "model.zip")
        if not model_path.is_file():
            raise ValueError(f"run_dir: {model_path} does not exist")
        model = algo_class(algo).load(str(model_path), device="cpu")
        obs_rms, clip_obs, eps = None, 10.0, 1e-8
        vn_path = run_dir / "vecnormalize.pkl"
        if vn_path.is_file():
            with vn_path.open("rb") as f:
                vn = pickle.load(f)  # VecNormalize pickles itself without its venv
            if getattr(vn, "norm_obs", False):
                obs_rms, clip_obs, eps = vn.obs_rms, vn.clip_obs, vn.epsilon
        return cls(model, obs_rms, clip_obs, eps, name=name or f"{algo}", env_kwargs=cfg.get("env_kwargs", {}))

    def reset(self, n_envs: int, config: EnvConfig) -> None:
        expected = self.model.observation_space.shape
        if expected is not None and len(expected) == 1:
            from drill_env.envs.core import OBSERVATION_FIELDS

            got = len(OBSERVATION_FIELDS[config.observation_mode])
            if got != expected[0]:
                raise ValueError(
                    f"{self.name}: trained on {expected[0]} observation fields, env has {got} "
                    f"(observation_mode={config.observation_mode!r})"
                )

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        if self.obs_rms is not None:
            obs = np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon), -self.clip_obs, self.clip_obs)
        action, _ = self.model.predict(obs.astype(np.float32), deterministic=True)
        return np.clip(np.asarray(action, dtype=np.float32).reshape(obs.shape[0], -1), -1.0, 1.0)


def batched_vec_env(n_envs: int, seed: int = 0, env_kwargs: dict[str, Any] | None = None) -> Any:
    """An SB3 ``VecEnv`` over the batched ``DrillString-v0`` vector env: all ``n_envs``
    scenarios step in ONE compiled call (instead of one call per env in ``DummyVecEnv``).

    SB3 semantics: a finished sub-env is reset within the same ``step_wait`` (its final
    observation in ``infos[i]["terminal_observation"]``, ``"TimeLimit.truncated"`` set on
    time-limit ends); wrap with ``VecMonitor`` for episode statistics.
    """
    import gymnasium as gym
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    import drill_env  # noqa: F401  (registers DrillString-v0)

    class _BatchedVecEnv(VecEnv):
        def __init__(self) -> None:
            self.venv = gym.make_vec("DrillString-v0", num_envs=n_envs, vectorization_mode="vector_entry_point",
                                     **(env_kwargs or {}))
            super().__init__(n_envs, self.venv.single_observation_space, self.venv.single_action_space)
            self._seed: int | None = seed
            self._actions: np.ndarray | None = None

        def reset(self) -> np.ndarray:
            obs, _ = self.venv.reset(seed=self._seed)
            self._seed = None
            return obs

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)

        def step_wait(self):
            obs, reward, term, trunc, _ = self.venv.step(self._actions)
            done = term | trunc
            infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
            if done.any():
                for i in np.flatnonzero(done):
                    infos[i]["terminal_observation"] = obs[i].copy()
                    infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                new_obs, _ = self.venv.reset(options={"reset_mask": done})
                obs = obs.copy()
                obs[done] = new_obs[done]
            return obs, reward.astype(np.float32), done, infos

        def close(self) -> None:
            self.venv.close()

        def seed(self, seed: int | None = None) -> list[int | None]:
            self._seed = seed
            return [None if seed is None else seed + i for i in range(self.num_envs)]

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            return [getattr(self.venv, attr_name)] * len(self._get_indices(indices))

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            setattr(self.venv, attr_name, value)

        def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list[Any]:
            return [getattr(self.venv, method_name)(*args, **kwargs)] * len(self._get_indices(indices))

        def env_is_wrapped(self, wrapper_class: Any, indices: Any = None) -> list[bool]:
            return [False] * len(self._get_indices(indices))

    return _BatchedVecEnv()
