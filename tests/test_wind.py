"""Wind: drag on the air-relative velocity, the hover offset it leaves and the integral action
that removes it, Dryden statistics, gusts, bit-identity with the wind off, replay, bad input."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math

import gymnasium as gym
import numpy as np
import pytest
from bad_input import Bad, check

import uav_nav_env  # noqa: F401
from uav_nav_env.control import LeeController
from uav_nav_env.control.gains import gains_for
from uav_nav_env.flight import FlightSim
from uav_nav_env.sensors import RIG_PRESETS
from uav_nav_env.sensors.odometry import OdometryNoise
from uav_nav_env.sim.wind import Wind, WindConfig, dryden_scales
from uav_nav_env.state import Setpoint
from uav_nav_env.vehicle import AIRFRAME_DRAG, FIREFLY, GRAVITY, RotorModel, airframe_drag

HOVER = (0.0, 0.0, 2.0)
DT = 1.0 / 240.0
YAW_90 = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))


# -- drag, by hand --------------------------------------------------------------------------------


def test_airframe_drag_matches_a_hand_calculation():
    v = FIREFLY.with_changes(airframe_drag=(0.01, 0.02, 0.03))
    # Level: air (3, 0, 4) m/s, |v_a| = 5: F = -5 (0.01 * 3, 0, 0.03 * 4) = (-0.15, 0, -0.6) N.
    np.testing.assert_allclose(airframe_drag(v, (0, 0, 0, 1), (3.0, 0.0, 4.0)), (-0.15, 0, -0.6))
    # Yawed 90 deg, air (-5, 0, 0) m/s is (0, 5, 0) in the body: F = -5 (0, 0.02 * 5, 0) N.
    np.testing.assert_allclose(
        airframe_drag(v, YAW_90, (-5.0, 0.0, 0.0)), (0.0, -0.5, 0.0), atol=1e-15
    )
    assert airframe_drag(FIREFLY, YAW_90, (-5.0, 0.0, 0.0)) == (-0.0, -0.0, -0.0)


def test_rotor_drag_and_rolling_moment_match_a_hand_calculation():
    """At hover speed w, level and at rest in a 5 m/s wind along x (air velocity (-5, 0, 0)):
    rotor drag n w c_d 5 along +x, its moment about y at the hub height, and the rolling moment
    n w c_r 5 about +x (RotorS's sign: -w c_r v_perp)."""
    v = FIREFLY
    w = v.hover_rotor_speed
    rotors = RotorModel(v, DT)
    rotors.reset(w)
    fx, fy, fz, tx, ty, tz = rotors.wrench((0, 0, 0, 1), (-5.0, 0.0, 0.0), (0, 0, 0))
    drag = v.num_rotors * w * v.rotor_drag_coefficient * 5.0
    assert drag == pytest.approx(1.3248, abs=1e-4)  # N
    assert fx == pytest.approx(drag, rel=1e-12)
    assert fy == pytest.approx(0.0, abs=1e-12)
    assert fz == pytest.approx(v.mass * GRAVITY, rel=1e-12)
    assert ty == pytest.approx(v.rotor_height * drag, rel=1e-9)
    assert tx == pytest.approx(v.num_rotors * w * v.rolling_moment_coefficient * 5.0, rel=1e-6)
    assert tz == pytest.approx(0.0, abs=1e-12)


def _substep_forces(wind: dict | None, velocity: tuple[float, float, float]) -> list[float]:
    """The wrench the first substep applies, from a sim hovering with ``velocity``."""
    with FlightSim.hovering("firefly", HOVER, wind=wind) as sim:
        sim.world.set_pose(sim.uav.body, HOVER, velocity=velocity)
        applied: list[float] = []
        world = sim.world
        world.apply_body_wrench = lambda body, f, t: applied.extend([*f, *t])  # type: ignore[method-assign]
        sim.uav.act(Setpoint.hold_position(HOVER))
    return applied


def test_wind_acts_through_the_air_relative_velocity_only():
    """Moving at 2 m/s in a 2 m/s tailwind is calm air to the rotors and the airframe; the
    controller still sees the ground velocity (the same command as moving in calm air)."""
    drag = {"airframe_drag": list(AIRFRAME_DRAG["firefly"])}
    moving_in_tailwind = _substep_forces({"steady": [2, 0, 0], **drag}, (2.0, 0.0, 0.0))
    at_rest_in_calm = _substep_forces({**drag}, (0.0, 0.0, 0.0))
    moving_in_calm = _substep_forces({**drag}, (2.0, 0.0, 0.0))
    # The controller reacts to the ground velocity, so compare the drag-free parts: thrust
    # and moments come from the same command either way.
    assert moving_in_tailwind[2] == pytest.approx(moving_in_calm[2], rel=1e-12)
    assert moving_in_tailwind[0] == pytest.approx(at_rest_in_calm[0], abs=1e-12)
    assert moving_in_calm[0] < -0.5  # calm air at 2 m/s: the rotor drag is about -0.53 N


# -- hover in a steady wind -----------------------------------------------------------------------


def _predicted_offset(wind_speed: float) -> float:
    """The firefly's steady-state offset downwind, m, from the model, to first order.

    Horizontal balance: the controller's ``k_p e`` carries the drag ``D = n w_h c_d W`` (rotor)
    ``+ c_x W^2`` (airframe). The rotor drag acts at the hubs, ``h_r`` above the centre of
    gravity: its moment ``h_r D_rotor`` leaves an attitude error ``h_r D_rotor / k_R`` that
    tilts the thrust ``m g`` downwind, worth ``m g h_r D_rotor / k_R`` more force.
    """
    v, g = FIREFLY, gains_for(FIREFLY)
    rotor = v.num_rotors * v.hover_rotor_speed * v.rotor_drag_coefficient * wind_speed
    frame = AIRFRAME_DRAG["firefly"][0] * wind_speed**2
    tilt = v.mass * GRAVITY * v.rotor_height * rotor / g.attitude[1]
    return (rotor + frame + tilt) / g.position[0]


def _hover_in_wind(integral: float, duration: float) -> np.ndarray:
    gains = dataclasses.replace(gains_for(FIREFLY), integral=(integral,) * 3)
    wind = {"steady": [5.0, 0.0, 0.0], "airframe_drag": list(AIRFRAME_DRAG["firefly"])}
    with FlightSim.hovering("firefly", HOVER, gains=gains, wind=wind) as sim:
        log = sim.run(Setpoint.hold_position(HOVER), duration)
    return log.position - np.asarray(HOVER)


def test_steady_wind_leaves_the_offset_the_model_predicts():
    """5 m/s along x, no integral action: the firefly settles 0.295 m downwind (measured),
    against 0.298 m predicted (rotor drag 1.325 N, airframe 0.213 N, the hub moment's tilt
    0.251 N, over k_p = 6 N/m); the 1 % left is the tilt's second-order effects."""
    error = _hover_in_wind(0.0, 20.0)
    late = error[-5 * 240 :]  # the last 5 s
    predicted = _predicted_offset(5.0)
    assert predicted == pytest.approx(0.298, abs=0.001)
    assert np.ptp(late[:, 0]) < 1e-3  # settled
    assert late[-1, 0] == pytest.approx(predicted, rel=0.03)
    assert abs(late[-1, 1]) < 0.03 and abs(late[-1, 2]) < 0.03  # rolling moment, drag's lift


def test_integral_action_holds_the_setpoint_in_a_steady_wind():
    """With k_i = 2 N/(m s) the same wind's offset is gone: within 0.1 m of the setpoint from
    6 s on (measured: the last sample beyond 0.1 m is at 4.0 s), within 5 mm at 15 s."""
    error = np.linalg.norm(_hover_in_wind(2.0, 15.0), axis=1)
    assert error[: 2 * 240].max() > 0.2  # the wind blew it off first
    assert error[6 * 240 :].max() < 0.1
    assert error[-1] < 0.005


def test_integral_anti_windup_clamps_its_force():
    """Held 10 m away by a far setpoint, the integral does not wind up (the error is clipped),
    and its force never exceeds mass * max_integral_accel. At rest 1 m off a held setpoint
    (outside the 0.5 m band, but settled) it integrates."""
    gains = dataclasses.replace(gains_for(FIREFLY), integral=(2.0, 2.0, 2.0))
    controller = LeeController(FIREFLY, gains, period=DT)
    from uav_nav_env.state import VehicleState

    far = VehicleState((10.0, 0.0, 2.0), (0, 0, 0), (0, 0, 0, 1), (0, 0, 0))
    for _ in range(2400):
        controller.compute(far, Setpoint.hold_position(HOVER))
    assert controller.integral == (0.0, 0.0, 0.0)
    near = VehicleState((1.0, 0.0, 2.0), (0, 0, 0), (0, 0, 0, 1), (0, 0, 0))
    for _ in range(24000):  # 100 s at 1 m: 100 m s unclamped
        controller.compute(near, Setpoint.hold_position(HOVER))
    limit = FIREFLY.mass * controller.limits.max_integral_accel / 2.0
    assert controller.integral[0] == pytest.approx(limit)
    controller.reset()
    assert controller.integral == (0.0, 0.0, 0.0)


def test_integral_holds_while_chasing_a_waypoint_ahead():
    """Calm air, a waypoint that starts 1 m ahead and moves on at 1 m/s for 8 s, then stops.

    The vehicle chases it about 0.7 m behind at 1 m/s: its position error is never zero, but
    it is outside the 0.5 m band and the vehicle is not at rest, so the integral holds what it
    took at the start (about 0.35 m s, from rest) instead of winding up to its clamp (2.35 m s,
    which integrating throughout reached, overshooting the stopped waypoint by 0.70 m)."""
    gains = dataclasses.replace(gains_for(FIREFLY), integral=(2.0, 2.0, 2.0))
    with FlightSim.hovering("firefly", HOVER, gains=gains) as sim:
        controller = sim.uav.controller
        moving = []
        for k in range(8 * 240):
            sim.step(Setpoint.hold_position((1.0 + k * DT, 0.0, 2.0)))
            moving.append(controller.integral[0])
        lag = 1.0 + 8.0 - sim.world.pose(sim.uav.body)[0][0]
        x = []
        for _ in range(10 * 240):
            sim.step(Setpoint.hold_position((9.0, 0.0, 2.0)))
            x.append(sim.world.pose(sim.uav.body)[0][0])
        final = controller.integral
    limit = FIREFLY.mass * controller.limits.max_integral_accel / 2.0
    assert limit == pytest.approx(2.35, abs=0.01)
    assert max(abs(i) for i in moving) < 0.4  # a sixth of the clamp
    assert moving[-1] == moving[2 * 240]  # held, bit for bit, over the last 6 s of the chase
    assert 0.6 < lag < 0.8  # behind the waypoint as a proportional controller is (0.84 m)
    assert max(x) - 9.0 < 0.2  # overshoots the stopped waypoint by 0.15 m
    assert abs(x[-1] - 9.0) < 0.01 and max(abs(i) for i in final) < 0.05


def test_the_one_call_path_flies_the_controllers_own_integral_rule():
    """The sim's one-call kernel (ideal odometry) and the controller's own update give the same
    bits with integral action, in wind, on a moving then held waypoint (a stale compiled copy
    of the controller in the one-call kernel would not)."""

    class Plain(LeeController):  # not the library's own type: the sim calls update()
        pass

    gains = dataclasses.replace(gains_for(FIREFLY), integral=(2.0, 2.0, 2.0))
    wind = {"steady": [4.0, 2.0, 0.0]}
    runs = []
    for plain in (False, True):
        with FlightSim.hovering("firefly", HOVER, gains=gains, wind=wind) as sim:
            if plain:
                sim.uav.controller = Plain(sim.uav.controller.vehicle, gains, period=DT)
            for k in range(3 * 240):
                x = 1.0 + min(k * DT, 2.0)
                sim.step(Setpoint.hold_position((x, 0.0, 2.0)))
            runs.append((sim.world.pose(sim.uav.body)[0], sim.uav.controller.integral))
    assert runs[0] == runs[1]
    assert runs[0][1] != (0.0, 0.0, 0.0)


# -- turbulence and gusts -------------------------------------------------------------------------


def test_dryden_turbulence_has_the_intended_intensity_and_correlation():
    """W20 = 5 m/s at 2 m, air at 10 m/s past the vehicle: sigma_u = sigma_v = 0.988 m/s,
    sigma_w = 0.5 m/s, T_u = L_u / V = 1.54 s, T_w = 0.2 s. Over 2000 s at 240 Hz the
    estimates scatter by about 1.5 % (sigma_u) and 0.03 (its autocorrelation at T_u); the
    bands are about three times that."""
    config = WindConfig.of({"turbulence": {"w20": 5.0, "height": 2.0, "airspeed": 10.0}})
    assert config is not None
    wind = Wind(config, seed=7, dt=DT)
    sigma, length = dryden_scales(5.0, 2.0)
    assert sigma == pytest.approx((0.98755, 0.98755, 0.5), abs=1e-5)
    assert length == pytest.approx((15.41, 15.41, 2.0), abs=0.01)
    samples = wind.samples(2000 * 240)
    np.testing.assert_allclose(samples.std(axis=0), sigma, rtol=0.05)
    assert np.abs(samples.mean(axis=0)).max() < 0.1

    def autocorrelation(x: np.ndarray, lag_s: float) -> float:
        x = x - x.mean()
        k = round(lag_s / DT)
        return float(np.dot(x[:-k], x[k:]) / np.dot(x, x))

    t_u, t_v, t_w = wind.time_constants
    assert (t_u, t_w) == pytest.approx((1.541, 0.2), abs=1e-3)
    # u: first order, exp(-tau / T); v, w: (1 - tau / 2T) exp(-tau / T).
    for lag in (0.5, 1.0, 2.0):
        assert autocorrelation(samples[:, 0], lag * t_u) == pytest.approx(math.exp(-lag), abs=0.08)
        expected = (1 - lag / 2) * math.exp(-lag)
        assert autocorrelation(samples[:, 1], lag * t_v) == pytest.approx(expected, abs=0.08)
        assert autocorrelation(samples[:, 2], lag * t_w) == pytest.approx(expected, abs=0.03)


def test_block_and_step_sampling_give_the_same_bits():
    config = WindConfig.of({"steady": [2, -1, 0], "turbulence": {"w20": 3.0}})
    assert config is not None
    a = Wind(config, seed=1, dt=DT).samples(10_000)
    one = Wind(config, seed=1, dt=DT)
    b = np.array([one.sample() for _ in range(10_000)])
    assert a.tobytes() == b.tobytes()
    assert np.linalg.norm(a[0, :2]) > 0  # turbulent from the first sample (stationary start)


def test_gusts_are_one_minus_cosine_of_the_given_amplitude_and_length():
    config = WindConfig.of({"gusts": {"amplitude": 3.0, "duration": 2.0, "interval": 20.0}})
    assert config is not None
    speed = np.linalg.norm(Wind(config, seed=2, dt=DT).samples(600 * 240), axis=1)
    on = speed > 0
    starts = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    ends = np.flatnonzero(on[:-1] & ~on[1:]) + 1
    assert 20 <= len(starts) <= 45  # 30 expected in 600 s
    lengths = (ends - starts[: len(ends)]) * DT
    isolated = lengths < 2.0 + 2 * DT  # not overlapping another gust
    assert isolated.mean() > 0.8
    for s, e in zip(starts[: len(ends)][isolated], ends[isolated], strict=True):
        shape = speed[s:e]
        peak = int(np.argmax(shape))
        assert shape[peak] == pytest.approx(3.0, abs=1e-3)
        assert abs(peak * DT - 1.0) < 2 * DT  # the peak halfway through
        assert np.all(np.diff(shape[: peak + 1]) >= 0) and np.all(np.diff(shape[peak:]) <= 0)
        # 1 - cos: the mean speed over the gust is half the peak.
        assert shape.sum() * DT == pytest.approx(3.0 * 2.0 / 2, rel=0.01)
    # The same seed gives the same gusts.
    again = np.linalg.norm(Wind(config, seed=2, dt=DT).samples(600 * 240), axis=1)
    assert again.tobytes() == speed.tobytes()


# -- bits: wind off is the old flight; wind on replays --------------------------------------------


def _fly_hash(**kwargs: object) -> str:
    def ref(t: float) -> Setpoint:
        return Setpoint.hold_position((math.sin(t), 0.5 * t, 2.0), yaw=0.3 * t)

    with FlightSim("firefly", **kwargs) as sim:  # type: ignore[arg-type]
        log = sim.run(ref, duration=3.0)
    rows = np.concatenate([log.position, log.orientation, log.velocity, log.rotor_speeds], axis=1)
    return hashlib.sha256(rows.tobytes()).hexdigest()


def test_calm_air_and_no_integral_fly_the_same_bits_as_without_them():
    """The wind path with zero wind and zero drag, and a zero integral gain, change no bit."""
    plain = _fly_hash()
    assert _fly_hash(wind=None) == plain
    assert _fly_hash(wind={"airframe_drag": [0, 0, 0]}) == plain
    assert _fly_hash(gains=dataclasses.replace(gains_for(FIREFLY), integral=(0, 0, 0))) == plain
    assert _fly_hash(wind={"steady": [1, 0, 0]}) != plain


class _SameLee(LeeController):
    """The library's controller under another type: ``Multirotor.act`` calls step by step."""


@pytest.mark.parametrize("control_every", [1, 3])
def test_fused_substep_flies_wind_drag_and_integral_with_the_same_bits(control_every):
    wind = {"steady": [3, 1, 0], "gusts": {"amplitude": 2, "duration": 1, "interval": 1},
            "turbulence": {"w20": 4}, "seed": 5}  # fmt: skip
    gains = dataclasses.replace(gains_for(FIREFLY), integral=(2.0, 2.0, 2.0))
    logs = []
    for cls in (LeeController, _SameLee):
        with FlightSim.hovering(
            "firefly", HOVER, gains=gains, wind=wind, control_every=control_every
        ) as sim:
            sim.uav.controller = cls(sim.uav.vehicle, gains, period=DT * control_every)
            logs.append(sim.run(Setpoint.hold_position((1.0, 0.0, 2.0)), duration=3.0))
    np.testing.assert_array_equal(logs[0].position, logs[1].position)
    np.testing.assert_array_equal(logs[0].rotor_speeds, logs[1].rotor_speeds)


def _episode(env_id: str, seed: int | None = 3, options: dict | None = None, **kwargs: object):
    env = gym.make(env_id, **kwargs)
    try:
        obs, info = env.reset(seed=seed, options=options)
        scenario = info["scenario"]
        digest = hashlib.sha256(obs["state"].tobytes())
        rng = np.random.default_rng(0)
        for _ in range(20):
            obs, _, terminated, truncated, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
            digest.update(obs["state"].tobytes())
            if terminated or truncated:
                break
    finally:
        env.close()
    return digest.hexdigest(), scenario


WIND = {"steady": [3, 1, 0], "gusts": {"amplitude": 2, "duration": 2, "interval": 5},
        "turbulence": {"w20": 4}}  # fmt: skip
ENVS = ["UavRestrictedArea-v1", "UavStaticObstacles-v1", "UavDynamicObstacle-v1"]


@pytest.mark.parametrize("env_id", ENVS)
def test_env_wind_off_is_bit_identical_and_wind_on_replays(env_id):
    plain, scenario = _episode(env_id)
    assert "wind" not in scenario
    assert _episode(env_id, wind=None)[0] == plain
    assert _episode(env_id, integral_gain=0)[0] == plain
    windy, windy_scenario = _episode(env_id, wind=WIND)
    assert windy != plain
    assert _episode(env_id, wind=WIND)[0] == windy  # same seed, same episode
    recorded = windy_scenario["wind"]
    assert recorded["airframe_drag"] == list(AIRFRAME_DRAG["firefly"])
    assert isinstance(recorded["seed"], int)
    # The layout is the windless one: the wind's seed is drawn after everything else.
    assert {k: v for k, v in windy_scenario.items() if k != "wind"} == scenario
    # Replayed through JSON by an env made without wind: the same episode.
    replay = {"scenario": json.loads(json.dumps(windy_scenario))}
    assert _episode(env_id, seed=None, options=replay)[0] == windy
    other = _episode(env_id, seed=4, wind=WIND)[1]["wind"]["seed"]
    assert other != recorded["seed"]


def test_the_sensors_noise_and_the_vehicle_factors_are_the_same_with_and_without_wind():
    # The streams are drawn in a fixed order (odometry, depth, wind, factors): turning the
    # wind on changed the depth noise's seed and the randomised vehicle, as the wind's seed
    # was drawn before them.
    rig = [c.with_changes(noise_std=0.01) for c in RIG_PRESETS["front"]]
    common = {"case": "1.2", "rig": rig, "odometry_noise": OdometryNoise(position=0.01),
              "randomize": {"mass": 0.3}}  # fmt: skip
    scenarios = []
    for wind in (None, WIND):
        env = gym.make("UavRestrictedArea-v1", wind=wind, **common)
        try:
            scenarios.append(env.reset(seed=3)[1]["scenario"])
        finally:
            env.close()
    calm, windy = scenarios
    assert set(calm["sensor_seeds"]) == {"odometry", "depth"}
    assert windy["sensor_seeds"] == calm["sensor_seeds"]
    assert windy["vehicle"] == calm["vehicle"]
    assert calm["vehicle"]["mass"] != 1.0


def test_a_steady_wind_slower_than_the_filters_take_is_turbulent_at_their_slowest():
    slow = WindConfig.of({"steady": [1e-300, 0.0, 0.0], "turbulence": {"w20": 5.0}})
    assert slow.turbulence_airspeed == 0.1
    floor = WindConfig.of({"steady": [1e-300, 0.0, 0.0],
                           "turbulence": {"w20": 5.0, "airspeed": 0.1}})  # fmt: skip
    samples = Wind(slow, 3, DT).samples(240)
    assert np.isfinite(samples).all()
    np.testing.assert_array_equal(samples, Wind(floor, 3, DT).samples(240))


def test_hovering_starts_at_the_constructors_yaw():
    sim = FlightSim.hovering("firefly", HOVER, yaw=math.pi / 2)
    try:
        np.testing.assert_allclose(sim.uav.true_state().orientation, YAW_90, atol=1e-12)
        log = sim.run(Setpoint.hold_position(HOVER, yaw=math.pi / 2), duration=1.0)
        # Started at its heading, the hover holds still (turning 90 degrees it drifted).
        assert np.abs(log.position - np.array(HOVER)).max() < 0.01
        np.testing.assert_allclose(log.orientation[-1], YAW_90, atol=1e-3)
    finally:
        sim.close()


def test_env_integral_gain_changes_the_flight_and_is_on_the_controller():
    env = gym.make("UavRestrictedArea-v1", case="1.2", integral_gain=(2.0, 2.0, 1.0))
    try:
        env.reset(seed=0)
        controller = env.unwrapped.uav.controller  # type: ignore[attr-defined]
        assert controller.gains.integral == (2.0, 2.0, 1.0)
        assert controller.period == pytest.approx(DT)
        env.step(np.array([1.0, 0.0, 0.5], dtype=np.float32))
        assert controller.integral != (0.0, 0.0, 0.0)
    finally:
        env.close()


# -- bad input ------------------------------------------------------------------------------------

R = "UavRestrictedArea-v1"
ROWS = [
    Bad("wind-not-a-mapping", f"make({R!r}, wind=5)",
        r"wind must be None, a WindConfig or a mapping with keys \['steady', 'gusts'"),
    Bad("wind-unknown-key", f"make({R!r}, wind={{'stedy': [1, 0, 0]}})",
        r"unknown wind keys \['stedy'\]; allowed \['airframe_drag', 'gusts', 'seed'"),
    Bad("wind-steady-two", f"make({R!r}, wind={{'steady': [1, 0]}})",
        r"wind steady must be 3 numbers \(x, y, z\)"),
    Bad("wind-steady-string", f"make({R!r}, wind={{'steady': 'east'}})",
        r"wind steady must be 3 numbers \(x, y, z\), got 'east'"),
    Bad("wind-steady-nan", f"make({R!r}, wind={{'steady': [float('nan'), 0, 0]}})",
        r"wind steady must be finite"),
    Bad("wind-steady-gale", f"make({R!r}, wind={{'steady': [40, 0, 0]}})",
        r"wind steady must be at most 30 m/s, got \(40.0, 0.0, 0.0\)"),
    Bad("wind-steady-none", f"make({R!r}, wind={{'steady': None}})",
        r"wind steady must be 3 numbers \(x, y, z\), got None"),
    Bad("wind-gusts-missing", f"make({R!r}, wind={{'gusts': {{'amplitude': 2}}}})",
        r"wind gusts is missing \['duration', 'interval'\]"),
    Bad("wind-gusts-unknown",
        f"make({R!r}, wind={{'gusts': {{'amplitude': 2, 'duration': 1, 'interval': 5, 'x': 1}}}})",
        r"unknown wind gusts keys \['x'\]; allowed \['amplitude', 'duration', 'interval'\]"),
    Bad("wind-gusts-negative",
        f"make({R!r}, wind={{'gusts': {{'amplitude': -2, 'duration': 1, 'interval': 5}}}})",
        r"wind gusts amplitude must be a number in \(0, 30\] m/s, got -2"),
    Bad("wind-gusts-string-duration",
        f"make({R!r}, wind={{'gusts': {{'amplitude': 2, 'duration': '1', 'interval': 5}}}})",
        r"wind gusts duration must be a number in \(0, 60\] s, got '1'"),
    Bad("wind-gusts-not-mapping", f"make({R!r}, wind={{'gusts': 3}})",
        r"a wind gusts is a mapping, got int"),
    Bad("wind-turbulence-no-w20", f"make({R!r}, wind={{'turbulence': {{'height': 2}}}})",
        r"wind turbulence is missing \['w20'\]"),
    Bad("wind-turbulence-zero", f"make({R!r}, wind={{'turbulence': {{'w20': 0}}}})",
        r"wind turbulence w20 must be a number in \(0, 30\] m/s, got 0"),
    Bad("wind-turbulence-height",
        f"make({R!r}, wind={{'turbulence': {{'w20': 5, 'height': 0.5}}}})",
        r"wind turbulence height must be a number in \[1, 300\] m, got 0.5"),
    Bad("wind-turbulence-airspeed-bool",
        f"make({R!r}, wind={{'turbulence': {{'w20': 5, 'airspeed': True}}}})",
        r"wind turbulence airspeed must be a number in \[0.1, 50\] m/s, got True"),
    # Slower, the filters' time constants overflow their states (a reset raised
    # ZeroDivisionError deep in the filters' set-up).
    Bad("wind-turbulence-airspeed-tiny",
        f"make({R!r}, wind={{'turbulence': {{'w20': 5, 'airspeed': 1e-120}}}})",
        r"wind turbulence airspeed must be a number in \[0.1, 50\] m/s, got 1e-120"),
    Bad("wind-drag-negative", f"make({R!r}, wind={{'airframe_drag': [0.01, -0.01, 0]}})",
        r"wind airframe_drag must be 3 numbers in \[0, 1\] N/\(m/s\)\^2"),
    Bad("wind-seed-negative", f"make({R!r}, wind={{'seed': -1}})",
        r"wind seed must be an int >= 0, got -1"),
    Bad("wind-seed-float", f"make({R!r}, wind={{'seed': 1.5}})",
        r"wind seed must be an int >= 0, got 1.5"),
    Bad("wind-replayed-bad",
        f"env = gym.make({R!r})\n"
        "scenario = {'start': [0, 0, 0], 'target': [12, 0, 2], 'zones': [[4, 8, -3, 3]],\n"
        "            'wind': {'steady': [1, 0, 0], 'gust': {}}}\n"
        "env.reset(seed=0, options={'scenario': scenario})",
        r"options\['scenario'\]: unknown replayed scenario wind keys \['gust'\]"),
    Bad("wind-calm-mapping-works",
        f"env = gym.make({R!r}, case='1.2', wind={{}})\n"
        "obs, info = env.reset(seed=0)\n"
        "assert info['scenario']['wind']['steady'] == [0.0, 0.0, 0.0]\n"
        "env.close()", error=None),
    Bad("integral-negative", f"make({R!r}, integral_gain=-1)",
        r"integral_gain must be None, a number >= 0 or 3 numbers >= 0 \(x, y, z\), N/\(m s\), "
        r"got -1"),
    Bad("integral-string", f"make({R!r}, integral_gain='2')",
        r"integral_gain must be None, a number >= 0 or 3 numbers >= 0"),
    Bad("integral-two", f"make({R!r}, integral_gain=[1, 2])",
        r"integral_gain must be 3 numbers \(x, y, z\)"),
    Bad("integral-unstable", f"make({R!r}, integral_gain=20)",
        r"integral_gain x = 20 N/\(m s\) would make the position loop unstable: it must be "
        r"below position gain \* velocity gain / mass = 6 \* 4.7 / 1.56779 = 18"),
    Bad("integral-unstable-hummingbird", f"make({R!r}, vehicle='hummingbird', integral_gain=13)",
        r"= 4 \* 2.2 / 0.716 = 12.3 for the hummingbird"),
    Bad("controller-integral-no-period",
        "from uav_nav_env.control import LeeController\n"
        "from uav_nav_env.control.gains import LeeGains\n"
        "from uav_nav_env.vehicle import FIREFLY\n"
        "LeeController(FIREFLY, LeeGains((6,) * 3, (4.7,) * 3, (3, 3, 0.15), (0.52, 0.52, 0.18),"
        " (1, 1, 1)))",
        r"integral action needs the control period: period must be a positive number"),
    Bad("gains-integral-negative",
        "from uav_nav_env.control.gains import LeeGains\n"
        "LeeGains((6,) * 3, (4.7,) * 3, (3, 3, 0.15), (0.52, 0.52, 0.18), (1, -1, 1))",
        r"integral gains must be three numbers >= 0"),
    Bad("vehicle-airframe-drag-bad",
        "from uav_nav_env.vehicle import FIREFLY\nFIREFLY.with_changes(airframe_drag=(1, 2))",
        r"airframe_drag must be three finite numbers >= 0 \(body x, y, z\), N/\(m/s\)\^2"),
    Bad("multirotor-period-mismatch",
        "import dataclasses\n"
        "from uav_nav_env.control import LeeController\n"
        "from uav_nav_env.control.gains import gains_for\n"
        "from uav_nav_env.flight import Multirotor\n"
        "from uav_nav_env.sim import SimWorld\n"
        "from uav_nav_env.vehicle import FIREFLY\n"
        "g = dataclasses.replace(gains_for(FIREFLY), integral=(1, 1, 1))\n"
        "world = SimWorld()\n"
        "try:\n"
        "    c = LeeController(FIREFLY, g, period=0.01)\n"
        "    Multirotor(world, FIREFLY, (0, 0, 1), controller=c)\n"
        "finally:\n"
        "    world.close()",
        r"the controller's period \(0.01 s\) is not the control period here"),
]  # fmt: skip


@pytest.mark.parametrize("row", [row.param() for row in ROWS])
def test_bad_wind_input(row):
    check(row)
