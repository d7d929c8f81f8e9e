"""Keyframe tracks: key times and key values in, a function of time out.

One representation serves every method (STYLE.md, point 9).  On the interval
``[t[i], t[i+1]]`` of length ``h[i]``, at the fraction ``u = (t - t[i]) / h[i]``,
a track is a weighted sum of four rows of a *control stack* ``C``::

    Q(t) = sum_j  w_j(u) C[tap_j(i)],     [w_0 .. w_3] = [1 u u^2 u^3] @ B_i

A method only decides what goes into the stack, which four rows each interval
reads (``taps``) and the 4x4 matrix ``B_i`` (rows are powers of ``u``, columns
the taps).  Derivatives come from differentiating the power row:
``dQ/dt = [0 1 2u 3u^2] @ B_i @ C[taps] / h[i]`` and
``d2Q/dt2 = [0 0 2 6u] @ B_i @ C[taps] / h[i]^2``.

* Uniform cubic kernels (``catmull-rom``, ``bspline``, ``bspline-interp`` on
  uniformly spaced times): ``C`` is the keys (or B-spline coefficients) with one
  phantom key on each side, taps ``i-1 .. i+2``, and the weights are
  ``kernel.tap_weights(u)`` of the very ``interp.kernel`` objects that
  ``imaging`` resamples pixels with: uniformly spaced keys are a 1-D signal and
  in-betweening ``n`` frames per interval is upsampling it by ``n + 1`` in
  time.  ``B_i = kernel.basis()``.
* Cubic Hermite methods (non-uniform Catmull-Rom and its centripetal/chordal
  variants, Kochanek-Bartels, natural and clamped splines, non-uniform
  ``bspline-interp``): ``C = [P_0..P_{K-1}, D+_0..D+_{K-2}, D-_1..D-_{K-1}]``
  where ``D+_i = h_i m+_i`` is the tangent leaving key ``i`` and
  ``D-_{i+1} = h_i m-_{i+1}`` the tangent arriving at key ``i+1``, both scaled to
  the interval; taps ``(P_i, D+_i, P_{i+1}, D-_{i+1})`` and the Hermite matrix::

      B_hermite = [[ 1,  0,  0,  0],
                   [ 0,  1,  0,  0],
                   [-3, -2,  3, -1],
                   [ 2,  1, -2,  1]]

* Non-uniform ``bspline``: the cubic B-spline with knots at the key times (and
  three more beyond each end, spaced as the end interval); ``B_i`` is found per
  interval from the Cox-de Boor recursion.

Ends (what the first and last intervals use for their missing neighbour): ``extrapolate``
(default), ``repeat``, ``explicit`` and ``periodic``; the rules and what each does to the
first and last in-betweens are in ``interp.ends``.

Times outside ``[times[0], times[-1]]`` are clamped (the track holds its end
values and its derivatives are 0 there), except for ``periodic``, which wraps.
No evaluation ever reads outside the arrays: the segment index is clipped.
"""
from __future__ import annotations

import inspect

import numpy as np

from .kernels import BASIS_FRACTIONS, Kernel, fit_power_basis, kernel as _kernel, registered_kernel
from .hermite import check_tangents, interval_tangents
from .prefilter import bspline_coefficients
from .checks import (  # noqa: F401  (re-exported for imports written before the split)
    _OVERFLOW_HEADROOM,
    TrackError,
    _check_finite,
    _check_key_param,
    _check_overflow,
    _check_point,
    _check_times,
    _check_track_kernel,
    _check_values,
    _first_index,
    _interval_index,
)
from .ends import ENDS, extended_times, phantom_keys
from .schedule import MAX_INBETWEEN_FRAMES, inbetween_times  # noqa: F401  (re-exported)
from .splines import (  # noqa: F401  (re-exported)
    _bspline_basis_functions,
    natural_bspline_coefficients,
    solve_tridiagonal,
    spline_slopes,
)
from .tangents import _SPACE_ALPHA, _three_point_tangents, catmull_rom_tangents  # noqa: F401  (re-exported)

METHODS = (
    "step",
    "linear",
    "catmull-rom",
    "catmull-rom-centripetal",
    "catmull-rom-chordal",
    "bspline",
    "bspline-interp",
    "natural",
    "clamped",
    "kochanek-bartels",
    "hermite",
)
_STEP_BASIS = np.array([[1.0, 0.0, 0.0, 0.0], [0.0] * 4, [0.0] * 4, [0.0] * 4])
HERMITE_BASIS = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [-3.0, -2.0, 3.0, -1.0], [2.0, 1.0, -2.0, 1.0]]
)
LINEAR_BASIS = np.array([[1.0, 0.0, 0.0, 0.0], [-1.0, 1.0, 0.0, 0.0], [0.0] * 4, [0.0] * 4])

#: Relative spread of interval lengths below which the times count as uniform (the kernel path).
UNIFORM_TOLERANCE = 1e-9



# ----------------------------------------------------------------------------- the track


class Track:
    """A keyframe track ``Q(t)``: key times, key values of any trailing shape, one method.

    ``Track(times, values, method="catmull-rom", ends="extrapolate", phantoms=None,
    *, tension=0, continuity=0, bias=0, slopes=None)``

    ``track(t)`` evaluates at an array of times and returns ``t.shape +
    values.shape[1:]``; ``track.derivative(t, order=1)`` the first, second or
    third time derivative.  See the module docstring for the shared representation and
    the ends; per method (``h_i`` the interval, ``u`` the fraction in it):

    * ``step``: ``Q(t) = Q_i`` for ``t_i <= t < t_{i+1}``.  Discontinuous, passes
      the keys, derivative 0.  0 multiply-adds (a copy).
    * ``linear``: ``Q = (1 - u) Q_i + u Q_{i+1}`` (the tent kernel).  C0 (the
      velocity jumps by the change of slope at every key), passes the keys.
      2 multiply-adds per value.
    * ``catmull-rom``: ``Q = 1/2 [1 u u^2 u^3] M [Q_{i-1} Q_i Q_{i+1} Q_{i+2}]^T``
      with the seed's ``M = [[0,2,0,0],[-1,0,1,0],[2,-5,4,-1],[-1,3,-3,1]]`` on
      uniform times (= Keys' cubic convolution, a = -1/2); on non-uniform times a
      cubic Hermite with the three-point tangents (exact for straight lines
      *and* parabolas in time, so stretched time never speeds up or slows down).
      C1, passes the keys, local control (a key moves the track within two
      intervals of it).  4 multiply-adds per value.
    * ``catmull-rom-centripetal`` / ``-chordal``: for curves in space (the last
      axis holds coordinates); the Hermite tangents are taken over the parameter
      ``|Q_{i+1} - Q_i|^alpha`` (alpha 1/2 and 1) instead of time, which avoids
      cusps and self-intersections.  G1 in space, C0 in time, passes the keys.
    * ``bspline``: ``Q = 1/6 [u^3 u^2 u 1] M [P_{i-1} P_i P_{i+1} P_{i+2}]^T`` with
      the seed's ``M = [[-1,3,-3,1],[3,-6,3,0],[-3,0,3,0],[1,4,1,0]]``; the keys
      are control points.  C2 but *approximating*: at a key it gives
      ``(P_{i-1} + 4 P_i + P_{i+1}) / 6`` (the seed's shrunken wheel).  Non-uniform
      times: the cubic B-spline with knots at the key times.  4 multiply-adds.
    * ``bspline-interp``: the same B-spline on prefiltered control points (the
      inverse of the ``(1, 4, 1) / 6`` filter: ``interp.bspline_coefficients``'s
      recursion for periodic ends, a tridiagonal solve with natural end rows,
      ``natural_bspline_coefficients``, otherwise), so it passes through every key, C2.  Ends:
      extrapolate = natural (``Q'' = 0`` at the ends); repeat/explicit = natural
      spline through the keys and the two phantom keys (one interval beyond);
      periodic = periodic spline.  Non-uniform times: the same spline through
      the key times via the Hermite form.  4 multiply-adds.
    * ``natural`` / ``clamped``: the C2 cubic spline with ``Q'' = 0`` at both ends,
      or with ``Q'(t_0), Q'(t_{K-1}) = slopes``.  Global (one tridiagonal solve at
      construction), passes the keys.  They set their own ends: ``ends`` must stay
      ``"extrapolate"``.  4 multiply-adds.
    * ``kochanek-bartels``: Hermite with tension/continuity/bias tangents per key
      (numbers or one per key); C1 when continuity is 0, C0 otherwise; passes
      the keys.  4 multiply-adds.
    * ``hermite``: the cubic Hermite with the caller's tangents per unit time,
      ``tangents=(incoming, outgoing)`` one per key (glTF's CUBICSPLINE; see
      ``interp.hermite``).  C0, C1 where incoming equals outgoing; passes the keys.

    * an ``interp.Kernel`` as ``method`` (for instance ``interp.kernel("keys",
      a=-0.75)``): on uniform times, the kernel's convolution of the
      phantom-extended keys, ``Q(t) = sum_k Q_k w((t - t_0) / h - k)``; any
      piecewise cubic of support <= 2 that reproduces constants.  A kernel named
      like a method (``catmull-rom``, ``bspline``, ...) is that method.

    Cost per evaluated time: a binary search over the keys (O(log K)) and a
    4x4 weight table; then ``multiply_adds_per_value`` per coordinate.

    ``_kernel_path`` (private, for tests) forces or forbids the uniform kernel form.
    """

    def __init__(
        self,
        times,
        values,
        method: str = "catmull-rom",
        ends: str = "extrapolate",
        phantoms=None,
        *,
        tension=0.0,
        continuity=0.0,
        bias=0.0,
        slopes=None,
        tangents=None,
        _kernel_path: bool | None = None,
    ):
        given_kernel = None
        if isinstance(method, str) and method not in METHODS:
            method = registered_kernel(method) or method  # a student's kernel, by its registered name
        if isinstance(method, Kernel):
            # One kernel for time and space: a Kernel named like a method is that method; any other
            # piecewise-cubic kernel of support <= 2 (Keys with its own a) convolves uniform keys directly.
            if method.name in METHODS and method.params in ((), (("a", -0.5),)):
                method = method.name
            else:
                given_kernel = _check_track_kernel(method)
                method = method.name
        elif method not in METHODS:
            raise TrackError(f"method: unknown method {method!r}; known: {', '.join(METHODS)} (or an interp.Kernel)")
        if ends not in ENDS:
            raise TrackError(f"ends: unknown end condition {ends!r}; known: {', '.join(ENDS)}")
        self.method = method
        self.ends = ends
        self.times = _check_times(times)
        key_count = self.times.shape[0]
        if key_count < 2:
            raise TrackError(f"times: method {method!r} needs at least 2 keys, got {key_count}")
        if ends == "periodic" and key_count < 3:
            raise TrackError(f"times: ends='periodic' needs at least 3 keys (a loop), got {key_count}")
        self.values = _check_values(values, key_count)
        _check_overflow(self.times, self.values)
        self.value_shape = self.values.shape[1:]
        if method in ("natural", "clamped") and ends != "extrapolate":
            raise TrackError(f"ends: method {method!r} sets its own end conditions; ends={ends!r} does not apply")
        if (phantoms is not None) != (ends == "explicit"):
            raise TrackError("phantoms: give phantoms=(before, after) exactly when ends='explicit'")
        if method != "kochanek-bartels" and any(np.any(np.asarray(p) != 0) for p in (tension, continuity, bias)):
            raise TrackError(f"tension/continuity/bias: only method 'kochanek-bartels' takes them, not {method!r}")
        if (slopes is not None) != (method == "clamped"):
            raise TrackError("slopes: give slopes=(start, end) exactly when method='clamped'")
        if (tangents is not None) != (method == "hermite"):
            raise TrackError("tangents: give tangents=(incoming, outgoing) exactly when method='hermite'")
        if method == "hermite" and ends != "extrapolate":
            raise TrackError(f"ends: method 'hermite' takes its end tangents from tangents=; ends={ends!r} does not apply")
        self.tangents = None if tangents is None else check_tangents(tangents, key_count, self.values.shape[1:], TrackError)
        if ends == "periodic":
            scale = max(1.0, float(np.max(np.abs(self.values))))
            gap = np.abs(self.values[-1] - self.values[0])
            if np.any(gap > 1e-12 * scale):
                raise TrackError(
                    f"values: ends='periodic' needs values[-1] == values[0] (a closed loop); "
                    f"they differ by up to {float(np.max(gap))}"
                )
        self.phantoms = phantom_keys(self.values, self.ends, phantoms)  # interp.ends
        self.steps = np.diff(self.times)
        spread = np.max(np.abs(self.steps - self.steps.mean())) / self.steps.mean()
        self.uniform = bool(spread <= UNIFORM_TOLERANCE)
        kernel_methods = ("catmull-rom", "bspline", "bspline-interp")  # the methods that are an interp.kernel
        if given_kernel is not None:
            if not self.uniform:
                raise TrackError(
                    f"method: kernel {given_kernel.name!r} {dict(given_kernel.params)} convolves uniformly spaced keys; "
                    f"times are not uniform (intervals {self.steps.min()} .. {self.steps.max()})"
                )
            _kernel_path = True
        elif _kernel_path is None:
            _kernel_path = self.uniform and method in kernel_methods
        if _kernel_path and given_kernel is None and method not in kernel_methods:
            raise TrackError(f"method {method!r} has no uniform-kernel form")
        #: The interp.kernel this track convolves its control points with (uniform cubic methods), else None.
        self.kernel: Kernel | None = given_kernel or (_kernel(method) if _kernel_path else None)
        self.tension = _check_key_param("tension", tension, key_count)
        self.continuity = _check_key_param("continuity", continuity, key_count)
        self.bias = _check_key_param("bias", bias, key_count)
        if method == "clamped":
            try:
                start_slope, end_slope = slopes
            except (TypeError, ValueError):
                raise TrackError(f"slopes: must be a pair (start, end), got {slopes!r}") from None
            self.slopes = (
                _check_point("slopes[0]", start_slope, self.value_shape),
                _check_point("slopes[1]", end_slope, self.value_shape),
            )
        else:
            self.slopes = None
        self._build()

    # ------------------------------------------------------------------ construction

    def _extended_values(self) -> np.ndarray:
        before, after = self.phantoms
        return np.concatenate([before[None], self.values, after[None]], axis=0)

    def _build(self) -> None:
        key_count = self.times.shape[0]
        intervals = key_count - 1
        first = np.arange(intervals)
        method = self.method
        if method == "step":
            self.stack = self.values
            self.taps = np.stack([first] * 4, axis=1)
            self.bases = np.broadcast_to(_STEP_BASIS, (intervals, 4, 4))
            self.multiply_adds_per_value = 0
            return
        self.multiply_adds_per_value = 4
        if method == "linear" and self.kernel is None:
            self.stack = self.values
            self.taps = np.stack([first, first + 1, first + 1, first + 1], axis=1)
            self.bases = np.broadcast_to(LINEAR_BASIS, (intervals, 4, 4))
            self.multiply_adds_per_value = 2
            return
        if self.kernel is not None:
            self._build_uniform_kernel()
            return
        if method == "bspline":
            self._build_nonuniform_bspline()
            return
        self._build_hermite()

    def _build_uniform_kernel(self) -> None:
        """Control points for the kernel form: taps i-1 .. i+2 shifted by the phantom row."""
        intervals = self.times.shape[0] - 1
        if self.method == "bspline-interp" and self.kernel.has_prefilter:
            if self.ends == "periodic":
                loop = bspline_coefficients(self.values[:-1], axis=0, boundary="wrap")
                period = loop.shape[0]
                rows = np.arange(-1, period + 2) % period  # c_{-1} .. c_{K}, K = period + 1
                self.stack = loop[rows]
            elif self.ends == "extrapolate":
                self.stack = natural_bspline_coefficients(self.values)
            else:
                # Natural through the keys and the two phantoms: c_{-1} .. c_K are its inner coefficients.
                self.stack = natural_bspline_coefficients(self._extended_values())[1:-1]
        else:
            self.stack = self._extended_values()
        first = np.arange(intervals)
        self.taps = np.stack([first, first + 1, first + 2, first + 3], axis=1)
        self.bases = np.broadcast_to(self.kernel.basis(), (intervals, 4, 4))

    def _build_nonuniform_bspline(self) -> None:
        """Cubic B-spline with knots at the key times, control points phantom + keys + phantom."""
        key_count = self.times.shape[0]
        intervals = key_count - 1
        knot_index = np.arange(-3, key_count + 3)
        if self.ends == "periodic":
            period = self.times[-1] - self.times[0]
            wraps, inner = np.divmod(knot_index, intervals)
            knots = self.times[inner] + wraps * period
        else:
            steps = self.steps
            knots = np.where(
                knot_index < 0,
                self.times[0] + knot_index * steps[0],
                np.where(
                    knot_index > key_count - 1,
                    self.times[-1] + (knot_index - key_count + 1) * steps[-1],
                    self.times[np.clip(knot_index, 0, key_count - 1)],
                ),
            )
        spans = np.repeat(np.arange(intervals) + 3, 4)  # knots[span] = times[i]
        sample_times = (self.times[:-1, None] + self.steps[:, None] * BASIS_FRACTIONS[None, :]).ravel()
        weights = _bspline_basis_functions(knots, spans, sample_times).reshape(intervals, 4, 4)
        self.bases = fit_power_basis(weights)
        self.stack = self._extended_values()
        first = np.arange(intervals)
        self.taps = np.stack([first, first + 1, first + 2, first + 3], axis=1)

    def _build_hermite(self) -> None:
        """Per-key tangents, scaled to each interval, stacked after the keys."""
        key_count = self.times.shape[0]
        intervals = key_count - 1
        values = self.values
        steps = self.steps
        method = self.method
        if method == "hermite":
            leaving, arriving = interval_tangents(steps, *self.tangents)
        elif method in ("natural", "clamped", "bspline-interp"):
            if method == "natural":
                slopes = spline_slopes(self.times, values)
            elif method == "clamped":
                slopes = spline_slopes(self.times, values, self.slopes[0], self.slopes[1])
            elif self.ends == "periodic":
                slopes = spline_slopes(self.times, values, "periodic", "periodic")
            elif self.ends == "extrapolate":
                slopes = spline_slopes(self.times, values)
            else:
                phantom_times = extended_times(self.times, self.steps, self.ends)
                slopes = spline_slopes(phantom_times, self._extended_values())[1:-1]
            leaving, arriving = interval_tangents(steps, slopes, slopes)  # one slope per key: C1
        else:
            phantom_times = extended_times(self.times, self.steps, self.ends)
            leaving, arriving = catmull_rom_tangents(
                self._extended_values(), phantom_times, method, self.tension, self.continuity, self.bias
            )
        self.stack = np.concatenate([values, leaving, arriving], axis=0)
        first = np.arange(intervals)
        self.taps = np.stack([first, key_count + first, first + 1, key_count + intervals + first], axis=1)
        self.bases = np.broadcast_to(HERMITE_BASIS, (intervals, 4, 4))

    # ------------------------------------------------------------------ evaluation

    def _locate(self, t):
        """Interval index, fraction in it, and which times lay outside the range (clamped)."""
        t = np.asarray(t, dtype=np.float64)
        _check_finite("t", t)
        flat = t.ravel()
        start, stop = self.times[0], self.times[-1]
        if self.ends == "periodic":
            flat = np.where((flat < start) | (flat > stop), start + np.mod(flat - start, stop - start), flat)
            outside = np.zeros(flat.shape, dtype=bool)
        else:
            outside = (flat < start) | (flat > stop)
            flat = np.clip(flat, start, stop)
        segment = _interval_index(self.times, flat)
        fraction = np.clip((flat - self.times[segment]) / self.steps[segment], 0.0, 1.0)
        return t.shape, flat, segment, fraction, outside

    def _weights(self, segment, fraction, order):
        """The (T, 4) tap weights at each fraction for the value (order 0) or a derivative."""
        if order == 0 and self.kernel is not None:
            return self.kernel.tap_weights(fraction)
        ones, zeros = np.ones_like(fraction), np.zeros_like(fraction)
        if order == 0:
            powers = np.stack([ones, fraction, fraction**2, fraction**3], axis=1)
        elif order == 1:
            powers = np.stack([zeros, ones, 2.0 * fraction, 3.0 * fraction**2], axis=1)
        elif order == 2:
            powers = np.stack([zeros, zeros, 2.0 * ones, 6.0 * fraction], axis=1)
        else:
            powers = np.stack([zeros, zeros, zeros, 6.0 * ones], axis=1)
        weights = np.einsum("tp,tpj->tj", powers, self.bases[segment])
        if order:
            weights /= self.steps[segment, None] ** order
        return weights

    def _combine(self, segment, weights):
        """``sum_j weights[:, j] * stack[taps[segment, j]]``, as one matrix product when the stack is short."""
        rows = self.stack.shape[0]
        flat_stack = self.stack.reshape(rows, -1)
        width = flat_stack.shape[1]
        taps = self.taps[segment]
        count = segment.shape[0]
        if rows <= 64 and width >= 16 and count >= 8:
            # A dense (T, rows) weight table times the stack: one pass over the output, done by BLAS.
            # For a handful of times BLAS's fixed cost dominates and the four-term sum below wins.
            table = np.zeros((count, rows))
            every = np.arange(count)
            for j in range(4):
                # One tap per row per pass, so += never meets a repeated (row, tap) pair within a pass.
                table[every, taps[:, j]] += weights[:, j]
            return table @ flat_stack
        if count < 8:
            # A few times over wide rows (one frame of a vertex track): index rows one at a time, which
            # gives views, so no (T, 4, width) gather is copied; one scratch row carries each product.
            result = np.empty((count, width))
            scratch = np.empty(width)
            for k in range(count):
                # Taps of weight 0 (linear's outer two; every tap but one at a key) cost nothing.
                live = [j for j in range(4) if weights[k, j] != 0.0]
                if not live:
                    result[k] = 0.0
                    continue
                np.multiply(flat_stack[taps[k, live[0]]], weights[k, live[0]], out=result[k])
                for j in live[1:]:
                    result[k] += np.multiply(flat_stack[taps[k, j]], weights[k, j], out=scratch)
            return result
        result = weights[:, 0, None] * flat_stack[taps[:, 0]]
        for j in range(1, 4):
            result += weights[:, j, None] * flat_stack[taps[:, j]]
        return result

    def _evaluate(self, t, order: int) -> np.ndarray:
        shape, flat, segment, fraction, outside = self._locate(t)
        if self.method == "step":
            if order:
                return np.zeros(shape + self.value_shape)
            index = np.clip(np.searchsorted(self.times, flat, side="right") - 1, 0, self.times.shape[0] - 1)
            return self.values[index].reshape(shape + self.value_shape)
        weights = self._weights(segment, fraction, order)
        if order:
            weights[outside] = 0.0  # the clamped track is constant outside its range
        return self._combine(segment, weights).reshape(shape + self.value_shape)

    def __call__(self, t) -> np.ndarray:
        """``Q(t)`` at an array of times: shape ``t.shape + values.shape[1:]`` (float64)."""
        return self._evaluate(t, 0)

    def derivative(self, t, order: int = 1) -> np.ndarray:
        """``d^order Q / dt^order`` at an array of times (order 1, 2 or 3; right-sided at keys).

        At a key time the derivative of the interval that starts there is
        returned (the last key: the last interval's).  Outside the range the
        clamped track is constant: 0 (periodic tracks wrap instead).
        """
        if order not in (1, 2, 3):
            raise TrackError(f"order: must be 1, 2 or 3, got {order!r}")
        return self._evaluate(t, order)

    def one_sided_derivatives(self, key: int, order: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Left and right ``order``-th derivatives at interior key ``key`` (from the two intervals).

        The jump between them measures the continuity at the key.
        """
        if not 0 < key < self.times.shape[0] - 1:
            raise TrackError(f"key: {key} is not an interior key (1 .. {self.times.shape[0] - 2})")
        if self.method == "step":
            zero = np.zeros(self.value_shape)
            return zero, zero.copy()
        sides = []
        # A kernel's own w(x) at u = 1 is the next piece's (half-open pieces): take the left limit just below.
        left_end = np.nextafter(1.0, 0.0) if order == 0 and self.kernel is not None else 1.0
        for segment, fraction in ((key - 1, left_end), (key, 0.0)):
            segment = np.array([segment])
            weights = self._weights(segment, np.array([fraction]), order)
            sides.append(self._combine(segment, weights).reshape(self.value_shape))
        return sides[0], sides[1]

    def __repr__(self) -> str:
        return (
            f"Track(method={self.method!r}, ends={self.ends!r}, keys={self.times.shape[0]}, "
            f"value_shape={self.value_shape}, uniform={self.uniform})"
        )


# help(Track) and inspect.signature show the public arguments only (``_kernel_path`` is for tests).
_INIT_SIGNATURE = inspect.signature(Track.__init__)
Track.__signature__ = _INIT_SIGNATURE.replace(
    parameters=[p for name, p in _INIT_SIGNATURE.parameters.items() if name not in ("self", "_kernel_path")])
