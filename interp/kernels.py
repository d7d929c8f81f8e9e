"""Reconstruction kernels: one value object for time and for space.

A kernel ``w(x)`` turns uniformly spaced samples ``f[k]`` into a continuous
signal::

    f(x) = sum_k  c[k] * w(x - k)

where ``c = f`` for an interpolating kernel and ``c = prefilter(f)`` for the
cubic B-spline used as an interpolator.  Uniformly spaced keyframes are such
a signal along time, and an image row is one along x: in-betweening ``n``
frames per interval is upsampling the key sequence by ``n + 1`` in time, and
resizing an image is resampling its rows and columns.  That is why
``interp.Track`` and ``imaging.resize`` take the very same ``Kernel`` objects.

On the interval between keys ``i`` and ``i + 1`` at fraction ``u`` in [0, 1)
a kernel of support 2 uses the four taps ``i-1, i, i+1, i+2`` with weights::

    [w(u + 1), w(u), w(u - 1), w(u - 2)] = [1 u u^2 u^3] @ basis

``Kernel.basis()`` returns that 4x4 matrix; for Catmull-Rom it is the seed's
``1/2 [[0,2,0,0],[-1,0,1,0],[2,-5,4,-1],[-1,3,-3,1]]`` and for the uniform
cubic B-spline the seed's matrix (written there for ``[t^3 t^2 t 1]``) with
its rows reversed, over 6.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable

import numpy as np


class KernelError(ValueError):
    """An unknown kernel name or a parameter out of range."""


@dataclass(frozen=True)
class Kernel:
    """A reconstruction kernel as a value.

    Attributes:
        name: the name ``interp.kernel`` knows it by.
        support: radius ``r``: ``w(x) = 0`` for ``|x| >= r``.
        weight: vectorised ``w(x)`` on a float array of offsets.
        interpolating: the reconstruction passes through the samples.  For
            kernels without a prefilter this means ``w(0) = 1`` and
            ``w(n) = 0`` at every other integer; for ``bspline-interp`` it
            holds after the prefilter (``w`` itself is the B-spline).
        continuity: ``k`` such that the reconstruction is C^k (-1: not even
            continuous, as the box).
        prefilter_poles: poles of the recursive prefilter that turns samples
            into coefficients (``(sqrt(3) - 2,)`` for the cubic B-spline);
            empty when the samples are the coefficients.
        params: the parameters the kernel was built with (``a`` for Keys).
    """

    name: str
    support: float
    weight: Callable[[np.ndarray], np.ndarray] = field(repr=False, compare=False)
    interpolating: bool
    continuity: int
    prefilter_poles: tuple[float, ...] = ()
    params: tuple[tuple[str, float], ...] = ()

    def __call__(self, offsets) -> np.ndarray:
        """Weights ``w(x)`` for an array of offsets ``x`` (any shape)."""
        return self.weight(np.asarray(offsets, dtype=np.float64))

    @property
    def taps(self) -> int:
        """Width of the sample window around one point at unit scale: ``2 * ceil(support)``.

        An upper bound on the samples with a nonzero weight: the box's window has 2 slots, one of them 0.
        """
        return 2 * int(np.ceil(self.support))

    @property
    def has_prefilter(self) -> bool:
        """True when samples must be prefiltered into coefficients first (``bspline-interp``)."""
        return bool(self.prefilter_poles)

    def basis(self) -> np.ndarray:
        """The 4x4 matrix ``B`` with ``weights(u) = [1 u u^2 u^3] @ B``.

        Rows are powers of ``u``; columns the taps ``i-1, i, i+1, i+2``.  Only
        defined for piecewise-cubic kernels of support at most 2; it is found by
        sampling the weights at four fractions and solving the Vandermonde
        system, which is exact for cubic pieces (up to rounding).
        """
        if self.support > 2:
            raise KernelError(f"kernel {self.name!r} is not a piecewise cubic of support <= 2: no 4x4 basis")
        return fit_power_basis(self.tap_weights(BASIS_FRACTIONS))

    def tap_weights(self, fractions) -> np.ndarray:
        """Weights of the four taps ``i-1 .. i+2`` at fractions ``u`` (shape ``u.shape + (4,)``)."""
        fractions = np.asarray(fractions, dtype=np.float64)
        return self(fractions[..., None] - np.arange(-1, 3))


#: Four fractions inside (0, 1) at which a cubic piece is sampled to recover it (any four distinct ones would do).
BASIS_FRACTIONS = np.array([0.125, 0.375, 0.625, 0.875])


def fit_power_basis(weights_at_fractions: np.ndarray) -> np.ndarray:
    """The matrix ``B`` with ``[1 u u^2 u^3] @ B = weights(u)``, from the weights at ``BASIS_FRACTIONS``.

    ``weights_at_fractions[..., f, j]`` is tap ``j``'s weight at ``BASIS_FRACTIONS[f]`` (leading axes:
    one matrix per interval).  Solving the Vandermonde system ``V B = weights``, ``V[f, p] = u_f^p``,
    is exact for cubic pieces (up to rounding).  Cost: one 4x4 solve per matrix.
    """
    vandermonde = BASIS_FRACTIONS[:, None] ** np.arange(4)[None, :]
    return np.linalg.solve(vandermonde, np.asarray(weights_at_fractions, dtype=np.float64))


def _box(x: np.ndarray) -> np.ndarray:
    # Half-open [-1/2, 1/2) so that a sample exactly between two pixels takes one, not both.
    return ((x >= -0.5) & (x < 0.5)).astype(np.float64)


def _tent(x: np.ndarray) -> np.ndarray:
    return np.maximum(0.0, 1.0 - np.abs(x))


def _keys(a: float) -> Callable[[np.ndarray], np.ndarray]:
    """Keys (1981) cubic convolution.

    w(x) = (a+2)|x|^3 - (a+3)|x|^2 + 1          for |x| < 1
           a|x|^3 - 5a|x|^2 + 8a|x| - 4a         for 1 <= |x| < 2
           0                                     otherwise
    C1 for every a; a = -1/2 reproduces quadratics and equals Catmull-Rom.
    """

    def weight(x: np.ndarray) -> np.ndarray:
        ax = np.abs(x)
        inner = ((a + 2.0) * ax - (a + 3.0)) * ax * ax + 1.0
        outer = ((a * ax - 5.0 * a) * ax + 8.0 * a) * ax - 4.0 * a
        return np.where(ax < 1.0, inner, np.where(ax < 2.0, outer, 0.0))

    return weight


def _cubic_bspline(x: np.ndarray) -> np.ndarray:
    """Uniform cubic B-spline: (4 - 6x^2 + 3|x|^3)/6 on |x| < 1, (2 - |x|)^3/6 on 1 <= |x| < 2."""
    ax = np.abs(x)
    inner = (4.0 - 6.0 * ax * ax + 3.0 * ax ** 3) / 6.0
    outer = (2.0 - ax) ** 3 / 6.0
    return np.where(ax < 1.0, inner, np.where(ax < 2.0, outer, 0.0))


def _lanczos(lobes: int) -> Callable[[np.ndarray], np.ndarray]:
    """Lanczos window: sinc(x) sinc(x / lobes) on |x| < lobes (np.sinc is the normalised sinc)."""

    def weight(x: np.ndarray) -> np.ndarray:
        return np.where(np.abs(x) < lobes, np.sinc(x) * np.sinc(x / lobes), 0.0)

    return weight


#: The pole of the cubic B-spline's interpolation prefilter: the root of z^2 + 4 z + 1 = 0 inside the unit circle.
BSPLINE3_POLE = float(np.sqrt(3.0) - 2.0)

KERNEL_NAMES = ("nearest", "linear", "catmull-rom", "keys", "bspline", "bspline-interp", "lanczos3")


def kernel(name: str | Kernel, **params) -> Kernel:
    """Look a kernel up by name; a ``Kernel`` passes through unchanged.

    ============== ============================================ ======= ============= =====
    name           w(x) on the support                          support passes keys?  C^k
    ============== ============================================ ======= ============= =====
    nearest        1 on [-1/2, 1/2)                              1/2     yes           -1
    linear         1 - |x|                                       1       yes           0
    catmull-rom    Keys with a = -1/2 (see ``_keys``)            2       yes           1
    keys           Keys cubic convolution, ``a`` in [-3, 0]      2       yes           1
    bspline        (4 - 6x^2 + 3|x|^3)/6, (2 - |x|)^3/6          2       no (smooths)  2
    bspline-interp bspline after the prefilter (pole sqrt3 - 2)  2       yes           2
    lanczos3       sinc(x) sinc(x/3)                             3       yes           1
    ============== ============================================ ======= ============= =====

    ``keys`` takes ``a`` (default -0.5, i.e. Catmull-Rom; -0.75 is OpenCV's).
    Cost of a reconstructed point: at most ``kernel.taps`` multiply-adds per channel
    (4 for the cubics, 6 for lanczos3, 1 for the box), plus the prefilter's ~4 per
    sample for ``bspline-interp``.
    """
    if isinstance(name, Kernel):
        if params:
            raise KernelError(f"kernel {name.name!r} is already built; parameters {sorted(params)} cannot apply")
        return name
    if not isinstance(name, str):
        raise KernelError(f"kernel must be a name or a Kernel, got {type(name).__name__}")
    allowed = {"keys": {"a"}}.get(name, set())
    unknown = set(params) - allowed
    if unknown:
        raise KernelError(f"kernel {name!r} takes no parameter {sorted(unknown)[0]!r}")
    if name == "nearest":
        return Kernel("nearest", 0.5, _box, True, -1)
    if name == "linear":
        return Kernel("linear", 1.0, _tent, True, 0)
    if name == "catmull-rom":
        return Kernel("catmull-rom", 2.0, _keys(-0.5), True, 1, params=(("a", -0.5),))
    if name == "keys":
        a = float(params.get("a", -0.5))
        if not np.isfinite(a) or not -3.0 <= a <= 0.0:
            raise KernelError(f"kernel 'keys': parameter a={params.get('a')!r} must be finite, in [-3, 0]")
        return Kernel("keys", 2.0, _keys(a), True, 1, params=(("a", a),))
    if name == "bspline":
        return Kernel("bspline", 2.0, _cubic_bspline, False, 2)
    if name == "bspline-interp":
        return Kernel("bspline-interp", 2.0, _cubic_bspline, True, 2, prefilter_poles=(BSPLINE3_POLE,))
    if name == "lanczos3":
        return Kernel("lanczos3", 3.0, _lanczos(3), True, 1)
    registered = registered_kernel(name)
    if registered is not None:
        return registered
    known = ", ".join(KERNEL_NAMES + tuple(REGISTRY.kernels))
    raise KernelError(f"unknown kernel {name!r}; known: {known} (or 'module:attribute' naming a basis or w(x))")


# ----------------------------------------------------------------------------- bring your own kernel


@dataclass
class KernelRegistry:
    """Kernels registered by name with ``register_kernel``: the one place a student's kernel is kept.

    ``interp.kernel(name)``, ``interp.Track(..., method=name)`` and ``tweenlab experiment
    --methods name`` all look names up here after the built-in ones.
    """

    kernels: dict[str, Kernel] = field(default_factory=dict)


#: The process's registry (a name lookup needs one place to look; tests may ``clear()`` its dict).
REGISTRY = KernelRegistry()


def kernel_from_basis(name: str, basis) -> Kernel:
    """A ``Kernel`` from a 4x4 matrix ``B`` with ``[w(u+1), w(u), w(u-1), w(u-2)] = [1 u u^2 u^3] @ B``.

    Rows are powers of ``u``, columns the taps ``i-1 .. i+2`` (the layout of ``Kernel.basis()``).
    The weight at offset ``x`` in [-2, 2) is column ``j = 1 - floor(x)`` at ``u = x - floor(x)``;
    ``interpolating`` and ``continuity`` are measured from the pieces (``basis_continuity``).
    """
    matrix = np.asarray(basis, dtype=np.float64)
    if matrix.shape != (4, 4) or not np.all(np.isfinite(matrix)):
        raise KernelError(f"kernel {name!r}: a basis must be a finite 4x4 matrix, got shape {matrix.shape}")
    matrix = matrix.copy()
    matrix.setflags(write=False)

    def weight(x: np.ndarray) -> np.ndarray:
        floor = np.floor(x)
        column = (1 - floor).astype(np.int64)
        u = x - floor
        inside = (column >= 0) & (column <= 3)
        powers = u[..., None] ** np.arange(4)
        values = np.einsum("...p,p...->...", powers, matrix[:, np.clip(column, 0, 3)])
        return np.where(inside, values, 0.0)

    return Kernel(name, 2.0, weight, _passes_samples(weight, 2.0), basis_continuity(matrix))


def _passes_samples(weight: Callable[[np.ndarray], np.ndarray], support: float) -> bool:
    """Whether ``w(0) = 1`` and ``w(k) = 0`` at every other integer ``|k| <= ceil(support)`` (to 1e-12)."""
    reach = np.ceil(support)
    offsets = np.arange(-reach, reach + 1)
    return bool(np.allclose(weight(offsets), (offsets == 0).astype(np.float64), atol=1e-12))


def basis_continuity(basis: np.ndarray, atol: float = 1e-9) -> int:
    """Largest ``k`` (-1 .. 2) such that the kernel of this 4x4 basis is C^k at its knots -2, -1, 0, 1, 2.

    Piece ``j`` covers ``x = u + 1 - j``, u in [0, 1); at each knot the k-th derivatives of the two
    pieces that meet (0 beyond the support) are compared.
    """
    def derivative(j: int, u: float, order: int) -> float:
        if not 0 <= j <= 3:
            return 0.0
        total = 0.0
        for power in range(order, 4):
            falling = float(np.prod(np.arange(power - order + 1, power + 1))) if order else 1.0
            total += basis[power, j] * falling * u ** (power - order)
        return total

    for order in range(3):
        # At knot x = 1 - j the piece j starts (u = 0) and piece j + 1 ends (u = 1).
        for j in range(-1, 4):
            if abs(derivative(j, 0.0, order) - derivative(j + 1, 1.0, order)) > atol:
                return order - 1
    return 2


def register_kernel(name: str, kernel_or_basis, *, support: float = 2.0, interpolating: bool | None = None,
                    continuity: int | None = None) -> Kernel:
    """Register a student's kernel under ``name`` and return it as a ``Kernel``.

    ``kernel_or_basis`` is a ``Kernel``, a 4x4 basis (see ``kernel_from_basis``) or a weight
    function ``w(x)`` on an array of offsets.  For a function of ``support`` <= 2 the basis is
    fitted from it (exact when it is a piecewise cubic) and continuity measured from that; for a
    wider one give ``continuity``.  ``interpolating`` is measured (``w(0) = 1``, 0 at the other
    integers) unless given.  A built-in name cannot be replaced; registering a name again replaces
    the student's earlier kernel.  The kernel then runs through ``interp.Track`` (uniform times),
    ``interp.testing``'s checkers, ``imaging.resize`` and ``tweenlab experiment --methods NAME``.
    """
    from .tracks import METHODS  # late: tracks imports this module

    if not isinstance(name, str) or not name or name in KERNEL_NAMES or name in METHODS:
        raise KernelError(f"register_kernel: name {name!r} must be a new non-empty string, not a built-in kernel or method")
    if isinstance(kernel_or_basis, Kernel):
        built = Kernel(name, kernel_or_basis.support, kernel_or_basis.weight, kernel_or_basis.interpolating,
                       kernel_or_basis.continuity, kernel_or_basis.prefilter_poles, kernel_or_basis.params)
    elif callable(kernel_or_basis):
        function = kernel_or_basis
        if not (np.isfinite(support) and 0 < support):
            raise KernelError(f"register_kernel {name!r}: support={support!r} must be positive")

        def weight(x: np.ndarray) -> np.ndarray:
            return np.where(np.abs(x) < support, np.asarray(function(x), dtype=np.float64), 0.0)

        measured = None
        if support <= 2:
            probe = Kernel(name, support, weight, False, 0)
            measured = basis_continuity(probe.basis())
        if continuity is None and measured is None:
            raise KernelError(f"register_kernel {name!r}: support {support} > 2; give continuity=")
        built = Kernel(name, float(support), weight, _passes_samples(weight, support),
                       measured if continuity is None else int(continuity))
    else:
        built = kernel_from_basis(name, kernel_or_basis)
    if interpolating is not None or continuity is not None:
        built = Kernel(name, built.support, built.weight,
                       built.interpolating if interpolating is None else bool(interpolating),
                       built.continuity if continuity is None else int(continuity), built.prefilter_poles, built.params)
    REGISTRY.kernels[name] = built
    return built


def registered_kernel(name: str) -> Kernel | None:
    """The kernel registered as ``name``, or for ``"module:attribute"`` the imported basis, ``w(x)`` or
    ``Kernel`` registered under that name on first use; ``None`` for an unknown plain name."""
    if not isinstance(name, str):
        return None
    if name in REGISTRY.kernels:
        return REGISTRY.kernels[name]
    if ":" not in name:
        return None
    module_name, _, attribute = name.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise KernelError(f"kernel {name!r}: cannot import module {module_name!r} ({error})") from None
    if not hasattr(module, attribute):
        raise KernelError(f"kernel {name!r}: module {module_name!r} has no attribute {attribute!r}")
    return register_kernel(name, getattr(module, attribute))
