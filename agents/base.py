"""One policy interface for heuristics, classical controllers and SB3 agents.

A policy maps a batch of ``DrillString-v0`` observations to a batch of actions in [-1, 1]:
``act(obs[n, obs_dim]) -> actions[n, 2]``. It is reset at the start of every evaluation
with the number of parallel environments and the env configuration, so that policies that
think in physical units (rad/s, N) can map them to actions. Every rollout starts one episode in
each of its ``n`` sub-envs right after ``reset`` and ends it before the next ``reset``
(:func:`agents.episodes.rollout`), so ``reset`` is also the episode start: a policy with memory
(:class:`agents.sb3.SB3Policy` of a recurrent model) clears its state there and carries it
from one ``act`` call to the next, row i of the batch being sub-env i's episode.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from drill_env.envs import observations
from drill_env.envs.config import EnvConfig
from drill_env.envs.core import action_to_setpoints, setpoints_to_action

__all__ = ["Policy", "SetpointMap", "obs_index"]


@runtime_checkable
class Policy(Protocol):
    """What every agent offers (heuristic, controller or learned)."""

    name: str

    def reset(self, n_envs: int, config: EnvConfig) -> None:
        """Start of an evaluation over ``n_envs`` parallel scenarios with this env configuration,
        and of one episode in each (a policy with memory forgets the previous episodes here)."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions (n, 2) in [-1, 1] for observations (n, obs_dim)."""


@dataclass(frozen=True)
class SetpointMap:
    """Physical setpoints <-> ``DrillString-v0`` actions, through the env's own map
    (:func:`drill_env.envs.core.action_to_setpoints`, the one copy of it).

    Attributes:
        config: the env configuration (its ``table_speed_range_rad_s``, ``wob_range_n``).
    """

    config: EnvConfig

    @classmethod
    def from_config(cls, config: EnvConfig) -> SetpointMap:
        return cls(config)

    def to_action(self, table_speed_rad_s: np.ndarray | float, wob_n: np.ndarray | float) -> np.ndarray:
        """Setpoints (rad/s, N) to actions, clipped to [-1, 1]; shape (..., 2)."""
        sp = np.stack(np.broadcast_arrays(np.asarray(table_speed_rad_s, dtype=float), np.asarray(wob_n, dtype=float)), axis=-1)
        return setpoints_to_action(sp, self.config).astype(np.float32)

    def to_setpoints(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Actions (..., 2) to (table speed rad/s, WOB N)."""
        sp = action_to_setpoints(action, self.config)
        return sp[..., 0], sp[..., 1]


def obs_index(observation_mode: str, name: str) -> int:
    """Index of observation field ``name`` in the given mode (the one table,
    ``drill_env.envs.observations.OBSERVATIONS``; docs/env.md). ``observations.OBS.<NAME>`` holds
    the same indices as constants (surface and downhole entries are at the same index in every
    mode that has them)."""
    return observations.obs_index(observation_mode, name)
