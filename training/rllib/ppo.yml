# RLlib PPO for training/train_rllib.py: one entry per env id, `default` for the others.
# `env_config` holds the environment's arguments (SearoomEnv's); every other key but
# `iterations` and `checkpoint_frequency` is a section of RLlib's AlgorithmConfig, its
# mapping the method's keyword arguments (config.training(lr=...), and so on).
# Each env runner steps one native batch of num_envs_per_env_runner environments.
default: &ppo
  iterations: 250
  checkpoint_frequency: 25
  env_config:
    shield: hivo
  env_runners:
    num_env_runners: 1
    num_envs_per_env_runner: 16
    rollout_fragment_length: 256
  training:
    train_batch_size_per_learner: 4096
    minibatch_size: 256
    num_epochs: 10
    lr: 0.0003
    gamma: 0.99
    lambda_: 0.95
    clip_param: 0.2
    entropy_coeff: 0.0
  rl_module:
    model_config:
      fcnet_hiddens: [64, 64]
      fcnet_activation: tanh

searoom/MultiShip-v0:
  <<: *ppo
