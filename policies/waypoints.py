"""The next-waypoint rule the paper's cognition uses: a step per axis towards a goal."""

from __future__ import annotations

import numpy as np

__all__ = ["axis_step", "straight_step"]


def axis_step(position: np.ndarray, goal: np.ndarray, step: np.ndarray | float) -> np.ndarray:
    """Offset to the next waypoint: each axis moves towards the goal by at most ``step``.

    The paper: "the algorithm will increase or decrease with a configurable step size in the
    corresponding axis according to the difference". Near the goal the offset lands on it.

    >>> axis_step(np.zeros(3), np.array([5.0, 0.4, -2.0]), 1.0).tolist()
    [1.0, 0.4, -1.0]
    """
    s = np.broadcast_to(np.asarray(step, dtype=np.float64), (3,))
    return np.clip(np.asarray(goal, dtype=np.float64) - position, -s, s)


def straight_step(position: np.ndarray, goal: np.ndarray, step: float) -> np.ndarray:
    """Offset of at most ``step`` metres straight towards the goal (the fallback rule)."""
    d = np.asarray(goal, dtype=np.float64) - position
    n = float(np.linalg.norm(d))
    return d if n <= step else d * (step / n)
