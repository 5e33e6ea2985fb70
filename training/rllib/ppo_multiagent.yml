# RLlib PPO over the multi-agent environment, for training/train_rllib.py --multiagent: one
# mapping. `scenario` and `n_agents` pick the world (searoom.multiagent.parallel_env),
# `env_config` holds its other arguments; `policies` is `shared` (one policy for every agent)
# or `groups` (one policy per entry of `groups`, agent indices; every agent in one group).
# The other keys are as in ppo.yml. RLlib steps multi-agent envs one by one (sync), so an
# env runner's num_envs_per_env_runner worlds are stepped in turn.
scenario: ma_circle
n_agents: 4
policies: shared
groups:
  even: [0, 2]
  odd: [1, 3]
iterations: 100
checkpoint_frequency: 25
env_config:
  shield: hivo
env_runners:
  num_env_runners: 1
  num_envs_per_env_runner: 4
  rollout_fragment_length: 256
training:
  train_batch_size_per_learner: 1024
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
