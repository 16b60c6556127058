"""The observation table (envs/observations.py) and the lean step, against straightforward references.

The env assembles observations from one declarative table, vectorised per kind, draws the
sensor noise of all sub-envs into one array, skips masks when nothing failed and enters rock
layers from the reset's parameters. Each of these is checked here bit for bit against the
plain formulation (each entry on its own, one noise draw per sub-env, nan_to_num per reward
term, parameters rebuilt from the scenario), on short rollouts of the vector env.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import drill_env  # noqa: F401
from drill_env import kernel as K
from drill_env.envs import OBS, OBSERVATION_FIELDS, OBSERVATIONS, EnvConfig, obs_index
from drill_env.envs.core import SENSOR_NOISE, observation_fields, sensor_noise_std
from drill_env.envs.observations import (
    AGE_SCALE_S,
    FORCE_SCALE_N,
    LENGTH_SCALE_M,
    OBS_BOUND,
    TORQUE_SCALE_N_M,
    TWO_PI,
    observation_names,
    observation_table_markdown,
)
from drill_env.envs.reward import interval_stats, reward_contributions, reward_terms
from drill_env.simulator import pack_params

DOC = Path(__file__).resolve().parents[1] / "docs" / "env.md"


def test_docs_observation_tables_are_the_table():
    doc = DOC.read_text()
    for mode in ("surface", "downhole"):
        assert observation_table_markdown(mode) in doc, (
            f"regenerate docs/env.md's {mode} observation table: observations.observation_table_markdown({mode!r})")


@pytest.mark.parametrize("mode", ["surface", "downhole", "downhole_ideal"])
@pytest.mark.parametrize("action_mode", ["setpoints", "tuning"])
def test_spaces_names_and_indices_come_from_the_table(mode, action_mode):
    cfg = EnvConfig(observation_mode=mode, action_mode=action_mode)
    names = observation_names(mode, action_mode)
    env = gym.make("DrillString-v0", observation_mode=mode, action_mode=action_mode)
    assert env.observation_space.shape == (len(names),)
    assert [n for n, _ in observation_fields(cfg)] == list(names)
    if action_mode == "setpoints":
        assert [n for n, _ in OBSERVATION_FIELDS[mode]] == list(names)
    else:
        assert names[-1] == "prev_tuning_action"
    for i, n in enumerate(names):
        assert obs_index(mode, n, action_mode) == i
        if n != "prev_tuning_action":
            assert getattr(OBS, n.upper()) == i
    std = sensor_noise_std(cfg)
    for i, n in enumerate(names):
        row = next(o for o in OBSERVATIONS if o.name == n)
        assert (std[i] > 0) == bool(row.noise)
    env.close()


def _reference_downhole(st: np.ndarray, s0: np.ndarray) -> np.ndarray:
    """Downhole block, each entry on its own (the formulation before the table)."""
    t = np.maximum(st[:, K.ST.TIME], 1e-12)
    om_mean = st[:, K.ST.OM_INT] / t
    return np.stack([
        om_mean / TWO_PI,
        np.sqrt(np.maximum(0.0, st[:, K.ST.OM_SQ] / t - om_mean**2)) / TWO_PI,
        st[:, K.ST.OM_MIN] / TWO_PI,
        st[:, K.ST.OM_MAX] / TWO_PI,
        st[:, K.ST.STUCK_TIME] / t,
        st[:, K.ST.ONSETS],
        st[:, K.ST.X_MIN] / s0,
        st[:, K.ST.X_MAX] / s0,
        st[:, K.ST.BOUNCE_AREA] / (s0 * t),
        st[:, K.ST.F_INT] / t / FORCE_SCALE_N,
        st[:, K.ST.F_MIN] / FORCE_SCALE_N,
        st[:, K.ST.F_MAX] / FORCE_SCALE_N,
        st[:, K.ST.TB_INT] / t / TORQUE_SCALE_N_M,
    ], axis=1)


def _reference_observe(b, st: np.ndarray, rngs: list | None, cast: bool = True) -> np.ndarray:
    """Observations of every sub-env of DrillBatch ``b``, each entry on its own, noise drawn per
    sub-env from ``rngs`` (copies of the env's generators taken before the step)."""
    cfg = b.cfg
    t = np.maximum(st[:, K.ST.TIME], 1e-12)
    ts_mean = st[:, K.ST.TS_INT] / t
    obs = np.stack([
        st[:, K.ST.OMRT_INT] / t / TWO_PI,
        ts_mean / TORQUE_SCALE_N_M,
        np.sqrt(np.maximum(0.0, st[:, K.ST.TS_SQ] / t - ts_mean**2)) / TORQUE_SCALE_N_M,
        st[:, K.ST.TS_MAX] / TORQUE_SCALE_N_M,
        st[:, K.ST.TS_MIN] / TORQUE_SCALE_N_M,
        st[:, K.ST.FS_INT] / t / FORCE_SCALE_N,
        (st[:, K.ST.SURF_END] - st[:, K.ST.SURF_START]) / t * 3600.0 / cfg.rop_ref_m_h,
        st[:, K.ST.SURF_ENERGY] / t / cfg.power_ref_w,
        b.prev_action[:, 0],
        b.prev_action[:, 1],
        b.length_m / LENGTH_SCALE_M,
        b.steps / b.max_steps,
    ], axis=1)
    if b.downhole:
        age = (b.steps - b._dh_step) * cfg.control_interval_s / AGE_SCALE_S
        dh = _reference_downhole(st, b.s0) if not b.telemetry else b._dh_held
        obs = np.concatenate([obs, dh, age[:, None]], axis=1)
    if b.action_dim == 3:
        obs = np.concatenate([obs, b.prev_action[:, 2:3]], axis=1)
    std = sensor_noise_std(cfg)
    noisy = np.flatnonzero(std > 0)
    if rngs is not None and noisy.size:
        for j in range(b.n):
            obs[j, noisy] += std[noisy] * rngs[j].standard_normal(noisy.size)
    obs = np.nan_to_num(obs, nan=0.0, posinf=OBS_BOUND, neginf=-OBS_BOUND)
    obs = np.clip(obs, -OBS_BOUND, OBS_BOUND)
    return obs.astype(np.float32) if cast else obs


@pytest.mark.parametrize("kw", [
    {"observation_mode": "surface"},
    {"observation_mode": "downhole_ideal", "action_mode": "tuning"},
    {"observation_mode": "downhole", "sensor_noise": False, "top_drive_mode": "ideal"},
])
def test_vector_observations_equal_the_entry_by_entry_reference(kw):
    n = 12
    venv = gym.make_vec("DrillString-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw)
    u = venv.unwrapped
    b = u._batch
    venv.reset(seed=3, options={"start": "steady"})
    rng = np.random.default_rng(0)
    for _ in range(25):
        if u._autoreset.any():  # keep every sub-env live, so each observation is a step's
            venv.reset(options={"reset_mask": u._autoreset.copy()})
        rngs = [copy.deepcopy(u._rng(i)) for i in range(n)]
        a = rng.uniform(-1.2, 1.2, venv.action_space.shape).astype(np.float32)
        obs, *_ = venv.step(a)
        ref = _reference_observe(b, b.sim.stats, rngs if b.cfg.sensor_noise else None)
        assert obs.tobytes() == ref.tobytes()
        for i in range(n):  # the noise took the same draws from each generator
            assert u._rng(i).bit_generator.state == rngs[i].bit_generator.state
    # rock layers were entered from the reset's parameters: the same as rebuilt from the scenario
    for i in range(n):
        s = b.scenarios[i]
        k = int(b.layer[i])
        p = s.params(b.cfg) if k == 0 else s.params(b.cfg, specific_energy_pa=s.formation[k - 1][1],
                                                      friction_mu=s.formation[k - 1][2])
        assert b.sim.params[i] == p
        keep = np.ones(K.N_PARAMS, bool)
        if b.action_dim == 3:  # the tuning action sets the speed-loop gains itself
            keep[[K.P.TDKP, K.P.TDKI]] = False
        assert b.sim.p[i][keep].tobytes() == pack_params(p)[keep].tobytes()
    venv.close()


def test_formation_changes_are_entered_and_match_rebuilt_parameters():
    n = 8
    venv = gym.make_vec("DrillString-v0", num_envs=n, vectorization_mode="vector_entry_point",
                        scenario_ranges={"formation_change_mean_s": 3.0}, episode_s=30.0)
    u = venv.unwrapped
    b = u._batch
    venv.reset(seed=11)
    for _ in range(12):
        venv.step(np.zeros((n, 2), np.float32))
        for i in range(n):
            s = b.scenarios[i]
            k = int(b.layer[i])
            t = b.steps[i] * b.cfg.control_interval_s
            # the layer in force is the last whose change time has come (at the start of the step)
            assert k == sum(1 for ch in s.formation if ch[0] <= t - b.cfg.control_interval_s + 1e-9)
            p = s.params(b.cfg) if k == 0 else s.params(b.cfg, specific_energy_pa=s.formation[k - 1][1],
                                                          friction_mu=s.formation[k - 1][2])
            assert b.sim.p[i].tobytes() == pack_params(p).tobytes()
            assert b.eps[i] == p.rock.specific_energy_pa
    assert b.layer.max() > 0
    venv.close()


def test_observations_are_nan_free_and_clipped_as_nan_to_num():
    n = 8
    venv = gym.make_vec("DrillString-v0", num_envs=n, vectorization_mode="vector_entry_point", sensor_noise=False,
                        observation_mode="downhole_ideal", action_mode="tuning")
    venv.reset(seed=0)
    venv.step(np.zeros((n, 3), np.float32))
    b = venv.unwrapped._batch
    # made-up statistics: every entry non-trivial (bounce, onsets, extremes), some not finite
    rng = np.random.default_rng(5)
    st = b.sim.stats * rng.uniform(0.5, 1.5, b.sim.stats.shape)
    st[:, K.ST.BOUNCE_AREA] = rng.uniform(0.0, 1e-3, n)
    st[:, K.ST.ONSETS] = rng.integers(0, 3, n)
    st[:, K.ST.X_MIN] = -rng.uniform(0.0, 3e-3, n)
    st[0, K.ST.TS_INT] = math.nan
    st[1, K.ST.TS_MAX] = math.inf
    st[2, K.ST.OM_MIN] = -math.inf
    st[3, K.ST.TIME] = 0.0  # a zero-length interval: huge means, clipped
    b._update_telemetry(st)  # as a step does (the ideal link holds this interval's values)
    got = b._observe(st, slice(None), np.zeros(n, bool))
    assert got.tobytes() == _reference_observe(b, st, None).tobytes()
    # also before the cast to float32 (which would hide a different order of the same operations)
    assert b._observe64(st, slice(None), np.zeros(n, bool)).tobytes() == _reference_observe(b, st, None, cast=False).tobytes()
    assert np.all(np.isfinite(got)) and np.all(np.abs(got) <= OBS_BOUND)
    assert np.all(got[4:, OBS.BOUNCE] > 0)
    venv.close()


def _reference_reward_terms(stats, cfg):
    """The per-term formulation: nan_to_num, the error mask and the weight on each term."""
    err = np.asarray(stats["error"], dtype=float) != 0
    w = cfg.reward_weights
    out = {}
    for k, v in reward_contributions(stats, cfg).items():
        v = np.nan_to_num(np.asarray(v, dtype=float), nan=0.0, posinf=0.0, neginf=0.0)
        if k != "failure":
            v = np.where(err, 0.0, v)
        out[k] = (w[k] if k == "rop" else -w[k]) * v
    return out


def test_reward_terms_equal_the_per_term_reference_with_nan_and_errors():
    cfg = EnvConfig(reward_weights={"wear": 3.0, "bounce": 0.5})
    venv = gym.make_vec("DrillString-v0", num_envs=16, vectorization_mode="vector_entry_point")
    venv.reset(seed=1)
    venv.step(np.zeros((16, 2), np.float32))
    b = venv.unwrapped._batch
    st = b.sim.stats.copy()
    st[0, K.ST.TIME] = math.nan
    st[1, K.ST.F_INT] = math.inf
    st[2, K.ST.BIT_ENERGY] = -math.inf
    st[3, K.ST.SURF_END] = st[3, K.ST.SURF_START]  # nothing drilled
    err = np.zeros(16)
    err[[0, 4]] = 1.0
    stats = interval_stats(st, {
        "s0_m": b.s0, "bit_radius_m": b.bit_radius, "eps_pa": b.eps, "yield_n_m": b.yield_n_m,
        "effort_sq": np.linspace(0, 2, 16), "action_dim": np.full(16, 2.0), "error": err, "terminated": err,
    })
    got = reward_terms(stats, cfg)
    ref = _reference_reward_terms(stats, cfg)
    assert list(got) == list(ref)
    assert not all(np.all(np.isfinite(v)) for v in reward_contributions(stats, cfg).values())  # NaN / inf exercised
    for k in ref:
        assert got[k].tobytes() == ref[k].tobytes(), k
    venv.close()


def test_sensor_noise_levels_come_from_the_table():
    cfg = EnvConfig()
    std = sensor_noise_std(cfg)
    assert std[OBS.TABLE_SPEED] == SENSOR_NOISE["table_speed"][0] / TWO_PI
    assert std[OBS.SURFACE_TORQUE_MEAN] == std[OBS.SURFACE_TORQUE_MIN] == SENSOR_NOISE["surface_torque"][0] / TORQUE_SCALE_N_M
    assert std[OBS.WOB] == SENSOR_NOISE["wob"][0] / FORCE_SCALE_N
    assert std[OBS.ROP] == SENSOR_NOISE["rop"][0] / cfg.rop_ref_m_h
    assert std[OBS.SURFACE_POWER] == SENSOR_NOISE["surface_power"][0] / cfg.power_ref_w
    assert np.all(std[OBS.PREV_TABLE_SPEED_ACTION:] == 0.0)


@pytest.mark.parametrize("kw", [{}, {"top_drive_mode": "soft"}, {"top_drive_mode": "ideal"}, {"action_mode": "tuning"}])
def test_scenario_params_and_dict_equal_the_plain_construction(kw):
    """Scenario.params builds each parameter group once: the same as the paper's parameters
    with the scenario's changes (ModelParams.with_); as_dict is dataclasses.asdict's content."""
    from dataclasses import asdict

    from drill_env.envs.config import sample_scenario, speed_loop_gains
    from drill_env.params import ModelParams

    cfg = EnvConfig(**kw)
    rng = np.random.default_rng(2)
    for _ in range(6):
        s = sample_scenario(rng, cfg)
        for eps, mu in ((None, None), (55e6, 0.45)):
            base = ModelParams.paper(s.length_m, s.pipe)
            extra = {}
            if cfg.top_drive_mode != "ideal":
                kp, ki = speed_loop_gains(cfg.top_drive_mode, base.derived().torsional_impedance_n_m_s_rad)
                extra = {"kp_n_m_s": kp, "ki_n_m": ki, "max_power_w": cfg.top_drive_power_w}
            ref = base.with_(**dict(s.model), specific_energy_pa=s.specific_energy_pa if eps is None else eps,
                             friction_mu=s.friction_mu if mu is None else mu,
                             mode="ideal" if cfg.top_drive_mode == "ideal" else "pi",
                             max_acceleration_rad_s2=cfg.max_acceleration_rad_s2, wob_rate_n_s=cfg.wob_rate_n_s, **extra)
            assert s.params(cfg, specific_energy_pa=eps, friction_mu=mu) == ref
        d = asdict(s)
        ref_d = {k: v for k, v in d.items() if k not in ("model", "formation")}
        ref_d["formation_changes"] = len(s.formation)
        ref_d = {**ref_d, **dict(s.model)}
        got = s.as_dict()
        assert got == ref_d and list(got) == list(ref_d)


def test_one_row_adds_an_observation(monkeypatch):
    """Adding an entry is one row of the table: space, vector and names follow."""
    from drill_env.envs import observations as O

    row = O.Obs("liftoff_fraction", "surface", "mean", ("LIFTOFF_TIME",), "", 1.0, "[0, 1]",
                "fraction of the interval without bit-rock contact")
    k = max(i for i, o in enumerate(O.OBSERVATIONS) if o.group == "surface") + 1
    monkeypatch.setattr(O, "OBSERVATIONS", O.OBSERVATIONS[:k] + (row,) + O.OBSERVATIONS[k:])
    venv = gym.make_vec("DrillString-v0", num_envs=3, vectorization_mode="vector_entry_point",
                        observation_mode="downhole_ideal", sensor_noise=False)
    assert venv.single_observation_space.shape == (27,)
    venv.reset(seed=0)
    obs, *_ = venv.step(np.zeros((3, 2), np.float32))
    st = venv.unwrapped._batch.sim.stats
    t = np.maximum(st[:, K.ST.TIME], 1e-12)
    j = obs_index("downhole_ideal", "liftoff_fraction")
    assert j == k
    assert obs[:, j].tobytes() == (st[:, K.ST.LIFTOFF_TIME] / t).astype(np.float32).tobytes()
    assert "liftoff_fraction" in observation_table_markdown("surface")
    venv.close()
