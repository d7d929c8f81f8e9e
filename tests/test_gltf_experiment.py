"""The experiment on a glTF animation, and the jeep's motion exported as glTF."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gltf_raw import RawGltf, quad_strip
from raster.gltf import find_animation, load_gltf_scene, pose_at
from raster.jeep import default_jeep_path
from raster.loaders import load_model
from tweenlab.animation_experiment import AnimationSettings, kept_key_times, run_animation_experiment
from tweenlab.cli import main
from tweenlab.experiment import ExperimentError, ExperimentSettings
from tweenlab.motion import RollingMotion, pose_mesh


def _swinging_quad(tmp_path):
    """A quad swinging on a circle (translation keys on uneven times, LINEAR) while it turns (CUBICSPLINE)."""
    raw = RawGltf()
    raw.add("images", {"bufferView": raw.view(_checker_png()), "mimeType": "image/png"})
    raw.add("textures", {"source": 0})
    raw.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})
    node = quad_strip(raw, "quad", material=0)
    raw.add("scenes", {"nodes": [node]})
    times = np.array([0.0, 0.2, 0.5, 0.7, 1.0, 1.3, 1.5, 2.0, 2.2], np.float32)
    circle = np.column_stack([np.cos(times * 1.5), np.sin(times * 1.5), np.zeros_like(times)]).astype(np.float32)
    half = times * 0.6
    quats = np.column_stack([np.zeros_like(half), np.zeros_like(half), np.sin(half), np.cos(half)])
    rate = np.column_stack([np.zeros_like(half), np.zeros_like(half), 0.6 * np.cos(half), -0.6 * np.sin(half)])
    cubic = np.stack([rate, quats, rate], axis=1).reshape(-1, 4).astype(np.float32)
    t_index = raw.accessor(times, 5126, "SCALAR")
    raw.add("animations", {"name": "swing", "samplers": [
        {"input": t_index, "output": raw.accessor(circle, 5126, "VEC3")},
        {"input": t_index, "output": raw.accessor(cubic, 5126, "VEC4"), "interpolation": "CUBICSPLINE"}],
        "channels": [{"sampler": 0, "target": {"node": node, "path": "translation"}},
                     {"sampler": 1, "target": {"node": node, "path": "rotation"}}]})
    return raw.write_glb(tmp_path / "swing.glb")


def _checker_png() -> bytes:
    import io

    from PIL import Image

    cells = (np.indices((16, 16)).sum(axis=0) % 2 * 255).astype(np.uint8)
    stream = io.BytesIO()
    Image.fromarray(np.dstack([cells, 255 - cells, cells])).save(stream, format="PNG")
    return stream.getvalue()


def test_kept_keys_are_every_kth_file_key_with_the_last_and_uniform_with_keys(tmp_path):
    scene = load_gltf_scene(_swinging_quad(tmp_path))
    animation = find_animation(scene, "swing")
    file_times = animation.key_times()
    kept = kept_key_times(animation, AnimationSettings("swing", keep_every=3))
    np.testing.assert_array_equal(kept, np.append(file_times[::3], file_times[-1]))
    np.testing.assert_allclose(kept_key_times(animation, AnimationSettings("swing", keys=4)), np.linspace(0, 2.2, 4), rtol=1e-6)
    with pytest.raises(ExperimentError, match="--keep-every and --keys"):
        AnimationSettings("swing", keep_every=2, keys=3).validate()


def test_animation_experiment_measures_against_the_files_own_animation(tmp_path):
    path = _swinging_quad(tmp_path)
    settings = ExperimentSettings(model=str(path), inbetweens=2, width=64, height=48,
                                  methods=("linear", "catmull-rom", "pose"), pose_method="linear")
    result = run_animation_experiment(settings, AnimationSettings("swing", keep_every=2), progress=False)
    scene = load_gltf_scene(path)
    animation = find_animation(scene, "swing")
    kept = kept_key_times(animation, AnimationSettings("swing", keep_every=2))
    assert result.settings.keys == len(kept)
    np.testing.assert_array_equal(result.times[result.is_key], kept)
    for name, method in result.methods.items():
        assert len(method.frames) == (len(kept) - 1) * 2
        # Every method here passes through the keys: at a key its frame is the reference frame.
        for index in np.flatnonzero(result.is_key):
            assert np.array_equal(result.method_images[name][index], result.reference_images[index])
    # The reference moves between the keys: an in-between differs from the keys on either side.
    assert not np.array_equal(result.reference_images[1], result.reference_images[0])
    assert not np.array_equal(result.reference_images[1], result.reference_images[3])
    # Dropping keys from a curve: linear cuts chords, Catmull-Rom follows the circle more closely.
    assert result.methods["catmull-rom"].mean["max_vertex_error"] < result.methods["linear"].mean["max_vertex_error"]
    assert result.methods["linear"].mean["max_vertex_error"] > 1e-3


def test_keeping_every_key_of_a_linear_file_makes_linear_exact(tmp_path):
    raw = RawGltf()
    node = quad_strip(raw)
    times = raw.accessor(np.array([0.0, 0.5, 2.0], np.float32), 5126, "SCALAR")
    moves = raw.accessor(np.array([[0, 0, 0], [1, 0, 0], [1, 3, 0]], np.float32), 5126, "VEC3")
    raw.add("animations", {"samplers": [{"input": times, "output": moves}],
                           "channels": [{"sampler": 0, "target": {"node": node, "path": "translation"}}]})
    path = raw.write_glb(tmp_path / "lin.glb")
    settings = ExperimentSettings(model=str(path), inbetweens=3, width=32, height=32, methods=("linear", "pose"),
                                  pose_method="linear")
    result = run_animation_experiment(settings, AnimationSettings("0"), progress=False)
    for name in ("linear", "pose"):
        assert result.methods[name].mean["max_vertex_error"] < 1e-12
        assert result.methods[name].mean["psnr"] == math.inf


def test_the_command_writes_the_usual_outputs_and_refuses_a_still_model(tmp_path, capsys):
    path = _swinging_quad(tmp_path)
    out = tmp_path / "out"
    assert main(["experiment", "--model", str(path), "--animation", "swing", "--keys", "4", "--inbetweens", "1",
                 "--width", "48", "--height", "32", "--methods", "linear,pose", "--out", str(out), "--quiet"]) == 0
    document = json.loads((out / "results.json").read_text())
    assert set(document["methods"]) == {"linear", "pose"} and document["settings"]["keys"] == 4
    assert (out / "sheet.png").is_file() and (out / "table.md").is_file()
    still = tmp_path / "still.glb"
    from raster.gltf_writer import save_gltf

    save_gltf(load_model(default_jeep_path()), still)
    assert main(["experiment", "--model", str(still), "--animation", "walk", "--out", str(tmp_path / "o2")]) == 2
    assert "has no animation" in capsys.readouterr().err
    assert main(["experiment", "--animation", "walk", "--out", str(tmp_path / "o3")]) == 2


def test_export_gltf_writes_the_experiments_exact_motion(tmp_path):
    path = tmp_path / "drive.glb"
    assert main(["experiment", "--export-gltf", str(path), "--keys", "3", "--angle", "30", "--step", "2"]) == 0
    scene = load_gltf_scene(path)
    animation = find_animation(scene, "drive")
    jeep = load_model(default_jeep_path())
    motion = RollingMotion(30.0, 2.0)
    for t in (0.0, 0.3, 1.0, 1.55, 2.0):
        exported = pose_at(scene, animation, t)
        # The exported mesh splits some vertices: compare triangle corners.
        np.testing.assert_allclose(exported[scene.mesh.triangles], pose_mesh(jeep, motion.pose(t))[jeep.triangles], atol=1e-5)


def test_a_skinned_animation_re_interpolated_in_pose_space_is_exact_where_vertices_cut_chords(tmp_path):
    from test_gltf_animation import _two_bone_strip

    path, _, _ = _two_bone_strip(tmp_path)
    settings = ExperimentSettings(model=str(path), inbetweens=3, width=32, height=32, methods=("linear", "pose"),
                                  pose_method="linear")
    result = run_animation_experiment(settings, AnimationSettings("bend"), progress=False)
    # The file turns bone 1 by slerp between its two keys: the pose method's slerp is that motion;
    # interpolating the skinned vertices linearly cuts the tip's quarter circle with a chord.
    assert result.methods["pose"].mean["max_vertex_error"] < 1e-9
    # Worst at the middle in-between (u = 1/2 of the 90-degree turn), at the farthest vertex (2, 0.1) from the
    # joint at (1, 0): the chord's midpoint is r cos(45 deg) from the joint instead of r.
    chord_sag = math.hypot(1.0, 0.1) * (1.0 - math.cos(math.radians(45.0)))
    assert result.methods["linear"].frames[1]["max_vertex_error"] == pytest.approx(chord_sag, rel=1e-3)
