"""A testing kit for keyframe tracks and kernels: hypothesis strategies and checkers that say what failed.

Import it explicitly (``import interp.testing``): it needs hypothesis, which ``interp`` itself does not.

Strategies (each returns a hypothesis strategy):

* ``key_times(min_keys, max_keys, uniform=None)``: strictly increasing key times, intervals 0.25 .. 3
  (all equal when ``uniform``).
* ``key_values(count, shape=(3,))``: ``count`` key values of any trailing shape, in [-10, 10].
* ``keyframes(min_keys, max_keys, dims=3, uniform=None)``: ``(times, values)`` with values ``(K, dims)``.
* ``tracks(methods=..., ...)``: a built ``interp.Track`` of a drawn method.
* ``kernels(names=...)``: an ``interp.Kernel`` (the Keys family drawn over ``a`` in [-1, 0]).
* ``meshes(max_vertices)``: ``(verts, triangles)``: float ``(V, 3)`` and int ``(F, 3)`` arrays, indices valid.
* ``images(max_side, channels)``: ``uint8`` images ``(H, W, C)``.

Checkers (each raises ``AssertionError`` whose message names the method, the key, the time and the size
of what went wrong, so a failing hypothesis example reads as a sentence):

* ``assert_passes_keys(track)``
* ``assert_continuity(track, order)``: ``C^order`` at every interior key (jumps of the derivatives).
* ``assert_reproduces_polynomial(method, degree)``: keys sampled from a polynomial give it back.
* ``assert_affine_invariant(method, times, values)``: moving the keys by ``x -> A x + b`` moves the track.
* ``assert_local_control(method, times, values, reach=2)``: moving key ``j`` changes the track only
  within ``reach`` intervals of it.

Tolerances scale with the data: ``scale_of(values) = 1 + max |values|`` and a derivative of order ``k``
carries ``1 / h^k`` (``derivative_tolerance``).
"""
from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from .kernels import Kernel, kernel
from .tracks import METHODS, Track

#: The methods whose track is continuous and passes through its keys (``step`` jumps between them,
#: ``bspline`` smooths them; ``hermite`` passes them too but only with the caller's tangents).
INTERPOLATING_METHODS = ("linear", "catmull-rom", "catmull-rom-centripetal", "catmull-rom-chordal",
                         "bspline-interp", "natural", "clamped", "kochanek-bartels")
#: The methods that need nothing but times and values (``clamped`` needs end slopes, ``hermite`` tangents).
PLAIN_METHODS = tuple(name for name in METHODS if name not in ("clamped", "hermite"))


# ----------------------------------------------------------------------------- tolerances, measurements


def scale_of(values) -> float:
    """``1 + max |values|``: the size rounding errors are relative to."""
    return 1.0 + float(np.max(np.abs(values)))


def derivative_tolerance(times, values, order: int) -> float:
    """Rounding bound for an ``order``-th derivative: ``1e-10 scale / min(h)^order``."""
    return 1e-10 * scale_of(values) / float(np.min(np.diff(times))) ** order


def make_track(method, times, values, ends="extrapolate", **extra) -> Track:
    """A track with the arguments a method needs (clamped: end slopes from the end chords; Kochanek-Bartels:
    a little tension and bias so that it differs from Catmull-Rom)."""
    values = np.asarray(values, dtype=np.float64)
    if method == "clamped" and "slopes" not in extra:
        extra["slopes"] = (values[1] - values[0], values[-1] - values[-2])
    if method == "kochanek-bartels":
        extra.setdefault("tension", 0.3)
        extra.setdefault("bias", -0.2)
    if method == "hermite" and "tangents" not in extra:
        # Given tangents (glTF's CUBICSPLINE): the three-point slopes, different on each side of a key.
        times_array = np.asarray(times, dtype=np.float64)
        slopes = (np.gradient(values, times_array, axis=0) if len(times_array) > 2 else
                  np.repeat((values[1:2] - values[:1]) / (times_array[1] - times_array[0]), len(times_array), axis=0))
        extra["tangents"] = (slopes, 0.5 * slopes + 0.5 * np.roll(slopes, 1, axis=0))
    return Track(times, values, method, ends, **extra)


def key_jumps(track: Track, order: int) -> list[tuple[int, float]]:
    """``(key, size)`` of the ``order``-th derivative's jump at every interior key (max over coordinates)."""
    return [(key, float(np.max(np.abs(np.subtract(*track.one_sided_derivatives(key, order))))))
            for key in range(1, len(track.times) - 1)]


def jumps(track: Track, order: int) -> float:
    """Largest jump of the ``order``-th derivative over the interior keys (0 with fewer than 3 keys)."""
    return max((size for _, size in key_jumps(track, order)), default=0.0)


def _method_name(method) -> str:
    return method.name if isinstance(method, Kernel) else str(method)


# ----------------------------------------------------------------------------- strategies


@st.composite
def key_times(draw, min_keys: int = 2, max_keys: int = 8, uniform: bool | None = None) -> np.ndarray:
    """Strictly increasing times starting in [-5, 5], intervals in [0.25, 3] (all equal when ``uniform``)."""
    count = draw(st.integers(min_keys, max_keys))
    start = draw(st.floats(-5, 5))
    if uniform is None:
        uniform = draw(st.booleans())
    if uniform:
        steps = np.full(count - 1, draw(st.floats(0.25, 3.0)))
    else:
        steps = np.array(draw(st.lists(st.floats(0.25, 3.0), min_size=count - 1, max_size=count - 1)))
    return start + np.concatenate([[0.0], np.cumsum(steps)])


@st.composite
def key_values(draw, count: int, shape: tuple[int, ...] = (3,), bound: float = 10.0) -> np.ndarray:
    """``count`` key values of shape ``shape`` each (``()`` for scalars), in [-bound, bound]."""
    size = count * int(np.prod(shape, dtype=np.int64))
    flat = draw(st.lists(st.floats(-bound, bound), min_size=size, max_size=size))
    return np.array(flat, dtype=np.float64).reshape((count, *shape))


@st.composite
def keyframes(draw, min_keys: int = 2, max_keys: int = 8, dims: int = 3, uniform: bool | None = None):
    """``(times, values)``: ``key_times`` and ``(K, dims)`` values in [-10, 10]."""
    times = draw(key_times(min_keys, max_keys, uniform))
    return times, draw(key_values(len(times), (dims,)))


@st.composite
def tracks(draw, methods=PLAIN_METHODS, min_keys: int = 3, max_keys: int = 8, dims: int = 3,
           uniform: bool | None = None) -> Track:
    """A ``Track`` of one of ``methods`` (names or registered kernels) on drawn keyframes."""
    method = draw(st.sampled_from(list(methods)))
    if isinstance(method, Kernel) or method not in METHODS:
        uniform = True  # a kernel convolves uniformly spaced keys
    times, values = draw(keyframes(min_keys, max_keys, dims, uniform))
    return make_track(method, times, values)


def kernels(names=("linear", "catmull-rom", "bspline", "keys")):
    """A kernel by name; ``keys`` is drawn with ``a`` in [-1, 0]."""
    plain = [kernel(name) for name in names if name != "keys"]
    options = [st.sampled_from(plain)] if plain else []
    if "keys" in names:
        options.append(st.floats(-1.0, 0.0).map(lambda a: kernel("keys", a=a)))
    return st.one_of(options)


@st.composite
def meshes(draw, max_vertices: int = 12, max_triangles: int = 16):
    """``(verts, triangles)``: vertices in [-10, 10]^3 and triangles of three distinct valid indices."""
    count = draw(st.integers(3, max_vertices))
    verts = draw(key_values(count, (3,)))
    index = st.integers(0, count - 1)
    triangle = st.lists(index, min_size=3, max_size=3, unique=True)
    triangles = np.array(draw(st.lists(triangle, min_size=1, max_size=max_triangles)), dtype=np.int64)
    return verts, triangles


@st.composite
def images(draw, max_side: int = 24, channels: int = 3) -> np.ndarray:
    """A ``uint8`` image ``(H, W, channels)``, sides 1 .. ``max_side``, from a drawn seed (fast to shrink)."""
    height, width = draw(st.integers(1, max_side)), draw(st.integers(1, max_side))
    seed = draw(st.integers(0, 2**32 - 1))
    return np.random.default_rng(seed).integers(0, 256, size=(height, width, channels), dtype=np.uint8)


# ----------------------------------------------------------------------------- checkers


def assert_passes_keys(track: Track, atol: float | None = None) -> None:
    """``track(t_k) == Q_k`` at every key, within ``atol`` (default ``1e-12 scale``)."""
    atol = 1e-12 * scale_of(track.values) if atol is None else atol
    error = np.abs(np.asarray(track(track.times)) - track.values).reshape(len(track.times), -1).max(axis=1)
    worst = int(np.argmax(error))
    if error[worst] > atol:
        raise AssertionError(
            f"{track.method}: does not pass key {worst} (t = {track.times[worst]:.6g}): misses it by "
            f"{error[worst]:.3g} > {atol:.3g}; keys missed: {int(np.sum(error > atol))} of {len(error)}")


def assert_continuity(track: Track, order: int, atol: float | None = None) -> None:
    """``C^order``: the 0th .. ``order``-th derivatives do not jump at any interior key.

    The jump is measured from the two one-sided derivatives (``Track.one_sided_derivatives``);
    the default tolerance is ``derivative_tolerance`` of each derivative order.
    """
    for k in range(order + 1):
        bound = (1e-12 * scale_of(track.values) if k == 0 else derivative_tolerance(track.times, track.values, k)) \
            if atol is None else atol
        for key, size in key_jumps(track, k):
            if size > bound:
                what = ("position", "velocity", "acceleration", "jerk")[k]
                raise AssertionError(
                    f"{track.method}: not C{order}: the {what} (derivative {k}) jumps by {size:.3g} > {bound:.3g} "
                    f"at key {key} (t = {track.times[key]:.6g})")


def assert_reproduces_polynomial(method, degree: int, times=None, dims: int = 2, seed: int = 0,
                                 samples: int = 41) -> None:
    """Keys sampled from a random polynomial of ``degree`` (phantoms on it too) give it back exactly.

    Linear reproduces degree 1, Catmull-Rom degree 2 (that is why its error on an arc is two orders
    below linear's), ``clamped`` with the true end slopes degree 3; ``natural`` and ``bspline-interp``
    only 1 (their natural ends force ``Q'' = 0``), and ``bspline`` only 1 (it smooths).
    Default times: 0 .. 6 uniformly.  The tolerance is ``1e-9`` of the polynomial's scale.
    """
    times = np.arange(7.0) if times is None else np.asarray(times, dtype=np.float64)
    rng = np.random.default_rng(seed)
    coefficients = rng.normal(size=(degree + 1, dims))

    def polynomial(t):
        t = np.asarray(t, dtype=np.float64)
        return sum(np.multiply.outer(t ** power, coefficients[power]) for power in range(degree + 1))

    name = _method_name(method)
    steps = np.diff(times)
    phantom_times = (times[0] - steps[0], times[-1] + steps[-1])
    if name in ("natural", "clamped"):
        extra = {"slopes": tuple(sum(power * t ** (power - 1) * coefficients[power] for power in range(1, degree + 1))
                                 for t in (times[0], times[-1]))} if name == "clamped" else {}
        track = Track(times, polynomial(times), method, **extra)
    else:
        track = Track(times, polynomial(times), method, "explicit", tuple(polynomial(np.array(phantom_times))))
    t = np.linspace(times[0], times[-1], samples)
    expected = polynomial(t)
    error = np.abs(np.asarray(track(t)) - expected).reshape(samples, -1).max(axis=1)
    worst = int(np.argmax(error))
    bound = 1e-9 * scale_of(expected)
    if error[worst] > bound:
        interval = int(np.clip(np.searchsorted(times, t[worst], side="right") - 1, 0, len(times) - 2))
        raise AssertionError(
            f"{name}: does not reproduce polynomials of degree {degree}: off by {error[worst]:.3g} > {bound:.3g} at "
            f"t = {t[worst]:.6g} (interval {interval}, between keys {interval} and {interval + 1})")


def assert_affine_invariant(method, times, values, seed: int = 0, samples: int = 23) -> None:
    """``Track(A Q + b)(t) == A Track(Q)(t) + b`` for a random 3x3 ``A`` and offset ``b`` (values ``(K, 3)``)."""
    values = np.asarray(values, dtype=np.float64)
    rng = np.random.default_rng(seed)
    matrix = rng.normal(size=(3, 3))
    offset = rng.normal(size=3) * 5
    t = np.linspace(times[0], times[-1], samples)
    name = _method_name(method)
    extra, moved_extra = {}, {}
    if name == "clamped":
        slopes = (values[1] - values[0], values[-1] - values[-2])
        extra, moved_extra = {"slopes": slopes}, {"slopes": (slopes[0] @ matrix.T, slopes[1] @ matrix.T)}
    track = make_track(method, times, values, **extra)
    moved = make_track(method, times, values @ matrix.T + offset, **moved_extra)
    error = np.abs(np.asarray(moved(t)) - (np.asarray(track(t)) @ matrix.T + offset)).max(axis=1)
    worst = int(np.argmax(error))
    bound = 1e-9 * scale_of(values) * (1 + np.abs(matrix).sum() + np.abs(offset).sum())
    if error[worst] > bound:
        raise AssertionError(f"{name}: not affine invariant: moving the keys by x -> A x + b moves the track to "
                             f"{error[worst]:.3g} > {bound:.3g} away from A Q(t) + b at t = {t[worst]:.6g}")


def assert_local_control(method, times, values, reach: int = 2, push: float = 1.0, samples: int = 301) -> None:
    """Moving any one key ``j`` by ``push`` changes the track only on ``(t_{j-reach}, t_{j+reach})``.

    Catmull-Rom, the B-spline and Kochanek-Bartels have reach 2, linear 1; the natural spline and the
    prefiltered B-spline are global (they fail this for every finite reach short of the whole track).
    """
    times = np.asarray(times, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    t = np.linspace(times[0], times[-1], samples)
    base = np.asarray(make_track(method, times, values)(t))
    for moved_key in range(len(times)):
        moved = values.copy()
        moved[moved_key] += push
        difference = np.abs(np.asarray(make_track(method, times, moved)(t)) - base).reshape(samples, -1).max(axis=1)
        # Exactly 0 in theory; the non-uniform B-spline's fitted basis rounds to ~1e-16 at the knots.
        changed = difference > 1e-13 * (scale_of(values) + push)
        low = times[moved_key - reach] if moved_key >= reach else -np.inf
        high = times[moved_key + reach] if moved_key + reach < len(times) else np.inf
        outside = changed & ((t <= low) | (t >= high))
        if np.any(outside):
            where = int(np.flatnonzero(outside)[0])
            raise AssertionError(
                f"{_method_name(method)}: no local control of reach {reach}: moving key {moved_key} "
                f"(t = {times[moved_key]:.6g}) by {push:g} changes the track by {difference[where]:.3g} at "
                f"t = {t[where]:.6g}, outside ({low:.6g}, {high:.6g})")
