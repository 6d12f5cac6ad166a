"""Lee, Leok & McClamroch's geometric tracking controller on SE(3), as RotorS implements it.

World frame z up. With position error ``e_p = p - p_d`` and velocity error ``e_v = v - v_d``, the
desired specific force is ``f = a_d + g e_3 - (k_p e_p + k_v e_v) / m`` (saturated as
``ControllerLimits`` documents). The desired body z axis is ``f / |f|``, the desired body x axis
follows the commanded yaw, and the collective thrust is ``m f . R e_3``. Attitude errors
``e_R = 1/2 vee(R_d^T R - R^T R_d)`` and ``e_W = W - R^T R_d W_d`` give the moments
``M = -k_R e_R - k_W e_W + W x J W - J (W^ R^T R_d W_d - R^T R_d dW_d)``, with the desired
rates ``W_d = (0, 0, yaw rate)`` and their derivative from the yaw feed-forward. Rotor speeds
follow from the pseudo-inverse of the allocation matrix. RotorS drops the gyroscopic term (its
``W x W`` is zero) and the feed-forward term; we keep both, as Lee et al.'s law has them. Both
vanish in hover, so hover and step responses are RotorS's. Beyond RotorS, an optional integral
action on the position error, ``- k_i int(e_p) / m`` in ``f``, with anti-windup (off by
default; see ``LeeController``): it integrates only near its setpoint or at rest.
"""

from __future__ import annotations

import math

import numpy as np

from uav_nav_env._jit import kernel
from uav_nav_env._validate import boolean, is_real, positive_number, scalar
from uav_nav_env.control.allocation import allocation_pseudo_inverse
from uav_nav_env.control.gains import ControllerLimits, LeeGains, gains_for
from uav_nav_env.geometry.rotations import rotation_matrix_kernel
from uav_nav_env.state import (
    SP_ACCELERATION,
    SP_ATTITUDE,
    SP_POSITION,
    SP_RATES,
    SP_THRUST,
    SP_VELOCITY,
    SP_YAW,
    SP_YAW_ACCELERATION,
    SP_YAW_RATE,
    ControlMode,
    RotorCommand,
    Setpoint,
    VehicleState,
)
from uav_nav_env.vehicle.params import GRAVITY, VehicleParams, get_vehicle

__all__ = ["LeeController"]

# Layout of the packed parameter vector the kernel reads.
_P_MASS = 0
_P_GRAVITY = 1
_P_INERTIA = 2
_P_KP = 5
_P_KV = 8
_P_KR = 11
_P_KW = 14
_P_TAN_TILT = 17
_P_FZ_MIN = 18
_P_F_MAX = 19
_P_EXY_MAX = 20
_P_EZ_MAX = 21
_P_MAX_SPEED = 22
_P_DRAG_LIN = 23
_P_DRAG_YAW = 24
_P_KI = 25
_P_I_MAX = 28
_P_DT = 31
_P_I_ON = 32
_P_I_BAND = 33
_P_I_SPEED = 34
_P_SIZE = 35

_POSITION = int(ControlMode.POSITION)
_VELOCITY = int(ControlMode.VELOCITY)
_ATTITUDE = int(ControlMode.ATTITUDE)
_RATE = int(ControlMode.RATE)


@kernel
def lee_kernel(
    mode: int,
    sp: np.ndarray,
    prm: np.ndarray,
    alloc: np.ndarray,
    out: np.ndarray,
    integral: np.ndarray,
    px: float,
    py: float,
    pz: float,
    vx: float,
    vy: float,
    vz: float,
    qx: float,
    qy: float,
    qz: float,
    qw: float,
    wx: float,
    wy: float,
    wz: float,
) -> tuple[float, float, float, float]:
    """One controller update; writes rotor speed references to ``out``.

    ``integral`` holds the integrated position error (m s), read and, in position mode with
    integral action on, advanced by the control period unless the command saturated, per part
    (horizontal, vertical) only while that part's position or velocity error is in its band.

    Returns (thrust N, Mx, My, Mz N m), the wrench the references were allocated for.
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation_matrix_kernel(qx, qy, qz, qw)

    wdx = 0.0
    wdy = 0.0
    wdz = 0.0
    adz = 0.0
    if mode == 0 or mode == 1:  # position or velocity
        m = prm[_P_MASS]
        ex = 0.0
        ey = 0.0
        ez = 0.0
        clipped = False
        if mode == 0:
            ex = px - sp[SP_POSITION]
            ey = py - sp[SP_POSITION + 1]
            ez = pz - sp[SP_POSITION + 2]
            exy = math.sqrt(ex * ex + ey * ey)
            if exy > prm[_P_EXY_MAX]:
                s = prm[_P_EXY_MAX] / exy
                ex *= s
                ey *= s
                clipped = True
            clipped = clipped or abs(ez) > prm[_P_EZ_MAX]
            ez = min(max(ez, -prm[_P_EZ_MAX]), prm[_P_EZ_MAX])
        evx = vx - sp[SP_VELOCITY]
        evy = vy - sp[SP_VELOCITY + 1]
        evz = vz - sp[SP_VELOCITY + 2]
        # Rotor drag feed-forward at the reference velocity, in the rotor plane (zero if off).
        vdx = sp[SP_VELOCITY]
        vdy = sp[SP_VELOCITY + 1]
        vdz = sp[SP_VELOCITY + 2]
        vd_axial = vdx * r02 + vdy * r12 + vdz * r22
        kd = prm[_P_DRAG_LIN] / m
        fx = kd * (vdx - vd_axial * r02)
        fy = kd * (vdy - vd_axial * r12)
        fz = kd * (vdz - vd_axial * r22)
        fx += sp[SP_ACCELERATION] - (prm[_P_KP] * ex + prm[_P_KV] * evx) / m
        fy += sp[SP_ACCELERATION + 1] - (prm[_P_KP + 1] * ey + prm[_P_KV + 1] * evy) / m
        fz += (
            sp[SP_ACCELERATION + 2]
            + prm[_P_GRAVITY]
            - (prm[_P_KP + 2] * ez + prm[_P_KV + 2] * evz) / m
        )
        integrate = mode == 0 and prm[_P_I_ON] != 0.0
        if integrate:
            # Integral action; position mode only (the integral holds in the other modes).
            fx -= prm[_P_KI] * integral[0] / m
            fy -= prm[_P_KI + 1] * integral[1] / m
            fz -= prm[_P_KI + 2] * integral[2] / m
            # Anti-windup, conditional integration: not while the position error is clipped.
            integrate = not clipped
        # Saturation: altitude first, then tilt and the remaining thrust budget.
        f_max = prm[_P_F_MAX]
        if integrate and not (prm[_P_FZ_MIN] <= fz <= f_max):
            integrate = False
        fz = min(max(fz, prm[_P_FZ_MIN]), f_max)
        fh_max = min(fz * prm[_P_TAN_TILT], math.sqrt(max(f_max * f_max - fz * fz, 0.0)))
        fh = math.sqrt(fx * fx + fy * fy)
        if fh > fh_max:
            s = fh_max / fh
            fx *= s
            fy *= s
            integrate = False
        if integrate:
            # ... nor while the thrust saturates; and per part (horizontal, vertical) only while
            # the vehicle is near its setpoint or settled: position error within the band, or
            # velocity error within the speed band. A vehicle chasing a waypoint ahead is
            # neither (its error is balanced by its speed), so it holds the integral; one
            # pushed off a held setpoint by a steady force comes to rest, and integrates.
            band = prm[_P_I_BAND]
            speed = prm[_P_I_SPEED]
            near_xy = ex * ex + ey * ey <= band * band or evx * evx + evy * evy <= speed * speed
            near_z = abs(ez) <= band or abs(evz) <= speed
            # The integral's force is clamped per axis.
            dt = prm[_P_DT]
            if near_xy:
                lim = prm[_P_I_MAX]
                integral[0] = min(max(integral[0] + ex * dt, -lim), lim)
                lim = prm[_P_I_MAX + 1]
                integral[1] = min(max(integral[1] + ey * dt, -lim), lim)
            if near_z:
                lim = prm[_P_I_MAX + 2]
                integral[2] = min(max(integral[2] + ez * dt, -lim), lim)
        fn = math.sqrt(fx * fx + fy * fy + fz * fz)
        b3x = fx / fn
        b3y = fy / fn
        b3z = fz / fn
        yaw = sp[SP_YAW]
        c1x = math.cos(yaw)
        c1y = math.sin(yaw)
        # b2 = b3 x b1c (b1c has no z component), normalised; b1 = b2 x b3.
        b2x = -b3z * c1y
        b2y = b3z * c1x
        b2z = b3x * c1y - b3y * c1x
        n2 = math.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
        b2x /= n2
        b2y /= n2
        b2z /= n2
        b1x = b2y * b3z - b2z * b3y
        b1y = b2z * b3x - b2x * b3z
        b1z = b2x * b3y - b2y * b3x
        d00, d10, d20 = b1x, b1y, b1z
        d01, d11, d21 = b2x, b2y, b2z
        d02, d12, d22 = b3x, b3y, b3z
        thrust = max(m * (fx * r02 + fy * r12 + fz * r22), 0.0)
        wdz = sp[SP_YAW_RATE]
        adz = sp[SP_YAW_ACCELERATION]
    elif mode == 2:  # attitude
        d00, d01, d02, d10, d11, d12, d20, d21, d22 = rotation_matrix_kernel(
            sp[SP_ATTITUDE], sp[SP_ATTITUDE + 1], sp[SP_ATTITUDE + 2], sp[SP_ATTITUDE + 3]
        )
        thrust = sp[SP_THRUST]
    else:  # rate
        d00 = d11 = d22 = 1.0
        d01 = d02 = d10 = d12 = d20 = d21 = 0.0
        thrust = sp[SP_THRUST]
        wdx = sp[SP_RATES]
        wdy = sp[SP_RATES + 1]
        wdz = sp[SP_RATES + 2]

    jx = prm[_P_INERTIA]
    jy = prm[_P_INERTIA + 1]
    jz = prm[_P_INERTIA + 2]
    # Gyroscopic term W x J W.
    gx = wy * jz * wz - wz * jy * wy
    gy = wz * jx * wx - wx * jz * wz
    gz = wx * jy * wy - wy * jx * wx
    if mode == 3:
        mx = -prm[_P_KW] * (wx - wdx) + gx
        my = -prm[_P_KW + 1] * (wy - wdy) + gy
        mz = -prm[_P_KW + 2] * (wz - wdz) + gz
        mz += prm[_P_DRAG_YAW] * wdz  # rotor drag at the commanded yaw rate, as below
    else:
        # E = R_d^T R; e_R = 1/2 vee(E - E^T); e_W = W - E^T W_d.
        e01 = d00 * r01 + d10 * r11 + d20 * r21
        e02 = d00 * r02 + d10 * r12 + d20 * r22
        e10 = d01 * r00 + d11 * r10 + d21 * r20
        e12 = d01 * r02 + d11 * r12 + d21 * r22
        e20 = d02 * r00 + d12 * r10 + d22 * r20
        e21 = d02 * r01 + d12 * r11 + d22 * r21
        erx = 0.5 * (e21 - e12)
        ery = 0.5 * (e02 - e20)
        erz = 0.5 * (e10 - e01)
        e00 = d00 * r00 + d10 * r10 + d20 * r20
        e11 = d01 * r01 + d11 * r11 + d21 * r21
        e22 = d02 * r02 + d12 * r12 + d22 * r22
        # Desired rates and their derivative seen in the body frame: a = E^T W_d, b = E^T dW_d.
        ax = e00 * wdx + e10 * wdy + e20 * wdz
        ay = e01 * wdx + e11 * wdy + e21 * wdz
        az = e02 * wdx + e12 * wdy + e22 * wdz
        bx = e20 * adz
        by = e21 * adz
        bz = e22 * adz
        ewx = wx - ax
        ewy = wy - ay
        ewz = wz - az
        # Lee's feed-forward -J (W x a - b); zero when the reference has no yaw motion.
        mx = -prm[_P_KR] * erx - prm[_P_KW] * ewx + gx - jx * ((wy * az - wz * ay) - bx)
        my = -prm[_P_KR + 1] * ery - prm[_P_KW + 1] * ewy + gy - jy * ((wz * ax - wx * az) - by)
        mz = -prm[_P_KR + 2] * erz - prm[_P_KW + 2] * ewz + gz - jz * ((wx * ay - wy * ax) - bz)
        mz += prm[_P_DRAG_YAW] * az  # rotor drag opposes yaw rotation (hubs move in-plane)

    w_max = prm[_P_MAX_SPEED]
    for i in range(out.shape[0]):
        w2 = alloc[i, 0] * mx + alloc[i, 1] * my + alloc[i, 2] * mz + alloc[i, 3] * thrust
        out[i] = min(math.sqrt(max(w2, 0.0)), w_max)
    return thrust, mx, my, mz


def _is_positive(value: object) -> bool:
    """Whether ``value`` is a positive finite real number (no string, no bool)."""
    try:
        return is_real(value) and math.isfinite(value) and value > 0  # type: ignore[arg-type,operator]
    except OverflowError:  # an int beyond a float's range
        return False


class LeeController:
    """Geometric SE(3) tracking controller for one vehicle.

    Args:
        vehicle: Vehicle parameters (mass, inertia, rotor geometry) or a preset name.
        gains: Controller gains; defaults to RotorS's gains for the preset.
        limits: Saturation limits; see ``ControllerLimits``.
        gravity: Gravity the controller compensates, m/s^2.
        rotor_drag_feedforward: Add the rotor drag that the reference motion will meet (at hover
            rotor speed) to the feed-forward: the in-plane drag force at the reference velocity
            and the yaw drag torque at the reference yaw rate. Beyond RotorS (which has no such
            term); it only acts while the reference moves, so hover and steps are unchanged.
        period: Control period, s: how far apart the updates are (the physics step times the
            control rate's divisor). Needed, and only read, with integral action; ``None`` or
            a positive number otherwise.

    Raises:
        ValueError: A value of the wrong kind (a string or a bool for a number, gains that
            are not ``LeeGains``), out of range, or a vehicle that cannot hover; the message
            names it.

    Integral action (``gains.integral`` above zero, off by default): the desired specific
    force gains ``-k_i integral / m`` with ``integral`` the position error summed over the
    updates times ``period``, in position mode only (the other modes neither add nor
    advance it). Anti-windup: the integral is clamped so that its force stays within
    ``limits.max_integral_accel`` times the mass per axis, and it is not advanced while the
    position error is clipped (a far setpoint) or the commanded force saturates (altitude,
    tilt or thrust budget). Nor is it advanced while the vehicle chases its setpoint: the
    horizontal part (x, y) integrates only while the horizontal position error is within
    ``limits.integral_error_band`` (0.5 m) or the horizontal velocity error within
    ``limits.integral_speed_band`` (0.5 m/s), the vertical part (z) likewise on its own
    errors; otherwise the integral holds its value (no leak, no reset). A vehicle chasing a
    waypoint set ahead of it (a proportional controller lags 0.84 m behind one moving at
    1 m/s) is outside both bands, so the integral does not wind up along the direction of
    travel and overshoot when the waypoint stops; one held off its setpoint by a steady force
    comes to rest, so it integrates however far off it is, and once within the band it
    integrates whatever the speed. ``reset()`` clears it. With it a steady disturbance, such
    as a steady wind's drag, leaves no steady-state position error; without it the vehicle
    sits off the setpoint by the disturbance force over the position gain.

    >>> from uav_nav_env.vehicle import FIREFLY
    >>> ctrl = LeeController(FIREFLY)
    >>> at_rest = VehicleState((0, 0, 2), (0, 0, 0), (0, 0, 0, 1), (0, 0, 0))
    >>> cmd = ctrl.compute(at_rest, Setpoint.hold_position((0, 0, 2)))
    >>> round(cmd.thrust / (FIREFLY.mass * 9.81), 6)
    1.0
    """

    def __init__(
        self,
        vehicle: VehicleParams | str,
        gains: LeeGains | None = None,
        limits: ControllerLimits | None = None,
        gravity: float = GRAVITY,
        rotor_drag_feedforward: bool = True,
        period: float | None = None,
    ) -> None:
        vehicle = get_vehicle(vehicle)
        if gains is not None and not isinstance(gains, LeeGains):
            raise ValueError(f"gains must be LeeGains or None (RotorS's), got {gains!r}")
        if limits is not None and not isinstance(limits, ControllerLimits):
            raise ValueError(f"limits must be ControllerLimits or None, got {limits!r}")
        gravity = scalar(gravity)
        if not _is_positive(gravity):
            raise ValueError(f"gravity must be a positive number of m/s^2, got {gravity!r}")
        period = scalar(period)
        if period is not None and not _is_positive(period):
            raise ValueError(
                f"period must be None or a positive number of seconds (the control period), "
                f"got {period!r}"
            )
        self.vehicle = vehicle
        self.gains = gains if gains is not None else gains_for(vehicle)
        self.limits = limits if limits is not None else ControllerLimits()
        self.gravity = positive_number("gravity", gravity)
        g, lim = self.gains, self.limits
        f_max = lim.thrust_margin * vehicle.max_thrust / vehicle.mass
        if f_max <= lim.min_vertical_accel or f_max <= self.gravity:
            raise ValueError(
                f"vehicle {vehicle.name!r} cannot hover: usable thrust gives {f_max:.2f} m/s^2, "
                f"gravity is {self.gravity} m/s^2"
            )
        prm = np.zeros(_P_SIZE)
        prm[_P_MASS] = vehicle.mass
        prm[_P_GRAVITY] = self.gravity
        prm[_P_INERTIA : _P_INERTIA + 3] = vehicle.inertia
        prm[_P_KP : _P_KP + 3] = g.position
        prm[_P_KV : _P_KV + 3] = g.velocity
        prm[_P_KR : _P_KR + 3] = g.attitude
        prm[_P_KW : _P_KW + 3] = g.angular_rate
        prm[_P_TAN_TILT] = math.tan(lim.max_tilt)
        prm[_P_FZ_MIN] = lim.min_vertical_accel
        prm[_P_F_MAX] = f_max
        prm[_P_EXY_MAX] = lim.max_speed_xy * min(g.velocity[:2]) / max(g.position[:2])
        prm[_P_EZ_MAX] = lim.max_speed_z * g.velocity[2] / g.position[2]
        prm[_P_MAX_SPEED] = vehicle.max_rotor_speed
        self.rotor_drag_feedforward = boolean("rotor_drag_feedforward", rotor_drag_feedforward)
        if self.rotor_drag_feedforward:
            w_hover = math.sqrt(vehicle.mass * self.gravity / vehicle.max_thrust) * (
                vehicle.max_rotor_speed
            )
            c_d = vehicle.rotor_drag_coefficient
            hub_r2 = float(np.sum(vehicle.rotor_positions[:, :2] ** 2))
            prm[_P_DRAG_LIN] = vehicle.num_rotors * w_hover * c_d
            prm[_P_DRAG_YAW] = w_hover * c_d * hub_r2
        self.period: float | None = None
        if g.has_integral:
            if period is None or not (math.isfinite(period) and period > 0):
                raise ValueError(
                    f"integral action needs the control period: period must be a positive "
                    f"number of seconds, got {period!r}"
                )
            self.period = float(period)
            prm[_P_KI : _P_KI + 3] = g.integral
            # The integral's force k_i * integral is at most mass * max_integral_accel.
            prm[_P_I_MAX : _P_I_MAX + 3] = [
                vehicle.mass * lim.max_integral_accel / k if k > 0 else 0.0 for k in g.integral
            ]
            prm[_P_DT] = self.period
            prm[_P_I_ON] = 1.0
            prm[_P_I_BAND] = lim.integral_error_band
            prm[_P_I_SPEED] = lim.integral_speed_band
        prm.setflags(write=False)
        self._params = prm
        self._integral = np.zeros(3)
        self._alloc = allocation_pseudo_inverse(vehicle)
        self._out = np.zeros(vehicle.num_rotors)

    @property
    def integral(self) -> tuple[float, float, float]:
        """The integrated position error, m s (zeros without integral action)."""
        i = self._integral
        return float(i[0]), float(i[1]), float(i[2])

    def reset(self) -> None:
        """Clear the controller's state (the integral action's integral)."""
        self._integral[:] = 0.0

    @property
    def rotor_speed_refs(self) -> np.ndarray:
        """The buffer ``update`` writes rotor speed references into (rad/s); read, don't keep."""
        return self._out

    def update(
        self,
        setpoint: Setpoint,
        position: tuple[float, float, float],
        velocity: tuple[float, float, float],
        orientation: tuple[float, float, float, float],
        body_rates: tuple[float, float, float],
    ) -> tuple[float, float, float, float]:
        """Hot-path update from plain tuples; references land in ``rotor_speed_refs``.

        Returns the (thrust, Mx, My, Mz) the references were allocated for.
        """
        p, v, q, w = position, velocity, orientation, body_rates
        return lee_kernel(
            int(setpoint.mode), setpoint.packed, self._params, self._alloc, self._out,
            self._integral, p[0], p[1], p[2], v[0], v[1], v[2], q[0], q[1], q[2], q[3], w[0],
            w[1], w[2],
        )  # fmt: skip

    def compute(self, state: VehicleState, setpoint: Setpoint) -> RotorCommand:
        """Rotor speed references for ``state`` to track ``setpoint``."""
        thrust, mx, my, mz = self.update(
            setpoint, state.position, state.velocity, state.orientation, state.body_rates
        )
        return RotorCommand(tuple(float(w) for w in self._out), float(thrust), (mx, my, mz))
