"""The animator's controls against the exact poses they describe (tweenlab.spec_keys, tweenlab.pose)."""
from __future__ import annotations

import numpy as np
import pytest

import interp
from raster.jeep import load_default_jeep
from raster.transforms import rotation_x, rotation_y, rotation_z, scaling, translate
from tweenlab.pose import KeyedChannel, PoseModel, animate, animated_cameras, animated_light, pose_with_matrices
from tweenlab.spec import SpecError, parse_spec
from tweenlab.spec_keys import KeyTiming, euler_quaternion

HEAD = 'model = "default"\nfps = 8\nwidth = 48\nheight = 24\n'


@pytest.fixture(scope="module")
def jeep():
    return load_default_jeep()


def about_pivot(mesh, name, matrix):
    pivot = np.asarray(mesh.part_pivots[mesh.part_index(name)], float)
    return translate(pivot) @ matrix @ translate(-pivot)


def part_verts(mesh, name, matrix):
    """The part's model vertices moved by ``matrix`` (the expectation, built from raster.transforms)."""
    verts_model = np.asarray(mesh.positions, float)[mesh.vertex_parts == mesh.part_index(name)]
    return verts_model @ matrix[:3, :3].T + matrix[:3, 3]


def posed_part(model, mesh, name, time):
    return model.verts_world(time)[mesh.vertex_parts == mesh.part_index(name)]


def two_keys(part_table_0: str, part_table_1: str, extra_0: str = "", extra_1: str = "", middle: float = 1.0) -> str:
    return (HEAD + f"[[keys]]\ntime = 0.0\n{extra_0}{part_table_0}\n[[keys]]\ntime = {middle}\n{extra_1}{part_table_1}\n")


def test_axis_angle_slerps_about_the_pivot_at_the_exact_angle(jeep):
    text = two_keys("[keys.parts.rsteer]\naxis = [0.0, 2.0, 0.0]\nangle = 0.0\n",
                    "[keys.parts.rsteer]\naxis = [0.0, 2.0, 0.0]\nangle = 40.0\n")
    spec = parse_spec(text, "a.toml")
    for method in ("linear", "catmull-rom"):  # two keys: squad's control points are the keys, so squad = slerp
        model = PoseModel.build(spec, jeep, method, "extrapolate")
        for fraction in (0.0, 0.25, 0.5, 1.0):
            expected = part_verts(jeep, "rsteer", about_pivot(jeep, "rsteer", rotation_y(40.0 * fraction)))
            np.testing.assert_allclose(posed_part(model, jeep, "rsteer", fraction), expected, atol=1e-9)
    # the other parts stay where they are
    main = jeep.vertex_parts == jeep.part_index("main")
    np.testing.assert_allclose(model.verts_world(0.5)[main], np.asarray(jeep.positions, float)[main], atol=1e-12)


@pytest.mark.parametrize("order, product", [
    ("XYZ", lambda x, y, z: rotation_z(z) @ rotation_y(y) @ rotation_x(x)),
    ("ZYX", lambda x, y, z: rotation_x(x) @ rotation_y(y) @ rotation_z(z)),
    ("YXZ", lambda x, y, z: rotation_z(z) @ rotation_x(x) @ rotation_y(y)),
])
def test_euler_order_is_extrinsic_and_stated(jeep, order, product):
    angles = (30.0, -50.0, 20.0)
    quaternion = np.array(euler_quaternion(angles, order))
    rotation = np.eye(4)
    rotation[:3, :3] = interp.to_matrix(quaternion)
    np.testing.assert_allclose(rotation, product(*angles), atol=1e-12)
    text = two_keys("[keys.parts.frw]\neuler = [0.0, 0.0, 0.0]\norder = \"XYZ\"\n",
                    f"[keys.parts.frw]\neuler = [{angles[0]}, {angles[1]}, {angles[2]}]\norder = \"{order}\"\n")
    model = PoseModel.build(parse_spec(text, "e.toml"), jeep, "linear", "extrapolate")
    np.testing.assert_allclose(posed_part(model, jeep, "frw", 1.0),
                               part_verts(jeep, "frw", about_pivot(jeep, "frw", product(*angles))), atol=1e-9)


def test_quaternion_keys_interpolate_by_slerp_not_by_components(jeep):
    start = np.array([1.0, 0.0, 0.0, 0.0])
    stop = interp.from_axis_angle([1.0, 1.0, 0.0], np.deg2rad(120.0))
    text = two_keys("[keys.parts.flw]\nquaternion = [2.0, 0.0, 0.0, 0.0]\n",  # not unit: normalised
                    f"[keys.parts.flw]\nquaternion = [{', '.join(map(repr, stop.tolist()))}]\n")
    model = PoseModel.build(parse_spec(text, "q.toml"), jeep, "linear", "extrapolate")
    rotation = np.eye(4)
    rotation[:3, :3] = interp.to_matrix(interp.slerp(start, stop, 0.3))
    np.testing.assert_allclose(posed_part(model, jeep, "flw", 0.3),
                               part_verts(jeep, "flw", about_pivot(jeep, "flw", rotation)), atol=1e-9)
    # slerp's constant angular speed: 30 % of the way is 36 degrees from the start
    assert np.rad2deg(interp.angle_between(start, interp.slerp(start, stop, 0.3))) == pytest.approx(36.0)


def test_scale_about_the_pivot(jeep):
    text = two_keys("[keys.parts.rrw]\nscale = 1.0\n", "[keys.parts.rrw]\nscale = [2.0, 1.0, 3.0]\n")
    model = PoseModel.build(parse_spec(text, "s.toml"), jeep, "linear", "extrapolate")
    expected = part_verts(jeep, "rrw", about_pivot(jeep, "rrw", scaling([1.5, 1.0, 2.0])))
    np.testing.assert_allclose(posed_part(model, jeep, "rrw", 0.5), expected, atol=1e-9)


def test_a_steered_rolling_wheel_on_a_turning_body_lands_where_the_composed_transforms_put_it(jeep):
    text = HEAD + """
[parts.frw]
parent = "main"
[[keys]]
time = 0.0
translation = [0.0, 0.0, 0.0]
rotations = { frw = 0.0 }
[keys.parts.frw]
axis = [0.0, 1.0, 0.0]
angle = 0.0
[keys.parts.main]
axis = [0.0, 1.0, 0.0]
angle = 0.0
[[keys]]
time = 1.0
translation = [1.0, 0.0, -4.0]
rotations = { frw = -137.2 }
[keys.parts.frw]
axis = [0.0, 1.0, 0.0]
angle = 25.0
[keys.parts.main]
axis = [0.0, 1.0, 0.0]
angle = 30.0
"""
    spec = parse_spec(text, "steer.toml")
    model = PoseModel.build(spec, jeep, "linear", "extrapolate")
    for fraction in (0.5, 1.0):
        body = about_pivot(jeep, "main", rotation_y(30.0 * fraction))
        wheel = about_pivot(jeep, "frw", rotation_y(25.0 * fraction) @ rotation_x(-137.2 * fraction))
        expected = translate([1.0 * fraction, 0.0, -4.0 * fraction]) @ body @ wheel
        np.testing.assert_allclose(posed_part(model, jeep, "frw", fraction), part_verts(jeep, "frw", expected), atol=1e-9)
        # a wheel without a parent only moves with the model
        np.testing.assert_allclose(posed_part(model, jeep, "rrw", fraction),
                                   part_verts(jeep, "rrw", translate([fraction, 0.0, -4.0 * fraction])), atol=1e-9)


def test_per_key_method_easing_and_hold_on_a_channel():
    times, values = [0.0, 2.0, 3.0, 4.0], np.array([[0.0], [10.0], [20.0], [40.0]])
    timings = [KeyTiming("step"), KeyTiming("linear", "in"), KeyTiming(None, "none", 0.5), KeyTiming()]
    channel = KeyedChannel(times, values, timings, "linear", "extrapolate")
    assert channel(np.array([0.0, 1.0, 1.999]))[:, 0].tolist() == [0.0, 0.0, 0.0]  # step holds key 0
    # ease in on [2, 3]: e(u) = u^2, so halfway in time is a quarter of the way
    assert channel(np.array([2.5]))[0, 0] == pytest.approx(12.5)
    # hold 0.5 s at key 2 (t = 3): value 20 until 3.5, then linear to 40 at 4
    np.testing.assert_allclose(channel(np.array([3.0, 3.25, 3.5, 3.75, 4.0]))[:, 0], [20.0, 20.0, 20.0, 30.0, 40.0])


def test_a_catmull_rom_interval_after_a_linear_one_still_sees_its_neighbours():
    times, values = [0.0, 1.0, 2.0, 3.0], np.array([0.0, 1.0, 4.0, 9.0])
    channel = KeyedChannel(times, values, [KeyTiming("linear"), KeyTiming(), KeyTiming(), KeyTiming()],
                           "catmull-rom", "extrapolate")
    whole = interp.Track(times, values, method="catmull-rom")
    assert channel(np.array([0.5]))[0] == pytest.approx(0.5)
    np.testing.assert_allclose(channel(np.linspace(1.0, 3.0, 9)), whole(np.linspace(1.0, 3.0, 9)), atol=1e-12)


def test_loop_wraps_time_and_is_smooth_across_the_seam():
    times, values = [0.0, 1.0, 2.0, 3.0, 4.0], np.array([0.0, 5.0, 0.0, -5.0, 0.0])
    channel = KeyedChannel(times, values, None, "catmull-rom", "extrapolate", loop=True)
    probe = np.array([0.3, 1.7, 3.2])
    np.testing.assert_allclose(channel(probe + 4.0), channel(probe), atol=1e-12)
    step = 1e-6
    before = (channel(np.array([4.0 - step]))[0] - channel(np.array([4.0 - 2 * step]))[0]) / step
    after = (channel(np.array([step * 2]))[0] - channel(np.array([step]))[0]) / step
    assert before == pytest.approx(after, rel=1e-4)  # C1 through the loop's seam


def test_looping_orientations_squad_across_the_seam(jeep):
    keys = "".join(f"[[keys]]\ntime = {time}\n[keys.parts.lsteer]\naxis = [0.0, 1.0, 0.0]\nangle = {angle}\n"
                   for time, angle in ((0.0, 0.0), (1.0, 30.0), (2.0, 0.0), (3.0, -30.0), (4.0, 0.0)))
    spec = parse_spec(HEAD + "loop = true\n" + keys, "loop.toml")
    model = PoseModel.build(spec, jeep, "catmull-rom", "extrapolate")
    np.testing.assert_allclose(model.verts_world(4.5), model.verts_world(0.5), atol=1e-9)
    for time, angle in ((1.0, 30.0), (3.0, -30.0)):
        np.testing.assert_allclose(posed_part(model, jeep, "lsteer", time),
                                   part_verts(jeep, "lsteer", about_pivot(jeep, "lsteer", rotation_y(angle))), atol=1e-9)


def test_a_loop_whose_ends_differ_is_named():
    keys = "".join(f"[[keys]]\ntime = {time}\ntranslation = [{x}, 0.0, 0.0]\n" for time, x in ((0, 0.0), (1, 1.0), (2, 2.0)))
    spec = parse_spec(HEAD + "loop = true\n" + keys, "open.toml")
    with pytest.raises(SpecError, match=r"open\.toml: keys\[2\]: loop = true needs the last key to repeat the first"):
        PoseModel.build(spec, load_default_jeep(), "linear", "extrapolate")


def test_camera_up_and_fov_keys(jeep):
    text = HEAD + """
[[keys]]
time = 0.0
[[keys]]
time = 1.0
[camera]
fov = 35.0
[[camera.keys]]
time = 0.0
eye = [20.0, 5.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov = 30.0
[[camera.keys]]
time = 1.0
eye = [20.0, 5.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, 1.0]
fov = 50.0
ease = "in-out"
"""
    spec = parse_spec(text, "cam.toml")
    cameras = animated_cameras(spec, np.array([0.0, 0.5, 1.0]), "linear", "extrapolate", np.asarray(jeep.positions), 2.0)
    assert [camera.fov_y_deg for camera in cameras] == pytest.approx([30.0, 40.0, 50.0])
    np.testing.assert_allclose(cameras[1].up, np.array([0.0, 1.0, 1.0]) / np.sqrt(2.0), atol=1e-12)


def test_light_keys_and_the_frame_they_light(tmp_path, jeep):
    text = HEAD + """
shading = "flat"
[[keys]]
time = 0.0
[[keys]]
time = 1.0
[light]
[[light.keys]]
time = 0.0
direction = [1.0, 0.0, 0.0]
ambient = 1.0
[[light.keys]]
time = 1.0
direction = [0.0, 1.0, 0.0]
ambient = 0.0
"""
    spec = parse_spec(text, tmp_path / "light.toml")
    directions, ambients = animated_light(spec, np.array([0.0, 0.5, 1.0]), "linear", "extrapolate")
    np.testing.assert_allclose(directions[1], [np.sqrt(0.5), np.sqrt(0.5), 0.0], atol=1e-12)
    np.testing.assert_allclose(ambients, [1.0, 0.5, 0.0])
    # ambient 1 lights every face fully: the flat-shaded first frame equals the unlit render
    from imaging import load_image
    from tweenlab.sequence import render_sequence

    lit = render_sequence(spec, tmp_path / "lit", method="linear", inbetweens=1, workers=1, progress=False)
    unlit_spec = parse_spec(text.replace('shading = "flat"', 'shading = "none"'), tmp_path / "unlit.toml")
    unlit = render_sequence(unlit_spec, tmp_path / "unlit", method="linear", inbetweens=1, workers=1, progress=False)
    np.testing.assert_array_equal(load_image(lit.frame_paths[0]), load_image(unlit.frame_paths[0]))
    assert not np.array_equal(load_image(lit.frame_paths[-1]), load_image(unlit.frame_paths[-1]))


def test_a_plain_spec_takes_the_base_pipeline(jeep):
    text = two_keys("translation = [0.0, 0.0, 0.0]\n", "translation = [0.0, 0.0, -2.0]\n")
    spec = parse_spec(text, "plain.toml")
    assert spec.animation.is_plain
    inputs = animate(spec, jeep, np.array([0.0, 0.5]), "linear", "extrapolate", "pose", 2.0)
    np.testing.assert_allclose(inputs.verts_world(0.5), np.asarray(jeep.positions, float) + [0.0, 0.0, -1.0], atol=1e-12)


def test_vertex_interpolation_of_rich_keys_passes_the_key_poses(jeep):
    text = two_keys("[keys.parts.rsteer]\naxis = [0.0, 1.0, 0.0]\nangle = 0.0\n",
                    "[keys.parts.rsteer]\naxis = [0.0, 1.0, 0.0]\nangle = 90.0\n")
    spec = parse_spec(text, "v.toml")
    inputs = animate(spec, jeep, np.array([0.0, 1.0]), "linear", "extrapolate", "vertices", 2.0)
    model = PoseModel.build(spec, jeep, "linear", "extrapolate")
    np.testing.assert_allclose(inputs.verts_world(1.0), model.verts_world(1.0), atol=1e-9)
    np.testing.assert_allclose(inputs.verts_world(0.5), (model.verts_world(0.0) + model.verts_world(1.0)) / 2, atol=1e-9)
    assert pose_with_matrices(jeep, np.repeat(np.eye(4)[None], len(jeep.part_names), 0)).shape == (jeep.vertex_count, 3)


EXAMPLES = sorted((__import__("pathlib").Path(__file__).resolve().parent.parent / "examples").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda path: path.name)
def test_every_example_animates_through_its_keys(path, jeep):
    """Each example evaluates at every frame time, and its frames pass its own key poses."""
    from tweenlab.frame_schedule import schedule
    from tweenlab.spec import check_model_parts, load_spec

    spec = load_spec(path)
    check_model_parts(spec, jeep)
    times = schedule(spec.key_times, fps=spec.fps).times
    method, ends = spec.method or "catmull-rom", spec.ends or "extrapolate"
    inputs = animate(spec, jeep, times, method, ends, spec.interpolate or "vertices", spec.width / spec.height)
    assert len(inputs.views) == len(times)
    if not spec.animation.is_plain:
        model = PoseModel.build(spec, jeep, method, ends)
        for index, time in enumerate(spec.key_times):
            np.testing.assert_allclose(inputs.verts_world(float(time)), model.key_verts()[index], atol=1e-6)


def test_a_looping_render_shows_the_repeated_key_once(tmp_path):
    from tweenlab.animation_files import read_animation
    from tweenlab.frame_schedule import schedule
    from tweenlab.sequence import render_sequence

    keys = "".join(f"[[keys]]\ntime = {time}\ntranslation = [{x}, 0.0, 0.0]\n" for time, x in ((0, 0.0), (1, 1.0), (2, 0.0)))
    spec = parse_spec(HEAD + "loop = true\n" + keys, tmp_path / "loop.toml")
    result = render_sequence(spec, tmp_path / "out", method="catmull-rom", interpolate="pose", fps=4, workers=1,
                             progress=False, animation="apng")
    assert len(schedule(spec.key_times, fps=4)) == 9
    assert len(result.frame_paths) == 8 and result.schedule.times[-1] == pytest.approx(1.75)
    assert read_animation(result.animation_path) == (8, [250] * 8)


def test_posed_parts_carry_their_normal_matrices_to_the_renderer(tmp_path, jeep):
    from tweenlab.pose import FrameView
    from tweenlab.sequence import render_sequence

    text = two_keys("[keys.parts.rsteer]\naxis = [0.0, 1.0, 0.0]\nangle = 0.0\n[keys.parts.rrw]\nscale = 1.0\n",
                    "[keys.parts.rsteer]\naxis = [0.0, 1.0, 0.0]\nangle = 90.0\n[keys.parts.rrw]\nscale = [1.0, 2.0, 4.0]\n")
    spec = parse_spec(text.replace("height = 24\n", 'height = 24\nshading = "phong"\n'), tmp_path / "n.toml")
    inputs = animate(spec, jeep, np.array([0.0, 1.0]), "linear", "extrapolate", "pose", 2.0)
    view = inputs.view(1, 1.0)
    assert isinstance(view, FrameView) and view.light_direction is None
    normals = view.part_normal_matrices
    np.testing.assert_allclose(normals[jeep.part_index("rsteer")], rotation_y(90.0)[:3, :3], atol=1e-12)
    np.testing.assert_allclose(normals[jeep.part_index("rrw")], np.diag([1.0, 0.5, 0.25]), atol=1e-12)  # inverse transpose
    np.testing.assert_allclose(normals[jeep.part_index("main")], np.eye(3), atol=1e-12)
    result = render_sequence(spec, tmp_path / "out", method="linear", interpolate="pose", inbetweens=0, workers=1,
                             progress=False)
    assert len(result.frame_paths) == 2
    # vertex interpolation has no part matrices: plain cameras, the model's normals
    assert not isinstance(animate(spec, jeep, np.array([0.0]), "linear", "extrapolate", "vertices", 2.0).view(0, 0.0),
                          FrameView)


def test_a_per_key_method_the_ends_refuse_names_the_file(jeep):
    keys = "".join(f"[[keys]]\ntime = {time}\ntranslation = [{x}, 0.0, 0.0]\n" for time, x in ((0, 0.0), (1, 1.0), (2, 0.0)))
    keys = keys.replace("time = 1\n", 'time = 1\ninterpolation = "natural"\n')
    spec = parse_spec(HEAD + "loop = true\n" + keys, "natural.toml")
    with pytest.raises(SpecError, match=r"natural\.toml: keys: ends: method 'natural' sets its own end conditions"):
        animate(spec, jeep, np.array([0.0]), "linear", "extrapolate", "pose", 2.0)
