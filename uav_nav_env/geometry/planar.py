"""Planar (x-y) geometry for restricted-area planning and evaluation.

Restricted areas are axis-aligned rectangles, usually inflated by a safety margin. A rectangle's
open interior is forbidden; its edges and corners are not, so a path may run along an edge or
touch a corner. Everything here works on plain floats and tuples because these functions sit in
per-step evaluation and in the inner loop of the visibility-graph planner.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Literal

from uav_nav_env._validate import finite_number, is_real

__all__ = [
    "SIDES",
    "Crossing",
    "Point",
    "Rect",
    "segment_intersects_rect",
    "segment_rect_crossing",
    "shared_corner",
    "shortest_path_around",
    "side_corners",
]

Point = tuple[float, float]
"""A point in the x-y plane, metres."""

SIDES: tuple[str, ...] = ("left", "right", "bottom", "top")
"""Side names: left is x = xmin, right x = xmax, bottom y = ymin, top y = ymax."""

_AXIS = {"left": "x", "right": "x", "bottom": "y", "top": "y"}


def _check_side(side: str) -> None:
    if side not in _AXIS:
        raise ValueError(f"side must be one of {SIDES}, got {side!r}")


def _check_eps(eps: object) -> float:
    """``eps`` as a float, finite and >= 0 (a plain float passes at the cost of one test)."""
    if type(eps) is float and 0.0 <= eps < math.inf:
        return eps
    try:
        if is_real(eps) and 0.0 <= float(eps) < math.inf:  # type: ignore[arg-type]
            return float(eps)  # type: ignore[arg-type]
    except OverflowError:  # an int beyond a float
        pass
    raise ValueError(f"eps must be finite and >= 0, got {eps!r}")


def _end(name: str, value: Sequence[float]) -> Point:
    """A segment's end as 2 finite floats (plain floats pass at the cost of a few tests)."""
    try:
        x, y = value
        ok = (
            (type(x) is float or is_real(x))
            and (type(y) is float or is_real(y))
            and math.isfinite(x)
            and math.isfinite(y)
        )
    except (TypeError, ValueError, OverflowError):  # not a pair; an int beyond a float
        ok = False
    if not ok:
        raise ValueError(f"{name} must be 2 finite numbers (x, y), got {value!r}")
    return float(x), float(y)


def _point(name: str, value: Sequence[float]) -> Point:
    try:
        items = tuple(value)
        x, y = (float(v) if is_real(v) else None for v in items)  # never strings or bools
    except (TypeError, ValueError, OverflowError):
        x = y = None
    if x is None or y is None:
        raise ValueError(f"{name} must be 2 numbers, got {value!r}")
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{name} must be finite, got {(x, y)}")
    return (x, y)


@dataclass(frozen=True)
class Rect:
    """A closed axis-aligned rectangle in the x-y plane, metres.

    >>> zone = Rect(10, 15, -4, 4).inflate(2)
    >>> zone
    Rect(xmin=8.0, xmax=17.0, ymin=-6.0, ymax=6.0)
    >>> zone.signed_distance(12, 0), zone.distance(0, 0)
    (-4.0, 8.0)
    >>> Rect(0, 0, 0, 1)
    Traceback (most recent call last):
    ...
    ValueError: Rect needs xmin < xmax and ymin < ymax, got xmin=0.0 xmax=0.0 ymin=0.0 ymax=1.0
    """

    xmin: float
    xmax: float
    ymin: float
    ymax: float

    def __post_init__(self) -> None:
        given = f"xmin={self.xmin!r} xmax={self.xmax!r} ymin={self.ymin!r} ymax={self.ymax!r}"
        values = (self.xmin, self.xmax, self.ymin, self.ymax)
        # Never strings, None or bools (the type tests spare plain numbers the ABC check).
        if not all(type(v) is float or type(v) is int or is_real(v) for v in values):
            raise ValueError(f"Rect bounds must be numbers, got {given}")
        try:
            xmin, xmax, ymin, ymax = (float(v) for v in values)
        except OverflowError:  # an int beyond a float
            raise ValueError(f"Rect bounds must be finite, got {given}") from None
        bounds = f"xmin={xmin} xmax={xmax} ymin={ymin} ymax={ymax}"
        if not all(math.isfinite(v) for v in (xmin, xmax, ymin, ymax)):
            raise ValueError(f"Rect bounds must be finite, got {bounds}")
        if not (xmin < xmax and ymin < ymax):
            raise ValueError(f"Rect needs xmin < xmax and ymin < ymax, got {bounds}")
        object.__setattr__(self, "xmin", xmin)
        object.__setattr__(self, "xmax", xmax)
        object.__setattr__(self, "ymin", ymin)
        object.__setattr__(self, "ymax", ymax)

    def as_tuple(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)``."""
        return (self.xmin, self.xmax, self.ymin, self.ymax)

    @property
    def corners(self) -> tuple[Point, Point, Point, Point]:
        """The four corners, counter-clockwise from (xmin, ymin)."""
        return (
            (self.xmin, self.ymin),
            (self.xmax, self.ymin),
            (self.xmax, self.ymax),
            (self.xmin, self.ymax),
        )

    def inflate(self, margin: float) -> Rect:
        """The rectangle grown by ``margin`` metres on every side.

        Args:
            margin: Growth per side, m; negative shrinks.

        Returns:
            The grown rectangle.

        Raises:
            ValueError: If ``margin`` is not a finite number or shrinks the rectangle to
                nothing.
        """
        m = finite_number("margin", margin)
        return Rect(self.xmin - m, self.xmax + m, self.ymin - m, self.ymax + m)

    def contains(self, x: float, y: float, strict: bool = False) -> bool:
        """Whether the point (x, y) lies in the closed rectangle, or its open interior if strict."""
        if strict:
            return self.xmin < x < self.xmax and self.ymin < y < self.ymax
        return self.xmin <= x <= self.xmax and self.ymin <= y <= self.ymax

    def signed_distance(self, x: float, y: float) -> float:
        """Euclidean distance from (x, y) to the boundary, negative inside.

        Inside, this is minus the distance to the nearest edge; on the boundary it is 0.
        """
        # Positive components are how far the point sticks out past the slab on that axis.
        ox = max(self.xmin - x, x - self.xmax)
        oy = max(self.ymin - y, y - self.ymax)
        if ox <= 0.0 and oy <= 0.0:
            return max(ox, oy)
        return math.hypot(max(ox, 0.0), max(oy, 0.0))

    def distance(self, x: float, y: float) -> float:
        """Euclidean distance from (x, y) to the rectangle; 0 on or inside it."""
        ox = max(self.xmin - x, 0.0, x - self.xmax)
        oy = max(self.ymin - y, 0.0, y - self.ymax)
        return math.hypot(ox, oy)


@dataclass(frozen=True)
class Crossing:
    """Where a segment p -> q passes through a rectangle's open interior.

    Parameters run along the segment, p + t (q - p) with t in [0, 1].

    Attributes:
        t_enter: Parameter where the segment enters the rectangle; 0 if p is inside.
        t_exit: Parameter where it leaves; 1 if q is inside.
        enter_side: Side it enters through (one of ``SIDES``), None if p is inside.
        exit_side: Side it leaves through, None if q is inside.
    """

    t_enter: float
    t_exit: float
    enter_side: str | None
    exit_side: str | None

    def __post_init__(self) -> None:
        for side in (self.enter_side, self.exit_side):
            if side is not None:
                _check_side(side)

    @property
    def kind(self) -> Literal["adjacent", "parallel"] | None:
        """The crossing's kind: "adjacent" if the entry and exit sides are perpendicular.

        "parallel" if they are opposite sides.

        None when the segment starts or ends inside, so that a side is missing.
        """
        if self.enter_side is None or self.exit_side is None:
            return None
        return "parallel" if _AXIS[self.enter_side] == _AXIS[self.exit_side] else "adjacent"


_Slab = tuple[float, float, bool]


def _slab(a: float, d: float, lo: float, hi: float) -> _Slab | None:
    """Parameters (t_in, t_out, enters_at_lo) where a + t d lies strictly inside (lo, hi).

    None when the coordinate never does.
    """
    if d == 0.0:
        if lo < a < hi:
            return (-math.inf, math.inf, True)
        return None
    t_lo = (lo - a) / d
    t_hi = (hi - a) / d
    if d > 0.0:
        return (t_lo, t_hi, True)
    return (t_hi, t_lo, False)


def _clip(
    px: float, py: float, dx: float, dy: float, xmin: float, xmax: float, ymin: float, ymax: float
) -> tuple[_Slab, _Slab] | None:
    sx = _slab(px, dx, xmin, xmax)
    if sx is None:
        return None
    sy = _slab(py, dy, ymin, ymax)
    if sy is None:
        return None
    return sx, sy


def segment_rect_crossing(
    p: Sequence[float], q: Sequence[float], rect: Rect, eps: float = 1e-9
) -> Crossing | None:
    """How the segment p -> q passes through the open interior of ``rect``, by slab clipping.

    Touching an edge or a corner, or running along an edge, is not a crossing. A segment that
    enters exactly through a corner is given the side of the slab it entered last, the x slab
    (left/right) on a tie; the exit side is chosen the same way.

    >>> c = segment_rect_crossing((0, 0), (10, 3), Rect(3, 17, -6, 2))
    >>> c.enter_side, c.exit_side, c.kind
    ('left', 'top', 'adjacent')
    >>> segment_rect_crossing((8, 6), (17, 6), Rect(8, 17, -6, 6)) is None
    True

    Args:
        p: Start point (x, y), m.
        q: End point (x, y), m.
        rect: The rectangle.
        eps: Depth tolerance, m: the segment must reach more than ``eps`` inside the
            rectangle to count, so that rounding noise along edges and at corners is ignored.

    Returns:
        The crossing, or None if the segment misses the interior.

    Raises:
        ValueError: If ``p`` or ``q`` is not 2 finite numbers, or ``eps`` is negative or not
            finite.
    """
    px, py = _end("p", p)
    qx, qy = _end("q", q)
    if not isinstance(rect, Rect):
        raise ValueError(f"rect must be a Rect, got {rect!r}")
    return _crossing(px, py, qx, qy, rect, _check_eps(eps))


def _crossing(
    px: float, py: float, qx: float, qy: float, rect: Rect, eps: float
) -> Crossing | None:
    """``segment_rect_crossing`` of checked coordinates and ``eps``."""
    dx, dy = qx - px, qy - py
    xmin, xmax, ymin, ymax = rect.xmin, rect.xmax, rect.ymin, rect.ymax

    # Decide on the rectangle shrunk by eps so that a segment grazing an edge within rounding
    # error is not a crossing; report parameters and sides on the true rectangle.
    if xmax - xmin <= 2.0 * eps or ymax - ymin <= 2.0 * eps:
        return None
    inner = _clip(px, py, dx, dy, xmin + eps, xmax - eps, ymin + eps, ymax - eps)
    if inner is None:
        return None
    (ix_in, ix_out, _), (iy_in, iy_out, _) = inner
    if min(1.0, ix_out, iy_out) <= max(0.0, ix_in, iy_in):
        return None

    outer = _clip(px, py, dx, dy, xmin, xmax, ymin, ymax)
    if outer is None:  # pragma: no cover - the shrunk rectangle lies inside this one
        return None
    (tx_in, tx_out, x_at_lo), (ty_in, ty_out, y_at_lo) = outer

    enter_side: str | None
    exit_side: str | None
    if ty_in > tx_in:
        t_enter, enter_side = ty_in, ("bottom" if y_at_lo else "top")
    else:
        t_enter, enter_side = tx_in, ("left" if x_at_lo else "right")
    if t_enter < 0.0:
        t_enter, enter_side = 0.0, None
    if ty_out < tx_out:
        t_exit, exit_side = ty_out, ("top" if y_at_lo else "bottom")
    else:
        t_exit, exit_side = tx_out, ("right" if x_at_lo else "left")
    if t_exit > 1.0:
        t_exit, exit_side = 1.0, None
    return Crossing(t_enter, t_exit, enter_side, exit_side)


def segment_intersects_rect(p: Sequence[float], q: Sequence[float], rect: Rect) -> bool:
    """Whether the segment p -> q passes through the open interior of ``rect``.

    Raises:
        ValueError: If ``p`` or ``q`` is not 2 finite numbers.
    """
    return segment_rect_crossing(p, q, rect) is not None


def shared_corner(side_a: str, side_b: str, rect: Rect) -> Point:
    """The corner of ``rect`` where two adjacent sides meet.

    >>> shared_corner("left", "top", Rect(3, 17, -6, 2))
    (3.0, 2.0)

    Raises:
        ValueError: If a side name is unknown or the sides are parallel (or the same).
    """
    _check_side(side_a)
    _check_side(side_b)
    if _AXIS[side_a] == _AXIS[side_b]:
        raise ValueError(f"sides {side_a!r} and {side_b!r} are parallel and share no corner")
    pair = (side_a, side_b)
    x = rect.xmin if "left" in pair else rect.xmax
    y = rect.ymin if "bottom" in pair else rect.ymax
    return (x, y)


def side_corners(side: str, rect: Rect) -> tuple[Point, Point]:
    """The two corners at the ends of a side of ``rect``.

    They come in increasing x along bottom and top, increasing y along left and right.

    Raises:
        ValueError: If the side name is unknown.
    """
    _check_side(side)
    if side == "left":
        return ((rect.xmin, rect.ymin), (rect.xmin, rect.ymax))
    if side == "right":
        return ((rect.xmax, rect.ymin), (rect.xmax, rect.ymax))
    if side == "bottom":
        return ((rect.xmin, rect.ymin), (rect.xmax, rect.ymin))
    return ((rect.xmin, rect.ymax), (rect.xmax, rect.ymax))


def _leg_is_clear(a: Point, b: Point, rects: Sequence[Rect], eps: float) -> bool:
    mx, my = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])
    for rect in rects:
        # The midpoint test does not depend on the slab clipping, so a corner-to-corner
        # diagonal is rejected even if rounding ever made the clip miss it.
        if rect.signed_distance(mx, my) < -eps:
            return False
        if _crossing(a[0], a[1], b[0], b[1], rect, eps) is not None:
            return False
    return True


def shortest_path_around(
    start: Sequence[float], goal: Sequence[float], rects: Iterable[Rect], *, eps: float = 1e-9
) -> tuple[float, list[Point]]:
    """The shortest path from start to goal that stays out of every rectangle's open interior.

    The path may run along edges and touch corners, so two rectangles that merely touch leave a
    zero-width passage between them; overlap them to close it. It is found by Dijkstra's
    algorithm on the visibility graph of start, goal and the rectangle corners (corners strictly
    inside another rectangle are left out); legs are checked for visibility only when they
    could improve a tentative distance.

    >>> length, path = shortest_path_around((0, 0), (30, 0), [Rect(8, 17, -6, 6)])
    >>> round(length, 3), len(path)
    (33.318, 4)

    Args:
        start: Start point (x, y), m.
        goal: Goal point (x, y), m.
        rects: The rectangles to avoid; they may overlap.
        eps: Depth tolerance, m, as in `segment_rect_crossing`; points less than ``eps``
            inside a rectangle count as on its boundary.

    Returns:
        The path length, m, and its waypoints from start to goal; ``(math.inf, [])`` if the
        goal cannot be reached.

    Raises:
        ValueError: If ``eps`` is negative or not finite (as in `segment_rect_crossing`), or
            start or goal is malformed or lies strictly inside a rectangle.
    """
    eps = _check_eps(eps)
    s = _point("start", start)
    g = _point("goal", goal)
    zones = tuple(rects)
    for name, (x, y) in (("start", s), ("goal", g)):
        for rect in zones:
            if rect.signed_distance(x, y) < -eps:
                raise ValueError(f"{name} {(x, y)} lies inside {rect}")

    if _leg_is_clear(s, g, zones, eps):
        return (math.dist(s, g), [s, g])

    nodes: list[Point] = [s, g]
    seen = {s, g}
    for rect in zones:
        for corner in rect.corners:
            if corner in seen:
                continue
            seen.add(corner)
            if any(other.signed_distance(*corner) < -eps for other in zones):
                continue
            nodes.append(corner)

    n = len(nodes)
    dist = [math.inf] * n
    prev = [-1] * n
    done = [False] * n
    dist[0] = 0.0
    heap: list[tuple[float, int]] = [(0.0, 0)]
    while heap:
        d, i = heapq.heappop(heap)
        if done[i]:
            continue
        done[i] = True
        if i == 1:
            break
        a = nodes[i]
        for j in range(n):
            if done[j]:
                continue
            nd = d + math.dist(a, nodes[j])
            # Visibility is the expensive part; only test legs that would shorten a path.
            if nd >= dist[j] or not _leg_is_clear(a, nodes[j], zones, eps):
                continue
            dist[j] = nd
            prev[j] = i
            heapq.heappush(heap, (nd, j))

    if not done[1]:
        return (math.inf, [])
    path = [g]
    k = 1
    while k != 0:
        k = prev[k]
        path.append(nodes[k])
    path.reverse()
    return (dist[1], path)
