"""The linearised delay equation of steady drilling (drill_env.linear_stability, docs/model.md
Sec. 10.1) against the kernel's own simulations and against analytic results."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import lambertw

from drill_env import BatchSimulator, ModelParams, OperatingPoint
from drill_env import linear_stability as LS
from drill_env.schema import R

RPM = 2 * math.pi / 60

# (length m, WOB N, table speed rad/s, recorded signal, fit window s)
CASES = {
    "axial-unstable": (6000.0, 70e3, 10 * RPM, "v", (12.0, 40.0)),
    "torsional-unstable": (6000.0, 70e3, 70 * RPM, "om", (20.0, 150.0)),
    "torsional-stable": (6000.0, 10e3, 70 * RPM, "om", (20.0, 150.0)),
}


def _flat(length_m: float) -> ModelParams:
    return ModelParams.paper(length_m).with_(profile_amplitude_m=0.0)


@pytest.fixture(scope="module")
def kicked_runs():
    """Records (every 2 steps) of kicked steady starts (1e-3 rad twist, flat rock), one batch."""
    names = list(CASES)
    params = [_flat(CASES[k][0]) for k in names]
    ops = [OperatingPoint(CASES[k][1], CASES[k][2]) for k in names]
    sim = BatchSimulator(params, ops, start="steady", perturb={"twist_rad": 1e-3})
    rec = sim.advance(int(round(150.0 / sim.dt_s)), rec_every=2)
    return {k: rec[i] for i, k in enumerate(names)}


def _measured(rec: np.ndarray, signal: str, om0: float, window: tuple[float, float]) -> tuple[float, float]:
    """Growth rate (1/s) of the envelope of the deviation from steady drilling, fitted on the
    local maxima of |x| while the flats stay fully mobilised (g = 1: the linear regime) and the
    deviation is small, and its frequency (Hz) from the upward zero crossings."""
    t = rec[:, R.T]
    x = rec[:, R.V] - rec[0, R.V] if signal == "v" else rec[:, R.OM] - om0
    small = np.abs(x) < (0.2 * rec[0, R.V] if signal == "v" else 0.05 * om0)
    lin = (rec[:, R.G] == 1.0) & small
    last = np.argmin(lin) if not lin.all() else len(t)  # first sample outside the linear regime
    sel = (t >= window[0]) & (t <= window[1]) & (np.arange(len(t)) < last)
    ts, xs = t[sel], x[sel]
    ax = np.abs(xs)
    k = np.flatnonzero((ax[1:-1] > ax[:-2]) & (ax[1:-1] >= ax[2:])) + 1
    slope = np.polyfit(ts[k], np.log(ax[k]), 1)[0]
    up = np.flatnonzero((xs[:-1] < 0) & (xs[1:] >= 0))
    tz = ts[up] - xs[up] * (ts[up + 1] - ts[up]) / (xs[up + 1] - xs[up])
    return float(slope), float((len(tz) - 1) / (tz[-1] - tz[0]))


@pytest.mark.parametrize("case", list(CASES))
def test_growth_rate_and_frequency_match_the_kicked_simulation(kicked_runs, case):
    """(a), (b): the spectral abscissa and the critical root's frequency against the envelope
    growth and the oscillation frequency of the kernel's own run from the kicked steady start:
    growth within 3 % of the predicted rate (and 0.001 1/s), frequency within 1 % (measured:
    0.4778 vs 0.4781 1/s, 1.214 vs 1.216 Hz; 0.0334 vs 0.0334; -0.0260 vs -0.0260 1/s)."""
    L, w, om, signal, window = CASES[case]
    s = LS.stability(_flat(L), OperatingPoint(w, om))
    rate, freq = _measured(kicked_runs[case], signal, om, window)
    assert rate == pytest.approx(s.growth_rate_1_s, rel=0.03, abs=1e-3)
    assert freq == pytest.approx(s.frequency_hz, rel=0.01)
    print(f"{case}: growth predicted {s.growth_rate_1_s:.4f} measured {rate:.4f} 1/s; "
          f"frequency predicted {s.frequency_hz:.4f} measured {freq:.4f} Hz")
    assert (s.growth_rate_1_s < 0) == (case == "torsional-stable")


def test_the_measured_rates_are_those_of_the_predicted_signs():
    """The three validation points span both signs and both branches."""
    a = LS.stability(_flat(6000), OperatingPoint(70e3, 10 * RPM))
    b = LS.stability(_flat(6000), OperatingPoint(70e3, 70 * RPM))
    c = LS.stability(_flat(6000), OperatingPoint(10e3, 70 * RPM))
    assert a.axial_growth_1_s == a.growth_rate_1_s > 0.3
    assert b.torsional_growth_1_s == b.growth_rate_1_s > 0.0
    assert c.growth_rate_1_s < 0.0 and c.torsional_growth_1_s == c.growth_rate_1_s


@pytest.mark.parametrize("length_m", [1000.0, 6000.0])
def test_without_the_delay_the_free_modes_are_recovered(length_m):
    """(c): with the delay removed the chip cannot respond (z(t) - z(t) = 0): the roots are the
    damped torsional pendulum w_n = sqrt(k_tor / I), zeta = c_tor / (2 sqrt(k_tor I)) and, with
    the hook held and c_a = c_d, the bit hanging on the string (tests/test_physics.py)."""
    p = _flat(length_m).with_(autodriller_time_s=1e9, axial_radiation_damping=False)
    dq = p.derived()
    roots = LS.characteristic_roots(LS.linearise(p, OperatingPoint(40e3, 60 * RPM), remove_delay=True))
    for k, m, c in ((dq.torsional_stiffness_n_m_rad, dq.torsional_inertia_kg_m2, dq.torsional_damping_n_m_s_rad),
                    (dq.axial_stiffness_n_m, dq.axial_mass_kg, dq.axial_damping_n_s_m)):
        wn = math.sqrt(k / m)
        zeta = c / (2 * math.sqrt(k * m))
        expected = complex(-zeta * wn, wn * math.sqrt(1 - zeta**2))
        assert np.min(np.abs(roots - expected)) < 1e-6 * wn
    # the contact relaxes at its own rate k_R / c_R
    kr, cr = p.rock.rock_stiffness_n_m, p.rock.rock_damping_n_s_m
    assert np.min(np.abs(roots + kr / cr)) < 1e-6 * kr / cr


def test_chebyshev_generator_finds_the_roots_of_a_scalar_delay_equation():
    """The discretisation and the Newton refinement on y' = -a y(t - tau), whose roots are
    W_k(-a tau) / tau (Lambert W): the rightmost pair to 1e-9."""
    from drill_env.simulator import steady_state

    a, tau = 2.0, 1.0
    p = _flat(3000)
    op = OperatingPoint(40e3, 30 * RPM)
    model = LS.LinearModel(np.zeros((1, 1)), np.array([[-a]]), tau, ("y",), 0, steady_state(p, op), op)
    roots = LS.characteristic_roots(model, n_roots=3)
    exact = sorted((complex(lambertw(-a * tau, k)) / tau for k in (0, 1, 2)), key=lambda z: -z.real)
    exact = [z for z in exact if z.imag >= 0]
    assert abs(roots[0] - exact[0]) < 1e-9
    # the generator itself, before the Newton refinement (spectral accuracy in the degree)
    raw = np.linalg.eigvals(LS._generator(model, 24))
    assert np.min(np.abs(raw - exact[0])) < 1e-8


def test_the_growth_rate_has_converged_in_the_discretisation():
    p = _flat(6000)
    op = OperatingPoint(70e3, 10 * RPM)
    ref = LS.stability(p, op, n_nodes=150).growth_rate_1_s
    assert LS.stability(p, op).growth_rate_1_s == pytest.approx(ref, abs=1e-8)


def test_below_the_wear_flat_threshold_there_is_no_cutting_and_no_linear_model():
    p = _flat(3000)
    w = 0.9 * p.rock.wear_flat_force_max_n
    s = LS.stability(p, OperatingPoint(w, 60 * RPM))
    assert s.regime == "no-cutting" and math.isnan(s.growth_rate_1_s) and not s.stable
    assert math.isnan(LS.critical_speed(p, w))
    with pytest.raises(ValueError, match="no cutting"):
        LS.linearise(p, OperatingPoint(w, 60 * RPM))


def test_critical_speed_brackets_the_sign_change():
    """At 6000 m, 10 kN the steady state is unstable below the critical speed (the regenerative
    axial chain) and stable above it; at 70 kN the torsional branch stays unstable to 150 rpm."""
    p = _flat(6000)
    c = LS.critical_speeds(p, 10e3)
    assert c["any"] is not None and 20 * RPM < c["any"] < 60 * RPM
    assert LS.stability(p, OperatingPoint(10e3, 0.95 * c["any"])).growth_rate_1_s > 0
    assert LS.stability(p, OperatingPoint(10e3, 1.05 * c["any"])).growth_rate_1_s < 0
    c70 = LS.critical_speeds(p, 70e3)
    assert c70["any"] is None and c70["torsional"] is None and c70["axial"] is not None


def test_pi_top_drive_linearisation_has_the_kernel_states_and_two_neutral_roots():
    p = _flat(4000).with_(mode="pi")
    m = LS.linearise(p, OperatingPoint(40e3, 60 * RPM))
    assert m.states == LS.PI_STATES and m.n_neutral == 2
    roots = LS.characteristic_roots(m)
    assert np.all(np.abs(roots) > 1e-6)


def test_bad_input_raises_one_line_value_errors():
    p = _flat(3000)
    for bad in (lambda: LS.stability(p, OperatingPoint(40e3, 0.0)),
                lambda: LS.linearise("p", OperatingPoint(40e3, 1.0)),
                lambda: LS.critical_speed(p, -1.0),
                lambda: LS.critical_speed(p, 40e3, mode="bogus"),
                lambda: LS.critical_speeds(p, 40e3, speeds_rad_s=[2.0, 1.0]),
                lambda: LS.characteristic_roots(LS.linearise(p, OperatingPoint(40e3, 3.0)), n_nodes=2),
                lambda: LS.linearise(p.with_(rock_contact_enabled=False), OperatingPoint(40e3, 3.0))):
        with pytest.raises(ValueError) as e:
            bad()
        assert "\n" not in str(e.value)
