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

from uav_nav_env._validate import finite_number, finite_triple, integer, number_in

__all__ = [
    "MAX_HISTORY",
    "MAX_LATENCY",
    "MAX_NOISE_STD",
    "MAX_RATE_HZ",
    "MAX_TRACKED",
    "MIN_RATE_HZ",
    "ObstacleTracker",
    "TrackerConfig",
]

MIN_RATE_HZ, MAX_RATE_HZ = 1.0, 1000.0
"""Sampling rates the tracker takes, Hz. Below 1 Hz an obstacle at the scenarios' speeds moves
more than a metre between samples, half the 2 m the scenarios keep between vehicles at the start;
above 1 kHz it samples faster than any physics rate the envs run at (240 Hz by default), and
samples are only taken on physics steps."""
MAX_NOISE_STD = 1.0
"""Largest position noise per axis, m: beyond it the track says less about where an obstacle
is than the 2 m separation the scenarios keep between vehicles at the start."""
MAX_LATENCY = 1.0
"""Longest delay before a sample is released, s. A track more than a second old is a metre
or more behind an obstacle at the scenarios' speeds, and a latency as long as an episode (60 s)
would hide every obstacle for all of it without a word; the tracker also keeps
``latency * rate_hz`` samples in flight, so this bounds its memory."""
MAX_TRACKED = 1000
"""Most obstacles one tracker follows (the envs track at most ``max_obstacles``)."""
MAX_HISTORY = 1000
"""Most samples per obstacle a window may hold (10 s at 100 Hz); the observation holds
``max_obstacles * history * 4`` values, so this bounds its size."""


@dataclass(frozen=True)
class TrackerConfig:
    """Rate, noise, latency and history of the obstacle tracker.

    Each has a range (see ``MIN_RATE_HZ``, ``MAX_RATE_HZ``, ``MAX_NOISE_STD``, ``MAX_LATENCY``
    and ``MAX_HISTORY`` for why); a value outside it, a string, ``None``, a bool or NaN
    raises ``ValueError`` naming the field, the value and the range.

    Attributes:
        rate_hz: Samples per second per obstacle, in [1, 1000] Hz.
        noise_std: Standard deviation of the position noise per axis, in [0, 1] m.
        latency: Delay from taking a sample to releasing it, in [0, 1] s.
        history: Released samples per obstacle in a window, in [1, 1000] (51 at 100 Hz cover
            0.5 s).

    >>> TrackerConfig(latency=1e9)
    Traceback (most recent call last):
    ...
    ValueError: latency must be a number in [0, 1] s, got 1000000000.0
    """

    rate_hz: float = 100.0
    noise_std: float = 0.0
    latency: float = 0.0
    history: int = 51

    def __post_init__(self) -> None:
        rate = number_in("rate_hz", self.rate_hz, MIN_RATE_HZ, MAX_RATE_HZ, "Hz")
        object.__setattr__(self, "rate_hz", rate)
        object.__setattr__(
            self, "noise_std", number_in("noise_std", self.noise_std, 0.0, MAX_NOISE_STD, "m")
        )
        object.__setattr__(
            self, "latency", number_in("latency", self.latency, 0.0, MAX_LATENCY, "s")
        )
        object.__setattr__(self, "history", integer("history", self.history, 1, MAX_HISTORY))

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
        self.count = integer("count", count, 0, MAX_TRACKED)
        if config is not None and not isinstance(config, TrackerConfig):
            raise ValueError(f"config must be a TrackerConfig or None, got {config!r}")
        self.config = config if config is not None else TrackerConfig()
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy Generator or None, got {rng!r}")
        if self.config.noise_std > 0 and rng is None:
            raise ValueError("a noisy tracker needs an rng (numpy Generator)")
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
        """Offer the true positions at ``time`` (call every physics step); True if sampled.

        Raises:
            ValueError: ``time`` is not a finite number, or ``positions`` are not ``count``
                rows of 3 finite numbers.
        """
        if not self.due(finite_number("time", time)):
            return False
        p = _positions(positions, self.count)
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

        Raises:
            ValueError: ``now`` is not a finite number or ``origin`` not 3 finite numbers.
        """
        now = finite_number("now", now)
        o = np.asarray(finite_triple("origin", origin))
        out = np.zeros((self.count, self.config.history, 4))
        samples = self.released(now)
        if samples:
            n = len(samples)
            out[:, :n, :3] = np.stack([p for _, p in samples], axis=1) - o
            out[:, :n, 3] = now - np.array([t for t, _ in samples])
        return out


def _positions(positions: Sequence[Sequence[float]], count: int) -> np.ndarray:
    """``positions`` as a ``(count, 3)`` float array, or a ``ValueError`` saying what is wrong."""
    try:
        p = np.asarray(positions)
    except (TypeError, ValueError):  # ragged
        p = None
    if p is not None and p.dtype.kind in "iu":
        p = p.astype(np.float64)
    if p is None or p.dtype.kind != "f" or p.shape not in ((count, 3), (count * 3,)):
        raise ValueError(
            f"positions must be {count} rows of 3 numbers (x, y, z), one per obstacle, "
            f"got {positions!r}"
        )
    if not np.all(np.isfinite(p)):
        raise ValueError(f"positions must be finite, got {p.tolist()}")
    return p.astype(np.float64, copy=False).reshape(count, 3)
