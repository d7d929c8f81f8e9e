"""End conditions: what the first and last intervals of a track use for their missing neighbour.

The idea: every cubic method reads one key before and one after each interval, so the first and
last intervals need a *phantom* key (and a phantom time) beyond the ends.  The end rule chooses it:

* ``extrapolate`` (default): phantom keys ``2 Q_0 - Q_1`` before and
  ``2 Q_{K-1} - Q_{K-2}`` after, one end interval away in time.  For Catmull-Rom
  the end tangent becomes the chord of the end interval, so the first and last
  in-betweens move at the interval's mean speed (no easing in or out).
* ``repeat``: the phantom is the end key itself.  Catmull-Rom's end tangent is
  half the chord: the motion eases out of the first key and into the last, so
  the first and last in-betweens lag behind (before the chord's midpoint).
* ``explicit``: the caller gives ``phantoms=(before, after)``, auxiliary keys
  that are never shown.  **This is what the seed did** (it added one key before
  the first and one after the last, sampled from the true motion), so its first
  and last in-betweens were as good as the interior ones.
* ``periodic``: a closed loop; ``values[-1]`` must equal ``values[0]`` and the
  neighbours are ``values[-2]`` and ``values[1]``; times outside the range wrap.

Cost: O(1) per track (two keys).
"""
from __future__ import annotations

import numpy as np

from .checks import TrackError, _check_point

ENDS = ("extrapolate", "repeat", "explicit", "periodic")


def phantom_keys(values: np.ndarray, ends: str, phantoms) -> tuple[np.ndarray, np.ndarray]:
    """The keys before the first and after the last, as the end rule ``ends`` defines them.

    ``phantoms`` is the caller's pair ``(before, after)`` for ``ends="explicit"`` (else unused).
    """
    value_shape = values.shape[1:]
    if ends == "extrapolate":
        return 2.0 * values[0] - values[1], 2.0 * values[-1] - values[-2]
    if ends == "repeat":
        return values[0].copy(), values[-1].copy()
    if ends == "periodic":
        return values[-2].copy(), values[1].copy()
    try:
        before, after = phantoms
    except (TypeError, ValueError):
        raise TrackError("phantoms: must be a pair (before, after)") from None
    return _check_point("phantoms[0]", before, value_shape), _check_point("phantoms[1]", after, value_shape)


def extended_times(times: np.ndarray, steps: np.ndarray, ends: str) -> np.ndarray:
    """Key times with one phantom time on each side (one end interval away; periodic: wrapped)."""
    if ends == "periodic":
        before, after = times[0] - steps[-1], times[-1] + steps[0]
    else:
        before, after = times[0] - steps[0], times[-1] + steps[-1]
    return np.concatenate([[before], times, [after]])
