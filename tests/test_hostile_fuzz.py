"""The attack's mutation families kept running under hypothesis (CI derandomizes, see conftest.py):
hostile reference names, OBJ statements naming files, track magnitudes, frame rates, camera values."""
from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

import interp
from raster.camera import COORDINATE_LIMIT, Camera, CameraError
from raster.loaders import ModelWarning, load_model, reference_roots, resolve_reference
from raster.mesh import ModelFormatError
from raster.obj import load_obj
from tweenlab.frame_schedule import MAX_FRAMES, SequenceError, schedule


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory) -> Path:
    """``top/secret.png`` (outside), ``top/model/`` with ``tex.png``, ``maps/Tex.png``, a symlink out and a symlink in."""
    top = tmp_path_factory.mktemp("sandbox")
    model = top / "model"
    (model / "maps").mkdir(parents=True)
    (top / "assets").mkdir()
    for path in (top / "secret.png", model / "tex.png", model / "maps" / "Tex.png", top / "assets" / "shared.png"):
        Image.new("RGB", (2, 2)).save(path)
    if hasattr(os, "symlink"):
        (model / "out.png").symlink_to(top / "secret.png")
        (model / "in.png").symlink_to(model / "tex.png")
        (model / "up").symlink_to(top)
    (model / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    return model


COMPONENTS = st.sampled_from(["..", ".", "", "model", "maps", "MAPS", "tex.png", "Tex.PNG", "secret.png", "out.png",
                              "in.png", "up", "assets", "shared.png", "etc", "passwd", "proc", "self", "environ",
                              "C:", "\\\\server", "x" * 300, "é.png", "nul\0.png"])
NAMES = st.builds(lambda prefix, parts, separator: prefix + separator.join(parts),
                  st.sampled_from(["", "/", "./", "../", "C:\\", "c:/", "\\", "~/"]),
                  st.lists(COMPONENTS, min_size=0, max_size=6), st.sampled_from(["/", "\\"]))


def inside(path: Path, roots: list[str]) -> bool:
    real = os.path.realpath(path)
    return any(os.path.commonpath([real, root]) == root for root in roots)


def assert_opens_stay_inside(path: Path, load, monkeypatch) -> None:
    """``load(path)`` under a spy on ``os.open`` (UserWarnings silenced, a ``ModelFormatError`` accepted): every file
    it opened lies inside the folders ``path`` may reference."""
    opened = []
    real_open = os.open
    monkeypatch.setattr(os, "open", lambda name, *a, **k: (opened.append(os.fspath(name)), real_open(name, *a, **k))[1])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            load(path)
    except ModelFormatError:
        pass
    finally:
        monkeypatch.undo()
    roots = reference_roots(path)
    assert all(inside(Path(name), roots) for name in opened), opened


@settings(max_examples=200, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=NAMES, use_assets=st.booleans())
def test_a_reference_resolves_inside_the_allowed_folders_or_not_at_all(sandbox, name, use_assets, monkeypatch):
    assets = [sandbox.parent / "assets"] if use_assets else []
    opened = []
    real_open = os.open
    monkeypatch.setattr(os, "open", lambda path, *a, **k: (opened.append(path), real_open(path, *a, **k))[1])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelWarning)
        found = resolve_reference(sandbox / "model.ms3d", name, assets)
    monkeypatch.undo()
    assert opened == []  # resolving only stats and lists folders
    roots = reference_roots(sandbox / "model.ms3d", assets)
    if found is not None:
        assert inside(found, roots) and found.is_file()
        assert os.path.realpath(found) != os.path.realpath(sandbox.parent / "secret.png")


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(statements=st.lists(st.tuples(st.sampled_from(["mtllib", "usemtl", "map_Kd", "f", "v", "vt", "g"]), NAMES),
                           min_size=1, max_size=6))
def test_obj_statements_naming_files_never_escape(sandbox, statements, monkeypatch):
    path = sandbox / "fuzz.obj"
    body = "".join(f"{keyword} {name.replace(chr(10), ' ').replace(chr(0), ' ')}\n" for keyword, name in statements)
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n" + body + "f 1 2 3\n", encoding="utf-8")
    assert_opens_stay_inside(path, load_obj, monkeypatch)


MAGNITUDES = st.sampled_from([0.0, 1e-320, 1e-300, 1e-10, 1.0, 1e10, 1e150, 1e300, 1e307, 1e308, 1.7e308])


@settings(max_examples=150)
@given(steps=st.lists(MAGNITUDES.filter(lambda step: step > 0), min_size=2, max_size=5),
       values=st.lists(st.tuples(MAGNITUDES, st.booleans()), min_size=3, max_size=6),
       method=st.sampled_from(interp.METHODS))
def test_tracks_raise_track_error_or_stay_finite(steps, values, method):
    with np.errstate(over="ignore"):  # a sum of huge steps may reach inf: the Track must refuse it
        times = np.concatenate([[0.0], np.cumsum(steps)])
    keys = [value if positive else -value for value, positive in values][:len(times)]
    if len(keys) < len(times):
        times = times[:len(keys)]
    options = {"slopes": (0.0, 0.0)} if method == "clamped" else {}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow must be a TrackError, not a RuntimeWarning and NaN
        try:
            track = interp.Track(times, keys, method=method, **options)
        except interp.TrackError:
            return
        assert np.isfinite(track(np.linspace(times[0], times[-1], 9))).all()


@settings(max_examples=100)
@given(fps=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e9, 1e12, 1e308])),
       inbetweens=st.one_of(st.none(), st.integers(-5, 10**12)),
       span=st.sampled_from([1e-9, 1.0, 60.0, 1e300]))
def test_schedules_are_bounded_before_allocation(fps, inbetweens, span):
    try:
        frames = schedule([0.0, span], inbetweens=inbetweens, fps=None if inbetweens is not None else fps)
    except (SequenceError, interp.TrackError):
        return
    assert 1 <= len(frames) <= MAX_FRAMES


@settings(max_examples=100)
@given(eye=st.tuples(*[st.sampled_from([0.0, 1.0, -3.0, 1e150, 1e151, 1e308, -1e308])] * 3),
       near=st.sampled_from([1e-300, 0.1, 1.0, 1e150, 1e200]), far=st.sampled_from([2.0, 1e10, 1e150, 1e300]))
def test_cameras_are_refused_by_name_or_have_finite_matrices(eye, near, far):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            camera = Camera(eye=eye, target=(0.0, 0.0, 0.0), near=near, far=far)
        except CameraError as error:
            assert "camera" in str(error)
            return
    assert max(abs(value) for value in eye) <= COORDINATE_LIMIT
    assert np.isfinite(camera.view_projection(64 / 48)).all()


@pytest.fixture(scope="module")
def jeep_gltf(sandbox) -> tuple[dict, bytes]:
    """The embedded jeep as glTF: (its JSON document with the .bin beside it in the sandbox, its .glb bytes)."""
    import json

    from raster.gltf_writer import save_gltf
    from raster.jeep import build_jeep

    mesh = build_jeep()
    document = json.loads(save_gltf(mesh, sandbox / "jeep.gltf").read_text())
    glb = save_gltf(mesh, sandbox.parent / "jeep.glb").read_bytes()
    return document, glb


@settings(max_examples=80, suppress_health_check=[HealthCheck.function_scoped_fixture], deadline=None)
@given(name=NAMES, as_image=st.booleans(), quoted=st.booleans())
def test_gltf_uris_never_escape_the_folder(sandbox, jeep_gltf, name, as_image, quoted, monkeypatch):
    import json
    import urllib.parse

    tree = json.loads(json.dumps(jeep_gltf[0]))
    uri = urllib.parse.quote(name) if quoted else name
    if as_image:
        tree["images"][0] = {"uri": uri}
    else:
        tree["buffers"][0]["uri"] = uri
    path = sandbox / "fuzz.gltf"
    path.write_text(json.dumps(tree))
    import raster.gltf_scene  # noqa: F401 - imported before the spy (numba's cache check opens raster/__pycache__)

    assert_opens_stay_inside(path, load_model, monkeypatch)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=st.lists(st.tuples(st.floats(0, 1, exclude_max=True), st.integers(0, 255)), min_size=1, max_size=6),
       in_json=st.booleans(), cut=st.one_of(st.none(), st.floats(0, 1)))
def test_mutated_glb_files_fail_only_with_model_format_errors(sandbox, jeep_gltf, edits, in_json, cut):
    from raster.gltf import load_gltf_scene, pose_at

    data = bytearray(jeep_gltf[1])
    json_end = 20 + int.from_bytes(data[12:16], "little")
    for where, value in edits:
        data[int(12 + where * (json_end - 12)) if in_json else int(where * len(data))] = value
    if cut is not None:
        data = data[:int(cut * len(data))]
    path = sandbox.parent / "mutant.glb"
    path.write_bytes(bytes(data))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            scene = load_gltf_scene(path)
            for animation in scene.animations:
                pose_at(scene, animation, animation.start)
    except ModelFormatError:
        return
    assert np.isfinite(scene.mesh.positions).all()
