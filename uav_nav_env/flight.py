"""Closing the loop: odometry -> geometric controller -> rotor model -> PyBullet body.

``Multirotor`` binds one vehicle's parts to its body in a ``SimWorld`` and applies the rotor
wrench for the next physics step; several can share a world (the dynamic-obstacle scenario
flies a second one). ``FlightSim`` is a world with one multirotor and a logging run loop, for
demos, tests and benchmarks.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from uav_nav_env._jit import kernel
from uav_nav_env._validate import (
    finite_number,
    integer,
    is_real,
    is_sequence,
    non_negative_number,
    scalar,
)
from uav_nav_env.control.gains import ControllerLimits, LeeGains
from uav_nav_env.control.lee import LeeController, lee_kernel
from uav_nav_env.geometry.rotations import quat_from_yaw, rotate_to_body_kernel, tilt_angle
from uav_nav_env.sensors.odometry import Odometry
from uav_nav_env.sim.wind import Wind, WindConfig
from uav_nav_env.sim.world import SimConfig, SimWorld
from uav_nav_env.state import Setpoint, VehicleState
from uav_nav_env.vehicle.airframe import airframe_drag_kernel
from uav_nav_env.vehicle.params import AIRFRAME_DRAG, VehicleParams, get_vehicle
from uav_nav_env.vehicle.rotor_model import RotorModel, motor_lag_kernel, rotor_wrench_kernel

__all__ = ["FlightLog", "FlightSim", "Multirotor", "wind_vehicle"]

Reference = Setpoint | Callable[[float], Setpoint]
"""A fixed setpoint, or a function of simulated time (s) returning the setpoint to track."""


@kernel
def _substep_kernel(
    control: bool, mode: int, sp: np.ndarray, prm: np.ndarray, alloc: np.ndarray,
    refs: np.ndarray, integral: np.ndarray, speeds: np.ndarray, positions: np.ndarray,
    directions: np.ndarray, k_f: float, k_m: float, c_d: float, c_r: float, alpha_up: float,
    alpha_down: float, max_speed: float, px: float, py: float, pz: float, qx: float,
    qy: float, qz: float, qw: float, vx: float, vy: float, vz: float, wx: float, wy: float,
    wz: float, command: np.ndarray, ux: float, uy: float, uz: float, cx: float, cy: float,
    cz: float,
) -> tuple[float, float, float, float, float, float]:  # fmt: skip
    """One physics step's control in one call.

    Ideal odometry, the controller (when ``control``), the motors, the rotor wrench and the
    airframe's drag: each the kernel ``Multirotor.act`` calls one by one otherwise (so the same
    bits), without the calls' overhead in between. ``u`` is the wind (world frame, m/s; zeros
    in calm air): the rotors and the airframe meet the air-relative velocity ``v - u``, the
    controller only ever sees ``v``. ``c`` is the airframe's drag (zeros: none).

    Numba's on-disk cache of this kernel is keyed on this file and on the modules it reads
    from (``lee_kernel`` and the others, the setpoint layout): see ``uav_nav_env._jit``.
    """
    if control:
        rx, ry, rz = rotate_to_body_kernel(qx, qy, qz, qw, wx, wy, wz)
        t, mx, my, mz = lee_kernel(
            mode, sp, prm, alloc, refs, integral, px, py, pz, vx, vy, vz, qx, qy, qz, qw, rx,
            ry, rz,
        )  # fmt: skip
        command[0], command[1], command[2], command[3] = t, mx, my, mz
    motor_lag_kernel(speeds, refs, alpha_up, alpha_down, max_speed)
    ax = vx - ux
    ay = vy - uy
    az = vz - uz
    fx, fy, fz, tx, ty, tz = rotor_wrench_kernel(
        speeds, positions, directions, k_f, k_m, c_d, c_r, qx, qy, qz, qw, ax, ay, az, wx,
        wy, wz,
    )  # fmt: skip
    if cx != 0.0 or cy != 0.0 or cz != 0.0:
        dx, dy, dz = airframe_drag_kernel(cx, cy, cz, qx, qy, qz, qw, ax, ay, az)
        fx += dx
        fy += dy
        fz += dz
    return fx, fy, fz, tx, ty, tz


def _same_layout(a: VehicleParams, b: VehicleParams) -> bool:
    """Whether two vehicles' rotors sit at the same angles (to 1e-9 rad) and spin the same way."""
    return (
        a.rotor_directions == b.rotor_directions
        and len(a.rotor_angles) == len(b.rotor_angles)
        and all(
            abs(math.remainder(x - y, 2.0 * math.pi)) <= 1e-9
            for x, y in zip(a.rotor_angles, b.rotor_angles, strict=True)
        )
    )


def wind_vehicle(vehicle: VehicleParams, wind: WindConfig) -> VehicleParams:
    """The vehicle as it flies in ``wind``: with the airframe drag the wind config resolves to.

    ``wind.airframe_drag`` if given; else the vehicle's own if it has any; else the preset's
    estimate by name (``uav_nav_env.vehicle.AIRFRAME_DRAG``); else none.

    >>> from uav_nav_env.vehicle import FIREFLY
    >>> wind_vehicle(FIREFLY, WindConfig(steady=(5.0, 0.0, 0.0))).airframe_drag
    (0.0085, 0.0085, 0.017)
    """
    drag = wind.airframe_drag
    if drag is None:
        own = vehicle.airframe_drag
        drag = own if any(own) else AIRFRAME_DRAG.get(vehicle.name, (0.0, 0.0, 0.0))
    return vehicle if drag == vehicle.airframe_drag else vehicle.with_changes(airframe_drag=drag)


class Multirotor:
    """One vehicle flying in a world under its own geometric controller.

    Args:
        world: The world the body lives in.
        vehicle: Vehicle parameters or a preset name.
        position: Initial centre-of-gravity position, m.
        yaw: Initial heading, rad.
        controller: Controller; defaults to ``LeeController`` with RotorS gains.
        odometry: What the controller sees; defaults to ideal odometry.
        control_every: Run the controller every this many physics steps (1 = every step).
        wind: The wind it flies in, sampled once per ``act()`` (``None``: calm air). The rotors'
            drag and rolling moment and the airframe's drag (``vehicle.airframe_drag``) act
            on the velocity relative to the air; the controller and odometry never see it.
        rgba: Its colour in views, 4 numbers in [0, 1] (default blue); it changes nothing else.

    Raises:
        ValueError: A value of the wrong kind (a bool or a string for a number), a wind
            whose step is not the world's, or a controller built for another rotor layout;
            the message names it.
    """

    def __init__(
        self,
        world: SimWorld,
        vehicle: VehicleParams | str = "firefly",
        position: Sequence[float] = (0.0, 0.0, 0.0),
        yaw: float = 0.0,
        controller: LeeController | None = None,
        odometry: Odometry | None = None,
        control_every: int = 1,
        wind: Wind | None = None,
        rgba: Sequence[float] = (0.2, 0.3, 0.9, 1.0),
    ) -> None:
        self.vehicle = get_vehicle(vehicle)
        control_every = integer("control_every", control_every, 1)
        yaw = finite_number("yaw", yaw)
        if wind is not None and not isinstance(wind, Wind):
            raise ValueError(f"wind must be a Wind or None, got {wind!r}")
        if wind is not None and not math.isclose(wind.dt, world.dt, rel_tol=1e-9):
            # It is sampled once per physics step: any other step runs it fast or slow.
            raise ValueError(
                f"the wind's step dt = {wind.dt:g} s is not the world's physics step "
                f"{world.dt:g} s: make it Wind(config, seed, world.dt)"
            )
        self.world = world
        self.controller = (
            controller
            if controller is not None
            else LeeController(self.vehicle, gravity=world.config.gravity)
        )
        model = self.controller.vehicle
        if model is not self.vehicle and not _same_layout(model, self.vehicle):
            # Its model may differ from the flown vehicle (domain randomisation), but its
            # mixer must drive these rotors.
            raise ValueError(
                "the controller was built for a vehicle with another rotor layout "
                f"({len(model.rotor_angles)} rotors at {model.rotor_angles}) than the flown one "
                f"({len(self.vehicle.rotor_angles)} at {self.vehicle.rotor_angles})"
            )
        period = getattr(self.controller, "period", None)
        if period is not None and abs(period - world.dt * control_every) > 1e-12:
            raise ValueError(
                f"the controller's period ({period:g} s) is not the control period here "
                f"({world.dt * control_every:g} s: {control_every} physics steps of {world.dt:g} s)"
            )
        self.wind = wind
        self.last_wind: tuple[float, float, float] = (0.0, 0.0, 0.0)
        """The wind the last ``act()`` flew in, m/s (zeros in calm air)."""
        self._drag = self.vehicle.airframe_drag
        self.odometry = odometry if odometry is not None else Odometry()
        self.rotors = RotorModel(self.vehicle, world.dt)
        self.control_every = control_every
        self._tick = 0
        self.body = world.add_multirotor(self.vehicle, position, quat_from_yaw(yaw), rgba)
        self.last_command: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
        self._command = np.zeros(4)

    def reset(
        self,
        position: Sequence[float],
        yaw: float = 0.0,
        rotor_speed: float | None = 0.0,
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Put the vehicle level at ``position`` with heading ``yaw``.

        Args:
            position: Centre of gravity, m.
            yaw: Heading, rad.
            rotor_speed: Initial speed of every rotor, rad/s; ``None`` starts at the speed
                that carries the weight under the world's gravity (at most the rotors' top
                speed: a vehicle too heavy for its rotors, as a randomised one may be, starts
                at full speed and sinks).
            velocity: Initial world velocity, m/s.

        The controller's state (its integral) is cleared; the wind is not restarted (its own
        ``reset()`` does that).

        Raises:
            ValueError: A value of the wrong kind or out of range, named in the message.
        """
        yaw = finite_number("yaw", yaw)
        if rotor_speed is not None:
            rotor_speed = scalar(rotor_speed)
            if not (is_real(rotor_speed) or is_sequence(rotor_speed)):
                raise ValueError(
                    f"rotor_speed must be None or a number of rad/s, got {rotor_speed!r}"
                )
        self.world.set_pose(self.body, position, quat_from_yaw(yaw), velocity=velocity)
        if rotor_speed is None:
            g = self.world.config.gravity
            k_f = self.vehicle.motor_constant
            rotor_speed = math.sqrt(self.vehicle.mass * g / (self.vehicle.num_rotors * k_f))
            rotor_speed = min(rotor_speed, self.vehicle.max_rotor_speed)
        self.rotors.reset(rotor_speed)
        self.controller.reset()
        self._tick = 0

    def act(self, setpoint: Setpoint) -> None:
        """Run odometry, controller and rotor model, and apply the wrench for the next step."""
        world, body = self.world, self.body
        pos, orn = world.pose(body)
        vel, ang = world.velocity(body)
        if self.wind is None:
            ux = uy = uz = 0.0
        else:
            ux, uy, uz = self.last_wind = self.wind.sample()
        cx, cy, cz = self._drag
        # The one-call path, for the library's own controller under the library's own ideal
        # odometry: a subclass of either (a biased or delayed measure_raw) takes the long way.
        if (
            type(self.controller) is LeeController
            and type(self.odometry) is Odometry
            and self.odometry.noise.is_zero
        ):
            control = self._tick % self.control_every == 0
            self._tick += 1
            c, r = self.controller, self.rotors
            f = _substep_kernel(
                control, int(setpoint.mode), setpoint.packed, c._params, c._alloc, c._out,
                c._integral, r._speeds, r._positions, r._directions, r._k_f, r._k_m, r._c_d,
                r._c_r, r.alpha_up, r.alpha_down, r._max, pos[0], pos[1], pos[2], orn[0],
                orn[1], orn[2], orn[3], vel[0], vel[1], vel[2], ang[0], ang[1], ang[2],
                self._command, ux, uy, uz, cx, cy, cz,
            )  # fmt: skip
            if control:
                cmd = self._command
                self.last_command = (float(cmd[0]), float(cmd[1]), float(cmd[2]), float(cmd[3]))
            world.apply_body_wrench(body, (f[0], f[1], f[2]), (f[3], f[4], f[5]))
            return
        if self._tick % self.control_every == 0:
            p, v, q, w = self.odometry.measure_raw(pos, orn, vel, ang)
            self.last_command = self.controller.update(setpoint, p, v, q, w)
        self._tick += 1
        air = (vel[0] - ux, vel[1] - uy, vel[2] - uz)
        f = self.rotors.step(self.controller.rotor_speed_refs, orn, air, ang)
        fx, fy, fz = f[0], f[1], f[2]
        if cx != 0.0 or cy != 0.0 or cz != 0.0:
            d = airframe_drag_kernel(cx, cy, cz, orn[0], orn[1], orn[2], orn[3], *air)
            fx, fy, fz = fx + d[0], fy + d[1], fz + d[2]
        world.apply_body_wrench(body, (fx, fy, fz), (f[3], f[4], f[5]))

    def state(self) -> VehicleState:
        """What odometry reports now."""
        return self.odometry.measure(self.world.kinematics(self.body))

    def true_state(self) -> VehicleState:
        """Ground-truth state (no odometry noise)."""
        return Odometry().measure(self.world.kinematics(self.body))


@dataclass(frozen=True)
class FlightLog:
    """Samples of a flight, one row per physics step (after the step).

    Attributes:
        time: Simulated time, s, shape (N,).
        position: World position, m, (N, 3).
        velocity: World velocity, m/s, (N, 3).
        orientation: Quaternion (x, y, z, w), (N, 4).
        body_rates: Body rates, rad/s, (N, 3).
        rotor_speeds: Rotor speeds, rad/s, (N, n_rotors).
        reference: Position of the setpoint tracked during the step that ended at ``time``
            (sampled at that step's start), m, (N, 3); NaN where the setpoint has none.
    """

    time: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    orientation: np.ndarray
    body_rates: np.ndarray
    rotor_speeds: np.ndarray
    reference: np.ndarray

    @property
    def tilt(self) -> np.ndarray:
        """Tilt (angle of body z from world z) per sample, rad."""
        return np.array([tilt_angle(q) for q in self.orientation], dtype=float)

    @property
    def yaw(self) -> np.ndarray:
        """Heading per sample, rad."""
        q = self.orientation
        return np.arctan2(
            2.0 * (q[:, 3] * q[:, 2] + q[:, 0] * q[:, 1]), 1.0 - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2)
        )

    def error_to(self, target: Sequence[float]) -> np.ndarray:
        """Distance from a fixed ``target`` position per sample, m."""
        return np.linalg.norm(self.position - np.asarray(target, dtype=float), axis=1)

    def yaw_error(self, yaw: float) -> np.ndarray:
        """Absolute heading error to ``yaw`` per sample, wrapped to [0, pi], rad."""
        return np.abs(np.angle(np.exp(1j * (self.yaw - yaw))))

    def settle_time(self, target: Sequence[float], tolerance: float) -> float:
        """Time of the last sample at least ``tolerance`` (m) from ``target`` (0 if none), s."""
        outside = np.flatnonzero(self.error_to(target) >= tolerance)
        return float(self.time[outside[-1]]) if outside.size else 0.0

    def after(self, t: float) -> FlightLog:
        """The samples at or after time ``t``."""
        keep = self.time >= t - 1e-12
        return FlightLog(*(getattr(self, f)[keep] for f in self.__dataclass_fields__))


class FlightSim:
    """A world with one multirotor: fly references and log the flight.

    Args:
        vehicle: Vehicle parameters or preset name (``"firefly"``, ``"hummingbird"``).
        start: Initial position of the centre of gravity, m; defaults to standing on the
            ground at the origin.
        yaw: Initial heading, rad.
        gains: Controller gains (RotorS's by default).
        limits: Controller saturation limits.
        config: Physics settings.
        odometry: Odometry model (ideal by default).
        control_every: Controller period in physics steps.
        wind: A ``WindConfig`` (or its mapping; see ``uav_nav_env.sim.wind``) or ``None``
            (calm air); its ``seed`` seeds it (0 if it has none), and the vehicle flies with
            the airframe drag it resolves to (``wind_vehicle``).

    >>> sim = FlightSim("hummingbird")
    >>> log = sim.run(Setpoint.hold_position((0.0, 0.0, 1.0)), duration=4.0)
    >>> bool(abs(log.position[-1, 2] - 1.0) < 0.03)
    True
    >>> sim.close()
    """

    def __init__(
        self,
        vehicle: VehicleParams | str = "firefly",
        start: Sequence[float] | None = None,
        yaw: float = 0.0,
        gains: LeeGains | None = None,
        limits: ControllerLimits | None = None,
        config: SimConfig | None = None,
        odometry: Odometry | None = None,
        control_every: int = 1,
        wind: WindConfig | Mapping[str, object] | None = None,
    ) -> None:
        params = get_vehicle(vehicle)
        control_every = integer("control_every", control_every, 1)
        wind_config = WindConfig.of(wind)
        if wind_config is not None:
            params = wind_vehicle(params, wind_config)
        self.world = SimWorld(config)
        start = (0.0, 0.0, params.rest_height) if start is None else start
        try:
            air = None
            if wind_config is not None:
                air = Wind(wind_config, wind_config.seed or 0, self.world.dt)
            period = self.world.dt * control_every
            controller = LeeController(
                params, gains, limits, self.world.config.gravity, period=period
            )
            self.uav = Multirotor(
                self.world,
                params,
                start,
                yaw,
                controller=controller,
                odometry=odometry,
                control_every=control_every,
                wind=air,
            )
        except Exception:
            self.world.close()
            raise

    @classmethod
    def hovering(
        cls,
        vehicle: VehicleParams | str = "firefly",
        position: Sequence[float] = (0.0, 0.0, 2.0),
        **kwargs: object,
    ) -> FlightSim:
        """A sim whose vehicle starts level at ``position`` with its rotors at hover speed.

        Keyword arguments go to the constructor; its ``yaw`` is the heading it starts at.
        """
        sim = cls(vehicle, start=position, **kwargs)  # type: ignore[arg-type]
        sim.uav.reset(position, yaw=kwargs.get("yaw", 0.0), rotor_speed=None)  # type: ignore[arg-type]
        return sim

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return self.world.time

    def step(self, setpoint: Setpoint) -> None:
        """One physics step tracking ``setpoint``."""
        self.uav.act(setpoint)
        self.world.step()

    def run(self, reference: Reference, duration: float) -> FlightLog:
        """Track ``reference`` for ``duration`` seconds and return the log of every step."""
        duration = non_negative_number("duration", scalar(duration))
        world, uav = self.world, self.uav
        n = round(duration / world.dt)
        nr = uav.vehicle.num_rotors
        t = np.empty(n)
        pos, vel, rates, ref = (np.empty((n, 3)) for _ in range(4))
        orn = np.empty((n, 4))
        speeds = np.empty((n, nr))
        fixed = reference if isinstance(reference, Setpoint) else None
        if fixed is None and not callable(reference):
            raise TypeError(
                f"reference must be a Setpoint or a function of time, got {reference!r}"
            )
        for k in range(n):
            sp = fixed if fixed is not None else reference(world.time)  # type: ignore[operator]
            if not isinstance(sp, Setpoint):
                raise TypeError(
                    f"the reference returned {sp!r} at t = {world.time}, not a Setpoint"
                )
            uav.act(sp)
            world.step()
            s = uav.true_state()
            t[k] = world.time
            pos[k], vel[k], orn[k], rates[k] = s.position, s.velocity, s.orientation, s.body_rates
            speeds[k] = uav.rotors.speeds
            ref[k] = sp.position if sp.mode == 0 else np.nan
        return FlightLog(t, pos, vel, orn, rates, speeds, ref)

    def close(self) -> None:
        """Release the physics client (safe to call twice)."""
        self.world.close()

    def __enter__(self) -> FlightSim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
