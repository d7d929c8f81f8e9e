"""glTF animation: the Hermite track, each sampler mode on each path against Appendix C written out
here, shortest-arc rotations, non-uniform times, holding outside the keys, skins and morph targets."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gltf_raw import RawGltf, quad_strip
from interp import Track, TrackError
from raster.gltf_animation import AnimationError, find_animation, pose_at
from raster.gltf_pose import skin
from raster.gltf_scene import load_gltf_scene
from raster.mesh import ModelFormatError

# ----------------------------------------------------------------------------- interp.Track "hermite"


def _appendix_c(times, values, incoming, outgoing, t):
    """The specification's CUBICSPLINE formula, evaluated directly (one interval at a time)."""
    t = min(max(t, times[0]), times[-1])
    k = max(i for i in range(len(times) - 1) if times[i] <= t) if t < times[-1] else len(times) - 2
    td = times[k + 1] - times[k]
    u = (t - times[k]) / td
    return ((2 * u ** 3 - 3 * u ** 2 + 1) * values[k] + td * (u ** 3 - 2 * u ** 2 + u) * outgoing[k]
            + (-2 * u ** 3 + 3 * u ** 2) * values[k + 1] + td * (u ** 3 - u ** 2) * incoming[k + 1])


@given(st.lists(st.floats(0.05, 3.0), min_size=1, max_size=5),
       st.lists(st.floats(-5, 5), min_size=18, max_size=18))
def test_hermite_track_is_appendix_c_and_passes_keys_with_the_given_slopes(steps, numbers):
    times = np.concatenate([[0.0], np.cumsum(steps)])
    count = len(times)
    values, incoming, outgoing = (np.array(numbers[i * 6:i * 6 + count]) for i in range(3))
    track = Track(times, values, "hermite", tangents=(incoming, outgoing))
    np.testing.assert_allclose(track(times), values, atol=1e-12)
    samples = np.linspace(times[0] - 1, times[-1] + 1, 23)
    expected = [_appendix_c(times, values, incoming, outgoing, t) for t in samples]
    np.testing.assert_allclose(track(samples), expected, atol=1e-9)
    # The slope leaving each key is its out-tangent; arriving at the last key, its in-tangent.
    np.testing.assert_allclose(track.derivative(times[:-1]), outgoing[:-1], atol=1e-9)
    assert track.derivative(times[-1]) == pytest.approx(incoming[-1], abs=1e-9)
    for key in range(1, count - 1):
        before, after = track.one_sided_derivatives(key)
        assert before == pytest.approx(incoming[key], abs=1e-9)
        assert after == pytest.approx(outgoing[key], abs=1e-9)


def test_hermite_reproduces_a_cubic_from_its_derivative_on_uneven_times():
    times = np.array([0.0, 0.3, 1.4, 2.0])
    cubic = lambda t: 2 * t ** 3 - t ** 2 + 0.5 * t - 1  # noqa: E731
    slope = lambda t: 6 * t ** 2 - 2 * t + 0.5  # noqa: E731
    track = Track(times, cubic(times), "hermite", tangents=(slope(times), slope(times)))
    samples = np.linspace(0, 2, 41)
    np.testing.assert_allclose(track(samples), cubic(samples), atol=1e-12)


def test_hermite_tangents_are_checked():
    with pytest.raises(TrackError, match="tangents"):
        Track([0, 1], [0, 1], "hermite")
    with pytest.raises(TrackError, match=r"tangents\[1\]"):
        Track([0, 1], [0, 1], "hermite", tangents=([0, 0], [0, 0, 0]))
    with pytest.raises(TrackError, match="tangents"):
        Track([0, 1], [0, 1], "linear", tangents=([0, 0], [0, 0]))


# ----------------------------------------------------------------------------- samplers in files

TIMES = np.array([0.0, 0.4, 1.5], np.float32)  # non-uniform on purpose
QUARTER_Z = [0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)]


def _animated_file(tmp_path, path, mode, values, suffix=".glb", node_rotation=None):
    raw = RawGltf()
    node = quad_strip(raw, "box")
    if path == "weights":
        primitive = raw.json["meshes"][0]["primitives"][0]
        primitive["targets"] = [{"POSITION": raw.accessor(np.tile([0, 0, 1], (4, 1)).astype(np.float32), 5126, "VEC3")},
                                {"POSITION": raw.accessor(np.tile([1, 0, 0], (4, 1)).astype(np.float32), 5126, "VEC3")}]
    kind = {"translation": "VEC3", "scale": "VEC3", "rotation": "VEC4", "weights": "SCALAR"}[path]
    output = np.asarray(values, np.float32)
    if path == "weights":
        output = output.reshape(-1)
    sampler = {"input": raw.accessor(TIMES, 5126, "SCALAR", min=[0.0], max=[1.5]),
               "output": raw.accessor(output, 5126, kind), "interpolation": mode}
    raw.add("animations", {"name": "move", "samplers": [sampler],
                           "channels": [{"sampler": 0, "target": {"node": node, "path": path}}]})
    target = tmp_path / f"anim{suffix}"
    return raw.write_glb(target) if suffix == ".glb" else raw.write_gltf(target)


def _slerp(q0, q1, u):
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    if np.dot(q0, q1) < 0:
        q1 = -q1
    angle = math.acos(min(1.0, np.dot(q0, q1)))
    if angle < 1e-9:
        return q0
    return (math.sin((1 - u) * angle) * q0 + math.sin(u * angle) * q1) / math.sin(angle)


SAMPLE_TIMES = [-0.5, 0.0, 0.1, 0.4, 0.7, 1.2, 1.5, 3.0]


def _segment(t):
    t = min(max(t, 0.0), 1.5)
    times = TIMES.astype(np.float64)  # the file's float32 times, compared in float64 as the loader does
    k = 0 if t < times[1] else 1
    return k, (t - times[k]) / (times[k + 1] - times[k])


@pytest.mark.parametrize("path", ["translation", "scale", "weights"])
@pytest.mark.parametrize("mode", ["STEP", "LINEAR", "CUBICSPLINE"])
def test_vector_paths_follow_appendix_c(tmp_path, path, mode):
    width = 2 if path == "weights" else 3
    keys = np.array([[0.5, 1.0, 2.0], [1.5, -1.0, 0.0], [0.25, 3.0, 1.0]])[:, :width]
    incoming = np.array([[1.0, 0.0, 2.0], [0.0, -4.0, 1.0], [3.0, 1.0, 0.0]])[:, :width]
    outgoing = np.array([[-1.0, 2.0, 0.0], [2.0, 1.0, -3.0], [0.0, 0.0, 5.0]])[:, :width]
    values = np.stack([incoming, keys, outgoing], axis=1).reshape(-1, width) if mode == "CUBICSPLINE" else keys
    scene = load_gltf_scene(_animated_file(tmp_path, path, mode, values))
    animation = find_animation(scene, "move")
    assert animation.duration == pytest.approx(1.5)
    for t in SAMPLE_TIMES:
        got = animation.node_values(t)[(0, path)]
        k, u = _segment(t)
        times = TIMES.astype(np.float64)
        if mode == "STEP":
            expected = keys[k + 1] if t >= 1.5 else keys[k]
        elif mode == "LINEAR":
            expected = (1 - u) * keys[k] + u * keys[k + 1]
        else:
            expected = _appendix_c(times, keys, incoming, outgoing, t)
        np.testing.assert_allclose(got, expected, atol=2e-6, err_msg=f"{mode} {path} at t={t}")


@pytest.mark.parametrize("mode", ["STEP", "LINEAR", "CUBICSPLINE"])
def test_rotation_follows_appendix_c_with_shortest_arc_slerp(tmp_path, mode):
    # Key 1 is the quarter turn written as -q: the dot product with key 0 is negative, and the
    # shortest arc is still the quarter turn (45 degrees halfway), not the three-quarter turn.
    keys = np.array([[0, 0, 0, 1.0], -np.array(QUARTER_Z), [math.sin(0.3), 0, 0, math.cos(0.3)]])
    incoming = np.array([[0, 0, 0, 0], [0, 0, 0.4, 0], [0.1, 0, 0, 0.0]])
    outgoing = np.array([[0, 0, 0.5, 0], [0, 0.2, 0, 0], [0, 0, 0, 0.0]])
    values = np.stack([incoming, keys, outgoing], axis=1).reshape(-1, 4) if mode == "CUBICSPLINE" else keys
    animation = find_animation(load_gltf_scene(_animated_file(tmp_path, "rotation", mode, values, ".gltf")), 0)
    for t in SAMPLE_TIMES:
        got = animation.node_values(t)[(0, "rotation")]
        assert np.linalg.norm(got) == pytest.approx(1.0, abs=1e-9)
        k, u = _segment(t)
        if mode == "STEP":
            expected = keys[k + 1] if t >= 1.5 else keys[k]
        elif mode == "LINEAR":
            expected = _slerp(keys[k], keys[k + 1], u)
        else:
            expected = _appendix_c(TIMES.astype(float), keys, incoming, outgoing, t)
            expected = expected / np.linalg.norm(expected)
        # q and -q are the same rotation: compare up to sign.
        sign = 1.0 if np.dot(got, expected) >= 0 else -1.0
        np.testing.assert_allclose(got, sign * expected, atol=2e-6, err_msg=f"{mode} at t={t}")
    if mode == "LINEAR":
        halfway = animation.node_values(0.2)[(0, "rotation")]
        assert 2 * math.degrees(math.acos(min(1.0, abs(halfway[3])))) == pytest.approx(45.0, abs=1e-4)


def test_morph_weights_move_the_vertices(tmp_path):
    keys = np.array([[0.0, 0.0], [1.0, 2.0], [0.0, 1.0]])
    path = _animated_file(tmp_path, "weights", "LINEAR", keys)
    document = json.loads(path.read_bytes()[20:20 + int.from_bytes(path.read_bytes()[12:16], "little")])
    assert document["meshes"][0]["primitives"][0]["targets"]
    scene = load_gltf_scene(path)
    rest = scene.mesh.positions
    t = 0.2  # halfway to key 1: weights (0.5, 1.0) -> z += 0.5, x += 1.0
    posed = pose_at(scene, find_animation(scene, "move"), t)
    np.testing.assert_allclose(posed - rest, np.tile([1.0, 0.0, 0.5], (4, 1)), atol=1e-6)


def test_default_mesh_weights_apply_at_rest(tmp_path):
    raw = RawGltf()
    quad_strip(raw)
    raw.json["meshes"][0]["primitives"][0]["targets"] = [
        {"POSITION": raw.accessor(np.tile([0, 0, 2], (4, 1)).astype(np.float32), 5126, "VEC3")}]
    raw.json["meshes"][0]["weights"] = [0.25]
    mesh = load_gltf_scene(raw.write_glb(tmp_path / "w.glb")).mesh
    np.testing.assert_allclose(mesh.positions[:, 2], 0.5)


# ----------------------------------------------------------------------------- skins


def _two_bone_strip(tmp_path):
    """A strip along x from 0 to 2 (five vertex pairs), bone 0 at the origin, bone 1 at x = 1 (its child);
    bone 1 turns a quarter about z over one second."""
    raw = RawGltf()
    xs = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    positions = np.array([[x, y, 0.0] for x in xs for y in (0.0, 0.1)], np.float32)
    joints = np.zeros((10, 4), np.uint8)
    joints[:, 1] = 1
    # Weights given unnormalised on purpose (the loader normalises): bone1 share 0, 0, 1/2, 1/2, 1.
    share = np.repeat([0.0, 0.0, 0.5, 0.5, 1.0], 2)
    weights = np.column_stack([2 * (1 - share), 2 * share, np.zeros(10), np.zeros(10)]).astype(np.float32)
    triangles = np.array([[2 * i, 2 * i + 2, 2 * i + 3, 2 * i, 2 * i + 3, 2 * i + 1] for i in range(4)], np.uint16).reshape(-1)
    primitive = {"attributes": {"POSITION": raw.accessor(positions, 5126, "VEC3"),
                                "JOINTS_0": raw.accessor(joints, 5121, "VEC4"),
                                "WEIGHTS_0": raw.accessor(weights, 5126, "VEC4")},
                 "indices": raw.accessor(triangles, 5123, "SCALAR")}
    raw.add("meshes", {"primitives": [primitive]})
    inverse_bind = np.array([np.eye(4), np.eye(4)])
    inverse_bind[1, 0, 3] = -1.0  # bone 1 sits at x = 1 in the bind pose
    ibm = raw.accessor(inverse_bind, 5126, "MAT4")
    raw.add("nodes", {"name": "strip", "mesh": 0, "skin": 0, "translation": [50, 50, 50]})  # ignored: skinned
    raw.add("nodes", {"name": "bone0", "children": [2]})
    raw.add("nodes", {"name": "bone1", "translation": [1, 0, 0]})
    raw.add("skins", {"joints": [1, 2], "inverseBindMatrices": ibm, "skeleton": 1})
    raw.add("scenes", {"nodes": [0, 1]})
    times = raw.accessor(np.array([0.0, 1.0], np.float32), 5126, "SCALAR")
    turns = raw.accessor(np.array([[0, 0, 0, 1], QUARTER_Z], np.float32), 5126, "VEC4")
    raw.add("animations", {"name": "bend", "samplers": [{"input": times, "output": turns}],
                           "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}]})
    return raw.write_glb(tmp_path / "strip.glb"), positions.astype(float), share


def test_skinned_two_bone_strip_has_the_known_pose(tmp_path):
    path, rest, share = _two_bone_strip(tmp_path)
    scene = load_gltf_scene(path)
    np.testing.assert_allclose(scene.mesh.positions, rest, atol=1e-6)  # bind pose at rest, node translation ignored
    bent = pose_at(scene, find_animation(scene, "bend"), 1.0)
    # Bone 1 turned 90 degrees about z at (1, 0, 0): p -> (1 - y, x - 1, 0) for bone 1's share.
    by_bone1 = np.column_stack([1 - rest[:, 1], rest[:, 0] - 1, rest[:, 2]])
    expected = (1 - share)[:, None] * rest + share[:, None] * by_bone1
    np.testing.assert_allclose(bent, expected, atol=1e-6)
    np.testing.assert_allclose(bent[8], [1.0, 1.0, 0.0], atol=1e-6)  # the tip, all bone 1
    halfway = pose_at(scene, find_animation(scene, 0), 0.5)
    angle = math.atan2(halfway[8, 1], halfway[8, 0] - 1.0)
    assert math.degrees(angle) == pytest.approx(45.0, abs=1e-4)
    assert pose_at(scene, find_animation(scene, 0), 7.0) == pytest.approx(bent)  # holds after the last key


def test_skin_kernel_matches_a_direct_sum():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(50, 3))
    joints = rng.integers(0, 6, size=(50, 4))
    weights = rng.random((50, 4))
    weights /= weights.sum(axis=1, keepdims=True)
    matrices = rng.normal(size=(6, 4, 4))
    matrices[:, 3] = [0, 0, 0, 1]
    homogeneous = np.column_stack([points, np.ones(50)])
    expected = sum(weights[:, i, None] * np.einsum("vij,vj->vi", matrices[joints[:, i]], homogeneous)[:, :3] for i in range(4))
    np.testing.assert_allclose(skin(points, joints, weights, matrices), expected, atol=1e-12)


# ----------------------------------------------------------------------------- errors


def test_animation_errors_name_the_json_path(tmp_path):
    path = _animated_file(tmp_path, "translation", "LINEAR", np.zeros((3, 3)), ".gltf")
    good = json.loads(path.read_text())

    def broken(change):
        document = json.loads(json.dumps(good))
        change(document)
        path.write_text(json.dumps(document))
        with pytest.raises(ModelFormatError) as caught:
            load_gltf_scene(path)
        return str(caught.value)

    assert "animations[0].samplers[0].interpolation" in broken(lambda d: d["animations"][0]["samplers"][0].update(interpolation="CUBIC"))
    assert "count" in broken(lambda d: d["animations"][0]["samplers"][0].update(interpolation="CUBICSPLINE"))
    assert "animations[0].channels[0].sampler" in broken(lambda d: d["animations"][0]["channels"][0].update(sampler=4))
    assert "animations[0].channels[0].target.node" in broken(
        lambda d: d["animations"][0]["channels"][0]["target"].update(node=9))
    assert "type" in broken(lambda d: d["animations"][0]["channels"][0]["target"].update(path="rotation"))


def test_a_model_without_animation_says_so(tmp_path):
    raw = RawGltf()
    quad_strip(raw)
    scene = load_gltf_scene(raw.write_glb(tmp_path / "still.glb"))
    with pytest.raises(AnimationError, match="no animation"):
        find_animation(scene, "walk")
