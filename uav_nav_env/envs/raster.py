"""A tiny deterministic software rasteriser for top-down ``rgb_array`` renders.

Everything is drawn with numpy into a ``(H, W, 3)`` ``uint8`` buffer: no display, no plotting
library. Coordinates given to the drawing methods are world metres (top-down view, +x to the
right, +y up); :meth:`Canvas.to_pixel` maps them to continuous pixel coordinates in which the
centre of the pixel in row ``r``, column ``c`` is at ``(c, r)``.

>>> canvas = Canvas(5, 5, bounds=(0.0, 4.0, 0.0, 4.0))
>>> canvas.to_pixel(0.0, 4.0), canvas.to_pixel(4.0, 0.0)
((0.0, 0.0), (4.0, 4.0))
>>> canvas.line((0.0, 2.0), (4.0, 2.0), color=(255, 0, 0))
>>> canvas.image[2, :, 0].tolist(), canvas.image[2, :, 1].tolist()
([255, 255, 255, 255, 255], [0, 0, 0, 0, 0])
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Literal, TypeAlias

import numpy as np
import numpy.typing as npt

__all__ = ["MAX_LINE_WIDTH", "MAX_SIZE", "Canvas"]

MAX_SIZE = 4096
"""Largest accepted canvas width or height, pixels."""

MAX_LINE_WIDTH = 64
"""Largest accepted stroke width, pixels."""

_SAMPLE_SPACING_PX = 0.5

ColorLike: TypeAlias = "Sequence[float] | npt.NDArray[Any]"
PointLike: TypeAlias = "Sequence[float] | npt.NDArray[Any]"
MarkerKind: TypeAlias = Literal["asterisk", "cross", "plus", "dot"]

_Box = tuple[float, float, float, float]


def _size(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an int, got {value!r}")
    if not 1 <= int(value) <= MAX_SIZE:
        raise ValueError(f"{name} must be in [1, {MAX_SIZE}], got {value!r}")
    return int(value)


def _bounds(value: object) -> _Box:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"bounds must be 4 numbers (xmin, xmax, ymin, ymax), got {value!r}"
        ) from None
    if arr.shape != (4,):
        raise ValueError(f"bounds must be 4 numbers (xmin, xmax, ymin, ymax), got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"bounds must be finite, got {tuple(arr.tolist())}")
    xmin, xmax, ymin, ymax = (float(v) for v in arr)
    if not (xmin < xmax and ymin < ymax):
        raise ValueError(f"bounds need xmin < xmax and ymin < ymax, got {(xmin, xmax, ymin, ymax)}")
    return (xmin, xmax, ymin, ymax)


def _color(value: object, name: str = "color") -> npt.NDArray[np.uint8]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 integers in [0, 255], got {value!r}") from None
    if (
        arr.shape != (3,)
        or not np.all(np.isfinite(arr))
        or np.any(arr < 0)
        or np.any(arr > 255)
        or np.any(arr != np.round(arr))
    ):
        raise ValueError(f"{name} must be 3 integers in [0, 255], got {value!r}")
    return arr.astype(np.uint8)


def _point(name: str, value: object) -> tuple[float, float]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 2 numbers (x, y), got {value!r}") from None
    if arr.shape != (2,):
        raise ValueError(f"{name} must be 2 numbers (x, y), got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {tuple(arr.tolist())}")
    return (float(arr[0]), float(arr[1]))


def _finite(name: str, value: Any) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite, got {out}")
    return out


def _line_width(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"width must be an int, got {value!r}")
    if not 1 <= int(value) <= MAX_LINE_WIDTH:
        raise ValueError(f"width must be in [1, {MAX_LINE_WIDTH}], got {value!r}")
    return int(value)


def _dash(value: object) -> float | None:
    if value is None:
        return None
    out = _finite("dash", value)
    if out < 1.0:
        raise ValueError(f"dash must be at least 1 pixel, got {out}")
    return out


def _clip_segment(
    p: tuple[float, float], q: tuple[float, float], box: _Box
) -> tuple[float, float] | None:
    """Liang-Barsky: the parameter interval ``[t0, t1]`` of ``p + t (q - p)`` inside ``box``."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    if not (math.isfinite(dx) and math.isfinite(dy)):
        return None
    t0, t1 = 0.0, 1.0
    for den, num in (
        (-dx, p[0] - box[0]),
        (dx, box[1] - p[0]),
        (-dy, p[1] - box[2]),
        (dy, box[3] - p[1]),
    ):
        if den == 0.0:
            if num < 0.0:
                return None
            continue
        t = num / den
        if den < 0.0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
        if t0 > t1:
            return None
    return (t0, t1)


class Canvas:
    """An RGB raster showing the world rectangle ``bounds`` seen from above.

    The bounds are fitted into the canvas with equal metres per pixel on both axes and centred;
    ``(xmin, ymax)`` and ``(xmax, ymin)`` land on pixel centres of the fitted region, so a
    rectangle drawn on the bounds is fully visible. Image row 0 is the ``ymax`` side.

    Args:
        width: Canvas width, pixels, in ``[1, 4096]``.
        height: Canvas height, pixels, in ``[1, 4096]``.
        bounds: ``(xmin, xmax, ymin, ymax)`` of the world region shown, metres.
        background: Fill colour, 3 integers in ``[0, 255]``.

    Raises:
        ValueError: If a size, the bounds or the background colour is invalid.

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
        self._bounds = _bounds(bounds)
        self._background = _color(background, "background")
        xmin, xmax, ymin, ymax = self._bounds
        span_x, span_y = max(self._width - 1, 1), max(self._height - 1, 1)
        scale = min(span_x / (xmax - xmin), span_y / (ymax - ymin))
        self._scale = scale
        self._ox = 0.5 * ((self._width - 1) - (xmax - xmin) * scale)
        self._oy = 0.5 * ((self._height - 1) - (ymax - ymin) * scale)
        self._buf = np.empty((self._height, self._width, 3), dtype=np.uint8)
        self.clear()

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
        """The world region fitted into the canvas, ``(xmin, xmax, ymin, ymax)``, metres."""
        return self._bounds

    @property
    def pixels_per_metre(self) -> float:
        """Scale of the view (the same on both axes), pixels per metre."""
        return self._scale

    @property
    def image(self) -> npt.NDArray[np.uint8]:
        """A copy of the raster, ``uint8`` of shape ``(height, width, 3)``."""
        return self._buf.copy()

    def clear(self) -> None:
        """Repaint the whole canvas with the background colour."""
        self._buf[:] = self._background

    def to_pixel(self, x: float, y: float) -> tuple[float, float]:
        """Continuous pixel coordinates ``(column, row)`` of the world point ``(x, y)``.

        Pixel centres sit at integer coordinates; rows grow downwards (towards ``ymin``).
        """
        xmin, _, _, ymax = self._bounds
        return (
            self._ox + (float(x) - xmin) * self._scale,
            self._oy + (ymax - float(y)) * self._scale,
        )

    def _to_world(self, col: float, row: float) -> tuple[float, float]:
        xmin, _, _, ymax = self._bounds
        return (xmin + (col - self._ox) / self._scale, ymax - (row - self._oy) / self._scale)

    def _paint_block(
        self, row_lo: int, row_hi: int, col_lo: int, col_hi: int, rgb: npt.NDArray[np.uint8]
    ) -> None:
        """Paint the inclusive pixel block (indices already inside the image)."""
        self._buf[row_lo : row_hi + 1, col_lo : col_hi + 1] = rgb

    def _pixel_box(self, margin: float) -> _Box:
        return (-margin, self._width - 1 + margin, -margin, self._height - 1 + margin)

    def _world_box(self, margin: float) -> _Box:
        x0, y1 = self._to_world(-margin, -margin)
        x1, y0 = self._to_world(self._width - 1 + margin, self._height - 1 + margin)
        return (x0, x1, y0, y1)

    # ------------------------------------------------------------------ low-level strokes

    def _samples(
        self,
        a: tuple[float, float],
        b: tuple[float, float],
        phase: float,
        dash: float | None,
    ) -> npt.NDArray[np.float64]:
        """Points every <= 0.5 px from ``a`` to ``b`` (pixels), dash gaps removed."""
        length = math.hypot(b[0] - a[0], b[1] - a[1])
        n = math.ceil(length / _SAMPLE_SPACING_PX) + 1
        t = np.linspace(0.0, 1.0, n)
        pts = np.empty((n, 2))
        pts[:, 0] = a[0] + t * (b[0] - a[0])
        pts[:, 1] = a[1] + t * (b[1] - a[1])
        if dash is not None:
            on = np.floor((phase + t * length) / dash) % 2 == 0
            pts = pts[on]
        return pts

    def _stamp(
        self, pts: npt.NDArray[np.float64], color: npt.NDArray[np.uint8], width: int
    ) -> None:
        """Paint a ``width`` x ``width`` square centred on each point (pixel coordinates)."""
        if pts.size == 0:
            return
        start = np.floor(pts - 0.5 * (width - 1) + 0.5).astype(np.int64)
        start = np.unique(start, axis=0)
        offsets = np.arange(width)
        cols = (start[:, 0, None, None] + offsets[None, None, :]).repeat(width, axis=1).ravel()
        rows = (start[:, 1, None, None] + offsets[None, :, None]).repeat(width, axis=2).ravel()
        keep = (cols >= 0) & (cols < self._width) & (rows >= 0) & (rows < self._height)
        self._buf[rows[keep], cols[keep]] = color

    def _stroke_world(
        self,
        points: npt.NDArray[np.float64],
        color: npt.NDArray[np.uint8],
        width: int,
        dash: float | None,
    ) -> None:
        """Stroke the open path through ``points`` (world, ``(N, 2)``), dash phase continuous."""
        if len(points) == 0:
            return
        margin = width + 1.0
        wbox = self._world_box(margin)
        if len(points) == 1:
            c, r = self.to_pixel(points[0, 0], points[0, 1])
            if _clip_segment((c, r), (c, r), self._pixel_box(margin)) is not None:
                self._stamp(np.array([[c, r]]), color, width)
            return
        period = 2.0 * dash if dash is not None else 1.0
        phase = 0.0
        chunks: list[npt.NDArray[np.float64]] = []
        for i in range(len(points) - 1):
            p = (float(points[i, 0]), float(points[i, 1]))
            q = (float(points[i + 1, 0]), float(points[i + 1, 1]))
            seg_px = math.hypot(q[0] - p[0], q[1] - p[1]) * self._scale
            clipped = _clip_segment(p, q, wbox)
            if clipped is not None:
                t0, t1 = clipped
                dx, dy = q[0] - p[0], q[1] - p[1]
                a = self.to_pixel(p[0] + t0 * dx, p[1] + t0 * dy)
                b = self.to_pixel(p[0] + t1 * dx, p[1] + t1 * dy)
                start_phase = phase + t0 * seg_px
                start_phase = math.fmod(start_phase, period) if math.isfinite(start_phase) else 0.0
                chunks.append(self._samples(a, b, start_phase, dash))
            phase = math.fmod(phase + seg_px, period) if math.isfinite(seg_px) else 0.0
        if chunks:
            self._stamp(np.concatenate(chunks), color, width)

    def _stroke_pixels(
        self,
        segments: Sequence[tuple[tuple[float, float], tuple[float, float]]],
        color: npt.NDArray[np.uint8],
        width: int,
    ) -> None:
        """Stroke solid segments given in pixel coordinates."""
        box = self._pixel_box(width + 1.0)
        chunks: list[npt.NDArray[np.float64]] = []
        for a, b in segments:
            clipped = _clip_segment(a, b, box)
            if clipped is None:
                continue
            t0, t1 = clipped
            dx, dy = b[0] - a[0], b[1] - a[1]
            a2 = (a[0] + t0 * dx, a[1] + t0 * dy)
            b2 = (a[0] + t1 * dx, a[1] + t1 * dy)
            chunks.append(self._samples(a2, b2, 0.0, None))
        if chunks:
            self._stamp(np.concatenate(chunks), color, width)

    def _disk_pixels(
        self,
        center: tuple[float, float],
        r_outer: float,
        r_inner: float,
        color: npt.NDArray[np.uint8],
    ) -> None:
        """Paint pixels whose centre is at distance ``d`` with ``r_inner <= d <= r_outer``."""
        cx, cy = center
        rows = np.arange(self._height, dtype=float)
        cols = np.arange(self._width)
        with np.errstate(over="ignore", invalid="ignore"):
            dy = rows - cy
            hw_out = np.sqrt((r_outer - dy) * (r_outer + dy))
            valid = np.isfinite(cx) & (hw_out >= 0.0)
            if not np.any(valid):
                return
            sel = np.nonzero(valid)[0]
            lo = np.clip(np.ceil(cx - hw_out[sel]), -1, self._width)
            hi = np.clip(np.floor(cx + hw_out[sel]), -1, self._width)
            mask = (cols[None, :] >= lo[:, None]) & (cols[None, :] <= hi[:, None])
            if r_inner > 0.0:
                hw_in = np.sqrt((r_inner - dy[sel]) * (r_inner + dy[sel]))
                inner = hw_in >= 0.0
                lo_i = np.where(inner, cx - hw_in, np.inf)
                hi_i = np.where(inner, cx + hw_in, -np.inf)
                mask &= ~((cols[None, :] > lo_i[:, None]) & (cols[None, :] < hi_i[:, None]))
        rr, cc = np.nonzero(mask)
        self._buf[sel[rr], cc] = color

    # ------------------------------------------------------------------ public drawing API

    def line(
        self,
        p: PointLike,
        q: PointLike,
        color: ColorLike,
        width: int = 1,
        dash: float | None = None,
    ) -> None:
        """Draw the world segment ``p``-``q``.

        Parts outside the image are clipped away; endpoints may be arbitrarily far outside.

        Args:
            p: Start point ``(x, y)``, metres.
            q: End point ``(x, y)``, metres.
            color: RGB, 3 integers in ``[0, 255]``.
            width: Stroke width, pixels, in ``[1, 64]``.
            dash: Dash length in pixels (>= 1, gaps equally long), or ``None`` for solid.

        Raises:
            ValueError: On non-finite points, a bad colour, width or dash.
        """
        pts = np.array([_point("p", p), _point("q", q)])
        self._stroke_world(pts, _color(color), _line_width(width), _dash(dash))

    def polyline(
        self,
        points: Sequence[PointLike] | npt.NDArray[Any],
        color: ColorLike,
        width: int = 1,
        dash: float | None = None,
    ) -> None:
        """Draw the open path through ``points`` (world, ``(N, 2)``; N = 0 draws nothing).

        Args:
            points: Vertices ``(x, y)``, metres.
            color: RGB, 3 integers in ``[0, 255]``.
            width: Stroke width, pixels, in ``[1, 64]``.
            dash: Dash length in pixels, continuous across vertices, or ``None`` for solid.

        Raises:
            ValueError: If ``points`` is not a finite ``(N, 2)`` array, or on a bad colour,
                width or dash.
        """
        try:
            pts = np.asarray(points, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"points must be an (N, 2) array, got {points!r}") from None
        if pts.size == 0:
            pts = pts.reshape(0, 2)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"points must be an (N, 2) array, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("points must be finite")
        self._stroke_world(pts, _color(color), _line_width(width), _dash(dash))

    def rect(
        self,
        xmin: float,
        xmax: float,
        ymin: float,
        ymax: float,
        color: ColorLike,
        width: int = 1,
        dash: float | None = None,
        fill: ColorLike | None = None,
    ) -> None:
        """Draw an axis-aligned world rectangle: optional fill, then its outline on top.

        Args:
            xmin: Left edge, metres.
            xmax: Right edge, metres (``>= xmin``).
            ymin: Bottom edge, metres.
            ymax: Top edge, metres (``>= ymin``).
            color: Outline RGB, 3 integers in ``[0, 255]``.
            width: Outline width, pixels, in ``[1, 64]``.
            dash: Outline dash length in pixels, or ``None`` for solid.
            fill: Interior RGB, or ``None`` to leave the interior untouched.

        Raises:
            ValueError: On non-finite or inverted edges, or a bad colour, width or dash.
        """
        x0, x1 = _finite("xmin", xmin), _finite("xmax", xmax)
        y0, y1 = _finite("ymin", ymin), _finite("ymax", ymax)
        if x0 > x1:
            raise ValueError(f"rect needs xmin <= xmax, got xmin={x0} xmax={x1}")
        if y0 > y1:
            raise ValueError(f"rect needs ymin <= ymax, got ymin={y0} ymax={y1}")
        outline = _color(color)
        line_width, dash_px = _line_width(width), _dash(dash)
        if fill is not None:
            fill_rgb = _color(fill, "fill")
            c0, r0 = self.to_pixel(x0, y1)
            c1, r1 = self.to_pixel(x1, y0)
            lo_c = math.ceil(max(c0, -1.0))
            hi_c = math.floor(min(c1, float(self._width)))
            lo_r = math.ceil(max(r0, -1.0))
            hi_r = math.floor(min(r1, float(self._height)))
            lo_c, lo_r = max(lo_c, 0), max(lo_r, 0)
            hi_c, hi_r = min(hi_c, self._width - 1), min(hi_r, self._height - 1)
            if lo_c <= hi_c and lo_r <= hi_r:
                self._paint_block(lo_r, hi_r, lo_c, hi_c, fill_rgb)
        corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
        self._stroke_world(corners, outline, line_width, dash_px)

    def circle(
        self,
        center: PointLike,
        radius_m: float,
        color: ColorLike,
        fill: bool = True,
        width: int = 1,
    ) -> None:
        """Draw a world circle, filled or as an outline.

        Args:
            center: Centre ``(x, y)``, metres.
            radius_m: Radius, metres (``>= 0``); drawn at least 1 pixel in radius.
            color: RGB, 3 integers in ``[0, 255]``.
            fill: Paint the whole disk if true, else only the outline.
            width: Outline width, pixels, in ``[1, 64]`` (ignored when filled).

        Raises:
            ValueError: On a non-finite centre, a negative or non-finite radius, or a bad
                colour or width.
        """
        cx, cy = _point("center", center)
        radius = _finite("radius_m", radius_m)
        if radius < 0.0:
            raise ValueError(f"radius_m must be >= 0, got {radius}")
        rgb, line_width = _color(color), _line_width(width)
        r_px = max(1.0, radius * self._scale)
        c = self.to_pixel(cx, cy)
        if fill:
            self._disk_pixels(c, r_px, 0.0, rgb)
        else:
            half = 0.5 * line_width
            self._disk_pixels(c, r_px + half, r_px - half, rgb)

    def marker(
        self,
        p: PointLike,
        color: ColorLike,
        size_px: int = 7,
        kind: MarkerKind = "asterisk",
        width: int = 1,
    ) -> None:
        """Draw a fixed-size (in pixels) marker centred on the world point ``p``.

        Args:
            p: Centre ``(x, y)``, metres.
            color: RGB, 3 integers in ``[0, 255]``.
            size_px: Overall marker size, pixels, in ``[1, 4096]``.
            kind: ``"asterisk"`` (4 crossing strokes: ``-``, ``|`` and both diagonals),
                ``"cross"`` (an ``x``), ``"plus"`` (a ``+``) or ``"dot"`` (a filled disk).
            width: Stroke width, pixels, in ``[1, 64]`` (ignored for ``"dot"``).

        Raises:
            ValueError: On a non-finite point, a bad colour, size, kind or width.
        """
        x, y = _point("p", p)
        rgb = _color(color)
        size = _size("size_px", size_px)
        line_width = _line_width(width)
        if kind not in ("asterisk", "cross", "plus", "dot"):
            raise ValueError(f"kind must be 'asterisk', 'cross', 'plus' or 'dot', got {kind!r}")
        cx, cy = self.to_pixel(x, y)
        half = 0.5 * (size - 1)
        reach = half + line_width + 1.0
        if not (
            -reach <= cx <= self._width - 1 + reach and -reach <= cy <= self._height - 1 + reach
        ):
            return
        if kind == "dot":
            self._disk_pixels((cx, cy), max(half, 0.5), 0.0, rgb)
            return
        plus = [((cx - half, cy), (cx + half, cy)), ((cx, cy - half), (cx, cy + half))]
        if kind == "plus":
            segments = plus
        elif kind == "cross":
            segments = [
                ((cx - half, cy - half), (cx + half, cy + half)),
                ((cx - half, cy + half), (cx + half, cy - half)),
            ]
        else:
            # The diagonals reach the same radius as the straight strokes: a round star.
            diag = half / math.sqrt(2.0)
            segments = [
                *plus,
                ((cx - diag, cy - diag), (cx + diag, cy + diag)),
                ((cx - diag, cy + diag), (cx + diag, cy - diag)),
            ]
        self._stroke_pixels(segments, rgb, line_width)
