"""drill_env: a two-DOF drill-string vibration model (stick-slip and bit bounce) as a
Gymnasium environment.

Physics: :func:`simulate` runs the model of docs/model.md; metrics in :mod:`drill_env.metrics`.
"""

from .envs import DrillStringEnv, DrillStringVectorEnv, RecordTrajectory, register_envs
from .metrics import (
    Summary,
    bounce_area,
    max_negative_displacement,
    mechanical_specific_energy,
    rate_of_penetration,
    spectral_peak_frequency,
    stick_slip_frequency,
    stick_slip_severity,
    stuck_fraction,
    summarize,
)
from .params import ModelParams, MudParams, OperatingPoint, RockBitParams, StringParams, TopDriveParams
from .pipes import PIPE_NAMES, TABLE8
from .simulator import DEFAULT_DT_S, BatchSimulator, SimulationError, Trajectory, simulate, steady_state

register_envs()

__version__ = "0.1.0"

__all__ = [
    "BatchSimulator",
    "DEFAULT_DT_S",
    "DrillStringEnv",
    "DrillStringVectorEnv",
    "ModelParams",
    "MudParams",
    "OperatingPoint",
    "PIPE_NAMES",
    "RecordTrajectory",
    "RockBitParams",
    "SimulationError",
    "StringParams",
    "Summary",
    "TABLE8",
    "TopDriveParams",
    "Trajectory",
    "bounce_area",
    "max_negative_displacement",
    "mechanical_specific_energy",
    "rate_of_penetration",
    "register_envs",
    "simulate",
    "spectral_peak_frequency",
    "steady_state",
    "stick_slip_frequency",
    "stick_slip_severity",
    "stuck_fraction",
    "summarize",
]
