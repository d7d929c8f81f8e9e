"""Input checks for keyframe tracks: every bad key, time or parameter becomes a ``TrackError`` naming it.

The idea: a track refuses its input up front, with a message that names the argument and the
offending index or value, before any table is built.  Finite is not enough: keys and spacings
whose differences, divided differences or phantom keys overflow float64 are refused too
(``_check_overflow``).  ``_interval_index`` is the one clip that keeps every evaluation inside
the arrays.  Shared by ``tracks``, ``rotations`` and ``speed``.  Cost: O(K) per check.
"""
from __future__ import annotations

import numpy as np

from .kernels import Kernel


class TrackError(ValueError):
    """Bad input to a track: the message names the argument and the offending index or value."""


def _check_times(times) -> np.ndarray:
    times = np.asarray(times, dtype=np.float64)
    if times.ndim != 1:
        raise TrackError(f"times must be 1-D, got shape {times.shape}")
    bad = np.flatnonzero(~np.isfinite(times))
    if bad.size:
        raise TrackError(f"times[{bad[0]}] = {times[bad[0]]} is not finite")
    with np.errstate(all="ignore"):
        steps = np.diff(times)
        reciprocal = 1.0 / steps
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        k = bad[0] + 1
        raise TrackError(f"times must be strictly increasing: times[{k}] = {times[k]} <= times[{k - 1}] = {times[k - 1]}")
    bad = np.flatnonzero(~np.isfinite(steps) | ~np.isfinite(reciprocal))
    if bad.size:
        k = bad[0] + 1
        raise TrackError(f"times[{k}] - times[{k - 1}] = {steps[bad[0]]}: the spacing (or its reciprocal) overflows "
                         "float64; keep spacings between about 1e-300 and 1e300")
    if steps.size:
        with np.errstate(all="ignore"):
            # phantom keys and B-spline knots sit up to three intervals beyond the ends
            reach = float(np.abs(times).max()) + _OVERFLOW_HEADROOM * float(steps.max())
        if not np.isfinite(reach):
            raise TrackError(f"times reach {float(np.abs(times).max()):g} with intervals up to {float(steps.max()):g}: "
                             "the knots beyond the ends overflow float64; scale the times")
    return times


#: Headroom for the cubic evaluation: tangents are sums of a few divided differences times a step,
#: and the Hermite/basis weights are at most a few units, so 16 x a difference must stay finite.
_OVERFLOW_HEADROOM = 16.0


def _check_overflow(times: np.ndarray, values: np.ndarray) -> None:
    """Refuse keys whose differences (or divided differences) overflow float64, naming the first.

    Finite keys are not enough: ``values = [0, 1e308]`` has a difference of 1e308 that a tangent
    doubles to infinity, and a spacing of 1e-320 turns any difference into an infinite slope.
    """
    if values.shape[0] < 2:
        return
    with np.errstate(all="ignore"):
        too_large = ~np.isfinite(_OVERFLOW_HEADROOM * values)
    if too_large.any():
        index, where = _first_index(too_large)
        raise TrackError(f"values{where} = {values[index]:g}: too large, the phantom end keys (2 v0 - v1) and the "
                         f"tangents overflow float64; keep |values| below {np.finfo(np.float64).max / _OVERFLOW_HEADROOM:.3g}")
    with np.errstate(all="ignore"):
        differences = np.diff(values, axis=0).reshape(values.shape[0] - 1, -1)
        span = times[-1] - times[0]
        slopes = differences / np.diff(times)[:, None]
        bad_difference = ~np.isfinite(_OVERFLOW_HEADROOM * differences)
        bad_slope = ~np.isfinite(_OVERFLOW_HEADROOM * slopes * span)
    for bad, what in ((bad_difference, "the difference"), (bad_slope, "the divided difference (difference / spacing)")):
        if bad.any():
            k, column = (int(i) for i in np.argwhere(bad)[0])
            where = f", component {column}" if differences.shape[1] > 1 else ""
            raise TrackError(f"values[{k + 1}] - values[{k}]{where}: {what} overflows float64 "
                             f"(difference {differences[k, column]:g} over spacing {times[k + 1] - times[k]:g}); "
                             "scale the values or the times")


def _first_index(mask: np.ndarray) -> tuple[tuple[int, ...], str]:
    """The first True entry of a boolean array, as an index tuple and as text ``"[i, j]"`` (``""`` if 0-d)."""
    index = tuple(int(i) for i in np.argwhere(mask)[0])
    return index, f"[{', '.join(map(str, index))}]" if index else ""


def _check_finite(name: str, array: np.ndarray) -> None:
    finite = np.isfinite(array)
    if not np.all(finite):
        index, where = _first_index(~finite)
        raise TrackError(f"{name}{where} = {array[index]} is not finite")


def _interval_index(knots: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Index ``i`` with ``knots[i] <= x < knots[i+1]``, clipped to ``0 .. len(knots) - 2``.

    The clip is what keeps every evaluation inside the arrays: the last knot and anything beyond it
    belong to the last interval, anything before the first to the first, so ``i + 1`` is always valid.
    """
    return np.clip(np.searchsorted(knots, x, side="right") - 1, 0, knots.shape[0] - 2)


def _check_values(values, key_count: int) -> np.ndarray:
    try:
        values = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise TrackError(f"values cannot be read as a float array: {error}") from None
    if values.ndim == 0 or values.shape[0] != key_count:
        raise TrackError(
            f"values must have one entry per key along axis 0: times has {key_count} keys, values has shape {values.shape}"
        )
    _check_finite("values", values)
    return values


def _check_key_param(name: str, param, key_count: int) -> np.ndarray:
    """A Kochanek-Bartels parameter: one number for every key, or one per key."""
    array = np.asarray(param, dtype=np.float64)
    if array.ndim == 0:
        array = np.full(key_count, float(array))
    if array.shape != (key_count,):
        raise TrackError(f"{name} must be a number or one per key ({key_count}), got shape {array.shape}")
    _check_finite(name, array)
    return array


def _check_point(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64)
    try:
        array = np.broadcast_to(array, shape).copy()
    except ValueError:
        raise TrackError(f"{name} must have the shape of one key {shape}, got {array.shape}") from None
    _check_finite(name, array)
    return array


def _check_track_kernel(kern: Kernel) -> Kernel:
    """A kernel a track can use directly: no prefilter, piecewise cubic of support <= 2, a partition of unity."""
    if kern.has_prefilter:
        raise TrackError(f"method: kernel {kern.name!r} needs a prefilter; use method='bspline-interp'")
    try:
        basis = kern.basis()
    except ValueError:
        raise TrackError(f"method: kernel {kern.name!r} is not a piecewise cubic of support <= 2") from None
    probe = np.linspace(0.0, 1.0, 7, endpoint=False) + 1.0 / 14.0
    powers = probe[:, None] ** np.arange(4)
    if not np.allclose(powers @ basis, kern.tap_weights(probe), atol=1e-12):
        raise TrackError(f"method: kernel {kern.name!r} is not a cubic polynomial between its knots")
    if not np.allclose(kern.tap_weights(probe).sum(axis=1), 1.0, atol=1e-12):
        raise TrackError(f"method: kernel {kern.name!r} does not reproduce constants")
    return kern
