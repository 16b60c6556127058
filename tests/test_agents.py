"""Policies behind one interface; train.py writes a loadable run (Zoo layout, VecNormalize beside the model)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import drill_env  # noqa: F401
from agents import ConstantSetpoints, Policy, SetpointMap, StickSlipMitigation, paper_heuristics, paper_pipe_choice
from agents.sb3 import SB3Policy
from drill_env.pipes import PIPE_NAMES


def _env(**kw):
    return gym.make("DrillString-v0", **kw)


def test_setpoint_map_is_the_envs_action_map_and_invertible():
    env = _env()
    cfg = env.unwrapped.config
    m = SetpointMap.from_config(cfg)
    w, f = 2.5, 33e3
    a = m.to_action(w, f)
    w2, f2 = m.to_setpoints(a)
    assert w2 == pytest.approx(w, rel=1e-6) and f2 == pytest.approx(f, rel=1e-6)
    assert np.all(m.to_action(1e3, 1e9) == 1.0) and np.all(m.to_action(-1.0, -1.0) == -1.0)
    # the env applies exactly this map: hold the action and read back the applied setpoints
    env.reset(seed=0, options={"table_speed_rad_s": w, "wob_n": f, "start": "steady"})
    for _ in range(10):
        _, _, _, _, info = env.step(a)
    sim = env.unwrapped._batch.sim
    assert sim.setpoints[0, 0] == pytest.approx(w, rel=1e-5)
    assert sim.setpoints[0, 1] == pytest.approx(f, rel=1e-5)


def test_every_policy_satisfies_the_interface():
    cfg = _env().unwrapped.config
    pols = [*paper_heuristics(), StickSlipMitigation()]
    for p in pols:
        assert isinstance(p, Policy)
        p.reset(3, cfg)
        obs = np.zeros((3, _env().observation_space.shape[0]), dtype=np.float32)
        a = p.act(obs)
        assert a.shape == (3, 2) and a.dtype == np.float32
        assert np.all(np.abs(a) <= 1.0)
    names = [p.name for p in pols]
    assert len(set(names)) == len(names)


def test_constant_policy_requires_reset_and_finite_setpoints():
    with pytest.raises(ValueError):
        ConstantSetpoints(float("nan"), 40e3)
    with pytest.raises(RuntimeError, match="reset"):
        ConstantSetpoints(3.0, 40e3).act(np.zeros((1, 12)))


def test_stick_slip_mitigation_raises_speed_and_eases_wob_when_torque_swings():
    env = _env()
    cfg = env.unwrapped.config
    pol = StickSlipMitigation(start_table_speed_rad_s=math.pi, start_wob_n=40e3)
    pol.reset(1, cfg)
    obs, _ = env.reset(seed=0, options={"length_m": 6000.0, "pipe": "5 b", "table_speed_rad_s": math.pi,
                                         "wob_n": 40e3, "start": "rest"})
    speeds, wobs = [], []
    m = SetpointMap.from_config(cfg)
    for _ in range(60):
        a = pol.act(obs[None, :])
        w, f = m.to_setpoints(a[0])
        speeds.append(float(w))
        wobs.append(float(f))
        obs, *_ = env.step(a[0])
    assert max(speeds) > math.pi + 0.4  # it reacted to the stick-slip seen in the surface torque
    assert min(wobs) < 40e3


def test_paper_pipe_choice():
    assert paper_pipe_choice("stick_slip") in PIPE_NAMES and paper_pipe_choice("bounce") in PIPE_NAMES
    with pytest.raises(ValueError, match="objective"):
        paper_pipe_choice("speed")


def test_train_writes_a_loadable_run(tmp_path):
    import train

    run = train.main([
        "--algo", "ppo", "-n", "256", "--seed", "1", "-f", str(tmp_path), "--n-envs", "2",
        "--eval-freq", "256", "--eval-episodes", "1", "--save-freq", "256", "--no-tensorboard",
        "--env-kwargs", "episode_s:20.0",
        "--hyperparams", "n_steps:64", "batch_size:64", "n_epochs:1",
    ])
    for name in ("model.zip", "best_model.zip", "vecnormalize.pkl", "config.yml", "evaluations.npz"):
        assert (run / name).is_file(), name
    assert not list(run.glob(".*tmp*"))  # no half-written temporaries left
    pol = SB3Policy.load(run)
    env = _env(episode_s=20.0)
    pol.reset(2, env.unwrapped.config)
    obs = np.stack([env.reset(seed=s)[0] for s in (0, 1)])
    a1, a2 = pol.act(obs), pol.act(obs)
    assert a1.shape == (2, 2) and np.array_equal(a1, a2)  # deterministic
    assert pol.obs_rms is not None  # normalisation statistics were saved with the model
    # the next run gets the next Zoo run directory
    assert train.next_run_dir(tmp_path, "ppo", "DrillString-v0").name == "DrillString-v0_2"


def test_train_rejects_unknown_algo(capsys):
    import train

    with pytest.raises(SystemExit) as exc:
        train.main(["--algo", "dqn"])
    assert exc.value.code == 2 and "invalid choice" in capsys.readouterr().err


def test_train_rejects_bad_arguments(tmp_path):
    import train

    with pytest.raises(SystemExit, match="key:value"):
        train.main(["-f", str(tmp_path), "--hyperparams", "learning_rate=3"])
    with pytest.raises(SystemExit, match="n-timesteps"):
        train.main(["-f", str(tmp_path), "-n", "0"])


def test_batched_sb3_vec_env_follows_sb3_autoreset_semantics():
    """One compiled call for all envs; done envs reset within the step, final obs in the info."""
    from agents.sb3 import batched_vec_env

    venv = batched_vec_env(3, seed=5, env_kwargs={"episode_s": 4.0})
    ref = gym.make_vec("DrillString-v0", num_envs=3, vectorization_mode="vector_entry_point", episode_s=4.0)
    obs = venv.reset()
    ref_obs, _ = ref.reset(seed=5)
    assert np.array_equal(obs, ref_obs)
    a = np.zeros((3, 2), np.float32)
    for t in range(4):
        obs, rew, done, infos = venv.step(a)
        ref_obs, ref_rew, term, trunc, _ = ref.step(a)
        assert np.allclose(rew, ref_rew)
        if t < 3:
            assert not done.any() and np.array_equal(obs, ref_obs)
    assert done.all()
    for i in range(3):
        assert np.array_equal(infos[i]["terminal_observation"], ref_obs[i])
        assert infos[i]["TimeLimit.truncated"]
    # the returned observation is a fresh episode's first observation (time fraction 0)
    from agents import obs_index

    assert np.all(obs[:, obs_index("surface", "time_fraction")] == 0.0)
    venv.close()


@pytest.mark.parametrize("algo", ["sac", "td3", "a2c", "ddpg"])
def test_every_offered_algorithm_trains_and_loads(tmp_path, algo):
    import train

    extra = ["--hyperparams", "learning_starts:50", "batch_size:32"] if algo != "a2c" else []
    run = train.main(["--algo", algo, "-n", "120", "-f", str(tmp_path), "--eval-freq", "120", "--eval-episodes", "1",
                      "--no-tensorboard", "--env-kwargs", "episode_s:10.0", *extra])
    pol = SB3Policy.load(run)
    env = _env(episode_s=10.0)
    pol.reset(1, env.unwrapped.config)
    a = pol.act(env.reset(seed=0)[0][None, :])
    assert a.shape == (1, 2) and np.all(np.abs(a) <= 1)
