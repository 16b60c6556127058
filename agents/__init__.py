"""Policies for DrillString-v0 behind one interface (:class:`agents.base.Policy`).

* :mod:`agents.heuristics`: the paper's rules of thumb (higher RPM, higher WOB, pipe choice);
* :mod:`agents.controllers`: classical rule-based control (stick-slip mitigation, start-up rule, soft-torque);
* :mod:`agents.sb3`: Stable-Baselines3 agents trained by ``train.py``.
"""

from .base import Policy, SetpointMap, obs_index
from .controllers import SoftTorque, StartupRule, StickSlipMitigation
from .heuristics import ConstantSetpoints, paper_heuristics, paper_pipe_choice

__all__ = [
    "ConstantSetpoints",
    "Policy",
    "SetpointMap",
    "SoftTorque",
    "StickSlipMitigation",
    "StartupRule",
    "obs_index",
    "paper_heuristics",
    "paper_pipe_choice",
]
