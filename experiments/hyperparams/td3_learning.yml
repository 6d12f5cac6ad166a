# TD3 on the learning observation, in rl-zoo3's format: experiments.train --algo td3 --config
# experiments/hyperparams/td3_learning.yml, or rl_zoo3.train -conf with this file; it is also
# the file experiments.demos --algo td3 records in and experiments.bc --algo td3 clones with.
# The env and the network are sac_learning.yml's, term for term (features in the task frame,
# velocity actions in that frame, log-potential shaping at the training gamma, distinct
# failure penalties, a proximity cost near zones; [128, 128]), and so are the replay and
# update settings (a million transitions, four gradient steps per 16 transitions on 2 envs),
# so that the off-policy algorithms compare on the same task. TD3's exploration is Gaussian
# action noise (std 0.1 of the unit action range, TD3's usual), its actor updated every
# second critic step (SB3's default policy_delay). Unlike the PPO and SAC recipes, this one
# has not been trained to a result yet: it is the entry the cloning and fine-tuning commands
# need. A million transitions of the features (67 floats; the static env's 101, with the
# map's range readings) take about 0.56 GB (0.83 GB), each observation stored twice;
# tests/test_learning_review.py checks that every entry's replay buffer is that small and
# that the static entry builds.
UavRestrictedArea-v0: &restricted
  n_envs: 2
  n_timesteps: 1000000
  policy: MultiInputPolicy
  buffer_size: 1000000
  learning_starts: 10000
  batch_size: 256
  learning_rate: 0.0003
  gamma: 0.995
  tau: 0.005
  train_freq: 8
  gradient_steps: 4
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs: &learning_env
    observation: learning
    action_mode: velocity
    action_frame: task
    yaw_mode: fixed
    sensor_every: 1200
    reward_weights:
      progress: 2.0
      goal: 50.0
      intrusion: 20.0
      collision: 20.0
      out_of_arena: 20.0
      time: 0.05
      smoothness: 0.01
      proximity: 0.05
      proximity_margin: 2.0
      shaping_gamma: 0.995
      potential: log

# v1 (sensing at every decision) trains with the same settings.
UavRestrictedArea-v1: *restricted

# Among obstacles, sac_learning.yml's entries: the restricted entry's env terms and network,
# the static env sensing at every decision and reading the map (its only view of the
# obstacles) through its range readings (learning_map: ranges; the local_map window would
# need 34.5 GiB per observation array of the replay buffer), the dynamic env capturing its
# map once.
UavStaticObstacles-v1:
  <<: *restricted
  env_kwargs:
    <<: *learning_env
    learning_map: ranges
    sensor_every: 1
UavDynamicObstacle-v1: &dynamic
  <<: *restricted
  env_kwargs:
    <<: *learning_env
    sensor_every: 600
# v2 (timed climbs from below, movers kept apart) on the same recipe.
UavDynamicObstacle-v2: *dynamic
