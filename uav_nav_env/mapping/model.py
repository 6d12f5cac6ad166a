"""OctoMap's probabilistic sensor model and the three labels a map cell can carry."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from uav_nav_env._validate import is_real

__all__ = ["Label", "SensorModel", "logodds", "probability"]


class Label(IntEnum):
    """What a map cell is known to be; the values are the int8 codes of map windows."""

    UNKNOWN = -1
    FREE = 0
    OCCUPIED = 1


def logodds(p: float) -> float:
    """log(p / (1 - p)).

    >>> round(logodds(0.7), 4)
    0.8473
    """
    return math.log(p / (1.0 - p))


def probability(log_odds: float) -> float:
    """Inverse of ``logodds``."""
    return 1.0 - 1.0 / (1.0 + math.exp(log_odds))


def _f32(x: float) -> float:
    return float(np.float32(x))


@dataclass(frozen=True)
class SensorModel:
    """OctoMap's occupancy update model, in probabilities as OctoMap takes them.

    The defaults are OctoMap's: a hit adds log-odds 0.847 (p 0.7), a miss -0.405 (p 0.4), the
    value is clamped to [-2.0, 3.51] (p 0.1192 and 0.971), and a cell is occupied when its
    log-odds reaches the threshold 0 (p 0.5). Like OctoMap, a log-odds exactly at the
    threshold counts as occupied. The log-odds values are rounded to float32 as OctoMap
    stores them.

    Attributes:
        prob_hit: Occupancy probability of a cell a ray ended in.
        prob_miss: Occupancy probability of a cell a ray passed through.
        clamp_min: Lower clamping probability.
        clamp_max: Upper clamping probability.
        occupancy: Probability at and above which a cell is occupied.
    """

    prob_hit: float = 0.7
    prob_miss: float = 0.4
    clamp_min: float = 0.1192
    clamp_max: float = 0.971
    occupancy: float = 0.5

    def __post_init__(self) -> None:
        names = ("prob_hit", "prob_miss", "clamp_min", "clamp_max", "occupancy")
        for name in names:
            v = getattr(self, name)
            if not (is_real(v) and 0.0 < float(v) < 1.0):
                raise ValueError(f"{name} must be a probability in (0, 1), got {v!r}")
        if not self.prob_hit > 0.5 > self.prob_miss:
            raise ValueError(
                f"need prob_hit > 0.5 > prob_miss, got {self.prob_hit!r} and {self.prob_miss!r}"
            )
        if not self.clamp_min < self.occupancy < self.clamp_max:
            raise ValueError(
                "need clamp_min < occupancy < clamp_max, got "
                f"{self.clamp_min!r}, {self.occupancy!r}, {self.clamp_max!r}"
            )

    @property
    def log_hit(self) -> float:
        """Log-odds added by a hit."""
        return _f32(logodds(self.prob_hit))

    @property
    def log_miss(self) -> float:
        """Log-odds added by a miss (negative)."""
        return _f32(logodds(self.prob_miss))

    @property
    def log_min(self) -> float:
        """Lower clamp, log-odds."""
        return _f32(logodds(self.clamp_min))

    @property
    def log_max(self) -> float:
        """Upper clamp, log-odds."""
        return _f32(logodds(self.clamp_max))

    @property
    def log_occupancy(self) -> float:
        """Occupancy threshold, log-odds."""
        return _f32(logodds(self.occupancy))
