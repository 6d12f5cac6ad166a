"""Hand-made obstacle blocks, in the layout of the observation's ``obstacles`` entry."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def tracks(
    position: Sequence[float],
    velocity: Sequence[float],
    rate: float = 100.0,
    history: int = 51,
    slots: int = 2,
) -> np.ndarray:
    """An obstacle block: one obstacle at ``position`` now (relative), moving at ``velocity``.

    Row ``k`` of slot 0 is where the obstacle was ``k / rate`` seconds ago, with that age in
    its last column; the other slots are empty (zeros).
    """
    out = np.zeros((slots, history, 4))
    for k in range(history):
        age = k / rate
        out[0, k, :3] = np.asarray(position) - np.asarray(velocity) * age
        out[0, k, 3] = age
    return out
