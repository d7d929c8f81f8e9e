"""The numba passes of the resampler: they only read tables, multiply and add.

Every function here runs as plain Python too (``NUMBA_DISABLE_JIT=1``); the
tests check that.  Arrays arrive C-contiguous; the tables come from
``imaging.tables.axis_table`` (first tap index, normalised weights).

NB: the four passes share one multiply-add loop, ``total[n] = sum_k w[k] *
lines[start + k, n]``, yet each one keeps its own copy on purpose. We tried one
shared ``@njit`` helper (with and without ``inline="always"``, with and without
skipping zero weights), timed with one thread on the benchmark's 512 <-> 2048
work. The best variant (``inline="always"``, no skip) kept the plain passes
just as fast, but the fused spline passes still ran 1.2-1.6x slower; with the
skip, the horizontal passes lost 1.2-1.3x as well. Their lanes are short (64
columns, or 16 rows * C), so any overhead per output sample shows.
"""
from __future__ import annotations

import numpy as np

from .compiled import entry, inner, run_parts
from .scalar import larger, smaller


@entry
def _resample_rows_part(source, first, weights, target, rounding, part, parts):
    """Horizontal pass: ``target[y, i, c] = sum_k weights[i, k] * source[y, first[i] + k, c]``.

    source (H, W_in, C) of any dtype (uint8 is read as is, no converted copy),
    target (H, W_out, C); the sum is in the weights' float type.  ``rounding`` =
    (half, low, high) in that type: with high > 0 the target is an integer image
    and each sum is rounded half up (as Pillow) and clipped to [low, high].
    A block of 16 rows is gathered transposed into a cache-sized buffer
    (W_in, 16 * C), so each weighted sum runs over 16 * C lanes at once
    (vectorised) rather than one scalar chain per pixel and channel; the sums
    go to a transposed output block that is written back row by row.
    Parallel over blocks of rows.  Cost: H * W_out * C * taps multiply-adds.
    """
    rows = source.shape[0]
    width_in = source.shape[1]
    channels = source.shape[2]
    width_out = target.shape[1]
    taps = weights.shape[1]
    half, low, high = rounding[0], rounding[1], rounding[2]
    block = 16
    blocks = (rows + block - 1) // block
    for b in range(part, blocks, parts):
        first_row = b * block
        count = smaller(rows, first_row + block) - first_row
        lanes = count * channels
        lines = np.empty((width_in, lanes), dtype=weights.dtype)
        for r in range(count):
            row = source[first_row + r]
            for x in range(width_in):
                pixel = row[x]
                lane = lines[x]
                for c in range(channels):
                    lane[r * channels + c] = pixel[c]
        sums = np.empty((width_out, lanes), dtype=weights.dtype)
        for i in range(width_out):
            start = first[i]
            total = sums[i]
            weight = weights[i, 0]
            samples = lines[start]
            for n in range(lanes):
                total[n] = weight * samples[n]
            for k in range(1, taps):
                weight = weights[i, k]
                samples = lines[start + k]
                for n in range(lanes):
                    total[n] += weight * samples[n]
        _write_rows(sums, target, first_row, count, half, low, high)


@inner
def _write_rows(sums, target, first_row, count, half, low, high):
    """Scatter a transposed block (W_out, count * C) back to rows of target, rounding for integer targets."""
    width_out = target.shape[1]
    channels = target.shape[2]
    for r in range(count):
        out = target[first_row + r]
        for i in range(width_out):
            pixel = out[i]
            total = sums[i]
            if high > 0:
                for c in range(channels):
                    pixel[c] = smaller(larger(np.floor(total[r * channels + c] + half), low), high)
            else:
                for c in range(channels):
                    pixel[c] = total[r * channels + c]


@entry
def _resample_columns_part(source, first, weights, target, rounding, part, parts):
    """Vertical pass: ``target[j, n] = sum_k weights[j, k] * source[first[j] + k, n]``.

    source (H_in, N) with N = W * C values per row, target (H_out, N), any dtypes;
    ``rounding`` as ``resample_rows``.  Parallel over output rows; the
    inner loop runs along a row (contiguous, vectorised), summing into a row
    buffer of the weights' float type.  Cost: H_out * N * taps multiply-adds.
    """
    rows_out = target.shape[0]
    values = target.shape[1]
    taps = weights.shape[1]
    half, low, high = rounding[0], rounding[1], rounding[2]
    for j in range(part, rows_out, parts):
        start = first[j]
        row = np.empty(values, dtype=weights.dtype)
        weight = weights[j, 0]
        line = source[start]  # row views: plain loop indices let LLVM vectorise (no negative-index checks)
        for n in range(values):
            row[n] = weight * line[n]
        for k in range(1, taps):
            weight = weights[j, k]
            if weight != 0.0:
                line = source[start + k]
                for n in range(values):
                    row[n] += weight * line[n]
        _write_line(row, target[j], half, low, high)


@inner
def _write_line(values, out, half, low, high):
    """out[n] = values[n], rounded half up and clipped to [low, high] when high > 0 (an integer target)."""
    if high > 0:
        for n in range(values.shape[0]):
            out[n] = smaller(larger(np.floor(values[n] + half), low), high)
    else:
        for n in range(values.shape[0]):
            out[n] = values[n]


@inner
def _spline_coefficients(lines, poles, gains):
    """In place along axis 0 of ``lines`` (L, M): samples -> cubic-spline coefficients, M lines at once.

    Per pole z, with the gain folded into the causal pass (see interp.prefilter)::

        c+[k] = g s[k] + z c+[k-1],  g = (1 - z)(1 - 1/z)
        c[k]  = z (c[k+1] - c+[k])

    started from the steady state of a constant (``c+[0] = g s[0] / (1 - z)``,
    ``c[L-1] = -z / (1 - z) c+[L-1]``); the caller's padding is long enough for the
    start to be forgotten.  ``poles`` and ``gains`` come in the lines' float type,
    so float32 stays float32.  The inner loop runs over the M lines (contiguous).
    """
    length = lines.shape[0]
    count = lines.shape[1]
    for p in range(poles.shape[0]):
        pole = poles[p]
        gain = gains[p]
        head = lines[0]
        for n in range(count):
            head[n] = gain * head[n] / (1.0 - pole)
        for k in range(1, length):
            current = lines[k]
            previous = lines[k - 1]
            for n in range(count):
                current[n] = gain * current[n] + pole * previous[n]
        tail = lines[length - 1]
        for n in range(count):
            tail[n] = -pole / (1.0 - pole) * tail[n]
        for i in range(length - 1):
            current = lines[length - 2 - i]
            following = lines[length - 1 - i]
            for n in range(count):
                current[n] = pole * (following[n] - current[n])


@entry
def _spline_rows_part(source, indices, poles, gains, cval, first, weights, target, rounding, part, parts):
    """Horizontal pass of the prefiltered B-spline, fused: per block of rows, gather, prefilter, resample.

    source (H, W, C) of any dtype; indices (W_padded,) give the source column
    each padded column repeats (the boundary rule; -1: the constant ``cval``).
    A block of 16 rows is gathered *transposed* into a buffer (W_padded, 16 * C)
    that stays in cache, so the recursion and the weighted sums run along its
    rows, 16 * C independent lines at once (vectorised), instead of one
    dependent chain per line; then
    ``target[y, i, c] = sum_k weights[i, k] * coefficients[first[i] + k, (y, c)]``,
    with ``rounding`` as ``resample_rows``.  Parallel over blocks of rows.
    Cost per value: ~4 multiply-adds for the prefilter, taps for the resampling.
    """
    rows = source.shape[0]
    length = indices.shape[0]
    channels = source.shape[2]
    width_out = target.shape[1]
    taps = weights.shape[1]
    block = 16
    blocks = (rows + block - 1) // block
    for b in range(part, blocks, parts):
        first_row = b * block
        count = smaller(rows, first_row + block) - first_row
        lanes = count * channels
        lines = np.empty((length, lanes), dtype=weights.dtype)
        for x in range(length):
            index = indices[x]
            lane = lines[x]
            for r in range(count):
                if index >= 0:
                    pixel = source[first_row + r, index]
                    for c in range(channels):
                        lane[r * channels + c] = pixel[c]
                else:
                    for c in range(channels):
                        lane[r * channels + c] = cval
        _spline_coefficients(lines, poles, gains)
        sums = np.empty((width_out, lanes), dtype=weights.dtype)
        for i in range(width_out):
            start = first[i]
            total = sums[i]
            weight = weights[i, 0]
            coefficients = lines[start]
            for n in range(lanes):
                total[n] = weight * coefficients[n]
            for k in range(1, taps):
                weight = weights[i, k]
                coefficients = lines[start + k]
                for n in range(lanes):
                    total[n] += weight * coefficients[n]
        _write_rows(sums, target, first_row, count, rounding[0], rounding[1], rounding[2])


@entry
def _spline_columns_part(source, indices, poles, gains, cval, first, weights, target, rounding, part, parts):
    """Vertical pass of the prefiltered B-spline, fused, on source (H, N) into target (H_out, N).

    Parallel over blocks of 64 columns: each thread gathers its block down the
    padded column (indices as ``spline_rows``), prefilters it in a buffer that
    stays in cache, and resamples it; the loops run along the block's row
    (contiguous, vectorised).
    """
    length = indices.shape[0]
    values = source.shape[1]
    rows_out = target.shape[0]
    taps = weights.shape[1]
    half, low, high = rounding[0], rounding[1], rounding[2]
    block = 64
    blocks = (values + block - 1) // block
    for b in range(part, blocks, parts):
        lo = b * block
        width = smaller(values, lo + block) - lo
        lines = np.empty((length, width), dtype=weights.dtype)
        for k in range(length):
            index = indices[k]
            current = lines[k]
            if index >= 0:
                samples = source[index, lo:lo + width]
                for n in range(width):
                    current[n] = samples[n]
            else:
                for n in range(width):
                    current[n] = cval
        _spline_coefficients(lines, poles, gains)
        total = np.empty(width, dtype=weights.dtype)
        for j in range(rows_out):
            start = first[j]
            weight = weights[j, 0]
            coefficients = lines[start]
            for n in range(width):
                total[n] = weight * coefficients[n]
            for k in range(1, taps):
                weight = weights[j, k]
                coefficients = lines[start + k]
                for n in range(width):
                    total[n] += weight * coefficients[n]
            _write_line(total, target[j, lo:lo + width], half, low, high)


def resample_rows(source, first, weights, target, rounding):
    """``_resample_rows_part`` over all its blocks, split between numba's thread count of pool threads."""
    run_parts(_resample_rows_part, (source, first, weights, target, rounding))


def resample_columns(source, first, weights, target, rounding):
    """``_resample_columns_part`` over all its blocks, split between numba's thread count of pool threads."""
    run_parts(_resample_columns_part, (source, first, weights, target, rounding))


def spline_rows(source, indices, poles, gains, cval, first, weights, target, rounding):
    """``_spline_rows_part`` over all its blocks, split between numba's thread count of pool threads."""
    run_parts(_spline_rows_part, (source, indices, poles, gains, cval, first, weights, target, rounding))


def spline_columns(source, indices, poles, gains, cval, first, weights, target, rounding):
    """``_spline_columns_part`` over all its blocks, split between numba's thread count of pool threads."""
    run_parts(_spline_columns_part, (source, indices, poles, gains, cval, first, weights, target, rounding))
