"""Argument checks shared across the package: each raises ``ValueError`` naming the value."""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from typing import Any

__all__ = [
    "check_keys",
    "check_non_negative_fields",
    "finite_number",
    "finite_triple",
    "positive_number",
]


def finite_number(name: str, value: object) -> float:
    """``value`` as a finite float."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def positive_number(name: str, value: object) -> float:
    """``value`` as a finite float above zero."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a positive number, got {value!r}")
    return v


def finite_triple(name: str, value: object) -> tuple[float, float, float]:
    """``value`` as three finite floats (plain Python: cheap enough for per-call checks)."""
    try:
        items: list[Any] = list(value)  # type: ignore[call-overload]
        x, y, z = items
        triple = (float(x), float(y), float(z))
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 numbers (x, y, z), got {value!r}") from None
    if not all(math.isfinite(v) for v in triple):
        raise ValueError(f"{name} must be finite, got {triple}")
    return triple


def check_non_negative_fields(obj: object, names: Collection[str]) -> None:
    """Every named attribute of ``obj`` is a finite number >= 0."""
    for name in names:
        v = getattr(obj, name)
        if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")


def check_keys(
    data: object, allowed: Collection[str], required: Collection[str], what: str = "scenario"
) -> Mapping[str, Any]:
    """``data`` as a mapping with no unknown and no missing keys."""
    if not isinstance(data, Mapping):
        raise ValueError(f"a {what} is a mapping, got {type(data).__name__}")
    unknown = set(data) - set(allowed)
    if unknown:
        raise ValueError(f"unknown {what} keys {sorted(unknown)}; allowed {sorted(allowed)}")
    missing = set(required) - set(data)
    if missing:
        raise ValueError(f"{what} is missing {sorted(missing)}")
    return data
