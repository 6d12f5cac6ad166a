# The static-obstacle study as a sweep: waypoint step x map resolution x density, 10 worlds
# each (270 episodes). These are the runs of `uav-nav static-study --seeds 10` (the same run
# keys), so either command fills the other's results file:
#   uav-nav sweep experiments/sweeps/static_study.yml --workers 2 --out study.jsonl \
#       --group-by density,step,map_resolution
# Each step gets its own action bound and a map window with room for the step plus the
# check margin, as the study sets them.
env: UavStaticObstacles-v1
policy: baseline
seeds: 10
env_kwargs:
  map_window_cell: 0.2
runs:
  - {policy_kwargs: {step: 0.5}, env_kwargs: {max_offset: 1.0, map_window: [2.0, 2.0, 2.0]}}
  - {policy_kwargs: {step: 1.0}, env_kwargs: {max_offset: 1.0, map_window: [2.5, 2.5, 2.5]}}
  - {policy_kwargs: {step: 2.0}, env_kwargs: {max_offset: 2.0, map_window: [3.5, 3.5, 3.5]}}
grid:
  env_kwargs.density: [sparse, medium, dense]
  env_kwargs.map_resolution: [0.05, 0.1, 0.2]
