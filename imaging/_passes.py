"""The numba passes of the resampler: they only read tables, multiply and add.

Every function here runs as plain Python too (``NUMBA_DISABLE_JIT=1``); the
tests check that.  Arrays arrive C-contiguous; the tables come from
``imaging.tables.axis_table`` (first tap index, normalised weights).
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, parallel=True)
def resample_rows(source, first, weights, target, integer_max):
    """Horizontal pass: ``target[y, i, c] = sum_k weights[i, k] * source[y, first[i] + k, c]``.

    source (H, W_in, C) of any dtype (uint8 is read as is, no converted copy),
    target (H, W_out, C); the sum is in the weights' float type.  With
    ``integer_max > 0`` the target is an integer image: each sum is rounded to
    nearest (half up, as Pillow) and clipped to [0, integer_max].  Parallel over rows.
    Cost: H * W_out * C * taps multiply-adds.
    """
    rows = source.shape[0]
    width_out = target.shape[1]
    channels = source.shape[2]
    taps = weights.shape[1]
    for y in prange(rows):
        for i in range(width_out):
            start = first[i]
            for c in range(channels):
                total = weights[i, 0] * source[y, start, c]
                for k in range(1, taps):
                    total += weights[i, k] * source[y, start + k, c]
                if integer_max > 0:
                    target[y, i, c] = min(max(np.floor(total + 0.5), 0.0), integer_max)
                else:
                    target[y, i, c] = total


@njit(cache=True, parallel=True)
def resample_columns(source, first, weights, target, integer_max):
    """Vertical pass: ``target[j, n] = sum_k weights[j, k] * source[first[j] + k, n]``.

    source (H_in, N) with N = W * C values per row, target (H_out, N), any dtypes;
    rounding and clipping as ``resample_rows``.  Parallel over output rows; the
    inner loop runs along a row (contiguous, vectorised), summing into a row
    buffer of the weights' float type.  Cost: H_out * N * taps multiply-adds.
    """
    rows_out = target.shape[0]
    values = target.shape[1]
    taps = weights.shape[1]
    for j in prange(rows_out):
        start = first[j]
        row = np.empty(values, dtype=weights.dtype)
        weight = weights[j, 0]
        for n in range(values):
            row[n] = weight * source[start, n]
        for k in range(1, taps):
            weight = weights[j, k]
            if weight != 0.0:
                for n in range(values):
                    row[n] += weight * source[start + k, n]
        if integer_max > 0:
            for n in range(values):
                target[j, n] = min(max(np.floor(row[n] + 0.5), 0.0), integer_max)
        else:
            for n in range(values):
                target[j, n] = row[n]


@njit(cache=True)
def _prefilter_line(line, poles):
    """In place: samples -> cubic-spline coefficients along a 1-D line (see interp.prefilter).

    c+[k] = s[k] + z c+[k-1];  c-[k] = z (c-[k+1] - c+[k]);  c = (1 - z)(1 - 1/z) c-
    started from the steady state of a constant; the caller pads the line so the
    start is forgotten before the samples that matter.
    """
    length = line.shape[0]
    for pole in poles:
        line[0] = line[0] / (1.0 - pole)
        for k in range(1, length):
            line[k] = line[k] + pole * line[k - 1]
        line[length - 1] = -pole / (1.0 - pole) * line[length - 1]
        for k in range(length - 2, -1, -1):
            line[k] = pole * (line[k + 1] - line[k])
        gain = (1.0 - pole) * (1.0 - 1.0 / pole)
        for k in range(length):
            line[k] = gain * line[k]


@njit(cache=True, parallel=True)
def prefilter_rows(data, poles):
    """In place along axis 1 of (H, W, C): every row and channel independently; parallel over rows."""
    rows = data.shape[0]
    width = data.shape[1]
    channels = data.shape[2]
    for y in prange(rows):
        line = np.empty(width, dtype=data.dtype)
        for c in range(channels):
            for x in range(width):
                line[x] = data[y, x, c]
            _prefilter_line(line, poles)
            for x in range(width):
                data[y, x, c] = line[x]


@njit(cache=True, parallel=True)
def prefilter_columns(data, poles):
    """In place along axis 0 of (H, N): the recursion runs down the rows, vectorised along each row.

    Parallel over blocks of columns, so each thread walks all rows of its own block.
    """
    rows = data.shape[0]
    values = data.shape[1]
    block = 256
    blocks = (values + block - 1) // block
    for b in prange(blocks):
        lo = b * block
        hi = min(values, lo + block)
        for pole in poles:
            for n in range(lo, hi):
                data[0, n] = data[0, n] / (1.0 - pole)
            for k in range(1, rows):
                for n in range(lo, hi):
                    data[k, n] = data[k, n] + pole * data[k - 1, n]
            for n in range(lo, hi):
                data[rows - 1, n] = -pole / (1.0 - pole) * data[rows - 1, n]
            for k in range(rows - 2, -1, -1):
                for n in range(lo, hi):
                    data[k, n] = pole * (data[k + 1, n] - data[k, n])
            gain = (1.0 - pole) * (1.0 - 1.0 / pole)
            for k in range(rows):
                for n in range(lo, hi):
                    data[k, n] = gain * data[k, n]
