"""Physical facts of the model: equilibria, analytic frequencies and damping, steady drilling."""

from __future__ import annotations

import math

import numpy as np
import pytest

import drill_env as de
from drill_env import ModelParams, OperatingPoint, simulate, steady_state


def _zero_crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times of upward zero crossings of y (linear interpolation)."""
    i = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    return t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])


def _peaks(y: np.ndarray) -> np.ndarray:
    i = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])) + 1
    return y[i]


def test_static_equilibrium_is_exact():
    """No rotation, flat rock: the bit rests at x_s = F0 / k_R with the bit force equal to the WOB."""
    p = ModelParams.paper(3000).with_(profile_amplitude_m=0.0)
    op = OperatingPoint(wob_n=25e3, table_speed_rad_s=0.0)
    tr = simulate(p, op, duration_s=20.0)
    xs = op.wob_n / p.rock.rock_stiffness_n_m
    assert np.allclose(tr.x_m, xs, rtol=0, atol=1e-12)
    assert np.allclose(tr.bit_force_n, op.wob_n, rtol=1e-9)
    assert np.all(tr.bit_speed_rad_s == 0.0)
    assert np.all(tr.stuck == 1.0)


def test_axial_perturbation_returns_to_static_equilibrium():
    p = ModelParams.paper(2000).with_(profile_amplitude_m=0.0)
    op = OperatingPoint(wob_n=40e3, table_speed_rad_s=0.0)
    tr = simulate(p, op, duration_s=30.0, perturb={"x_m": 5e-4})
    xs = op.wob_n / p.rock.rock_stiffness_n_m
    assert abs(tr.x_m[-1] - xs) < 1e-9
    assert abs(tr.x_m[0] - xs) > 1e-4


@pytest.mark.parametrize("length_m", [1000.0, 6000.0])
def test_free_torsional_oscillation_matches_analytic(length_m):
    """Torque on bit off, table held: a damped pendulum with w_n = sqrt(k/I), zeta = c / (2 sqrt(k I))."""
    p = ModelParams.paper(length_m).with_(bit_torque_enabled=False)
    dq = p.derived()
    tr = simulate(p, OperatingPoint(40e3, 0.0), duration_s=40.0 / dq.torsional_frequency_hz, sample_dt_s=0.002,
                  perturb={"twist_rad": 1.0})
    wn = math.sqrt(dq.torsional_stiffness_n_m_rad / dq.torsional_inertia_kg_m2)
    zeta = dq.torsional_damping_n_m_s_rad / (2 * math.sqrt(dq.torsional_stiffness_n_m_rad * dq.torsional_inertia_kg_m2))
    wd = wn * math.sqrt(1 - zeta**2)
    twist = tr.table_angle_rad - tr.phi_rad
    tz = _zero_crossings(tr.t_s, twist)
    period = np.diff(tz).mean()
    assert period == pytest.approx(2 * math.pi / wd, rel=2e-3)
    pk = _peaks(twist)
    decrement = np.log(pk[:-1] / pk[1:]).mean()
    zeta_measured = decrement / math.sqrt(4 * math.pi**2 + decrement**2)
    assert zeta_measured == pytest.approx(zeta, rel=0.03)


@pytest.mark.parametrize("length_m", [1000.0, 5000.0])
def test_free_axial_oscillation_matches_analytic(length_m):
    """No rotation, flat rock, contact kept: w_n = sqrt((k_d + k_R)/m_a), zeta = (c_d + c_R)/(2 sqrt(k m))."""
    p = ModelParams.paper(length_m).with_(profile_amplitude_m=0.0)
    dq = p.derived()
    k = dq.axial_stiffness_n_m + p.rock.rock_stiffness_n_m
    m = dq.axial_mass_kg
    c = p.string.axial_damping_n_s_m + p.rock.rock_damping_n_s_m
    wn = math.sqrt(k / m)
    zeta = c / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - zeta**2)
    op = OperatingPoint(40e3, 0.0)
    xs = op.wob_n / p.rock.rock_stiffness_n_m
    tr = simulate(p, op, duration_s=6 * 2 * math.pi / wd, sample_dt_s=0.001, perturb={"x_m": 2e-4})
    assert tr.bit_force_n.min() > 0  # contact is kept: the system is linear
    dev = tr.x_m - xs
    tz = _zero_crossings(tr.t_s, dev)
    assert np.diff(tz).mean() == pytest.approx(2 * math.pi / wd, rel=5e-3)
    pk = _peaks(dev)
    pk = pk[pk > 1e-3 * pk[0]]
    decrement = np.log(pk[:-1] / pk[1:]).mean()
    zeta_measured = decrement / math.sqrt(4 * math.pi**2 + decrement**2)
    assert zeta_measured == pytest.approx(zeta, rel=0.03)


def test_steady_drilling_is_an_equilibrium_with_analytic_rop_and_torque():
    """Flat rock, start in steady drilling: bit speed, torque on bit and ROP stay at the closed form."""
    p = ModelParams.paper(4000).with_(profile_amplitude_m=0.0)
    op = OperatingPoint(30e3, 2.0)
    ss = steady_state(p, op)
    tr = simulate(p, op, duration_s=60.0, start="steady")
    assert np.allclose(tr.bit_speed_rad_s, op.table_speed_rad_s, rtol=1e-9)
    assert np.allclose(tr.torque_on_bit_n_m, ss.torque_on_bit_n_m, rtol=1e-9)
    assert np.allclose(tr.bit_force_n, op.wob_n, rtol=1e-9)
    rop = de.rate_of_penetration(tr, transient_s=5.0)
    assert rop == pytest.approx(ss.rop_m_s * 3600.0, rel=1e-3)
    # RGD steady state: d0 = (F0 - w_f) / (a zeta eps) per revolution
    r = p.rock
    d0 = (op.wob_n - r.wear_flat_share * op.wob_n) / (r.bit_radius_m * r.cutting_force_ratio * r.specific_energy_pa)
    assert np.allclose(tr.depth_of_cut_m, d0, rtol=1e-9)


def test_delay_solver_returns_blade_period_in_steady_rotation():
    """Eq. 9 in steady rotation: t_n = 2 pi / (n Omega)."""
    for blades, om in [(4, math.pi), (3, 1.3), (6, 5.0)]:
        p = ModelParams.paper(3000).with_(profile_amplitude_m=0.0, blades=blades)
        tr = simulate(p, OperatingPoint(20e3, om), duration_s=30.0, start="steady")
        assert np.allclose(tr.delay_s[100:], 2 * math.pi / (blades * om), rtol=1e-6)


def test_delay_grows_during_stick():
    """While stuck the bit does not turn, so the time since the previous blade passed grows 1:1."""
    tr = simulate(ModelParams.paper(4000), OperatingPoint(40e3, math.pi / 3), duration_s=5.0)
    stuck = tr.stuck > 0.5
    assert stuck[:100].all()
    assert np.allclose(np.diff(tr.delay_s[:100]), tr.sample_dt_s, rtol=1e-6)


def test_hole_depth_never_decreases_and_bit_depth_is_hole_plus_x():
    tr = simulate(ModelParams.paper(1000), OperatingPoint(10e3, 2 * math.pi), duration_s=60.0)
    assert np.diff(tr.hole_depth_m).min() >= 0.0
    assert np.allclose(tr.bit_depth_m, tr.hole_depth_m + tr.x_m, rtol=0, atol=1e-12)


def test_profile_is_felt_only_through_contact():
    """Bit force is k_R <x - s0 sin(n_bit phi)>_+ plus contact damping: zero in lift-off, never negative."""
    tr = simulate(ModelParams.paper(4000), OperatingPoint(10e3, 1.5 * math.pi), duration_s=60.0)
    assert tr.bit_force_n.min() >= 0.0
    s0 = tr.profile_amplitude_m
    lifted = tr.x_m < -s0
    assert lifted.any()
    assert np.all(tr.bit_force_n[lifted] == 0.0)


def test_torsional_yield_and_impedance():
    dq = ModelParams.paper(4000, pipe="5 b").derived()
    # notes: T_y = 0.577 sigma_y J / (d_o / 2) ~ 128 kN m; Z = J sqrt(G rho) ~ 370 N m s/rad for 5 in / 4 in
    assert dq.torsional_yield_n_m == pytest.approx(128e3, rel=0.02)
    assert dq.torsional_impedance_n_m_s_rad == pytest.approx(370, rel=0.03)


def test_torsional_frequency_falls_as_one_over_length_roughly():
    f = [ModelParams.paper(L).derived().torsional_frequency_hz for L in (1000, 2000, 4000, 6000)]
    assert all(a > b for a, b in zip(f, f[1:]))
    assert ModelParams.paper(6000).derived().torsional_frequency_hz == pytest.approx(0.087, rel=0.02)


def test_stick_slip_from_rest_and_suppression_at_high_speed():
    """Table 4 conditions at 6000 m: stick-slip; the bit peaks above twice the table speed."""
    tr = simulate(ModelParams.paper(6000), OperatingPoint(40e3, math.pi), duration_s=300.0)
    s = de.summarize(tr)
    assert s.stuck_fraction > 0 and s.peak_bit_speed_ratio >= 2.0
    # the spectral peak is the stick-slip frequency or its harmonic
    ratio = s.spectral_frequency_hz / s.frequency_hz
    assert min(abs(ratio - k) for k in (1, 2, 3)) < 0.1


@pytest.mark.parametrize("length_m", [2000.0, 6000.0])
def test_soft_speed_top_drive_cures_the_stick_slip_of_a_stiff_one(length_m):
    """Soft-speed: a PI top drive tuned to the string's impedance absorbs the torsional wave;
    a stiff speed loop behaves as the paper's ideal rotary table (model notes Section 8)."""
    op = OperatingPoint(40e3, math.pi)
    base = ModelParams.paper(length_m)
    z = base.derived().torsional_impedance_n_m_s_rad
    ideal = de.summarize(simulate(base, op, duration_s=300.0))
    stiff = de.summarize(simulate(base.with_(mode="pi", kp_n_m_s=20 * z, ki_n_m=1e5), op, duration_s=300.0))
    soft = de.summarize(simulate(base.with_(mode="pi", kp_n_m_s=z), op, duration_s=300.0))
    assert ideal.stuck_fraction > 0.2 and stiff.stuck_fraction > 0.2
    assert stiff.frequency_hz == pytest.approx(ideal.frequency_hz, rel=0.02)
    assert soft.stuck_fraction == 0.0 and soft.ssi < 0.5
    assert soft.rop_m_h == pytest.approx(ideal.rop_m_h, rel=0.05)  # same mean speed and WOB: same ROP
