"""Plots: a tracked point's position, velocity and acceleration per method, and the kernels in two domains.

matplotlib is optional (``pip install 'tweenlab[plots]'``); ``require_matplotlib``
raises ``PlotsUnavailable`` with that line when it is missing.  Figures are
built with ``matplotlib.figure.Figure`` and the Agg canvas directly, not
``pyplot``, so nothing global is touched and no display is needed.

What the motion plot shows (C0, C1, C2 made visible): for each method the
tracked point's coordinate over time (top), its velocity (middle) and its
acceleration (bottom), beside the exact motion.  Linear's velocity jumps at
every key (C0); Catmull-Rom's velocity is continuous but its acceleration jumps
(C1); the B-splines and the natural spline have continuous acceleration (C2).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from .motion import RollingMotion, check_parts, pose_mesh

INSTALL_HINT = "matplotlib is not installed; install the plots extra: python -m pip install 'tweenlab[plots]'"
PLOT_METHODS = ("linear", "catmull-rom", "bspline", "bspline-interp", "natural")
#: Kernels on the two-domain figure; bspline-interp is drawn as its cardinal (prefiltered) kernel.
FIGURE_KERNELS = ("nearest", "linear", "catmull-rom", "keys-0.75", "bspline", "bspline-interp", "lanczos3")
#: The files ``write_plots`` writes, by role: what ``tweenlab plot --force`` may remove from its folder.
PLOT_FILES = {"motion": "motion.png", "bounce": "bounce.png", "kernels": "kernels.png"}
#: Samples per unit time on the dense curves (enough to draw a jump as a jump).
DENSITY = 200


class PlotsUnavailable(ValueError):
    """matplotlib is missing: the message says how to install it."""


class PlotError(ValueError):
    """A plot request that cannot be drawn."""


def require_matplotlib():
    """Import matplotlib's Figure and Agg canvas, or raise ``PlotsUnavailable`` with the install line."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise PlotsUnavailable(INSTALL_HINT) from None
    return Figure, FigureCanvasAgg


@dataclass(frozen=True)
class MotionCurves:
    """Dense samples of one tracked coordinate: exact and per method, each (value, velocity, acceleration)."""

    label: str
    times: np.ndarray
    key_times: np.ndarray
    key_values: np.ndarray
    exact: tuple[np.ndarray, np.ndarray, np.ndarray]
    methods: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]


def _make_track(key_times, values, method, phantoms):
    import interp

    if method == "natural":
        # It sets its own end conditions (zero second derivative): no phantom keys.
        return interp.Track(key_times, values, method=method)
    return interp.Track(key_times, values, method=method, ends="explicit", phantoms=phantoms)


def _curves_of(track, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return track(times), track.derivative(times, 1), track.derivative(times, 2)


def rim_point_curves(mesh=None, keys: int = 5, angle: float = 30.0, step: float = 2.0,
                     methods: Sequence[str] = PLOT_METHODS, wheel: str = "frw", axis: int = 1) -> MotionCurves:
    """The height (``axis=1``; 2 for z) of a point on a wheel's rim under the seed's rolling motion.

    The tracked point is the wheel's vertex farthest from its axle (the tread),
    the highest of those at rest.  Keys are its exact positions; phantoms exact
    (the seed's explicit ends); ``pose`` is the exact motion itself here, since
    the motion is linear in its parameters.
    """
    if mesh is None:
        from .sequence import load_mesh

        mesh = load_mesh(None)
    motion = RollingMotion(angle, step)
    check_parts(mesh, motion.part_names, "the plot's motion")
    members = np.flatnonzero(mesh.vertex_parts == mesh.part_index(wheel))
    pivot = mesh.part_pivots[mesh.part_index(wheel)]
    radial = np.linalg.norm(mesh.positions[members, 1:] - pivot[1:], axis=1)
    rim = members[radial >= radial.max() * (1 - 1e-6)]
    vertex = int(rim[np.argmax(mesh.positions[rim, 1])])

    def exact_point(t: float) -> np.ndarray:
        return pose_mesh(mesh, motion.pose(t))[vertex]

    key_times = np.arange(keys, dtype=np.float64)
    key_values = np.array([exact_point(t)[axis] for t in key_times])
    phantoms = (exact_point(-1.0)[axis], exact_point(float(keys))[axis])
    times = np.linspace(0.0, keys - 1.0, int(DENSITY * (keys - 1)) + 1)
    # The exact motion is known at any time, so its derivatives are central differences of step h
    # around each sample (error O(h^2), 1e-6 here), with no one-sided edge at the ends.
    h = 1e-3
    around = np.array([[exact_point(t + offset * h)[axis] for offset in (-1, 0, 1)] for t in times])
    exact = (around[:, 1], (around[:, 2] - around[:, 0]) / (2 * h),
             (around[:, 2] - 2 * around[:, 1] + around[:, 0]) / (h * h))
    curves = {name: _curves_of(_make_track(key_times, key_values, name, phantoms), times) for name in methods}
    label = f"{'xyz'[axis]} of a rim point of {wheel} (model units)"
    return MotionCurves(label, times, key_times, key_values, exact, curves)


@dataclass(frozen=True)
class RimPaths:
    """A rim point's (y, z) about the exact axle, exact and per method, over ``times`` (the shrink made visible)."""

    radius: float
    times: np.ndarray
    key_times: np.ndarray
    exact: np.ndarray
    methods: dict[str, np.ndarray]


def rim_paths(mesh=None, keys: int = 13, angle: float = 30.0, step: float = 2.0,
              methods: Sequence[str] = PLOT_METHODS, wheel: str = "frw") -> RimPaths:
    """The tread point of ``rim_point_curves`` in the y-z plane, minus the exact axle position at each time.

    The exact path is then a circle of the point's radius; an interpolated one shows what the frames hide:
    linear's chords (sagitta ``r (1 - cos(theta/2))``), the B-spline's smaller circle (``(4 + 2 cos theta)/6``
    at the keys).  Keys are the exact positions, phantoms exact (the seed's explicit ends).
    """
    if mesh is None:
        from .sequence import load_mesh

        mesh = load_mesh(None)
    motion = RollingMotion(angle, step)
    check_parts(mesh, motion.part_names, "the plot's motion")
    members = np.flatnonzero(mesh.vertex_parts == mesh.part_index(wheel))
    pivot = np.asarray(mesh.part_pivots[mesh.part_index(wheel)], dtype=np.float64)
    radial = np.linalg.norm(mesh.positions[members, 1:] - pivot[1:], axis=1)
    rim = members[radial >= radial.max() * (1 - 1e-6)]
    vertex = int(rim[np.argmax(mesh.positions[rim, 1])])

    def axle(t):
        return pivot[1:] + np.asarray(motion.pose(float(t)).translation, dtype=np.float64)[1:]

    def exact_point(t: float) -> np.ndarray:
        return pose_mesh(mesh, motion.pose(t))[vertex, 1:]

    key_times = np.arange(keys, dtype=np.float64)
    key_values = np.stack([exact_point(t) for t in key_times])
    phantoms = (exact_point(-1.0), exact_point(float(keys)))
    times = np.linspace(0.0, keys - 1.0, int(DENSITY * (keys - 1)) + 1)
    axles = np.stack([axle(t) for t in times])
    exact = np.stack([exact_point(t) for t in times]) - axles
    paths = {name: _make_track(key_times, key_values, name, phantoms)(times) - axles for name in methods}
    return RimPaths(float(radial.max()), times, key_times, exact, paths)


def rim_circle_figure(paths: RimPaths, magnify: float = 10.0):
    """One small panel per method: its rim path against the true circle, radial error magnified ``magnify`` times."""
    Figure, _ = require_matplotlib()
    names = list(paths.methods)
    figure = Figure(figsize=(2.6 * max(len(names), 1), 3.0), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, max(len(names), 1)))
    circle = np.linspace(0, 2 * np.pi, 361)
    r = paths.radius
    for ax, name in zip(axes, names):
        yz = paths.methods[name]
        rho = np.linalg.norm(yz, axis=1)
        shown = yz * ((r + magnify * (rho - r)) / np.where(rho > 0, rho, 1.0))[:, None]
        ax.plot(r * np.cos(circle), r * np.sin(circle), color="black", linewidth=2.0, alpha=0.3)
        ax.plot(shown[:, 1], shown[:, 0], linewidth=1.2)
        ax.set_title(f"{name}: {100 * (rho.min() / r - 1):+.2f} .. {100 * (rho.max() / r - 1):+.2f} %", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    figure.suptitle(f"a rim point about the exact axle (z across, y up), radial error x{magnify:g}; grey: the true "
                    "circle", fontsize=9)
    return figure


def bounce_curves(keys: int = 5, height: float = 1.0, methods: Sequence[str] = PLOT_METHODS) -> MotionCurves:
    """The seed's bouncing ball: keys alternate ground (y = 0) and apex (y = height), one time unit apart.

    Exact motion: a parabola per bounce, ``y = height (1 - (t - apex)^2)`` for
    ``|t - apex| <= 1``; the velocity is 0 at every apex and reverses at every
    contact.  Phantoms: the exact heights one key beyond each end.
    """
    if keys < 2:
        raise PlotError(f"--keys {keys}: a bounce needs at least 2 keys")

    def phase_of(t):
        return np.mod(np.asarray(t, dtype=np.float64), 2.0) - 1.0  # apexes at odd times, contacts at even times

    def exact_height(t):
        phase = phase_of(t)
        return height * (1.0 - phase * phase)

    key_times = np.arange(keys, dtype=np.float64)
    key_values = exact_height(key_times)
    phantoms = (float(exact_height(-1.0)), float(exact_height(float(keys))))
    times = np.linspace(0.0, keys - 1.0, int(DENSITY * (keys - 1)) + 1)
    # Velocity -2 h phase, acceleration -2 h (gravity); the reversal at each contact is an impulse, not drawn.
    exact = (exact_height(times), -2.0 * height * phase_of(times), np.full_like(times, -2.0 * height))
    curves = {name: _curves_of(_make_track(key_times, key_values, name, phantoms), times) for name in methods}
    return MotionCurves("height of the ball", times, key_times, key_values, exact, curves)


ROLLING_CAPTION = ("time (key intervals); dotted lines are keys: linear's velocity jumps there (C0), "
                   "Catmull-Rom's acceleration jumps (C1), the cubic splines' does not (C2)")
BOUNCE_CAPTION = ("time (key intervals): at each apex the true velocity is 0; at each contact it reverses, a corner "
                  "that only linear keeps: the C1 and C2 curves round it off, the B-spline also flattens the bounce")


def motion_figure(curves: MotionCurves, title: str, caption: str = ROLLING_CAPTION):
    """Three stacked panels: position, velocity, acceleration of ``curves``, exact in grey."""
    Figure, _ = require_matplotlib()
    figure = Figure(figsize=(9.0, 8.5), layout="constrained")
    axes = figure.subplots(3, 1, sharex=True)
    names = ("position", "velocity (per key interval)", "acceleration (per key interval^2)")
    for row, (ax, name) in enumerate(zip(axes, names)):
        ax.plot(curves.times, curves.exact[row], color="black", linewidth=2.4, alpha=0.35, label="exact")
        for method, values in curves.methods.items():
            ax.plot(curves.times, values[row], linewidth=1.3, label=method)
        for key_time in curves.key_times:
            ax.axvline(key_time, color="grey", linewidth=0.6, linestyle=":")
        if row == 0:
            ax.plot(curves.key_times, curves.key_values, "o", color="black", markersize=5, label="keys")
        ax.set_ylabel(name)
        ax.grid(alpha=0.25)
    axes[0].set_title(f"{title}: {curves.label}")
    axes[0].legend(loc="best", fontsize=8, ncol=4)
    axes[-1].set_xlabel(caption, fontsize=8)
    return figure


def _kernel_weights(name: str, offsets: np.ndarray) -> np.ndarray:
    import interp

    if name == "keys-0.75":
        return interp.kernel("keys", a=-0.75)(offsets)
    if name == "bspline-interp":
        return cardinal_bspline(offsets)
    return interp.kernel(name)(offsets)


def cardinal_bspline(offsets: np.ndarray, reach: int = 24) -> np.ndarray:
    """The prefiltered cubic B-spline as one kernel: ``eta(x) = sum_k c_k beta(x - k)``, ``c = prefilter(delta)``.

    It interpolates (``eta(0) = 1``, ``eta(n) = 0``) and has infinite support
    with ripples that decay as ``|sqrt(3) - 2|^|x|``; ``reach`` samples each
    side keep it to 1e-13.
    """
    import interp

    delta = np.zeros(2 * reach + 1)
    delta[reach] = 1.0
    coefficients = interp.bspline_coefficients(delta, boundary="mirror")
    spline = interp.kernel("bspline")
    positions = np.arange(-reach, reach + 1)
    return np.sum(coefficients[None, :] * spline(np.asarray(offsets)[:, None] - positions[None, :]), axis=1)


def frequency_response(name: str, frequencies: np.ndarray) -> np.ndarray:
    """``H(f) = integral w(x) exp(-2 pi i f x) dx`` (real: the kernels are symmetric), by a fine Riemann sum.

    For the prefiltered B-spline it is ``sinc^4(f) / ((4 + 2 cos 2 pi f) / 6)``:
    the B-spline's response divided by that of its samples.
    """
    if name == "bspline-interp":
        return np.sinc(frequencies) ** 4 / ((4.0 + 2.0 * np.cos(2.0 * np.pi * frequencies)) / 6.0)
    step = 1.0 / 512
    offsets = np.arange(-4.0, 4.0, step) + step / 2
    weights = _kernel_weights(name, offsets)
    return np.cos(2.0 * np.pi * frequencies[:, None] * offsets[None, :]) @ weights * step


def kernels_figure(names: Sequence[str] = FIGURE_KERNELS):
    """One kernel, two domains: each kernel's shape w(x) (left) and its frequency response |H(f)| (right)."""
    Figure, _ = require_matplotlib()
    figure = Figure(figsize=(11.0, 4.6), layout="constrained")
    left, right = figure.subplots(1, 2)
    offsets = np.linspace(-3.0, 3.0, 1201)
    frequencies = np.linspace(0.0, 1.5, 601)
    for name in names:
        left.plot(offsets, _kernel_weights(name, offsets), linewidth=1.3, label=name)
        right.plot(frequencies, np.abs(frequency_response(name, frequencies)), linewidth=1.3, label=name)
    left.axhline(0.0, color="grey", linewidth=0.6)
    left.set_xticks(np.arange(-3, 4))
    left.set_xlabel("offset x (key intervals = pixels)")
    left.set_ylabel("weight w(x)")
    left.set_title("the kernel: weight of a key (or pixel) at distance x")
    left.grid(alpha=0.25)
    left.legend(fontsize=8)
    right.axvline(0.5, color="grey", linewidth=0.8, linestyle="--")
    right.text(0.51, 1.02, "Nyquist", fontsize=8, color="grey")
    right.set_xlabel("frequency f (cycles per key interval = per pixel)")
    right.set_ylabel("|H(f)|")
    right.set_title("its frequency response: ideal is 1 below 0.5, 0 above")
    right.grid(alpha=0.25)
    figure.suptitle("One kernel, two domains: the same weights in-between keys in time and resample pixels in space")
    return figure


def save_figure(figure, path: str | Path, dpi: int = 110) -> Path:
    """Render ``figure`` with the Agg canvas to a PNG, atomically."""
    from imaging import atomic_output

    _, FigureCanvasAgg = require_matplotlib()
    FigureCanvasAgg(figure)
    path = Path(path)
    with atomic_output(path) as temporary:
        figure.savefig(temporary, format="png", dpi=dpi)
    return path


def write_plots(out_dir: str | Path, mesh=None, bounce: bool = False, keys: int = 5, angle: float = 30.0,
                step: float = 2.0, methods: Sequence[str] = PLOT_METHODS, kernels: bool = True) -> dict[str, Path]:
    """Write ``motion.png`` (a rim point; with ``bounce`` instead ``bounce.png``, the ball) and ``kernels.png``
    (``PLOT_FILES``); return their paths by role."""
    require_matplotlib()
    check_plot_request(methods, keys)
    out_dir = Path(out_dir)
    paths = {}
    if bounce:
        paths["bounce"] = save_figure(motion_figure(bounce_curves(keys, methods=methods), "bouncing ball",
                                                    BOUNCE_CAPTION),
                                      out_dir / PLOT_FILES["bounce"])
    else:
        rim = rim_point_curves(mesh, keys=keys, angle=angle, step=step, methods=methods)
        paths["motion"] = save_figure(motion_figure(rim, "rolling wheel"), out_dir / PLOT_FILES["motion"])
    if kernels:
        paths["kernels"] = save_figure(kernels_figure(), out_dir / PLOT_FILES["kernels"])
    return paths


def check_plot_request(methods: Sequence[str], keys: int) -> None:
    """Raise ``PlotError`` for an unknown method or fewer than 2 keys (before any file or folder is made)."""
    import interp

    # Every track method but clamped, which needs end slopes that a plot has no source for.
    known = tuple(name for name in interp.METHODS if name != "clamped")
    for name in methods:
        if name not in known and interp.kernels.registered_kernel(name) is None:
            raise PlotError(f"--methods: unknown method {name!r}; known: {', '.join(known)}")
    if keys < 2:
        raise PlotError(f"--keys {keys}: at least 2 keys")
