"""Domain randomisation of the flown vehicle: a plant that does not match the controller's model.

Each episode can fly a vehicle whose mass, inertia, thrust and moment constants and motor time
constants are drawn around the nominal ones, while the controller keeps the nominal model (as
a real controller is tuned on a datasheet, not on the airframe it flies). A
``VehicleRandomization`` holds a relative half-width per parameter; ``draw`` gives the
episode's factors (each uniform in ``[1 - w, 1 + w]``, the inertia's one per axis), which the
envs record in ``info["scenario"]["vehicle"]`` so an episode replays; ``apply_factors`` makes
the flown vehicle.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from uav_nav_env._validate import is_real
from uav_nav_env.vehicle.params import VehicleParams

__all__ = [
    "MAX_SPREAD",
    "RANDOMIZABLE",
    "VehicleRandomization",
    "apply_factors",
    "check_factors",
]

RANDOMIZABLE = ("mass", "inertia", "motor_constant", "moment_constant", "motor_time_constant")
"""What ``randomize`` may spread: mass; the three principal moments of inertia (a factor each);
the thrust constant k_f; the moment constant k_m; both motor time constants (one factor)."""

MAX_SPREAD = 0.5
"""Largest relative half-width: a parameter is drawn in at most [0.5, 1.5] times nominal."""

_FACTOR_RANGE = (1.0 - MAX_SPREAD, 1.0 + MAX_SPREAD)


@dataclass(frozen=True)
class VehicleRandomization:
    """Relative half-widths of the vehicle parameters drawn per episode.

    Attributes:
        spreads: Parameter name (one of ``RANDOMIZABLE``) -> half-width in [0, 0.5].
    """

    spreads: tuple[tuple[str, float], ...]

    @classmethod
    def of(cls, value: object, name: str = "randomize") -> VehicleRandomization | None:
        """``None``, or a mapping of ``RANDOMIZABLE`` names to half-widths, checked.

        Raises:
            ValueError: Not a mapping, an unknown name, or a half-width that is not a number
                in [0, ``MAX_SPREAD``]; the message names it and what is allowed.
        """
        if value is None:
            return None
        if isinstance(value, VehicleRandomization):
            return value
        if not isinstance(value, Mapping):
            raise ValueError(
                f"{name} must be None or a mapping of {list(RANDOMIZABLE)} to relative "
                f"half-widths in [0, {MAX_SPREAD}], got {value!r}"
            )
        unknown = sorted(str(k) for k in value if k not in RANDOMIZABLE)
        if unknown:
            raise ValueError(
                f"unknown {name} parameter(s) {unknown}; allowed: {list(RANDOMIZABLE)}"
            )
        spreads = []
        for key in RANDOMIZABLE:  # a fixed order: the draws do not depend on the mapping's
            if key not in value:
                continue
            w = value[key]
            if not (is_real(w) and 0.0 <= float(w) <= MAX_SPREAD):
                raise ValueError(
                    f"{name}[{key!r}] must be a relative half-width in [0, {MAX_SPREAD}] "
                    f"(0.1: within +-10 % of nominal), got {w!r}"
                )
            spreads.append((key, float(w)))
        return cls(tuple(spreads))

    def draw(self, rng: np.random.Generator) -> dict[str, Any]:
        """The episode's factors, each uniform in ``[1 - w, 1 + w]`` (the inertia's per axis)."""
        out: dict[str, Any] = {}
        for key, w in self.spreads:
            n = 3 if key == "inertia" else 1
            values = [float(v) for v in rng.uniform(1.0 - w, 1.0 + w, size=n)]
            out[key] = values if key == "inertia" else values[0]
        return out

    def to_dict(self) -> dict[str, float]:
        """The half-widths by name."""
        return dict(self.spreads)


def check_factors(value: object, name: str = "vehicle") -> dict[str, Any]:
    """A replayed episode's factors (``draw``'s output), checked.

    Raises:
        ValueError: Not a mapping, an unknown name, or a factor that is not a finite number in
            [0.5, 1.5] (three of them for the inertia).
    """
    if not isinstance(value, Mapping):
        raise ValueError(
            f"{name} must be a mapping of {list(RANDOMIZABLE)} to factors, got {value!r}"
        )
    unknown = sorted(str(k) for k in value if k not in RANDOMIZABLE)
    if unknown:
        raise ValueError(f"unknown {name} parameter(s) {unknown}; allowed: {list(RANDOMIZABLE)}")
    lo, hi = _FACTOR_RANGE
    out: dict[str, Any] = {}
    for key in RANDOMIZABLE:
        if key not in value:
            continue
        v = value[key]
        items = list(v) if key == "inertia" and isinstance(v, list | tuple) else [v]
        if (key == "inertia" and len(items) != 3) or not all(
            is_real(f) and math.isfinite(float(f)) and lo <= float(f) <= hi for f in items
        ):
            what = "three factors" if key == "inertia" else "a factor"
            raise ValueError(f"{name}[{key!r}] must be {what} in [{lo}, {hi}], got {v!r}")
        out[key] = [float(f) for f in items] if key == "inertia" else float(items[0])
    return out


def apply_factors(vehicle: VehicleParams, factors: Mapping[str, Any]) -> VehicleParams:
    """The vehicle with its parameters scaled by ``factors`` (see ``check_factors``)."""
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
