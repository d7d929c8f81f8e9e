"""Posing a glTF scene: node matrices from TRS, morph targets, linear blend skinning.

* A node's local matrix is ``M = T(translation) @ R(rotation) @ S(scale)`` (or its ``matrix``);
  its world matrix ``W = W_parent @ M`` down the hierarchy.
* Morph targets (spec 3.7.2.2): ``p = p_base + sum_k w_k dp_k`` (the same for normals).
* Linear blend skinning (spec 3.7.3): with joint matrices ``J_j = W(joint_j) @ IBM_j``, a vertex
  of the skinned mesh goes to ``p' = sum_i w_i J_{joint_i} p`` (weights normalised to sum 1);
  the skinned mesh node's own transform is not applied, as the spec says.

Cost of skinning: per vertex, the influences' 3x4 matrices are blended (12 multiply-adds per
influence) and applied once (9 multiply-adds and 3 adds), in a numba loop over vertices.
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
        blend = np.zeros((3, 4))
        for i in range(influences):
            w = weights[v, i]
            if w != 0.0:
                m = joint_matrices[joints[v, i]]
                for r in range(3):
                    for c in range(4):
                        blend[r, c] += w * m[r, c]
        x, y, z = points[v, 0], points[v, 1], points[v, 2]
        for r in range(3):
            out[v, r] = blend[r, 0] * x + blend[r, 1] * y + blend[r, 2] * z + blend[r, 3]


def skin(points: np.ndarray, joints: np.ndarray, weights: np.ndarray, joint_matrices: np.ndarray) -> np.ndarray:
    """Linear blend skinning of (V, 3) points: ``sum_i weights[v, i] * joint_matrices[joints[v, i]] @ p_v``.

    ``joints`` (V, I) int64 indices into ``joint_matrices`` (J, 4, 4), ``weights`` (V, I) float64
    already normalised.  Shapes and ranges are the caller's to check (the loader does).
    """
    out = np.empty((points.shape[0], 3), np.float64)
    _skin_kernel(np.ascontiguousarray(points, np.float64), np.ascontiguousarray(joints, np.int64),
                 np.ascontiguousarray(weights, np.float64), np.ascontiguousarray(joint_matrices, np.float64), out)
    return out


def skin_directions(directions: np.ndarray, joints, weights, joint_matrices) -> np.ndarray:
    """Normals through the blended matrices' 3x3 parts (translation dropped), renormalised."""
    linear = np.array(joint_matrices, copy=True)
    linear[:, :3, 3] = 0.0
    moved = skin(directions, joints, weights, linear)
    length = np.linalg.norm(moved, axis=1, keepdims=True)
    return moved / np.where(length > 0, length, 1.0)
