"""Classical controllers (agents/controllers.py) on hand-made observations."""

from __future__ import annotations

import numpy as np
import pytest

import drill_env


def test_startup_rule_spins_light_then_loads_and_backs_off_on_stick_slip():
    """Unit test on hand-made observations: light bit until the ROP shows cutting and the torque
    is calm for settle_steps intervals, then the drilling setpoints; back to light on a swing."""
    from agents import StartupRule, obs_index
    from agents.base import SetpointMap
    from drill_env.envs.config import EnvConfig

    cfg = EnvConfig()
    rule = StartupRule(settle_steps=2)
    rule.reset(1, cfg)
    m = SetpointMap.from_config(cfg)
    obs = np.zeros((1, len(drill_env.envs.OBSERVATION_FIELDS["surface"])), dtype=np.float32)

    def step(swing: float, rop: float, t: float) -> tuple[float, float]:
        o = obs.copy()
        o[0, obs_index("surface", "surface_torque_mean")] = 1.0
        o[0, obs_index("surface", "surface_torque_peak")] = 1.0 + swing
        o[0, obs_index("surface", "surface_torque_min")] = 1.0 - swing
        o[0, obs_index("surface", "rop")] = rop
        o[0, obs_index("surface", "time_fraction")] = t
        speed, wob = m.to_setpoints(rule.act(o))
        return float(speed[0]), float(wob[0])

    assert step(0.0, 0.0, 0.0) == pytest.approx(rule.spin)
    assert step(0.1, 0.5, 0.1) == pytest.approx(rule.spin)  # calm 1 of 2
    assert step(0.1, 0.5, 0.2) == pytest.approx(rule.drill)  # calm 2 of 2: load the bit
    assert step(0.1, 0.5, 0.3) == pytest.approx(rule.drill)
    assert step(0.9, 0.5, 0.4) == pytest.approx(rule.spin)  # stick-slip: light bit again


def test_soft_torque_speed_command_is_base_minus_gain_times_high_passed_torque():
    """By value on hand-made observations: speed = base - k x (T - m) / 1 kN m, m the running mean
    m <- m + (T - m) / filter_steps of the earlier intervals (restarted at T on a new episode),
    WOB fixed, speed clipped to the action box; the torque is read from the named field."""
    from agents import SoftTorque, obs_index
    from agents.base import SetpointMap
    from drill_env.envs.config import EnvConfig
    from drill_env.envs.core import TORQUE_SCALE_N_M

    cfg = EnvConfig()
    base, wob, k, tau = 4.0, 55e3, 0.8, 4.0
    rule = SoftTorque(base, wob, k, tau)
    rule.reset(2, cfg)
    m = SetpointMap.from_config(cfg)
    i_t, i_time = obs_index("surface", "surface_torque_mean"), obs_index("surface", "time_fraction")
    n_obs = len(drill_env.envs.OBSERVATION_FIELDS["surface"])
    lo, hi = cfg.table_speed_range_rad_s

    def step(torques_n_m, t):
        o = np.zeros((2, n_obs), dtype=np.float32)
        o[:, i_t] = np.asarray(torques_n_m) / TORQUE_SCALE_N_M
        o[:, i_time] = t
        o[:, obs_index("surface", "surface_torque_peak")] = 9.0  # other fields do not matter
        speed, w = m.to_setpoints(rule.act(o))
        np.testing.assert_allclose(w, wob, rtol=1e-6)
        return speed, o[:, i_t].astype(float) * TORQUE_SCALE_N_M

    speed, t0 = step([8000.0, 12000.0], 0.0)
    np.testing.assert_allclose(speed, base, rtol=1e-6)  # new episode: the mean starts at T
    mean = t0.copy()
    for j, tq in enumerate(([9000.0, 11000.0], [10500.0, 12000.0], [7000.0, 14000.0], [8000.0, 30000.0])):
        speed, t = step(tq, 0.1 * (j + 1))
        want = np.clip(base - k * (t - mean) / 1e3, lo, hi)
        np.testing.assert_allclose(speed, want, rtol=1e-5)
        mean = mean + (t - mean) / tau
    assert speed[1] == pytest.approx(lo, rel=1e-6)  # a big torque rise: down to the box's bottom
    speed, _ = step([5000.0, 5000.0], 0.0)  # a new episode again restarts the mean
    np.testing.assert_allclose(speed, base, rtol=1e-6)
    with pytest.raises(ValueError):
        SoftTorque(gain_rad_s_per_kn_m=-1.0)
    with pytest.raises(ValueError):
        SoftTorque(filter_steps=0.5)
