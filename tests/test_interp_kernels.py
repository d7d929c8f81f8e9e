"""Kernels as values: partition of unity, symmetry, support, the seed's matrices, the prefilter."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import interp
from interp.prefilter import PAD_MODES

# The seed's matrices, exactly as the thesis prints them (SEED_NOTES.md).
SEED_CATMULL_ROM = 0.5 * np.array([[0, 2, 0, 0], [-1, 0, 1, 0], [2, -5, 4, -1], [-1, 3, -3, 1]], dtype=float)
SEED_BSPLINE_T3_FIRST = np.array([[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 0, 3, 0], [1, 4, 1, 0]], dtype=float) / 6.0

PARTITION_OF_UNITY = ["nearest", "linear", "catmull-rom", "bspline", "bspline-interp"]
fractions = st.floats(0.0, 1.0, exclude_max=True, allow_nan=False)
offsets = st.floats(-4.0, 4.0, allow_nan=False)


def all_kernels():
    return [interp.kernel(name) for name in interp.KERNEL_NAMES if name != "keys"] + [
        interp.kernel("keys", a=a) for a in (-0.75, -0.5, -1.0, 0.0)
    ]


@given(u=fractions)
def test_weights_sum_to_one(u):
    # Every kernel here reproduces constants: the weights of the taps around any point sum to 1.
    for k in PARTITION_OF_UNITY + ["keys"]:
        kern = interp.kernel(k) if k != "keys" else interp.kernel("keys", a=-0.75)
        radius = int(np.ceil(kern.support))
        taps = np.arange(-radius + 1, radius + 1)
        assert abs(kern(u - taps).sum() - 1.0) < 1e-14, k


@given(u=fractions)
def test_lanczos_weights_sum_to_one_only_approximately(u):
    # Lanczos-3 is no partition of unity (so imaging normalises it); the deviation is below 1 %.
    kern = interp.kernel("lanczos3")
    total = kern(u - np.arange(-2, 4)).sum()
    assert abs(total - 1.0) < 1e-2


@given(x=offsets)
def test_kernels_are_symmetric(x):
    for kern in all_kernels():
        if kern.name == "nearest" and abs(abs(x) - 0.5) < 1e-12:
            continue  # the box is half-open on purpose: one sample owns the midpoint
        assert kern(x) == pytest.approx(kern(-x), abs=1e-15), kern.name


@given(excess=st.floats(0.0, 10.0, allow_nan=False), sign=st.sampled_from([-1.0, 1.0]))
def test_kernels_vanish_outside_support(excess, sign):
    for kern in all_kernels():
        x = sign * (kern.support + excess)
        if kern.name == "nearest" and x == -0.5:
            continue  # w(-1/2) = 1 by the half-open convention
        assert kern(x) == 0.0, (kern.name, x)


def test_interpolating_kernels_are_one_at_zero_and_zero_at_other_integers():
    integers = np.arange(-4, 5)
    for kern in all_kernels():
        if not kern.interpolating or kern.has_prefilter:
            continue
        expected = (integers == 0).astype(float)
        # Exact for the polynomial kernels; Lanczos goes through sin(pi n), which rounds to ~1e-17.
        np.testing.assert_allclose(kern(integers), expected, rtol=0, atol=1e-15, err_msg=kern.name)
    bspline = interp.kernel("bspline")
    assert not bspline.interpolating and bspline(0.0) == pytest.approx(4 / 6) and bspline(1.0) == pytest.approx(1 / 6)


def test_seed_catmull_rom_matrix_term_for_term():
    np.testing.assert_allclose(interp.kernel("catmull-rom").basis(), SEED_CATMULL_ROM, atol=1e-14)
    # Keys with a = -1/2 is the same kernel.
    np.testing.assert_allclose(interp.kernel("keys", a=-0.5).basis(), SEED_CATMULL_ROM, atol=1e-14)


def test_seed_bspline_matrix_term_for_term():
    # The seed writes the B-spline for [t^3 t^2 t 1]; our rows are [1 u u^2 u^3]: the same rows, reversed.
    np.testing.assert_allclose(interp.kernel("bspline").basis(), SEED_BSPLINE_T3_FIRST[::-1], atol=1e-14)


@given(u=fractions)
def test_seed_weight_polynomials(u):
    # The seed's Catmull-Rom weights b1..b4 (all times 1/2) and the B-spline's, written out.
    catmull_rom = 0.5 * np.array([-u**3 + 2 * u**2 - u, 3 * u**3 - 5 * u**2 + 2, -3 * u**3 + 4 * u**2 + u, u**3 - u**2])
    np.testing.assert_allclose(interp.kernel("catmull-rom").tap_weights(u), catmull_rom, atol=1e-14)
    bspline = np.array([(1 - u) ** 3, 3 * u**3 - 6 * u**2 + 4, -3 * u**3 + 3 * u**2 + 3 * u + 1, u**3]) / 6
    np.testing.assert_allclose(interp.kernel("bspline").tap_weights(u), bspline, atol=1e-14)


@given(a=st.floats(-3.0, 0.0, allow_nan=False), u=fractions)
def test_keys_basis_reproduces_its_weights(a, u):
    kern = interp.kernel("keys", a=a)
    powers = u ** np.arange(4)
    np.testing.assert_allclose(powers @ kern.basis(), kern.tap_weights(u), atol=1e-12)


@pytest.mark.parametrize("name", ["linear", "catmull-rom", "bspline"])
def test_kernel_continuity_order(name):
    # Measured: one-sided derivatives of w at its knots agree up to order `continuity`.
    kern = interp.kernel(name)
    step = 1e-6
    for knot in np.arange(-kern.support, kern.support + 1):
        left_value, right_value = kern(knot - step), kern(knot + step)
        assert abs(left_value - right_value) < 1e-5  # C0 for all three
        slope_left = (kern(knot - step) - kern(knot - 2 * step)) / step
        slope_right = (kern(knot + 2 * step) - kern(knot + step)) / step
        if kern.continuity >= 1:
            assert abs(slope_left - slope_right) < 1e-4, knot
    if kern.continuity == 0:
        # The tent's slope jumps by 2 at its peak: the check above would have failed for it.
        assert abs((kern(0.0) - kern(-step)) / step - (kern(step) - kern(0.0)) / step) == pytest.approx(2.0)
    # Every order up to `continuity` is continuous at every knot, and the next order jumps at one of them
    # (so `continuity` is the exact order, not a lower bound).  One-sided differences of order k over
    # samples 1 .. k+1 steps away: error ~ step x the next derivative (< 10 here), rounding ~ 1e-16 / step^k.
    wide_step = 1e-4

    def one_sided(knot, order, side):
        samples = kern(knot + side * wide_step * np.arange(1, order + 2))
        return np.diff(samples, order)[0] / (side * wide_step) ** order

    knots = np.arange(-kern.support, kern.support + 1)
    for order in range(kern.continuity + 1):
        for knot in knots:
            assert abs(one_sided(knot, order, 1.0) - one_sided(knot, order, -1.0)) < 1e-2, (order, knot)
    next_order = kern.continuity + 1
    assert max(abs(one_sided(knot, next_order, 1.0) - one_sided(knot, next_order, -1.0)) for knot in knots) > 0.5


def test_unknown_kernel_and_bad_parameter():
    with pytest.raises(interp.KernelError, match="gaussian"):
        interp.kernel("gaussian")
    with pytest.raises(interp.KernelError, match="a="):
        interp.kernel("keys", a=float("nan"))


# ----------------------------------------------------------------------------- prefilter


def dense_reference_coefficients(samples: np.ndarray, boundary: str, pad: int = 60) -> np.ndarray:
    """Slow and obvious: extend by the rule, solve the (1, 4, 1)/6 system densely, crop.

    Far ends use c = f (any start is forgotten at the rate |sqrt(3) - 2|^pad, 1e-34 here).
    """
    extended = np.pad(samples, pad, mode=PAD_MODES[boundary])
    size = extended.shape[0]
    matrix = (np.diag(np.full(size, 4.0)) + np.diag(np.ones(size - 1), 1) + np.diag(np.ones(size - 1), -1)) / 6.0
    return np.linalg.solve(matrix, extended)[pad : pad + samples.shape[0]]


signals = st.lists(st.floats(-100, 100, allow_nan=False), min_size=2, max_size=30).map(np.array)


@given(samples=signals, boundary=st.sampled_from(sorted(PAD_MODES)))
def test_prefilter_matches_dense_solve(samples, boundary):
    ours = interp.bspline_coefficients(samples, boundary=boundary)
    np.testing.assert_allclose(ours, dense_reference_coefficients(samples, boundary), atol=1e-10 * (1 + np.abs(samples).max()))


@given(samples=st.lists(st.floats(-100, 100, allow_nan=False), min_size=10, max_size=40).map(np.array))
def test_prefilter_matches_scipy_spline_filter1d(samples):
    ndimage = pytest.importorskip("scipy.ndimage")
    # Our boundary -> scipy's mode with the same extension (scipy's 'wrap' prefilters as mirror).
    pairs = {"mirror": "mirror", "reflect": "reflect", "wrap": "grid-wrap"}
    scale = 1 + np.abs(samples).max()
    for ours, theirs in pairs.items():
        expected = ndimage.spline_filter1d(samples, order=3, mode=theirs)
        # scipy's reflect initialisation is exact only as N grows: 1e-9 covers N >= 10.
        np.testing.assert_allclose(interp.bspline_coefficients(samples, boundary=ours), expected, atol=1e-9 * scale)


@given(samples=signals, boundary=st.sampled_from(["mirror", "reflect", "wrap"]))
def test_prefiltered_bspline_passes_through_samples(samples, boundary):
    # For the symmetric and periodic rules the coefficients extend by the same rule.
    coefficients = np.pad(interp.bspline_coefficients(samples, boundary=boundary), 1, mode=PAD_MODES[boundary])
    rebuilt = (coefficients[:-2] + 4 * coefficients[1:-1] + coefficients[2:]) / 6
    np.testing.assert_allclose(rebuilt, samples, atol=1e-10 * (1 + np.abs(samples).max()))


def test_prefilter_along_an_axis_of_a_vertex_array():
    rng = np.random.default_rng(3)
    verts = rng.normal(size=(5, 12, 3))
    along_keys = interp.bspline_coefficients(verts, axis=0)
    np.testing.assert_allclose(along_keys[:, 4, 1], interp.bspline_coefficients(verts[:, 4, 1]), atol=1e-14)
    along_verts = interp.bspline_coefficients(verts, axis=1)
    np.testing.assert_allclose(along_verts[2, :, 0], interp.bspline_coefficients(verts[2, :, 0]), atol=1e-14)


def test_prefilter_unknown_boundary():
    with pytest.raises(interp.BoundaryError, match="clamp"):
        interp.bspline_coefficients(np.arange(4.0), boundary="clamp")


def test_interp_imports_without_numba():
    # interp depends on numpy only: with numba made unimportable, it still imports and evaluates, and
    # nothing it loaded on the way (scipy, PIL, imaging, ...) lies outside numpy and the standard library.
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['numba'] = None\n"
        "before = set(sys.modules)\n"
        "import interp\n"
        "assert interp.Track([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])(0.5) > 0\n"
        "loaded = {name.split('.')[0] for name in set(sys.modules) - before}\n"
        "foreign = sorted(loaded - set(sys.stdlib_module_names) - {'numpy', 'interp'})\n"
        "assert not foreign, foreign\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
