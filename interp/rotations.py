"""Unit quaternions: interpolating a part's orientation instead of its vertices.

Convention: a quaternion is an array ``(..., 4)`` in the order ``(w, x, y, z)``
(scalar first); ``q`` and ``-q`` are the same rotation.  A rotation by angle
``theta`` about the unit axis ``n`` is ``(cos(theta/2), sin(theta/2) n)`` and it
turns a vector ``v`` into ``q v q*``.  Angles about one fixed axis need no
quaternions: a ``Track`` of scalar angles does (the seed's wheels).

* ``slerp(q0, q1, t) = q0 (q0* q1)^t = [sin((1-t) W) q0 + sin(t W) q1] / sin W``
  with ``cos W = q0 . q1`` after the sign fix ``q1 -> -q1`` when ``q0 . q1 < 0``
  (shortest arc): constant angular speed, unit length, C0 at the keys when
  chained.  Cost: one dot product, 2 sines and 8 multiply-adds per point.
* ``squad`` (Shoemake 1987): ``squad(q_i, q_{i+1}, s_i, s_{i+1}, u) =
  slerp(slerp(q_i, q_{i+1}, u), slerp(s_i, s_{i+1}, u), 2 u (1 - u))`` with the
  inner control points ``s_i = q_i exp(-(log(q_i* q_{i+1}) + log(q_i* q_{i-1})) / 4)``.
  Passes through the keys, C1 on uniform key times (the rotational analogue of
  Catmull-Rom).  Cost: three slerps per point.
"""
from __future__ import annotations

import numpy as np

from .checks import TrackError, _check_finite, _check_times, _first_index, _interval_index


class QuaternionError(TrackError):
    """A quaternion of zero length, a wrong shape or a non-finite component."""


def _as_quaternions(name: str, q) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 0 or q.shape[-1] != 4:
        raise QuaternionError(f"{name} must have 4 components (w, x, y, z) on its last axis, got shape {q.shape}")
    _check_finite(name, q)
    return q


def normalize(q, name: str = "q") -> np.ndarray:
    """``q / |q|`` for an array of quaternions; a zero-length one raises, naming its index."""
    q = _as_quaternions(name, q)
    norms = np.linalg.norm(q, axis=-1, keepdims=True)
    tiny = norms[..., 0] < 1e-300
    if np.any(tiny):
        raise QuaternionError(f"{name}{_first_index(tiny)[1]} has zero length: no rotation")
    return q / norms


def multiply(a, b) -> np.ndarray:
    """Hamilton product ``a b`` (broadcasting): rotation ``b`` first, then ``a``.  16 multiply-adds."""
    a = _as_quaternions("a", a)
    b = _as_quaternions("b", b)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def conjugate(q) -> np.ndarray:
    """``q* = (w, -x, -y, -z)``: the inverse of a unit quaternion."""
    q = _as_quaternions("q", q)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def from_axis_angle(axis, angle) -> np.ndarray:
    """The unit quaternion ``(cos(angle/2), sin(angle/2) axis/|axis|)``; ``angle`` in radians (broadcasts)."""
    axis = np.asarray(axis, dtype=np.float64)
    if axis.shape[-1:] != (3,):
        raise QuaternionError(f"axis must have 3 components, got shape {axis.shape}")
    _check_finite("axis", axis)
    length = np.linalg.norm(axis, axis=-1, keepdims=True)
    tiny = length[..., 0] < 1e-300
    if np.any(tiny):
        raise QuaternionError(f"axis{_first_index(tiny)[1]} has zero length")
    angle = np.asarray(angle, dtype=np.float64)
    _check_finite("angle", angle)
    half = angle[..., None] / 2.0
    return np.concatenate([np.cos(half), np.sin(half) * axis / length], axis=-1)


def to_matrix(q) -> np.ndarray:
    """The 3x3 rotation matrix ``R`` with ``R v = q v q*`` (shape ``(..., 3, 3)``); ``q`` is normalised first."""
    w, x, y, z = np.moveaxis(normalize(q), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def rotate(q, vectors) -> np.ndarray:
    """``q v q*`` for vectors ``(..., 3)``: ``vectors @ to_matrix(q).T``."""
    return np.asarray(vectors, dtype=np.float64) @ np.swapaxes(to_matrix(q), -1, -2)


def log(q) -> np.ndarray:
    """Logarithm of a unit quaternion: the pure quaternion ``(0, W n)`` with ``q = (cos W, sin W n)``."""
    q = normalize(q)
    vector = q[..., 1:]
    sine = np.linalg.norm(vector, axis=-1, keepdims=True)
    angle = np.arctan2(sine, q[..., :1])
    # W / sin W -> 1 as W -> 0: no division by a vanishing sine.
    scale = np.where(sine > 1e-12, angle / np.where(sine > 1e-12, sine, 1.0), 1.0)
    return np.concatenate([np.zeros_like(angle), scale * vector], axis=-1)


def exp(v) -> np.ndarray:
    """Exponential of a pure quaternion ``(0, W n)``: ``(cos W, sin W n)`` (inverse of ``log``)."""
    v = _as_quaternions("v", v)
    vector = v[..., 1:]
    angle = np.linalg.norm(vector, axis=-1, keepdims=True)
    scale = np.where(angle > 1e-12, np.sin(angle) / np.where(angle > 1e-12, angle, 1.0), 1.0)
    return np.concatenate([np.cos(angle), scale * vector], axis=-1)


def angle_between(q0, q1) -> np.ndarray:
    """Rotation angle (radians, in [0, pi]) that turns ``q0`` into ``q1``: ``2 acos |q0 . q1|``."""
    dot = np.abs(np.sum(normalize(q0, "q0") * normalize(q1, "q1"), axis=-1))
    return 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))


def _slerp_unit(q0: np.ndarray, q1: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Shortest-arc slerp of unit quaternions; ``weight`` carries a trailing axis of length 1."""
    dot = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(dot < 0, -q1, q1)  # shortest arc: q and -q are the same rotation
    half_angle = np.arccos(np.clip(np.abs(dot), 0.0, 1.0))
    small = half_angle < 1e-8
    sine = np.where(small, 1.0, np.sin(half_angle))
    weight0 = np.where(small, 1.0 - weight, np.sin((1.0 - weight) * half_angle) / sine)
    weight1 = np.where(small, weight, np.sin(weight * half_angle) / sine)
    result = weight0 * q0 + weight1 * q1
    return result / np.linalg.norm(result, axis=-1, keepdims=True)


def slerp(q0, q1, t) -> np.ndarray:
    """Spherical linear interpolation along the shorter arc.

    ``slerp(q0, q1, t) = [sin((1 - t) W) q0 + sin(t W) q1'] / sin W`` with
    ``q1' = sign(q0 . q1) q1`` and ``cos W = |q0 . q1|``.  ``q0`` and ``q1`` are
    normalised; ``t`` is an array; the result has shape
    ``broadcast(t, q0[..., 0], q1[..., 0]).shape + (4,)``.  Unit length, constant
    angular speed ``2 W`` (per unit ``t``), passes through ``q0`` at 0 and
    ``q1'`` at 1.  Below W = 1e-8 the nlerp is used (the sines' quotient is 1
    to rounding there).  Cost per point: 2 sines, 8 multiply-adds.
    """
    q0 = normalize(q0, "q0")
    q1 = normalize(q1, "q1")
    t = np.asarray(t, dtype=np.float64)
    _check_finite("t", t)
    return _slerp_unit(q0, q1, t[..., None])


def squad(q0, q1, s0, s1, t) -> np.ndarray:
    """Shoemake's spherical quadrangle: ``slerp(slerp(q0, q1, t), slerp(s0, s1, t), 2 t (1 - t))``.

    Passes through ``q0`` at 0 and ``q1`` at 1 (where ``2 t (1 - t) = 0``);
    ``s0``, ``s1`` shape the tangents.  NB: the keys and control points are
    expected in one hemisphere already (``RotationTrack`` arranges it), so that
    the shortest-arc sign fix inside never separates the two inner slerps.
    Cost per point: three slerps.
    """
    q0, q1, s0, s1 = (normalize(q, name) for q, name in ((q0, "q0"), (q1, "q1"), (s0, "s0"), (s1, "s1")))
    t = np.asarray(t, dtype=np.float64)
    _check_finite("t", t)
    weight = t[..., None]
    return _slerp_unit(_slerp_unit(q0, q1, weight), _slerp_unit(s0, s1, weight), 2.0 * weight * (1.0 - weight))


class RotationTrack:
    """Keyframed orientations: ``RotationTrack(times, quaternions, method="squad")``.

    ``quaternions`` has shape ``(K, 4)`` (or ``(K, P, 4)`` for P parts).  Keys are
    normalised and their signs made consistent (each key in the hemisphere of
    the previous one) so that every interval takes the short way.

    * ``method="slerp"``: piecewise slerp; C0 (the angular velocity jumps at the
      keys), constant angular speed in each interval, passes the keys.
    * ``method="squad"``: C1 on uniform key times, passes the keys, local (a key
      affects two intervals on either side); the end control points are the end
      keys (zero angular acceleration ends, like ``repeat``).  On non-uniform
      times it is evaluated per interval fraction, so the angular velocity has
      the ratio of the interval lengths as a jump.

    Times outside the key range are clamped.  ``track(t)`` returns
    ``t.shape + quaternions.shape[1:]``; ``track.matrices(t)`` the rotation
    matrices.  Cost per point: one (slerp) or three (squad) slerps.
    """

    METHODS = ("slerp", "squad")

    def __init__(self, times, quaternions, method: str = "squad"):
        if method not in self.METHODS:
            raise QuaternionError(f"method: unknown rotation method {method!r}; known: {', '.join(self.METHODS)}")
        self.method = method
        self.times = _check_times(times)
        quaternions = normalize(quaternions, "quaternions")
        if quaternions.shape[0] != self.times.shape[0]:
            raise QuaternionError(
                f"quaternions must have one entry per key along axis 0: times has {self.times.shape[0]} keys, "
                f"quaternions has shape {quaternions.shape}"
            )
        if self.times.shape[0] < 2:
            raise QuaternionError(f"times: a rotation track needs at least 2 keys, got {self.times.shape[0]}")
        keys = quaternions.copy()
        for i in range(1, keys.shape[0]):
            flip = np.sum(keys[i] * keys[i - 1], axis=-1) < 0
            keys[i] = np.where(flip[..., None], -keys[i], keys[i])
        self.keys = keys
        inner = keys.copy()
        for i in range(1, keys.shape[0] - 1):
            inverse = conjugate(keys[i])
            forward = log(multiply(inverse, keys[i + 1]))
            backward = log(multiply(inverse, keys[i - 1]))
            inner[i] = multiply(keys[i], exp(-(forward + backward) / 4.0))
        self.inner = inner

    def __call__(self, t) -> np.ndarray:
        """Orientations at an array of times: shape ``t.shape + quaternions.shape[1:]``, unit length.

        On ``[t_i, t_{i+1}]`` at ``u = (t - t_i) / h_i``: ``slerp(q_i, q_{i+1}, u)`` or
        ``squad(q_i, q_{i+1}, s_i, s_{i+1}, u)``; times outside the keys are clamped.
        Cost per point: a binary search over the keys, then one or three slerps.
        """
        t = np.asarray(t, dtype=np.float64)
        _check_finite("t", t)
        flat = np.clip(t.ravel(), self.times[0], self.times[-1])
        segment = _interval_index(self.times, flat)
        fraction = np.clip((flat - self.times[segment]) / np.diff(self.times)[segment], 0.0, 1.0)
        # Fractions broadcast against the parts axis of (T, P, 4) key arrays.
        shaped = fraction.reshape((-1,) + (1,) * (self.keys.ndim - 2))
        start, stop = self.keys[segment], self.keys[segment + 1]
        if self.method == "slerp":
            result = slerp(start, stop, shaped)
        else:
            result = squad(start, stop, self.inner[segment], self.inner[segment + 1], shaped)
        return result.reshape(t.shape + self.keys.shape[1:])

    def matrices(self, t) -> np.ndarray:
        """Rotation matrices at times ``t``: shape ``t.shape + quaternions.shape[1:-1] + (3, 3)``."""
        return to_matrix(self(t))
