# DQN on the discrete manoeuvres (train.py sets action_type="discrete"), zoo format.
default: &dqn
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  learning_rate: !!float 1e-4
  buffer_size: 100000
  batch_size: 64
  learning_starts: 1000
  gamma: 0.99
  target_update_interval: 1000
  train_freq: 4
  gradient_steps: 1
  exploration_fraction: 0.2
  exploration_final_eps: 0.05
  normalize: "dict(norm_obs=False, norm_reward=True)"
  policy_kwargs: "dict(net_arch=[128, 128])"
