# RL Zoo hyperparameters for RecurrentPPO (sb3-contrib; the Zoo's algo name ppo_lstm), rl_zoo3 2.9
# syntax as in ppo.yml: one entry per env id; n_timesteps, policy, n_envs, normalize, ... go to
# the Zoo, everything else to RecurrentPPO's constructor. See docs/training.md, "Policies with
# memory".
#
# Meant for the downhole observations (--env-kwargs observation_mode:"'downhole'", task
# DrillStringDownhole-v0): the bit's statistics arrive by mud pulse every telemetry_period_s
# (5 s), telemetry_latency_s (4 s) old and held in between, so the last observation alone does
# not say what the bit does now. An LSTM carries what it saw over the steps of an episode.
#
# Choices: everything PPO's entry (ppo.yml) sets is kept as it is there (4 envs, 256-step
# rollouts, minibatches of 128, 10 epochs, gamma 0.98, the constant 3e-4 learning rate,
# normalised observations and rewards), so that a comparison with PPO isolates the memory.
# The LSTM is small (32 units, one layer): the delays are a few control intervals (4-9 s at
# 1 s a step), not long horizons, and RecurrentPPO's cost per update grows with its width on
# these 2-core CPUs. The critic shares the actor's LSTM (shared_lstm; its value loss does not
# train it): a value estimate from the last, stale observation alone would be as blind as a
# memoryless actor, and a critic LSTM of its own (enable_critic_lstm, the Zoo's choice for its
# partially observed tasks) made training 1.5x slower here (67 against 99 steps/s), since
# sb3-contrib's update steps each LSTM in Python, one time step at a time. A 64-unit layer
# after the LSTM on each side, as PPO's [64, 64] gives two.
DrillString-v0:
  n_timesteps: 80000   # the budget of docs/training.md's runs (200k took too long at 61-97 steps/s)
  policy: MlpLstmPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 256
  batch_size: 128
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(lstm_hidden_size=32, n_lstm_layers=1, enable_critic_lstm=False, shared_lstm=True, net_arch=dict(pi=[64], vf=[64]))"
