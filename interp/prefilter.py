"""The recursive prefilter that makes the cubic B-spline interpolate.

The cubic B-spline ``beta(x)`` has ``beta(0) = 4/6`` and ``beta(+-1) = 1/6``, so
``f(k) = sum_j c[j] beta(k - j)`` reads ``f = (c[k-1] + 4 c[k] + c[k+1]) / 6``.
Passing through the samples means inverting that symmetric filter.  Its
z-transform ``6 / (z + 4 + 1/z)`` factors into a causal and an anti-causal
first-order recursion with the pole ``z1 = sqrt(3) - 2`` (Unser, 1999)::

    c+[k] = s[k] + z1 c+[k-1]                 (left to right)
    c-[k] = z1 (c-[k+1] - c+[k])              (right to left)
    c[k]  = 6 c-[k]

Both recursions forget their start at the rate ``|z1|^k``, so instead of the
closed-form initial values of each boundary rule we extend the signal by
``horizon`` samples on each side with that rule, start both recursions
anywhere, and crop: the error left is ``|z1|^horizon`` (below 1e-14 for the 25 samples ``horizon_for`` picks).
NB: the closed forms are faster for very short signals but need one formula
per boundary; the padding serves every rule with one code path.

Cost: about 4 multiply-adds per sample and per axis, O(N) memory.
"""
from __future__ import annotations

import numpy as np

from .kernels import BSPLINE3_POLE

#: Boundary rules, named as scipy.ndimage names them, with the numpy.pad mode that realises them.
PAD_MODES = {
    "mirror": "reflect",  # d c b | a b c d | c b a   (whole-sample symmetric)
    "reflect": "symmetric",  # c b a | a b c d | d c b   (half-sample symmetric)
    "wrap": "wrap",  # b c d | a b c d | a b c   (periodic)
    "nearest": "edge",  # a a a | a b c d | d d d   (clamp; numpy calls it 'edge')
    "constant": "constant",  # 0 0 0 | a b c d | 0 0 0
}


class BoundaryError(ValueError):
    """An unknown boundary rule."""


def horizon_for(pole: float, tolerance: float = 1e-14) -> int:
    """Samples after which a recursion with this pole has forgotten its start to ``tolerance``.

    ``horizon = ceil(log(tolerance) / log|pole|)``, since a start's influence decays as ``|pole|^k``
    (25 samples for the cubic B-spline's pole at 1e-14).  Cost: O(1).
    """
    return int(np.ceil(np.log(tolerance) / np.log(abs(pole))))


def bspline_coefficients(samples, axis: int = 0, boundary: str = "mirror", pole: float = BSPLINE3_POLE) -> np.ndarray:
    """Cubic B-spline coefficients ``c`` with ``sum_j c[j] beta(k - j) = samples[k]``.

    Applied along ``axis`` of an array of any shape (vectorised over the other
    axes, float64 result).  ``boundary`` names how the samples continue beyond
    the ends (see ``PAD_MODES``); the coefficients are those of the infinitely
    extended signal, restricted to the samples.  scipy's
    ``ndimage.spline_filter1d`` computes the same for ``mirror`` (its
    ``'mirror'``), ``reflect`` (its ``'reflect'``, only approximately below ~10
    samples) and ``wrap`` (its ``'grid-wrap'``; its ``'wrap'`` prefilters as
    mirror); its prefilter has no counterpart of ``nearest`` (clamp) or ``constant``.

    Cost: O(N) per line, a Python loop over ``axis`` of whole-array steps.
    """
    if boundary not in PAD_MODES:
        raise BoundaryError(f"unknown boundary {boundary!r}; known: {', '.join(PAD_MODES)}")
    data = np.moveaxis(np.asarray(samples, dtype=np.float64), axis, 0)
    length = data.shape[0]
    if length == 1:
        # One sample: the only interpolant that any symmetric extension allows is the constant.
        return np.moveaxis(data.copy(), 0, axis)
    horizon = horizon_for(pole)
    pad = [(horizon, horizon)] + [(0, 0)] * (data.ndim - 1)
    padded = np.pad(data, pad, mode=PAD_MODES[boundary])
    causal = np.empty_like(padded)
    causal[0] = padded[0] / (1.0 - pole)  # the steady state of a constant signal: a good cheap start
    for k in range(1, padded.shape[0]):
        causal[k] = padded[k] + pole * causal[k - 1]
    anti = np.empty_like(padded)
    anti[-1] = -pole / (1.0 - pole) * causal[-1]
    for k in range(padded.shape[0] - 2, -1, -1):
        anti[k] = pole * (anti[k + 1] - causal[k])
    gain = (1.0 - pole) * (1.0 - 1.0 / pole)
    coefficients = gain * anti[horizon : horizon + length]
    return np.moveaxis(coefficients, 0, axis)
