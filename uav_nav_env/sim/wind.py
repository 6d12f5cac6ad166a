"""Wind: a steady wind, discrete 1-cosine gusts and Dryden turbulence, sampled per physics step.

The wind is one vector for the whole world (no spatial variation), the sum of three parts:

* **steady**: a constant vector, m/s, world frame.
* **gusts**: discrete gusts of the 1-cosine shape (MIL-F-8785C, 3.7.4): each rises from zero
  to ``amplitude`` and back over ``duration`` seconds, ``amplitude / 2 (1 - cos(2 pi t /
  duration))``, horizontal, in a direction drawn uniformly at random. They start at random
  times, a Poisson process with ``interval`` seconds between starts on average (exponential
  gaps), so two gusts may overlap and add.
* **turbulence**: the Dryden model's low-altitude form (MIL-F-8785C, 3.7.2; MIL-HDBK-1797,
  the form RotorPy's and the RotorS forks' wind models take), translational components only.
  From the height ``h`` and the wind speed ``W20`` at 6 m (20 ft), in feet as the standard
  writes them: intensities ``sigma_w = 0.1 W20``, ``sigma_u = sigma_v = sigma_w / (0.177 +
  0.000823 h)^0.4``; length scales ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``.
  The components are white noise through the shaping filters, with ``T = L / V`` for the
  airspeed ``V`` at which the air moves past the vehicle (a hovering vehicle sees the
  turbulence carried by the mean wind: Taylor's frozen turbulence),

  * longitudinal ``H_u(s) = sigma_u sqrt(2 T_u / pi) / (1 + T_u s)``,
  * lateral and vertical ``H(s) = sigma sqrt(T / pi) (1 + sqrt(3) T s) / (1 + T s)^2``,

  so ``u`` has the autocorrelation ``sigma_u^2 exp(-tau / T_u)`` and ``v``, ``w`` have
  ``sigma^2 (1 - tau / (2 T)) exp(-tau / T)``. Each filter is discretised exactly for the
  physics step (the zero-order-hold-free exact form for continuous white noise: the state
  transition ``exp(A dt)`` and the noise covariance integrated over the step, drawn through
  its Cholesky factor), and starts in its stationary distribution, so every sample has the
  intended statistics at any step length, from the first one. ``u`` lies along the steady
  wind's horizontal direction (world x if it has none), ``v`` to its left, ``w`` up.

Everything random comes from one seed: ``Wind(config, seed, dt)`` gives the same samples for
the same seed, bit for bit. The vehicle meets the wind through drag on its air-relative
velocity (see ``uav_nav_env.flight``); its controller is never told the wind.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from uav_nav_env._jit import inline_kernel, kernel
from uav_nav_env._validate import (
    check_keys,
    finite_triple,
    integer,
    is_real,
    number_in,
    scalar,
)

__all__ = [
    "MAX_WIND_SPEED",
    "GustConfig",
    "TurbulenceConfig",
    "Wind",
    "WindConfig",
    "dryden_scales",
]

FT = 0.3048
"""One foot, m."""
MAX_WIND_SPEED = 30.0
"""Largest steady wind, gust amplitude and ``W20``, m/s (a gale; far beyond what the presets
can hold)."""
NOISE_BLOCK = 4096
"""Physics steps of white noise drawn at a time."""

_STEADY_KEYS = ("steady", "gusts", "turbulence", "airframe_drag", "seed")
_GUST_KEYS = ("amplitude", "duration", "interval")
_TURBULENCE_KEYS = ("w20", "height", "airspeed")


Triple = tuple[float, float, float]


def dryden_scales(w20: float, height: float) -> tuple[Triple, Triple]:
    """The low-altitude Dryden intensities and length scales at ``height`` (m) for ``w20`` (m/s).

    Returns:
        ((sigma_u, sigma_v, sigma_w) m/s, (L_u, L_v, L_w) m).

    >>> sigma, length = dryden_scales(5.0, 2.0)
    >>> [round(s, 3) for s in sigma], [round(x, 2) for x in length]
    ([0.988, 0.988, 0.5], [15.41, 15.41, 2.0])
    """
    h_ft = height / FT
    d = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * w20
    sigma_u = sigma_w / d**0.4
    length_u = h_ft / d**1.2 * FT
    return (sigma_u, sigma_u, sigma_w), (length_u, length_u, height)


MIN_AIRSPEED = 0.1
"""The slowest airspeed the turbulence filters take, m/s. Their time constants ``L / V`` are then
minutes to an hour (the turbulence barely changes over an episode); slower, the filters' states
overflow."""


def _number(name: str, value: object, lo: float, hi: float, unit: str, open_lo: bool) -> float:
    return number_in(name, scalar(value), lo, hi, unit, open_lo=open_lo)


@dataclass(frozen=True)
class GustConfig:
    """Discrete 1-cosine gusts at random times (see the module docstring).

    Attributes:
        amplitude: Peak speed of each gust, m/s, in (0, 30].
        duration: Length of each gust, rise and fall, s, in (0, 60].
        interval: Mean time between gust starts, s, in (0, 3600].
    """

    amplitude: float
    duration: float
    interval: float

    def __post_init__(self) -> None:
        for name, hi, unit in (("amplitude", MAX_WIND_SPEED, "m/s"), ("duration", 60.0, "s"),
                               ("interval", 3600.0, "s")):  # fmt: skip
            value = _number(f"wind gusts {name}", getattr(self, name), 0.0, hi, unit, True)
            object.__setattr__(self, name, value)


@dataclass(frozen=True)
class TurbulenceConfig:
    """Dryden turbulence, low-altitude form (see the module docstring).

    Attributes:
        w20: Wind speed at 6 m (20 ft), m/s, in (0, 30]: it sets the intensities.
        height: Height the length scales and intensities are taken at, m, in [1, 300] (the
            low-altitude form holds up to 1000 ft); fixed for the episode. 2 m by default,
            the height the scenarios fly at.
        airspeed: Speed at which the air moves past the vehicle, m/s, in
            [``MIN_AIRSPEED``, 50]: the filters' time constants are ``L / airspeed``.
            ``None``: the steady wind's speed (at least ``MIN_AIRSPEED``), or ``w20`` when
            there is no steady wind.
    """

    w20: float
    height: float = 2.0
    airspeed: float | None = None

    def __post_init__(self) -> None:
        w20 = _number("wind turbulence w20", self.w20, 0.0, MAX_WIND_SPEED, "m/s", True)
        height = _number("wind turbulence height", self.height, 1.0, 300.0, "m", False)
        object.__setattr__(self, "w20", w20)
        object.__setattr__(self, "height", height)
        if self.airspeed is not None:
            v = _number("wind turbulence airspeed", self.airspeed, MIN_AIRSPEED, 50.0, "m/s", False)
            object.__setattr__(self, "airspeed", v)


@dataclass(frozen=True)
class WindConfig:
    """The wind of an env's episodes; ``WindConfig.of`` reads it from a mapping.

    Attributes:
        steady: Steady wind (x, y, z), m/s, world frame, at most 30 m/s.
        gusts: ``GustConfig`` or ``None`` (no gusts).
        turbulence: ``TurbulenceConfig`` or ``None`` (no turbulence).
        airframe_drag: The airframe's drag coefficients (body x, y, z), N/(m/s)^2, each in
            [0, 1]; ``None``: the vehicle's own if it has any, else the preset's estimate in
            ``uav_nav_env.vehicle.AIRFRAME_DRAG``, else none.
        seed: Seed of the gusts and the turbulence, an int >= 0; ``None``: drawn from the
            env's generator at each reset (and recorded in ``info["scenario"]``).
    """

    steady: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gusts: GustConfig | None = None
    turbulence: TurbulenceConfig | None = None
    airframe_drag: tuple[float, float, float] | None = None
    seed: int | None = None

    def __post_init__(self) -> None:
        steady = finite_triple("wind steady", self.steady)
        if math.hypot(*steady) > MAX_WIND_SPEED:
            raise ValueError(
                f"wind steady must be at most {MAX_WIND_SPEED:g} m/s, got {steady} "
                f"({math.hypot(*steady):.3g} m/s)"
            )
        object.__setattr__(self, "steady", steady)
        for name, cls in (("gusts", GustConfig), ("turbulence", TurbulenceConfig)):
            value = getattr(self, name)
            if value is not None and not isinstance(value, cls):
                raise ValueError(f"wind {name} must be a {cls.__name__} or None, got {value!r}")
        if self.airframe_drag is not None:
            drag = finite_triple("wind airframe_drag", self.airframe_drag)
            if not all(0.0 <= c <= 1.0 for c in drag):
                raise ValueError(
                    f"wind airframe_drag must be 3 numbers in [0, 1] N/(m/s)^2 (body x, y, z), "
                    f"got {drag}"
                )
            object.__setattr__(self, "airframe_drag", drag)
        if self.seed is not None:
            object.__setattr__(self, "seed", integer("wind seed", scalar(self.seed), 0))

    @classmethod
    def of(cls, value: object, what: str = "wind") -> WindConfig | None:
        """A config from a ``WindConfig``, a mapping or ``None`` (no wind: returns ``None``).

        The mapping's keys: ``steady`` (3 numbers), ``gusts`` (a mapping of ``amplitude``,
        ``duration``, ``interval``), ``turbulence`` (a mapping of ``w20`` and optionally
        ``height``, ``airspeed``), ``airframe_drag`` (3 numbers) and ``seed``, each optional;
        an unknown key is refused by name. ``what`` names the value in errors.

        >>> WindConfig.of({"steady": [5, 0, 0]}).steady
        (5.0, 0.0, 0.0)
        """
        if value is None or isinstance(value, WindConfig):
            return value
        if not isinstance(value, Mapping):
            raise ValueError(
                f"{what} must be None, a WindConfig or a mapping with keys "
                f"{list(_STEADY_KEYS)}, got {value!r}"
            )
        check_keys(value, _STEADY_KEYS, (), what)
        parts: dict[str, Any] = dict(value)
        for key, part, keys, required in (
            ("gusts", GustConfig, _GUST_KEYS, _GUST_KEYS),
            ("turbulence", TurbulenceConfig, _TURBULENCE_KEYS, ("w20",)),
        ):
            sub = parts.get(key)
            if sub is not None and not isinstance(sub, part):
                check_keys(sub, keys, required, f"{what} {key}")
                parts[key] = part(**sub)
        if "steady" in parts and parts["steady"] is None:
            raise ValueError(f"{what} steady must be 3 numbers (x, y, z), got None")
        return cls(**parts)

    def to_dict(self) -> dict[str, Any]:
        """The config as plain JSON-serialisable values (what ``of`` reads back)."""
        out: dict[str, Any] = {"steady": list(self.steady)}
        if self.gusts is not None:
            g = self.gusts
            out["gusts"] = {"amplitude": g.amplitude, "duration": g.duration,
                            "interval": g.interval}  # fmt: skip
        if self.turbulence is not None:
            t = self.turbulence
            out["turbulence"] = {"w20": t.w20, "height": t.height, "airspeed": t.airspeed}
        if self.airframe_drag is not None:
            out["airframe_drag"] = list(self.airframe_drag)
        if self.seed is not None:
            out["seed"] = self.seed
        return out

    @property
    def turbulence_airspeed(self) -> float:
        """The airspeed the turbulence filters use, m/s (see ``TurbulenceConfig.airspeed``)."""
        t = self.turbulence
        if t is None:
            return 0.0
        if t.airspeed is not None:
            return t.airspeed
        speed = math.hypot(*self.steady)
        return max(speed, MIN_AIRSPEED) if speed > 0.0 else t.w20

    @property
    def turbulence_axes(self) -> tuple[float, float]:
        """The unit horizontal direction (x, y) of the turbulence's longitudinal component."""
        sx, sy = self.steady[0], self.steady[1]
        n = math.hypot(sx, sy)
        return (sx / n, sy / n) if n > 0.0 else (1.0, 0.0)


def _lower_gamma_integral(n: int, c: float, h: float) -> float:
    """``int_0^h t^n exp(-c t) dt`` without cancellation (a series of positive terms)."""
    x = c * h
    # n! / c^(n+1) * exp(-x) * sum_{k > n} x^k / k!
    term = x ** (n + 1) / math.factorial(n + 1)
    total = 0.0
    k = n + 1
    while term > 1e-18 * total or k < n + 3:
        total += term
        k += 1
        term *= x / k
        if k > 2000:
            break
    return math.factorial(n) / c ** (n + 1) * math.exp(-x) * total


def _second_order(sigma: float, tau: float, dt: float) -> np.ndarray:
    """Exact discretisation of ``sigma sqrt(T/pi) (1 + sqrt(3) T s) / (1 + T s)^2``.

    States ``x1' = -x1 / T + n``, ``x2' = -x2 / T + x1`` for white noise ``n`` of unit
    intensity, output ``y = K (sqrt(3) T x1 + (1 - sqrt(3)) x2) / T^2`` with ``K = sigma
    sqrt(T)`` (the ``1 / pi`` of the spectrum's one-sided convention is the unit intensity's
    two-sided one). Returns [phi, phi * dt, l11, l21, l22, c1, c2, p11, p21, p22]: the
    transition ``phi [[1, 0], [dt, 1]]``, the step noise's Cholesky factor, the output
    coefficients and the stationary covariance's Cholesky factor.
    """
    c = 2.0 / tau
    q11 = _lower_gamma_integral(0, c, dt)
    q12 = _lower_gamma_integral(1, c, dt)
    q22 = _lower_gamma_integral(2, c, dt)
    l11 = math.sqrt(q11)
    l21 = q12 / l11
    l22 = math.sqrt(max(q22 - l21 * l21, 0.0))
    phi = math.exp(-dt / tau)
    k = sigma * math.sqrt(tau)
    c1 = k * math.sqrt(3.0) / tau
    c2 = k * (1.0 - math.sqrt(3.0)) / (tau * tau)
    # Stationary covariance [[T/2, T^2/4], [T^2/4, T^3/4]] and its Cholesky factor.
    p11 = math.sqrt(tau / 2.0)
    p21 = (tau * tau / 4.0) / p11
    p22 = math.sqrt(tau**3 / 4.0 - p21 * p21)
    return np.array([phi, phi * dt, l11, l21, l22, c1, c2, p11, p21, p22])


@inline_kernel
def _advance_second_order(
    state: np.ndarray, j: int, coef: np.ndarray, b: int, n1: float, n2: float
) -> None:
    x1 = state[j]
    x2 = state[j + 1]
    state[j] = coef[b] * x1 + coef[b + 2] * n1
    state[j + 1] = coef[b + 1] * x1 + coef[b] * x2 + coef[b + 3] * n1 + coef[b + 4] * n2


@kernel
def _dryden_kernel(
    state: np.ndarray, coef: np.ndarray, noise: np.ndarray, k: int
) -> tuple[float, float, float]:
    """The turbulence (u, v, w) now, then the filters advanced one step with noise row ``k``."""
    u = state[0]
    v = coef[11] * state[1] + coef[12] * state[2]
    w = coef[21] * state[3] + coef[22] * state[4]
    state[0] = coef[0] * u + coef[1] * noise[k, 0]
    _advance_second_order(state, 1, coef, 6, noise[k, 1], noise[k, 2])
    _advance_second_order(state, 3, coef, 16, noise[k, 3], noise[k, 4])
    return u, v, w


@kernel
def _dryden_block_kernel(
    state: np.ndarray, coef: np.ndarray, noise: np.ndarray, out: np.ndarray, start: int
) -> None:
    """``_dryden_kernel`` for noise rows ``start`` on, one per row of ``out`` (the same bits)."""
    for i in range(out.shape[0]):
        u, v, w = _dryden_kernel(state, coef, noise, start + i)
        out[i, 0] = u
        out[i, 1] = v
        out[i, 2] = w


class Wind:
    """The wind of one run, sampled once per physics step.

    Args:
        config: What the wind is made of.
        seed: Seed of the gusts and the turbulence (``config.seed`` is not read here).
        dt: Physics step, s.

    >>> wind = Wind(WindConfig(steady=(3.0, 0.0, 0.0)), seed=0, dt=1 / 240)
    >>> wind.sample()
    (3.0, 0.0, 0.0)
    """

    def __init__(self, config: WindConfig, seed: int, dt: float) -> None:
        if not isinstance(config, WindConfig):
            raise ValueError(f"config must be a WindConfig, got {config!r}")
        self.config = config
        self.seed = integer("seed", seed, 0)
        if not (is_real(dt) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        self.dt = float(dt)
        self._steady = config.steady
        self._coef = np.zeros(26)
        turbulence = config.turbulence
        if turbulence is not None:
            sigma, length = dryden_scales(turbulence.w20, turbulence.height)
            speed = config.turbulence_airspeed
            tau = tuple(x / speed for x in length)
            phi_u = math.exp(-self.dt / tau[0])
            self._coef[0] = phi_u
            self._coef[1] = sigma[0] * math.sqrt(-math.expm1(-2.0 * self.dt / tau[0]))
            self._coef[2] = sigma[0]  # stationary standard deviation of u
            self._coef[6:16] = _second_order(sigma[1], tau[1], self.dt)
            self._coef[16:26] = _second_order(sigma[2], tau[2], self.dt)
            self.sigma, self.time_constants = sigma, tau
        else:
            self.sigma, self.time_constants = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        self._coef.setflags(write=False)
        self._axes = config.turbulence_axes
        self._state = np.zeros(5)
        self._noise = np.zeros((NOISE_BLOCK, 5))
        self.reset()

    def reset(self) -> None:
        """Start the wind again from its seed: the same samples follow, bit for bit."""
        turbulence_seq, gust_seq = np.random.SeedSequence(self.seed).spawn(2)
        self._rng = np.random.default_rng(turbulence_seq)
        self._gust_rng = np.random.default_rng(gust_seq)
        self._k = 0
        self._row = NOISE_BLOCK
        self._time = 0.0
        self._gusts: list[tuple[float, float, float]] = []  # (start, unit x, unit y)
        self._next_gust = math.inf
        if self.config.gusts is not None:
            self._next_gust = float(self._gust_rng.exponential(self.config.gusts.interval))
        if self.config.turbulence is not None:
            # Start every filter in its stationary distribution.
            z = self._rng.standard_normal(5)
            c = self._coef
            self._state[0] = c[2] * z[0]
            for j, base in ((1, 6), (3, 16)):
                self._state[j] = c[base + 7] * z[j]
                self._state[j + 1] = c[base + 8] * z[j] + c[base + 9] * z[j + 1]

    @property
    def time(self) -> float:
        """Time of the next sample since the last reset, s."""
        return self._k * self.dt

    def sample(self) -> tuple[float, float, float]:
        """The wind at the start of the current physics step (world frame, m/s); advances one."""
        t = self._k * self.dt
        self._k += 1
        wx, wy, wz = self._steady
        if self.config.turbulence is not None:
            if self._row == NOISE_BLOCK:
                self._noise[:] = self._rng.standard_normal((NOISE_BLOCK, 5))
                self._row = 0
            u, v, w = _dryden_kernel(self._state, self._coef, self._noise, self._row)
            self._row += 1
            ax, ay = self._axes
            wx += u * ax - v * ay
            wy += u * ay + v * ax
            wz += w
        if t >= self._next_gust or self._gusts:
            gx, gy = self._gust(t)
            wx += gx
            wy += gy
        return wx, wy, wz

    def _gust(self, t: float) -> tuple[float, float]:
        g = self.config.gusts
        assert g is not None
        while t >= self._next_gust:
            angle = float(self._gust_rng.uniform(0.0, 2.0 * math.pi))
            self._gusts.append((self._next_gust, math.cos(angle), math.sin(angle)))
            self._next_gust += float(self._gust_rng.exponential(g.interval))
        gx = gy = 0.0
        live = []
        for start, ux, uy in self._gusts:
            s = (t - start) / g.duration
            if s < 1.0:
                live.append((start, ux, uy))
                speed = 0.5 * g.amplitude * (1.0 - math.cos(2.0 * math.pi * s))
                gx += speed * ux
                gy += speed * uy
        self._gusts = live
        return gx, gy

    def samples(self, n: int) -> np.ndarray:
        """The next ``n`` samples as an (n, 3) array: ``sample()`` ``n`` times, the same bits.

        Without gusts it runs in blocks through the compiled filter.
        """
        n = integer("n", n, 0)
        out = np.empty((n, 3))
        if self.config.gusts is not None or self.config.turbulence is None:
            for i in range(n):
                out[i] = self.sample()
            return out
        done = 0
        ax, ay = self._axes
        sx, sy, sz = self._steady
        while done < n:
            if self._row == NOISE_BLOCK:
                self._noise[:] = self._rng.standard_normal((NOISE_BLOCK, 5))
                self._row = 0
            m = min(n - done, NOISE_BLOCK - self._row)
            turb = np.empty((m, 3))
            _dryden_block_kernel(self._state, self._coef, self._noise, turb, self._row)
            u, v, w = turb[:, 0], turb[:, 1], turb[:, 2]
            out[done : done + m, 0] = sx + (u * ax - v * ay)
            out[done : done + m, 1] = sy + (u * ay + v * ax)
            out[done : done + m, 2] = sz + w
            self._row += m
            self._k += m
            done += m
        return out
