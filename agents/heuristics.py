"""The paper's rules of thumb (Section 7) and a driller's fixed setpoints, as policies.

The paper concludes that raising the table speed and the WOB suppresses both stick-slip and
bit bounce, and that the pipe model should be chosen (Section 6). Setpoint heuristics are
:class:`ConstantSetpoints`; the pipe choice is a property of the scenario, not an action, so
it is :func:`paper_pipe_choice` (used by evaluations as a scenario variant).
"""

from __future__ import annotations

import math

import numpy as np

from drill_env.envs.config import EnvConfig
from drill_env.pipes import PIPE_NAMES

from .base import SetpointMap

__all__ = ["ConstantSetpoints", "paper_heuristics", "paper_pipe_choice"]


class ConstantSetpoints:
    """Hold one table-speed and WOB setpoint for the whole episode.

    Args:
        table_speed_rad_s: rotary-table speed setpoint, rad/s (clipped to the env's range).
        wob_n: weight-on-bit setpoint, N (clipped to the env's range).
        name: label in reports.
    """

    def __init__(self, table_speed_rad_s: float, wob_n: float, name: str | None = None, description: str | None = None) -> None:
        if not (math.isfinite(table_speed_rad_s) and math.isfinite(wob_n)):
            raise ValueError("table_speed_rad_s and wob_n must be finite")
        self.table_speed_rad_s = float(table_speed_rad_s)
        self.wob_n = float(wob_n)
        self.name = name or f"constant({table_speed_rad_s:.2f} rad/s, {wob_n / 1e3:.0f} kN)"
        self.description = description or (
            f"holds {table_speed_rad_s:.3g} rad/s and {wob_n / 1e3:.0f} kN for the whole episode."
        )
        self._action: np.ndarray | None = None
        self._n = 0

    def reset(self, n_envs: int, config: EnvConfig) -> None:
        self._n = int(n_envs)
        self._action = SetpointMap.from_config(config).to_action(self.table_speed_rad_s, self.wob_n)

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self._action is None:
            raise RuntimeError(f"{self.name}: call reset(n_envs, config) before act()")
        return np.tile(self._action, (np.asarray(obs).shape[0], 1))


def paper_heuristics() -> list[ConstantSetpoints]:
    """The paper's operating points as fixed-setpoint policies.

    * ``nominal``: Table 4's operating point (pi rad/s, 40 kN), the paper's reference driller;
    * ``higher_rpm``: the top of the paper's speed range (7 pi/3 rad/s) at 40 kN (Sec. 5);
    * ``higher_wob``: the top of the paper's WOB range (70 kN) at pi rad/s (Sec. 6.1);
    * ``higher_rpm_and_wob``: both at the top, the paper's conclusion (Sec. 7).
    """
    return [
        ConstantSetpoints(math.pi, 40e3, "nominal", "Table 4's operating point, pi rad/s and 40 kN, held."),
        ConstantSetpoints(7 * math.pi / 3, 40e3, "higher_rpm", "the paper's top speed, 7 pi/3 rad/s, at 40 kN (Sec. 5)."),
        ConstantSetpoints(math.pi, 70e3, "higher_wob", "the paper's top WOB, 70 kN, at pi rad/s (Sec. 6.1)."),
        ConstantSetpoints(7 * math.pi / 3, 70e3, "higher_rpm_and_wob",
                          "both at the top, 7 pi/3 rad/s and 70 kN: the paper's conclusion (Sec. 7)."),
    ]


def paper_pipe_choice(objective: str) -> str:
    """The Table 8 pipe the paper recommends (Section 6).

    ``"stick_slip"``: the largest radial size, ordinary model ("6 5/8 a", Sec. 6.1: larger
    pipes and ordinary pipes lower the stick-slip frequency). ``"bounce"``: a middle,
    ordinary model ("5 1/2 a", Sec. 6.2: the middle models suppress bounce, ordinary pipe
    much more than upset).
    """
    choice = {"stick_slip": "6 5/8 a", "bounce": "5 1/2 a"}
    if objective not in choice:
        raise ValueError(f"objective must be one of {sorted(choice)}, got {objective!r}")
    assert choice[objective] in PIPE_NAMES
    return choice[objective]
