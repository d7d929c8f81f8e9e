"""Skinned normals (glTF 2.0, 3.7.3): through the inverse transpose of the skin matrix's 3x3 part, renormalised.

The property that defines them: a flat triangle whose three corners share their weights moves by one
affine map ``p -> A p + t``, and its skinned normal must stay perpendicular to its skinned edges
(``(A^{-T} n) . (A e) = n . e = 0``), unit, and on the side ``A n`` points to (``(A^{-T} n) . (A n) = |n|^2``).
``A n`` itself tilts away from the surface when a joint scales unevenly; for rotations and uniform
scales the two agree (``A^{-T}`` is then ``A / s^2``), so files without uneven scale render as before.
"""
from __future__ import annotations

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from gltf_raw import RawGltf
from interp.rotations import to_matrix
from raster.gltf_pose import skin, skin_directions
from raster.gltf_scene import load_gltf_scene, pose_scene

# Three flat triangles, each in an axis plane (so the file's float32 normals are exact), corners unshared.
TRIANGLES_REST = np.array([
    [[0, 0, 0], [1, 0, 0], [0, 1, 0]],  # z = 0, normal +z
    [[0, 0, 0], [0, 1, 0], [0, 0, 1]],  # x = 0, normal +x
    [[0, 0, 0], [0, 0, 1], [1, 0, 0]],  # y = 0, normal +y
], np.float64)
NORMALS_REST = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], np.float64)
# Per triangle, the weights of joints (hip, knee, mirror), the same at its three corners.
TRIANGLE_WEIGHTS = np.array([[0.0, 1.0, 0.0], [0.3, 0.7, 0.0], [0.0, 0.25, 0.75]])


def _unit(vectors):
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


def _skinned_file(tmp_path):
    """Joint "hip" scales unevenly (3, 1, 0.25); its child "knee" turns 50 degrees about (1, 1, 0) and moves;
    "mirror" (a root) scales by (-2, 1, 1.5), a negative determinant."""
    raw = RawGltf()
    positions = TRIANGLES_REST.reshape(-1, 3).astype(np.float32)
    normals = np.repeat(NORMALS_REST, 3, axis=0).astype(np.float32)
    joints = np.tile(np.array([0, 1, 2, 0], np.uint8), (9, 1))
    weights = np.column_stack([np.repeat(TRIANGLE_WEIGHTS, 3, axis=0), np.zeros(9)]).astype(np.float32)
    primitive = {"attributes": {"POSITION": raw.accessor(positions, 5126, "VEC3"),
                                "NORMAL": raw.accessor(normals, 5126, "VEC3"),
                                "JOINTS_0": raw.accessor(joints, 5121, "VEC4"),
                                "WEIGHTS_0": raw.accessor(weights, 5126, "VEC4")}}
    raw.add("meshes", {"primitives": [primitive]})
    half = np.radians(50.0) / 2
    axis = np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0)
    raw.add("nodes", {"name": "body", "mesh": 0, "skin": 0})
    raw.add("nodes", {"name": "hip", "scale": [3.0, 1.0, 0.25], "children": [2]})
    raw.add("nodes", {"name": "knee", "translation": [0.5, -1.0, 2.0],
                      "rotation": [*(np.sin(half) * axis).tolist(), float(np.cos(half))]})
    raw.add("nodes", {"name": "mirror", "scale": [-2.0, 1.0, 1.5], "translation": [1.0, 0.0, 0.0]})
    raw.add("skins", {"joints": [1, 2, 3]})
    raw.add("scenes", {"nodes": [0, 1, 3]})
    return raw.write_glb(tmp_path / "skinned.glb")


def _joint_matrices(scene):
    world = pose_scene(scene)[2]
    skin_spec = scene.skins[0]
    return world[skin_spec.joints] @ skin_spec.inverse_bind


def _assert_surface_normals(verts, normals, reference_side, tolerance):
    """Each triangle's corner normals: perpendicular to its edges (unit edges), unit, on ``reference_side``'s side."""
    verts, normals = verts.reshape(-1, 3, 3), normals.reshape(-1, 3, 3)
    edges = _unit(np.stack([verts[:, 1] - verts[:, 0], verts[:, 2] - verts[:, 0], verts[:, 2] - verts[:, 1]], axis=1))
    across = np.einsum("tce,tke->tck", normals, edges)  # every corner's normal against every edge
    assert np.abs(across).max() <= tolerance, np.abs(across).max()
    np.testing.assert_allclose(np.linalg.norm(normals, axis=-1), 1.0, atol=tolerance)
    assert (np.einsum("tce,tce->tc", normals, reference_side.reshape(-1, 3, 3)) > 0).all()


def test_skinned_normals_of_a_file_stay_perpendicular_to_unevenly_scaled_triangles(tmp_path):
    scene = load_gltf_scene(_skinned_file(tmp_path))
    primitive = scene.primitives[0]
    matrices = _joint_matrices(scene)
    verts = skin(primitive.positions, primitive.joints, primitive.weights, matrices)
    normals = skin_directions(primitive.normals, primitive.joints, primitive.weights, matrices)
    # The skin matrix's 3x3 part applied to the rest normal: the side the surface's normal keeps.
    blends = np.einsum("vi,virc->vrc", primitive.weights, matrices[primitive.joints][:, :, :3, :3])
    pushed = np.einsum("vrc,vc->vr", blends, primitive.normals)
    _assert_surface_normals(verts, normals, pushed, 1e-9)
    # The old way (A n) really is wrong here: the test would fail on it.
    assert np.abs(np.einsum("vr,vr->v", _unit(pushed), normals) - 1.0).max() > 1e-2
    # Through the whole loader (float32 normals per corner, as the renderer gets them).
    verts_world, normals_world, _ = pose_scene(scene, want_normals=True)
    _assert_surface_normals(verts_world, normals_world.astype(np.float64), pushed, 1e-6)
    np.testing.assert_allclose(scene.mesh.corner_normals.reshape(-1, 3), normals, atol=1e-6)


def _rotation(draw_vector):
    return to_matrix(np.asarray(draw_vector) / np.linalg.norm(draw_vector))


quaternions = st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1)
scales = st.floats(0.25, 4.0)


@given(rotations=st.lists(quaternions, min_size=3, max_size=3), stretch=st.lists(st.lists(scales, min_size=3, max_size=3),
       min_size=3, max_size=3), mirror=st.booleans(), weights=st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3),
       corners=st.lists(st.floats(-2, 2), min_size=9, max_size=9), offsets=st.lists(st.floats(-5, 5), min_size=9, max_size=9))
def test_any_skin_keeps_a_flat_triangles_normal_perpendicular_unit_and_on_its_side(rotations, stretch, mirror, weights,
                                                                                   corners, offsets):
    matrices = np.tile(np.eye(4), (3, 1, 1))
    for joint in range(3):
        matrices[joint, :3, :3] = _rotation(rotations[joint]) @ np.diag(stretch[joint])
        matrices[joint, :3, 3] = offsets[3 * joint:3 * joint + 3]
    if mirror:
        matrices[:, 0, :] *= -1.0  # every joint mirrored: a negative determinant
    assume(sum(weights) > 0.1)
    shares = np.tile(np.asarray(weights) / sum(weights), (3, 1))
    blend = np.einsum("i,irc->rc", shares[0], matrices[:, :3, :3])
    assume(np.linalg.cond(blend) < 1e3)  # a blend of opposite turns can flatten: then no plane is well defined
    triangle = np.array(corners).reshape(3, 3)
    face = np.cross(triangle[1] - triangle[0], triangle[2] - triangle[0])
    assume(np.linalg.norm(face) > 1e-2 * max(1.0, np.abs(triangle).max()) ** 2)
    normals = np.tile(_unit(face), (3, 1))
    joints = np.tile(np.arange(3), (3, 1))
    verts = skin(triangle, joints, shares, matrices)
    moved = skin_directions(normals, joints, shares, matrices)
    _assert_surface_normals(verts, moved, normals @ blend.T, 1e-9)


@given(quaternion=quaternions, uniform=st.lists(scales, min_size=4, max_size=4),
       turns=st.lists(quaternions, min_size=20, max_size=20), seed=st.integers(0, 2**32 - 1))
def test_rotations_and_uniform_scales_skin_normals_as_the_matrices_themselves_do(quaternion, uniform, turns, seed):
    """Where every blend is a rotation times a uniform scale, ``A^{-T} n`` is parallel to ``A n``: the previous
    (matrix itself, renormalised) result, blended here with numpy."""
    rng = np.random.default_rng(seed)
    normals = _unit(rng.normal(size=(20, 3)))
    # (a) four joints sharing one rotation, scaled uniformly each, moved apart; any weights
    shared = _rotation(quaternion)
    matrices = np.tile(np.eye(4), (4, 1, 1))
    matrices[:, :3, :3] = np.asarray(uniform)[:, None, None] * shared
    matrices[:, :3, 3] = rng.normal(size=(4, 3))
    joints = rng.integers(0, 4, size=(20, 4))
    weights = rng.random((20, 4))
    weights /= weights.sum(axis=1, keepdims=True)
    blends = np.einsum("vi,virc->vrc", weights, matrices[joints][:, :, :3, :3])
    expected = _unit(np.einsum("vrc,vc->vr", blends, normals))
    np.testing.assert_allclose(skin_directions(normals, joints, weights, matrices), expected, atol=1e-12)
    # (b) each vertex on one joint of its own rotation and uniform scale
    own = np.tile(np.eye(4), (20, 1, 1))
    own[:, :3, :3] = np.array([_rotation(turn) for turn in turns]) * rng.uniform(0.25, 4.0, size=(20, 1, 1))
    single = np.arange(20)[:, None]
    expected = _unit(np.einsum("vrc,vc->vr", own[:, :3, :3], normals))
    np.testing.assert_allclose(skin_directions(normals, single, np.ones((20, 1)), own), expected, atol=1e-12)


def test_a_zero_normal_stays_zero_and_a_flattening_joint_gives_the_flattened_planes_normal():
    flatten = np.diag([1.0, 1.0, 0.0, 1.0])[None]  # squashes z: every normal becomes +-z's
    normals = np.array([[0.0, 0.0, 0.0], [0.0, 0.6, 0.8], [0.0, 0.6, -0.8]])
    moved = skin_directions(normals, np.zeros((3, 1), np.int64), np.ones((3, 1)), flatten)
    np.testing.assert_array_equal(moved[0], 0.0)
    np.testing.assert_allclose(moved[1:], [[0, 0, 1], [0, 0, -1]], atol=1e-15)
