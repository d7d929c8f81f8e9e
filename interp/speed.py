"""Speed control (the seed's future work): easing in and out, and constant speed along a path.

Both are *retimings*: a monotone map ``s -> t`` applied before a track, so the
path stays the same and only the pace along it changes.

* ``ease_in_out(s, ease_in, ease_out)`` on ``[0, 1]``: constant acceleration
  for the first ``ease_in`` of the time, constant speed, constant deceleration
  for the last ``ease_out``.  C1 (the acceleration jumps where the phases meet).
* ``ArcLength(track)``: the arc length ``L(t) = integral |Q'(t)| dt`` of a curve
  in space and its inverse, so ``track(arc.time_at(s))`` moves at unit speed.
"""
from __future__ import annotations

import numpy as np

from .checks import TrackError, _check_finite, _interval_index
from .tracks import Track


class SpeedError(TrackError):
    """Bad easing fractions, or a track that is no single curve in space."""


def ease_in_out(s, ease_in: float = 0.25, ease_out: float = 0.25) -> np.ndarray:
    """Retime ``s`` in [0, 1] with a trapezoidal speed profile; returns ``d(s)`` in [0, 1].

    With ``a = ease_in``, ``b = ease_out`` and the cruise speed ``v = 2 / (2 - a - b)``::

        d(s) = v s^2 / (2 a)                   for s < a          (accelerate)
             = v (s - a / 2)                   for a <= s <= 1 - b  (cruise)
             = 1 - v (1 - s)^2 / (2 b)         for s > 1 - b      (decelerate)

    ``d(0) = 0``, ``d(1) = 1``, monotone, C1; ``a = b = 0`` is the identity and
    ``a + b = 1`` the smoothest (no cruise).  ``s`` outside [0, 1] is clamped.
    Cost: a few multiply-adds per point.
    """
    for name, value in (("ease_in", ease_in), ("ease_out", ease_out)):
        if not np.isfinite(value) or not 0.0 <= value <= 1.0:
            raise SpeedError(f"{name} must be a fraction in [0, 1], got {value!r}")
    if ease_in + ease_out > 1.0 + 1e-12:
        raise SpeedError(f"ease_in + ease_out must be at most 1, got {ease_in} + {ease_out}")
    s = np.asarray(s, dtype=np.float64)
    _check_finite("s", s)
    s = np.clip(s, 0.0, 1.0)
    cruise = 2.0 / (2.0 - ease_in - ease_out)
    # Each phase's formula is evaluated only over its own range (np.where computes both branches, and
    # s^2 / (2 a) overflows for a tiny a far from the start).
    into, left = np.minimum(s, ease_in), np.minimum(1.0 - s, ease_out)
    accelerating = cruise * into * into / (2.0 * ease_in) if ease_in > 0 else np.zeros_like(s)
    decelerating = 1.0 - cruise * left * left / (2.0 * ease_out) if ease_out > 0 else np.ones_like(s)
    cruising = cruise * (s - ease_in / 2.0)
    return np.where(s < ease_in, accelerating, np.where(s > 1.0 - ease_out, decelerating, cruising))


def ease_times(t, start: float, stop: float, ease_in: float = 0.25, ease_out: float = 0.25) -> np.ndarray:
    """``start + (stop - start) ease_in_out((t - start) / (stop - start))``: eased frame times for a track.

    Same profile, continuity (C1) and clamping as ``ease_in_out``, on ``[start, stop]`` instead of
    ``[0, 1]``; the retimed track still passes its keys at ``start`` and ``stop``.  Cost: a few
    multiply-adds per point.
    """
    if not stop > start:
        raise SpeedError(f"stop must be greater than start, got start={start!r}, stop={stop!r}")
    t = np.asarray(t, dtype=np.float64)
    return start + (stop - start) * ease_in_out((t - start) / (stop - start), ease_in, ease_out)


def _gauss_legendre_unit(count: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights moved from [-1, 1] to [0, 1] (exact for degree 2 count - 1)."""
    nodes, weights = np.polynomial.legendre.leggauss(count)
    return (nodes + 1.0) / 2.0, weights / 2.0


#: 5-point Gauss-Legendre nodes on [0, 1] and their weights (exact for polynomials of degree 9).
_NODES, _WEIGHTS = _gauss_legendre_unit(5)


class ArcLength:
    """Arc length of a curve in space ``Q(t)`` (a ``Track`` with values ``(K, D)``) and its inverse.

    ``L(t) = integral_{t_0}^{t} |Q'(tau)| dtau``: each key interval is cut into
    ``pieces`` equal parts, each integrated by 5-point Gauss-Legendre (the speed
    of a cubic is smooth inside an interval; its kinks sit at the keys, which
    are piece boundaries).  ``time_at(s)`` inverts it with Newton steps
    ``t <- t - (L(t) - s) / |Q'(t)|`` bracketed by the table, so
    ``track(time_at(s))`` moves at unit speed: constant-speed traversal.

    Cost: ``5 pieces (K - 1)`` derivative evaluations to build; per inverted
    point, 6 Newton steps of 6 derivative evaluations each (a fixed count: no
    per-point convergence test, so the arrays stay whole).
    """

    def __init__(self, track: Track, pieces: int = 32):
        if len(track.value_shape) != 1:
            raise SpeedError(f"track: arc length needs a curve with values (K, D), got value shape {track.value_shape}")
        if not isinstance(pieces, (int, np.integer)) or pieces < 1:
            raise SpeedError(f"pieces must be a positive integer, got {pieces!r}")
        self.track = track
        fractions = np.linspace(0.0, 1.0, pieces + 1)
        starts = track.times[:-1, None] + np.diff(track.times)[:, None] * fractions[None, :-1]
        self.table_times = np.concatenate([starts.ravel(), track.times[-1:]])
        widths = np.diff(self.table_times)
        pieces_length = self._integrate(self.table_times[:-1], widths)
        self.table_lengths = np.concatenate([[0.0], np.cumsum(pieces_length)])
        self.total = float(self.table_lengths[-1])

    def _speed(self, t: np.ndarray) -> np.ndarray:
        return np.linalg.norm(self.track.derivative(t), axis=-1)

    def _integrate(self, starts: np.ndarray, widths: np.ndarray) -> np.ndarray:
        """``integral_{start}^{start + width} |Q'|`` for arrays of starts and widths (one interval each)."""
        nodes = starts[:, None] + widths[:, None] * _NODES[None, :]
        # Nodes sit strictly inside the piece, so the derivative of the piece's own interval is used.
        return widths * (self._speed(nodes.ravel()).reshape(nodes.shape) @ _WEIGHTS)

    def length_at(self, t) -> np.ndarray:
        """``L(t)``, the arc length from the first key to time ``t`` (clamped to the key range)."""
        t = np.asarray(t, dtype=np.float64)
        _check_finite("t", t)
        flat = np.clip(t.ravel(), self.table_times[0], self.table_times[-1])
        piece = _interval_index(self.table_times, flat)
        start = self.table_times[piece]
        return (self.table_lengths[piece] + self._integrate(start, flat - start)).reshape(t.shape)

    def time_at(self, length) -> np.ndarray:
        """The time ``t`` with ``L(t) = length`` (``length`` clamped to ``[0, total]``)."""
        length = np.asarray(length, dtype=np.float64)
        _check_finite("length", length)
        target = np.clip(length.ravel(), 0.0, self.total)
        piece = _interval_index(self.table_lengths, target)
        low, high = self.table_times[piece], self.table_times[piece + 1]
        span = self.table_lengths[piece + 1] - self.table_lengths[piece]
        guess = low + (high - low) * np.where(span > 0, (target - self.table_lengths[piece]) / np.where(span > 0, span, 1.0), 0.0)
        t = guess
        for _ in range(6):
            error = self.table_lengths[piece] + self._integrate(low, t - low) - target
            speed = self._speed(t)
            step = np.where(speed > 1e-300, error / np.where(speed > 1e-300, speed, 1.0), 0.0)
            # The piece brackets the answer: a Newton step never leaves it.
            t = np.clip(t - step, low, high)
        return t.reshape(length.shape)

    def constant_speed_times(self, count: int) -> np.ndarray:
        """``count`` times whose points are equally spaced along the curve (first and last key included)."""
        if not isinstance(count, (int, np.integer)) or count < 2:
            raise SpeedError(f"count must be an integer >= 2, got {count!r}")
        return self.time_at(np.linspace(0.0, self.total, count))

    def __call__(self, length) -> np.ndarray:
        """The point at arc length ``length`` from the start: ``track(time_at(length))``."""
        return self.track(self.time_at(length))
