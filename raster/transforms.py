"""4x4 transforms in OpenGL's conventions, and the per-part pose of a mesh.

Column vectors, right-handed, the camera looks down its -z axis::

    p_clip = projection @ view @ model @ [x, y, z, 1]^T

Matrices are float64 numpy arrays; apply them to row-vector arrays of points as
``points @ matrix.T``.  Every function here is whole-array numpy: these run once
per frame (or once per part), never per pixel.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .mesh import Mesh


class TransformError(ValueError):
    """A transform parameter out of range (non-finite, zero-length axis, near >= far, ...)."""


def _vector3(value, name: str) -> np.ndarray:
    vector = np.asarray(value, dtype=np.float64).reshape(-1)
    if vector.shape != (3,) or not np.all(np.isfinite(vector)):
        raise TransformError(f"{name} must be three finite numbers, got {value!r}")
    return vector


def translate(offset) -> np.ndarray:
    """``T(d)``: ``p -> p + d``."""
    matrix = np.eye(4)
    matrix[:3, 3] = _vector3(offset, "translation")
    return matrix


def scaling(factors) -> np.ndarray:
    """``S(s)``: ``p -> (s_x x, s_y y, s_z z)``."""
    matrix = np.eye(4)
    matrix[[0, 1, 2], [0, 1, 2]] = _vector3(factors, "scale")
    return matrix


def _rotation(axis: int, degrees: float) -> np.ndarray:
    if not np.isfinite(degrees):
        raise TransformError(f"rotation angle must be finite, got {degrees!r}")
    angle = np.deg2rad(float(degrees))
    cos, sin = np.cos(angle), np.sin(angle)
    first, second = [(1, 2), (2, 0), (0, 1)][axis]
    matrix = np.eye(4)
    matrix[first, first] = cos
    matrix[first, second] = -sin
    matrix[second, first] = sin
    matrix[second, second] = cos
    return matrix


def rotation_x(degrees: float) -> np.ndarray:
    """Counter-clockwise looking from +x towards the origin: ``y -> z``.  ``R_x(a) = [[1,0,0],[0,c,-s],[0,s,c]]``."""
    return _rotation(0, degrees)


def rotation_y(degrees: float) -> np.ndarray:
    """Counter-clockwise looking from +y: ``z -> x``.  ``R_y(a) = [[c,0,s],[0,1,0],[-s,0,c]]``."""
    return _rotation(1, degrees)


def rotation_z(degrees: float) -> np.ndarray:
    """Counter-clockwise looking from +z: ``x -> y``.  ``R_z(a) = [[c,-s,0],[s,c,0],[0,0,1]]``."""
    return _rotation(2, degrees)


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """The view matrix of a camera at ``eye`` looking at ``target`` (gluLookAt).

    ``f = normalize(target - eye)``, ``s = normalize(f x up)``, ``u = s x f``;
    rows ``s, u, -f`` form an orthonormal rotation, followed by ``-eye``:
    the camera sits at the origin of view space looking down -z with ``u`` up.
    Raises ``TransformError`` when ``eye == target`` or ``up`` is parallel to the view.
    """
    eye = _vector3(eye, "eye")
    target = _vector3(target, "target")
    up = _vector3(up, "up")
    forward = target - eye
    length = np.linalg.norm(forward)
    if length == 0.0:
        raise TransformError(f"look_at: eye and target are the same point {eye.tolist()}")
    forward = forward / length
    side = np.cross(forward, up)
    side_length = np.linalg.norm(side)
    if side_length < 1e-12 * max(1.0, np.linalg.norm(up)):
        raise TransformError(f"look_at: up {up.tolist()} is parallel to the view direction {forward.tolist()}")
    side = side / side_length
    true_up = np.cross(side, forward)
    matrix = np.eye(4)
    matrix[0, :3] = side
    matrix[1, :3] = true_up
    matrix[2, :3] = -forward
    matrix[:3, 3] = -matrix[:3, :3] @ eye
    return matrix


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """gluPerspective: ``f = 1 / tan(fov_y / 2)``::

        [[f/aspect, 0, 0, 0],
         [0, f, 0, 0],
         [0, 0, (far+near)/(near-far), 2 far near/(near-far)],
         [0, 0, -1, 0]]

    maps view-space ``z = -near`` to NDC ``-1`` and ``z = -far`` to ``+1``; ``w_clip = -z_view``.
    """
    if not (np.isfinite(fov_y_deg) and 0.0 < fov_y_deg < 180.0):
        raise TransformError(f"fov must be in (0, 180) degrees, got {fov_y_deg!r}")
    if not (np.isfinite(aspect) and aspect > 0.0):
        raise TransformError(f"aspect must be positive, got {aspect!r}")
    if not (np.isfinite(near) and np.isfinite(far) and 0.0 < near < far):
        raise TransformError(f"perspective needs 0 < near < far, got near={near!r} far={far!r}")
    focal = 1.0 / np.tan(np.deg2rad(fov_y_deg) / 2.0)
    matrix = np.zeros((4, 4))
    matrix[0, 0] = focal / aspect
    matrix[1, 1] = focal
    matrix[2, 2] = (far + near) / (near - far)
    matrix[2, 3] = 2.0 * far * near / (near - far)
    matrix[3, 2] = -1.0
    return matrix


def orthographic(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """glOrtho: maps the box ``[left,right] x [bottom,top] x [-near,-far]`` (view space) to the NDC cube, ``w_clip = 1``."""
    values = (left, right, bottom, top, near, far)
    if not all(np.isfinite(v) for v in values) or right <= left or top <= bottom or far <= near:
        raise TransformError(f"orthographic needs left<right, bottom<top, near<far, got {values}")
    matrix = np.eye(4)
    matrix[0, 0] = 2.0 / (right - left)
    matrix[1, 1] = 2.0 / (top - bottom)
    matrix[2, 2] = -2.0 / (far - near)
    matrix[0, 3] = -(right + left) / (right - left)
    matrix[1, 3] = -(top + bottom) / (top - bottom)
    matrix[2, 3] = -(far + near) / (far - near)
    return matrix


def part_matrices(
    mesh: Mesh, part_angles_deg: Mapping[str, float] | None = None, translation: Sequence[float] = (0.0, 0.0, 0.0)
) -> np.ndarray:
    """Model matrix of every part, (P, 4, 4).

    ``M_p = T(translation) @ T(pivot_p) @ R_x(angle_p) @ T(-pivot_p)``: a part turns
    about the x axis through its pivot (a wheel about its axle), then the whole
    model moves.  Parts not named in ``part_angles_deg`` keep angle 0.  An unknown
    name raises the mesh's ``ModelFormatError`` listing the known parts.
    """
    offset = translate(translation)
    matrices = np.repeat(offset[None], len(mesh.part_names), axis=0)
    for name, degrees in (part_angles_deg or {}).items():
        part = mesh.part_index(name)
        pivot = np.asarray(mesh.part_pivots[part], dtype=np.float64)
        matrices[part] = offset @ translate(pivot) @ rotation_x(float(degrees)) @ translate(-pivot)
    return matrices


def pose_vertices(
    mesh: Mesh, part_angles_deg: Mapping[str, float] | None = None, translation: Sequence[float] = (0.0, 0.0, 0.0)
) -> np.ndarray:
    """``verts_world`` (V, 3) float64: each vertex moved by its part's matrix (see ``part_matrices``).

    Cost: one 3x3 product per vertex of a turned part, one addition per vertex otherwise.
    """
    matrices = part_matrices(mesh, part_angles_deg, translation)
    verts_model = np.asarray(mesh.positions, dtype=np.float64)
    verts_world = verts_model + translate(translation)[:3, 3]
    for name in part_angles_deg or {}:
        part = mesh.part_index(name)
        members = mesh.vertex_parts == part
        verts_world[members] = verts_model[members] @ matrices[part, :3, :3].T + matrices[part, :3, 3]
    return verts_world


def normal_matrices(matrices: np.ndarray) -> np.ndarray:
    """Inverse transpose of each 3x3 block, (P, 3, 3): normals stay perpendicular to surfaces."""
    return np.linalg.inv(matrices[:, :3, :3]).transpose(0, 2, 1)
