"""Quaternions, slerp and squad: unit length, constant angular speed, shortest arc, smoothness."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import interp
from interp import QuaternionError, RotationTrack

components = st.floats(-1, 1, allow_nan=False)
quaternions = st.lists(components, min_size=4, max_size=4).map(np.array).filter(lambda q: np.linalg.norm(q) > 0.1)
vectors = st.lists(st.floats(-10, 10), min_size=3, max_size=3).map(np.array)


def reference_matrix(axis, angle):
    """Rodrigues' formula, written independently of the quaternion code."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    cross = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


@given(axis=vectors, angle=st.floats(-10, 10))
def test_axis_angle_matrix_is_rodrigues(axis, angle):
    assume(np.linalg.norm(axis) > 1e-3)
    q = interp.from_axis_angle(axis, angle)
    np.testing.assert_allclose(interp.to_matrix(q), reference_matrix(axis, angle), atol=1e-12)
    assert np.linalg.norm(q) == pytest.approx(1.0)


@given(a=quaternions, b=quaternions, v=vectors)
def test_product_composes_rotations(a, b, v):
    a, b = interp.normalize(a), interp.normalize(b)
    composed = interp.rotate(interp.multiply(a, b), v)
    np.testing.assert_allclose(composed, interp.rotate(a, interp.rotate(b, v)), atol=1e-11 * (1 + np.abs(v).max()))
    np.testing.assert_allclose(interp.multiply(a, interp.conjugate(a)), [1, 0, 0, 0], atol=1e-14)


@given(q=quaternions)
def test_log_exp_round_trip(q):
    q = interp.normalize(q)
    back = interp.rotations.exp(interp.rotations.log(q))
    # Same rotation (at w = -1 the axis of log is undefined and exp(log q) = -q, the same rotation).
    np.testing.assert_allclose(interp.to_matrix(back), interp.to_matrix(q), atol=1e-12)
    if q[0] > -0.9:
        np.testing.assert_allclose(back, q, atol=1e-10)


@given(q0=quaternions, q1=quaternions, t=st.lists(st.floats(0, 1), min_size=1, max_size=20).map(np.array))
def test_slerp_unit_length_and_constant_angular_speed(q0, q1, t):
    q0, q1 = interp.normalize(q0), interp.normalize(q1)
    total = interp.angle_between(q0, q1)
    path = interp.slerp(q0, q1, t)
    np.testing.assert_allclose(np.linalg.norm(path, axis=-1), 1.0, atol=1e-14)
    # Angle travelled is proportional to t: constant angular speed, the shorter way (total <= pi).
    np.testing.assert_allclose(interp.angle_between(q0, path), t * total, atol=1e-6)
    np.testing.assert_allclose(interp.angle_between(path, q1), (1 - t) * total, atol=1e-6)
    assert total <= np.pi + 1e-12


@given(q0=quaternions, q1=quaternions)
def test_slerp_shortest_arc_sign_fix(q0, q1):
    # q1 and -q1 are one rotation: slerp must take the same (short) path for both.  At q0 . q1 = 0 the
    # rotations are 180 degrees apart and both arcs are equally short: there is no shorter one to take.
    unit0, unit1 = (np.asarray(q, float) / np.linalg.norm(q) for q in (q0, q1))
    assume(abs(float(np.dot(unit0, unit1))) > 1e-6)
    t = np.linspace(0, 1, 9)
    a = interp.to_matrix(interp.slerp(q0, q1, t))
    b = interp.to_matrix(interp.slerp(q0, -np.asarray(q1), t))
    np.testing.assert_allclose(a, b, atol=1e-9)
    np.testing.assert_allclose(interp.to_matrix(interp.slerp(q0, q1, 1.0)), interp.to_matrix(q1), atol=1e-12)


def test_slerp_of_nearly_equal_quaternions_is_finite():
    q = interp.from_axis_angle([1, 2, 3], 0.7)
    nearby = interp.multiply(q, interp.from_axis_angle([0, 0, 1], 1e-12))
    out = interp.slerp(q, nearby, np.linspace(0, 1, 5))
    assert np.all(np.isfinite(out))
    np.testing.assert_allclose(out, np.broadcast_to(q, out.shape), atol=1e-11)


def test_zero_length_quaternion_names_its_index():
    with pytest.raises(QuaternionError, match=r"q1 has zero length"):
        interp.slerp([1, 0, 0, 0], [0, 0, 0, 0], 0.5)
    with pytest.raises(QuaternionError, match=r"quaternions\[2\]"):
        RotationTrack([0, 1, 2], [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0]])
    with pytest.raises(QuaternionError, match=r"axis\[1\] has zero length"):
        interp.from_axis_angle([[1, 0, 0], [0, 0, 0]], 0.5)
    with pytest.raises(QuaternionError, match=r"4 components"):
        interp.normalize([1, 0, 0])
    with pytest.raises(QuaternionError, match=r"method"):
        RotationTrack([0, 1], [[1, 0, 0, 0], [0, 1, 0, 0]], method="cubic")
    assert issubclass(QuaternionError, ValueError)


def angular_velocity(track, t, step=1e-6):
    """World angular velocity from a one-sided difference: 2 log(q(t + step) q(t)*) / step."""
    ahead = track(t + step) if step > 0 else track(t)
    behind = track(t) if step > 0 else track(t + step)
    relative = interp.multiply(ahead, interp.conjugate(behind))
    relative = relative * np.sign(relative[..., :1] + 1e-300)
    return 2 * interp.rotations.log(relative)[..., 1:] / abs(step)


@given(
    angles=st.lists(st.floats(-3, 3), min_size=3, max_size=7),
    axes=st.lists(vectors, min_size=7, max_size=7),
    method=st.sampled_from(["slerp", "squad"]),
)
def test_rotation_tracks_pass_through_keys(angles, axes, method):
    count = len(angles)
    assume(all(np.linalg.norm(a) > 0.1 for a in axes[:count]))
    keys = np.stack([interp.from_axis_angle(axes[i], angles[i]) for i in range(count)])
    track = RotationTrack(np.arange(count, dtype=float), keys, method)
    np.testing.assert_allclose(track.matrices(np.arange(count, dtype=float)), interp.to_matrix(keys), atol=1e-10)
    t = np.linspace(0, count - 1, 37)
    np.testing.assert_allclose(np.linalg.norm(track(t), axis=-1), 1.0, atol=1e-13)


def test_squad_is_c1_where_slerp_is_not():
    # Angular velocity measured on both sides of every interior key (uniform times).
    rng = np.random.default_rng(5)
    keys = interp.normalize(rng.normal(size=(6, 4)))
    times = np.arange(6.0)
    squad_track, slerp_track = RotationTrack(times, keys, "squad"), RotationTrack(times, keys, "slerp")
    for key in times[1:-1]:
        left = angular_velocity(squad_track, key - 1e-5, step=-1e-6)
        right = angular_velocity(squad_track, key + 1e-5, step=1e-6)
        # One-sided differences 1e-5 away: the velocity itself moves by ~1e-5 times the acceleration.
        np.testing.assert_allclose(left, right, atol=1e-3)
    jumps = [
        np.linalg.norm(angular_velocity(slerp_track, k + 1e-5, 1e-6) - angular_velocity(slerp_track, k - 1e-5, -1e-6))
        for k in times[1:-1]
    ]
    assert max(jumps) > 0.1


@given(rate=st.floats(-1.5, 1.5), axis=vectors)
def test_squad_reproduces_constant_rotation_about_an_axis(rate, axis):
    # Keys of a steady spin: squad's control points coincide with the keys and the spin stays steady.
    assume(np.linalg.norm(axis) > 1e-2)
    times = np.arange(5.0)
    track = RotationTrack(times, interp.from_axis_angle(axis, rate * times), "squad")
    t = np.linspace(0, 4, 33)
    np.testing.assert_allclose(track.matrices(t), np.stack([reference_matrix(axis, rate * x) for x in t]), atol=1e-9)


def test_rotation_track_over_parts_and_clamping():
    rng = np.random.default_rng(8)
    keys = interp.normalize(rng.normal(size=(4, 3, 4)))  # 4 keys, 3 parts
    track = RotationTrack([0.0, 1.0, 2.5, 3.0], keys)
    out = track(np.array([-1.0, 0.5, 3.0, 9.0]))
    assert out.shape == (4, 3, 4)
    for part in range(3):
        single = RotationTrack([0.0, 1.0, 2.5, 3.0], keys[:, part])
        np.testing.assert_allclose(out[:, part], single(np.array([-1.0, 0.5, 3.0, 9.0])), atol=1e-12)
    np.testing.assert_allclose(interp.to_matrix(out[0]), interp.to_matrix(keys[0]), atol=1e-12)
    assert track.matrices(np.zeros((2, 2))).shape == (2, 2, 3, 3, 3)
