"""The motion being in-betweened: poses, the seed's rolling jeep, and geometric error measures.

A *pose* is what a keyframe really says: a translation of the whole model and
an angle (degrees) for each part that turns about its own axle, the x axis
through the part's pivot.  Posing the mesh (``raster.transforms.pose_vertices``)
turns a pose into world-space vertices; the seed interpolated those vertices,
and ``pose`` interpolation interpolates the pose's few numbers instead.

The seed's motion (``RollingMotion``), with time measured in key intervals
(key ``i`` at time ``i``)::

    translation(t) = (0, 0, -step * t)           # the jeep's front is at -z: forward is -z
    wheel_angle(t) = -angle * t                   # degrees about +x, for every wheel

Why the minus sign on the angle: a right-handed rotation by ``theta`` about
+x maps ``(y, z)`` to ``(y cos theta - z sin theta, y sin theta + z cos theta)``,
so the top of a wheel, ``(r, 0)`` from the axle, goes to ``z = r sin theta``.
A wheel rolling towards -z carries its top forward, towards -z, hence
``theta < 0``.  Positive ``angle`` and ``step`` therefore mean "rolls forward";
``raster.transforms`` rotates right-handedly about +x (tested in
``tests/test_tweenlab_motion.py``).  NB: 30 degrees per 2 units is not rolling
without slipping for a wheel of radius 1.67 (that needs 68.6 degrees); these
are the seed's numbers, kept so the figures compare.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

#: The four wheels of both jeeps, named as in the Psionic model.
WHEEL_PARTS = ("frw", "rrw", "flw", "rlw")


class MotionError(ValueError):
    """A motion that does not fit its model (a part it names is missing) or a bad motion parameter."""


@dataclass(frozen=True)
class Pose:
    """Translation of the whole model and per-part angles (degrees about the x axis through each part's pivot)."""

    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    part_angles_deg: Mapping[str, float] = field(default_factory=dict)

    def parameters(self, part_names: Sequence[str]) -> np.ndarray:
        """The pose as a vector ``[tx, ty, tz, angle(part_names[0]), ...]`` (absent parts turn 0 degrees)."""
        angles = [float(self.part_angles_deg.get(name, 0.0)) for name in part_names]
        return np.array([*map(float, self.translation), *angles], dtype=np.float64)

    @classmethod
    def from_parameters(cls, vector: np.ndarray, part_names: Sequence[str]) -> "Pose":
        """Inverse of ``parameters``."""
        vector = np.asarray(vector, dtype=np.float64)
        if vector.shape != (3 + len(part_names),):
            raise MotionError(f"pose vector has shape {vector.shape}, expected ({3 + len(part_names)},)")
        translation = (float(vector[0]), float(vector[1]), float(vector[2]))
        return cls(translation, {name: float(vector[3 + k]) for k, name in enumerate(part_names)})


@dataclass(frozen=True)
class RollingMotion:
    """The seed's motion: per key interval every wheel turns ``angle`` degrees rolling forward and the model moves ``step`` along -z.

    ``pose(t)`` is exact at any time ``t`` (in key intervals), also outside
    ``[0, keys - 1]``: the auxiliary (phantom) keys the seed added one key before
    the first and one after the last are ``pose(-1)`` and ``pose(keys)``.
    """

    angle_deg: float = 30.0
    step: float = 2.0
    wheels: tuple[str, ...] = WHEEL_PARTS

    def __post_init__(self) -> None:
        for name, value in (("angle", self.angle_deg), ("step", self.step)):
            if not np.isfinite(value):
                raise MotionError(f"motion: {name}={value!r} must be finite")

    def pose(self, time: float) -> Pose:
        """Exact pose at ``time`` (key intervals): see the module docstring for the formula and the sign."""
        time = float(time)
        angle = -self.angle_deg * time
        return Pose((0.0, 0.0, -self.step * time), {wheel: angle for wheel in self.wheels})

    @property
    def part_names(self) -> tuple[str, ...]:
        """The parts this motion turns (all others stay rigid with the body)."""
        return self.wheels


def check_parts(mesh, part_names: Sequence[str], context: str = "motion") -> None:
    """Raise ``MotionError`` naming the model and the parts the motion needs that the model lacks."""
    missing = [name for name in part_names if name not in mesh.part_names]
    if missing:
        raise MotionError(
            f"{mesh.source or 'model'}: {context} names part(s) {', '.join(missing)} that the model lacks; "
            f"its parts are {', '.join(mesh.part_names) or '(none)'}"
        )


def pose_mesh(mesh, pose: Pose) -> np.ndarray:
    """World-space vertices ``(V, 3)`` of ``mesh`` in ``pose`` (delegates to ``raster.transforms.pose_vertices``)."""
    from raster.transforms import pose_vertices

    return np.asarray(pose_vertices(mesh, dict(pose.part_angles_deg), tuple(pose.translation)), dtype=np.float64)


def vertex_errors(verts_world: np.ndarray, verts_exact: np.ndarray) -> tuple[float, float]:
    """(maximum, RMS) Euclidean distance between corresponding vertices, in model units."""
    distances = np.linalg.norm(np.asarray(verts_world) - np.asarray(verts_exact), axis=-1)
    return float(distances.max(initial=0.0)), float(np.sqrt(np.mean(distances**2))) if distances.size else 0.0


def wheel_radius(verts_world: np.ndarray, mesh, part: str) -> float:
    """RMS distance of a wheel's vertices from its axle, measured in the y-z plane.

    The axle is taken as the line parallel to x through the mean of the
    wheel's own vertices, so a wheel that is merely misplaced measures its true
    size; only a change of shape changes the figure.  Why this measures the
    seed's effect: any blend of rotations of the same wheel,
    ``sum_k w_k R(theta_k)`` with ``sum_k w_k = 1`` (what every vertex
    in-between of a turning wheel is; the weights need not be positive, and
    Catmull-Rom's are not), is a rotation scaled by ``|sum_k w_k e^(i theta_k)|``
    in the y-z plane about the blended axle, so every vertex's distance from
    the axle shrinks or grows by that same factor; the RMS distance changes by
    it exactly.  Cost O(V).
    """
    members = np.asarray(verts_world)[mesh.vertex_parts == mesh.part_index(part)]
    if members.shape[0] == 0:
        raise MotionError(f"{mesh.source or 'model'}: part {part!r} has no vertices")
    radial = members[:, 1:] - members[:, 1:].mean(axis=0)
    return float(np.sqrt(np.mean(np.sum(radial**2, axis=1))))


def wheel_radius_change_pct(verts_world: np.ndarray, verts_exact: np.ndarray, mesh, wheels: Sequence[str]) -> float:
    """Mean over ``wheels`` of the radius change in percent, ``100 (r / r_exact - 1)`` (negative: the wheel shrank)."""
    changes = [100.0 * (wheel_radius(verts_world, mesh, name) / wheel_radius(verts_exact, mesh, name) - 1.0) for name in wheels]
    return float(np.mean(changes)) if changes else 0.0
