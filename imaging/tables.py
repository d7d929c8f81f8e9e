"""Per-axis weight tables: the only place where kernels are evaluated.

The pixel-area convention (Pillow, OpenCV, ``scipy.ndimage.zoom(grid_mode=True)``):
pixel ``k`` covers ``[k, k + 1)`` and its sample sits at its centre ``k + 1/2``.
Resizing a line of ``n_in`` pixels to ``n_out`` pixels maps the centre of output
pixel ``i`` onto the input at ``(i + 1/2) / scale`` with ``scale = n_out / n_in``,
so in *index* coordinates (sample ``k`` at ``x = k``) output pixel ``i`` samples::

    x_in(i) = (i + 0.5) / scale - 0.5

(see docs/imaging.md for the picture).  The value there is::

    out[i] = sum_k  w((k - x_in(i)) / stretch) * f[k]  /  sum_k w((k - x_in(i)) / stretch)

with ``stretch = max(1, 1 / scale)`` when antialiasing (the kernel widens by the
downscale factor, so it low-passes before it samples, as Pillow does) and
``stretch = 1`` without (point sampling, as OpenCV's INTER_LINEAR/INTER_CUBIC and
scipy's zoom).  Taps are the integers ``k`` with ``|k - x_in(i)| <= support * stretch``.

A table stores, for every output pixel, the first tap index and ``taps``
normalised weights (zeros past the last real tap), so the numba passes only
multiply and add.  Cost: ``n_out * taps`` kernel evaluations, once per axis.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import interp
from interp.prefilter import PAD_MODES as PREFILTER_PAD_MODES
from interp.prefilter import horizon_for

from .errors import ImageError

#: Boundary rules.  Names follow scipy.ndimage except ``edge`` (Pillow's rule):
#:   edge     taps past the border are dropped and the remaining weights renormalised
#:            (Pillow's resample; for bspline-interp, whose prefilter needs samples beyond
#:            the border, the samples are clamped instead, as ``nearest``)
#:   nearest  a a a | a b c d | d d d   clamp (scipy 'nearest', OpenCV BORDER_REPLICATE)
#:   reflect  c b a | a b c d | d c b   half-sample symmetric (scipy 'reflect' = 'grid-mirror',
#:            OpenCV BORDER_REFLECT)
#:   mirror   d c b | a b c d | c b a   whole-sample symmetric (scipy 'mirror', OpenCV BORDER_REFLECT_101)
#:   wrap     b c d | a b c d | a b c   periodic (scipy 'grid-wrap', OpenCV BORDER_WRAP)
#:   constant k k k | a b c d | k k k   the value ``cval`` (scipy 'grid-constant', OpenCV BORDER_CONSTANT)
BOUNDARIES = ("edge", "nearest", "reflect", "mirror", "wrap", "constant")

#: Named option sets: the defaults of ``imaging.resize(..., convention=NAME)``.
#:   pillow   Pillow's ``Image.resize``: Keys a = -1/2 (catmull-rom), taps past the border dropped and the
#:            rest renormalised (``edge``), output side ``floor(n * scale + 1/2)``.
#:   matlab   MATLAB's ``imresize(..., 'bicubic')``: Keys a = -1/2, the kernel stretched by the factor when
#:            shrinking (antialiasing on), the line extended half-sample symmetrically (MATLAB's
#:            'symmetric', our ``reflect``), output side ``ceil(n * scale)``, integers rounded half away
#:            from zero (= half up, as everything here is clipped at 0 first).
#: Both round integer outputs to nearest and clip; neither changes the pixel-area sample positions.
CONVENTIONS = {
    "pillow": {"kernel": "catmull-rom", "boundary": "edge", "size_rule": "round"},
    "matlab": {"kernel": "catmull-rom", "boundary": "reflect", "size_rule": "ceil"},
}


def check_convention(convention: str) -> dict:
    if convention not in CONVENTIONS:
        raise ImageError(f"unknown convention {convention!r}; known: {', '.join(CONVENTIONS)}")
    return CONVENTIONS[convention]


def scaled_side(length: int, factor: float, size_rule: str = "round") -> int:
    """Output side for ``length`` pixels scaled by ``factor``: ``floor(n f + 1/2)`` (round) or ``ceil(n f)``.

    ``ceil`` is MATLAB's rule; a product within 1e-9 of an integer counts as that integer, so that
    ``255 * (1 / 3)``, which binary floating point puts a hair above 85, gives 85 as ``imresize(.., 1/3)``
    of a mod-cropped image is meant to.
    """
    product = length * float(factor)
    if size_rule == "ceil":
        nearest = round(product)
        return int(nearest) if abs(product - nearest) < 1e-9 else int(np.ceil(product))
    return int(np.floor(product + 0.5))


#: numpy.pad mode realising each padded boundary: interp's rules, whose names these are, and Pillow's
#: ``edge``, which renormalises the weights instead of extending the samples and so pads as a clamp.
PAD_MODES = {**PREFILTER_PAD_MODES, "edge": PREFILTER_PAD_MODES["nearest"]}
#: The boundary interp.bspline_coefficients runs the prefilter with: the same rule, ``edge`` as a clamp.
PREFILTER_BOUNDARY = {**{name: name for name in PREFILTER_PAD_MODES}, "edge": "nearest"}


@dataclass(frozen=True)
class AxisTable:
    """Where each output pixel reads along one axis, and with which weights.

    Attributes:
        in_size, out_size: line lengths before and after.
        first: (out_size,) int64 index of the first tap *in the padded line*.
        weights: (out_size, taps) float64, each row summing to 1.
        pad_before, pad_after: samples the line must be extended by (with the
            boundary rule) before the taps are read; 0 for ``edge``.
        prefilter_poles: poles of the recursive prefilter to run on the padded
            line first (bspline-interp), else ().
    """

    in_size: int
    out_size: int
    first: np.ndarray
    weights: np.ndarray
    pad_before: int
    pad_after: int
    prefilter_poles: tuple[float, ...] = ()

    @property
    def taps(self) -> int:
        return int(self.weights.shape[1])


def check_boundary(boundary: str) -> str:
    if boundary not in BOUNDARIES:
        raise ImageError(f"unknown boundary {boundary!r}; known: {', '.join(BOUNDARIES)}")
    return boundary


def sample_positions(in_size: int, out_size: int) -> np.ndarray:
    """``x_in(i) = (i + 0.5) / scale - 0.5`` for every output pixel, ``scale = out_size / in_size``."""
    # Written as ((i + 0.5) * n_in) / n_out so that the reference computes bit-identical positions:
    # the box kernel's ties (a tap exactly half a stretched pixel away) must break the same way in both.
    return (np.arange(out_size, dtype=np.float64) + 0.5) * in_size / out_size - 0.5


def kernel_stretch(in_size: int, out_size: int, antialias: bool) -> float:
    """How much the kernel widens: the downscale factor when antialiasing, else 1."""
    return max(1.0, in_size / out_size) if antialias else 1.0


def axis_table(in_size: int, out_size: int, kernel, boundary: str = "edge", antialias: bool = True) -> AxisTable:
    """Build the table of first taps and normalised weights for one axis (numpy, vectorised)."""
    kernel = interp.kernel(kernel)
    check_boundary(boundary)
    if in_size < 1 or out_size < 1:
        raise ImageError(f"line lengths must be positive, got {in_size} -> {out_size}")
    positions = sample_positions(in_size, out_size)
    stretch = kernel_stretch(in_size, out_size, antialias)
    radius = kernel.support * stretch
    # A tiny tolerance so that a tap lying exactly on the support's edge is kept consistently;
    # its weight is 0 for every kernel but the box, which needs it at a tie.
    first_real = np.ceil(positions - radius - 1e-9).astype(np.int64)
    last_real = np.floor(positions + radius + 1e-9).astype(np.int64)
    renormalise_at_edge = boundary == "edge" and not kernel.has_prefilter
    if renormalise_at_edge:
        first_real = np.maximum(first_real, 0)
        last_real = np.minimum(last_real, in_size - 1)
    taps = int(np.max(last_real - first_real + 1))
    if renormalise_at_edge:
        taps = min(taps, in_size)
        # Slide the window inside the line so that no read (even of a zero weight) leaves it.
        first = np.clip(first_real, 0, in_size - taps)
    else:
        first = first_real.copy()
    indices = first[:, None] + np.arange(taps)[None, :]
    real = (indices >= first_real[:, None]) & (indices <= last_real[:, None])
    weights = np.where(real, kernel((indices - positions[:, None]) / stretch), 0.0)
    sums = weights.sum(axis=1)
    if np.any(np.abs(sums) < 1e-12):
        raise ImageError(f"kernel {kernel.name!r} has no weight for some output pixel ({in_size} -> {out_size})")
    weights = weights / sums[:, None]
    pad_before = pad_after = 0
    if not renormalise_at_edge:
        pad_before = max(0, -int(first.min()))
        pad_after = max(0, int((first + taps - 1).max()) - (in_size - 1))
        if kernel.has_prefilter:
            # The recursion starts anywhere in the padding and forgets its start at |pole|^k.
            margin = max(horizon_for(pole, 1e-12) for pole in kernel.prefilter_poles)
            pad_before += margin
            pad_after += margin
        first = first + pad_before
    return AxisTable(in_size, out_size, first.astype(np.int64), weights, pad_before, pad_after,
                     tuple(kernel.prefilter_poles))


def boundary_indices(size: int, before: int, after: int, boundary: str) -> np.ndarray:
    """Source index of every sample of a line extended by ``before`` and ``after`` samples (-1: the constant).

    Vectorised form of the rules in ``BOUNDARIES`` (``edge`` clamps here: it is
    only used for the prefilter, which needs samples beyond the border).
    """
    check_boundary(boundary)
    positions = np.arange(-before, size + after, dtype=np.int64)
    if boundary in ("edge", "nearest"):
        return np.clip(positions, 0, size - 1)
    if boundary == "wrap":
        return positions % size
    if boundary == "reflect":
        folded = positions % (2 * size)
        return np.where(folded < size, folded, 2 * size - 1 - folded)
    if boundary == "mirror":
        if size == 1:
            return np.zeros_like(positions)
        folded = positions % (2 * size - 2)
        return np.where(folded < size, folded, 2 * size - 2 - folded)
    return np.where((positions >= 0) & (positions < size), positions, -1)


def reference_matrix(in_size: int, out_size: int, kernel, boundary: str = "edge", antialias: bool = True,
                     line_size: int | None = None, offset: int = 0):
    """The slow, obvious form of the same resampling as a dense matrix.

    Returns ``(matrix, outside)``: ``matrix`` is (out_size, in_size) with
    ``out = matrix @ f + outside * cval``; every output pixel's kernel is summed
    directly over its taps in a Python loop, each tap index mapped into the line
    by the boundary rule (no padding, no sliding window).  Kernels with a
    prefilter are sampled here from coefficients that the caller computed on a
    line padded by ``offset`` samples before (``line_size`` long in all).
    """
    kernel = interp.kernel(kernel)
    check_boundary(boundary)
    line_size = in_size if line_size is None else line_size
    matrix = np.zeros((out_size, line_size))
    outside = np.zeros(out_size)
    stretch = kernel_stretch(in_size, out_size, antialias)
    radius = kernel.support * stretch
    for i in range(out_size):
        x_in = (i + 0.5) * in_size / out_size - 0.5 + offset  # as sample_positions, bit for bit
        taps = range(int(np.ceil(x_in - radius - 1e-9)), int(np.floor(x_in + radius + 1e-9)) + 1)
        pairs = []
        for k in taps:
            weight = float(kernel(np.array([(k - x_in) / stretch]))[0])
            source = _map_index(k, line_size, boundary)
            if boundary == "edge" and not 0 <= k < line_size:
                continue  # Pillow drops the taps past the border ...
            pairs.append((source, weight))
        total = sum(weight for _, weight in pairs)  # ... and renormalises what remains
        for source, weight in pairs:
            if source is None:
                outside[i] += weight / total
            else:
                matrix[i, source] += weight / total
    return matrix, outside


def _map_index(k: int, size: int, boundary: str):
    """Where sample ``k`` of the infinite line comes from (None: the constant)."""
    if 0 <= k < size:
        return k
    if boundary in ("edge", "nearest"):
        return min(max(k, 0), size - 1)
    if boundary == "wrap":
        return k % size
    if boundary == "reflect":
        period = 2 * size
        k = k % period
        return k if k < size else period - 1 - k
    if boundary == "mirror":
        if size == 1:
            return 0
        period = 2 * size - 2
        k = k % period
        return k if k < size else period - k
    return None
