"""The motion model: exact poses, the rolling direction, and the geometric error measures."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from raster.jeep import load_default_jeep
from tweenlab.motion import (WHEEL_PARTS, MotionError, Pose, RollingMotion, check_parts, pose_mesh, vertex_errors,
                             wheel_radius, wheel_radius_change_pct)


@pytest.fixture(scope="module")
def jeep():
    return load_default_jeep()


def wheel_vertices(mesh, verts_world, name="frw"):
    return verts_world[mesh.vertex_parts == mesh.part_index(name)]


def test_keys_are_the_seeds_motion():
    motion = RollingMotion()
    for key in range(4):
        pose = motion.pose(key)
        assert pose.translation == (0.0, 0.0, -2.0 * key)
        assert set(pose.part_angles_deg) == set(WHEEL_PARTS)
        assert all(angle == pytest.approx(-30.0 * key) for angle in pose.part_angles_deg.values())


def test_wheels_roll_the_way_the_jeep_moves(jeep):
    """Forward is -z; relative to its axle, a rolling wheel's top moves forward and its bottom backward."""
    motion = RollingMotion()
    small = 0.01
    before, after = pose_mesh(jeep, motion.pose(0.0)), pose_mesh(jeep, motion.pose(small))
    assert after[:, 2].mean() < before[:, 2].mean()  # the whole jeep moved towards -z
    for name in WHEEL_PARTS:
        wheel0, wheel1 = wheel_vertices(jeep, before, name), wheel_vertices(jeep, after, name)
        axle0, axle1 = wheel0.mean(axis=0), wheel1.mean(axis=0)
        top, bottom = np.argmax(wheel0[:, 1]), np.argmin(wheel0[:, 1])
        relative = (wheel1 - axle1) - (wheel0 - axle0)
        assert relative[top, 2] < 0, f"{name}: the top of the wheel must move forward (-z)"
        assert relative[bottom, 2] > 0, f"{name}: the bottom of the wheel must move backward (+z)"


def test_pose_parameters_round_trip():
    pose = Pose((1.0, -2.0, 3.5), {"frw": 10.0, "rlw": -7.25})
    names = ("frw", "rrw", "rlw")
    vector = pose.parameters(names)
    assert vector.tolist() == [1.0, -2.0, 3.5, 10.0, 0.0, -7.25]
    again = Pose.from_parameters(vector, names)
    assert again.translation == pose.translation
    assert again.part_angles_deg == {"frw": 10.0, "rrw": 0.0, "rlw": -7.25}
    with pytest.raises(MotionError, match="shape"):
        Pose.from_parameters(vector[:-1], names)


def test_check_parts_names_the_missing_part_and_the_model(jeep):
    check_parts(jeep, WHEEL_PARTS)
    with pytest.raises(MotionError, match=r"spare.*frw"):
        check_parts(jeep, ("frw", "spare"))


def test_motion_rejects_non_finite_parameters():
    with pytest.raises(MotionError, match="angle"):
        RollingMotion(angle_deg=float("nan"))


def test_vertex_errors():
    exact = np.zeros((4, 3))
    moved = exact.copy()
    moved[0] = (3.0, 4.0, 0.0)  # one vertex 5 units away
    maximum, rms = vertex_errors(moved, exact)
    assert maximum == 5.0
    assert rms == pytest.approx(np.sqrt(25.0 / 4.0))
    assert vertex_errors(exact, exact) == (0.0, 0.0)


def test_wheel_radius_ignores_rotation_and_translation(jeep):
    """Turning or moving a wheel rigidly keeps its radius (to rounding)."""
    rest = pose_mesh(jeep, Pose())
    turned = pose_mesh(jeep, Pose((3.0, 1.0, -7.0), {"frw": 77.0}))
    assert wheel_radius(turned, jeep, "frw") == pytest.approx(wheel_radius(rest, jeep, "frw"), rel=1e-12)
    assert wheel_radius_change_pct(turned, rest, jeep, ("frw",)) == pytest.approx(0.0, abs=1e-9)


@given(st.floats(0.5, 1.5))
def test_wheel_radius_change_measures_a_scaling(jeep, scale):
    """A blend of rotations is a scaled rotation about the axle: scaling a wheel by s reads as 100 (s - 1) %."""
    mesh = jeep
    rest = pose_mesh(mesh, Pose())
    scaled = rest.copy()
    members = mesh.vertex_parts == mesh.part_index("rrw")
    centre = rest[members].mean(axis=0)
    scaled[members, 1:] = centre[1:] + scale * (rest[members, 1:] - centre[1:])
    assert wheel_radius_change_pct(scaled, rest, mesh, ("rrw",)) == pytest.approx(100.0 * (scale - 1.0), abs=1e-9)
