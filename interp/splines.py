"""Global spline solves: the C2 cubic splines whose tangents or coefficients depend on every key.

The idea: unlike the local tangent rules (``interp.tangents``), these need one linear solve at
construction — a tridiagonal Thomas solve, O(K), for natural and clamped ends, a dense one,
O(K^3), for the periodic slopes — and the Cox-de Boor basis for B-splines on non-uniform knots.
``Track`` turns their slopes into Hermite tangents or their coefficients into control points.
"""
from __future__ import annotations

import numpy as np


def solve_tridiagonal(lower, diagonal, upper, rhs) -> np.ndarray:
    """Solve ``lower[i] x[i-1] + diagonal[i] x[i] + upper[i] x[i+1] = rhs[i]`` (Thomas algorithm).

    ``lower[0]`` and ``upper[-1]`` are ignored.  ``rhs`` has shape ``(N, ...)``; the
    solve is vectorised over its trailing axes.  No pivoting: meant for the
    diagonally dominant systems of cubic splines.  Cost: about 8 flops per
    unknown and trailing element.
    """
    lower = np.asarray(lower, dtype=np.float64)
    diagonal = np.asarray(diagonal, dtype=np.float64)
    upper = np.asarray(upper, dtype=np.float64)
    rhs = np.asarray(rhs, dtype=np.float64)
    count = diagonal.shape[0]
    scaled_upper = np.empty(count)
    scaled_rhs = np.empty_like(rhs)
    scaled_upper[0] = upper[0] / diagonal[0] if count > 1 else 0.0
    scaled_rhs[0] = rhs[0] / diagonal[0]
    for i in range(1, count):
        pivot = diagonal[i] - lower[i] * scaled_upper[i - 1]
        scaled_upper[i] = upper[i] / pivot if i < count - 1 else 0.0
        scaled_rhs[i] = (rhs[i] - lower[i] * scaled_rhs[i - 1]) / pivot
    solution = np.empty_like(rhs)
    solution[-1] = scaled_rhs[-1]
    for i in range(count - 2, -1, -1):
        solution[i] = scaled_rhs[i] - scaled_upper[i] * solution[i + 1]
    return solution


def spline_slopes(times, values, start="natural", end="natural") -> np.ndarray:
    """Slopes ``m_i = Q'(t_i)`` of the C2 cubic spline through ``(times, values)``.

    Interior rows (continuity of the second derivative at key ``i``)::

        h_i m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_{i-1} m_{i+1} = 3 (h_i s_{i-1} + h_{i-1} s_i)

    with ``s_i = (Q_{i+1} - Q_i) / h_i``.  End rows: ``"natural"`` (``Q'' = 0``):
    ``2 m_0 + m_1 = 3 s_0``; a given array: that slope (clamped).  ``start =
    end = "periodic"`` closes the loop (``values[-1] == values[0]``) and is
    solved densely, O(K^3); the other cases are tridiagonal, O(K).
    """
    times = np.asarray(times, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    count = times.shape[0]
    steps = np.diff(times)
    shape = (-1,) + (1,) * (values.ndim - 1)
    secants = np.diff(values, axis=0) / steps.reshape(shape)
    if isinstance(start, str) and start == "periodic":
        unknowns = count - 1  # m_{K-1} = m_0
        matrix = np.zeros((unknowns, unknowns))
        rhs = np.empty((unknowns,) + values.shape[1:])
        for i in range(unknowns):
            before, after = (i - 1) % unknowns, i
            h_before, h_after = steps[before], steps[after]
            matrix[i, (i - 1) % unknowns] += h_after
            matrix[i, i] += 2.0 * (h_before + h_after)
            matrix[i, (i + 1) % unknowns] += h_before
            rhs[i] = 3.0 * (h_after * secants[before] + h_before * secants[after])
        flat = np.linalg.solve(matrix, rhs.reshape(unknowns, -1))
        slopes = flat.reshape(rhs.shape)
        return np.concatenate([slopes, slopes[:1]], axis=0)
    lower = np.zeros(count)
    diagonal = np.zeros(count)
    upper = np.zeros(count)
    rhs = np.empty_like(values)
    lower[1:-1] = steps[1:]
    diagonal[1:-1] = 2.0 * (steps[:-1] + steps[1:])
    upper[1:-1] = steps[:-1]
    rhs[1:-1] = 3.0 * (steps[1:].reshape(shape) * secants[:-1] + steps[:-1].reshape(shape) * secants[1:])
    if isinstance(start, str):
        diagonal[0], upper[0], rhs[0] = 2.0, 1.0, 3.0 * secants[0]
    else:
        diagonal[0], upper[0], rhs[0] = 1.0, 0.0, start
    if isinstance(end, str):
        lower[-1], diagonal[-1], rhs[-1] = 1.0, 2.0, 3.0 * secants[-1]
    else:
        lower[-1], diagonal[-1], rhs[-1] = 0.0, 1.0, end
    return solve_tridiagonal(lower, diagonal, upper, rhs)


def natural_bspline_coefficients(samples) -> np.ndarray:
    """Uniform cubic B-spline coefficients ``c_{-1} .. c_N`` of the natural spline through ``samples``.

    ``(c_{k-1} + 4 c_k + c_{k+1}) / 6 = f_k`` for every sample, plus ``Q'' = 0`` at
    both ends, i.e. ``c_{-1} - 2 c_0 + c_1 = 0``, which with the first row gives
    ``c_0 = f_0`` (and likewise at the end).  Returns ``N + 2`` rows.  O(N).
    """
    samples = np.asarray(samples, dtype=np.float64)
    count = samples.shape[0]
    coefficients = np.empty((count + 2,) + samples.shape[1:])
    inner = coefficients[1:-1]
    inner[0], inner[-1] = samples[0], samples[-1]
    if count > 2:
        rhs = 6.0 * samples[1:-1].copy()
        rhs[0] -= samples[0]
        rhs[-1] -= samples[-1]
        size = count - 2
        inner[1:-1] = solve_tridiagonal(np.ones(size), np.full(size, 4.0), np.ones(size), rhs)
    coefficients[0] = 2.0 * inner[0] - inner[1]
    coefficients[-1] = 2.0 * inner[-1] - inner[-2]
    return coefficients


def _bspline_basis_functions(knots: np.ndarray, span: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The four cubic B-spline basis functions that are nonzero on ``[knots[span], knots[span+1]]``.

    Cox-de Boor's triangular recursion (de Boor 1978), vectorised over the
    points ``t``; column ``r`` is the basis function starting at knot ``span-3+r``.
    """
    count = t.shape[0]
    basis = np.zeros((count, 4))
    basis[:, 0] = 1.0
    left = np.zeros((count, 4))
    right = np.zeros((count, 4))
    for degree in range(1, 4):
        left[:, degree] = t - knots[span + 1 - degree]
        right[:, degree] = knots[span + degree] - t
        saved = np.zeros(count)
        for r in range(degree):
            temp = basis[:, r] / (right[:, r + 1] + left[:, degree - r])
            basis[:, r] = saved + right[:, r + 1] * temp
            saved = left[:, degree - r] * temp
        basis[:, degree] = saved
    return basis
