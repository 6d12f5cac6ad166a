"""The envs' views: 3-D frames (chase, overview) and the top-down map, checked by their pixels.

A frame's pixels are compared with where the env's own ``project()`` puts the UAV, the zones
and the target; the decorations are checked to be invisible to both depth methods; and a
rendered episode is checked to be the unrendered one, bit for bit.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uav_nav_env  # noqa: F401
from uav_nav_env.envs.views import TRAIL_RGB, Camera, overview_camera
from uav_nav_env.geometry import AABB
from uav_nav_env.sensors import DepthCamera, DepthCameraConfig
from uav_nav_env.sim import SimWorld

CASE = {
    "UavRestrictedArea-v0": "1.2",
    "UavRestrictedArea-v1": "1.2",
    "UavStaticObstacles-v0": "pillars",
    "UavStaticObstacles-v1": "pillars",
    "UavDynamicObstacle-v0": "4.1",
    "UavDynamicObstacle-v1": "4.1",
    "UavDynamicObstacle-v2": "4.1",
    "UavNavigation-v1": "zone-wall",
    "UavNavigation-v2": "zone-wall",
}
"""A named layout per registered env."""
SIZE = {"chase": (96, 72), "overview": (240, 180), "top": (120, 90)}
"""Small frames; the overview's is larger so the UAV, tens of metres away, covers pixels."""
UP = np.array([0.0, 0.0, 1.0], dtype=np.float32)


def _env(env_id: str, view: str, **kwargs: object) -> gym.Env:
    return gym.make(env_id, case=CASE[env_id], render_mode="rgb_array", render_view=view,
                    render_size=SIZE[view], **kwargs)  # fmt: skip


def _climbed(env: gym.Env, steps: int = 8) -> np.ndarray:
    env.reset(seed=0)
    for _ in range(steps):
        env.step(UP)
    return np.asarray(env.unwrapped.world.pose(env.unwrapped.uav.body)[0])


def _pixel(frame: np.ndarray, uv: np.ndarray) -> np.ndarray:
    c, r = (round(float(v)) for v in uv)
    return frame[r, c].astype(int)


@pytest.mark.parametrize("view", ["chase", "overview", "top"])
@pytest.mark.parametrize("env_id", sorted(CASE))
def test_the_uav_is_where_its_projection_says(env_id, view):
    env = _env(env_id, view)
    try:
        position = _climbed(env)
        frame = env.render()
        (uv,) = env.unwrapped.project([position])
    finally:
        env.close()
    w, h = SIZE[view]
    assert frame.shape == (h, w, 3) and frame.dtype == np.uint8
    assert 0 <= uv[0] < w and 0 <= uv[1] < h
    r, g, b = _pixel(frame, uv)
    if view == "top":
        assert (r, g, b) == TRAIL_RGB  # drawn in exactly its colour
    else:
        assert r < 90 and g < 130 and b > r + 60, (r, g, b)  # the body's blue, not the sky's
        if view == "chase":  # behind and above it, looking ahead: below the middle
            assert abs(uv[0] - w / 2) < 0.1 * w and h / 2 < uv[1] < 0.85 * h


@pytest.mark.parametrize("view", ["chase", "overview"])
def test_a_zone_is_tinted_and_open_ground_is_grey(view):
    env = _env("UavRestrictedArea-v1", view)
    try:
        env.reset(seed=0)
        u = env.unwrapped
        (zone,) = u.scenario.zones
        frame = env.render()
        # A point on the ground inside the zone, one well outside it (and its margin).
        inside = [(zone.xmin + zone.xmax) / 2, (zone.ymin + zone.ymax) / 2, 0.0]
        outside = [zone.xmin - 6.0, (zone.ymin + zone.ymax) / 2, 0.0]
        uv_in, uv_out = u.project([inside, outside])
    finally:
        env.close()
    for uv in (uv_in, uv_out):
        assert 0 <= uv[0] < frame.shape[1] and 0 <= uv[1] < frame.shape[0]
    r, g, b = _pixel(frame, uv_in)
    assert r > g + 50 and r > b + 50, (r, g, b)
    r, g, b = _pixel(frame, uv_out)
    assert max(r, g, b) - min(r, g, b) < 25, (r, g, b)  # the chequered grey ground


def test_the_target_and_its_pole_are_gold_in_the_overview():
    env = _env("UavRestrictedArea-v1", "overview")
    try:
        env.reset(seed=0)
        u = env.unwrapped
        frame = env.render()
        t = u.target
        uv = u.project([t, [t[0], t[1], t[2] / 2]])
    finally:
        env.close()
    for p in uv:
        r, g, b = _pixel(frame, p)
        # Gold (a zone in front may redden it): far more green than blue, unlike grey ground
        # and a zone's tint.
        assert r > 150 and g > b + 50, (r, g, b)


def test_the_top_view_draws_the_target_and_the_zones():
    env = _env("UavRestrictedArea-v1", "top")
    try:
        env.reset(seed=0)
        u = env.unwrapped
        frame = env.render()
        (zone,) = u.scenario.zones
        uv_target, uv_corner = u.project([u.target, [zone.xmin, zone.ymin, 0.0]])
    finally:
        env.close()
    assert tuple(_pixel(frame, uv_target)) == (0, 0, 0)  # the asterisk's centre
    assert tuple(_pixel(frame, uv_corner)) == (200, 40, 40)  # where the zone's dashes start


@pytest.mark.parametrize("depth_method", ["raycast", "render"])
@pytest.mark.parametrize("env_id", ["UavRestrictedArea-v1", "UavNavigation-v1"])
def test_rendering_never_changes_the_episode(env_id, depth_method):
    """The same seed gives the same episode, bit for bit, rendered every step or never."""

    def fly(render_mode: str | None) -> bytes:
        env = gym.make(env_id, case=CASE[env_id], render_mode=render_mode, render_size=32,
                       depth_method=depth_method)  # fmt: skip
        out = []
        try:
            obs, _ = env.reset(seed=3)
            for n in range(12):
                if render_mode is not None:
                    env.unwrapped.render_view = ("chase", "overview", "top")[n % 3]
                    env.render()
                obs, reward, *_ = env.step(np.array([0.8, 0.3, 0.6], dtype=np.float32))
                out += [*(obs[k].tobytes() for k in sorted(obs)), np.float64(reward).tobytes()]
            out.append(env.unwrapped.map.known_cells()[1].tobytes())
        finally:
            env.close()
        return b"".join(out)

    assert fly("rgb_array") == fly(None)


@pytest.mark.parametrize("method", ["raycast", "render"])
def test_no_depth_camera_sees_a_decoration(method):
    """A decoration box in front of the camera returns nothing; a solid box there does."""
    cam = DepthCamera(DepthCameraConfig(width=16, height=12, max_range=10.0))
    pose = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))  # looking along +x
    with SimWorld() as world:
        world.add_decoration("box", (3.0, 0.0, 1.0), (1.0, 0.0, 0.0, 1.0),
                             half_extents=(0.5, 2.0, 2.0))  # fmt: skip
        world.add_decoration("sphere", (2.0, 0.0, 1.0), (1.0, 1.0, 0.0, 1.0), radius=0.4)
        assert world.all_primitives  # decorations do not turn the cast off
        seen = cam.capture(world, *pose, method=method)
        fraction, _ = world.ray_test([[0.0, 0.0, 1.0]], [[6.0, 0.0, 1.0]])
        assert fraction[0] == 1.0  # nor do PyBullet's ray tests meet them
        world.add_box((3.0, 0.0, 1.0), (0.5, 2.0, 2.0))
        solid = cam.capture(world, *pose, method=method)
    assert np.all(seen.points[seen.hit][:, 2] < 0.01)  # only the floor, below the horizon
    assert seen.hit.sum() < solid.hit.sum()
    hits = solid.points[solid.hit & (solid.points[:, 2] > 0.05)]
    assert len(hits) >= seen.hit.size // 2
    np.testing.assert_allclose(hits[:, 0], 2.5, atol=0.02)  # the solid box's face


def test_a_frame_shows_a_decoration_where_the_camera_projects_it():
    cam = Camera(eye=(-6.0, 0.5, 2.0), target=(0.0, 0.0, 1.0), width=80, height=60)
    with SimWorld() as world:
        world.add_decoration("sphere", (0.0, 0.0, 1.0), (1.0, 0.0, 0.0, 1.0), radius=0.3)
        rgb, depth = world.render_image(cam.view_matrix(), cam.projection_matrix(), 80, 60)
    red = (rgb[:, :, 0] > 100) & (rgb[:, :, 1] < 40) & (rgb[:, :, 2] < 40)
    rows, cols = np.nonzero(red)
    (uv,) = cam.project([(0.0, 0.0, 1.0)])
    assert abs(cols.mean() - uv[0]) < 0.5 and abs(rows.mean() - uv[1]) < 0.5
    # Its depth buffer says how far it is: the sphere's near side, 6.0 m - 0.3 m away.
    b = float(depth[round(float(uv[1])), round(float(uv[0]))])
    z = cam.far * cam.near / (cam.far - (cam.far - cam.near) * b)
    assert z == pytest.approx(np.linalg.norm(np.subtract(cam.eye, (0, 0, 1))) - 0.3, abs=0.02)


def test_every_registered_env_is_tested():
    from uav_nav_env.envs.registration import ENVS

    assert sorted(CASE) == sorted(ENVS)


def test_the_view_can_change_between_frames_but_only_to_a_view():
    env = _env("UavRestrictedArea-v1", "top")
    try:
        env.reset(seed=0)
        top = env.render()
        env.unwrapped.render_view = "chase"
        chase = env.render()
        with pytest.raises(
            ValueError,
            match=r"render_view must be one of \['chase', 'overview', 'top'\], got 'side'",
        ):
            env.unwrapped.render_view = "side"
        assert env.unwrapped.render_view == "chase"
    finally:
        env.close()
    assert top.shape == chase.shape and not np.array_equal(top, chase)


def test_camera_and_render_refuse_what_they_cannot_do():
    env = _env("UavRestrictedArea-v1", "top")
    try:
        with pytest.raises(RuntimeError, match=r"call reset\(\) before render\(\)"):
            env.unwrapped.render()
        env.reset(seed=0)
        with pytest.raises(ValueError, match="the 'top' view is a 2-D map, not a camera"):
            env.unwrapped.camera()
        with pytest.raises(ValueError, match=r"view must be one of \['chase', 'overview', 'top'\]"):
            env.unwrapped.camera("side")
        assert env.unwrapped.camera("chase").width == SIZE["top"][0]
    finally:
        env.close()


def test_a_point_behind_the_chase_camera_has_no_pixel():
    env = _env("UavRestrictedArea-v1", "chase")
    try:
        position = _climbed(env, 2)
        cam = env.unwrapped.camera()
        behind = np.asarray(cam.eye) + (np.asarray(cam.eye) - position)
        uv = env.unwrapped.project([behind, position])
    finally:
        env.close()
    assert np.all(np.isnan(uv[0])) and np.all(np.isfinite(uv[1]))


def test_decoration_input_is_checked():
    with SimWorld() as world:
        with pytest.raises(
            ValueError, match=r"kind must be one of \['box', 'sphere', 'cylinder'\]"
        ):
            world.add_decoration("cone", (0, 0, 0), (1, 0, 0, 1))
        with pytest.raises(ValueError, match=r"rgba must be 4 numbers in \[0, 1\]"):
            world.add_decoration("box", (0, 0, 0), (255, 0, 0, 1))
        with pytest.raises(ValueError, match="no decoration with id 0"):
            world.move_decoration(0, (1, 2, 3))
        body = world.add_decoration("sphere", (0, 0, 0), (1, 0, 0, 1), radius=0.2)
        world.move_decoration(body, (1.0, 2.0, 3.0))
        assert world.decorations == (body,) and body not in world.bodies


def test_the_top_view_shows_the_maps_occupied_cells_near_the_uavs_height():
    """Flying at the wall, the cells the map holds occupied there are dots on the top view."""
    env = gym.make("UavStaticObstacles-v1", case="wall", render_mode="rgb_array",
                   render_view="top", render_size=(120, 90))  # fmt: skip
    try:
        env.reset(seed=0)
        for _ in range(12):  # up above 1 m, where the floor's cells are out of the slice
            env.step(np.array([1.0, 0.0, 1.0], dtype=np.float32))
        u = env.unwrapped
        frame = env.render()
        z = float(u.world.pose(u.uav.body)[0][2])
        idx, values = u.map.known_cells()
        cells = u.map.cell_centers(idx[values >= u.map.model.log_occupancy])
        near = cells[np.abs(cells[:, 2] - z) < 0.5]
        uv = np.round(u.project(near)).astype(int)
        wall = u.project([[5.8, 0.0, 0.0], [6.2, 0.0, 0.0]])[:, 0]
    finally:
        env.close()
    assert z > 1.0 and len(near) >= 10 and np.all(np.abs(near[:, 0] - 6.0) < 0.3)  # the wall's
    dots = np.all(frame == np.array([30, 30, 30], dtype=np.uint8), axis=-1)  # draw_map_slice's
    drawn = {(int(r), int(c)) for r, c in np.argwhere(dots)}
    assert drawn == {(int(r), int(c)) for c, r in uv.tolist()}
    assert len(drawn) >= 5
    assert all(wall[0] - 1 <= c <= wall[1] + 1 for _, c in drawn)


def _noisy_flight(capture_every: int, rng: np.random.Generator | None = None) -> tuple:
    env = gym.make("UavRestrictedArea-v1", randomize={"depth_noise": (0.01, 0.02)})
    out, clouds = [], []
    try:
        obs, _ = env.reset(seed=0)
        for n in range(4):
            if capture_every and n % capture_every == 0:
                clouds.append(env.unwrapped.capture(rng))
            obs, reward, *_ = env.step(np.array([0.8, 0.3, 0.6], dtype=np.float32))
            out += [*(obs[k].tobytes() for k in sorted(obs)), np.float64(reward).tobytes()]
        out.append(env.unwrapped.map.known_cells()[1].tobytes())
    finally:
        env.close()
    return b"".join(out), clouds


def test_capture_with_depth_noise_works_and_leaves_the_episode_as_it_was():
    plain, _ = _noisy_flight(0)
    captured, clouds = _noisy_flight(1)
    assert captured == plain  # the episode's own noise stream is untouched
    assert len(clouds) == 4 and all(c[0].hit.sum() > 100 for c in clouds)
    # The same flight captures the same noise; a given rng draws other noise.
    again, clouds_again = _noisy_flight(1)
    assert again == plain
    for a, b in zip(clouds, clouds_again, strict=True):
        np.testing.assert_array_equal(a[0].points, b[0].points)
    given, clouds_given = _noisy_flight(2, np.random.default_rng(7))
    assert given == plain and len(clouds_given) == 2
    assert not np.array_equal(clouds_given[0][0].points, clouds[0][0].points)


def test_capture_refuses_a_bad_rng_and_needs_a_reset():
    env = gym.make("UavRestrictedArea-v1")
    try:
        with pytest.raises(RuntimeError, match=r"call reset\(\) before capture\(\)"):
            env.unwrapped.capture()
        env.reset(seed=0)
        bad_rng = r"rng must be None or a numpy.random.Generator, got 3"
        with pytest.raises(ValueError, match=bad_rng):
            env.unwrapped.capture(3)
        assert env.unwrapped.capture()[0].hit.sum() > 0  # ideal rig: no rng needed
    finally:
        env.close()


def test_project_takes_only_n_by_3_finite_points_after_a_reset():
    env = _env("UavRestrictedArea-v1", "top")
    try:
        with pytest.raises(RuntimeError, match=r"call reset\(\) before project\(\)"):
            env.unwrapped.project([[0.0, 0.0, 0.0]], view="top")
        with pytest.raises(RuntimeError, match=r"call reset\(\) before project\(\)"):
            env.unwrapped.project([[0.0, 0.0, 0.0]], view="chase")
        env.reset(seed=0)
        u = env.unwrapped
        for view in ("top", "chase"):
            with pytest.raises(ValueError, match=r"\(N, 3\) array .* got shape \(3, 2\)"):
                u.project([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], view=view)
            with pytest.raises(ValueError, match=r"got shape \(3,\)"):
                u.project([0.0, 0.0, 0.0], view=view)
            with pytest.raises(ValueError, match="points must be finite"):
                u.project([[0.0, 0.0, np.nan]], view=view)
            assert u.project(np.zeros((0, 3)), view=view).shape == (0, 2)
        assert u.project([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]], view="top").shape == (2, 2)
    finally:
        env.close()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"target": (0.0, -10.0, 0.0)}, r"target must differ from eye, got both \(0\.0, -10"),
        ({"eye": (0.0, np.nan, 0.0)}, "eye must be finite"),
        ({"target": (0.0, 0.0)}, r"target must be 3 numbers \(x, y, z\)"),
        ({"fov_deg": 0.0}, r"fov_deg must be in \(0, 180\) degrees, got 0.0"),
        ({"fov_deg": 180.0}, r"fov_deg must be in \(0, 180\) degrees, got 180.0"),
        ({"fov_deg": np.inf}, "fov_deg must be finite"),
        ({"width": 0}, "width must be a positive int, got 0"),
        ({"height": 2.5}, "height must be a positive int, got 2.5"),
        ({"near": 0.0}, "near must be a positive number, got 0.0"),
        ({"near": 5.0, "far": 1.0}, "far must be > near, got near=5.0 and far=1.0"),
        ({"far": np.inf}, "far must be a positive number, got inf"),
    ],
)
def test_a_camera_refuses_what_no_pinhole_is(change, message):
    args = {"eye": (0.0, -10.0, 0.0), "target": (0.0, 0.0, 0.0), "width": 8, "height": 8}
    with pytest.raises(ValueError, match=message):
        Camera(**{**args, **change})


def test_every_camera_of_the_views_is_a_valid_one():
    """Straight down is allowed (+y up the picture), and the envs' cameras all construct."""
    down = Camera(eye=(0.0, 0.0, 10.0), target=(0.0, 0.0, 0.0), width=16, height=16)
    np.testing.assert_allclose(down.axes()[:, 1], [0.0, 1.0, 0.0], atol=1e-12)
    env = _env("UavNavigation-v1", "chase")
    try:
        env.reset(seed=0)
        for view in ("chase", "overview"):
            assert isinstance(env.unwrapped.camera(view), Camera)
    finally:
        env.close()


def _corners(region: AABB) -> np.ndarray:
    lo, hi = region.lo, region.hi
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                     for z in (lo[2], hi[2])])  # fmt: skip


@pytest.mark.parametrize("size", [(16, 4096), (16, 333), (24, 1000), (4096, 16), (333, 4096)])
def test_the_overview_frames_the_layout_in_a_narrow_frame(size):
    env = gym.make("UavNavigation-v1", case=CASE["UavNavigation-v1"], render_mode="rgb_array",
                   render_view="overview", render_size=size)  # fmt: skip
    try:
        env.reset(seed=0)
        region = env.unwrapped._view_region()
        uv = env.unwrapped.project(_corners(region))
    finally:
        env.close()
    w, h = size
    assert np.all(np.isfinite(uv))
    assert np.all((uv[:, 0] > 0.03 * w) & (uv[:, 0] < 0.97 * w))
    assert np.all((uv[:, 1] > 0.03 * h) & (uv[:, 1] < 0.97 * h))


@pytest.mark.parametrize(
    ("size", "eye", "far"),
    [
        ((480, 480), (-3.1236672013792557, -51.78190628965502, 45.814620346206766),
         260.2109554884651),
        ((480, 360), (0.7996325153531707, -40.572478527562374, 36.286606748428014),
         214.53339698471967),
    ],
)  # fmt: skip
def test_the_overview_camera_of_a_usual_frame_is_as_before(size, eye, far):
    """``overview_camera`` of a fixed region: the same camera as before, bit for bit."""
    region = AABB((-3.0, -16.5, 0.0), (33.0, 16.5, 6.0))  # UavNavigation-v1's old zone-wall
    cam = overview_camera(region, *size)
    assert tuple(float(v) for v in cam.eye) == eye
    assert tuple(float(v) for v in cam.target) == (15.0, 0.0, 1.7999999999999998)
    assert (cam.width, cam.height, cam.fov_deg, cam.near, cam.far) == (*size, 45.0, 0.1, far)


def test_the_overview_camera_needs_a_frame_size():
    region = AABB((-3.0, -16.5, 0.0), (33.0, 16.5, 6.0))
    with pytest.raises(ValueError, match=r"height must be an int in \[16, 4096\], got 2"):
        overview_camera(region, 480, 2)
