"""One policy interface for heuristics, classical controllers and SB3 agents.

A policy maps a batch of ``DrillString-v0`` observations to a batch of actions in [-1, 1]:
``act(obs[n, obs_dim]) -> actions[n, 2]``. It is reset at the start of every evaluation
with the number of parallel environments and the env configuration, so that policies that
think in physical units (rad/s, N) can map them to actions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from drill_env.envs.config import EnvConfig
from drill_env.envs.core import OBSERVATION_FIELDS

__all__ = ["Policy", "SetpointMap", "obs_index"]


@runtime_checkable
class Policy(Protocol):
    """What every agent offers (heuristic, controller or learned)."""

    name: str

    def reset(self, n_envs: int, config: EnvConfig) -> None:
        """Start of an evaluation over ``n_envs`` parallel scenarios with this env configuration."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions (n, 2) in [-1, 1] for observations (n, obs_dim)."""


@dataclass(frozen=True)
class SetpointMap:
    """Linear map between physical setpoints and ``DrillString-v0`` actions (as the env maps them).

    Attributes:
        table_speed_range_rad_s: setpoints at action -1 and +1, rad/s.
        wob_range_n: setpoints at action -1 and +1, N.
    """

    table_speed_range_rad_s: tuple[float, float]
    wob_range_n: tuple[float, float]

    @classmethod
    def from_config(cls, config: EnvConfig) -> SetpointMap:
        return cls(tuple(config.table_speed_range_rad_s), tuple(config.wob_range_n))

    def to_action(self, table_speed_rad_s: np.ndarray | float, wob_n: np.ndarray | float) -> np.ndarray:
        """Setpoints (rad/s, N) to actions, clipped to [-1, 1]; shape (..., 2)."""
        lo_w, hi_w = self.table_speed_range_rad_s
        lo_f, hi_f = self.wob_range_n
        a0 = 2.0 * (np.asarray(table_speed_rad_s, dtype=float) - lo_w) / (hi_w - lo_w) - 1.0
        a1 = 2.0 * (np.asarray(wob_n, dtype=float) - lo_f) / (hi_f - lo_f) - 1.0
        return np.clip(np.stack(np.broadcast_arrays(a0, a1), axis=-1), -1.0, 1.0).astype(np.float32)

    def to_setpoints(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Actions (..., 2) to (table speed rad/s, WOB N)."""
        a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        lo_w, hi_w = self.table_speed_range_rad_s
        lo_f, hi_f = self.wob_range_n
        return lo_w + (a[..., 0] + 1) * 0.5 * (hi_w - lo_w), lo_f + (a[..., 1] + 1) * 0.5 * (hi_f - lo_f)


def obs_index(observation_mode: str, name: str) -> int:
    """Index of observation field ``name`` in the given mode (see docs/env.md)."""
    names = [f for f, _ in OBSERVATION_FIELDS[observation_mode]]
    if name not in names:
        raise ValueError(f"observation field {name!r} is not in mode {observation_mode!r}; fields: {names}")
    return names.index(name)
