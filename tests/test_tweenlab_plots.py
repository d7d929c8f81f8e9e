"""The data behind the plots: tracked curves pass their keys, kernels in two domains agree with theory."""
from __future__ import annotations

import numpy as np
import pytest

from tweenlab.plots import bounce_curves, cardinal_bspline, frequency_response, rim_point_curves


def test_cardinal_bspline_interpolates():
    """The prefiltered B-spline as one kernel: 1 at 0, 0 at every other integer (to the prefilter's 1e-13)."""
    integers = np.arange(-6, 7).astype(float)
    np.testing.assert_allclose(cardinal_bspline(integers), (integers == 0).astype(float), atol=1e-12)


@pytest.mark.parametrize("name", ["nearest", "linear", "catmull-rom", "keys-0.75", "bspline", "bspline-interp"])
def test_constant_reproduction_is_a_zero_at_every_nonzero_integer_frequency(name):
    """Poisson summation: sum_k w(x - k) = 1 for all x  <=>  H(0) = 1 and H(n) = 0 for integers n != 0.
    Tolerance 2e-3: the Riemann sum (step 1/512) of a kernel with a jump (the box) is that accurate."""
    values = frequency_response(name, np.array([0.0, 1.0, 2.0, 3.0]))
    assert values[0] == pytest.approx(1.0, abs=2e-3)
    np.testing.assert_allclose(values[1:], 0.0, atol=2e-3)


def test_frequency_response_of_the_tent_is_sinc_squared():
    frequencies = np.linspace(0.0, 1.5, 31)
    np.testing.assert_allclose(frequency_response("linear", frequencies), np.sinc(frequencies) ** 2, atol=1e-5)


def test_bounce_curves():
    curves = bounce_curves(keys=5, height=2.0, methods=("linear", "catmull-rom", "natural"))
    apex = np.argmin(np.abs(curves.times - 1.0))
    assert curves.exact[0][apex] == pytest.approx(2.0)
    assert abs(curves.exact[1][apex]) < 1e-2  # the ball stops at the top
    assert curves.key_values.tolist() == [0.0, 2.0, 0.0, 2.0, 0.0]
    for name, (position, velocity, _) in curves.methods.items():
        at_keys = np.interp(curves.key_times, curves.times, position)
        np.testing.assert_allclose(at_keys, curves.key_values, atol=1e-12, err_msg=name)
    inside = (curves.times > 0.05) & (curves.times < 0.95)
    np.testing.assert_allclose(curves.methods["linear"][1][inside], 2.0)  # constant speed up the first interval


def test_rim_point_passes_its_keys_and_linear_velocity_jumps():
    curves = rim_point_curves(keys=3, methods=("linear", "catmull-rom", "bspline"))
    for name in ("linear", "catmull-rom"):
        at_keys = np.interp(curves.key_times, curves.times, curves.methods[name][0])
        np.testing.assert_allclose(at_keys, curves.key_values, atol=1e-9)
    key = np.argmin(np.abs(curves.times - 1.0))
    linear_velocity = curves.methods["linear"][1]
    assert abs(linear_velocity[key + 1] - linear_velocity[key - 1]) > 0.05
    spline_velocity = curves.methods["bspline"][1]
    assert abs(spline_velocity[key + 1] - spline_velocity[key - 1]) < 0.05
