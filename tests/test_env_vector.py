"""DrillString-v0 vector env: batching, seeding, NEXT_STEP autoreset, equality with single envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import drill_env  # noqa: F401  (registers DrillString-v0)
from drill_env.envs import DrillStringEnv, DrillStringVectorEnv


def test_make_vec_returns_batched_env_with_spaces_and_metadata():
    env = gym.make_vec("DrillString-v0", num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(env.unwrapped, DrillStringVectorEnv)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert env.num_envs == 4
    assert env.single_action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    assert env.action_space.shape == (4, 2) and env.observation_space.shape == (4, 12)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert info["_scenario"].all() and len(info["scenario"]["length_m"]) == 4
    obs, r, te, tr, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
    assert r.shape == te.shape == tr.shape == (4,) and te.dtype == bool and tr.dtype == bool
    assert info["reward_terms"]["rop"].shape == (4,) and info["_reward_terms"].all()
    # the registration's step limit reaches the vector env
    assert env.unwrapped._batch.max_steps == 180
    env.close()


def test_vector_env_equals_n_single_envs_with_same_seeds_across_autoreset():
    n, seed, steps = 3, 40, 14
    kw = dict(episode_s=5.0, observation_mode="downhole")
    venv = DrillStringVectorEnv(num_envs=n, **kw)
    singles = [DrillStringEnv(**kw) for _ in range(n)]
    vobs, _ = venv.reset(seed=seed)
    sobs = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    np.testing.assert_array_equal(vobs, np.stack(sobs))
    rng = np.random.default_rng(0)
    pending = [False] * n
    for _ in range(steps):
        acts = rng.uniform(-1.2, 1.2, (n, 2))
        vobs, vr, vte, vtr, vinfo = venv.step(acts)
        for i, e in enumerate(singles):
            if pending[i]:  # NEXT_STEP: this step is the reset of sub-env i
                o, _ = e.reset()
                r, te, tr = 0.0, False, False
                assert vinfo["_scenario"][i]
                assert vinfo["scenario"]["length_m"][i] == e.scenario.length_m
            else:
                o, r, te, tr, info = e.step(acts[i])
                assert vinfo["reward_terms"]["stick_slip"][i] == info["reward_terms"]["stick_slip"]
            np.testing.assert_array_equal(vobs[i], o)
            assert vr[i] == r and vte[i] == te and vtr[i] == tr
            pending[i] = te or tr
    assert venv._batch.steps.max() <= 5


def test_vector_seeding_is_deterministic_and_per_env():
    def run(seed):
        env = DrillStringVectorEnv(num_envs=4, episode_s=6.0)
        o, info = env.reset(seed=seed)
        rng = np.random.default_rng(1)
        out = [o]
        for _ in range(8):
            out.append(env.step(rng.uniform(-1, 1, (4, 2)))[0])
        return np.array(out), list(info["scenario"]["length_m"])

    a, la = run(3)
    b, lb = run(3)
    c, lc = run(4)
    np.testing.assert_array_equal(a, b)
    assert la == lb and la != lc
    assert len(set(la)) == 4  # sub-envs draw different scenarios
    assert la[1:] == lc[:3]  # seed + i convention, as SyncVectorEnv


def test_autoreset_next_step_semantics():
    env = DrillStringVectorEnv(num_envs=2, episode_s=3.0)
    env.reset(seed=0)
    a = np.zeros((2, 2))
    for _ in range(2):
        _, _, te, tr, _ = env.step(a)
        assert not (te.any() or tr.any())
    obs, r, te, tr, info = env.step(a)
    assert tr.all() and not te.any()
    assert info["_episode_summary"].all() and (info["episode_summary"]["steps"] == 3).all()
    assert list(info["termination_reason"]) == ["time_limit", "time_limit"]
    obs, r, te, tr, info = env.step(np.full((2, 2), 0.7))
    assert (r == 0).all() and not (te.any() or tr.any())
    assert info["_scenario"].all() and not info["_reward_terms"].any()
    assert (obs[:, 11] == 0).all()  # time_fraction of a fresh episode
    # the next step is the first step of the new episodes
    obs, r, te, tr, info = env.step(a)
    assert info["_reward_terms"].all() and np.isclose(obs[:, 11], 1 / 3).all()


def test_vector_env_with_gymnasium_vector_wrappers():
    env = gym.make_vec("DrillString-v0", num_envs=3, vectorization_mode="vector_entry_point", episode_s=4.0)
    env = gym.wrappers.vector.RecordEpisodeStatistics(gym.wrappers.vector.NormalizeObservation(env))
    env.reset(seed=0)
    finished = 0
    for _ in range(10):
        _, _, te, tr, info = env.step(env.action_space.sample())
        if "episode" in info:
            finished += int(info["_episode"].sum())
            assert (info["episode"]["l"][info["_episode"]] == 4).all()
    assert finished >= 3


def test_reset_mask_resets_only_masked_envs():
    env = DrillStringVectorEnv(num_envs=3, episode_s=20.0)
    o0, i0 = env.reset(seed=0)
    for _ in range(3):
        o, *_ = env.step(np.zeros((3, 2)))
    o2, info = env.reset(options={"reset_mask": np.array([False, True, False])})
    assert list(info["_scenario"]) == [False, True, False]
    np.testing.assert_array_equal(o2[[0, 2]], o[[0, 2]])
    assert o2[1, 11] == 0.0 and env._batch.steps.tolist() == [3, 0, 3]


@pytest.mark.parametrize("bad", [np.zeros((3, 3)), np.zeros(2), np.full((3, 2), np.nan)])
def test_vector_bad_actions_raise(bad):
    env = DrillStringVectorEnv(num_envs=3)
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(bad)


def test_sb3_subproc_vec_env_spawn_workers():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env(
        "drill_env:DrillString-v0",
        n_envs=2,
        seed=0,
        vec_env_cls=SubprocVecEnv,
        vec_env_kwargs={"start_method": "spawn"},
        env_kwargs={"episode_s": 5.0},
    )
    try:
        obs = venv.reset()
        assert obs.shape == (2, 12)
        for _ in range(6):
            obs, r, done, infos = venv.step(np.zeros((2, 2), np.float32))
        assert np.isfinite(obs).all() and np.isfinite(r).all()
    finally:
        venv.close()
