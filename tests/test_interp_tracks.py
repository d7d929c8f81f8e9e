"""Keyframe tracks: keys passed, continuity measured, invariances, scipy as an oracle, bad input."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import interp
from interp import Track, TrackError

INTERPOLATING = [
    "linear",
    "catmull-rom",
    "catmull-rom-centripetal",
    "catmull-rom-chordal",
    "bspline-interp",
    "natural",
    "clamped",
    "kochanek-bartels",
]
CUBIC = ["catmull-rom", "bspline", "bspline-interp", "natural", "clamped", "kochanek-bartels"]
C2 = ["bspline", "bspline-interp", "natural", "clamped"]
SEED_CATMULL_ROM = 0.5 * np.array([[0, 2, 0, 0], [-1, 0, 1, 0], [2, -5, 4, -1], [-1, 3, -3, 1]], dtype=float)
SEED_BSPLINE = np.array([[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 0, 3, 0], [1, 4, 1, 0]], dtype=float) / 6.0


@st.composite
def keyframes(draw, min_keys=2, max_keys=8, dims=3, uniform=None):
    """Strictly increasing times (intervals 0.25 .. 3, or all equal) and values in [-10, 10]."""
    count = draw(st.integers(min_keys, max_keys))
    start = draw(st.floats(-5, 5))
    if uniform is None:
        uniform = draw(st.booleans())
    if uniform:
        steps = np.full(count - 1, draw(st.floats(0.25, 3.0)))
    else:
        steps = np.array(draw(st.lists(st.floats(0.25, 3.0), min_size=count - 1, max_size=count - 1)))
    times = start + np.concatenate([[0.0], np.cumsum(steps)])
    values = np.array(draw(st.lists(st.floats(-10, 10), min_size=count * dims, max_size=count * dims))).reshape(count, dims)
    return times, values


def make(method, times, values, ends="extrapolate", **extra):
    """A track with the arguments a method needs (clamped: end slopes from the end chords)."""
    if method == "clamped" and "slopes" not in extra:
        extra["slopes"] = (values[1] - values[0], values[-1] - values[-2])
    if method == "kochanek-bartels":
        extra.setdefault("tension", 0.3)
        extra.setdefault("bias", -0.2)
    if method == "hermite" and "tangents" not in extra:
        # Given tangents (glTF's CUBICSPLINE): here the three-point slopes, different on each side of a key.
        slopes = np.gradient(np.asarray(values, float), np.asarray(times, float), axis=0) if len(times) > 2 else \
            np.repeat((np.asarray(values[1:2], float) - values[:1]) / (times[1] - times[0]), len(times), axis=0)
        extra["tangents"] = (slopes, 0.5 * slopes + 0.5 * np.roll(slopes, 1, axis=0))
    return Track(times, values, method, ends, **extra)


def scale_of(values):
    return 1.0 + float(np.max(np.abs(values)))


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
    for method in INTERPOLATING:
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


def jumps(track, order):
    """Largest jump of the order-th derivative over the interior keys, from the two one-sided values."""
    return max(
        float(np.max(np.abs(np.subtract(*track.one_sided_derivatives(key, order)))))
        for key in range(1, len(track.times) - 1)
    )


def derivative_tolerance(times, values, order):
    # A derivative of order k carries 1 / h^k; rounding in the values is ~1e-15 of their scale.
    return 1e-10 * scale_of(values) / np.min(np.diff(times)) ** order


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
        np.testing.assert_allclose(inside, key_times[i] + (key_times[i + 1] - key_times[i]) * q / (n + 1), rtol=1e-14)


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
