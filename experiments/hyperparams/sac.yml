# SAC hyperparameters per env, in rl-zoo3's format (see ppo.yml; both experiments.train and
# rl_zoo3.train -conf read it). The replay buffer holds Dict observations of about 5 000
# floats each, twice: 20 000 transitions take about 0.9 GB.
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
  policy_kwargs: >-
    dict(features_extractor_class=get_class_by_name("policies.sb3_features.UavFeatures"),
    features_extractor_kwargs=dict(window_shape=(21, 21, 11)),
    net_arch=[128, 128])
  env_kwargs: {}

UavStaticObstacles-v0: &static
  <<: *default
  policy_kwargs: >-
    dict(features_extractor_class=get_class_by_name("policies.sb3_features.UavFeatures"),
    features_extractor_kwargs=dict(window_shape=(21, 21, 21)),
    net_arch=[128, 128])

UavDynamicObstacle-v0: *default

# v1 (sensing at every decision) trains with the same settings.
UavRestrictedArea-v1: *default
UavStaticObstacles-v1: *static
UavDynamicObstacle-v1: *default
UavDynamicObstacle-v2: *default

# The combined env observes like the static env (the same map window).
UavNavigation-v1: *static
UavNavigation-v2: *static
