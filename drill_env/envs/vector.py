"""Batched ``DrillString-v0``: N scenarios stepped in ONE compiled call per ``step``.

``gymnasium.make_vec("DrillString-v0", num_envs=N, vectorization_mode="vector_entry_point")``
returns :class:`DrillStringVectorEnv`. Sub-env ``i`` is statistically and numerically the
same as a single ``DrillString-v0`` reset with seed ``seed + i``: same scenarios, same
observations, rewards and flags (the physics of each scenario is independent of the batch).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .config import EnvConfig, sample_scenario
from .core import OBS_BOUND, OBSERVATION_FIELDS, DrillBatch
from .drill_string import validate_actions

__all__ = ["DrillStringVectorEnv"]


def _with_masks(d: dict[str, Any], mask: np.ndarray) -> dict[str, Any]:
    """Gymnasium vector-info layout: every key gets a boolean mask ``_key`` (recursively)."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        out[k] = _with_masks(v, mask) if isinstance(v, dict) else v
        out[f"_{k}"] = mask.copy()
    return out


class DrillStringVectorEnv(VectorEnv):
    """N independent ``DrillString-v0`` scenarios advanced together (autoreset: NEXT_STEP).

    Spaces, reward, scenarios and keywords are those of
    :class:`~drill_env.envs.drill_string.DrillStringEnv` (see its docstring and docs/env.md),
    batched: actions (N, 2), observations (N, d), rewards / flags (N,). Info is a dict of
    arrays over the batch with the Gymnasium ``_key`` masks.

    Autoreset (``metadata["autoreset_mode"] = AutoresetMode.NEXT_STEP``): when sub-env i ends
    at step t (terminated or truncated; ``info["episode_summary"]`` set for i), step t + 1
    ignores its action, draws a new scenario from sub-env i's generator and returns the reset
    observation, reward 0 and both flags False (``info["scenario"]`` set for i).

    Seeding: ``reset(seed=s)`` seeds sub-env i with ``s + i`` (a list gives one seed each),
    as Gymnasium's ``SyncVectorEnv`` does. ``reset(options=...)`` applies the same scenario
    options to every sub-env; ``options["reset_mask"]`` (bool array) resets only those.

    Args:
        num_envs: number of scenarios N.
        max_episode_steps: step limit per episode (``make_vec`` passes the registration's
            180); the episode also ends after ``episode_s``.
        render_mode: only None (render a single env instead).
        **kwargs: the keywords of :class:`~drill_env.envs.config.EnvConfig`.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": [], "render_fps": 4}

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = None, render_mode: str | None = None, **kwargs: Any):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError(f"render_mode must be None for the vector env, got {render_mode!r}")
        self.render_mode = None
        self.config = EnvConfig.from_kwargs(**kwargs)
        self.num_envs = int(num_envs)
        d = len(OBSERVATION_FIELDS[self.config.observation_mode])
        self.single_observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (d,), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._batch = DrillBatch(self.config, self.num_envs)
        if max_episode_steps is not None:
            if isinstance(max_episode_steps, bool) or int(max_episode_steps) < 1:
                raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps!r}")
            self._batch.max_steps = min(self._batch.max_steps, int(max_episode_steps))
        self._rngs: list[np.random.Generator] | None = None
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def _seed_rngs(self, seed: int | list[int | None] | None) -> None:
        if seed is None:
            if self._rngs is None:
                self._rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
            return
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds: list[int | None] = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or a list of {self.num_envs} seeds, got {len(seeds)}")
        self._np_random, self._np_random_seed = seeding.np_random(seeds[0])
        old = self._rngs
        self._rngs = [
            seeding.np_random(s)[0] if s is not None or old is None else old[i] for i, s in enumerate(seeds)
        ]

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        self._seed_rngs(seed)
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None or self._batch.sim is None:
            idx = list(range(self.num_envs))
        else:
            mask = np.asarray(mask, dtype=bool)
            if mask.shape != (self.num_envs,):
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)")
            idx = [int(i) for i in np.flatnonzero(mask)]
        assert self._rngs is not None
        scenarios = [sample_scenario(self._rngs[i], self.config, options) for i in idx]
        obs_new = self._batch.reset(idx, scenarios)
        self._autoreset[idx] = False
        obs = self._last_obs if hasattr(self, "_last_obs") and len(idx) < self.num_envs else np.zeros(
            (self.num_envs, self.single_observation_space.shape[0]), np.float32
        )
        obs = obs.copy()
        obs[idx] = obs_new
        self._last_obs = obs
        m = np.zeros(self.num_envs, dtype=bool)
        m[idx] = True
        info: dict[str, Any] = {}
        for i, s in zip(idx, scenarios):
            info = self._add_info(info, {"scenario": s.as_dict()}, i)
        info["torsional_yield_n_m"] = self._batch.yield_n_m.copy()
        info["_torsional_yield_n_m"] = m
        return obs.copy(), info

    def step(self, actions: Any):
        if self._batch.sim is None:
            raise RuntimeError("call reset() before step()")
        a = validate_actions(actions, (self.num_envs, 2))
        resetting = self._autoreset.copy()
        obs, reward, terminated, truncated, raw = self._batch.step(a)
        done = terminated | truncated
        live = ~resetting
        info = _with_masks(raw, live)
        for i in np.flatnonzero(done & live):
            info = self._add_info(info, {"episode_summary": self._batch.episode_summary(int(i), str(raw["termination_reason"][i]))}, int(i))
        if np.any(resetting):
            idx = [int(i) for i in np.flatnonzero(resetting)]
            assert self._rngs is not None
            scenarios = [sample_scenario(self._rngs[i], self.config, None) for i in idx]
            obs[idx] = self._batch.reset(idx, scenarios)
            reward[idx] = 0.0
            terminated[idx] = False
            truncated[idx] = False
            for i, s in zip(idx, scenarios):
                info = self._add_info(info, {"scenario": s.as_dict()}, i)
        self._autoreset = (terminated | truncated) & live
        self._last_obs = obs
        return obs.copy(), reward, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        self._batch.sim = None
