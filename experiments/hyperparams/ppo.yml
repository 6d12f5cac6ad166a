# PPO hyperparameters per env, in rl-zoo3's format (keyed by env id): experiments.train and
# `python -m rl_zoo3.train -conf experiments/hyperparams/ppo.yml` read this same file.
# n_envs, n_timesteps, policy, policy_kwargs and env_kwargs are the zoo's keys; every other
# key goes to the algorithm. policy_kwargs is the Python string rl-zoo3 evaluates (it has
# get_class_by_name, nn and th in scope; experiments.train reads the same string without
# eval). window_shape is the env's map window (env.unwrapped.window_shape) and must follow
# env_kwargs if they change the window.
UavRestrictedArea-v0: &restricted
  n_envs: 2
  n_timesteps: 200000
  policy: MultiInputPolicy
  n_steps: 1024
  batch_size: 256
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.005
  clip_range: 0.2
  policy_kwargs: >-
    dict(features_extractor_class=get_class_by_name("policies.sb3_features.UavFeatures"),
    features_extractor_kwargs=dict(window_shape=(21, 21, 11)),
    net_arch=[128, 128], log_std_init=-0.5)
  env_kwargs: {}

UavStaticObstacles-v0: &static
  n_envs: 2
  n_timesteps: 200000
  policy: MultiInputPolicy
  n_steps: 1024
  batch_size: 256
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.99
  ent_coef: 0.005
  policy_kwargs: >-
    dict(features_extractor_class=get_class_by_name("policies.sb3_features.UavFeatures"),
    features_extractor_kwargs=dict(window_shape=(21, 21, 21)),
    net_arch=[128, 128])
  env_kwargs: {}

UavDynamicObstacle-v0: &dynamic
  n_envs: 2
  n_timesteps: 200000
  policy: MultiInputPolicy
  n_steps: 1024
  batch_size: 256
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.99
  ent_coef: 0.005
  policy_kwargs: >-
    dict(features_extractor_class=get_class_by_name("policies.sb3_features.UavFeatures"),
    features_extractor_kwargs=dict(window_shape=(21, 21, 11)),
    net_arch=[128, 128])
  env_kwargs: {}

# v1 (sensing at every decision) trains with the same settings.
UavRestrictedArea-v1: *restricted
UavStaticObstacles-v1: *static
UavDynamicObstacle-v1: *dynamic
# v2 (timed climbs from below, movers kept apart) trains with the same settings.
UavDynamicObstacle-v2: *dynamic

# The combined env observes like the static env (the same map window).
UavNavigation-v1: *static
UavNavigation-v2: *static
