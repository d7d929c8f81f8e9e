"""Keyframe files: the examples parse, and every kind of bad file names its file and field."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from raster.jeep import load_default_jeep
from tweenlab.spec import SpecError, check_model_parts, load_spec, parse_spec

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("*.toml"))

GOOD = """
model = "default"
fps = 10
width = 64
height = 32

[[keys]]
time = 0.0
translation = [0.0, 0.0, 0.0]
rotations = { frw = 0.0, rlw = 0.0 }

[[keys]]
time = 0.5
translation = [0.0, 0.0, -1.0]
rotations = { frw = -20.0, rlw = -20.0 }
"""


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda path: path.name)
def test_examples_parse_and_fit_the_embedded_jeep(path):
    spec = load_spec(path)
    assert len(spec.keys) >= 2
    assert all(later.time > earlier.time for earlier, later in zip(spec.keys, spec.keys[1:]))
    check_model_parts(spec, load_default_jeep())


def test_examples_exist():
    assert len(EXAMPLES) >= 3


def test_good_spec_fields():
    spec = parse_spec(GOOD, "good.toml")
    assert spec.model is None and spec.fps == 10.0 and (spec.width, spec.height) == (64, 32)
    assert spec.key_times.tolist() == [0.0, 0.5]
    assert spec.keys[1].translation == (0.0, 0.0, -1.0)
    assert spec.keys[1].rotations == {"frw": -20.0, "rlw": -20.0}
    assert spec.part_names == ("frw", "rlw")
    assert spec.camera is None and spec.duration == 0.5


def test_camera_keys_parse():
    text = GOOD + """
[camera]
fov = 40.0
[[camera.keys]]
time = 0.0
eye = [10.0, 5.0, 10.0]
target = [0.0, 0.0, 0.0]
[[camera.keys]]
time = 0.5
eye = [-10.0, 5.0, 10.0]
target = [0.0, 1.0, 0.0]
"""
    camera = parse_spec(text, "cam.toml").camera
    assert camera.fov == 40.0 and len(camera.keys) == 2 and camera.keys[1].eye == (-10.0, 5.0, 10.0)


CAMERA_KEY_AT_1 = "[[camera.keys]]\ntime = 1.0\neye = [1.0, 2.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n"

BAD = {
    "syntax": (GOOD.replace("fps = 10", "fps = = 10"), r"bad\.toml: TOML syntax error"),
    "no keys": ("fps = 10\n", r"bad\.toml: keys: missing"),
    "one key": ("[[keys]]\ntime = 0.0\n", r"keys: 1 key"),
    "missing time": (GOOD.replace("time = 0.5\n", ""), r"keys\[1\]\.time: missing"),
    "time not increasing": (GOOD.replace("time = 0.5", "time = 0.0"), r"keys\[1\]\.time: 0\.0 is not after"),
    "unknown field": (GOOD.replace("fps = 10", "fsp = 10"), r"bad\.toml: fsp: unknown field"),
    "unknown key field": (GOOD.replace("time = 0.5", "time = 0.5\nrotation = 3"), r"keys\[1\]\.rotation: unknown"),
    "short vector": (GOOD.replace("[0.0, 0.0, -1.0]", "[0.0, -1.0]"), r"keys\[1\]\.translation: must be an array of 3"),
    "text angle": (GOOD.replace("frw = -20.0", 'frw = "a lot"'), r"keys\[1\]\.rotations\.frw: must be a finite number"),
    "part in one key only": (GOOD.replace("frw = -20.0, ", ""), r"keys\[1\]\.rotations: missing part\(s\) frw"),
    "negative fps": (GOOD.replace("fps = 10", "fps = -1"), r"fps: must be positive"),
    "huge width": (GOOD.replace("width = 64", "width = 100000"), r"width: must be an integer"),
    "bad shading": (GOOD.replace("fps = 10", 'fps = 10\nshading = "toon"'), r"shading: 'toon'"),
    "missing model": (GOOD.replace('"default"', '"nowhere.ms3d"'), r"model: no file at"),
    "camera without eye": (GOOD + "\n[camera]\ntarget = [0.0, 0.0, 0.0]\n", r"camera\.eye: missing"),
    "camera key without target": (GOOD + "\n[camera]\n[[camera.keys]]\ntime = 0.0\neye = [1.0, 2.0, 3.0]\n",
                                  r"camera\.keys\[0\]\.target: missing"),
    "camera time not increasing": (GOOD + "\n[camera]\n" + 2 * CAMERA_KEY_AT_1,
                                   r"camera\.keys\[1\]\.time: 1\.0 is not after camera\.keys\[0\]\.time = 1\.0"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_specs_name_file_and_field(name, tmp_path):
    text, message = BAD[name]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(SpecError, match=message):
        load_spec(path)


def test_not_utf8(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_bytes(b"fps = 10\n\xff\xfe")
    with pytest.raises(SpecError, match="not UTF-8"):
        load_spec(path)


def test_a_part_the_model_lacks_is_named():
    spec = parse_spec(GOOD.replace("rlw", "spare_wheel"), "parts.toml")
    with pytest.raises(SpecError, match=r"parts\.toml: keys\[0\]\.rotations\.spare_wheel: model .* no part"):
        check_model_parts(spec, load_default_jeep())


def test_relative_model_path_is_anchored_at_the_spec(tmp_path):
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "thing.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    path = tmp_path / "spec.toml"
    path.write_text(GOOD.replace('"default"', '"models/thing.obj"'))
    assert load_spec(path).model == tmp_path / "models" / "thing.obj"


PART_KEY = "[keys.parts.rsteer]\naxis = [0.0, 1.0, 0.0]\nangle = {}\n"
CONTROLS = GOOD.replace("rotations = { frw = 0.0, rlw = 0.0 }", "rotations = { frw = 0.0, rlw = 0.0 }\n" + PART_KEY.format(0.0)) \
    + PART_KEY.format(30.0)

BAD_CONTROLS = {
    "unknown method": (GOOD.replace("time = 0.5", 'time = 0.5\ninterpolation = "cubic"'),
                       r"keys\[1\]\.interpolation: 'cubic' is not one of step, linear, catmull-rom"),
    "unknown ease": (GOOD.replace("time = 0.5", 'time = 0.5\nease = "slow"'), r"keys\[1\]\.ease: 'slow' is not one of none, in"),
    "hold past the next key": (GOOD.replace("time = 0.0", "time = 0.0\nhold = 0.5"),
                               r"keys\[0\]\.hold: 0\.5 s ends at 0\.5, not before keys\[1\]\.time = 0\.5"),
    "hold on the last key": (GOOD.replace("time = 0.5", "time = 0.5\nhold = 0.1"), r"keys\[1\]\.hold: the last key"),
    "negative hold": (GOOD.replace("time = 0.0", "time = 0.0\nhold = -1"), r"keys\[0\]\.hold: must be at least 0"),
    "two rotation forms": (CONTROLS.replace("angle = 30.0", "angle = 30.0\nquaternion = [1.0, 0.0, 0.0, 0.0]"),
                           r"keys\[1\]\.parts\.rsteer: give one rotation form, not axis-angle and quaternion"),
    "axis without angle": (CONTROLS.replace("angle = 30.0\n", ""), r"keys\[1\]\.parts\.rsteer\.angle: missing"),
    "zero axis": (CONTROLS.replace("axis = [0.0, 1.0, 0.0]\nangle = 30.0", "axis = [0.0, 0.0, 0.0]\nangle = 30.0"),
                  r"keys\[1\]\.parts\.rsteer\.axis: .* zero length"),
    "euler without order": (CONTROLS.replace("axis = [0.0, 1.0, 0.0]\nangle = 30.0", "euler = [1.0, 2.0, 3.0]"),
                            r"keys\[1\]\.parts\.rsteer\.order: missing .* XYZ, XZY"),
    "bad euler order": (CONTROLS.replace("axis = [0.0, 1.0, 0.0]\nangle = 30.0", 'euler = [1.0, 2.0, 3.0]\norder = "XXY"'),
                        r"keys\[1\]\.parts\.rsteer\.order: 'XXY' is not one of XYZ"),
    "zero quaternion": (CONTROLS.replace("axis = [0.0, 1.0, 0.0]\nangle = 30.0", "quaternion = [0.0, 0.0, 0.0, 0.0]"),
                        r"keys\[1\]\.parts\.rsteer\.quaternion: .* zero length"),
    "turn of 180 degrees": (CONTROLS.replace("angle = 30.0", "angle = 200.0"),
                            r"keys\[1\]\.parts\.rsteer\.angle: turns 200 degrees from keys\[0\]; .* shorter arc"),
    "rotation in one key only": (GOOD + PART_KEY.format(30.0), r"keys\[0\]\.parts: part\(s\) rsteer lack a rotation"),
    "negative scale": (GOOD + "[keys.parts.frw]\nscale = -1.0\n", r"keys\[1\]\.parts\.frw\.scale: must be positive"),
    "unknown part field": (GOOD + "[keys.parts.frw]\nspin = 1.0\n", r"keys\[1\]\.parts\.frw\.spin: unknown field"),
    "parent cycle": (GOOD + '[parts.frw]\nparent = "rlw"\n[parts.rlw]\nparent = "frw"\n',
                     r"parts\.frw\.parent: parents form a cycle: frw -> rlw -> frw"),
    "loop with two keys": (GOOD.replace("fps = 10", "fps = 10\nloop = true"), r"loop: a loop needs at least 3 keys"),
    "loop not boolean": (GOOD.replace("fps = 10", 'fps = 10\nloop = "yes"'), r"loop: must be true or false"),
    "ambient out of range": (GOOD + "[light]\nambient = 1.5\n", r"light\.ambient: 1\.5 must be in \[0, 1\]"),
    "one light key": (GOOD + "[light]\n[[light.keys]]\ntime = 0.0\n", r"light\.keys: must be an array of at least 2"),
    "camera key fov": (GOOD + "\n[camera]\n[[camera.keys]]\ntime = 0.0\neye = [1.0, 2.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nfov = 190.0\n",
                       r"camera\.keys\[0\]\.fov: 190\.0 must be in \(0, 180\)"),
    "video suffix": (GOOD.replace("fps = 10", 'fps = 10\nvideo = "out.avi"'), r"video\.path: 'out\.avi' must end in one of \.mp4"),
    "video codec for the container": (GOOD.replace("fps = 10", 'fps = 10\nvideo = { path = "a.webm", codec = "h264" }'),
                                      r"video\.codec: a\.webm: \.webm does not carry h264"),
    "video crf": (GOOD.replace("fps = 10", 'fps = 10\nvideo = { path = "a.mp4", crf = 60 }'), r"video\.crf: must be an integer in 0\.\.51"),
}


@pytest.mark.parametrize("name", sorted(BAD_CONTROLS))
def test_bad_animation_controls_name_file_field_and_allowed_values(name, tmp_path):
    text, message = BAD_CONTROLS[name]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(SpecError, match=r"bad\.toml: " + message):
        load_spec(path)


def test_parts_the_model_lacks_in_controls_are_named():
    spec = parse_spec(GOOD + '[parts.frw]\nparent = "trailer"\n', "parents.toml")
    with pytest.raises(SpecError, match=r"parents\.toml: parts\.frw\.parent: model .* no part 'trailer'"):
        check_model_parts(spec, load_default_jeep())
    first = "rotations = { frw = 0.0, rlw = 0.0 }"
    spec = parse_spec(GOOD.replace(first, first + "\n[keys.parts.spare]\nscale = 1.0\n") + "[keys.parts.spare]\nscale = 2.0\n",
                      "scaled.toml")
    with pytest.raises(SpecError, match=r"scaled\.toml: keys\[0\]\.parts\.spare: model .* no part 'spare'"):
        check_model_parts(spec, load_default_jeep())


def test_controls_parse():
    spec = parse_spec(CONTROLS.replace("fps = 10", 'fps = 10\nvideo = "clip.webm"'), "controls.toml")
    animation = spec.animation
    assert animation.rotated_parts == ("rsteer",) and not animation.is_plain
    assert animation.part_keys[1]["rsteer"].quaternion == pytest.approx((np.cos(np.pi / 12), 0.0, np.sin(np.pi / 12), 0.0))
    from tweenlab.video import DEFAULT_CRF

    assert animation.video.path == "clip.webm" and animation.video.crf == DEFAULT_CRF and animation.video.codec is None
    assert parse_spec(GOOD, "plain.toml").animation.is_plain


HUGE = {
    "translation": ("[[keys]]\ntime = 1.0\ntranslation = [0.0, 0.0, 1e308]\n", "keys[2].translation[2] = 1e+308"),
    "camera eye": ("[camera]\neye = [1e308, 0.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\n", "camera.eye[0] = 1e+308"),
    "camera key target": ("[camera]\n[[camera.keys]]\ntime = 0.0\neye = [1.0, 2.0, 3.0]\ntarget = [0.0, -2e200, 0.0]\n",
                          "camera.keys[0].target[1] = -2e+200"),
    "time": ("[[keys]]\ntime = 1e160\n", "keys[2].time = 1e+160"),
    "rotation": ("[[keys]]\ntime = 1.0\nrotations = { frw = 1e300 }\n", "keys[2].rotations.frw = 1e+300"),
    "integer too big for a float": ("[[keys]]\ntime = 1.0\ntranslation = [0, 0, 1" + "0" * 400 + "]\n",
                                    "keys[2].translation[2] = an integer of 401 digits"),
}


@pytest.mark.parametrize("name", sorted(HUGE))
def test_huge_numbers_are_refused_at_parse_time_by_their_field(name):
    from raster.camera import COORDINATE_LIMIT

    extra, named = HUGE[name]
    with pytest.raises(SpecError) as caught:
        parse_spec(GOOD + extra, "spec.toml")
    message = str(caught.value)
    assert message.startswith(f"spec.toml: {named} is beyond +-{COORDINATE_LIMIT:g}"), message
    assert "\n" not in message


def test_numbers_up_to_the_coordinate_limit_are_accepted():
    from raster.camera import COORDINATE_LIMIT

    text = GOOD.replace("translation = [0.0, 0.0, -1.0]", f"translation = [0.0, 0.0, {-COORDINATE_LIMIT!r}]")
    assert parse_spec(text, "spec.toml").keys[1].translation == (0.0, 0.0, -COORDINATE_LIMIT)
    nudged = GOOD.replace("translation = [0.0, 0.0, -1.0]", f"translation = [0.0, 0.0, {-COORDINATE_LIMIT * (1 + 1e-15)!r}]")
    with pytest.raises(SpecError, match=r"keys\[1\].translation\[2\]"):
        parse_spec(nudged, "spec.toml")
