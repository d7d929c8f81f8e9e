"""Posing a glTF scene: node matrices from TRS, morph targets, linear blend skinning.

* A node's local matrix is ``M = T(translation) @ R(rotation) @ S(scale)`` (or its ``matrix``);
  its world matrix ``W = W_parent @ M`` down the hierarchy.
* Morph targets (spec 3.7.2.2): ``p = p_base + sum_k w_k dp_k`` (the same for normals).
* Linear blend skinning (spec 3.7.3): with joint matrices ``J_j = W(joint_j) @ IBM_j``, a vertex
  of the skinned mesh goes to ``p' = sum_i w_i J_{joint_i} p`` (weights normalised to sum 1);
  the skinned mesh node's own transform is not applied, as the spec says.
* Skinned normals: with the skin matrix ``S = sum_i w_i J_{joint_i}`` and ``A`` its 3x3 part, a
  normal goes to ``n' = A^{-T} n / |A^{-T} n|`` (the inverse transpose keeps it perpendicular to
  the skinned surface, which ``A n`` does not when a joint scales unevenly); for a rotation with
  uniform scale ``A^{-T} n`` is parallel to ``A n``, so both agree there.

Cost of skinning: per vertex and influence, 12 multiply-adds (the influence's 3x4 matrix applied
to the point, weighted and summed: the same as blending the matrices first, by linearity); for a
normal, 9 multiply-adds to blend the 3x3 parts, then the cofactors (18 multiplies), one product,
one square root.  Numba loops over vertices, allocating nothing per vertex.
"""
from __future__ import annotations

import numpy as np
from numba import prange
from imaging.compiled import entry_parallel

from interp.rotations import to_matrix


def quaternion_matrix(xyzw: np.ndarray) -> np.ndarray:
    """3x3 rotation of a glTF quaternion ``(x, y, z, w)``: ``interp.rotations.to_matrix`` (which
    normalises) of it reordered to interp's ``(w, x, y, z)``; a zero quaternion (length below
    ``to_matrix``'s 1e-300) is the identity."""
    q = np.asarray(xyzw, dtype=np.float64)
    length = np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(length >= 1e-300, q, np.array([0.0, 0.0, 0.0, 1.0]))
    return to_matrix(q[..., [3, 0, 1, 2]])


def trs_matrix(translation, rotation_xyzw, scale) -> np.ndarray:
    """``T @ R @ S`` as a 4x4."""
    matrix = np.eye(4)
    matrix[:3, :3] = quaternion_matrix(rotation_xyzw) * np.asarray(scale, dtype=np.float64)[None, :]
    matrix[:3, 3] = translation
    return matrix


def world_matrices(local: np.ndarray, order: list[int], parents: list[int]) -> np.ndarray:
    """(N, 4, 4) world matrices; ``order`` lists every node after its parent (-1: a root)."""
    world = np.array(local, dtype=np.float64, copy=True)
    for node in order:
        parent = parents[node]
        if parent >= 0:
            world[node] = world[parent] @ local[node]
    return world


def apply_matrix(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ matrix[:3, :3].T + matrix[:3, 3]


def morph(base: np.ndarray, deltas: np.ndarray | None, weights: np.ndarray | None) -> np.ndarray:
    """``base + sum_k w_k deltas[k]``; ``base`` when there are no targets."""
    if deltas is None or weights is None or len(deltas) == 0:
        return base
    count = min(len(weights), len(deltas))
    return base + np.tensordot(np.asarray(weights[:count], dtype=np.float64), deltas[:count], axes=1)


@entry_parallel
def _skin_kernel(points, joints, weights, joint_matrices, out):
    vertex_count, influences = joints.shape
    for v in prange(vertex_count):
        x, y, z = points[v, 0], points[v, 1], points[v, 2]
        moved_x = moved_y = moved_z = 0.0
        for i in range(influences):
            w = weights[v, i]
            if w != 0.0:
                m = joint_matrices[joints[v, i]]
                moved_x += w * (m[0, 0] * x + m[0, 1] * y + m[0, 2] * z + m[0, 3])
                moved_y += w * (m[1, 0] * x + m[1, 1] * y + m[1, 2] * z + m[1, 3])
                moved_z += w * (m[2, 0] * x + m[2, 1] * y + m[2, 2] * z + m[2, 3])
        out[v, 0], out[v, 1], out[v, 2] = moved_x, moved_y, moved_z


@entry_parallel
def _skin_normals_kernel(normals, joints, weights, joint_matrices, out):
    vertex_count, influences = joints.shape
    for v in prange(vertex_count):
        # a_rc: the skin matrix's 3x3 part, sum_i w_i J_i[:3, :3]
        a00 = a01 = a02 = a10 = a11 = a12 = a20 = a21 = a22 = 0.0
        for i in range(influences):
            w = weights[v, i]
            if w != 0.0:
                m = joint_matrices[joints[v, i]]
                a00 += w * m[0, 0]
                a01 += w * m[0, 1]
                a02 += w * m[0, 2]
                a10 += w * m[1, 0]
                a11 += w * m[1, 1]
                a12 += w * m[1, 2]
                a20 += w * m[2, 0]
                a21 += w * m[2, 1]
                a22 += w * m[2, 2]
        # The cofactor matrix C = det(A) A^{-T}: A^{-T} n up to the sign of det(A), which the length restores.
        # NB: C rather than an inverse, so a flattening joint (det 0) still gives the flattened surface's normal.
        c00 = a11 * a22 - a12 * a21
        c01 = a12 * a20 - a10 * a22
        c02 = a10 * a21 - a11 * a20
        c10 = a02 * a21 - a01 * a22
        c11 = a00 * a22 - a02 * a20
        c12 = a01 * a20 - a00 * a21
        c20 = a01 * a12 - a02 * a11
        c21 = a02 * a10 - a00 * a12
        c22 = a00 * a11 - a01 * a10
        det = a00 * c00 + a01 * c01 + a02 * c02
        x, y, z = normals[v, 0], normals[v, 1], normals[v, 2]
        moved_x = c00 * x + c01 * y + c02 * z
        moved_y = c10 * x + c11 * y + c12 * z
        moved_z = c20 * x + c21 * y + c22 * z
        length = np.sqrt(moved_x * moved_x + moved_y * moved_y + moved_z * moved_z)
        scale = 0.0  # a zero normal stays zero
        if length > 0.0:
            scale = -1.0 / length if det < 0.0 else 1.0 / length
        out[v, 0], out[v, 1], out[v, 2] = moved_x * scale, moved_y * scale, moved_z * scale


def _contiguous(points, joints, weights, joint_matrices):
    return (np.ascontiguousarray(points, np.float64), np.ascontiguousarray(joints, np.int64),
            np.ascontiguousarray(weights, np.float64), np.ascontiguousarray(joint_matrices, np.float64))


def skin(points: np.ndarray, joints: np.ndarray, weights: np.ndarray, joint_matrices: np.ndarray) -> np.ndarray:
    """Linear blend skinning of (V, 3) points: ``sum_i weights[v, i] * joint_matrices[joints[v, i]] @ p_v``.

    ``joints`` (V, I) int64 indices into ``joint_matrices`` (J, 4, 4), ``weights`` (V, I) float64
    already normalised.  Shapes and ranges are the caller's to check (the loader does).
    """
    out = np.empty((points.shape[0], 3), np.float64)
    _skin_kernel(*_contiguous(points, joints, weights, joint_matrices), out)
    return out


def skin_directions(directions: np.ndarray, joints, weights, joint_matrices) -> np.ndarray:
    """Skinned unit normals: ``A^{-T} n`` renormalised, ``A`` the 3x3 part of the vertex's skin matrix
    ``sum_i weights[v, i] * joint_matrices[joints[v, i]]`` (the module docstring); a zero result stays zero."""
    out = np.empty((directions.shape[0], 3), np.float64)
    _skin_normals_kernel(*_contiguous(directions, joints, weights, joint_matrices), out)
    return out
