"""The top-down view's canvas (Pillow): strokes, fills and markers land on their pixels."""

from __future__ import annotations

import numpy as np
import pytest

from uav_nav_env.envs.topdown import Canvas

RED = (255, 0, 0)
BLUE = (0, 0, 255)
WHITE = (255, 255, 255)


def _is(img: np.ndarray, color: tuple[int, int, int]) -> np.ndarray:
    return np.all(img == np.array(color, dtype=np.uint8), axis=-1)


def _unit_canvas(size: int = 101) -> Canvas:
    """0..10 m square on a size x size canvas: (x, y) -> (10 x, 10 (10 - y)) for size 101."""
    return Canvas(size, size, bounds=(0.0, 10.0, 0.0, 10.0))


def test_shape_dtype_and_background() -> None:
    canvas = Canvas(64, 48, bounds=(-1.0, 1.0, -1.0, 1.0), background=(10, 20, 30))
    img = canvas.image
    assert img.shape == (48, 64, 3)
    assert img.dtype == np.uint8
    assert np.all(img == np.array([10, 20, 30], dtype=np.uint8))
    assert np.all(_is(Canvas(8, 8, (0.0, 1.0, 0.0, 1.0)).image, WHITE))


def test_image_is_a_copy() -> None:
    canvas = _unit_canvas()
    img = canvas.image
    img[:] = 0
    assert np.all(_is(canvas.image, WHITE))


def test_to_pixel_orientation() -> None:
    canvas = _unit_canvas()
    assert canvas.to_pixel(0.0, 10.0) == pytest.approx((0.0, 0.0))
    assert canvas.to_pixel(10.0, 0.0) == pytest.approx((100.0, 100.0))
    assert canvas.to_pixel(2.0, 7.0) == pytest.approx((20.0, 30.0))


def test_horizontal_line_row() -> None:
    canvas = _unit_canvas()
    canvas.line((1.0, 4.0), (9.0, 4.0), RED)
    hit = _is(canvas.image, RED)
    rows, cols = np.nonzero(hit)
    assert set(rows.tolist()) == {60}
    assert cols.min() == 10 and cols.max() == 90
    assert hit[60, 10:91].all()


def test_line_width() -> None:
    canvas = _unit_canvas()
    canvas.line((1.0, 4.0), (9.0, 4.0), RED, width=3)
    rows = np.nonzero(_is(canvas.image, RED))[0]
    assert set(rows.tolist()) == {59, 60, 61}


def test_dashed_line_has_gaps() -> None:
    canvas = _unit_canvas()
    canvas.line((0.0, 5.0), (10.0, 5.0), RED, dash=10)
    row = _is(canvas.image, RED)[50]
    assert row[0:9].all()
    assert not row[12:19].any()
    assert row[21:29].all()
    assert 0.4 < row.mean() < 0.6
    assert not _is(canvas.image, RED)[:50].any()


def test_rect_outline_only() -> None:
    canvas = _unit_canvas()
    canvas.rect(2.0, 8.0, 3.0, 6.0, RED)
    hit = _is(canvas.image, RED)
    # Rows: ymax=6 -> 40, ymin=3 -> 70; columns: 20 .. 80.
    assert hit[40, 20:81].all() and hit[70, 20:81].all()
    assert hit[40:71, 20].all() and hit[40:71, 80].all()
    assert not hit[41:70, 21:80].any()
    assert np.all(_is(canvas.image[41:70, 21:80], WHITE))
    assert not hit[:40].any() and not hit[71:].any()


def test_rect_fill_and_dash() -> None:
    canvas = _unit_canvas()
    canvas.rect(2.0, 8.0, 3.0, 6.0, RED, fill=BLUE)
    img = canvas.image
    assert np.all(_is(img[41:70, 21:80], BLUE))
    assert _is(img, RED)[40, 20:81].all()
    assert not _is(img, BLUE)[:40].any()

    dashed = _unit_canvas()
    dashed.rect(2.0, 8.0, 3.0, 6.0, RED, width=2, dash=4)
    edge = _is(dashed.image, RED)[70, 20:81]
    assert edge.any() and not edge.all()


def test_aspect_ratio_preserved() -> None:
    canvas = Canvas(200, 100, bounds=(0.0, 4.0, 0.0, 2.0), background=(0, 0, 0))
    wide = Canvas(300, 100, bounds=(0.0, 1.0, 0.0, 1.0), background=(0, 0, 0))
    for c in (canvas, wide):
        c.rect(0.0, 1.0, 0.0, 1.0, WHITE, fill=WHITE)
        rows, cols = np.nonzero(_is(c.image, WHITE))
        h, w = rows.max() - rows.min() + 1, cols.max() - cols.min() + 1
        assert abs(int(h) - int(w)) <= 1
    # The 1 m x 1 m square on the 300 x 100 canvas is centred horizontally.
    cols = np.nonzero(_is(wide.image, WHITE).any(axis=0))[0]
    assert abs((cols.min() + cols.max()) / 2 - 149.5) <= 1.0


def test_circle_filled_and_outline() -> None:
    canvas = _unit_canvas()
    canvas.circle((5.0, 5.0), 1.0, RED)
    hit = _is(canvas.image, RED)
    assert hit[50, 50] and hit[50, 60] and hit[40, 50] and not hit[50, 62]
    assert np.pi * 10**2 <= int(hit.sum()) <= np.pi * 11**2  # the disk, at most a pixel more

    ring = _unit_canvas()
    ring.circle((5.0, 5.0), 1.0, RED, fill=False)
    hit = _is(ring.image, RED)
    assert hit[50, 60] and hit[50, 40] and hit[40, 50] and hit[60, 50]
    assert not hit[45:56, 45:56].any()

    tiny = _unit_canvas()
    tiny.circle((5.0, 5.0), 0.0, BLUE)
    assert _is(tiny.image, BLUE)[50, 50]


@pytest.mark.parametrize("kind", ["asterisk", "cross", "plus", "dot"])
def test_markers_near_point(kind: str) -> None:
    canvas = _unit_canvas()
    canvas.marker((3.0, 7.0), RED, size_px=7, kind=kind)  # type: ignore[arg-type]
    rows, cols = np.nonzero(_is(canvas.image, RED))
    assert rows.size > 0
    assert rows.min() >= 27 and rows.max() <= 33
    assert cols.min() >= 27 and cols.max() <= 33


def test_asterisk_has_four_strokes() -> None:
    canvas = _unit_canvas()
    canvas.marker((5.0, 5.0), RED, size_px=9)
    hit = _is(canvas.image, RED)
    assert hit[50, 46] and hit[50, 54] and hit[46, 50] and hit[54, 50]
    assert hit[47, 47] and hit[53, 53] and hit[47, 53] and hit[53, 47]


def test_polyline() -> None:
    canvas = _unit_canvas()
    canvas.polyline([(1.0, 1.0), (1.0, 9.0), (9.0, 9.0)], RED, width=2)
    hit = _is(canvas.image, RED)
    assert hit[50, 10] and hit[10, 50]
    assert not hit[50, 50]
    canvas.polyline(np.zeros((0, 2)), RED)
    canvas.polyline([(5.0, 5.0)], BLUE)
    assert _is(canvas.image, BLUE)[50, 50]


def test_far_outside_does_not_raise() -> None:
    canvas = _unit_canvas()
    canvas.line((-1e9, 5.0), (1e9, 5.0), RED)
    assert _is(canvas.image, RED)[50].all()
    canvas.line((-1e300, -1e300), (1e300, 1e300), BLUE, dash=5)
    canvas.line((1e6, 1e6), (2e6, 2e6), BLUE, width=5)
    canvas.polyline([(-1e12, 0.0), (0.0, 1e12), (1e15, -1e15)], BLUE)
    canvas.rect(-1e200, 1e200, -1e200, 1e200, BLUE, fill=(0, 255, 0))
    canvas.circle((1e250, 0.0), 1.0, BLUE)
    canvas.circle((0.0, 0.0), 1e250, BLUE, fill=False)
    canvas.marker((-1e100, 1e100), BLUE)
    assert canvas.image.shape == (101, 101, 3)


def test_deterministic() -> None:
    def draw() -> np.ndarray:
        c = Canvas(120, 90, bounds=(-3.0, 3.0, -2.0, 2.0))
        c.polyline(np.cumsum(np.full((30, 2), 0.1), axis=0) - 1.5, BLUE, width=2)
        c.rect(-1.0, 0.5, -0.5, 1.0, RED, width=2, dash=6)
        c.circle((0.3, 0.2), 0.4, BLUE, fill=False, width=2)
        c.marker((1.0, -1.0), RED, size_px=11)
        return c.image

    assert np.array_equal(draw(), draw())


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"width": 0}, "width"),
        ({"width": 5000}, "width"),
        ({"width": 10.0}, "width"),
        ({"height": -1}, "height"),
        ({"bounds": (1.0, 0.0, 0.0, 1.0)}, "bounds"),
        ({"bounds": (0.0, 1.0, 0.0, float("nan"))}, "bounds"),
        ({"bounds": (0.0, 1.0)}, "bounds"),
        ({"background": (0, 0, 300)}, "background"),
    ],
)
def test_bad_canvas_raises(kwargs: dict[str, object], match: str) -> None:
    args: dict[str, object] = {"width": 10, "height": 10, "bounds": (0.0, 1.0, 0.0, 1.0)}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        Canvas(**args)  # type: ignore[arg-type]


def test_bad_drawing_args_raise() -> None:
    canvas = _unit_canvas()
    with pytest.raises(ValueError, match="color"):
        canvas.line((0, 0), (1, 1), (0, 0))
    with pytest.raises(ValueError, match="color"):
        canvas.line((0, 0), (1, 1), (0, 0, -1))
    with pytest.raises(ValueError, match="width"):
        canvas.line((0, 0), (1, 1), RED, width=0)
    with pytest.raises(ValueError, match="dash"):
        canvas.line((0, 0), (1, 1), RED, dash=0.0)
    with pytest.raises(ValueError, match="q"):
        canvas.line((0, 0), (float("inf"), 1), RED)
    with pytest.raises(ValueError, match="points"):
        canvas.polyline([(0.0, 0.0, 0.0)], RED)
    with pytest.raises(ValueError, match="xmax"):
        canvas.rect(2.0, 1.0, 0.0, 1.0, RED)
    with pytest.raises(ValueError, match="fill"):
        canvas.rect(0.0, 1.0, 0.0, 1.0, RED, fill=(1, 2))
    with pytest.raises(ValueError, match="radius_m"):
        canvas.circle((0, 0), -1.0, RED)
    with pytest.raises(ValueError, match="kind"):
        canvas.marker((0, 0), RED, kind="star")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="size_px"):
        canvas.marker((0, 0), RED, size_px=0)


def test_a_one_pixel_dot_colours_exactly_its_pixel() -> None:
    canvas = Canvas(11, 11, bounds=(0.0, 10.0, 0.0, 10.0))
    canvas.marker((5.0, 5.0), (0, 0, 0), size_px=1, kind="dot")
    hit = _is(canvas.image, (0, 0, 0))
    assert int(hit.sum()) == 1 and hit[5, 5]
    # Off a pixel's centre: the nearest pixel; off the picture: nothing (and no error).
    canvas.marker((2.3, 7.8), RED, size_px=1, kind="dot")
    canvas.marker((10.4, -0.4), RED, size_px=1, kind="dot")
    canvas.marker((-0.6, 5.0), BLUE, size_px=1, kind="dot")
    canvas.marker((1e300, -1e300), BLUE, size_px=1, kind="dot")
    rows, cols = np.nonzero(_is(canvas.image, RED))
    assert sorted(zip(rows.tolist(), cols.tolist(), strict=True)) == [(2, 2), (10, 10)]
    assert not _is(canvas.image, BLUE).any()
