"""Reading the envs' observations: what a policy may know, decoded into named values.

Policies see only this: odometry, the target relative to the UAV, the map window, the known
zones and the obstacle tracks. Nothing here reaches into an env.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from uav_nav_env.geometry.planar import Rect

__all__ = ["Decoded", "batch_size", "decode", "select"]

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


def batch_size(obs: Mapping[str, np.ndarray]) -> int | None:
    """Number of envs in a batched observation, or None for a single one."""
    state = np.asarray(obs["state"])
    if state.ndim == 1:
        return None
    if state.ndim == 2:
        return int(state.shape[0])
    raise ValueError(f"obs['state'] must have shape (13,) or (n, 13), got {state.shape}")


def select(obs: Mapping[str, np.ndarray], i: int | None) -> dict[str, np.ndarray]:
    """Env ``i``'s observation from a batch (``None``: the observation is a single one)."""
    return {k: (np.asarray(v) if i is None else np.asarray(v)[i]) for k, v in obs.items()}


def decode(obs: Mapping[str, np.ndarray]) -> Decoded:
    """Decode one env's observation (see the env docstring's table)."""
    for key in ("state", "target", "zones"):
        if key not in obs:
            raise ValueError(f"observation lacks {key!r}; got keys {sorted(obs)}")
    state = np.asarray(obs["state"], dtype=np.float64)
    if state.shape != (13,) or not np.all(np.isfinite(state)):
        raise ValueError(f"obs['state'] must be 13 finite numbers, got shape {state.shape}")
    position = state[:3]
    target = position + np.asarray(obs["target"], dtype=np.float64)
    raw = np.asarray(obs["zones"], dtype=np.float64).reshape(-1, ZONE_FIELDS)
    zones = tuple(
        Rect(position[0] + z[0], position[0] + z[1], position[1] + z[2], position[1] + z[3])
        for z in raw
        if z[4] > 0.5
    )
    return Decoded(position=position, velocity=state[3:6], target=target, zones=zones)
