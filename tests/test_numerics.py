"""Numerics: convergence under step halving, determinism, chunking, batching, blow-up handling."""

from __future__ import annotations

import math

import numpy as np
import pytest

import drill_env as de
from drill_env import BatchSimulator, ModelParams, OperatingPoint, SimulationError, simulate
from drill_env import kernel as K

# Regular stick-slip limit cycles (every cycle sticks; onset intervals vary < 1 %). At low table
# speed the stick-slip is irregular (driven by axial chatter) and its finite-time statistics do
# not converge pointwise with the step (docs/model.md Sec. 10).
STICK_SLIP_CASES = [
    pytest.param(2000.0, 70e3, math.pi, 200.0, id="2000m-70kN-pi"),
    pytest.param(4000.0, 55e3, math.pi, 200.0, id="4000m-55kN-pi"),
]
# The paper's Table 3 case and a Table 7 case: bounded profile-driven axial motion.
BOUNCE_CASES = [
    pytest.param(4000.0, 10e3, 1.5 * math.pi, 100.0, id="table3"),
    pytest.param(1000.0, 10e3, 4 * math.pi / 3, 100.0, id="table7-4pi3"),
]


def _run(L, F, W, dur, dt):
    return de.summarize(simulate(ModelParams.paper(L), OperatingPoint(F, W), duration_s=dur, dt_s=dt))


@pytest.mark.parametrize("L,F,W,dur", STICK_SLIP_CASES)
def test_step_halving_converges_stick_slip(L, F, W, dur):
    """Default step vs half and a tenth of it: stick-slip frequency and SSI within 1 %."""
    ref = _run(L, F, W, dur, de.DEFAULT_DT_S)
    assert ref.frequency_hz > 0
    for dt in (de.DEFAULT_DT_S / 2, de.DEFAULT_DT_S / 10):
        s = _run(L, F, W, dur, dt)
        assert s.frequency_hz == pytest.approx(ref.frequency_hz, rel=0.01)
        assert s.ssi == pytest.approx(ref.ssi, rel=0.01)


@pytest.mark.parametrize("L,F,W,dur", BOUNCE_CASES)
def test_step_halving_converges_bounce(L, F, W, dur):
    """Default step vs half and a tenth of it: bounce area within 5 %, largest negative x within 1 %."""
    ref = _run(L, F, W, dur, de.DEFAULT_DT_S)
    assert ref.bounce_area_m_s > 0
    for dt in (de.DEFAULT_DT_S / 2, de.DEFAULT_DT_S / 10):
        s = _run(L, F, W, dur, dt)
        assert s.bounce_area_m_s == pytest.approx(ref.bounce_area_m_s, rel=0.05)
        assert s.max_negative_displacement_m == pytest.approx(ref.max_negative_displacement_m, rel=0.01)


def test_determinism_bitwise():
    a = simulate(ModelParams.paper(3000), OperatingPoint(30e3, 2.0), duration_s=50.0)
    b = simulate(ModelParams.paper(3000), OperatingPoint(30e3, 2.0), duration_s=50.0)
    for name in ("x_m", "bit_speed_rad_s", "torque_on_bit_n_m", "hole_depth_m", "delay_s"):
        assert np.array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize("wob_n,speed_rad_s,n_steps,chunk", [
    pytest.param(40e3, math.pi / 3, 20000, 1000, id="table2-chunks-of-1000"),
    pytest.param(40e3, math.pi / 3, 4000, 1, id="table2-single-steps"),
    pytest.param(10e3, 1.5 * math.pi, 4000, 1, id="table3-bounce-single-steps"),
])
def test_chunked_advance_equals_one_call(wob_n, speed_rad_s, n_steps, chunk):
    """Advancing in chunks keeps state and history: identical to one long call. Within a call
    the kernel carries the state in locals and reuses a step's end contact for the next step's
    start; a call recomputes both from the arrays, so single-step calls check that reuse."""
    p, op = ModelParams.paper(4000), OperatingPoint(wob_n, speed_rad_s)
    one = BatchSimulator([p], [op])
    rec1 = one.advance(n_steps, rec_every=10 if chunk >= 10 else 1)
    many = BatchSimulator([p], [op])
    recs = [many.advance(chunk, rec_every=10 if chunk >= 10 else 1) for _ in range(n_steps // chunk)]
    rec2 = np.concatenate(recs, axis=1)
    assert np.array_equal(rec1[..., 1:], rec2[..., 1:])  # time itself accumulates in a different order
    assert np.allclose(rec1[..., K.R.T], rec2[..., K.R.T], rtol=1e-12)
    assert np.array_equal(one.state[:, 1:], many.state[:, 1:])


def test_batch_equals_single_runs():
    cases = [
        (ModelParams.paper(1000), OperatingPoint(10e3, 2 * math.pi)),
        (ModelParams.paper(6000, pipe="6 5/8 b"), OperatingPoint(70e3, math.pi)),
        (ModelParams.paper(3000, pipe="4 1/2 a"), OperatingPoint(40e3, math.pi / 3)),
    ]
    batch = BatchSimulator([c[0] for c in cases], [c[1] for c in cases])
    rec = batch.advance(30000, rec_every=10)
    for b, (p, op) in enumerate(cases):
        single = BatchSimulator([p], [op])
        r = single.advance(30000, rec_every=10)
        assert np.array_equal(rec[b], r[0])


def test_stats_match_records():
    """Interval statistics accumulated in the kernel agree with the full-rate record."""
    sim = BatchSimulator([ModelParams.paper(4000)], [OperatingPoint(10e3, 1.5 * math.pi)])
    rec = sim.advance(round(60.0 / sim.dt_s), rec_every=1)[0]
    st = sim.stats[0]
    dt = sim.dt_s
    assert st[K.ST.TIME] == pytest.approx(60.0)
    assert st[K.ST.X_MIN] == rec[:, K.R.X].min()
    assert st[K.ST.OM_MAX] == rec[:, K.R.OM].max()
    assert st[K.ST.OM_INT] == pytest.approx(rec[:, K.R.OM].sum() * dt, rel=1e-12)
    s0 = 1e-3
    area = np.maximum(0.0, -s0 - rec[:, K.R.X]).sum() * dt
    assert st[K.ST.BOUNCE_AREA] == pytest.approx(area, rel=1e-12)
    assert st[K.ST.STUCK_TIME] == pytest.approx(rec[:, K.R.STUCK].sum() * dt, rel=1e-12)
    assert st[K.ST.SURF_END] == rec[-1, K.R.SURF]


def test_blow_up_raises_simulation_error_not_nan():
    """An unstable step (contact far too stiff for dt) is reported, never returned as NaN."""
    p = ModelParams.paper(1000).with_(rock_stiffness_n_m=1e12, rock_damping_n_s_m=1.0)
    with pytest.raises(SimulationError, match="dt_s"):
        simulate(p, OperatingPoint(40e3, math.pi), duration_s=5.0, dt_s=0.01)
    sim = BatchSimulator([p, ModelParams.paper(1000)], [OperatingPoint(40e3, math.pi)] * 2, dt_s=0.01)
    sim.advance(500, raise_on_error=False)
    assert sim.errors()[0] != 0 and sim.errors()[1] == 0
    assert np.all(np.isfinite(sim.state[1]))


def test_reset_scenario_matches_fresh_simulator():
    p2, op2 = ModelParams.paper(5000), OperatingPoint(20e3, 3.0)
    sim = BatchSimulator([ModelParams.paper(1000)] * 2, [OperatingPoint(40e3, 2.0)] * 2)
    sim.advance(5000)
    sim.reset_scenario(1, p2, op2)
    r = sim.advance(5000, rec_every=5)
    fresh = BatchSimulator([p2], [op2]).advance(5000, rec_every=5)
    assert np.array_equal(r[1][:, 1:], fresh[0][:, 1:])


def test_contact_sub_steps_resolve_an_impact():
    """A bit dropped 3 mm onto flat rock (no rotation): the peak contact force at dt = 1 ms
    matches a 0.1 ms run to 1e-6, because the step in which the contact closes is redone in
    kernel.N_SUB sub-steps (with N_SUB = 1 the error is 5e-6)."""
    from drill_env.schema import ST

    p = ModelParams.paper(1000).with_(profile_amplitude_m=0.0)
    op = OperatingPoint(40e3, 0.0)
    peaks = []
    for dt in (1e-3, 1e-4):
        sim = BatchSimulator([p], [op], dt_s=dt, perturb={"x_m": -3e-3})
        sim.advance(int(round(1.0 / dt)))
        peaks.append(sim.stats[0, ST.F_MAX])
    assert peaks[0] > op.wob_n
    assert peaks[0] == pytest.approx(peaks[1], rel=1e-6)


def test_onset_count_is_the_kernel_definition_and_merges_creeping_resticks():
    """ST.ONSETS (kernel) equals the records' stick_onset_times at full rate, and the hysteresis
    (ONSET_ARM_FRACTION) merges the re-sticks of a creeping bit: without it, the axial chatter of
    a short string at 10 rpm gives more than twice as many rising edges of ``stuck``."""
    p, op = ModelParams.paper(1000), OperatingPoint(40e3, math.pi / 3)
    sim = BatchSimulator([p], [op])
    rec = sim.advance(round(100.0 / sim.dt_s), rec_every=1)
    traj = de.Trajectory.from_records(rec[0], p, op, sim.dt_s, sim.dt_s)
    counted = de.metrics.stick_onset_times(traj, transient_s=0.0)
    assert sim.stats[0, K.ST.ONSETS] == counted.size > 20
    stuck = traj.stuck > 0.5
    edges = int(np.sum(stuck[1:] & ~stuck[:-1]))
    assert edges > 2 * counted.size


def test_counted_onsets_converge_with_the_step_where_rising_edges_do_not():
    """Onsets per second of the chatter case at the default step and half of it: within 15 %
    (rising edges of ``stuck`` alone differ by about 2x between these steps)."""
    p, op = ModelParams.paper(1000), OperatingPoint(40e3, math.pi / 3)
    rates = []
    for dt in (de.DEFAULT_DT_S, de.DEFAULT_DT_S / 2):
        sim = BatchSimulator([p], [op], dt_s=dt)
        sim.advance(round(50.0 / dt))
        sim.advance(round(250.0 / dt))
        rates.append(sim.stats[0, K.ST.ONSETS] / sim.stats[0, K.ST.TIME])
    assert rates[1] == pytest.approx(rates[0], rel=0.15)
