"""interp.testing's checkers pass what is right and catch what is broken; kernels registered by name run everywhere."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import interp
from interp.kernels import REGISTRY, KernelError, basis_continuity, register_kernel
from interp.testing import (INTERPOLATING_METHODS, assert_affine_invariant, assert_continuity, assert_local_control,
                            assert_passes_keys, assert_reproduces_polynomial, images, kernels, keyframes, meshes,
                            tracks)

CATMULL_ROM = interp.kernel("catmull-rom").basis()
#: Catmull-Rom with one entry changed: the weights no longer sum to 1 ... kept summing to 1 by moving the
#: change between two taps, so it still reproduces constants (a track accepts it) but not lines.
BROKEN = CATMULL_ROM.copy()
BROKEN[2, 1] += 0.25
BROKEN[2, 2] -= 0.25


@pytest.fixture
def registry():
    saved = dict(REGISTRY.kernels)
    yield REGISTRY
    REGISTRY.kernels.clear()
    REGISTRY.kernels.update(saved)


def test_interp_imports_numpy_only():
    code = "import sys, interp; print(sorted(m for m in ('hypothesis', 'scipy', 'numba', 'sympy') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@given(track=tracks(methods=INTERPOLATING_METHODS))
def test_checkers_pass_interpolating_tracks(track):
    assert_passes_keys(track, atol=1e-12 * (1 + np.abs(track.values).max()) * 10)
    assert_continuity(track, 0)


@given(track=tracks(methods=["catmull-rom", "bspline", "natural"], uniform=True))
def test_cubic_tracks_are_c1(track):
    assert_continuity(track, 1)


def test_checkers_say_what_failed_and_where():
    times, values = np.arange(5.0), np.array([[0.0, 0], [1, 2], [3, 1], [4, 4], [2, 2]])
    with pytest.raises(AssertionError, match=r"bspline: does not pass key \d \(t = "):
        assert_passes_keys(interp.Track(times, values, "bspline"))
    with pytest.raises(AssertionError, match=r"linear: not C1: the velocity \(derivative 1\) jumps by .* at key 1"):
        assert_continuity(interp.Track(times, values, "linear"), 1)
    with pytest.raises(AssertionError, match=r"catmull-rom: not C2: the acceleration"):
        assert_continuity(interp.Track(times, values, "catmull-rom"), 2)
    with pytest.raises(AssertionError, match=r"linear: does not reproduce polynomials of degree 2: .*\(interval 4"):
        assert_reproduces_polynomial("linear", 2)
    with pytest.raises(AssertionError, match=r"natural: no local control of reach 2: moving key"):
        assert_local_control("natural", np.arange(8.0), np.zeros((8, 2)))


@pytest.mark.parametrize(("method", "degree"), [("linear", 1), ("catmull-rom", 2), ("bspline", 1),
                                                ("bspline-interp", 1), ("natural", 1), ("clamped", 3)])
def test_reproduction_degrees(method, degree):
    assert_reproduces_polynomial(method, degree)
    if method in ("linear", "catmull-rom", "bspline"):
        with pytest.raises(AssertionError):
            assert_reproduces_polynomial(method, degree + 1)


@given(frames=keyframes(min_keys=3), method=st.sampled_from(["linear", "catmull-rom", "bspline", "clamped"]))
def test_affine_invariance_checker(frames, method):
    assert_affine_invariant(method, *frames)


@given(frames=keyframes(min_keys=6, max_keys=8), method=st.sampled_from(["catmull-rom", "bspline", "kochanek-bartels"]))
def test_local_control_checker(frames, method):
    assert_local_control(method, *frames)


@given(kern=kernels(), mesh=meshes(), image=images())
def test_strategies_draw_valid_values(kern, mesh, image):
    assert kern(np.array([0.0])).shape == (1,)
    verts, triangles = mesh
    assert verts.shape[1] == 3 and triangles.min() >= 0 and triangles.max() < len(verts)
    assert all(len(set(row)) == 3 for row in triangles.tolist())
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3


# ----------------------------------------------------------------------------- bring your own kernel


def test_a_registered_basis_is_the_kernel_it_describes(registry):
    mine = register_kernel("my-catmull-rom", CATMULL_ROM)
    x = np.linspace(-3, 3, 121)
    np.testing.assert_allclose(mine(x), interp.kernel("catmull-rom")(x), atol=1e-14)
    assert (mine.interpolating, mine.continuity) == (True, 1)
    np.testing.assert_allclose(mine.basis(), CATMULL_ROM, atol=1e-12)
    assert interp.kernel("my-catmull-rom") is mine
    bspline = register_kernel("my-bspline", interp.kernel("bspline").basis())
    assert (bspline.interpolating, bspline.continuity) == (False, 2)
    tent = register_kernel("my-tent", lambda x: np.maximum(0.0, 1.0 - np.abs(x)))
    assert (tent.interpolating, tent.continuity) == (True, 0)


def test_continuity_is_measured_from_the_pieces():
    assert basis_continuity(interp.kernel("linear").basis()) == 0
    assert basis_continuity(BROKEN) == -1


def test_a_registered_kernel_runs_through_track_and_checkers(registry):
    register_kernel("my-catmull-rom", CATMULL_ROM)
    times, values = np.arange(6.0), np.random.default_rng(3).normal(size=(6, 3))
    t = np.linspace(0, 5, 51)
    np.testing.assert_allclose(interp.Track(times, values, "my-catmull-rom")(t), interp.Track(times, values)(t),
                               atol=1e-12)
    assert_reproduces_polynomial("my-catmull-rom", 2)
    assert_local_control("my-catmull-rom", times, values)
    register_kernel("broken", BROKEN)
    track = interp.Track(times, values, "broken")
    with pytest.raises(AssertionError, match="broken: not C0"):
        assert_continuity(track, 0)
    with pytest.raises(AssertionError, match="broken: does not reproduce polynomials of degree 1"):
        assert_reproduces_polynomial("broken", 1)


def test_module_attribute_names(registry, tmp_path, monkeypatch):
    (tmp_path / "student_kernels.py").write_text(
        "import numpy as np\nimport interp\nMY_BASIS = interp.kernel('catmull-rom').basis()\n"
        "def tent(x):\n    return np.maximum(0.0, 1.0 - np.abs(x))\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert interp.kernel("student_kernels:MY_BASIS").continuity == 1
    track = interp.Track(np.arange(4.0), np.arange(4.0) ** 2, "student_kernels:tent")
    assert track(np.array([1.5]))[0] == pytest.approx(2.5)
    with pytest.raises(KernelError, match="no attribute 'missing'"):
        interp.kernel("student_kernels:missing")
    with pytest.raises(KernelError, match="cannot import module"):
        interp.kernel("no_such_module_here:x")


def test_register_refuses_built_in_names_and_bad_bases(registry):
    for name in ("catmull-rom", "natural", ""):
        with pytest.raises(KernelError, match="register_kernel"):
            register_kernel(name, CATMULL_ROM)
    with pytest.raises(KernelError, match="4x4"):
        register_kernel("tiny", np.eye(3))
    with pytest.raises(interp.TrackError, match="unknown method 'never-registered'"):
        interp.Track(np.arange(3.0), np.arange(3.0), "never-registered")
