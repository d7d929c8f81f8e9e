"""Cubic Hermite tracks with tangents given per key (what glTF's CUBICSPLINE sampler stores).

On the interval ``[t_i, t_{i+1}]`` of length ``h_i``, at ``u = (t - t_i) / h_i``::

    Q(t) = (2u^3 - 3u^2 + 1) Q_i + (u^3 - 2u^2 + u) h_i b_i + (-2u^3 + 3u^2) Q_{i+1} + (u^3 - u^2) h_i a_{i+1}

with ``b_i`` the tangent leaving key ``i`` and ``a_{i+1}`` the tangent arriving at key ``i+1``, both
per unit time (glTF 2.0, Appendix C).  This is ``Track``'s Hermite form with
``D+_i = h_i b_i`` and ``D-_{i+1} = h_i a_{i+1}``; the tangents are the caller's, not derived
from the keys.  Continuity: C0 in general, C1 where ``a_i = b_i``.  Passes the keys.
Cost: 4 multiply-adds per value, like every Hermite method.
"""
from __future__ import annotations

import numpy as np


def check_tangents(tangents, key_count: int, value_shape: tuple[int, ...], error: type[ValueError]):
    """``tangents=(incoming, outgoing)``, each one per key with the keys' shape, as float64 arrays."""
    try:
        incoming, outgoing = tangents
    except (TypeError, ValueError):
        raise error("tangents: must be a pair (incoming, outgoing), one tangent per key each") from None
    checked = []
    for name, value in (("tangents[0] (incoming)", incoming), ("tangents[1] (outgoing)", outgoing)):
        try:
            array = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as problem:
            raise error(f"{name}: cannot be read as a float array: {problem}") from None
        if array.shape != (key_count,) + tuple(value_shape):
            raise error(f"{name}: must have shape {(key_count,) + tuple(value_shape)} (one per key), got {array.shape}")
        bad = np.argwhere(~np.isfinite(array))
        if bad.size:
            raise error(f"{name}{list(map(int, bad[0]))} is not finite")
        checked.append(array)
    return checked[0], checked[1]


def interval_tangents(steps: np.ndarray, incoming: np.ndarray, outgoing: np.ndarray):
    """(leaving, arriving): ``h_i b_i`` for keys 0..K-2 and ``h_i a_{i+1}`` for keys 1..K-1."""
    shape = (-1,) + (1,) * (incoming.ndim - 1)
    h = steps.reshape(shape)
    return h * outgoing[:-1], h * incoming[1:]
