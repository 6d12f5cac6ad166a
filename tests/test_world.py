"""The PyBullet world: bodies, wrench frames, contacts, resets that do not leak, closing,
copies and forks."""

import copy
import gc
import math
import multiprocessing
import pickle
import subprocess
import sys

import pybullet
import pytest

from uav_nav_env.sim import SimConfig, SimWorld
from uav_nav_env.sim import world as world_module
from uav_nav_env.vehicle import FIREFLY, HUMMINGBIRD


def test_multirotor_body_has_preset_mass_and_inertia():
    with SimWorld() as world:
        uav = world.add_multirotor(HUMMINGBIRD, (0, 0, 5))
        # Free fall for one second under gravity only: no Bullet damping.
        for _ in range(240):
            world.step()
        k = world.kinematics(uav)
        assert k.velocity[2] == pytest.approx(-9.81, rel=1e-9)
        # A body torque of 0.007 N m about x gives 1 rad/s^2 with Ixx = 0.007 kg m^2.
        world.set_pose(uav, (0, 0, 5))
        world.apply_body_wrench(uav, (0, 0, 0), (0.007, 0, 0))
        world.step()
        assert world.kinematics(uav).angular_velocity[0] == pytest.approx(1 / 240, rel=1e-6)


def test_body_frame_wrench_rotates_with_the_body():
    """A torque about body x on a body yawed 90 deg turns it about world y (PyBullet's
    LINK_FRAME handling of base torques was once inverted)."""
    yaw90 = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
    with SimWorld(SimConfig(gravity=0.0)) as world:
        uav = world.add_multirotor(FIREFLY, (0, 0, 3), yaw90)
        world.apply_body_wrench(uav, (1.0, 0, 0), (0.01, 0, 0))
        world.step()
        k = world.kinematics(uav)
    assert abs(k.angular_velocity[0]) < 1e-9 and k.angular_velocity[1] > 0
    assert abs(k.velocity[0]) < 1e-9 and k.velocity[1] == pytest.approx(1 / 240 / FIREFLY.mass)


def test_vehicle_rests_on_the_ground():
    with SimWorld() as world:
        uav = world.add_multirotor(FIREFLY, (0, 0, FIREFLY.rest_height))
        for _ in range(240):
            world.step()
        k = world.kinematics(uav)
        assert k.position[2] == pytest.approx(FIREFLY.rest_height, abs=0.005)
        assert world.ground_id in world.touching(uav)


def test_contact_with_static_box_and_cylinder():
    with SimWorld(SimConfig(gravity=0.0)) as world:
        uav = world.add_multirotor(FIREFLY, (0, 0, 2))
        box = world.add_box((0.5, 0, 2), (0.25, 0.25, 0.25))  # overlaps the 0.315 m footprint
        far = world.add_cylinder((5, 5, 1), 0.3, 2.0)
        world.step()
        touching = world.touching(uav)
        assert box in touching and far not in touching
        contact = next(c for c in world.contacts(uav) if c.other == box)
        assert contact.distance < 0


def test_reset_clears_bodies_and_clock():
    with SimWorld() as world:
        world.add_box((3, 0, 1), (1, 1, 1))
        world.step()
        world.reset()
        assert world.bodies == (world.ground_id,)
        assert world.time == 0.0


def test_close_twice_and_use_after_close():
    world = SimWorld()
    world.close()
    world.close()
    assert world.closed
    with pytest.raises(RuntimeError, match="closed"):
        world.step()


def test_close_never_raises(monkeypatch):
    """``close()`` also runs from ``__del__``: a failing disconnect is swallowed."""
    world = SimWorld()

    def refuse(**_):
        raise pybullet.error("Not connected to physics server.")

    monkeypatch.setattr(world_module.pb, "disconnect", refuse)
    world.close()
    assert world.closed
    world.close()


@pytest.mark.parametrize(
    "duplicate", [copy.copy, copy.deepcopy, pickle.dumps], ids=["copy", "deepcopy", "pickle"]
)
def test_a_world_refuses_to_be_copied_or_pickled(duplicate):
    with SimWorld() as world:
        with pytest.raises(TypeError, match=r"owns a live PyBullet client .* make a new SimWorld"):
            duplicate(world)
        world.step()  # untouched


def test_only_the_world_that_connected_disconnects():
    """An object that got a world's state behind the copy guard only forgets the client:
    closing or collecting it leaves the original's physics alone."""
    with SimWorld() as world:
        uav = world.add_multirotor(FIREFLY, (0, 0, 1))
        clone = object.__new__(SimWorld)
        clone.__dict__.update(world.__dict__)
        clone.close()
        assert clone.closed and not world.closed
        del clone
        gc.collect()
        world.step()
        assert world.kinematics(uav).velocity[2] == pytest.approx(-9.81 / 240)


def _close_inherited(world, client, answers):
    world.close()
    answers.put((world.closed, pybullet.getConnectionInfo(client)["isConnected"]))


def test_a_forked_child_closing_an_inherited_world_leaves_the_client_alone():
    """The child forgets the client it inherited rather than disconnecting it, and the
    parent's world goes on stepping."""
    fork = multiprocessing.get_context("fork")
    with SimWorld() as world:
        uav = world.add_multirotor(FIREFLY, (0, 0, 1))
        answers = fork.Queue()
        child = fork.Process(target=_close_inherited, args=(world, world._client, answers))
        child.start()
        closed, still_connected = answers.get(timeout=60)
        child.join(timeout=60)
        assert child.exitcode == 0
        assert closed and still_connected == 1
        for _ in range(24):
            world.step()
        assert world.kinematics(uav).velocity[2] == pytest.approx(-0.981, rel=1e-9)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda w: w.add_box((0, 0, 1), (1, 0, 1)), "half_extents must be positive"),
        (lambda w: w.add_box((0, math.nan, 1), (1, 1, 1)), "center must be 3 finite"),
        (lambda w: w.add_cylinder((0, 0, 1), -0.1, 1), "radius must be a positive"),
        (
            lambda w: w.add_box((0, 0, 1), (1, 1, 1), rgba=(2, 0, 0, 1)),
            r"rgba must be 4 numbers in \[0, 1\] .*got \(2, 0, 0, 1\)",
        ),
        (lambda w: w.add_sphere((0, 0, 1), 0.5, rgba=(0.5, 0.5, 0.5)), r"rgba must be 4 numbers"),
        (lambda w: w.add_multirotor(FIREFLY, (0, 0)), "position must be 3 finite"),
        (lambda w: w.kinematics(999), "no body with id 999"),
    ],
)
def test_bad_world_inputs(call, message):
    with SimWorld() as world, pytest.raises(ValueError, match=message):
        call(world)


def test_bad_config():
    with pytest.raises(ValueError, match="physics_hz"):
        SimConfig(physics_hz=0)
    with pytest.raises(ValueError, match="gravity"):
        SimConfig(gravity=-1)


_LEAK_PROBE = """
import numpy as np
from uav_nav_env.sim import SimWorld
from uav_nav_env.vehicle import FIREFLY

import psutil

def rss_mb():
    return psutil.Process().memory_info().rss / 1e6

world = SimWorld()
rng = np.random.default_rng(0)
marks = []
for i in range(1200):
    world.reset()
    uav = world.add_multirotor(FIREFLY, (0, 0, 1))
    for _ in range(6):
        world.add_box(rng.uniform(-5, 5, 3), rng.uniform(0.1, 1.0, 3))
    world.add_cylinder((1, 1, 1), 0.3, 2.0)
    for _ in range(2):
        world.step()
    if i in (200, 1199):
        marks.append(rss_mb())
world.close()
print(marks[1] - marks[0])
"""


def test_memory_is_flat_over_1000_resets():
    out = subprocess.run(
        [sys.executable, "-c", _LEAK_PROBE], capture_output=True, text=True, check=True
    )
    growth_mb = float(out.stdout.strip().splitlines()[-1])
    # Removing bodies one by one leaked ~28 kB per cycle (~28 MB here); resets must not.
    assert growth_mb < 3.0


def test_a_pose_read_twice_between_steps_is_read_once_and_moves_with_the_world():
    with SimWorld() as world:
        uav = world.add_multirotor(FIREFLY, (0.0, 0.0, 2.0))
        marker = world.add_decoration("sphere", (1.0, 0.0, 1.0), (1.0, 0.0, 0.0, 1.0))
        first = world.pose(uav)
        assert world.pose(uav) is first  # no second read before anything moves
        world.step()  # it falls
        after = world.pose(uav)
        assert after[0][2] < first[0][2]
        assert after == pybullet.getBasePositionAndOrientation(uav, physicsClientId=world._cid)
        world.set_pose(uav, (3.0, 4.0, 5.0))
        assert world.pose(uav)[0] == pytest.approx((3.0, 4.0, 5.0))
        world.move_decoration(marker, (2.0, 2.0, 2.0))
        assert world.pose(marker)[0] == pytest.approx((2.0, 2.0, 2.0))
        world.reset()
        again = world.add_multirotor(FIREFLY, (7.0, 0.0, 1.0))  # ids restart after a reset
        assert world.pose(again)[0] == pytest.approx((7.0, 0.0, 1.0))
    with pytest.raises(RuntimeError, match="closed"):
        world.pose(uav)
