"""Speed control: easing keeps the path and the ends; arc-length retiming gives constant speed."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import interp
from interp import ArcLength, SpeedError, Track

fractions = st.floats(0, 0.5)


@given(ease_in=fractions, ease_out=fractions)
def test_ease_in_out_is_a_monotone_c1_retiming(ease_in, ease_out):
    s = np.linspace(0, 1, 2001)
    d = interp.ease_in_out(s, ease_in, ease_out)
    assert d[0] == 0.0 and d[-1] == pytest.approx(1.0, abs=1e-15)
    assert np.all(np.diff(d) >= -1e-15)
    speed = np.diff(d) / np.diff(s)
    cruise = 2 / (2 - ease_in - ease_out)
    phases = [phase for phase in (ease_in, ease_out) if phase > 0]
    # C1: the speed never jumps, it changes by at most the largest acceleration (v / phase) per sample.
    # The bounds are multiplied through by the phase: v / phase overflows for the tiniest phases drawn.
    shortest = min(phases) if phases else 1.0
    acceleration_step = cruise * (s[1] - s[0]) if phases else 0.0
    assert np.max(np.abs(np.diff(speed))) * shortest <= acceleration_step * (1 + 1e-6) + 1e-9 * shortest
    # Eases from rest and to rest, cruises at v in between.
    if ease_in > 0:
        assert speed[0] * ease_in <= cruise * (s[1] - s[0]) + 1e-9 * ease_in
    if ease_out > 0:
        assert speed[-1] * ease_out <= cruise * (s[1] - s[0]) + 1e-9 * ease_out
    middle = (s[:-1] >= ease_in) & (s[1:] <= 1 - ease_out)
    np.testing.assert_allclose(speed[middle], cruise, rtol=1e-9)


def test_ease_without_phases_is_identity_and_bad_fractions_raise():
    s = np.linspace(0, 1, 11)
    np.testing.assert_allclose(interp.ease_in_out(s, 0, 0), s, atol=1e-15)
    with pytest.raises(SpeedError, match="ease_in"):
        interp.ease_in_out(s, -0.1, 0.2)
    with pytest.raises(SpeedError, match="at most 1"):
        interp.ease_in_out(s, 0.7, 0.6)
    with pytest.raises(SpeedError, match="stop"):
        interp.ease_times(s, 1.0, 1.0)


def test_eased_track_keeps_its_path_and_end_keys():
    times = np.array([0.0, 1.0, 2.0])
    values = np.array([[0.0, 0, 0], [1, 2, 0], [3, 1, 1]])
    track = Track(times, values, "catmull-rom")
    frames = np.linspace(0, 2, 9)
    eased = track(interp.ease_times(frames, 0.0, 2.0, 0.3, 0.3))
    np.testing.assert_array_equal(eased[[0, -1]], values[[0, -1]])
    # Eased points are points of the same path: each is the track at some time.
    dense = track(np.linspace(0, 2, 20001))
    distance = np.min(np.linalg.norm(eased[:, None] - dense[None], axis=-1), axis=1)
    assert distance.max() < 1e-3


@st.composite
def curves(draw):
    count = draw(st.integers(2, 6))
    steps = draw(st.lists(st.floats(0.3, 2.0), min_size=count - 1, max_size=count - 1))
    times = np.concatenate([[0.0], np.cumsum(steps)])
    points = np.array(draw(st.lists(st.floats(-5, 5), min_size=3 * count, max_size=3 * count))).reshape(count, 3)
    # G1 curves (the polyline's corners make any speed measured across them meaningless).
    method = draw(st.sampled_from(["catmull-rom", "natural", "bspline", "catmull-rom-centripetal"]))
    return Track(times, points, method)


@given(track=curves())
def test_arc_length_gives_constant_speed(track):
    chords = np.linalg.norm(np.diff(track.values, axis=0), axis=1)
    assume(np.min(chords) > 0.3)
    arc = ArcLength(track)
    # No near-cusps: where Q' almost vanishes the path turns within a radius below the test's step,
    # and chords there are short for geometric reasons, not because of the retiming.
    duration = track.times[-1] - track.times[0]
    assume(np.min(np.linalg.norm(track.derivative(np.linspace(*track.times[[0, -1]], 2001)), axis=-1)) > 0.05 * arc.total / duration)
    lengths = np.linspace(0.0, arc.total, 101)
    times = arc.time_at(lengths)
    assert np.all(np.diff(times) >= 0)
    np.testing.assert_allclose(arc.length_at(times), lengths, atol=1e-6 * arc.total)
    # The speed of s -> Q(t(s)), measured by differences over a short step: a chord is shorter than its
    # arc by step^2 curvature^2 / 24, so the step is kept under 1% of the tightest radius of curvature
    # (chord error < 5e-6); the positions' rounding (1e-16 x 5 / step) stays far below 1e-3 too.
    # Forward and backward: where the path doubles back on itself (P0 = P2) a chord straddling the turn
    # is short, and at most one of the two can straddle it.
    samples = np.linspace(*track.times[[0, -1]], 2001)
    velocity, acceleration = track.derivative(samples), track.derivative(samples, 2)
    curvature = np.linalg.norm(np.cross(velocity, acceleration), axis=-1) / np.linalg.norm(velocity, axis=-1) ** 3
    step = min(1e-4 * arc.total, 0.01 / np.max(curvature))
    inside = lengths[1:-1]
    here = arc(inside)
    forward = np.linalg.norm(arc(inside + step) - here, axis=-1) / step
    backward = np.linalg.norm(here - arc(inside - step), axis=-1) / step
    np.testing.assert_allclose(np.maximum(forward, backward), 1.0, atol=1e-3, err_msg=f"{track.times} {track.values.tolist()}")


def test_arc_length_of_a_known_curve():
    # A quarter circle by a clamped spline with the true end tangents: length pi/2 to O(h^4) (~1e-7).
    angles = np.linspace(0, np.pi / 2, 41)
    points = np.stack([np.cos(angles), np.sin(angles), 0 * angles], axis=1)
    track = Track(angles, points, "clamped", slopes=([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]))
    arc = ArcLength(track)
    assert arc.total == pytest.approx(np.pi / 2, rel=1e-6)
    # Equal lengths along a circle are equal angles.
    points = arc(np.linspace(0, arc.total, 11))
    np.testing.assert_allclose(np.arctan2(points[:, 1], points[:, 0]), np.linspace(0, np.pi / 2, 11), atol=1e-5)
    times = arc.constant_speed_times(5)
    assert times[0] == 0.0 and times[-1] == pytest.approx(np.pi / 2)


def test_arc_length_bad_input():
    scalar = Track([0.0, 1.0], [0.0, 1.0])
    with pytest.raises(SpeedError, match="value shape"):
        ArcLength(scalar)
    track = Track([0.0, 1.0], [[0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(SpeedError, match="pieces"):
        ArcLength(track, pieces=0)
    with pytest.raises(SpeedError, match="count"):
        ArcLength(track).constant_speed_times(1)
