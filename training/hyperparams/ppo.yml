# PPO, rl-baselines3-zoo format: one entry per env id, `default` for the others.
# Observations are already scaled into [-1, 1]; only the reward is normalised.
default: &ppo
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  normalize: "dict(norm_obs=False, norm_reward=True)"
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"

searoom/Mixed-v0:
  <<: *ppo
