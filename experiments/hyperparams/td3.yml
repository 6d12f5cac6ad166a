# TD3 hyperparameters per env, laid out as rl-zoo3 lays them out (see ppo.yml). The replay
# buffer holds Dict observations of about 5 000 floats each, twice: 20 000 transitions take
# about 0.9 GB.
UavRestrictedArea-v0: &default
  n_envs: 1
  n_timesteps: 100000
  policy: MultiInputPolicy
  buffer_size: 20000
  learning_starts: 1000
  batch_size: 256
  learning_rate: 0.0003
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  policy_kwargs:
    net_arch: [128, 128]
  env_kwargs: {}

UavStaticObstacles-v0: *default

UavDynamicObstacle-v0: *default
