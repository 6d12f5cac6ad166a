"""The top-down view: a map of the arena drawn with Pillow (``ImageDraw``), no display needed.

Coordinates given to the drawing methods are world metres (+x to the right, +y up);
:meth:`Canvas.to_pixel` maps them to continuous pixel coordinates in which the centre of the
pixel in row ``r``, column ``c`` is at ``(c, r)``. Nothing is anti-aliased, so every stroke is
drawn in exactly its colour.

>>> canvas = Canvas(5, 5, bounds=(0.0, 4.0, 0.0, 4.0))
>>> canvas.to_pixel(0.0, 4.0), canvas.to_pixel(4.0, 0.0)
((0.0, 0.0), (4.0, 4.0))
>>> canvas.line((0.0, 2.0), (4.0, 2.0), color=(255, 0, 0))
>>> canvas.image[2, :, 0].tolist(), canvas.image[2, :, 1].tolist()
([255, 255, 255, 255, 255], [0, 0, 0, 0, 0])
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any, Literal, TypeAlias

import numpy as np
import numpy.typing as npt
from PIL import Image, ImageDraw

__all__ = ["MARKER_KINDS", "MAX_LINE_WIDTH", "MAX_SIZE", "Canvas"]

MAX_SIZE = 4096
"""Largest accepted canvas width or height, pixels."""
MAX_LINE_WIDTH = 64
"""Largest accepted stroke width, pixels."""
MARKER_KINDS = ("asterisk", "cross", "plus", "dot")
"""Shapes of :meth:`Canvas.marker`."""

ColorLike: TypeAlias = "Sequence[float] | npt.NDArray[Any]"
PointLike: TypeAlias = "Sequence[float] | npt.NDArray[Any]"
MarkerKind: TypeAlias = Literal["asterisk", "cross", "plus", "dot"]
_Pixels = list[tuple[float, float]]


def _size(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an int in [1, {MAX_SIZE}], got {value!r}")
    if not 1 <= int(value) <= MAX_SIZE:
        raise ValueError(f"{name} must be an int in [1, {MAX_SIZE}], got {value!r}")
    return int(value)


def _floats(name: str, value: object, n: int, what: str) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {what}, got {value!r}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be {what} (finite), got {value!r}")
    return tuple(float(v) for v in arr)


def _color(value: object, name: str = "color") -> tuple[int, int, int]:
    rgb = _floats(name, value, 3, "3 integers in [0, 255]")
    if any(v < 0 or v > 255 or v != round(v) for v in rgb):
        raise ValueError(f"{name} must be 3 integers in [0, 255], got {value!r}")
    return (int(rgb[0]), int(rgb[1]), int(rgb[2]))


def _width(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"width must be an int in [1, {MAX_LINE_WIDTH}], got {value!r}")
    if not 1 <= int(value) <= MAX_LINE_WIDTH:
        raise ValueError(f"width must be an int in [1, {MAX_LINE_WIDTH}], got {value!r}")
    return int(value)


def _dash(value: object) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"dash must be None or a dash length >= 1 pixel, got {value!r}")
    if not (math.isfinite(float(value)) and float(value) >= 1.0):
        raise ValueError(f"dash must be None or a dash length >= 1 pixel, got {value!r}")
    return float(value)


def _clip(
    a: tuple[float, float], b: tuple[float, float], box: tuple[float, float, float, float]
) -> tuple[float, float] | None:
    """The parameter range ``[t0, t1]`` of segment ``a``-``b`` inside ``box`` (Liang-Barsky)."""
    t0, t1 = 0.0, 1.0
    dx, dy = b[0] - a[0], b[1] - a[1]
    for p, q in ((-dx, a[0] - box[0]), (dx, box[1] - a[0]), (-dy, a[1] - box[2]),
                 (dy, box[3] - a[1])):  # fmt: skip
        if p == 0.0:
            if q < 0.0:
                return None
            continue
        t = q / p
        if p < 0.0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
        if t0 > t1:
            return None
    return (t0, t1)


class Canvas:
    """An RGB picture of the world rectangle ``bounds`` seen from above.

    The bounds are fitted into the canvas with equal metres per pixel on both axes and centred;
    ``(xmin, ymax)`` and ``(xmax, ymin)`` land on pixel centres of the fitted region, so a
    rectangle drawn on the bounds is fully visible. Image row 0 is the ``ymax`` side.

    Args:
        width: Canvas width, pixels, an int in ``[1, 4096]``.
        height: Canvas height, pixels, an int in ``[1, 4096]``.
        bounds: ``(xmin, xmax, ymin, ymax)`` of the world region shown, m.
        background: Fill colour, 3 integers in ``[0, 255]``.

    Raises:
        ValueError: A size, the bounds or the background colour is invalid, naming it.

    >>> Canvas(200, 100, bounds=(0.0, 10.0, 0.0, 10.0)).pixels_per_metre
    9.9
    """

    def __init__(
        self,
        width: int,
        height: int,
        bounds: tuple[float, float, float, float],
        background: ColorLike = (255, 255, 255),
    ) -> None:
        self._width = _size("width", width)
        self._height = _size("height", height)
        xmin, xmax, ymin, ymax = _floats(
            "bounds", bounds, 4, "4 numbers (xmin, xmax, ymin, ymax), m"
        )
        if not (xmin < xmax and ymin < ymax):
            raise ValueError(
                f"bounds need xmin < xmax and ymin < ymax, got {(xmin, xmax, ymin, ymax)}"
            )
        self._bounds = (xmin, xmax, ymin, ymax)
        self._background = _color(background, "background")
        span_x, span_y = max(self._width - 1, 1), max(self._height - 1, 1)
        self._scale = min(span_x / (xmax - xmin), span_y / (ymax - ymin))
        self._ox = 0.5 * ((self._width - 1) - (xmax - xmin) * self._scale)
        self._oy = 0.5 * ((self._height - 1) - (ymax - ymin) * self._scale)
        self._img = Image.new("RGB", (self._width, self._height), self._background)
        self._draw = ImageDraw.Draw(self._img)
        # Strokes are clipped to the picture grown by this much (Pillow wants small numbers).
        m = 2.0 * MAX_LINE_WIDTH
        self._box = (-m, self._width + m, -m, self._height + m)

    @property
    def width(self) -> int:
        """Canvas width, pixels."""
        return self._width

    @property
    def height(self) -> int:
        """Canvas height, pixels."""
        return self._height

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """The world region fitted into the canvas, ``(xmin, xmax, ymin, ymax)``, m."""
        return self._bounds

    @property
    def pixels_per_metre(self) -> float:
        """Scale of the view (the same on both axes), pixels per metre."""
        return self._scale

    @property
    def image(self) -> npt.NDArray[np.uint8]:
        """A copy of the picture, ``uint8`` of shape ``(height, width, 3)``."""
        return np.array(self._img, dtype=np.uint8)

    def clear(self) -> None:
        """Repaint the whole canvas with the background colour."""
        self._draw.rectangle((0, 0, self._width, self._height), fill=self._background)

    def to_pixel(self, x: float, y: float) -> tuple[float, float]:
        """Continuous pixel coordinates ``(column, row)`` of the world point ``(x, y)``.

        Pixel centres sit at integer coordinates; rows grow downwards (towards ``ymin``).
        """
        xmin, _, _, ymax = self._bounds
        return (
            self._ox + (float(x) - xmin) * self._scale,
            self._oy + (ymax - float(y)) * self._scale,
        )

    # -- strokes -----------------------------------------------------------------------------

    def _stroke(self, pixels: _Pixels, color: tuple[int, int, int], width: int,
                dash: float | None) -> None:  # fmt: skip
        """The open path through ``pixels``, clipped to the picture, solid or dashed."""
        if len(pixels) == 1:
            pixels = pixels * 2
        runs: list[_Pixels] = []
        travelled = 0.0  # along the whole path, so dashes continue across vertices
        for a, b in itertools.pairwise(pixels):
            length = math.hypot(b[0] - a[0], b[1] - a[1])
            span = _clip(a, b, self._box)
            if span is None:
                travelled += length
                continue
            t0, t1 = span
            if dash is None:
                p = (a[0] + t0 * (b[0] - a[0]), a[1] + t0 * (b[1] - a[1]))
                q = (a[0] + t1 * (b[0] - a[0]), a[1] + t1 * (b[1] - a[1]))
                if runs and t0 == 0.0 and runs[-1][-1] == p:
                    runs[-1].append(q)
                else:
                    runs.append([p, q])
            else:
                s = t0 * length
                while s < t1 * length:
                    phase = (travelled + s) % (2.0 * dash)
                    step = (dash if phase < dash else 2.0 * dash) - phase
                    end = min(s + step, t1 * length)
                    if phase < dash and length > 0.0:
                        u, v = s / length, end / length
                        runs.append([
                            (a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])),
                            (a[0] + v * (b[0] - a[0]), a[1] + v * (b[1] - a[1])),
                        ])  # fmt: skip
                    s = end if end > s else t1 * length
            travelled += length
        for run in runs:
            pts = [(round(x), round(y)) for x, y in run]
            self._draw.line(pts, fill=color, width=width)
            if width > 2:  # round joins and caps
                r = (width - 1) / 2
                for x, y in pts:
                    self._draw.ellipse((x - r, y - r, x + r, y + r), fill=color)

    def line(self, p: PointLike, q: PointLike, color: ColorLike, width: int = 1,
             dash: float | None = None) -> None:  # fmt: skip
        """Draw the world segment ``p``-``q`` (parts outside the picture are clipped away).

        Args:
            p: Start point ``(x, y)``, m.
            q: End point ``(x, y)``, m.
            color: RGB, 3 integers in ``[0, 255]``.
            width: Stroke width, pixels, an int in ``[1, 64]``.
            dash: Dash length in pixels (>= 1, gaps equally long), or ``None`` for solid.

        Raises:
            ValueError: A non-finite point, or a bad colour, width or dash.
        """
        self.polyline([_floats("p", p, 2, "(x, y), m"), _floats("q", q, 2, "(x, y), m")],
                      color, width, dash)  # fmt: skip

    def polyline(
        self, points: Sequence[PointLike] | npt.NDArray[Any], color: ColorLike, width: int = 1,
        dash: float | None = None,
    ) -> None:  # fmt: skip
        """Draw the open path through ``points`` (world, ``(N, 2)``; N = 0 draws nothing).

        Args:
            points: Vertices ``(x, y)``, m.
            color: RGB, 3 integers in ``[0, 255]``.
            width: Stroke width, pixels, an int in ``[1, 64]``.
            dash: Dash length in pixels, continuous across vertices, or ``None`` for solid.

        Raises:
            ValueError: ``points`` is not a finite ``(N, 2)`` array, or a bad colour, width or
                dash.
        """
        try:
            pts = np.asarray(points, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"points must be an (N, 2) array of x, y in m, got {points!r}"
            ) from None
        if pts.size == 0:
            pts = pts.reshape(0, 2)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"points must be an (N, 2) array of x, y in m, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("points must be finite")
        rgb, w, d = _color(color), _width(width), _dash(dash)
        if len(pts):
            self._stroke([self.to_pixel(x, y) for x, y in pts.tolist()], rgb, w, d)

    def rect(
        self, xmin: float, xmax: float, ymin: float, ymax: float, color: ColorLike,
        width: int = 1, dash: float | None = None, fill: ColorLike | None = None,
    ) -> None:  # fmt: skip
        """Draw an axis-aligned world rectangle: optional fill, then its outline on top.

        Args:
            xmin: Left edge, m.
            xmax: Right edge, m (``>= xmin``).
            ymin: Bottom edge, m.
            ymax: Top edge, m (``>= ymin``).
            color: Outline RGB, 3 integers in ``[0, 255]``.
            width: Outline width, pixels, an int in ``[1, 64]``.
            dash: Outline dash length in pixels, or ``None`` for solid.
            fill: Interior RGB, or ``None`` to leave the interior untouched.

        Raises:
            ValueError: Non-finite or inverted edges, or a bad colour, width or dash.
        """
        x0, x1, y0, y1 = _floats("rect", (xmin, xmax, ymin, ymax), 4, "4 edges, m")
        if x0 > x1 or y0 > y1:
            raise ValueError(f"rect needs xmin <= xmax and ymin <= ymax, got {(x0, x1, y0, y1)}")
        outline, w, d = _color(color), _width(width), _dash(dash)
        if fill is not None:
            fill_rgb = _color(fill, "fill")
            c0, r0 = self.to_pixel(x0, y1)
            c1, r1 = self.to_pixel(x1, y0)
            box = self._box
            lo_c, hi_c = math.ceil(max(c0, box[0])), math.floor(min(c1, box[1]))
            lo_r, hi_r = math.ceil(max(r0, box[2])), math.floor(min(r1, box[3]))
            if lo_c <= hi_c and lo_r <= hi_r:
                self._draw.rectangle((lo_c, lo_r, hi_c, hi_r), fill=fill_rgb)
        corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
        self._stroke([self.to_pixel(x, y) for x, y in corners], outline, w, d)

    def circle(
        self, center: PointLike, radius_m: float, color: ColorLike, fill: bool = True,
        width: int = 1,
    ) -> None:  # fmt: skip
        """Draw a world circle, filled or as an outline (at least 1 pixel in radius).

        Args:
            center: Centre ``(x, y)``, m.
            radius_m: Radius, m (``>= 0``).
            color: RGB, 3 integers in ``[0, 255]``.
            fill: Paint the whole disk if true, else only the outline.
            width: Outline width, pixels, an int in ``[1, 64]`` (ignored when filled).

        Raises:
            ValueError: A non-finite centre, a negative or non-finite radius, or a bad colour
                or width.
        """
        cx, cy = _floats("center", center, 2, "(x, y), m")
        (radius,) = _floats("radius_m", (radius_m,), 1, "a number >= 0, m")
        if radius < 0.0:
            raise ValueError(f"radius_m must be >= 0, got {radius}")
        rgb, w = _color(color), _width(width)
        r = max(1.0, radius * self._scale)
        c, row = self.to_pixel(cx, cy)
        if not (-r - MAX_SIZE < c < self._width + r + MAX_SIZE) or not (
            -r - MAX_SIZE < row < self._height + r + MAX_SIZE
        ):
            return  # far off the picture
        box = (c - r, row - r, c + r, row + r)
        if fill:
            self._draw.ellipse(box, fill=rgb)
        else:
            self._draw.ellipse(box, outline=rgb, width=w)

    def marker(
        self, p: PointLike, color: ColorLike, size_px: int = 7, kind: MarkerKind = "asterisk",
        width: int = 1,
    ) -> None:  # fmt: skip
        """Draw a fixed-size (in pixels) marker centred on the world point ``p``.

        Args:
            p: Centre ``(x, y)``, m.
            color: RGB, 3 integers in ``[0, 255]``.
            size_px: Overall marker size, pixels, an int in ``[1, 4096]``.
            kind: ``"asterisk"`` (``-``, ``|`` and both diagonals), ``"cross"`` (an ``x``),
                ``"plus"`` (a ``+``) or ``"dot"`` (a filled disk; at size 1, the one pixel
                whose centre is nearest ``p``).
            width: Stroke width, pixels, an int in ``[1, 64]`` (ignored for ``"dot"``).

        Raises:
            ValueError: A non-finite point, or a bad colour, size, kind or width.
        """
        x, y = _floats("p", p, 2, "(x, y), m")
        rgb, size, w = _color(color), _size("size_px", size_px), _width(width)
        if kind not in MARKER_KINDS:
            raise ValueError(f"kind must be one of {list(MARKER_KINDS)}, got {kind!r}")
        c, r = self.to_pixel(x, y)
        h = (size - 1) / 2.0
        if kind == "dot":
            if size == 1:  # Pillow's ellipse of zero size draws nothing: the pixel under p
                if -1.0 < c < self._width and -1.0 < r < self._height:
                    col, row = round(c), round(r)
                    if 0 <= col < self._width and 0 <= row < self._height:
                        self._draw.point((col, row), fill=rgb)
                return
            self._draw.ellipse((c - h, r - h, c + h, r + h), fill=rgb)
            return
        strokes = {
            "plus": [((-h, 0.0), (h, 0.0)), ((0.0, -h), (0.0, h))],
            "cross": [((-h, -h), (h, h)), ((-h, h), (h, -h))],
        }
        strokes["asterisk"] = strokes["plus"] + strokes["cross"]
        for (a0, a1), (b0, b1) in strokes[kind]:
            self._stroke([(c + a0, r + a1), (c + b0, r + b1)], rgb, w, None)
