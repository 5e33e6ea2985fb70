# Ray Tune sweep of the shield for training/tune_shield.py: every combination of `space`
# (a grid) is one trial, which runs `policy` through that shield on `episodes` seeds of each
# family with searoom.evaluation and scores the result.
policy: goal            # goal or random (searoom.policies), or a stable-baselines3 model.zip
shield: hivo            # vo, ivo or hivo: the cones
families: [head_on, crossing_give_way, overtaking, multi_ship]
episodes: 50            # seeds seed, seed + 1, ... of each family
seed: 0
space:
  inflation: [d_safe, adaptive, none]
  shield_horizon: [60, 120, 240]   # s
  colreg: ["off", constraints, manoeuvre]
# score = sum of weight * metric: goal and collision rates, the share of COLREG-compliant
# encounters (1 where a trial met no encounter).
weights:
  goal: 1.0
  collision: -10.0
  compliance: 1.0
