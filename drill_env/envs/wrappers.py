"""Wrappers for ``DrillString-v0``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from .. import kernel as K
from ..simulator import Trajectory

__all__ = ["RecordTrajectory"]


class RecordTrajectory(gym.Wrapper):
    """Record the full-resolution trajectory of each episode as a :class:`drill_env.Trajectory`.

    The physics core writes a record every ``round(sample_dt_s / dt_s)`` integration steps
    (inside the compiled loop); the wrapper concatenates the records of every step of the
    episode. ``trajectory`` is the episode in progress (or the one that just ended), so the
    :mod:`drill_env.metrics` functions and plots apply unchanged::

        env = RecordTrajectory(gymnasium.make("DrillString-v0"), sample_dt_s=0.01)
        env.reset(seed=0, options=PAPER_CASES["table2"])
        for _ in range(120):
            env.step(np.zeros(2, np.float32))
        f = drill_env.stick_slip_frequency(env.trajectory)

    Args:
        env: a ``DrillString-v0`` env (possibly wrapped).
        sample_dt_s: record interval, s (a whole number of integration steps).
    """

    def __init__(self, env: gym.Env, sample_dt_s: float = 0.01) -> None:
        super().__init__(env)
        base = env.unwrapped
        if not hasattr(base, "set_record_every"):
            raise ValueError(f"RecordTrajectory needs a DrillString-v0 env, got {type(base).__name__}")
        dt = base.config.dt_s
        every = int(round(float(sample_dt_s) / dt))
        if not np.isfinite(sample_dt_s) or every < 1 or every * dt > base.config.control_interval_s + 1e-12:
            raise ValueError(
                f"sample_dt_s must be in [dt_s = {dt:g}, control_interval_s = {base.config.control_interval_s:g}] s, got {sample_dt_s!r}"
            )
        self.sample_dt_s = every * dt
        self._every = every
        base.set_record_every(every)
        self._chunks: list[np.ndarray] = []
        self._params = None
        self._op = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        base = self.env.unwrapped
        base.set_record_every(self._every)
        self._chunks = []
        self._params = base.params
        self._op = base.scenario.op()
        return obs, info

    def step(self, action: Any):
        out = self.env.step(action)
        rec = self.env.unwrapped.last_records
        if rec is not None:
            self._chunks.append(rec.copy())
        return out

    @property
    def records(self) -> np.ndarray:
        """All records of the episode, shape (n, kernel.N_REC)."""
        return np.concatenate(self._chunks, axis=0) if self._chunks else np.zeros((0, K.N_REC))

    @property
    def trajectory(self) -> Trajectory:
        """The episode so far as a :class:`drill_env.Trajectory` (initial setpoints as ``op``)."""
        if self._params is None:
            raise RuntimeError("call reset() first")
        return Trajectory.from_records(self.records, self._params, self._op, self.env.unwrapped.config.dt_s, self.sample_dt_s)
