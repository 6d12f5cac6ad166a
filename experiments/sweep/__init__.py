"""Sweeps: many evaluation episodes or trainings, on a local process pool or a Ray cluster.

A sweep is a list of runs (:class:`Run`). A run is one evaluation episode (an env id, its kwargs,
a policy and its params, a seed or a named case) or one training (an algorithm, a number of
steps, a seed), and it is a pure function of its fields: the same run gives the same figures on
any backend, in any order. The evaluator (``experiments.evaluate``) and the static-obstacle
study (``experiments.static_study``) run their episodes through :func:`sweep`.

Runs come from a YAML file or from the command line (``python -m experiments.sweep --help``,
or ``uav-nav sweep``). A file holds one mapping:

.. code-block:: yaml

    env: UavStaticObstacles-v0        # an env id of the suite
    policy: baseline                  # baseline, random or sb3:PATH
    seeds: 10                         # N (seeds 0..N-1) or a list; or `cases: [wall, ...]`
    seed_start: 0                     # seeds seed_start..seed_start+N-1, or each case's seed
    env_kwargs: {sensor_every: 3}     # passed to gym.make
    policy_kwargs: {}                 # passed to the policy (the baseline's parameters)
    grid:                             # the product of these values, each on top of the above
      env_kwargs.density: [sparse, medium, dense]
      policy_kwargs.step: [0.5, 1.0, 2.0]
    runs:                             # optional: variants, each a mapping over the above
      - {policy: baseline}            # (without 'runs', the above alone)
      - {policy: random}

Each variant's ``env_kwargs`` and ``policy_kwargs`` are merged into the base's; the grid is
taken over every variant. ``experiments/sweeps/`` holds examples, among them the static study.

A training run has ``kind: train`` and a ``train`` mapping (``algo``, ``timesteps``,
``n_envs``, ``config``, ``eval_seeds``): it trains with ``experiments.train`` into
``<results>.runs/<key>/`` (so a training sweep needs a results file; that folder names its
own in ``.results``, and another results file of the same stem is refused) and evaluates
the final model deterministically on ``eval_seeds`` layouts (seeds 10000, 10001, ...), in
the env it was trained in (the hyperparameter file's ``env_kwargs``) with the run's own
``env_kwargs`` on top.

Backends:

* ``local`` (the default): ``--workers`` processes on this machine (spawned, so each has its
  own PyBullet client and makes its own envs); one worker runs in this process. Nothing to
  install beyond the package.
* ``ray``: every run is a ``ray.remote`` task with ``num_cpus=1`` on the cluster at
  ``--ray-address`` (or ``RAY_ADDRESS``; with neither, Ray starts a local instance). The
  package's three source trees are shipped to the workers in the job's runtime environment
  (``py_modules``); its dependencies must be installed on the cluster's nodes, or named with
  ``--ray-runtime-env '{"pip": [...]}'``. Needs the ``dist`` extra; the local backend never
  imports Ray.

Results stream into one JSON-lines file (``--out``) as runs finish, one line per run keyed by
the hash of its fields. Started again, a sweep skips the runs the file already holds, so an
interrupted sweep finishes only what is missing; a line cut short by a kill is dropped. The key
is made of the run's fields only: a model file changed in place at the same ``sb3:PATH``, or a
code change, is not noticed, so use a new results file for those. At the end a summary table
groups the runs by any parameters (``--group-by density,step``).

Wall-clock fields (``policy_ms``, ``sensing_ms``, ``wall_s``) are measurements of the machine
that ran the run; every other field is identical whichever backend ran it.

The package, one concept a module: ``spec`` (runs and the sweep mappings that expand into
them), ``runs`` (one run executed to its end), ``store`` (the results file), ``backends``
(the local pool and Ray), ``engine`` (:func:`sweep`), ``summary`` (grouped tables) and ``cli``
(the command line). Their public names are importable from here.
"""

from experiments.sweep.backends import BACKENDS, PROJECT_PACKAGES, ray_runtime_env
from experiments.sweep.cli import build_parser, main
from experiments.sweep.engine import sweep
from experiments.sweep.runs import EVAL_SEED, TIMING_FIELDS, Outcome, execute_run
from experiments.sweep.spec import (
    KINDS,
    SPEC_KEYS,
    TRAIN_KEYS,
    Run,
    SweepError,
    load_sweep,
    read_spec,
    runs_from_spec,
)
from experiments.sweep.store import ResultsFile
from experiments.sweep.summary import format_summary, group_summary

__all__ = [
    "BACKENDS",
    "EVAL_SEED",
    "KINDS",
    "PROJECT_PACKAGES",
    "SPEC_KEYS",
    "TIMING_FIELDS",
    "TRAIN_KEYS",
    "Outcome",
    "ResultsFile",
    "Run",
    "SweepError",
    "build_parser",
    "execute_run",
    "format_summary",
    "group_summary",
    "load_sweep",
    "main",
    "ray_runtime_env",
    "read_spec",
    "runs_from_spec",
    "sweep",
]
