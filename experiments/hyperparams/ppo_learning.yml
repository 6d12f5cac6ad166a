# PPO on the learning observation (env_kwargs below), in rl-zoo3's format: experiments.train
# --config experiments/hyperparams/ppo_learning.yml, or rl_zoo3.train -conf with this file.
# The env: features in the task frame (observation: learning), velocity actions in that frame
# (a zero action hovers), potential-based shaping with the training gamma and a log
# potential (hovering earns less than the time penalty at any distance), distinct failure
# penalties and a proximity cost near zones. The map is not observed here, so it is captured
# once per episode (sensor_every beyond the episode's 1200 steps).
UavRestrictedArea-v0: &restricted
  n_envs: 2
  n_timesteps: 1000000
  policy: MultiInputPolicy
  n_steps: 2048
  batch_size: 256
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.995
  gae_lambda: 0.95
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[128, 128], log_std_init=-0.5)"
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

# The dynamic-obstacle env on the same recipe: the tracks are the agent's only view of the
# movers (the learning observation's ``movers`` block), so the map is not observed and is
# captured once per episode. Random crossings of one obstacle at the default speed.
UavDynamicObstacle-v1: &dynamic
  <<: *restricted
  env_kwargs:
    observation: learning
    action_mode: velocity
    action_frame: task
    yaw_mode: fixed
    sensor_every: 1200
    reward_weights:
      progress: 2.0
      goal: 50.0
      collision: 20.0
      out_of_arena: 20.0
      time: 0.05
      smoothness: 0.01
      shaping_gamma: 0.995
      potential: log

# The static-obstacle env: the map is the agent's only view of the obstacles (it starts
# unknown and only the rig writes it), sensed at every decision. The agent reads it through
# the map's range readings in the task frame (learning_map: ranges; 34 rays out to 4 m,
# unknown counting as blocked, as for the baseline), which an MLP reads; learning_map:
# window or both give the local_map window instead or as well, read by a 3-D CNN
# (LearningFeatures, chosen by the trainer).
# A curriculum raises the density (--curriculum: the env's difficulty). Braking at 2 m/s^2
# caps each velocity command so that the UAV can stop short of what the map does not know
# free (the map the agent sees, no ground truth): without it both PPO agents kept full speed
# at solids seen ahead and collided in about 5 % of flights.
UavStaticObstacles-v1: &static
  <<: *restricted
  env_kwargs:
    observation: learning
    learning_map: ranges
    action_mode: velocity
    action_frame: task
    yaw_mode: fixed
    sensor_every: 1
    braking: 2.0
    reward_weights:
      progress: 2.0
      goal: 50.0
      collision: 20.0
      out_of_arena: 20.0
      time: 0.05
      smoothness: 0.01
      shaping_gamma: 0.995
      potential: log

# v2 (timed climbs from below, movers kept apart) on the same recipe.
UavDynamicObstacle-v2: *dynamic
