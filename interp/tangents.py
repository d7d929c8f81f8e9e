"""Local tangent rules: the Catmull-Rom family and Kochanek-Bartels, from the keys around each key.

The idea: a cubic Hermite track needs a tangent leaving and arriving at every key; these rules
compute them from the key and its two neighbours only (local control: moving a key changes the
track within two intervals of it).  Catmull-Rom takes the parameter interval in time;
its centripetal and chordal variants take ``|P_{i+1} - P_i|^alpha`` in space; Kochanek-Bartels
adds tension, continuity and bias.  The global rules (natural, clamped, periodic splines) are in
``interp.splines``.  Cost: O(K) per track.
"""
from __future__ import annotations

import numpy as np

#: Space exponent alpha of the Catmull-Rom parameter intervals |P_{i+1} - P_i|^alpha.
_SPACE_ALPHA = {"catmull-rom-centripetal": 0.5, "catmull-rom-chordal": 1.0}


def _three_point_tangents(secants, lengths, tension, continuity, bias):
    """Outgoing and incoming tangents at every key from the secants on either side.

    ``secants[j]`` is the slope of extended interval ``j`` (``j = 0`` is the
    phantom interval before key 0) and ``lengths[j]`` its length (broadcastable).
    At key ``i`` with ``a = L_i / (L_{i-1} + L_i)`` and ``b = L_{i-1} / (L_{i-1} + L_i)``::

        m+_i = (1 - T) [(1 + B)(1 + C) a s_{i-1} + (1 - B)(1 - C) b s_i]
        m-_i = (1 - T) [(1 + B)(1 - C) a s_{i-1} + (1 - B)(1 + C) b s_i]

    For uniform intervals ``a = b = 1/2`` and these are Kochanek-Bartels'
    tangents; with ``T = C = B = 0`` they are the slope of the parabola through
    the three keys (exact for quadratics in time; on uniform times the central
    difference ``(P_{i+1} - P_{i-1}) / 2h``, i.e. Catmull-Rom).
    NB: Kochanek-Bartels' own non-uniform rule scales the uniform tangents by
    ``2 h / (h_{i-1} + h_i)``, which gives the plain central difference
    ``(P_{i+1} - P_{i-1}) / (t_{i+1} - t_{i-1})``: continuous too, but not exact
    for quadratics; not taken.
    """
    before, after = secants[:-1], secants[1:]
    length_before, length_after = lengths[:-1], lengths[1:]
    total = length_before + length_after
    weight_before = length_after / total
    weight_after = length_before / total
    shape = (-1,) + (1,) * (secants.ndim - 1)
    tension, continuity, bias = (np.reshape(p, shape) for p in (tension, continuity, bias))
    outgoing = (1 - tension) * (
        (1 + bias) * (1 + continuity) * weight_before * before + (1 - bias) * (1 - continuity) * weight_after * after
    )
    incoming = (1 - tension) * (
        (1 + bias) * (1 - continuity) * weight_before * before + (1 - bias) * (1 + continuity) * weight_after * after
    )
    return outgoing, incoming


def catmull_rom_tangents(points, extended_times, method, tension, continuity, bias):
    """Tangents ``(leaving, arriving)`` of every real interval, scaled to its parameter length.

    ``points`` are the keys with one phantom key on each side and ``extended_times`` their
    times.  The parameter interval is time for ``catmull-rom`` and ``kochanek-bartels``, and
    ``|P_{i+1} - P_i|^alpha`` over the last axis for the centripetal and chordal variants
    (``_SPACE_ALPHA``); the tangents at each key are ``_three_point_tangents``.
    """
    shape = (-1,) + (1,) * (points.ndim - 1)
    chords = np.diff(points, axis=0)
    if method in _SPACE_ALPHA:
        # Parameter interval per curve: |chord|^alpha over the coordinate axis (last axis).
        if points.ndim == 1:
            distance = np.abs(chords)
        else:
            distance = np.linalg.norm(chords, axis=-1, keepdims=True)
        lengths = distance ** _SPACE_ALPHA[method]
        # Coincident consecutive keys: a tiny interval instead of 0 keeps the tangent finite (0).
        floor = 1e-12 * np.maximum(np.max(lengths, axis=0, keepdims=True), 1e-300)
        lengths = np.maximum(lengths, floor)
    else:
        lengths = np.diff(extended_times).reshape(shape)
    secants = chords / lengths
    outgoing, incoming = _three_point_tangents(secants, lengths, tension, continuity, bias)
    segment = lengths[1:-1]  # the parameter length of each real interval
    leaving = segment * outgoing[:-1]
    arriving = segment * incoming[1:]
    return leaving, arriving
