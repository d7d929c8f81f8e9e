"""Keyframe tracks at their ends and edges: explicit phantom keys, periodic loops, clamped times, result shapes,
per-vertex arrays, derivatives against finite differences, the taps counted, the in-between schedule, bad input."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import interp
from interp import Track, TrackError
from interp.testing import derivative_tolerance, keyframes, scale_of
from interp.testing import make_track as make


# ----------------------------------------------------------------------------- ends, clamping, shapes


@given(frames=keyframes(min_keys=2), method=st.sampled_from(["catmull-rom", "bspline", "kochanek-bartels", "catmull-rom-chordal"]))
def test_extrapolate_and_repeat_are_explicit_phantoms(frames, method):
    times, values = frames
    t = np.linspace(times[0], times[-1], 31)
    reflected = (2 * values[0] - values[1], 2 * values[-1] - values[-2])
    np.testing.assert_allclose(
        make(method, times, values, "extrapolate")(t), make(method, times, values, "explicit", phantoms=reflected)(t), atol=1e-12 * scale_of(values)
    )
    repeated = (values[0], values[-1])
    np.testing.assert_allclose(
        make(method, times, values, "repeat")(t), make(method, times, values, "explicit", phantoms=repeated)(t), atol=1e-12 * scale_of(values)
    )


def test_ends_change_only_the_end_intervals_of_catmull_rom():
    # The seed's explicit phantoms vs the others: the first and last in-betweens differ, the middle ones not.
    times = np.arange(5.0)
    values = np.sin(times + 0.4)[:, None]  # not odd about the first key: the reflected phantom is no true key
    schedule, is_key = interp.inbetween_times(times, 3)
    tracks = {
        "extrapolate": Track(times, values, "catmull-rom", "extrapolate"),
        "repeat": Track(times, values, "catmull-rom", "repeat"),
        "explicit": Track(times, values, "catmull-rom", "explicit", (np.sin([-1.0 + 0.4]), np.sin([5.0 + 0.4]))),
    }
    middle = (schedule > 1) & (schedule < 3)
    first = (schedule > 0) & (schedule < 1)
    for name in ("extrapolate", "repeat"):
        np.testing.assert_array_equal(tracks[name](schedule[middle]), tracks["explicit"](schedule[middle]))
        assert np.all(tracks[name](schedule[first]) != tracks["explicit"](schedule[first]))
    # With the true neighbours the end in-betweens are nearly as good as the middle ones.
    exact = np.sin(schedule + 0.4)[:, None]
    errors = {name: np.abs(track(schedule) - exact)[first].max() for name, track in tracks.items()}
    assert errors["explicit"] < errors["extrapolate"] and errors["explicit"] < errors["repeat"]


@given(frames=keyframes(min_keys=3), method=st.sampled_from(["catmull-rom", "bspline", "bspline-interp", "kochanek-bartels", "linear"]))
def test_periodic_tracks_close_the_loop(frames, method):
    times, values = frames
    values = values.copy()
    values[-1] = values[0]
    track = make(method, times, values, "periodic")
    period = times[-1] - times[0]
    t = np.linspace(times[0], times[-1], 17)
    np.testing.assert_allclose(track(t + period), track(t), atol=1e-9 * scale_of(values))
    np.testing.assert_allclose(track(t - 2 * period), track(t), atol=1e-9 * scale_of(values))
    if method != "linear":
        # The velocity at the seam is continuous: leaving the first key = arriving at the last.
        np.testing.assert_allclose(track.derivative(times[0]), track.derivative(times[-1]), atol=derivative_tolerance(times, values, 1))


@given(frames=keyframes(min_keys=2), method=st.sampled_from(interp.METHODS))
def test_times_outside_the_range_are_clamped(frames, method):
    times, values = frames
    track = make(method, times, values)
    outside = np.array([times[0] - 100.0, times[0] - 1e-9, times[-1] + 1e-9, times[-1] + 1e6])
    held = track(np.array([times[0], times[0], times[-1], times[-1]]))
    np.testing.assert_array_equal(track(outside), held)
    np.testing.assert_array_equal(track.derivative(outside), 0.0)


@given(frames=keyframes(min_keys=2, dims=1), method=st.sampled_from(interp.METHODS))
def test_result_shapes(frames, method):
    times, values = frames
    scalars = values[:, 0]
    track = make(method, times, scalars) if method != "clamped" else Track(times, scalars, "clamped", slopes=(0.0, 1.0))
    grid = np.linspace(times[0], times[-1], 12).reshape(3, 4)
    assert track(grid).shape == (3, 4)
    assert track(times[0]).shape == ()
    assert track.derivative(grid, 2).shape == (3, 4)


@pytest.mark.parametrize("method", interp.METHODS)
def test_vertex_arrays_equal_per_vertex_tracks(method):
    # (K, V, 3) tracks are evaluated as one table product; each vertex must match its own (K, 3) track.
    rng = np.random.default_rng(11)
    times = np.array([0.0, 0.7, 1.5, 3.0, 3.4])
    verts = rng.normal(size=(5, 40, 3))
    t = np.linspace(-0.5, 3.5, 25)
    slopes = (rng.normal(size=(40, 3)), rng.normal(size=(40, 3)))
    extra = {"slopes": slopes} if method == "clamped" else {}
    track = make(method, times, verts, **extra)
    result = track(t)
    velocity = track.derivative(t)
    assert result.shape == (25, 40, 3)
    for vertex in (0, 17, 39):
        per_extra = {"slopes": (slopes[0][vertex], slopes[1][vertex])} if method == "clamped" else {}
        single = make(method, times, verts[:, vertex], **per_extra)
        np.testing.assert_allclose(result[:, vertex], single(t), atol=1e-12)
        np.testing.assert_allclose(velocity[:, vertex], single.derivative(t), atol=1e-11)
    # One frame at a time (the experiment's use) takes the row-by-row sum, not the table product.
    for k in (0, 6, 12, 24):
        np.testing.assert_allclose(track(t[k : k + 1])[0], result[k], atol=1e-12)
        np.testing.assert_allclose(track.derivative(t[k]), velocity[k], atol=1e-11)


@given(frames=keyframes(min_keys=2), method=st.sampled_from([m for m in interp.METHODS if m != "step"]), u=st.floats(0.05, 0.95))
def test_derivatives_match_finite_differences(frames, method, u):
    times, values = frames
    track = make(method, times, values)
    step = 1e-5
    for i in range(len(times) - 1):
        t = times[i] + u * (times[i + 1] - times[i])
        central = (track(t + step) - track(t - step)) / (2 * step)
        second = (track(t + step) - 2 * track(t) + track(t - step)) / step**2
        scale = scale_of(values) / np.min(np.diff(times)) ** 2
        # Central differences: error ~ h^2 f''' / 6 plus rounding eps f / h (1e-11 / 1e-10 here).
        np.testing.assert_allclose(track.derivative(t), central, atol=1e-6 * scale)
        np.testing.assert_allclose(track.derivative(t, 2), second, atol=1e-3 * scale)


@given(frames=keyframes(min_keys=2), method=st.sampled_from(interp.METHODS), u=st.floats(0.01, 0.99))
def test_multiply_adds_counts_the_taps_used(frames, method, u):
    # The cost figure is the number of taps with a nonzero weight at a generic fraction.
    times, values = frames
    track = make(method, times, values)
    if method == "step":
        assert track.multiply_adds_per_value == 0
        return
    weights = track._weights(np.array([0]), np.array([u]), 0)
    assert np.count_nonzero(np.abs(weights) > 1e-12) == track.multiply_adds_per_value


# ----------------------------------------------------------------------------- in-between schedule


def test_seed_schedule():
    times, is_key = interp.inbetween_times([0.0, 1.0, 2.0], 3)
    assert times.shape == (9,) and is_key.sum() == 3 and (~is_key).sum() == 6
    np.testing.assert_allclose(times[~is_key], [0.25, 0.5, 0.75, 1.25, 1.5, 1.75])


@given(frames=keyframes(min_keys=1, max_keys=7), n=st.integers(0, 6))
def test_inbetween_schedule(frames, n):
    key_times, _ = frames
    times, is_key = interp.inbetween_times(key_times, n)
    assert times.shape == ((len(key_times) - 1) * (n + 1) + 1,)
    np.testing.assert_array_equal(times[is_key], key_times)  # keys exact, not recomputed
    assert np.all(np.diff(times) > 0)
    for i in range(len(key_times) - 1):
        inside = times[i * (n + 1) + 1 : (i + 1) * (n + 1)]
        q = np.arange(1, n + 1)
        # a few rounding steps of the times' own magnitude: a relative bound alone fails near t = 0
        ulp_scale = 4 * np.finfo(float).eps * np.max(np.abs(key_times))
        np.testing.assert_allclose(inside, key_times[i] + (key_times[i + 1] - key_times[i]) * q / (n + 1),
                                   rtol=1e-14, atol=ulp_scale)


# ----------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "arguments, match",
    [
        (dict(times=[0, 1, 1, 2], values=[0, 1, 2, 3]), r"times\[2\]"),
        (dict(times=[0, 2, 1], values=[0, 1, 2]), r"times\[2\] = 1.0"),
        (dict(times=[0, np.nan, 2], values=[0, 1, 2]), r"times\[1\]"),
        (dict(times=[0, 1, 2], values=[0, np.inf, 2]), r"values\[1\]"),
        (dict(times=[0, 1, 2], values=[[0, 1], [0, 1], [np.nan, 0]]), r"values\[2, 0\]"),
        (dict(times=[0, 1, 2], values=[0, 1]), r"values.*3 keys"),
        (dict(times=[0], values=[0]), r"at least 2 keys"),
        (dict(times=[0, 1], values=[0, 1], method="cubic"), r"method.*'cubic'"),
        (dict(times=[0, 1], values=[0, 1], ends="mirror"), r"ends.*'mirror'"),
        (dict(times=[0, 1], values=[0, 1], ends="explicit"), r"phantoms"),
        (dict(times=[0, 1], values=[0, 1], ends="explicit", phantoms=(0, np.nan)), r"phantoms\[1\]"),
        (dict(times=[0, 1], values=[[0, 1], [0, 1]], ends="explicit", phantoms=([0, 1, 2], [0, 1])), r"phantoms\[0\]"),
        (dict(times=[0, 1, 2], values=[0, 1, 2], ends="periodic"), r"values\[-1\]"),
        (dict(times=[0, 1], values=[0, 0], ends="periodic"), r"at least 3"),
        (dict(times=[0, 1, 2], values=[0, 1, 2], method="clamped"), r"slopes"),
        (dict(times=[0, 1, 2], values=[0, 1, 2], method="clamped", slopes=1.0), r"slopes.*pair"),
        (dict(times=[0, 1, 2], values=[0, 1, 2], method="clamped", slopes=(0, 1, 2)), r"slopes.*pair"),
        (dict(times=[0, 1, 2], values=[0, 1, 2], method="clamped", slopes=(0, np.inf)), r"slopes\[1\]"),
        (dict(times=[0, 1, 2], values=[0, 1, 2], method="natural", ends="repeat"), r"ends.*natural"),
        (dict(times=[0, 1, 2], values=[0, 1, 2], tension=0.5), r"tension"),
        (dict(times=[0, 1, 2], values=[0, 1, 2], method="kochanek-bartels", bias=[0, 1]), r"bias.*3"),
        (dict(times=[0, 1, 2], values=[0, 1, 2], method="kochanek-bartels", continuity=np.nan), r"continuity\[0\]"),
    ],
)
def test_bad_input_names_the_argument(arguments, match):
    with pytest.raises(TrackError, match=match):
        Track(**arguments)
    assert issubclass(TrackError, ValueError)


def test_bad_evaluation_input():
    track = Track([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    with pytest.raises(TrackError, match=r"t\[1\]"):
        track(np.array([0.5, np.nan]))
    with pytest.raises(TrackError, match="order"):
        track.derivative(0.5, order=4)
    with pytest.raises(TrackError, match=r"n:"):
        interp.inbetween_times([0, 1], -1)
    with pytest.raises(TrackError, match=r"times\[1\]"):
        interp.inbetween_times([0, 0], 2)
