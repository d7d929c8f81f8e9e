"""The frame schedule: which times a sequence with ``n`` in-betweens per interval shows.

The idea: the seed's in-betweening spaces ``n`` frames evenly inside every key interval and keeps
the key times exact; ``Track`` then evaluates at these times.  The size is checked before
anything is allocated.  Cost: O(K n).
"""
from __future__ import annotations

import numpy as np

from .checks import TrackError, _check_times

#: Default bound of ``inbetween_times``: 10 M frame times (80 MB), checked before anything is allocated.
MAX_INBETWEEN_FRAMES = 10_000_000


def inbetween_times(key_times, n: int, max_frames: int = MAX_INBETWEEN_FRAMES) -> tuple[np.ndarray, np.ndarray]:
    """Every frame time of a sequence with ``n`` in-betweens per interval, and which frames are keys.

    The seed's schedule: the q-th in-between of the interval ``[t_i, t_{i+1}]``
    sits at ``t_i + (t_{i+1} - t_i) q / (n + 1)``, q = 1..n.  Returns
    ``(times, is_key)`` with ``(K - 1)(n + 1) + 1`` entries; the key times are
    returned exactly (not recomputed).  The seed's 3 keys with n = 3: 9 frames, 6
    interpolated.  More than ``max_frames`` frames is a ``TrackError`` before any allocation.  Cost O(K n).
    """
    key_times = _check_times(key_times)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise TrackError(f"n: number of in-betweens must be an integer >= 0, got {n!r}")
    if key_times.shape[0] < 1:
        raise TrackError("key_times: needs at least one key")
    count = (key_times.shape[0] - 1) * (n + 1) + 1
    if count > max_frames:
        raise TrackError(f"n={n} in-betweens between {key_times.shape[0]} keys make {count} frames, over max_frames="
                         f"{max_frames} (pass a larger max_frames to allow it)")
    fractions = np.arange(n + 1) / (n + 1)
    steps = np.diff(key_times)
    body = (key_times[:-1, None] + steps[:, None] * fractions[None, :]).ravel()
    times = np.concatenate([body, key_times[-1:]])
    is_key = np.zeros(times.shape[0], dtype=bool)
    is_key[:: n + 1] = True
    return times, is_key
