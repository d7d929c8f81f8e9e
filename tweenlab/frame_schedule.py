"""Frame schedules: which times a keyed sequence shows, which are keys, how long each is shown; the frame limit.

Two ways to place frames between keys at times ``t_0 < ... < t_(K-1)``: ``inbetweens = n`` (the
seed's, every key plus ``n`` evenly spaced in-betweens per interval) or ``fps = f`` (frames every
``1/f`` seconds from the first key to the last).  The count is checked from the arithmetic
against ``MAX_FRAMES`` (or ``--max-frames``) before any array is made, so ``inbetweens = 10**12``
is refused at once.  ``tweenlab render`` (keyframe and glTF animation specs) and ``tweenlab
experiment`` share this limit and ``SequenceError``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

#: Most frames one rendered sequence may have (checked from the arithmetic, before any allocation), the
#: one frame limit of the project: ``tweenlab render`` (keyframe and glTF animation specs) and ``tweenlab
#: experiment`` (per method) import it, and ``--max-frames N`` raises it on both.  5000 frames = 3.5
#: minutes at 24 fps.
MAX_FRAMES = 5000
#: Frames of rounding allowed when a time falls on a frame (the last key of a whole number of frames, a key
#: on a frame of an fps schedule).
FRAME_ALLOWANCE = 1e-9


def check_frame_limit(count: float, max_frames: int, asked: str, error: type[ValueError] | None = None) -> None:
    """Refuse ``count`` frames (an int, or a float that may be inf) over ``max_frames``, in the one wording:
    what was ``asked``, how many frames it makes, the limit, what it is and how to raise it.  ``error``
    defaults to ``SequenceError``."""
    if count <= max_frames:  # an infinite or NaN count is refused too
        return
    if isinstance(count, int) and count < 10**12:
        shown = str(count)
    else:
        try:
            shown = f"{float(count):.4g}"
        except OverflowError:  # an int past float64
            shown = "more than 1.8e+308"
    what = "tweenlab.frame_schedule.MAX_FRAMES" if max_frames == MAX_FRAMES else "--max-frames"
    raise (error or SequenceError)(
        f"{asked} make {shown} frames, over the limit of {max_frames} frames ({what}, the most frames one "
        "sequence may have; raise it with --max-frames)")


class SequenceError(ValueError):
    """A sequence request that cannot be rendered (bad frame rate, unsupported end condition, ...)."""


@dataclass(frozen=True)
class Schedule:
    """Frame times (seconds, or key intervals), which frames are keys, and each frame's display duration (ms)."""

    times: np.ndarray
    is_key: np.ndarray
    durations_ms: np.ndarray

    def __len__(self) -> int:
        return int(self.times.shape[0])


def schedule(key_times: Sequence[float], inbetweens: int | None = None, fps: float | None = None,
             seconds_per_unit: float = 1.0, max_frames: int = MAX_FRAMES) -> Schedule:
    """Frame times for a keyed sequence.

    ``inbetweens = n``: the seed's schedule, every key plus ``n`` frames at
    ``t = t_i + (t_(i+1) - t_i) q / (n + 1)``, q = 1..n, in each interval
    (``interp.inbetween_times``).  ``fps = f``: frames at ``t_0 + k / f``
    up to the last key.  Exactly one of the two.  A frame is shown until the
    next one starts (``seconds_per_unit`` converts time units to seconds);
    the last frame for as long as the one before it.  More than ``max_frames`` frames is a
    ``SequenceError`` raised before anything is allocated (``_check_frame_count``).
    """
    key_times = np.asarray(key_times, dtype=np.float64)
    if (inbetweens is None) == (fps is None):
        raise SequenceError("give exactly one of inbetweens and fps")
    _check_frame_count(key_times, inbetweens, fps, seconds_per_unit, max_frames)
    if inbetweens is not None:
        if int(inbetweens) != inbetweens or inbetweens < 0:
            raise SequenceError(f"inbetweens={inbetweens!r} must be a whole number >= 0")
        import interp

        times, is_key = interp.inbetween_times(key_times, int(inbetweens), max_frames=max_frames)
        times = np.asarray(times, dtype=np.float64)
        is_key = np.asarray(is_key, dtype=bool)
    else:
        if not np.isfinite(fps) or fps <= 0:
            raise SequenceError(f"fps={fps!r} must be a positive number")
        span = (key_times[-1] - key_times[0]) * seconds_per_unit
        # The allowance keeps the last key when the span is a whole number of frames.
        count = int(np.floor(span * fps + FRAME_ALLOWANCE)) + 1
        times = key_times[0] + np.arange(count) / (fps * seconds_per_unit)
        is_key = _frames_on_keys(key_times, fps * seconds_per_unit, count)
    if len(times) > 1:
        gaps = np.diff(times) * seconds_per_unit * 1000.0
        durations = np.append(gaps, gaps[-1])
    else:
        durations = np.array([1000.0 / (fps or 1.0)])
    return Schedule(times, is_key, durations)


def _frames_on_keys(key_times: np.ndarray, frames_per_unit: float, count: int) -> np.ndarray:
    """Which of the ``count`` frames at ``t_0 + k / frames_per_unit`` fall on a key, within ``FRAME_ALLOWANCE``
    of a frame (as ``schedule`` keeps the last key).  Each key's frame position, rounded: O(frames + keys), where
    comparing every frame with every key held frames x keys booleans, and a tolerance of 1e-9 / fps became
    infinite for a tiny fps."""
    positions = (key_times - key_times[0]) * frames_per_unit
    nearest = np.rint(positions)
    on_a_frame = (np.abs(positions - nearest) <= FRAME_ALLOWANCE) & (nearest >= 0) & (nearest < count)
    is_key = np.zeros(count, dtype=bool)
    is_key[nearest[on_a_frame].astype(np.int64)] = True
    return is_key


def _check_frame_count(key_times: np.ndarray, inbetweens, fps, seconds_per_unit: float, max_frames: int) -> None:
    """Refuse a schedule of more than ``max_frames`` frames from its arithmetic alone (no array of that size)."""
    if inbetweens is not None:
        try:
            count = (len(key_times) - 1) * (int(inbetweens) + 1) + 1
        except (TypeError, ValueError, OverflowError):
            return  # schedule's own check names the bad value
        asked = f"{inbetweens} in-betweens between {len(key_times)} keys"
    else:
        try:
            fps_value = float(fps)
        except (TypeError, ValueError, OverflowError):
            return
        if not (np.isfinite(fps_value) and fps_value > 0) or len(key_times) < 1:
            return
        with np.errstate(all="ignore"):
            count = float((key_times[-1] - key_times[0]) * seconds_per_unit * fps_value) + 1
        asked = f"fps {fps_value:g} over {float(key_times[-1] - key_times[0]) * seconds_per_unit:g} s"
    check_frame_limit(count, max_frames, asked)
