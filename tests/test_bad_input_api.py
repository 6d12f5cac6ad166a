"""Bad input at the public API beside the envs: the policy, clouds and maps, configs, commands.

Each row passes one bad (or borderline) value and states the error it must give, naming the
argument, the value and what is allowed; rows with ``error=None`` are legitimate borderline
values that must work. The harness is ``tests/bad_input.py``.
"""

from __future__ import annotations

import pytest
from bad_input import Bad, check

# A policy and a real observation of the static-obstacle env (it reads every block:
# state, target, zones, the map window and the obstacle tracks).
POLICY = (
    "env = gym.make('UavStaticObstacles-v0')\n"
    "obs, _ = env.reset(seed=0)\n"
    "policy = CognitionPolicy.for_env(env, seed=0)\n"
    "env.close()\n"
    "batch = {k: np.stack([v, v]) for k, v in obs.items()}\n"
)

POLICY_ROWS = [
    Bad("predict-empty-dict", POLICY + "policy.predict({})",
        r"observation lacks 'state'; the policy reads \['local_map', 'obstacles', 'state', "
        r"'target', 'zones'\], got keys \[\]"),
    Bad("predict-without-state", POLICY + "del obs['state']\npolicy.predict(obs)",
        r"lacks 'state'.*got keys \['local_map', 'obstacles', 'target', 'zones'\]"),
    Bad("predict-without-local-map", POLICY + "del obs['local_map']\npolicy.predict(obs)",
        r"lacks 'local_map'; the policy reads"),
    Bad("predict-without-obstacles", POLICY + "del obs['obstacles']\npolicy.predict(obs)",
        r"lacks 'obstacles'; the policy reads"),
    Bad("predict-zones-of-7", POLICY + "policy.predict(dict(obs, zones=np.zeros(7)))",
        r"obs\['zones'\] has 7 values, expected 20 \(4 zones x 5\).*got shape \(7,\)"),
    Bad("predict-batched-zones-of-7",
        POLICY + "policy.predict(dict(batch, zones=np.zeros((2, 7))))",
        r"obs\['zones'\] has 7 values per env, expected 20 \(4 zones x 5\)"),
    Bad("predict-state-of-12", POLICY + "policy.predict(dict(obs, state=obs['state'][:12]))",
        r"obs\['state'\] has 12 values, expected 13 \(position, velocity"),
    Bad("predict-target-of-2", POLICY + "policy.predict(dict(obs, target=np.zeros(2)))",
        r"obs\['target'\] has 2 values, expected 3"),
    Bad("predict-local-map-short",
        POLICY + "policy.predict(dict(obs, local_map=np.zeros(4851)))",
        r"obs\['local_map'\] has 4851 values, expected 9261 \(the 21 x 21 x 21 window\)"),
    Bad("predict-obstacles-short", POLICY + "policy.predict(dict(obs, obstacles=np.zeros(20)))",
        r"obs\['obstacles'\] has 20 values, expected 2 x 51 x 4 = 408"),
    Bad("predict-state-3d", POLICY + "policy.predict(dict(obs, state=np.zeros((1, 2, 13))))",
        r"obs\['state'\].*as shape \(k,\) for one env or \(n, k\) for n envs; got shape "
        r"\(1, 2, 13\)"),
    Bad("predict-nan-target",
        POLICY + "policy.predict(dict(obs, target=np.array([np.nan, 0, 0], np.float32)))",
        r"obs\['target'\] must be finite, got nan at index \[0\]"),
    Bad("predict-inf-zone",
        POLICY + "z = obs['zones'].copy(); z[3] = np.inf\npolicy.predict(dict(obs, zones=z))",
        r"obs\['zones'\] must be finite, got inf at index \[3\]"),
    Bad("predict-nan-state", POLICY + "s = obs['state'].copy(); s[5] = np.nan\n"
        "policy.predict(dict(obs, state=s))", r"obs\['state'\] must be finite.*index \[5\]"),
    Bad("predict-nan-in-local-map-of-a-batch",
        POLICY + "m = batch['local_map'].copy(); m[1, 7] = np.nan\n"
        "policy.predict(dict(batch, local_map=m))",
        r"obs\['local_map'\] must be finite, got nan at index \[1, 7\]"),
    Bad("predict-nan-obstacles", POLICY + "o = obs['obstacles'].copy(); o[0] = np.nan\n"
        "policy.predict(dict(obs, obstacles=o))", r"obs\['obstacles'\] must be finite"),
    Bad("predict-target-of-strings",
        POLICY + "policy.predict(dict(obs, target=['a', 'b', 'c']))",
        r"obs\['target'\] must hold numbers \(an int or float array\), got <U1"),
    Bad("predict-target-none", POLICY + "policy.predict(dict(obs, target=None))",
        r"obs\['target'\] must hold numbers.*got object"),
    Bad("predict-a-bare-array", POLICY + "policy.predict(obs['state'])",
        r"observation must be a dict of arrays with keys \['local_map', .*\], got ndarray"),
    Bad("predict-batch-sizes-disagree",
        POLICY + "policy.predict(dict(batch, target=np.zeros((3, 3))))",
        r"disagree on the number of envs: obs\['state'\] is for a batch of 2 and "
        r"obs\['target'\] for a batch of 3"),
    Bad("predict-batch-with-one-unbatched-block",
        POLICY + "policy.predict(dict(batch, zones=obs['zones']))",
        r"obs\['state'\] is for a batch of 2 and obs\['zones'\] for one env \(unbatched\)"),
    Bad("predict-batch-of-none",
        POLICY + "policy.predict({k: v[:0] for k, v in batch.items()})",
        r"batch of 0 envs .*pass at least one"),
    Bad("predict-episode-start-too-long",
        POLICY + "policy.predict(obs, episode_start=np.array([True, False]))",
        r"episode_start has 2 entries for 1 envs"),
    Bad("act-given-a-batch", POLICY + "policy.act(batch)",
        r"act takes one env's observation, got a batch.*use predict"),
    Bad("act-nan-target",
        POLICY + "policy.act(dict(obs, target=np.array([0, np.nan, 0])))",
        r"obs\['target'\] must be finite"),
    Bad("act-negative-env-index", POLICY + "policy.act(obs, -1)",
        r"i must be an env index \(an int >= 0\), got -1"),
    Bad("decode-zones-of-7",
        "from policies.observation import decode\n"
        "decode({'state': np.zeros(13), 'target': np.zeros(3), 'zones': np.zeros(7)})",
        r"obs\['zones'\] has 7 values, expected a multiple of 5"),
    Bad("decode-without-target",
        "from policies.observation import decode\n"
        "decode({'state': np.zeros(13), 'zones': np.zeros(5)})",
        r"lacks 'target'"),
    Bad("a-batch-of-one-env-is-a-batch",
        POLICY + "actions, _ = policy.predict({k: v[None] for k, v in obs.items()})\n"
        "single, _ = CognitionPolicy.for_env(env, seed=0).predict(obs)\n"
        "assert actions.shape == (1, 3) and np.array_equal(actions[0], single)",
        error=None),
    Bad("float64-observations-and-extra-keys-are-fine",
        POLICY + "a, _ = policy.predict({k: v.astype(np.float64) for k, v in obs.items()})\n"
        "b, _ = CognitionPolicy.for_env(env, seed=0).predict(dict(obs, extra=np.zeros(1)))\n"
        "assert np.array_equal(a, b) and a.dtype == np.float32",
        error=None),
    Bad("a-batch-of-equal-observations-gives-equal-actions",
        POLICY + "a, _ = policy.predict(batch)\nassert a.shape == (2, 3) and (a[0] == a[1]).all()",
        error=None),
]  # fmt: skip

B = "((0, 0, 0), (10, 10, 4))"

MAP_ROWS = [
    Bad("cloud-max-range-a-word", "PointCloud.from_points((0, 0, 0), [(1, 2, 3)], max_range='far')",
        r"max_range must be a positive number of metres \(inf for none\), got 'far'"),
    Bad("cloud-max-range-a-numeric-string",
        "PointCloud.from_points((0, 0, 0), [(1, 2, 3)], max_range='5')",
        r"max_range must be a positive number of metres.*got '5'"),
    Bad("cloud-max-range-none", "PointCloud.from_points((0, 0, 0), [(1, 2, 3)], max_range=None)",
        r"max_range must be a positive number.*got None"),
    Bad("cloud-max-range-true", "PointCloud.from_points((0, 0, 0), [(1, 2, 3)], max_range=True)",
        r"max_range must be a positive number.*got True"),
    Bad("cloud-max-range-nan",
        "PointCloud.from_points((0, 0, 0), [(1, 2, 3)], max_range=float('nan'))",
        r"max_range must be a positive number.*got nan"),
    Bad("cloud-points-of-strings", "PointCloud.from_points((0, 0, 0), [('a', 'b', 'c')])",
        r"points must be an \(N, 3\) array of numbers, m, got <U1 values"),
    Bad("cloud-constructor-points-of-strings", "PointCloud((0, 0, 0), [('1', '2', '3')], [True])",
        r"points must be an \(N, 3\) array of numbers"),
    Bad("cloud-ragged-points", "PointCloud.from_points((0, 0, 0), [(1, 2, 3), (1, 2)])",
        r"points must be an \(N, 3\) array of numbers, m, got \[\(1, 2, 3\), \(1, 2\)\]"),
    Bad("cloud-points-of-bools", "PointCloud.from_points((0, 0, 0), [(True, False, True)])",
        r"points must be an \(N, 3\) array of numbers, m, got bool values"),
    Bad("cloud-origin-a-string", "PointCloud.from_points('abc', [(1, 2, 3)])",
        r"origin must be 3 finite numbers \(x, y, z\), m, got <U3 values 'abc'"),
    Bad("cloud-float32-arrays-and-an-empty-scan",
        "c = PointCloud.from_points(np.zeros(3, np.float32), np.ones((2, 3), np.float32), 5)\n"
        "e = PointCloud.from_points((0, 0, 0), np.zeros((0, 3)), max_range=np.float32(5))\n"
        "assert c.points.dtype == np.float64 and len(e) == 0 and e.max_range == 5.0",
        error=None),
    Bad("map-bounds-a-string", "make_map('arena', 0.1)",
        r"bounds must be an AABB or a \(lo, hi\) pair, got 'arena'"),
    Bad("map-bounds-lo-above-hi", "make_map(((0, 0, 0), (-1, 1, 1)), 0.1)",
        r"bounds must be \(lo, hi\), 3 finite numbers each \(m\), lo < hi on every axis"),
    Bad("map-bounds-of-strings", "make_map((('0', '0', '0'), (1, 1, 1)), 0.1)",
        r"bounds must be \(lo, hi\).*lo must be 3 numbers"),
    Bad("map-bounds-nan", "make_map(((0, 0, float('nan')), (1, 1, 1)), 0.1)",
        r"bounds must be \(lo, hi\).*lo must be finite"),
    Bad("map-resolution-a-string", f"make_map({B}, '0.1')",
        r"resolution must be a number of metres in \[0.01, 5.0\], got '0.1'"),
    Bad("map-resolution-true", f"make_map({B}, True)",
        r"resolution must be a number of metres in \[0.01, 5.0\], got True"),
    Bad("map-resolution-zero", f"make_map({B}, 0)", r"resolution must lie in \[0.01, 5.0\] m"),
    Bad("map-backend-capitalised", f"make_map({B}, 0.1, backend='Octree')",
        r"unknown map backend 'Octree'; choose from \['octomap', 'octree'\]"),
    Bad("map-model-a-dict", f"make_map({B}, 0.1, model={{'prob_hit': 0.7}})",
        r"model must be a SensorModel"),
    Bad("occupancy-map-resolution-a-word",
        f"from uav_nav_env.mapping import OctreeMap\nOctreeMap({B}, 'fine')",
        r"resolution must be a number of metres in \[0.01, 5.0\], got 'fine'"),
    Bad("sensor-model-numpy-probabilities",
        "from uav_nav_env.mapping import SensorModel\n"
        "assert SensorModel(prob_hit=np.float32(0.7)).log_hit > 0", error=None),
    Bad("insert-an-array", f"make_map({B}).insert(np.zeros((3, 3)))",
        r"insert takes a PointCloud, got ndarray"),
    Bad("insert-points-max-range-a-word",
        f"make_map({B}).insert_points((1, 1, 1), [(2, 2, 2)], max_range='far')",
        r"max_range must be a positive number of metres"),
    Bad("insert-points-origin-a-string", f"make_map({B}).insert_points('abc', [(2, 2, 2)])",
        r"origin must be 3 finite numbers"),
    Bad("labels-at-strings", f"make_map({B}).labels_at([('a', 'b', 'c')])",
        r"points must be an \(N, 3\) array of numbers, got <U1"),
    Bad("window-shape-of-two", f"make_map({B}).window((5, 5, 2), (3, 3))",
        r"window shape must be 3 positive ints \(nx, ny, nz\), got \(3, 3\)"),
    Bad("window-shape-with-a-bool", f"make_map({B}).window((5, 5, 2), (True, 3, 3))",
        r"window shape must be 3 positive ints.*got \(True, 3, 3\)"),
    Bad("window-shape-with-a-float", f"make_map({B}).window((5, 5, 2), (3.0, 3, 3))",
        r"window shape must be 3 positive ints.*got \(3.0, 3, 3\)"),
    Bad("window-shape-of-1e15-cells", f"make_map({B}).window((5, 5, 2), (10**5,) * 3)",
        r"window shape \(100000, 100000, 100000\) holds 1e\+15 cells, more than the 64000000",
        isolated=True),
    Bad("octomap-window-of-too-many-leaves",
        f"make_map({B}, backend='octomap').window((5, 5, 2), (301, 301, 301), level=4)",
        r"spans 1.12e\+11 leaf cells, more than the 64000000 the octomap backend reads",
        isolated=True),
    Bad("octomap-box-far-beyond-the-arena",
        f"c = make_map({B}, backend='octomap').classify_box((-100,) * 3, (100,) * 3)\n"
        "assert c.unknown == 2000**3 and c.free == c.occupied == 0, c",
        error=None, isolated=True),
    Bad("window-level-true", f"make_map({B}).window((5, 5, 2), (3, 3, 3), level=True)",
        r"level must be an int in \[0, 4\], got True"),
    Bad("window-level-a-string", f"make_map({B}).window((5, 5, 2), (3, 3, 3), level='1')",
        r"level must be an int in \[0, 4\], got '1'"),
    Bad("window-level-5", f"make_map({B}).window((5, 5, 2), (3, 3, 3), level=5)",
        r"level must be an int in \[0, 4\], got 5"),
    Bad("window-level-numpy-int",
        f"assert make_map({B}).window((5, 5, 2), (3, 3, 3), level=np.int64(1)).shape == (3, 3, 3)",
        error=None),
    Bad("window-centre-nan", f"make_map({B}).window((np.nan, 5, 2), (3, 3, 3))",
        r"center must be finite, got \(nan, 5.0, 2.0\)"),
    Bad("window-centre-a-string", f"make_map({B}).window('abc', (3, 3, 3))",
        r"center must be an \(N, 3\) array of numbers, got <U3"),
    Bad("classify-box-nan", f"make_map({B}).classify_box((np.nan, 0, 0), (1, 1, 1))",
        r"box corner lo must be finite, got \(nan, 0.0, 0.0\)"),
    Bad("classify-box-lo-above-hi", f"make_map({B}).classify_box((2, 0, 0), (1, 1, 1))",
        r"box needs lo <= hi on every axis, got lo=\(2.0, 0.0, 0.0\) hi=\(1.0, 1.0, 1.0\)"),
    Bad("classify-box-corner-of-two", f"make_map({B}).classify_box((0, 0), (1, 1, 1))",
        r"box corner lo must be 3 numbers \(x, y, z\), got \(0, 0\)"),
    Bad("classify-a-flat-box",
        f"c = make_map({B}, 1.0).classify_box((1, 1, 1), (1, 3, 1))\n"
        "assert c.total == 2 and c.unknown == 2, c", error=None),
]  # fmt: skip


def train_file(text: str | bytes, *argv: str) -> str:
    """A row that trains from a hyperparameter file holding ``text``.

    For 64 steps (a short rollout, should the file be accepted by mistake), not the file's.
    """
    return (
        "import pathlib, tempfile\n"
        "from experiments.train import main\n"
        "with tempfile.TemporaryDirectory() as d:\n"
        "    path = pathlib.Path(d, 'ppo.yml')\n"
        f"    path.write_bytes({text.encode() if isinstance(text, str) else text!r})\n"
        "    cli(main, ['--config', str(path), '--out', d + '/out', '--no-progress', "
        f"'--timesteps', '64', '--env', 'UavRestrictedArea-v0', *{list(argv)!r}])\n"
    )


ENTRY = "UavRestrictedArea-v0:\n  policy: MultiInputPolicy\n"
SMALL = ENTRY + (
    "  n_steps: 64\n  batch_size: 64\n  n_epochs: 1\n  policy_kwargs: {net_arch: [32]}\n"
    "  n_timesteps: !!float 6.4e1\n"
)

CONFIG_ROWS = [
    Bad("train-n-timesteps-a-word", train_file(ENTRY + "  n_timesteps: lots\n"),
        r"entry 'UavRestrictedArea-v0': n_timesteps must be a positive whole number, got 'lots'"),
    Bad("train-n-timesteps-true", train_file(ENTRY + "  n_timesteps: true\n"),
        r"n_timesteps must be a positive whole number, got True"),
    Bad("train-n-envs-a-word", train_file(ENTRY + "  n_envs: two\n"),
        r"n_envs must be a positive whole number, got 'two'"),
    Bad("train-n-envs-a-fraction", train_file(ENTRY + "  n_envs: 2.5\n"),
        r"n_envs must be a positive whole number, got 2.5"),
    Bad("train-n-envs-zero", train_file(ENTRY + "  n_envs: 0\n"),
        r"n_envs must be a positive whole number, got 0"),
    Bad("train-misspelt-hyperparameter", train_file(ENTRY + "  learning_rat: 0.001\n"),
        r"unknown PPO hyperparameter 'learning_rat'; did you mean 'learning_rate'\? PPO takes "
        r"\['batch_size', .*'gamma'"),
    Bad("train-sac-hyperparameter-given-to-ppo", train_file(ENTRY + "  buffer_size: 1000\n"),
        r"unknown PPO hyperparameter 'buffer_size'.*PPO takes"),
    Bad("train-hyperparameter-of-the-wrong-kind", train_file(ENTRY + "  n_steps: lots\n"),
        r"n_steps must be an int, got 'lots'"),
    Bad("train-gamma-a-word", train_file(ENTRY + "  gamma: high\n"),
        r"gamma must be a number, got 'high'"),
    Bad("train-learning-rate-yaml-string", train_file(ENTRY + "  learning_rate: 3e-4\n"),
        r"learning_rate must be a number, got the string '3e-4' \(YAML reads 3e-4 as a "
        r"string; write it with a dot"),
    Bad("train-an-int-in-quotes", train_file(ENTRY + "  n_epochs: '4'\n"),
        r"n_epochs must be an int, got '4' \(a number in quotes is a string in YAML; write it "
        r"without quotes\)"),
    Bad("train-seed-in-the-file", train_file(ENTRY + "  seed: 3\n"),
        r"'seed' is set by experiments.train itself \(--seed"),
    Bad("train-action-noise-object", train_file(ENTRY + "  action_noise: normal\n"),
        r"give the action noise as noise_type \('normal' or 'ornstein-uhlenbeck'\)"),
    Bad("train-unknown-noise-type", train_file(ENTRY + "  noise_type: pink\n  noise_std: 0.1\n"),
        r"unknown noise_type 'pink'; use one of \['normal', 'ornstein-uhlenbeck'\]"),
    Bad("train-misspelt-policy-kwarg", train_file(ENTRY + "  policy_kwargs: dict(net_arc=[64])\n"),
        r"unknown policy_kwargs key 'net_arc'; did you mean 'net_arch'\? "
        r"MultiInputActorCriticPolicy takes"),
    Bad("train-misspelt-extractor-kwarg", train_file(
        ENTRY + "  policy_kwargs: {features_extractor_kwargs: {window_shap: [21, 21, 11]}}\n"),
        r"unknown features_extractor_kwargs key 'window_shap'; did you mean 'window_shape'\? "
        r"UavFeatures takes"),
    Bad("train-policy-mlp", train_file("UavRestrictedArea-v0:\n  policy: MlpPolicy\n"),
        r"policy must be 'MultiInputPolicy' \(the envs' observations are a Dict"),
    Bad("train-policy-a-number", train_file("UavRestrictedArea-v0:\n  policy: 3\n"),
        r"policy must be 'MultiInputPolicy'.*got 3"),
    Bad("train-env-kwargs-a-list", train_file(ENTRY + "  env_kwargs: [1]\n"),
        r"env_kwargs must be a mapping, got \[1\]"),
    Bad("train-env-kwargs-misspelt", train_file(ENTRY + "  env_kwargs: {casee: '1.1'}\n"),
        r"env_kwargs \{'casee': '1.1'\} do not fit UavRestrictedArea-v0.*'casee'"),
    Bad("train-file-a-list", train_file("- n_envs: 2\n"),
        r"hyperparameter file '.*ppo.yml' must map env ids to entries \(rl-zoo3's layout.*"
        r"got list"),
    Bad("train-file-empty", train_file(""), r"must map env ids to entries.*got NoneType"),
    Bad("train-entry-missing", train_file("CartPole-v1:\n  policy: MlpPolicy\n"),
        r"has no entry for 'UavRestrictedArea-v0'; it has \['CartPole-v1'\]"),
    Bad("train-entry-a-list", train_file("UavRestrictedArea-v0: [1, 2]\n"),
        r"entry for 'UavRestrictedArea-v0' must be a mapping of hyperparameters, got \[1, 2\]"),
    Bad("train-file-malformed-yaml", train_file("UavRestrictedArea-v0:\n  policy: [\n"),
        r"malformed hyperparameter file '.*ppo.yml'"),
    Bad("train-file-not-text", train_file(b"\x80\x81"), r"cannot read hyperparameter file"),
    Bad("train-the-shipped-files-pass-every-check",
        "from experiments.train import HYPERPARAMS, check_hyperparams, load_hyperparams\n"
        "from experiments.train import ZOO_KEYS\n"
        "from stable_baselines3 import PPO, SAC, TD3\n"
        "for algo, cls in (('ppo', PPO), ('sac', SAC), ('td3', TD3)):\n"
        "    for env_id in ('UavRestrictedArea-v0', 'UavStaticObstacles-v0', "
        "'UavDynamicObstacle-v0'):\n"
        "        h = load_hyperparams(algo, env_id)\n"
        "        check_hyperparams(cls, {k: v for k, v in h.items() if k not in ZOO_KEYS}, "
        "env_id)\n", error=None),
    Bad("train-n-timesteps-as-rl-zoo3-writes-a-float",
        "import json, pathlib, tempfile\n"
        "from experiments.train import train\n"
        "with tempfile.TemporaryDirectory() as d:\n"
        f"    pathlib.Path(d, 'ppo.yml').write_text({SMALL!r})\n"
        "    train('UavRestrictedArea-v0', 'ppo', None, 1, 0, pathlib.Path(d, 'out'),\n"
        "          pathlib.Path(d, 'ppo.yml'), eval_freq=10**6, progress=False)\n"
        "    record = json.loads(pathlib.Path(d, 'out', 'train.json').read_text())\n"
        "    assert record['timesteps'] == 64, record\n", error=None),
]  # fmt: skip


def sweep_file(text: str | bytes, *argv: str) -> str:
    """A row that runs ``uav-nav sweep`` on a file holding ``text``."""
    return (
        "import pathlib, tempfile\n"
        "from experiments.sweep import main\n"
        "with tempfile.TemporaryDirectory() as d:\n"
        "    path = pathlib.Path(d, 'sweep.yml')\n"
        f"    path.write_bytes({text.encode() if isinstance(text, str) else text!r})\n"
        f"    cli(main, [str(path), '--no-progress', *{list(argv)!r}])\n"
    )


def command(module: str, *argv: str) -> str:
    """A row that runs a command line in a scratch directory holding a file and a directory."""
    return (
        "import os, pathlib, tempfile\n"
        f"from {module} import main\n"
        "with tempfile.TemporaryDirectory() as d:\n"
        "    pathlib.Path(d, 'afile').write_text('x')\n"
        "    pathlib.Path(d, 'adir').mkdir()\n"
        "    cli(main, [a.replace('@', d + '/') for a in "
        f"{list(argv)!r}])\n"
    )


STUDY = "experiments.static_study"
EVAL = "experiments.evaluate"
SWEEP = "experiments.sweep"
ONE_STUDY_EPISODE = ("--seeds", "1", "--densities", "sparse", "--steps", "1",
                     "--resolutions", "0.2")  # fmt: skip
"""Put first, so that a bad value accepted by mistake flies one episode, not the whole study
(the option under test, given later, wins)."""


def study(*argv: str) -> str:
    """A static-study row: one episode's options, then ``argv``."""
    return command(STUDY, *ONE_STUDY_EPISODE, *argv)


def evaluate(*argv: str) -> str:
    """An evaluate row: one case (1.2) unless ``argv`` chooses seeds or cases."""
    one = () if {"--seeds", "--cases"} & set(argv) else ("--cases", "1.2")
    return command(EVAL, *one, *argv)


COMMAND_ROWS = [
    Bad("study-densities-empty", study("--densities", ","),
        r"argument --densities: expected a comma-separated list of densities, got ',' "
        r"\(an empty list\)"),
    Bad("study-densities-empty-item", study("--densities", "sparse,,dense"),
        r"argument --densities: .*\(an empty item\)"),
    Bad("study-densities-twice", study("--densities", "sparse,dense,sparse"),
        r"argument --densities: .*\('sparse' twice\)"),
    Bad("study-steps-twice", study("--steps", "0.5,1,0.5"),
        r"argument --steps: expected a comma-separated list of steps, got '0.5,1,0.5' "
        r"\(0.5 twice\)"),
    Bad("study-densities-unknown", study("--densities", "sparse,foggy"),
        r"argument --densities: unknown density 'foggy'; use \['dense', 'medium', 'sparse'\]"),
    Bad("study-steps-empty", study("--steps", ""),
        r"argument --steps: expected a comma-separated list of steps, got '' \(an empty list\)"),
    Bad("study-steps-negative", study("--steps", "0.5,-1"),
        r"argument --steps: expected numbers in \(0, 5\] m, got '-1'"),
    Bad("study-steps-nan", study("--steps", "nan"),
        r"argument --steps: expected numbers in \(0, 5\] m, got 'nan'"),
    Bad("study-steps-huge", study("--steps", "100"),
        r"argument --steps: expected numbers in \(0, 5\] m, got '100'"),
    Bad("study-resolutions-too-fine", study("--resolutions", "0.001"),
        r"argument --resolutions: expected numbers in \[0.01, 5\] m, got '0.001'"),
    Bad("study-resolution-off-the-window-grid", study("--resolutions", "0.03"),
        r"argument --resolutions: resolution 0.03 m does not divide the 0.2 m window cell by "
        r"1, 2, 4, 8 or 16"),
    Bad("study-seeds-zero", study("--seeds", "0"),
        r"--seeds must be a positive count, got 0"),
    Bad("study-workers-zero", study("--workers", "0"),
        r"--workers must be a positive count, got 0"),
    Bad("study-json-in-a-missing-directory", study("--json", "@nope/cells.json"),
        r"--json '.*nope/cells.json': directory '.*nope' does not exist"),
    Bad("study-csv-under-a-file", study("--csv", "@afile/cells.csv"),
        r"--csv '.*afile/cells.csv': directory '.*afile' is a file"),
    Bad("study-json-a-directory", study("--json", "@adir"),
        r"--json '.*adir' is a directory; give a file name"),
    Bad("study-plots-a-file", study("--plots", "@afile"),
        r"--plots '.*afile' is a file; give a directory"),
    Bad("study-lists-with-spaces-and-fine-resolutions-parse",
        "from experiments.static_study import build_parser\n"
        "a = build_parser().parse_args(['--steps', '0.5, 1,2', '--resolutions', '0.025,0.4',\n"
        "                               '--densities', 'dense'])\n"
        "assert (a.steps, a.resolutions, a.densities) == ([0.5, 1.0, 2.0], [0.025, 0.4], "
        "['dense'])\n", error=None),
    Bad("evaluate-unknown-env", evaluate("--env", "UavNope-v0"),
        r"argument --env: invalid choice: 'UavNope-v0' \(choose from 'UavDynamicObstacle-v0'"),
    Bad("evaluate-unknown-case", evaluate("--env", "UavStaticObstacles-v0", "--cases", "1.1"),
        r"unknown case '1.1' for UavStaticObstacles-v0; its cases are \['corridor'"),
    Bad("evaluate-policy-greedy", evaluate("--policy", "greedy"),
        r"--policy 'greedy': unknown policy 'greedy'; use baseline, random or sb3:PATH"),
    Bad("evaluate-policy-missing-model", evaluate("--policy", "sb3:/nope.zip"),
        r"--policy 'sb3:/nope.zip': no saved model at '/nope.zip'"),
    Bad("evaluate-policy-empty-model-path", evaluate("--policy", "sb3:"),
        r"--policy 'sb3:': sb3:PATH needs the path of a saved model"),
    Bad("evaluate-policy-a-directory", evaluate("--policy", "sb3:@adir"),
        r"--policy 'sb3:.*adir': '.*adir' is a directory, not a saved model"),
    Bad("evaluate-policy-not-a-zip", evaluate("--policy", "sb3:@afile"),
        r"--policy 'sb3:.*afile': '.*afile' is not a saved model \(SB3 saves a .zip file\)"),
    Bad("evaluate-seeds-not-a-number", evaluate("--seeds", "ten"),
        r"argument --seeds: invalid int value: 'ten'"),
    Bad("evaluate-seed-start-negative", evaluate("--seeds", "1", "--seed-start", "-1"),
        r"--seed-start must be a non-negative int, got -1"),
    Bad("evaluate-json-a-directory", evaluate("--json", "@adir"),
        r"--json '.*adir' is a directory; give a file name"),
    Bad("evaluate-plots-a-file", evaluate("--plots", "@afile"),
        r"--plots '.*afile' is a file; give a directory"),
    Bad("evaluate-plots-under-a-file", evaluate("--plots", "@afile/plots"),
        r"--plots '.*afile/plots' lies under '.*afile', a file; give a directory"),
    Bad("sweep-file-malformed-yaml", sweep_file("env: [\n"), r"malformed sweep file '.*sweep.yml'"),
    Bad("sweep-file-a-list", sweep_file("- env: UavRestrictedArea-v0\n"),
        r"sweep file '.*sweep.yml' must hold a mapping, got \["),
    Bad("sweep-file-not-text", sweep_file(b"\x80\x81"), r"cannot read sweep file '.*sweep.yml'"),
    Bad("sweep-file-a-directory", command(SWEEP, "@adir"), r"cannot read sweep file '.*adir'"),
    Bad("sweep-policy-a-number", sweep_file("env: UavRestrictedArea-v0\npolicy: 5\n"),
        r"unknown policy 5; use baseline, random or sb3:PATH"),
    Bad("sweep-policy-missing-model",
        sweep_file("env: UavRestrictedArea-v0\npolicy: sb3:/nope.zip\n"),
        r"policy 'sb3:/nope.zip': no saved model at '/nope.zip'"),
    Bad("sweep-seed-list-with-a-negative",
        sweep_file("env: UavRestrictedArea-v0\nseeds: [0, -1]\n"),
        r"'seeds' must be a positive count or a non-empty list of ints >= 0, got \[0, -1\]"),
    Bad("sweep-train-timesteps-a-word", sweep_file(
        "env: UavRestrictedArea-v0\nkind: train\ntrain: {algo: ppo, timesteps: lots}\n"),
        r"train.timesteps must be a positive int, got 'lots'"),
    Bad("sweep-train-eval-seeds-negative", sweep_file(
        "env: UavRestrictedArea-v0\nkind: train\ntrain: {timesteps: 8, eval_seeds: -1}\n"),
        r"train.eval_seeds must be a positive int, got -1"),
    Bad("sweep-train-config-a-number", sweep_file(
        "env: UavRestrictedArea-v0\nkind: train\ntrain: {timesteps: 8, config: 3}\n"),
        r"train.config must be the path of a hyperparameter file, got 3"),
    Bad("sweep-group-by-empty-items", sweep_file("env: UavRestrictedArea-v0\n", "--group-by", ","),
        r"--group-by must be parameter names, comma-separated, with no empty items, got ','"),
    Bad("sweep-out-a-directory", command(SWEEP, "--env", "UavRestrictedArea-v0", "--out", "@adir"),
        r"--out '.*adir' is a directory; give a file name"),
    Bad("sweep-out-under-a-file",
        command(SWEEP, "--env", "UavRestrictedArea-v0", "--out", "@afile/r.jsonl"),
        r"--out '.*afile/r.jsonl': directory '.*afile' is a file"),
    Bad("train-out-a-file", command("experiments.train", "--out", "@afile"),
        r"--out '.*afile' is a file; give a directory"),
    Bad("train-seed-negative", command("experiments.train", "--out", "@o", "--seed", "-1"),
        r"--seed must be an int >= 0, got -1"),
    Bad("train-max-minutes-nan",
        command("experiments.train", "--out", "@o", "--max-minutes", "nan"),
        r"--max-minutes must be a positive number of minutes, got nan"),
    Bad("train-eval-episodes-zero",
        command("experiments.train", "--out", "@o", "--eval-episodes", "0"),
        r"--eval-episodes must be a positive count, got 0"),
    Bad("train-config-a-directory",
        command("experiments.train", "--out", "@o", "--config", "@adir"),
        r"cannot read hyperparameter file '.*adir'"),
    Bad("velocity-window-json-in-a-missing-directory",
        command("experiments.velocity_window", "--json", "@nope/v.json"),
        r"--json '.*nope/v.json': directory '.*nope' does not exist"),
    Bad("velocity-window-plots-a-file", command("experiments.velocity_window", "--plots", "@afile"),
        r"--plots '.*afile' is a file; give a directory"),
    Bad("learning-curve-missing-directory", command("experiments.learning_curve", "@nope"),
        r"directory '.*nope' does not exist; give a training run's --out"),
    Bad("learning-curve-a-file", command("experiments.learning_curve", "@afile"),
        r"directory '.*afile' is a file; give a training run's --out"),
    Bad("learning-curve-window-zero",
        command("experiments.learning_curve", "@adir", "--window", "0"),
        r"--window must be a positive count, got 0"),
    Bad("learning-curve-labels-miscounted",
        command("experiments.learning_curve", "@adir", "@adir", "--labels", "PPO"),
        r"--labels names 1 runs for 2 directories; give one name per directory"),
    Bad("demo-plot-a-file", command("experiments.flight_demo", "--plot", "@afile"),
        r"--plot '.*afile' is a file; give a directory"),
    Bad("map-command-resolution-zero", command("experiments.mapping_demo", "--resolution", "0"),
        r"argument --resolution: expected a number in \[0.01, 5\] m, got '0'"),
    Bad("map-plot-a-file", command("experiments.mapping_demo", "--plot", "@afile"),
        r"--plot '.*afile' is a file; give a directory"),
    Bad("uav-nav-unknown-command", command("experiments.cli", "fly"),
        r"argument command: invalid choice: 'fly' \(choose from 'evaluate', 'train'"),
    Bad("uav-nav-forwards-to-the-study", command("experiments.cli", "static-study", "--steps", ","),
        r"uav-nav static-study: error: argument --steps: .*\(an empty list\)"),
]  # fmt: skip

ROWS = POLICY_ROWS + MAP_ROWS + CONFIG_ROWS + COMMAND_ROWS


@pytest.mark.parametrize("row", [row.param() for row in ROWS])
def test_bad_api_input(row):
    check(row)
