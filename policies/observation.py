"""Reading the envs' observations: what a policy may know, decoded into named values.

Policies see only this: odometry, the target relative to the UAV, the map window, the known
zones and the obstacle tracks. Nothing here reaches into an env.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from uav_nav_env.geometry.planar import Rect

__all__ = ["Decoded", "batch_size", "check_observation", "decode", "select"]

STATE_SIZE = 13
TARGET_SIZE = 3
ZONE_FIELDS = 5


@dataclass(frozen=True)
class Decoded:
    """One env's observation in world coordinates.

    Attributes:
        position: UAV position, m.
        velocity: UAV world velocity, m/s.
        target: Target position, m.
        zones: The valid restricted areas, absolute.
    """

    position: np.ndarray
    velocity: np.ndarray
    target: np.ndarray
    zones: tuple[Rect, ...]


def _all_finite(a: np.ndarray) -> bool:
    # A dot product is NaN or inf when any value is, and costs a third of isfinite().all();
    # only when it is not finite (or overflowed) is each value looked at.
    flat = a.ravel()
    return math.isfinite(flat.dot(flat)) or bool(np.isfinite(flat).all())


def _envs(n: int | None) -> str:
    return "one env (unbatched)" if n is None else f"a batch of {n}"


def check_observation(obs: object, sizes: Mapping[str, tuple[int, str]]) -> int | None:
    """Check the blocks a policy reads and return the batch size (None for one observation).

    Args:
        obs: One env's observation or a vector env's batch: a mapping of arrays.
        sizes: Each key the policy reads, with its number of values per env and how that
            number is made up (for the message), such as ``(20, "4 zones x 5")``. A size of
            ``-ZONE_FIELDS`` stands for any multiple of ``ZONE_FIELDS``.

    Raises:
        ValueError: Naming the key, what it holds and what is allowed: a missing key, values
            that are not numbers, a wrong size, NaN or infinity, or blocks of a batch that
            disagree on the number of envs.
    """
    if not isinstance(obs, Mapping):
        raise ValueError(
            f"the observation must be a dict of arrays with keys {sorted(sizes)}, "
            f"got {type(obs).__name__}"
        )
    n: int | None = None
    first = ""
    for key, (size, what) in sizes.items():
        if key not in obs:
            raise ValueError(
                f"the observation lacks {key!r}; the policy reads {sorted(sizes)}, "
                f"got keys {sorted(map(str, obs))}"
            )
        value = obs[key]
        a = value if isinstance(value, np.ndarray) else np.asarray(value)
        if a.dtype.kind not in "fiu":
            raise ValueError(
                f"obs[{key!r}] must hold numbers (an int or float array), got {a.dtype} "
                f"values {value!r:.80}"
            )
        shape = a.shape
        count = shape[-1] if len(shape) in (1, 2) else -1
        fits = count % ZONE_FIELDS == 0 if size == -ZONE_FIELDS else count == size
        if not fits:
            expected = f"a multiple of {ZONE_FIELDS}" if size < 0 else f"{what}"
            per = " per env" if len(shape) == 2 else ""
            raise ValueError(
                f"obs[{key!r}] has {count if count >= 0 else a.size} values{per}, expected "
                f"{expected}, as shape (k,) for one env or (n, k) for n envs; got shape {shape}"
            )
        here = shape[0] if len(shape) == 2 else None
        if not first:
            n, first = here, key
        elif here != n:
            raise ValueError(
                "the observation's blocks disagree on the number of envs: "
                f"obs[{first!r}] is for {_envs(n)} and obs[{key!r}] for {_envs(here)} "
                f"(shapes {np.shape(obs[first])} and {shape}); a batch stacks every block"
            )
        if a.dtype.kind == "f" and not _all_finite(a):
            bad = np.argwhere(~np.isfinite(a))[0].tolist()
            raise ValueError(f"obs[{key!r}] must be finite, got {a[tuple(bad)]} at index {bad}")
    if n == 0:
        raise ValueError(f"the observation is a batch of 0 envs (obs[{first!r}] has shape "
                         f"{np.shape(obs[first])}); pass at least one")  # fmt: skip
    return n


DECODED = {
    "state": (STATE_SIZE, f"{STATE_SIZE}"),
    "target": (TARGET_SIZE, f"{TARGET_SIZE}"),
    "zones": (-ZONE_FIELDS, f"a multiple of {ZONE_FIELDS}"),
}
"""What :func:`decode` reads (any number of zones)."""


def batch_size(obs: Mapping[str, np.ndarray]) -> int | None:
    """Number of envs in a batched observation, or None for a single one."""
    return check_observation(obs, {"state": DECODED["state"]})


def select(obs: Mapping[str, np.ndarray], i: int | None) -> dict[str, np.ndarray]:
    """Env ``i``'s observation from a batch (``None``: the observation is a single one)."""
    return {k: (np.asarray(v) if i is None else np.asarray(v)[i]) for k, v in obs.items()}


def decode(obs: Mapping[str, np.ndarray], *, check: bool = True) -> Decoded:
    """Decode one env's observation (see the env docstring's table).

    Args:
        obs: One env's observation.
        check: Check ``state``, ``target`` and ``zones`` first (see
            :func:`check_observation`); off only where the caller has checked them.
    """
    if check and check_observation(obs, DECODED) is not None:
        raise ValueError(
            f"decode takes one env's observation, got a batch (obs['state'] has shape "
            f"{np.shape(obs['state'])}); decode each env's, select(obs, i)"
        )
    state = np.asarray(obs["state"], dtype=np.float64)
    position = state[:3]
    target = position + np.asarray(obs["target"], dtype=np.float64)
    raw = np.asarray(obs["zones"], dtype=np.float64).reshape(-1, ZONE_FIELDS)
    zones = tuple(
        Rect(position[0] + z[0], position[0] + z[1], position[1] + z[2], position[1] + z[3])
        for z in raw
        if z[4] > 0.5
    )
    return Decoded(position=position, velocity=state[3:6], target=target, zones=zones)
