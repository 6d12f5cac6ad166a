"""Argument checks shared across the package: the one place per kind of value.

Each check raises ``ValueError`` naming the argument, the value given and what is allowed.
Numbers are real numbers (``int``, ``float`` or NumPy's), never strings, ``None`` or ``bool``
(``float("240")`` and ``True == 1`` would let a typo through); sequences are lists or tuples
(or arrays), never strings or mappings.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Collection, Mapping, Sequence
from typing import Any, TypeGuard, TypeVar

import numpy as np

__all__ = [
    "boolean",
    "check_keys",
    "check_non_negative_fields",
    "choice",
    "finite_number",
    "finite_triple",
    "integer",
    "is_real",
    "is_sequence",
    "non_negative_number",
    "number_in",
    "positive_number",
    "positive_triple",
    "quaternion",
    "scalar",
    "sequence_of",
    "triple_within",
]

T = TypeVar("T")


def is_real(value: object) -> bool:
    """Whether ``value`` is a real number: not a string, not ``None``, not a ``bool``."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def is_sequence(value: object) -> TypeGuard[Sequence[Any] | np.ndarray]:
    """Whether ``value`` is a list, tuple or array: not a string, bytes or a mapping.

    An array counts only with at least one dimension: a 0-d array (``np.array(5.0)``) is a
    number, not a sequence (it has no length and cannot be iterated). A 2-d array is a
    sequence of its rows (a list of zones or of points).
    """
    if isinstance(value, np.ndarray):
        return value.ndim >= 1
    return isinstance(value, Sequence) and not isinstance(value, str | bytes | Mapping)


def _real(name: str, value: object, allowed: str) -> float:
    if not is_real(value):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return _as_float(name, value)


def _as_float(name: str, value: Any) -> float:
    """``float(value)``; an integer beyond float's range (JSON's are unbounded) is an error."""
    try:
        return float(value)
    except OverflowError:
        size = f"an integer of {int(value).bit_length()} bits"
        raise ValueError(f"{name} must be finite, got {size}, beyond a float's range") from None


def finite_number(name: str, value: object) -> float:
    """``value`` as a finite float."""
    v = _real(name, value, "a finite number")
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def positive_number(name: str, value: object) -> float:
    """``value`` as a finite float above zero."""
    v = _real(name, value, "a positive number")
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a positive number, got {value!r}")
    return v


def number_in(
    name: str, value: object, lo: float, hi: float, unit: str = "", *, open_lo: bool = False
) -> float:
    """``value`` as a float in ``[lo, hi]`` (``(lo, hi]`` with ``open_lo``)."""
    left = "(" if open_lo else "["
    allowed = f"a number in {left}{lo:g}, {hi:g}]{' ' + unit if unit else ''}"
    v = _real(name, value, allowed)
    if not (math.isfinite(v) and (v > lo if open_lo else v >= lo) and v <= hi):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return v


def integer(name: str, value: object, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int in ``[lo, hi]`` (either bound may be open-ended)."""
    if lo is not None and hi is not None:
        allowed = f"an int in [{lo}, {hi}]"
    elif lo is not None:
        allowed = "a positive int" if lo == 1 else f"an int >= {lo}"
    else:
        allowed = "an int"
    if not isinstance(value, numbers.Integral) or isinstance(value, bool | np.bool_):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return v


def boolean(name: str, value: object) -> bool:
    """``value`` as a bool: ``True`` or ``False`` only (a string such as ``"no"`` is refused)."""
    if not isinstance(value, bool | np.bool_):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def choice(name: str, value: object, choices: Collection[str]) -> str:
    """``value`` as one of the named ``choices``."""
    if not (isinstance(value, str) and value in choices):
        raise ValueError(f"{name} must be one of {sorted(choices)}, got {value!r}")
    return value


def sequence_of(
    name: str, value: object, item: Callable[[str, object], T], what: str = "items"
) -> list[T]:
    """``value`` as a list, each element checked by ``item(f"{name}[i]", element)``."""
    if not is_sequence(value):
        raise ValueError(f"{name} must be a list of {what}, got {value!r}")
    return [item(f"{name}[{i}]", v) for i, v in enumerate(value)]


def finite_triple(name: str, value: object) -> tuple[float, float, float]:
    """``value`` as three finite floats (plain Python: cheap enough for per-call checks)."""
    if isinstance(value, np.ndarray) and value.shape == (3,) and value.dtype.kind in "fiu":
        triple = (float(value[0]), float(value[1]), float(value[2]))
    else:
        if not is_sequence(value):
            raise ValueError(f"{name} must be 3 numbers (x, y, z), got {value!r}")
        items = list(value)
        if len(items) != 3 or not all(is_real(v) for v in items):
            raise ValueError(f"{name} must be 3 numbers (x, y, z), got {value!r}")
        triple = (_as_float(name, items[0]), _as_float(name, items[1]), _as_float(name, items[2]))
    if not all(math.isfinite(v) for v in triple):
        raise ValueError(f"{name} must be finite, got {triple}")
    return triple


def quaternion(name: str, value: object) -> tuple[float, float, float, float]:
    """``value`` as four finite floats (x, y, z, w) whose norm is not (nearly) zero.

    It need not be a unit quaternion: only one of norm below ``1e-9`` has no rotation.
    """
    if isinstance(value, np.ndarray) and value.shape == (4,) and value.dtype.kind in "fiu":
        q = (float(value[0]), float(value[1]), float(value[2]), float(value[3]))
    else:
        items = list(value) if is_sequence(value) else []
        if len(items) != 4 or not all(is_real(v) for v in items):
            raise ValueError(
                f"{name} must be a quaternion of 4 numbers (x, y, z, w), got {value!r}"
            )
        q = (
            _as_float(name, items[0]),
            _as_float(name, items[1]),
            _as_float(name, items[2]),
            _as_float(name, items[3]),
        )
    if not all(math.isfinite(v) for v in q):
        raise ValueError(f"{name} must be finite, got {q}")
    if math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) < 1e-9:
        raise ValueError(
            f"{name} must be a non-zero quaternion (x, y, z, w; norm at least 1e-9), got {q}"
        )
    return q


def check_non_negative_fields(obj: object, names: Collection[str]) -> None:
    """Every named attribute of ``obj`` is a finite number >= 0."""
    for name in names:
        v = getattr(obj, name)
        if not (is_real(v) and math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")


def check_keys(
    data: object, allowed: Collection[str], required: Collection[str], what: str = "scenario"
) -> Mapping[str, Any]:
    """``data`` as a mapping with no unknown and no missing keys."""
    if not isinstance(data, Mapping):
        raise ValueError(f"a {what} is a mapping, got {type(data).__name__}")
    unknown = set(data) - set(allowed)
    if unknown:
        listed = sorted(unknown, key=repr)  # keys of any type, in a stable order
        raise ValueError(f"unknown {what} keys {listed}; allowed {sorted(allowed)}")
    missing = set(required) - set(data)
    if missing:
        raise ValueError(f"{what} is missing {sorted(missing)}")
    return data


def non_negative_number(name: str, value: object) -> float:
    """``value`` as a finite float >= 0."""
    v = _real(name, value, "a finite number >= 0")
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


def scalar(value: T) -> T:
    """A 0-d NumPy array of numbers as its scalar (``np.array(2.0)`` is 2.0); others as given.

    The number checks take NumPy scalars; this lets a 0-d array (what ``np.asarray(2.0)``
    gives) through to them too. Bool and other arrays pass unchanged, for the check to refuse.
    """
    if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "fiu":
        return value[()]  # type: ignore[return-value]
    return value


def positive_triple(
    name: str, value: object, hi: float = math.inf, unit: str = "m"
) -> tuple[float, float, float]:
    """``value`` as three finite floats in ``(0, hi]`` (sizes such as half extents)."""
    triple = finite_triple(name, value)
    if not all(0 < v <= hi for v in triple):
        most = "" if math.isinf(hi) else f" up to {hi:g}"
        raise ValueError(f"{name} must be 3 positive numbers{most} {unit}, got {triple}")
    return triple


def triple_within(
    name: str, value: object, lo: Sequence[float], hi: Sequence[float], unit: str = "m"
) -> tuple[float, float, float]:
    """``value`` as three finite floats with ``lo[i] <= value[i] <= hi[i]`` on every axis."""
    triple = finite_triple(name, value)
    if not all(a <= v <= b for a, v, b in zip(lo, triple, hi, strict=True)):
        box = ", ".join(
            f"{axis} in [{a:g}, {b:g}]" for axis, a, b in zip("xyz", lo, hi, strict=True)
        )
        raise ValueError(f"{name} must have {box} {unit}, got {triple}")
    return triple
