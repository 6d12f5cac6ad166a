"""A stable-baselines3 features extractor for the envs' observation (needs the ``learn`` extra).

``local_map`` is a 3-D grid of labels (-1 unknown, 0 free, 1 occupied), flattened in C order
over (x, y, z); a small 3-D CNN reads it as one channel. The other keys (``state``, ``target``,
``zones``, ``obstacles``) are vectors, scaled by fixed typical magnitudes, concatenated and
passed through a small MLP (fixed scales, not running statistics, so a saved model needs
nothing beside it to be evaluated). The MLP also gets the target's unit direction and
``log1p`` of its distance: the target offset scaled by 50 m changes by little per metre, and
"fly towards the target" is then one linear map of the input. The two feature vectors are
concatenated. Saved models refer to this class by its path, so it lives in
an importable module; nothing under ``uav_nav_env`` imports torch.

Use with ``MultiInputPolicy``: ``policy_kwargs={"features_extractor_class": UavFeatures,
"features_extractor_kwargs": {"window_shape": env.unwrapped.window_shape}}``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

__all__ = ["LearningFeatures", "UavFeatures"]

VECTOR_KEYS = ("state", "target", "zones", "obstacles")


class UavFeatures(BaseFeaturesExtractor):
    """3-D CNN over ``local_map`` plus an MLP over the vector keys.

    Args:
        observation_space: The env's ``Dict`` observation space.
        window_shape: The map window's (nx, ny, nz) (the env's ``window_shape``).
        map_features: Width of the map branch's output.
        vector_features: Width of the vector branch's output.
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        window_shape: tuple[int, int, int] = (21, 21, 11),
        map_features: int = 64,
        vector_features: int = 64,
    ) -> None:
        shape = _window_shape(observation_space, window_shape)
        missing = [k for k in VECTOR_KEYS if k not in observation_space.spaces]
        if missing:
            raise ValueError(f"observation space lacks {missing}")
        super().__init__(observation_space, features_dim=map_features + vector_features)
        self.window_shape = shape
        self.map_net = _map_net(map_features)
        scale = _vector_scale(observation_space)
        self.register_buffer("inv_scale", torch.as_tensor(1.0 / scale, dtype=torch.float32))
        n_vec = scale.size + 4  # + the target's unit direction and log-distance
        self.vector_net = nn.Sequential(
            nn.Linear(n_vec, 128), nn.ReLU(), nn.Linear(128, vector_features), nn.ReLU()
        )

    def forward(self, observations: dict[str, torch.Tensor]) -> Any:
        """Features of a batch of observations."""
        grid = observations["local_map"].reshape(-1, 1, *self.window_shape)
        vectors = torch.cat([observations[k].flatten(start_dim=1) for k in VECTOR_KEYS], dim=1)
        inv_scale: torch.Tensor = self.inv_scale  # type: ignore[assignment]
        target = observations["target"].flatten(start_dim=1)
        distance = torch.linalg.vector_norm(target, dim=1, keepdim=True)
        direction = target / distance.clamp_min(1e-3)
        inputs = torch.cat([vectors * inv_scale, direction, torch.log1p(distance)], dim=1)
        return torch.cat([self.map_net(grid), self.vector_net(inputs)], dim=1)


class LearningFeatures(BaseFeaturesExtractor):
    """3-D CNN over ``local_map`` plus an MLP over the learning observation's features.

    For ``observation="learning"`` (features already at about unit scale, see
    ``uav_nav_env.envs.learning_obs``), best with ``map_frame="task"`` so the window turns with
    the features' frame. Every key but ``local_map`` goes to the MLP, in sorted order.

    Args:
        observation_space: The env's ``Dict`` observation space (it must hold ``local_map``).
        window_shape: The map window's (nx, ny, nz) (the env's ``window_shape``).
        map_features: Width of the map branch's output.
        vector_features: Width of the vector branch's output.
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        window_shape: tuple[int, int, int] = (21, 21, 21),
        map_features: int = 64,
        vector_features: int = 64,
    ) -> None:
        if "local_map" not in observation_space.spaces:
            raise ValueError("LearningFeatures needs an observation space with local_map")
        shape = _window_shape(observation_space, window_shape)
        super().__init__(observation_space, features_dim=map_features + vector_features)
        self.window_shape = shape
        self.keys = sorted(k for k in observation_space.spaces if k != "local_map")
        n_vec = sum(_size(observation_space[k]) for k in self.keys)
        self.map_net = _map_net(map_features)
        self.vector_net = nn.Sequential(
            nn.Linear(n_vec, 128), nn.ReLU(), nn.Linear(128, vector_features), nn.ReLU()
        )

    def forward(self, observations: dict[str, torch.Tensor]) -> Any:
        """Features of a batch of observations."""
        grid = observations["local_map"].reshape(-1, 1, *self.window_shape)
        vectors = torch.cat([observations[k].flatten(start_dim=1) for k in self.keys], dim=1)
        return torch.cat([self.map_net(grid), self.vector_net(vectors)], dim=1)


def _window_shape(
    observation_space: spaces.Dict, window_shape: tuple[int, int, int]
) -> tuple[int, ...]:
    """The window's shape, refused unless ``local_map`` holds exactly that many cells."""
    if "local_map" not in observation_space.spaces:
        raise ValueError(
            "these features need an observation space with local_map (the map window), got "
            f"the keys {sorted(observation_space.spaces)}"
        )
    shape = tuple(int(v) for v in window_shape)
    size = _size(observation_space["local_map"])
    if len(shape) != 3 or size != int(np.prod(shape)):
        raise ValueError(
            f"local_map of shape {size} does not hold a {window_shape} window; pass the "
            "env's window_shape"
        )
    return shape


def _map_net(features: int) -> nn.Module:
    """The map branch: two strided 3-D convolutions, pooled to 2 x 2 x 2, then a layer."""
    return nn.Sequential(
        nn.Conv3d(1, 8, kernel_size=3, stride=2, padding=1),
        nn.ReLU(),
        nn.Conv3d(8, 16, kernel_size=3, stride=2, padding=1),
        nn.ReLU(),
        nn.AdaptiveAvgPool3d(2),
        nn.Flatten(),
        nn.Linear(16 * 8, features),
        nn.ReLU(),
    )


def _vector_scale(observation_space: spaces.Dict) -> np.ndarray:
    """Fixed typical magnitudes of the vector keys, so they reach the MLP near unit size.

    Positions 50 m (obstacle offsets 20 m), velocities and body rates 5 (m/s, rad/s), the
    quaternion, the zones' valid flag and the obstacle samples' ages (s) 1.
    """
    state = [50.0] * 3 + [5.0] * 3 + [1.0] * 4 + [5.0] * 3
    n_zones = _size(observation_space["zones"]) // 5
    n_tracks = _size(observation_space["obstacles"]) // 4
    parts = [
        np.asarray(state),
        np.full(3, 50.0),
        np.tile([50.0, 50.0, 50.0, 50.0, 1.0], n_zones),
        np.tile([20.0, 20.0, 20.0, 1.0], n_tracks),
    ]
    return np.concatenate(parts)


def _size(space: spaces.Space[Any]) -> int:
    shape = space.shape
    return 0 if shape is None else int(np.prod(shape))
