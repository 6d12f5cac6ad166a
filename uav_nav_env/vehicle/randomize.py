"""Domain randomisation of the flown vehicle and its sensors.

Each episode can fly a vehicle whose mass, inertia, thrust and moment constants and motor time
constants are drawn around the nominal ones, while the controller keeps the nominal model (as
a real controller is tuned on a datasheet, not on the airframe it flies). A
``VehicleRandomization`` holds a relative half-width per parameter; ``draw`` gives the
episode's factors (each uniform in ``[1 - w, 1 + w]``, the inertia's one per axis), which the
envs record in ``info["scenario"]["vehicle"]`` so an episode replays; ``apply_factors`` makes
the flown vehicle.

The sensors' noise can be drawn per episode too (``NOISES``): a range ``(lo, hi)`` per
standard deviation, the episode's drawn uniform in it, with a seed for the noise itself
(``noise_seed``), all recorded beside the factors. The depth cameras' ``noise_std`` becomes
the drawn ``depth_noise``; the odometry's position, velocity, attitude and body-rate stds the
drawn ones (``odometry_noise``). The noise is drawn from generators of the recorded seed
(``noise_generators``), so a replayed episode senses the same noise bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from uav_nav_env._validate import (
    _as_float,
    integer,
    is_real,
    is_sequence,
    number_in,
    positive_number,
    scalar,
)
from uav_nav_env.sensors.odometry import OdometryNoise
from uav_nav_env.vehicle.params import VehicleParams

__all__ = [
    "MAX_SPREAD",
    "NOISES",
    "NOISE_SEED",
    "RANDOMIZABLE",
    "VehicleRandomization",
    "apply_factors",
    "check_factors",
    "noise_generators",
    "odometry_noise",
]

RANDOMIZABLE = ("mass", "inertia", "motor_constant", "moment_constant", "motor_time_constant")
"""What ``randomize`` may spread: mass; the three principal moments of inertia (a factor each);
the thrust constant k_f; the moment constant k_m; both motor time constants (one factor)."""

MAX_SPREAD = 0.5
"""Largest relative half-width: a parameter is drawn in at most [0.5, 1.5] times nominal."""

_FACTOR_RANGE = (1.0 - MAX_SPREAD, 1.0 + MAX_SPREAD)

NOISES: dict[str, tuple[float, str]] = {
    "depth_noise": (0.5, "m"),
    "position_noise": (1.0, "m"),
    "velocity_noise": (1.0, "m/s"),
    "attitude_noise": (0.1, "rad"),
    "body_rate_noise": (1.0, "rad/s"),
}
"""What ``randomize`` may draw of the sensors' noise -> (the largest std, its unit): the depth
cameras' std at zero depth (``DepthCameraConfig.noise_std``) and the odometry's position,
velocity, attitude and body-rate stds (``OdometryNoise``), each per component."""

_ODOMETRY_FIELDS = {
    "position_noise": "position",
    "velocity_noise": "velocity",
    "attitude_noise": "attitude",
    "body_rate_noise": "body_rates",
}
NOISE_SEED = "noise_seed"
"""The recorded seed of an episode's sensor noise (present when a noise std is)."""
_ALLOWED = (*RANDOMIZABLE, *NOISES)


@dataclass(frozen=True)
class VehicleRandomization:
    """Relative half-widths of the vehicle parameters drawn per episode.

    Made directly it is checked as ``of`` checks a mapping (and kept in ``RANDOMIZABLE``'s
    and ``NOISES``' order, as ``of`` keeps it).

    Attributes:
        spreads: Pairs (name, half-width): a name of ``RANDOMIZABLE``, a half-width in
            [0, 0.5].
        noises: Triples (name, lo, hi): a name of ``NOISES``, the range its std is drawn in.

    Raises:
        ValueError: A pair or triple of the wrong form, a name given twice, or what ``of``
            refuses; the message names it and what is allowed.
    """

    spreads: tuple[tuple[str, float], ...]
    noises: tuple[tuple[str, float, float], ...] = ()

    def __post_init__(self) -> None:
        mapping: dict[object, object] = {}
        for field_name, size, form in (
            ("spreads", 2, "(name, half-width)"),
            ("noises", 3, "(name, lo, hi)"),
        ):
            items = getattr(self, field_name)
            if not is_sequence(items):
                raise ValueError(
                    f"randomize {field_name} must be a tuple of {form} entries, got {items!r}"
                )
            for item in items:
                if not (is_sequence(item) and len(item) == size and isinstance(item[0], str)):
                    raise ValueError(
                        f"randomize {field_name} entries must be {form} with a name of "
                        f"{list(RANDOMIZABLE if size == 2 else NOISES)}, got {item!r}"
                    )
                key = item[0]
                if key in mapping:
                    raise ValueError(f"randomize names {key!r} twice")
                if (size == 2 and key in NOISES) or (size == 3 and key in RANDOMIZABLE):
                    allowed = f"{list(RANDOMIZABLE)} in spreads, {list(NOISES)} in noises"
                    raise ValueError(f"randomize {field_name} cannot hold {key!r}: {allowed}")
                mapping[key] = item[1] if size == 2 else tuple(item[1:])
        spreads, noises = _checked(mapping, "randomize")
        object.__setattr__(self, "spreads", spreads)
        object.__setattr__(self, "noises", noises)

    @classmethod
    def of(cls, value: object, name: str = "randomize") -> VehicleRandomization | None:
        """``None``, or a mapping of half-widths and noise ranges by name (or an instance), checked.

        ``RANDOMIZABLE`` names take a relative half-width, ``NOISES`` names a range
        ``(lo, hi)`` of stds.

        Raises:
            ValueError: Not a mapping, an unknown name, a half-width that is not a number in
                [0, ``MAX_SPREAD``], or a noise range that is not two numbers with
                ``0 <= lo <= hi <=`` its largest std; the message names it and what is
                allowed.
        """
        if value is None:
            return None
        if isinstance(value, VehicleRandomization):
            return value  # checked when it was made
        return cls(*_checked(value, name))

    def draw(self, rng: np.random.Generator) -> dict[str, Any]:
        """The episode's factors, each uniform in ``[1 - w, 1 + w]`` (the inertia's per axis).

        Then the noise stds, each uniform in its range, and the noise's seed (``noise_seed``)
        when there is any: after the factors, so the factors are the ones drawn without them.
        """
        out: dict[str, Any] = {}
        for key, w in self.spreads:
            n = 3 if key == "inertia" else 1
            values = [float(v) for v in rng.uniform(1.0 - w, 1.0 + w, size=n)]
            out[key] = values if key == "inertia" else values[0]
        for key, lo, hi in self.noises:
            out[key] = float(rng.uniform(lo, hi))
        if self.noises:
            out[NOISE_SEED] = int(rng.integers(2**63))
        return out

    def to_dict(self) -> dict[str, Any]:
        """The half-widths and the noise ranges by name."""
        return {**dict(self.spreads), **{k: (lo, hi) for k, lo, hi in self.noises}}


def _checked(
    value: object, name: str
) -> tuple[tuple[tuple[str, float], ...], tuple[tuple[str, float, float], ...]]:
    """A mapping of half-widths and noise ranges by name as ``VehicleRandomization`` fields.

    See ``VehicleRandomization.of`` for what is allowed.
    """
    if not isinstance(value, Mapping):
        raise ValueError(
            f"{name} must be None or a mapping of {list(RANDOMIZABLE)} to relative "
            f"half-widths in [0, {MAX_SPREAD}] and of {list(NOISES)} to ranges (lo, hi) "
            f"of noise stds, got {value!r}"
        )
    unknown = sorted(str(k) for k in value if k not in _ALLOWED)
    if unknown:
        raise ValueError(f"unknown {name} parameter(s) {unknown}; allowed: {list(_ALLOWED)}")
    spreads = []
    for key in RANDOMIZABLE:  # a fixed order: the draws do not depend on the mapping's
        if key not in value:
            continue
        w = scalar(value[key])
        if not (is_real(w) and 0.0 <= _as_float(f"{name}[{key!r}]", w) <= MAX_SPREAD):
            raise ValueError(
                f"{name}[{key!r}] must be a relative half-width in [0, {MAX_SPREAD}] "
                f"(0.1: within +-10 % of nominal), got {value[key]!r}"
            )
        spreads.append((key, float(w)))
    noises = []
    for key, (most, unit) in NOISES.items():
        if key not in value:
            continue
        bounds = value[key]
        allowed = (
            f"a range (lo, hi) of stds in {unit} with 0 <= lo <= hi <= {most:g} (the std "
            f"drawn uniform in it per episode; (0.01, 0.01) for a fixed one)"
        )
        pair = list(bounds) if is_sequence(bounds) else []
        if not (
            len(pair) == 2
            and all(is_real(v) and math.isfinite(_as_float(f"{name}[{key!r}]", v)) for v in pair)
            and 0.0 <= float(pair[0]) <= float(pair[1]) <= most
        ):
            raise ValueError(f"{name}[{key!r}] must be {allowed}, got {bounds!r}")
        noises.append((key, float(pair[0]), float(pair[1])))
    return tuple(spreads), tuple(noises)


def check_factors(value: object, name: str = "vehicle") -> dict[str, Any]:
    """A replayed episode's factors and noise stds (``draw``'s output), checked.

    Raises:
        ValueError: Not a mapping, an unknown name, a factor that is not a finite number in
            [0.5, 1.5] (three of them for the inertia), a noise std that is not a number in
            [0, its largest], or noise stds without a ``noise_seed`` (an int >= 0).
    """
    if not isinstance(value, Mapping):
        raise ValueError(
            f"{name} must be a mapping of {list(RANDOMIZABLE)} to factors (and of "
            f"{list(NOISES)} to noise stds, with a {NOISE_SEED!r}), got {value!r}"
        )
    allowed = [*_ALLOWED, NOISE_SEED]
    unknown = sorted(str(k) for k in value if k not in allowed)
    if unknown:
        raise ValueError(f"unknown {name} parameter(s) {unknown}; allowed: {allowed}")
    lo, hi = _FACTOR_RANGE
    out: dict[str, Any] = {}
    for key in RANDOMIZABLE:
        if key not in value:
            continue
        v = value[key]
        items = list(v) if key == "inertia" and isinstance(v, list | tuple) else [v]
        if (key == "inertia" and len(items) != 3) or not all(
            is_real(f) and math.isfinite(_as_float(f"{name}[{key!r}]", f)) and lo <= float(f) <= hi
            for f in items
        ):
            what = "three factors" if key == "inertia" else "a factor"
            raise ValueError(f"{name}[{key!r}] must be {what} in [{lo}, {hi}], got {v!r}")
        out[key] = [float(f) for f in items] if key == "inertia" else float(items[0])
    for key, (most, unit) in NOISES.items():
        if key in value:
            out[key] = number_in(f"{name}[{key!r}] (a noise std)", value[key], 0.0, most, unit)
    if NOISE_SEED in value:
        out[NOISE_SEED] = integer(f"{name}[{NOISE_SEED!r}]", value[NOISE_SEED], 0, 2**63 - 1)
    drawn = [k for k in NOISES if k in out]
    if drawn and NOISE_SEED not in out:
        raise ValueError(
            f"{name} has noise stds {drawn} but no {NOISE_SEED!r} (an int >= 0) to draw the "
            "noise from; a recorded scenario has one"
        )
    return out


def noise_generators(factors: Mapping[str, Any]) -> tuple[np.random.Generator, np.random.Generator]:
    """The episode's generators of the depth noise and the odometry noise, from its seed.

    Two independent streams of ``factors["noise_seed"]``, so the depth noise is the same
    whether or not the odometry is noisy, and the other way round.
    """
    depth, odometry = np.random.SeedSequence(int(factors[NOISE_SEED])).spawn(2)
    return np.random.default_rng(depth), np.random.default_rng(odometry)


def odometry_noise(base: OdometryNoise | None, factors: Mapping[str, Any]) -> OdometryNoise | None:
    """``base`` with the stds ``factors`` draws for the odometry; ``base`` when it draws none.

    A std the factors do not draw keeps ``base``'s (0 without one).
    """
    drawn = {f: float(factors[k]) for k, f in _ODOMETRY_FIELDS.items() if k in factors}
    if not drawn:
        return base
    return replace(base if base is not None else OdometryNoise(), **drawn)


def apply_factors(vehicle: VehicleParams, factors: Mapping[str, Any]) -> VehicleParams:
    """The vehicle with its parameters scaled by ``factors`` (see ``check_factors``).

    The noise stds and ``noise_seed`` a draw holds beside the factors are passed over.

    Raises:
        ValueError: ``factors`` is not a mapping, has an unknown name, or a factor that is not
            a positive finite number (three of them for the inertia).
    """
    if not isinstance(factors, Mapping):
        raise ValueError(f"factors must be a mapping of {list(RANDOMIZABLE)} to factors, got "
                         f"{factors!r}")  # fmt: skip
    allowed = [*_ALLOWED, NOISE_SEED]
    unknown = sorted(str(k) for k in factors if k not in allowed)
    if unknown:
        raise ValueError(f"unknown factors {unknown}; allowed: {allowed}")
    for key in RANDOMIZABLE:
        if key == "inertia" and key in factors:
            v = factors[key]
            if not (is_sequence(v) and len(v) == 3):
                raise ValueError(
                    f"factors['inertia'] must be three positive factors (Ixx, Iyy, Izz), got {v!r}"
                )
            for i, f in enumerate(v):
                positive_number(f"factors['inertia'][{i}]", f)
        elif key in factors:
            positive_number(f"factors[{key!r}]", factors[key])
    changes: dict[str, Any] = {}
    if "mass" in factors:
        changes["mass"] = vehicle.mass * factors["mass"]
    if "inertia" in factors:
        changes["inertia"] = tuple(
            i * f for i, f in zip(vehicle.inertia, factors["inertia"], strict=True)
        )
    if "motor_constant" in factors:
        changes["motor_constant"] = vehicle.motor_constant * factors["motor_constant"]
    if "moment_constant" in factors:
        changes["moment_constant"] = vehicle.moment_constant * factors["moment_constant"]
    if "motor_time_constant" in factors:
        f = factors["motor_time_constant"]
        changes["time_constant_up"] = vehicle.time_constant_up * f
        changes["time_constant_down"] = vehicle.time_constant_down * f
    return replace(vehicle, **changes) if changes else vehicle
