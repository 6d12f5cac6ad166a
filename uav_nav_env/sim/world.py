"""The PyBullet world: one client per instance, and the only module that calls PyBullet.

A world is headless (a ``DIRECT`` client) unless it is made with ``gui=True``, which opens
PyBullet's window on the display (``render_mode="human"``).

It holds a ground plane, multirotor bodies built from ``VehicleParams`` (the UAV and the moving
obstacles, each flown by its own controller), and static boxes, cylinders and spheres. It knows
nothing about control or tasks: callers apply body-frame wrenches and step it.

Every body it builds is a primitive solid, and it keeps their shapes: ``primitives()`` gives
the scene at the bodies' current poses to an exact ray caster (``uav_nav_env.sensors.raycast``),
the fast alternative to rendering depth images.

A step's cost does not grow with the static world. Static solids are rigid bodies in maximal
coordinates put to sleep: Bullet neither steps them nor updates their bounding boxes, and its
broadphase keeps them in its tree of fixed objects, while every contact with a moving body is
found as before (the same points at the same step: measured, 1600 pillars cost a physics step
about 30 us against 275 us awake and 820 us as multibodies). The ground sleeps too: awake, its
endless bounding box meets every solid's in the broadphase on every step (another 10 us).
The solids' bounding boxes sit on a uniform grid (``STATIC_CELL``), so ``clearance`` asks
Bullet only about the bodies near the queried one, nearest first.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, NoReturn

import numpy as np
import pybullet as pb

from uav_nav_env._validate import boolean, integer, is_real, is_sequence, number_in, scalar
from uav_nav_env.geometry.primitives import BOX, CYLINDER, SPHERE, Primitives
from uav_nav_env.geometry.rotations import quat_to_rotation_matrix
from uav_nav_env.vehicle.params import GRAVITY, VehicleParams

__all__ = [
    "DECORATION_KINDS", "BodyKinematics", "Contact", "SimConfig", "SimWorld", "display_problem",
]  # fmt: skip

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

PHYSICS_HZ = (10.0, 10000.0)
"""Allowed physics rates, Hz: slower is unstable for a multirotor, faster only costs time."""
MAX_GRAVITY = 1000.0
"""Largest gravitational acceleration accepted, m/s^2 (100 g)."""
MAX_SOLVER_ITERATIONS = 10000
"""Most Bullet solver iterations per step accepted."""
STATIC_CELL = 4.0
"""Edge of the cells of the static solids' grid over x and y, m (see ``_StaticGrid``)."""
NEAR_REACH = 2.0
"""``clearance`` first looks this far around the body, m, and farther only if nothing is nearer."""
DECORATION_KINDS = ("box", "sphere", "cylinder")
"""Shapes of the visual-only bodies ``add_decoration`` makes."""
_GAP_SLACK = 0.05
"""Allowance under a bounding-box gap, m: ``clearance`` asks Bullet about every body whose box
lies within ``max_distance`` plus this, far more than the error of Bullet's closest points."""


@dataclass(frozen=True)
class SimConfig:
    """Settings of the physics world.

    Attributes:
        physics_hz: Physics steps per simulated second, Hz, in [10, 10000].
        gravity: Gravitational acceleration (acting along -z), m/s^2, in [0, 1000].
        ground: Whether a ground plane at z = 0 exists (``True`` or ``False``).
        solver_iterations: Bullet constraint solver iterations per step, an int in
            [1, 10000].

    Raises:
        ValueError: A value of the wrong kind (a string, ``None``, a ``bool`` for a number)
            or outside its range, naming it and what is allowed.
    """

    physics_hz: float = 240.0
    gravity: float = GRAVITY
    ground: bool = True
    solver_iterations: int = 50

    def __post_init__(self) -> None:
        checked = {
            "physics_hz": number_in("physics_hz", self.physics_hz, *PHYSICS_HZ, "Hz"),
            "gravity": number_in("gravity", self.gravity, 0.0, MAX_GRAVITY, "m/s^2"),
            "ground": boolean("ground", self.ground),
            "solver_iterations": integer(
                "solver_iterations", self.solver_iterations, 1, MAX_SOLVER_ITERATIONS
            ),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @property
    def dt(self) -> float:
        """Physics step, s."""
        return 1.0 / self.physics_hz


@dataclass(frozen=True)
class BodyKinematics:
    """Ground-truth kinematics of a body, as PyBullet reports them (all in the world frame).

    Attributes:
        position: Centre of mass, m.
        orientation: Quaternion (x, y, z, w).
        velocity: Linear velocity, m/s.
        angular_velocity: Angular velocity in the world frame, rad/s.
    """

    position: Vec3
    orientation: Quat
    velocity: Vec3
    angular_velocity: Vec3


@dataclass(frozen=True)
class Contact:
    """One contact point between a body and another.

    Attributes:
        other: Id of the other body (``SimWorld.ground_id`` for the ground).
        position: Contact point on the queried body, world frame, m.
        distance: Signed separation (negative is penetration), m.
        normal_force: Normal force at the point, N.
    """

    other: int
    position: Vec3
    distance: float
    normal_force: float


def _vec(name: str, value: Sequence[float], size: int = 3) -> tuple[float, ...]:
    # A string or bools would convert (float("1"), True == 1); they are not numbers.
    if (
        isinstance(value, str | bytes)
        or (isinstance(value, np.ndarray) and value.dtype.kind not in "fiu")
        or (
            isinstance(value, list | tuple)
            and any(isinstance(v, str | bytes | bool | np.bool_) for v in value)
        )
    ):
        raise ValueError(f"{name} must be {size} numbers, got {value!r}")
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {size} numbers, got {value!r}") from None
    except OverflowError:
        raise ValueError(
            f"{name} must be {size} finite numbers, got an integer beyond a float's range"
        ) from None
    if len(out) != size or not all(math.isfinite(v) for v in out):
        raise ValueError(f"{name} must be {size} finite numbers, got {value!r}")
    return out


def _quat(name: str, value: Sequence[float]) -> tuple[float, ...]:
    """A quaternion (x, y, z, w): 4 finite numbers, its norm not (nearly) zero."""
    q = _vec(name, value, 4)
    if math.sqrt(sum(v * v for v in q)) < 1e-9:
        raise ValueError(
            f"{name} must be a non-zero quaternion (x, y, z, w; norm at least 1e-9), got {value!r}"
        )
    return q


def _half_extents(value: Sequence[float]) -> tuple[float, ...]:
    """A box's half extents: three finite numbers, each positive (m)."""
    half = _vec("half_extents", value)
    if min(half) <= 0:
        raise ValueError(f"half_extents must be positive, got {half}")
    return half


def _positive(name: str, value: float) -> float:
    # A string or a bool would convert (float("0.5"), True == 1); they are not numbers.
    number = scalar(value)
    v = math.nan
    if is_real(number):
        try:
            v = float(number)
        except OverflowError:  # an int beyond a float's range
            v = math.inf
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return v


def _rays(name: str, value: object) -> np.ndarray:
    """Ray end points as an (N, 3) float array: N rows of 3 finite numbers (one row: (3,))."""
    try:
        array = np.asarray(value)
    except ValueError:  # rows of different lengths
        array = np.empty(0, dtype=object)
    if array.dtype.kind not in "fiu" or not (
        (array.ndim == 2 and array.shape[1] == 3) or array.shape == (3,)
    ):
        shape = f"a {array.shape} array of {array.dtype}"
        raise ValueError(f"{name} must be an (N, 3) array of ray points, m, got {shape}")
    array = array.astype(np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return array


def _matrix(name: str, value: object) -> tuple[float, ...]:
    """An OpenGL 4 x 4 matrix as 16 finite numbers (column-major)."""
    if isinstance(value, np.ndarray) and value.shape == (4, 4):
        raise ValueError(f"{name} must be 16 numbers (column-major), not a 4 x 4 array")
    return _vec(name, value, 16)  # type: ignore[arg-type]  # _vec checks what it is


def _camera(
    width: object, height: object, view: object, projection: object
) -> tuple[int, int, tuple[float, ...], tuple[float, ...]]:
    """A render's image size (positive ints) and its view and projection matrices, checked."""
    if not (
        isinstance(width, int | np.integer)
        and isinstance(height, int | np.integer)
        and not isinstance(width, bool | np.bool_)
        and not isinstance(height, bool | np.bool_)
        and width > 0
        and height > 0
    ):
        raise ValueError(f"image size must be positive ints, got {width!r} x {height!r}")
    return (
        int(width),
        int(height),
        _matrix("view_matrix", view),
        _matrix("projection_matrix", projection),
    )


def _ids(ids: Iterable[int]) -> str:
    """Body ids for an error message: all of a few, the count and the range of many."""
    listed = sorted(ids)
    if len(listed) <= 12:
        return str(listed)
    return f"[{listed[0]}, ..., {listed[-1]}] ({len(listed)} of them)"


def display_problem() -> str | None:
    """Why PyBullet's window cannot open here, or ``None`` where a display seems reachable.

    PyBullet exits the whole process when it cannot reach an X server, so ``SimWorld(gui=True)``
    asks this first. On Linux it needs ``DISPLAY``, and for a local display (``:N``) its
    socket ``/tmp/.X11-unix/XN``; macOS and Windows always have a display.
    """
    if not sys.platform.startswith("linux"):
        return None
    display = os.environ.get("DISPLAY", "")
    if not display:
        return (
            "no display: DISPLAY is not set. Run under a desktop session or a virtual display "
            "(xvfb-run -a python ...), or use render_mode='rgb_array', which needs none"
        )
    host, _, rest = display.partition(":")
    number = rest.partition(".")[0]
    if host in ("", "unix") and number.isdigit():
        socket = f"/tmp/.X11-unix/X{number}"
        if not os.path.exists(socket):
            return (
                f"no X server on DISPLAY={display!r} (no socket {socket}). Start one (Xvfb "
                f"{display} &) or run under xvfb-run -a, or use render_mode='rgb_array'"
            )
    return None


def _colour(value: Sequence[float]) -> tuple[float, float, float, float]:
    """A colour as 4 numbers in [0, 1] (red, green, blue, opacity); no strings, no bools."""
    out: tuple[float, ...] = ()
    if is_sequence(value) and len(value) == 4 and all(is_real(v) for v in value):
        out = tuple(float(v) for v in value)
    if len(out) != 4 or not all(0.0 <= v <= 1.0 for v in out):
        raise ValueError(
            f"rgba must be 4 numbers in [0, 1] (red, green, blue, opacity), got {value!r}"
        )
    return (out[0], out[1], out[2], out[3])


class _StaticGrid:
    """The static solids' bounding boxes, filed on a uniform grid over x and y.

    A box goes into every cell its footprint covers; a box covering more than
    ``_StaticGrid.MAX_CELLS`` cells (a floor, a long wall) is checked by every query instead.
    """

    MAX_CELLS = 64
    """Most cells one box is filed under."""

    def __init__(self, boxes: dict[int, tuple[Vec3, Vec3]], cell: float = STATIC_CELL) -> None:
        self.ids = np.fromiter(boxes, dtype=np.int64, count=len(boxes))
        self.lo = np.array([b[0] for b in boxes.values()], dtype=np.float64).reshape(-1, 3)
        self.hi = np.array([b[1] for b in boxes.values()], dtype=np.float64).reshape(-1, 3)
        self.cell = cell
        lo_cell = np.floor(self.lo[:, :2] / cell).astype(np.int64)
        hi_cell = np.floor(self.hi[:, :2] / cell).astype(np.int64)
        cells: dict[tuple[int, int], list[int]] = {}
        always = []
        for row, ((x0, y0), (x1, y1)) in enumerate(
            zip(lo_cell.tolist(), hi_cell.tolist(), strict=True)
        ):
            if (x1 - x0 + 1) * (y1 - y0 + 1) > self.MAX_CELLS:
                always.append(row)
                continue
            for x in range(x0, x1 + 1):
                for y in range(y0, y1 + 1):
                    cells.setdefault((x, y), []).append(row)
        self.cells = cells
        self.always = always

    def __len__(self) -> int:
        return int(self.ids.shape[0])

    def gaps(
        self, lo: Sequence[float], hi: Sequence[float], reach: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rows of the boxes within ``reach`` of the box ``lo``-``hi``, and their gaps to it.

        The gap is the distance between the two boxes (0 where they overlap), a lower bound of
        the distance between any solids inside them.
        """
        qlo = np.asarray(lo, dtype=np.float64)
        qhi = np.asarray(hi, dtype=np.float64)
        first = np.floor((qlo[:2] - reach) / self.cell)
        last = np.floor((qhi[:2] + reach) / self.cell)
        span = last - first + 1
        if not np.all(np.isfinite(span)) or float(span[0] * span[1]) > len(self.cells):
            rows = np.arange(len(self))  # a query wider than the grid: every box
        else:
            found: list[int] = []
            cells = self.cells
            for x in range(int(first[0]), int(last[0]) + 1):
                for y in range(int(first[1]), int(last[1]) + 1):
                    found += cells.get((x, y), ())
            rows = np.unique(np.array(found + self.always, dtype=np.int64))
        sep = np.maximum(np.maximum(self.lo[rows] - qhi, qlo - self.hi[rows]), 0.0)
        gap = np.sqrt(np.einsum("ij,ij->i", sep, sep))
        near = gap <= reach
        return rows[near], gap[near]


class SimWorld:
    """A headless PyBullet world.

    A world owns its PyBullet client: it disconnects it in ``close()`` (or when it is garbage
    collected), and only in the process that connected it, so a forked child that closes an
    inherited world leaves the parent's client alone. A world cannot be copied or pickled (a
    copy would hold the same client id, and closing either would disconnect both): make a new
    ``SimWorld`` with the same config and rebuild its scene instead.

    Decorations (``add_decoration``) are visual-only bodies for views of the world: a target
    marker, a zone's volume. They have no collision shape and no mass, so physics, contacts,
    ray tests and ``clearance`` never meet them, and every depth capture leaves them out
    (``render_depth`` hides them; ``primitives`` never lists them).

    Args:
        config: Physics settings.
        gui: Open PyBullet's GUI window for this world (one per process, PyBullet's limit)
            instead of a headless client. Needs a display: see ``display_problem``.
        window_size: The GUI window's (width, height), pixels.

    Raises:
        RuntimeError: ``gui=True`` without a reachable display, or with another GUI world
            open in this process.

    >>> from uav_nav_env.vehicle import FIREFLY
    >>> with SimWorld() as world:
    ...     uav = world.add_multirotor(FIREFLY, (0.0, 0.0, 1.0))
    ...     world.step()
    ...     round(world.kinematics(uav).velocity[2], 4)  # falls freely
    -0.0409
    """

    def __init__(
        self,
        config: SimConfig | None = None,
        *,
        gui: bool = False,
        window_size: tuple[int, int] = (640, 480),
    ) -> None:
        self.config = config if config is not None else SimConfig()
        self.gui = boolean("gui", gui)
        self._client: int | None = None
        # The GUI camera last asked for (distance, yaw, pitch, target): the window takes it
        # in its own thread, some tens of milliseconds later.
        self._gui_camera: tuple[float, float, float, tuple[float, ...]] | None = None
        if self.gui:
            problem = display_problem()
            if problem is not None:
                raise RuntimeError(f"cannot open PyBullet's window: {problem}")
            w, h = (integer(f"window_size {n}", v, 16, 8192)
                    for n, v in zip(("width", "height"), window_size, strict=True))  # fmt: skip
            try:
                client = pb.connect(pb.GUI, options=f"--width={w} --height={h}")
            except pb.error:  # another GUI connection is open in this process
                client = -1
            if client < 0:
                raise RuntimeError(
                    "cannot open PyBullet's window: PyBullet allows one GUI connection per "
                    "process, and one is open (close the other render_mode='human' env first)"
                )
            for flag in (pb.COV_ENABLE_GUI, pb.COV_ENABLE_SHADOWS):
                pb.configureDebugVisualizer(flag, 0, physicsClientId=client)
            self._client = client
        else:
            self._client = pb.connect(pb.DIRECT)
        # Who may disconnect the client: this object, in this process (see ``close``).
        self._owner = (os.getpid(), id(self))
        # How static solids are built: asleep in maximal coordinates (see the module
        # docstring), or as before, each a fixed-base multibody beside an awake ground (kept
        # for comparison: set it to False, then ``reset()``).
        self._maximal_static = True
        self._bodies: set[int] = set()
        self._rgba: dict[int, tuple[float, ...]] = {}
        self._hidden: set[int] = set()
        # The poses read since the last physics step or teleport (``pose``): they cannot have
        # changed, and a step reads some several times (a vehicle's controller, then its
        # collision check; a moving obstacle's, then the tracker).
        self._poses: dict[int, tuple[Vec3, Quat]] = {}
        self._transparent: set[int] = set()  # bodies PyBullet draws transparent (see hidden)
        # Primitive shape of every body but the ground: (kind, dims), see ``primitives``.
        self._shapes: dict[int, tuple[int, tuple[float, float, float]]] = {}
        self._moving: set[int] = set()  # bodies with mass: their poses are read per query
        self._static_scene: Primitives | None = None  # the massless bodies, cached
        self._boxes: dict[int, tuple[Vec3, Vec3]] = {}  # massless bodies' bounding boxes
        self._grid: _StaticGrid | None = None  # the boxes on a grid, built on first use
        self._all_primitives: bool | None = None  # cached ``all_primitives``
        self._decorations: set[int] = set()  # visual-only bodies, never sensed
        self.ground_id = -1
        self._time = 0.0
        self._steps = 0
        self._configure()

    # -- lifecycle ---------------------------------------------------------------------------

    def _configure(self) -> None:
        c = self._cid
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0.0, 0.0, -self.config.gravity, physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=self.config.dt,
            numSubSteps=0,
            numSolverIterations=self.config.solver_iterations,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )
        self._bodies.clear()
        self._poses.clear()
        self._rgba.clear()
        self._hidden.clear()
        self._transparent.clear()
        self._shapes.clear()
        self._moving.clear()
        self._static_scene = None
        self._boxes.clear()
        self._grid = None
        self._all_primitives = None
        self._decorations.clear()
        if self.gui:
            pb.removeAllUserDebugItems(physicsClientId=c)  # the last episode's lines
        self.ground_id = -1
        if self.config.ground:
            plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
            self.ground_id = pb.createMultiBody(0.0, plane, physicsClientId=c)
            self._bodies.add(self.ground_id)
            if self._maximal_static:  # asleep too, or Bullet pairs it with every solid
                pb.changeDynamics(
                    self.ground_id, -1, activationState=pb.ACTIVATION_STATE_SLEEP,
                    physicsClientId=c,
                )  # fmt: skip
        self._time = 0.0
        self._steps = 0

    def _check_open(self) -> None:
        if self._client is None:
            raise RuntimeError("this SimWorld is closed")

    @property
    def _cid(self) -> int:
        if self._client is None:
            raise RuntimeError("this SimWorld is closed")
        return self._client

    @property
    def closed(self) -> bool:
        """Whether ``close()`` has been called."""
        return self._client is None

    def reset(self) -> None:
        """Remove every body and shape, rebuild the ground and restart the clock.

        This resets the whole PyBullet simulation: unlike removing bodies one by one, it also
        frees their shapes, so memory stays flat over any number of resets. Body ids restart.
        """
        self._configure()

    def close(self) -> None:
        """Disconnect from PyBullet; calling it again does nothing, and it never raises.

        Only the world that connected the client, in the process that connected it,
        disconnects it; anywhere else (a forked child, an object that got this one's state
        behind the copy guard) the client is only forgotten.
        """
        client, self._client = self._client, None
        # New containers rather than cleared ones: a clone must not empty the original's.
        self._bodies, self._rgba, self._hidden, self._transparent = set(), {}, set(), set()
        self._poses = {}
        self._shapes, self._moving, self._static_scene = {}, set(), None
        self._boxes, self._grid, self._all_primitives = {}, None, None
        self._decorations = set()
        if client is not None and self._owner == (os.getpid(), id(self)):
            # Already gone (PyBullet torn down, or disconnected elsewhere): nothing to release.
            with contextlib.suppress(Exception):
                pb.disconnect(physicsClientId=client)

    def __reduce_ex__(self, protocol: object) -> NoReturn:
        # Covers pickle, copy.copy and copy.deepcopy alike.
        raise TypeError(
            "a SimWorld owns a live PyBullet client and cannot be copied or pickled (a copy "
            "would share the client, and closing either would disconnect both); make a new "
            "SimWorld(config) and rebuild the scene instead"
        )

    def __enter__(self) -> SimWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        # At interpreter shutdown pybullet (or this object's own state) may be half torn down.
        with contextlib.suppress(Exception):
            self.close()

    # -- time --------------------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Simulated time since the last reset, s."""
        return self._time

    @property
    def dt(self) -> float:
        """Physics step, s."""
        return self.config.dt

    def step(self) -> None:
        """Advance the physics by one step; applied wrenches are cleared afterwards."""
        pb.stepSimulation(physicsClientId=self._cid)
        self._poses.clear()
        self._steps += 1
        self._time = self._steps * self.config.dt

    # -- bodies ------------------------------------------------------------------------------

    def add_multirotor(
        self,
        vehicle: VehicleParams,
        position: Sequence[float],
        orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
        rgba: Sequence[float] = (0.2, 0.3, 0.9, 1.0),
    ) -> int:
        """Add a free multirotor body with the vehicle's mass and inertia.

        Its collision shape is a flat cylinder of the frame's size (arm plus propeller radius,
        airframe height) centred on the centre of gravity. Bullet's default damping is turned
        off: all aerodynamic effects come from the rotor model. ``rgba`` is its colour in
        views (4 numbers in [0, 1]); it changes nothing else.
        """
        c = self._cid
        pos = _vec("position", position)
        orn = _quat("orientation", orientation)
        color = _colour(rgba)
        shape = pb.createCollisionShape(
            pb.GEOM_CYLINDER, radius=vehicle.radius, height=vehicle.body_height, physicsClientId=c
        )
        visual = pb.createVisualShape(
            pb.GEOM_CYLINDER,
            radius=vehicle.radius,
            length=vehicle.body_height,
            rgbaColor=color,
            physicsClientId=c,
        )
        body = pb.createMultiBody(
            vehicle.mass, shape, visual, basePosition=pos, baseOrientation=orn, physicsClientId=c
        )
        pb.changeDynamics(
            body,
            -1,
            linearDamping=0.0,
            angularDamping=0.0,
            localInertiaDiagonal=vehicle.inertia,
            lateralFriction=0.8,
            restitution=0.0,
            physicsClientId=c,
        )
        self._bodies.add(body)
        self._rgba[body] = color
        self._shapes[body] = (CYLINDER, (vehicle.radius, vehicle.body_height / 2.0, 0.0))
        self._moving.add(body)
        self._all_primitives = None
        return body

    def add_box(
        self,
        center: Sequence[float],
        half_extents: Sequence[float],
        rgba: Sequence[float] = (0.6, 0.6, 0.6, 1.0),
    ) -> int:
        """Add a static axis-aligned box by centre and half extents (m)."""
        half = _half_extents(half_extents)
        body = self._add_fixed(center, rgba, pb.GEOM_BOX, {"halfExtents": half}, {})
        self._shapes[body] = (BOX, half)  # type: ignore[assignment]  # three floats
        return body

    def add_cylinder(
        self,
        center: Sequence[float],
        radius: float,
        height: float,
        rgba: Sequence[float] = (0.6, 0.6, 0.6, 1.0),
    ) -> int:
        """Add a static upright cylinder by centre, radius and height (m)."""
        r, h = _positive("radius", radius), _positive("height", height)
        # PyBullet names the cylinder's height "height" for collision and "length" for visuals.
        body = self._add_fixed(
            center, rgba, pb.GEOM_CYLINDER, {"radius": r}, {"height": h}, {"length": h}
        )
        self._shapes[body] = (CYLINDER, (r, h / 2.0, 0.0))
        return body

    def add_sphere(
        self,
        center: Sequence[float],
        radius: float,
        rgba: Sequence[float] = (0.6, 0.6, 0.6, 1.0),
    ) -> int:
        """Add a static sphere by centre and radius (m)."""
        r = _positive("radius", radius)
        body = self._add_fixed(center, rgba, pb.GEOM_SPHERE, {"radius": r}, {})
        self._shapes[body] = (SPHERE, (r, 0.0, 0.0))
        return body

    def _add_fixed(
        self,
        center: Sequence[float],
        rgba: Sequence[float],
        geom: int,
        dims: dict[str, object],
        collision_only: dict[str, object],
        visual_only: dict[str, object] | None = None,
    ) -> int:
        """A massless (static or kinematic) body with one collision shape and its visual twin.

        It is a rigid body in maximal coordinates, asleep: see the module docstring.
        """
        c = self._cid
        ctr = _vec("center", center)
        color = _colour(rgba)
        shape = pb.createCollisionShape(geom, **dims, **collision_only, physicsClientId=c)
        visual = pb.createVisualShape(
            geom, **dims, **(visual_only or {}), rgbaColor=color, physicsClientId=c
        )
        maximal = self._maximal_static
        body = pb.createMultiBody(
            0.0, shape, visual, basePosition=ctr, useMaximalCoordinates=maximal,
            physicsClientId=c,
        )  # fmt: skip
        if maximal:
            pb.changeDynamics(
                body, -1, activationState=pb.ACTIVATION_STATE_SLEEP, physicsClientId=c
            )
        self._bodies.add(body)
        self._rgba[body] = color
        self._boxes[body] = pb.getAABB(body, physicsClientId=c)
        self._grid = None
        self._static_scene = None
        self._all_primitives = None
        return body

    @property
    def bodies(self) -> tuple[int, ...]:
        """Ids of every body in the world, the ground included (decorations are not bodies)."""
        return tuple(sorted(self._bodies))

    # -- decorations -------------------------------------------------------------------------

    def add_decoration(
        self,
        kind: str,
        center: Sequence[float],
        rgba: Sequence[float],
        *,
        half_extents: Sequence[float] = (0.5, 0.5, 0.5),
        radius: float = 0.5,
        length: float = 1.0,
    ) -> int:
        """Add a visual-only body for views: no collision shape, no mass, never sensed.

        Args:
            kind: One of ``DECORATION_KINDS``: ``"box"`` (``half_extents``), ``"sphere"``
                (``radius``) or ``"cylinder"`` (upright, ``radius`` and ``length``), m.
            center: Its centre, m.
            rgba: Its colour, 4 numbers in [0, 1]; an opacity below 1 is see-through in the
                GUI window (the tiny renderer draws every surface opaque).
            half_extents: A box's half extents, m.
            radius: A sphere's or cylinder's radius, m.
            length: A cylinder's height, m.

        Returns:
            Its id, for ``move_decoration`` and for leaving it out of a render.
        """
        c = self._cid
        if kind not in DECORATION_KINDS:
            raise ValueError(f"kind must be one of {list(DECORATION_KINDS)}, got {kind!r}")
        ctr = _vec("center", center)
        color = _colour(rgba)
        if kind == "box":
            dims: dict[str, object] = {"halfExtents": _half_extents(half_extents)}
        elif kind == "sphere":
            dims = {"radius": _positive("radius", radius)}
        else:
            dims = {"radius": _positive("radius", radius), "length": _positive("length", length)}
        geom = {"box": pb.GEOM_BOX, "sphere": pb.GEOM_SPHERE, "cylinder": pb.GEOM_CYLINDER}[kind]
        visual = pb.createVisualShape(geom, **dims, rgbaColor=color, physicsClientId=c)
        body = pb.createMultiBody(
            0.0, -1, visual, basePosition=ctr, physicsClientId=c
        )  # no collision shape: physics and rays never meet it
        self._decorations.add(body)
        self._rgba[body] = color
        return body

    @property
    def decorations(self) -> tuple[int, ...]:
        """Ids of the decorations (``add_decoration``)."""
        return tuple(sorted(self._decorations))

    def move_decoration(
        self,
        body: int,
        position: Sequence[float],
        orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    ) -> None:
        """Put a decoration at ``position`` (m) and ``orientation`` (x, y, z, w)."""
        if body not in self._decorations:
            raise ValueError(f"no decoration with id {body!r} in this world")
        self._poses.pop(body, None)
        pb.resetBasePositionAndOrientation(
            body, _vec("position", position), _quat("orientation", orientation),
            physicsClientId=self._cid,
        )  # fmt: skip

    def _check_body(self, body: int) -> None:
        if body not in self._bodies:
            raise ValueError(
                f"no body with id {body!r} in this world; it has bodies {_ids(self._bodies)}"
            )

    # -- state -------------------------------------------------------------------------------

    def pose(self, body: int) -> tuple[Vec3, Quat]:
        """Position (m) and orientation (x, y, z, w) of a body's centre of mass.

        Read from PyBullet once per physics step (or teleport) and body: the world's own
        ``step``, ``set_pose``, ``move_decoration`` and ``reset`` are what move bodies (a pose
        changed through the client id directly, past them, is read after the next step).
        """
        pose = self._poses.get(body)
        if pose is None:
            # The per-physics-step path: an unknown body (or a closed world, whose client is
            # None) is PyBullet's error, turned into ours at no cost on the normal path.
            try:
                pose = pb.getBasePositionAndOrientation(body, physicsClientId=self._client)
            except (pb.error, TypeError):
                self._no_such_body(body)
            self._poses[body] = pose
        return pose

    def velocity(self, body: int) -> tuple[Vec3, Vec3]:
        """Linear (m/s) and angular (rad/s) velocity of a body, both in the world frame."""
        try:
            return pb.getBaseVelocity(body, physicsClientId=self._client)  # as in ``pose``
        except (pb.error, TypeError):
            self._no_such_body(body)

    def _no_such_body(self, body: object) -> NoReturn:
        self._check_open()  # a closed world says so first
        decorations = ""
        if self._decorations:
            decorations = f" and decorations {_ids(self._decorations)}"
        raise ValueError(
            f"no body with id {body!r} in this world; it has bodies {_ids(self._bodies)}"
            f"{decorations}"
        ) from None

    def kinematics(self, body: int) -> BodyKinematics:
        """Ground-truth pose and velocities of a body."""
        self._check_body(body)
        pos, orn = self.pose(body)
        vel, ang = self.velocity(body)
        return BodyKinematics(pos, orn, vel, ang)

    def set_pose(
        self,
        body: int,
        position: Sequence[float],
        orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
        angular_velocity: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Teleport a body (for resets and kinematic bodies; never to fly a vehicle)."""
        c = self._cid
        self._check_body(body)
        self._poses.pop(body, None)
        pb.resetBasePositionAndOrientation(
            body, _vec("position", position), _quat("orientation", orientation),
            physicsClientId=c,
        )  # fmt: skip
        pb.resetBaseVelocity(
            body, _vec("velocity", velocity), _vec("angular_velocity", angular_velocity),
            physicsClientId=c,
        )  # fmt: skip
        if body not in self._moving:
            self._static_scene = None
            if body in self._boxes:
                if self._maximal_static:  # the reset woke it
                    pb.changeDynamics(
                        body, -1, activationState=pb.ACTIVATION_STATE_SLEEP, physicsClientId=c
                    )
                self._boxes[body] = pb.getAABB(body, physicsClientId=c)
                self._grid = None

    def apply_body_wrench(self, body: int, force: Sequence[float], torque: Sequence[float]) -> None:
        """Apply a force (N) and a torque (N m), both in the body frame, at the centre of mass.

        The wrench acts during the next ``step()`` only.

        Raises:
            ValueError: ``body`` is not one of this world's bodies, or the force or the
                torque is not 3 finite numbers.
        """
        # The per-physics-step path of ``Multirotor.act``: one set lookup and one sum check
        # the body and the finiteness (a string fails the sum, a wrong length PyBullet);
        # anything they catch is checked in full, for the message. A closed world has no
        # bodies (and a client of None): the full check says it is closed.
        c = self._client
        try:
            ok = body in self._bodies and math.isfinite(
                force[0] + force[1] + force[2] + torque[0] + torque[1] + torque[2]
            )
        except (TypeError, IndexError, KeyError):
            ok = False
        if not ok:
            force, torque = self._checked_wrench(body, force, torque)
        try:
            pb.applyExternalForce(
                body, -1, force, (0.0, 0.0, 0.0), pb.LINK_FRAME, physicsClientId=c
            )
            pb.applyExternalTorque(body, -1, torque, pb.LINK_FRAME, physicsClientId=c)
        except (pb.error, TypeError, SystemError):
            self._checked_wrench(body, force, torque)
            raise

    def _checked_wrench(
        self, body: object, force: object, torque: object
    ) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The body (one of this world's) and the wrench (3 finite numbers each), checked."""
        self._check_open()
        try:
            known = body in self._bodies
        except TypeError:  # unhashable
            known = False
        if not known or isinstance(body, bool | np.bool_):
            self._no_such_body(body)
        return _vec("force", force), _vec("torque", torque)  # type: ignore[arg-type]

    def contacts(self, body: int) -> list[Contact]:
        """Contact points of a body with anything else, from the last step."""
        self._check_body(body)
        points = pb.getContactPoints(bodyA=body, physicsClientId=self._cid)
        return [Contact(int(p[2]), tuple(p[5]), float(p[8]), float(p[9])) for p in points]

    def touching_ids(self, body: int) -> list[int]:
        """Ids of the bodies in contact with ``body`` after the last step (repeats possible).

        The cheap form of ``touching`` for per-step checks: no validation, no objects.
        """
        return [p[2] for p in pb.getContactPoints(bodyA=body, physicsClientId=self._cid)]

    def touching(self, body: int) -> set[int]:
        """Ids of the bodies touching ``body`` after the last step."""
        return {c.other for c in self.contacts(body)}

    # -- scene geometry ----------------------------------------------------------------------

    @property
    def all_primitives(self) -> bool:
        """Whether every body that a camera can see is a primitive ``primitives()`` knows.

        True for every world built through this class's ``add_*`` methods; a body made by
        other means (a mesh, a URDF) can only be rendered.
        """
        if self._all_primitives is None:
            self._all_primitives = all(
                body in self._shapes for body in self._rgba if body not in self._decorations
            )
        return self._all_primitives

    def primitives(self, exclude: Iterable[int] = ()) -> Primitives:
        """The solids a camera can see, at their current poses (see ``Primitives``).

        Bodies in ``exclude`` and bodies inside a ``hidden`` block are left out, as renders
        leave them out. Massless bodies are read once and cached until one is added or moved
        with ``set_pose``; the multirotors' poses are read on every call.
        """
        self._check_open()
        if self._static_scene is None:
            fixed = sorted(b for b in self._shapes if b not in self._moving)
            self._static_scene = self._scene(fixed)
        static = self._static_scene
        skip = {*exclude, *self._hidden}
        for body in skip:
            if body not in self._rgba:
                raise ValueError(
                    f"cannot exclude body {body!r} from captures: no such body with a visual shape"
                )
        moving = self._scene(sorted(b for b in self._moving if b not in skip))
        keep = np.ones(len(static), dtype=bool)
        skip_static = [b for b in skip if b not in self._moving]  # the carrier is not one
        if skip_static and len(static):
            keep = ~np.isin(static.bodies, np.asarray(skip_static, dtype=np.int64))
        if keep.all() and not len(moving):
            return static
        return Primitives(
            np.concatenate([static.kinds[keep], moving.kinds]),
            np.concatenate([static.centers[keep], moving.centers]),
            np.concatenate([static.rotations[keep], moving.rotations]),
            np.concatenate([static.dims[keep], moving.dims]),
            np.concatenate([static.radii[keep], moving.radii]),
            np.concatenate([static.bodies[keep], moving.bodies]),
            static.ground,
        )

    def _scene(self, bodies: Sequence[int]) -> Primitives:
        n = len(bodies)
        kinds = np.empty(n, dtype=np.int64)
        centers = np.empty((n, 3))
        rotations = np.empty((n, 3, 3))
        dims = np.empty((n, 3))
        radii = np.empty(n)
        for row, body in enumerate(bodies):
            kind, size = self._shapes[body]
            pos, orn = self.pose(body)
            kinds[row] = kind
            centers[row] = pos
            rotations[row] = quat_to_rotation_matrix(orn)
            dims[row] = size
            radii[row] = Primitives.bounding_radius(kind, dims[row])
        return Primitives(
            kinds, centers, rotations, dims, radii, np.asarray(bodies, dtype=np.int64),
            self.ground_id >= 0,
        )  # fmt: skip

    # -- rendering ---------------------------------------------------------------------------

    @contextlib.contextmanager
    def hidden(self, bodies: Iterable[int]) -> Iterator[None]:
        """Leave ``bodies`` out of every render inside the ``with`` block; physics is untouched.

        They are made fully transparent, which the tiny renderer skips, and get their colour
        back on leaving the block. Bodies already hidden by an enclosing block are left alone.
        The colours change in PyBullet only when a render needs them (``render_depth``), and
        only those that differ from the last render's: captures in turn that hide nearly the
        same far bodies touch only the few whose place changed.
        """
        self._check_open()
        wanted = list(bodies)
        for body in wanted:
            if body not in self._rgba:
                raise ValueError(
                    f"cannot exclude body {body!r} from renders: no such body with a visual shape"
                )
        todo = [body for body in dict.fromkeys(wanted) if body not in self._hidden]
        self._hidden.update(todo)
        try:
            yield
        finally:
            self._hidden.difference_update(todo)

    def _sync_colours(self) -> None:
        """Make PyBullet's colours what ``hidden`` asks: transparent exactly while hidden."""
        c = self._cid
        for body in self._transparent - self._hidden:
            pb.changeVisualShape(body, -1, rgbaColor=self._rgba[body], physicsClientId=c)
        for body in self._hidden - self._transparent:
            clear = (*self._rgba[body][:3], 0.0)
            pb.changeVisualShape(body, -1, rgbaColor=clear, physicsClientId=c)
        self._transparent = set(self._hidden)

    def bodies_beyond(self, point: Sequence[float], distance: float) -> list[int]:
        """Bodies whose bounding box lies farther than ``distance`` from ``point``.

        Only bodies with a visual shape count; the ground never does. A depth camera at
        ``point`` whose maximum range is below ``distance`` cannot see them: every ray that
        would meet them is longer than its range, and they hide nothing nearer. Hiding them
        from its renders gives the same point cloud, bit for bit, at less cost: the tiny
        renderer transforms every triangle of every visible body on every render.
        """
        c = self._cid
        p = _vec("point", point)
        if not (math.isfinite(distance) and distance >= 0):
            raise ValueError(f"distance must be finite and >= 0, got {distance!r}")
        far = []
        for body in self._moving:  # the static bodies' boxes are kept on their grid
            lo, hi = pb.getAABB(body, physicsClientId=c)
            gap = [max(lo[a] - p[a], 0.0, p[a] - hi[a]) for a in range(3)]
            if math.sqrt(gap[0] ** 2 + gap[1] ** 2 + gap[2] ** 2) > distance:
                far.append(body)
        grid = self._static_grid()
        if len(grid):
            near = np.zeros(len(grid), dtype=bool)
            near[grid.gaps(p, p, distance)[0]] = True
            far += grid.ids[~near].tolist()
        return sorted(far)

    def render_depth(
        self,
        view_matrix: Sequence[float],
        projection_matrix: Sequence[float],
        width: int,
        height: int,
        exclude: Sequence[int] = (),
    ) -> np.ndarray:
        """Render the OpenGL depth buffer of a pinhole camera with PyBullet's tiny renderer.

        The tiny renderer is a CPU rasteriser, so this works headless in ``DIRECT`` mode.

        Args:
            view_matrix: 16 floats, column-major OpenGL view matrix (world to camera).
            projection_matrix: 16 floats, column-major OpenGL projection matrix.
            width: Image width, pixels.
            height: Image height, pixels.
            exclude: Bodies to leave out of the image (for example the camera's own carrier),
                for this render only (see ``hidden``). Decorations are always left out.

        Returns:
            ``(height, width)`` float32 depth buffer in [0, 1], row 0 at the top of the image;
            1 where no surface lies in front of the far plane.
        """
        c = self._cid
        width, height, view_matrix, projection_matrix = _camera(
            width, height, view_matrix, projection_matrix
        )
        with self.hidden([*exclude, *self._decorations]):
            self._sync_colours()
            image = pb.getCameraImage(
                width,
                height,
                viewMatrix=view_matrix,
                projectionMatrix=projection_matrix,
                renderer=pb.ER_TINY_RENDERER,
                flags=pb.ER_NO_SEGMENTATION_MASK,
                physicsClientId=c,
            )
        return np.asarray(image[3], dtype=np.float32).reshape(height, width)

    def render_image(
        self,
        view_matrix: Sequence[float],
        projection_matrix: Sequence[float],
        width: int,
        height: int,
        exclude: Sequence[int] = (),
    ) -> tuple[np.ndarray, np.ndarray]:
        """A colour picture and its depth buffer from PyBullet's tiny renderer, for views.

        Decorations are drawn (a sensor's ``render_depth`` never draws them); bodies and
        decorations in ``exclude`` are left out of this render only. Rendering changes no
        physical state: the same episode follows with and without pictures.

        Args:
            view_matrix: 16 floats, column-major OpenGL view matrix (world to camera).
            projection_matrix: 16 floats, column-major OpenGL projection matrix.
            width: Image width, pixels.
            height: Image height, pixels.
            exclude: Bodies or decorations to leave out.

        Returns:
            ``(height, width, 3)`` uint8 RGB (row 0 at the top; white where nothing was
            drawn) and the ``(height, width)`` float32 depth buffer in [0, 1] (1: nothing).
        """
        c = self._cid
        width, height, view_matrix, projection_matrix = _camera(
            width, height, view_matrix, projection_matrix
        )
        with self.hidden(exclude):
            self._sync_colours()
            image = pb.getCameraImage(
                width,
                height,
                viewMatrix=view_matrix,
                projectionMatrix=projection_matrix,
                renderer=pb.ER_TINY_RENDERER,
                flags=pb.ER_NO_SEGMENTATION_MASK,
                physicsClientId=c,
            )
        rgb = np.asarray(image[2], dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
        depth = np.asarray(image[3], dtype=np.float32).reshape(height, width)
        return np.ascontiguousarray(rgb), depth

    # -- the GUI window ----------------------------------------------------------------------

    def set_gui_camera(
        self, target: Sequence[float], distance: float, yaw_deg: float, pitch_deg: float
    ) -> None:
        """Point the GUI window's camera; nothing in a headless world.

        It looks at ``target`` (m) from ``distance`` (m), at a yaw and pitch in degrees
        (PyBullet's convention).
        """
        if self.gui:
            aim = _vec("target", target)
            pb.resetDebugVisualizerCamera(
                distance, yaw_deg, pitch_deg, aim, physicsClientId=self._cid
            )  # fmt: skip
            self._gui_camera = (float(distance), float(yaw_deg), float(pitch_deg), tuple(aim))

    def gui_line(
        self, start: Sequence[float], end: Sequence[float], rgb: Sequence[float], width: float = 2.0
    ) -> None:
        """Draw a line segment in the GUI window; nothing in a headless world.

        The segment (m; ``rgb`` 3 numbers in [0, 1]) stays until the world is reset; no camera
        ever sees it.
        """
        if self.gui:
            pb.addUserDebugLine(
                _vec("start", start), _vec("end", end), _vec("rgb", rgb), lineWidth=width,
                physicsClientId=self._cid,
            )  # fmt: skip

    def gui_image(self, width: int, height: int) -> np.ndarray:
        """The GUI window's view as ``(height, width, 3)`` uint8, through OpenGL.

        What the window shows, translucent decorations blended (GUI worlds only).
        """
        if not self.gui:
            raise RuntimeError("gui_image needs a world made with gui=True")
        c = self._cid
        cam = self._settled_gui_camera()
        image = pb.getCameraImage(
            width, height, viewMatrix=cam[2], projectionMatrix=cam[3],
            renderer=pb.ER_BULLET_HARDWARE_OPENGL, flags=pb.ER_NO_SEGMENTATION_MASK,
            physicsClientId=c,
        )  # fmt: skip
        rgb = np.asarray(image[2], dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
        return np.ascontiguousarray(rgb)

    def _settled_gui_camera(self, timeout: float = 10.0) -> tuple[Any, ...]:
        """``getDebugVisualizerCamera`` once the window has taken the camera last asked for.

        The window applies a camera in its own thread, some tens of milliseconds after the
        call (more on a loaded machine); read at once, it is the one before.
        """
        cam = pb.getDebugVisualizerCamera(physicsClientId=self._cid)
        if self._gui_camera is None:
            return cam
        distance, yaw, pitch, target = self._gui_camera
        deadline = time.monotonic() + timeout
        while not _same_gui_camera(cam, distance, yaw, pitch, target):
            if time.monotonic() > deadline:
                raise RuntimeError(
                    f"PyBullet's window did not take its camera within {timeout} s (asked: "
                    f"distance {distance}, yaw {yaw}, pitch {pitch}, target {target}; it "
                    f"shows distance {cam[10]}, yaw {cam[8]}, pitch {cam[9]}, target {cam[11]})"
                )
            time.sleep(0.002)
            cam = pb.getDebugVisualizerCamera(physicsClientId=self._cid)
        return cam

    def ray_test(
        self,
        starts: np.ndarray | Sequence[Sequence[float]],
        ends: np.ndarray | Sequence[Sequence[float]],
    ) -> tuple[np.ndarray, np.ndarray]:
        """Exact ray casts against the collision shapes (ground truth, not a sensor).

        Args:
            starts: (N, 3) ray starts, m.
            ends: (N, 3) ray ends, m.

        Returns:
            ``(fraction, body)``: (N,) fraction of each segment travelled to the first hit
            (1 where nothing was hit) and (N,) id of the body hit (-1 for none).
        """
        a = _rays("starts", starts)
        b = _rays("ends", ends)
        if a.shape != b.shape:
            raise ValueError(
                f"starts and ends must be as many rays, got {a.shape[0]} starts and "
                f"{b.shape[0]} ends"
            )
        fraction = np.ones(a.shape[0])
        body = np.full(a.shape[0], -1, dtype=np.int64)
        batch = pb.MAX_RAY_INTERSECTION_BATCH_SIZE
        for first in range(0, a.shape[0], batch):
            hits = pb.rayTestBatch(
                a[first : first + batch].tolist(), b[first : first + batch].tolist(),
                physicsClientId=self._cid,
            )  # fmt: skip
            for n, h in enumerate(hits):
                if h[0] >= 0:
                    body[first + n] = h[0]
                    fraction[first + n] = h[2]
        return fraction, body

    def clearance(self, body: int, max_distance: float = 10.0, ignore: Sequence[int] = ()) -> float:
        """Distance from ``body`` to the nearest other body (ground truth, for metrics).

        The ground and the bodies in ``ignore`` are skipped (ground contact is judged apart).
        Returns ``inf`` when nothing lies within ``max_distance`` metres.
        """
        c = self._cid
        self._check_body(body)
        number = scalar(max_distance)
        if not (is_real(number) and number >= 0 and not math.isnan(number)):
            raise ValueError(
                f"max_distance must be a number >= 0 (m; inf for no limit), got {max_distance!r}"
            )
        skip = {body, self.ground_id, *ignore}
        best = math.inf
        # Bodies that move are asked one by one; static ones only near the body, nearest
        # first, and only while one may still be nearer than the best so far (a bounding
        # box's gap is a lower bound of the distance): the all-bodies scan's figure.
        for other in self._moving:  # with the ground, the bodies outside the grid
            if other in skip:
                continue
            points = pb.getClosestPoints(body, other, max_distance, physicsClientId=c)
            for p in points:
                best = min(best, max(float(p[8]), 0.0))
        grid = self._static_grid()
        if not len(grid):
            return best
        lo, hi = pb.getAABB(body, physicsClientId=c)
        # First the few boxes within NEAR_REACH; the rest only if none of them is that near.
        near = min(max_distance, NEAR_REACH)
        done = -math.inf
        for reach in (near, max_distance) if near < max_distance else (max_distance,):
            rows, gaps = grid.gaps(lo, hi, reach + _GAP_SLACK)
            order = np.argsort(gaps, kind="stable")
            for row, gap in zip(rows[order].tolist(), gaps[order].tolist(), strict=True):
                if gap > best + _GAP_SLACK:
                    break
                other = int(grid.ids[row])
                if gap <= done or other in skip:
                    continue  # asked in the first round
                points = pb.getClosestPoints(body, other, max_distance, physicsClientId=c)
                for p in points:
                    best = min(best, max(float(p[8]), 0.0))
            if best <= reach:
                break
            done = reach + _GAP_SLACK
        return best

    def solid_bounds(self) -> tuple[Vec3, Vec3] | None:
        """The bounding box of every static solid (low and high corner, m), ``None``: none."""
        if not self._boxes:
            return None
        lo = np.min([b[0] for b in self._boxes.values()], axis=0)
        hi = np.max([b[1] for b in self._boxes.values()], axis=0)
        x0, y0, z0 = (float(v) for v in lo)
        x1, y1, z1 = (float(v) for v in hi)
        return ((x0, y0, z0), (x1, y1, z1))

    def _static_grid(self) -> _StaticGrid:
        """The static solids' boxes on their grid (rebuilt after a body is added or moved)."""
        if self._grid is None:
            self._grid = _StaticGrid(self._boxes)
        return self._grid


def _same_gui_camera(
    cam: tuple[Any, ...], distance: float, yaw: float, pitch: float, target: Sequence[float]
) -> bool:
    """Whether ``getDebugVisualizerCamera``'s answer is that camera (to float32 precision)."""

    def angle_off(a: float, b: float) -> float:
        return abs((a - b + 180.0) % 360.0 - 180.0)

    shown_target = [float(v) for v in cam[11]]
    return (
        angle_off(float(cam[8]), yaw) < 1e-3
        and angle_off(float(cam[9]), pitch) < 1e-3
        and abs(float(cam[10]) - distance) < 1e-4 * max(1.0, distance)
        and all(
            abs(a - b) < 1e-4 * max(1.0, abs(b)) for a, b in zip(shown_target, target, strict=True)
        )
    )
