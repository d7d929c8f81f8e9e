"""Keyframe tracks: keys passed, the seed's formulas, continuity measured, invariances, scipy as an oracle (the ends,
shapes, schedule and bad input are in test_interp_track_ends.py)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import interp
from interp import Track, TrackError
from interp.testing import INTERPOLATING_METHODS, derivative_tolerance, jumps, keyframes, scale_of
from interp.testing import make_track as make

CUBIC = ["catmull-rom", "bspline", "bspline-interp", "natural", "clamped", "kochanek-bartels"]
C2 = ["bspline", "bspline-interp", "natural", "clamped"]
SEED_CATMULL_ROM = 0.5 * np.array([[0, 2, 0, 0], [-1, 0, 1, 0], [2, -5, 4, -1], [-1, 3, -3, 1]], dtype=float)
SEED_BSPLINE = np.array([[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 0, 3, 0], [1, 4, 1, 0]], dtype=float) / 6.0


def seed_catmull_rom(points, u):
    """The seed's formula, written out: 1/2 [1 u u^2 u^3] M [Q_{i-1} Q_i Q_{i+1} Q_{i+2}]^T."""
    return np.array([1, u, u**2, u**3]) @ SEED_CATMULL_ROM @ points


def seed_bspline(points, u):
    """The seed's formula: 1/6 [u^3 u^2 u 1] M [P_{i-1} P_i P_{i+1} P_{i+2}]^T."""
    return np.array([u**3, u**2, u, 1]) @ SEED_BSPLINE @ points


# ----------------------------------------------------------------------------- keys, seed formulas


@given(frames=keyframes())
def test_interpolating_methods_pass_through_keys(frames):
    times, values = frames
    for method in INTERPOLATING_METHODS:
        track = make(method, times, values)
        # At a key the weights are exactly (1, 0, 0, 0); only the prefiltered B-spline rounds.
        tolerance = 1e-12 * scale_of(values) if method == "bspline-interp" else 0.0
        np.testing.assert_allclose(track(times), values, rtol=0, atol=tolerance, err_msg=method)


@given(frames=keyframes(min_keys=3, uniform=True), ends=st.sampled_from(["extrapolate", "repeat"]))
def test_bspline_gives_the_seed_average_at_keys(frames, ends):
    # Uniform times, as in the seed (on non-uniform knots the three weights depend on the intervals).
    times, values = frames
    track = Track(times, values, "bspline", ends)
    before, after = track.phantoms
    points = np.concatenate([before[None], values, after[None]])
    expected = (points[:-2] + 4 * points[1:-1] + points[2:]) / 6
    np.testing.assert_allclose(track(times), expected, atol=1e-12 * scale_of(points))


@given(frames=keyframes(min_keys=2, uniform=True), u=st.floats(0, 1))
def test_uniform_tracks_follow_the_seed_matrices(frames, u):
    times, values = frames
    step = times[1] - times[0]
    rng = np.random.default_rng(0)
    phantoms = (rng.normal(size=3), rng.normal(size=3))
    points = np.concatenate([phantoms[0][None], values, phantoms[1][None]])
    catmull_rom = Track(times, values, "catmull-rom", "explicit", phantoms)
    bspline = Track(times, values, "bspline", "explicit", phantoms)
    for i in range(len(times) - 1):
        t = min(times[i] + u * step, times[-1])
        local_u = (t - times[i]) / step
        tolerance = 1e-12 * scale_of(points)
        np.testing.assert_allclose(catmull_rom(t), seed_catmull_rom(points[i : i + 4], local_u), atol=tolerance)
        np.testing.assert_allclose(bspline(t), seed_bspline(points[i : i + 4], local_u), atol=tolerance)


@given(values=st.lists(st.floats(-10, 10), min_size=2, max_size=9).map(np.array), t=st.floats(0, 8))
def test_catmull_rom_on_integer_times_is_keys_convolution(values, t):
    # One kernel for time and space: the track is sum_k Q[k] w(t - k) over the phantom-extended keys.
    count = values.shape[0]
    t = min(t, count - 1)
    track = Track(np.arange(count, dtype=float), values, "catmull-rom")
    assert track.kernel is not None and track.kernel.name == "catmull-rom"
    extended = np.concatenate([[2 * values[0] - values[1]], values, [2 * values[-1] - values[-2]]])
    positions = np.arange(-1, count + 1)
    keys = interp.kernel("keys", a=-0.5)
    convolution = np.sum(extended * keys(t - positions))
    assert track(t) == pytest.approx(convolution, abs=1e-12 * scale_of(extended))


@given(
    values=st.lists(st.floats(-10, 10), min_size=2, max_size=9).map(np.array),
    t=st.floats(0, 8),
    a=st.floats(-3, 0),
)
def test_any_keys_kernel_is_a_track_method(values, t, a):
    # A Kernel object can be the method itself: the track is the kernel's convolution of the keys.
    count = values.shape[0]
    t = min(t, count - 1)
    keys = interp.kernel("keys", a=a)
    track = Track(np.arange(count, dtype=float), values, keys)
    assert track.kernel is keys
    extended = np.concatenate([[2 * values[0] - values[1]], values, [2 * values[-1] - values[-2]]])
    assert track(t) == pytest.approx(np.sum(extended * keys(t - np.arange(-1, count + 1))), abs=1e-12 * scale_of(extended))
    np.testing.assert_allclose(track(np.arange(count, dtype=float)), values, atol=1e-12 * scale_of(values))


def test_kernels_a_track_cannot_use():
    times, values = np.arange(5.0), np.arange(5.0) ** 2
    for name, match in (("nearest", "not a cubic polynomial"), ("lanczos3", "not a piecewise cubic")):
        with pytest.raises(TrackError, match=match):
            Track(times, values, interp.kernel(name))
    with pytest.raises(TrackError, match="not uniform"):
        Track(times**1.5, values, interp.kernel("keys", a=-0.75))
    # A kernel that names a method is that method, on any times.
    assert Track(times**1.5, values, interp.kernel("catmull-rom")).method == "catmull-rom"


@pytest.mark.parametrize("method", ["catmull-rom", "bspline", "bspline-interp"])
@pytest.mark.parametrize("ends", interp.ENDS)
def test_uniform_kernel_path_equals_general_path(method, ends):
    # The fast kernel form and the Hermite / Cox-de Boor forms describe the same curve on uniform times.
    rng = np.random.default_rng(7)
    times = 0.5 + 0.75 * np.arange(7)
    values = rng.normal(size=(7, 2))
    if ends == "periodic":
        values[-1] = values[0]
    phantoms = (rng.normal(size=2), rng.normal(size=2)) if ends == "explicit" else None
    kernel_track = Track(times, values, method, ends, phantoms)
    general_track = Track(times, values, method, ends, phantoms, _kernel_path=False)
    assert kernel_track.kernel is not None and general_track.kernel is None
    t = np.linspace(times[0] - 1, times[-1] + 1, 97)
    for order in (0, 1, 2):
        evaluate = (lambda track: track(t)) if order == 0 else (lambda track: track.derivative(t, order))
        np.testing.assert_allclose(evaluate(kernel_track), evaluate(general_track), atol=1e-11, err_msg=f"order {order}")


# ----------------------------------------------------------------------------- continuity


@given(frames=keyframes(min_keys=3))
def test_linear_is_c0_with_velocity_jump_equal_to_slope_change(frames):
    times, values = frames
    track = Track(times, values, "linear")
    assert jumps(track, 0) <= 1e-12 * scale_of(values)
    slopes = np.diff(values, axis=0) / np.diff(times)[:, None]
    for key in range(1, len(times) - 1):
        left, right = track.one_sided_derivatives(key, 1)
        np.testing.assert_allclose(right - left, slopes[key] - slopes[key - 1], atol=derivative_tolerance(times, values, 1))


@given(frames=keyframes(min_keys=3), tension=st.floats(-1, 1), bias=st.floats(-1, 1))
def test_catmull_rom_and_kochanek_bartels_are_c1(frames, tension, bias):
    times, values = frames
    for track in (Track(times, values, "catmull-rom"), Track(times, values, "kochanek-bartels", tension=tension, bias=bias)):
        assert jumps(track, 0) <= 1e-12 * scale_of(values)
        assert jumps(track, 1) <= derivative_tolerance(times, values, 1), track.method


def test_kochanek_bartels_continuity_breaks_c1():
    # The C1 measurement above can fail: c != 0 gives corners at the keys.
    times, values = np.arange(4.0), np.array([[0.0, 0], [1, 2], [3, 1], [4, 4]])
    track = Track(times, values, "kochanek-bartels", continuity=-0.8)
    assert jumps(track, 1) > 0.1


@given(frames=keyframes(min_keys=3))
def test_c2_methods_are_c2(frames):
    times, values = frames
    for method in C2:
        track = make(method, times, values)
        assert jumps(track, 1) <= derivative_tolerance(times, values, 1), method
        assert jumps(track, 2) <= derivative_tolerance(times, values, 2), method


@given(frames=keyframes(min_keys=4))
def test_catmull_rom_is_generally_not_c2(frames):
    # Separates C1 from C2: a random Catmull-Rom track has an acceleration jump somewhere.
    times, values = frames
    assume(np.ptp(values) > 1.0)
    track = Track(times, values, "catmull-rom")
    second_differences = np.diff(values, 3, axis=0)
    assume(np.max(np.abs(second_differences)) > 1.0)
    assert jumps(track, 2) > derivative_tolerance(times, values, 2)


@given(frames=keyframes(min_keys=3), method=st.sampled_from(["catmull-rom-centripetal", "catmull-rom-chordal"]))
def test_centripetal_and_chordal_are_g1_in_space(frames, method):
    times, values = frames
    chords = np.linalg.norm(np.diff(values, axis=0), axis=1)
    assume(np.min(chords) > 0.1)
    track = Track(times, values, method)
    for key in range(1, len(times) - 1):
        left, right = track.one_sided_derivatives(key, 1)
        if np.linalg.norm(left) < 1e-9 or np.linalg.norm(right) < 1e-9:
            continue
        # The tangent direction is continuous (G1), its length need not be.
        cosine = left @ right / (np.linalg.norm(left) * np.linalg.norm(right))
        assert cosine == pytest.approx(1.0, abs=1e-9)


@given(frames=keyframes(min_keys=2, uniform=False))
def test_centripetal_shape_ignores_key_times(frames):
    # Only distances between keys set the centripetal curve: retiming the keys keeps the path.
    times, values = frames
    fractions = np.linspace(0, 1, 11)
    uniform = np.arange(len(times), dtype=float)
    path_times = (times[:-1, None] + np.diff(times)[:, None] * fractions).ravel()
    path_uniform = (uniform[:-1, None] + fractions).ravel()
    a = Track(times, values, "catmull-rom-centripetal")(path_times)
    b = Track(uniform, values, "catmull-rom-centripetal")(path_uniform)
    np.testing.assert_allclose(a, b, atol=1e-10 * scale_of(values))


def test_centripetal_avoids_the_uniform_cusp():
    # Keys where uniform Catmull-Rom overshoots into a loop; centripetal stays within the keys' hull in x.
    values = np.array([[0.0, 0.0], [1.0, 1.0], [1.1, 1.0], [2.1, 0.0]])
    times = np.arange(4.0)
    t = np.linspace(1, 2, 201)
    uniform = Track(times, values, "catmull-rom")(t)
    centripetal = Track(times, values, "catmull-rom-centripetal")(t)
    # x must go from 1 to 1.1; a loop makes it go backwards.
    assert np.any(np.diff(uniform[:, 0]) < -1e-9) or uniform[:, 1].max() > 1.0 + 1e-3
    assert np.all(np.diff(centripetal[:, 0]) > -1e-12)


# ----------------------------------------------------------------------------- invariances


@given(frames=keyframes(min_keys=3), method=st.sampled_from(CUBIC + ["linear", "step"]), seed=st.integers(0, 2**16))
def test_affine_invariance(frames, method, seed):
    times, values = frames
    rng = np.random.default_rng(seed)
    matrix = rng.normal(size=(3, 3))
    offset = rng.normal(size=3) * 5
    slopes = (rng.normal(size=3), rng.normal(size=3))
    extra = {"slopes": slopes} if method == "clamped" else {}
    moved_extra = {"slopes": (slopes[0] @ matrix.T, slopes[1] @ matrix.T)} if method == "clamped" else {}
    t = np.linspace(times[0], times[-1], 23)
    track = make(method, times, values, **extra)
    moved = make(method, times, values @ matrix.T + offset, **moved_extra)
    tolerance = 1e-9 * scale_of(values) * (1 + np.abs(matrix).sum() + np.abs(offset).sum())
    np.testing.assert_allclose(moved(t), track(t) @ matrix.T + offset, atol=tolerance)


@given(frames=keyframes(min_keys=2), seed=st.integers(0, 2**16))
def test_centripetal_invariant_under_similarity(frames, seed):
    times, values = frames
    rng = np.random.default_rng(seed)
    rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    scale = rng.uniform(0.5, 2.0)
    offset = rng.normal(size=3)
    t = np.linspace(times[0], times[-1], 19)
    track = Track(times, values, "catmull-rom-centripetal")
    moved = Track(times, scale * values @ rotation.T + offset, "catmull-rom-centripetal")
    np.testing.assert_allclose(moved(t), scale * track(t) @ rotation.T + offset, atol=1e-9 * scale_of(values) * 4)


@given(frames=keyframes(), constant=st.floats(-10, 10))
def test_constants_stay_constant(frames, constant):
    times, _ = frames
    values = np.full((len(times), 3), constant)
    t = np.linspace(times[0] - 1, times[-1] + 1, 31)
    for method in interp.METHODS:
        extra = {"slopes": (np.zeros(3), np.zeros(3))} if method == "clamped" else {}
        track = make(method, times, values, **extra)
        np.testing.assert_allclose(track(t), constant, atol=1e-12 * scale_of(values), err_msg=method)
        if method not in ("catmull-rom-centripetal", "catmull-rom-chordal"):
            np.testing.assert_allclose(track.derivative(t), 0.0, atol=1e-10 * scale_of(values), err_msg=method)


@given(frames=keyframes(min_keys=2), velocity=st.lists(st.floats(-5, 5), min_size=3, max_size=3).map(np.array))
def test_straight_lines_at_constant_speed(frames, velocity):
    # Even on stretched (non-uniform) time nothing speeds up or slows down.
    times, values = frames
    origin = values[0]
    line = origin + (times - times[0])[:, None] * velocity
    t = np.linspace(times[0], times[-1], 41)
    expected = origin + (t - times[0])[:, None] * velocity
    methods = ["linear", "catmull-rom", "bspline-interp", "natural", "clamped", "kochanek-bartels"]
    if np.allclose(np.diff(times), times[1] - times[0], rtol=1e-9):
        methods.append("bspline")  # control points on a line at uniform knots: the line itself
    for method in methods:
        extra = {"slopes": (velocity, velocity)} if method == "clamped" else {}
        if method == "kochanek-bartels":
            extra = {"tension": 0.0, "continuity": 0.0, "bias": 0.0}
        track = Track(times, line, method, **extra)
        tolerance = 1e-9 * scale_of(line)
        np.testing.assert_allclose(track(t), expected, atol=tolerance, err_msg=method)
        np.testing.assert_allclose(track.derivative(t), np.broadcast_to(velocity, expected.shape), atol=tolerance * 10, err_msg=method)


@given(frames=keyframes(min_keys=3, uniform=False), curvature=st.floats(-3, 3))
def test_catmull_rom_reproduces_parabolas_on_stretched_time(frames, curvature):
    # The three-point tangent is exact for quadratics; with the phantoms on the parabola, so is the track.
    times, values = frames

    def parabola(t):
        return values[0] + np.outer(t - times[0], values[1] - values[0]) + curvature * np.outer((t - times[0]) ** 2, [1, -1, 0.5])

    phantom_times = np.array([times[0] - (times[1] - times[0]), times[-1] + (times[-1] - times[-2])])
    phantoms = parabola(phantom_times)
    track = Track(times, parabola(times), "catmull-rom", "explicit", (phantoms[0], phantoms[1]))
    t = np.linspace(times[0], times[-1], 37)
    expected = parabola(t)
    np.testing.assert_allclose(track(t), expected, atol=1e-9 * scale_of(expected))


@given(frames=keyframes(min_keys=2), method=st.sampled_from(CUBIC + ["linear", "catmull-rom-centripetal"]))
def test_time_reversal(frames, method):
    times, values = frames
    extra, reversed_extra = {}, {}
    if method == "clamped":
        extra = {"slopes": (values[1] - values[0], values[0] * 0.5)}
        reversed_extra = {"slopes": (-extra["slopes"][1], -extra["slopes"][0])}
    if method == "kochanek-bartels":
        rng = np.random.default_rng(len(times))
        tension, continuity, bias = (rng.uniform(-0.9, 0.9, len(times)) for _ in range(3))
        extra = {"tension": tension, "continuity": continuity, "bias": bias}
        # Running backwards swaps the incoming and outgoing chords: bias changes sign.
        reversed_extra = {"tension": tension[::-1], "continuity": continuity[::-1], "bias": -bias[::-1]}
    forward = Track(times, values, method, **extra)
    backward = Track(-times[::-1], values[::-1], method, **reversed_extra)
    t = np.linspace(times[0], times[-1], 29)
    np.testing.assert_allclose(backward(-t), forward(t), atol=1e-10 * scale_of(values))


@pytest.mark.parametrize("method", ["catmull-rom", "bspline", "kochanek-bartels", "catmull-rom-centripetal"])
@given(frames=keyframes(min_keys=6, max_keys=9), moved_key=st.integers(0, 8), push=st.floats(0.5, 5))
def test_local_control(method, frames, moved_key, push):
    # Moving key j changes the track only on (t_{j-2}, t_{j+2}): two intervals either side.
    times, values = frames
    moved_key = min(moved_key, len(times) - 1)
    moved = values.copy()
    moved[moved_key] += push
    t = np.linspace(times[0], times[-1], 301)
    difference = np.abs(make(method, times, values)(t) - make(method, times, moved)(t))
    # Exactly 0 in theory; the non-uniform B-spline's fitted basis rounds to ~1e-16 at the knots.
    changed = np.any(difference > 1e-13 * (scale_of(values) + push), axis=1)
    low = times[moved_key - 2] if moved_key >= 2 else -np.inf
    high = times[moved_key + 2] if moved_key + 2 < len(times) else np.inf
    assert not np.any(changed & ((t <= low) | (t >= high)))
    assert np.any(changed)


def test_global_methods_are_not_local():
    # The natural spline and the prefiltered B-spline pay for C2 through the keys with global support.
    times = np.arange(9.0)
    values = np.zeros((9, 1))
    moved = values.copy()
    moved[8] = 1.0
    for method in ("natural", "bspline-interp"):
        assert abs(Track(times, moved, method)(0.5)[0]) > 1e-6, method


# ----------------------------------------------------------------------------- natural, clamped, scipy


@given(frames=keyframes(min_keys=2))
def test_natural_second_derivative_is_zero_at_the_ends(frames):
    times, values = frames
    track = Track(times, values, "natural")
    ends = np.array([times[0], times[-1]])
    np.testing.assert_allclose(track.derivative(ends, 2), 0.0, atol=derivative_tolerance(times, values, 2))


@given(frames=keyframes(min_keys=2), seed=st.integers(0, 1000))
def test_clamped_end_slopes_as_given(frames, seed):
    times, values = frames
    rng = np.random.default_rng(seed)
    slopes = (rng.normal(size=3), rng.normal(size=3))
    track = Track(times, values, "clamped", slopes=slopes)
    np.testing.assert_allclose(track.derivative(np.array([times[0], times[-1]])), np.stack(slopes), atol=1e-10 * scale_of(values))


def relative_close(ours, theirs, rtol=1e-10):
    # "Relative" to the size of the curve: pointwise relative error is meaningless where the curve crosses 0.
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=rtol * (1 + float(np.max(np.abs(theirs)))))


@given(frames=keyframes(min_keys=2))
def test_natural_and_clamped_agree_with_scipy(frames):
    scipy_interpolate = pytest.importorskip("scipy.interpolate")
    times, values = frames
    t = np.linspace(times[0], times[-1], 53)
    natural = scipy_interpolate.CubicSpline(times, values, bc_type="natural")
    for order in (0, 1, 2):
        ours = Track(times, values, "natural")
        relative_close(ours(t) if order == 0 else ours.derivative(t, order), natural(t, order))
    slopes = (values[0] * 0.3, -values[-1])
    clamped = scipy_interpolate.CubicSpline(times, values, bc_type=((1, slopes[0]), (1, slopes[1])))
    ours = Track(times, values, "clamped", slopes=slopes)
    for order in (0, 1, 2):
        relative_close(ours(t) if order == 0 else ours.derivative(t, order), clamped(t, order))


@given(frames=keyframes(min_keys=3))
def test_bspline_interp_agrees_with_make_interp_spline(frames):
    # Coinciding end conditions: ends='extrapolate' is scipy's bc_type='natural' (Q'' = 0 at both ends,
    # the point-reflected phantom), ends='periodic' is bc_type='periodic'.
    scipy_interpolate = pytest.importorskip("scipy.interpolate")
    times, values = frames
    t = np.linspace(times[0], times[-1], 53)
    natural = scipy_interpolate.make_interp_spline(times, values, k=3, bc_type="natural")
    relative_close(Track(times, values, "bspline-interp")(t), natural(t))
    loop = values.copy()
    loop[-1] = loop[0]
    periodic = scipy_interpolate.make_interp_spline(times, loop, k=3, bc_type="periodic")
    track = Track(times, loop, "bspline-interp", "periodic")
    relative_close(track(t), periodic(t))
    relative_close(track.derivative(t), periodic(t, 1))
