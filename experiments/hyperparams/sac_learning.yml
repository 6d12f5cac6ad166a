# SAC on the learning observation, in rl-zoo3's format: experiments.train --algo sac --config
# experiments/hyperparams/sac_learning.yml, or rl_zoo3.train -conf with this file. The env is
# ppo_learning.yml's, term for term (features in the task frame, velocity actions in that
# frame, log-potential shaping at the training gamma, distinct failure penalties, a proximity
# cost near zones), and so is the network, so that the two algorithms compare on the same
# task. Exploration is state-dependent (gSDE, its noise drawn afresh every 8 steps), so a
# try holds a direction long enough to get somewhere: with independent noise per step and
# the entropy coefficient from 1, a first run (train_freq 1, one gradient step per two
# transitions) learned in 220 000 steps to hover safely until the time limit and never
# reached a target. Four gradient steps per 16 transitions (train_freq 8 on 2 envs): a step
# of the [128, 128] networks costs about 7 ms on one CPU thread, the run's largest cost.
# The features are 67 floats, so a transition is small: a million of them (each observation
# twice, the observation and the next) take about 0.56 GB; the static env's 101 (with the
# map's range readings, below) about 0.83 GB. experiments.train estimates the replay buffer
# before building it and refuses one the machine's available memory cannot hold.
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
  ent_coef: auto_0.1
  use_sde: true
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

# Among obstacles, the restricted entry's env terms and network (demonstrations recorded in
# this env pretrain this policy, experiments.demos and experiments.bc). ppo_learning.yml's
# obstacle entries have since moved on (the static one brakes and keeps no zone terms, the
# dynamic one keeps no zone proximity cost), so the two recipes differ there, and a clone of
# one is refused by the other. The map is the static env's only view of the obstacles, so it
# senses at every decision, and the agent reads the map through its range readings in the
# task frame (learning_map: ranges, 34 floats, as ppo_learning.yml's static entry): the
# local_map window (9261 cells) would make each of the buffer's observation arrays 34.5 GiB
# at a million transitions, which no machine here holds. The moving obstacles are tracked,
# not mapped, so the dynamic env captures its map once.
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
