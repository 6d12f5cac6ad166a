"""The obstacle tracker: timestamped positions of moving obstacles.

It reports what a perception system that has already told the obstacles apart would: it
samples every obstacle's position at ``rate_hz`` (on the first physics step at or after each
tick, with the true time of that step), adds optional Gaussian noise, and releases a sample
only ``latency`` seconds after it was taken. ``window`` gives the last ``history`` released
samples per obstacle, newest first, as position relative to a point and age. Moving obstacles
are tracked, not mapped: the depth cameras do not see them.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uav_nav_env._validate import finite_number, positive_number

__all__ = ["ObstacleTracker", "TrackerConfig"]


@dataclass(frozen=True)
class TrackerConfig:
    """Rate, noise, latency and history of the obstacle tracker.

    Attributes:
        rate_hz: Samples per second per obstacle.
        noise_std: Standard deviation of the position noise per axis, m.
        latency: Delay from taking a sample to releasing it, s.
        history: Released samples per obstacle in a window (51 at 100 Hz cover 0.5 s).
    """

    rate_hz: float = 100.0
    noise_std: float = 0.0
    latency: float = 0.0
    history: int = 51

    def __post_init__(self) -> None:
        positive_number("rate_hz", self.rate_hz)
        for name in ("noise_std", "latency"):
            value = finite_number(name, getattr(self, name))
            if value < 0:
                raise ValueError(f"{name} must be >= 0, got {value!r}")
        if not (isinstance(self.history, int) and not isinstance(self.history, bool)):
            raise ValueError(f"history must be a positive int, got {self.history!r}")
        if self.history < 1:
            raise ValueError(f"history must be a positive int, got {self.history!r}")

    @property
    def span(self) -> float:
        """Time covered by a full window, s."""
        return (self.history - 1) / self.rate_hz


class ObstacleTracker:
    """Timestamped, optionally noisy and late position samples of ``count`` moving obstacles.

    Args:
        count: Number of obstacles tracked.
        config: Rate, noise, latency and history.
        rng: Generator for the noise (required when ``noise_std > 0``).

    >>> tracker = ObstacleTracker(1)
    >>> for n in range(5):
    ...     _ = tracker.observe(n * 0.01, [(0.5 * n * 0.01, 0.0, 2.0)])
    >>> w = tracker.window(0.04, (0.0, 0.0, 2.0))
    >>> w.shape, [round(float(v), 4) for v in w[0, 0]], round(float(w[0, 4, 3]), 2)
    ((1, 51, 4), [0.02, 0.0, 0.0, 0.0], 0.04)
    """

    def __init__(
        self,
        count: int,
        config: TrackerConfig | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        if not (isinstance(count, int) and count >= 0):
            raise ValueError(f"count must be an int >= 0, got {count!r}")
        self.config = config if config is not None else TrackerConfig()
        if self.config.noise_std > 0 and rng is None:
            raise ValueError("a noisy tracker needs an rng (numpy Generator)")
        self.count = count
        self._rng = rng
        # Enough samples for the history plus those still held back by the latency.
        keep = self.config.history + math.ceil(self.config.latency * self.config.rate_hz) + 2
        self._samples: deque[tuple[float, np.ndarray]] = deque(maxlen=keep)
        self._next_tick = 0

    def reset(self) -> None:
        """Forget every sample."""
        self._samples.clear()
        self._next_tick = 0

    @property
    def samples(self) -> list[tuple[float, np.ndarray]]:
        """Every sample kept, oldest first: (time, (count, 3) positions)."""
        return list(self._samples)

    def due(self, time: float) -> bool:
        """Whether a sample falls due at ``time`` (so callers may skip reading positions)."""
        return time + 1e-9 >= self._next_tick / self.config.rate_hz

    def observe(self, time: float, positions: Sequence[Sequence[float]]) -> bool:
        """Offer the true positions at ``time`` (call every physics step); True if sampled."""
        if not self.due(time):
            return False
        p = np.asarray(positions, dtype=np.float64).reshape(self.count, 3)
        if self.config.noise_std > 0:
            assert self._rng is not None
            p = p + self._rng.normal(0.0, self.config.noise_std, size=p.shape)
        self._samples.append((float(time), p))
        # The next tick after this time (a late call skips the ticks it missed).
        self._next_tick = math.floor(time * self.config.rate_hz + 1e-9) + 1
        return True

    def released(self, now: float) -> list[tuple[float, np.ndarray]]:
        """The samples visible at ``now`` (taken at least ``latency`` ago), newest first."""
        cutoff = now - self.config.latency + 1e-9
        out = []
        for s in reversed(self._samples):
            if s[0] <= cutoff:
                out.append(s)
                if len(out) == self.config.history:
                    break
        return out

    def window(self, now: float, origin: Sequence[float] | np.ndarray) -> np.ndarray:
        """The released samples relative to ``origin``: ``(count, history, 4)``.

        Per obstacle, newest first: (x, y, z) minus ``origin`` and the sample's age in seconds;
        rows past the samples released so far are zeros.
        """
        out = np.zeros((self.count, self.config.history, 4))
        samples = self.released(now)
        if samples:
            n = len(samples)
            out[:, :n, :3] = np.stack([p for _, p in samples], axis=1) - np.asarray(origin)
            out[:, :n, 3] = now - np.array([t for t, _ in samples])
        return out
