# SAC, rl-baselines3-zoo format.
default: &sac
  n_envs: 1
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 1000
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  normalize: "dict(norm_obs=False, norm_reward=True)"
  policy_kwargs: "dict(net_arch=[128, 128])"
