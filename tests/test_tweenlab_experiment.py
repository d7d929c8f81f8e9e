"""The seed's experiment at 196x91: structure and physics, not pixels."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings as hypothesis_settings, strategies as st

import interp
from tweenlab.experiment import DEFAULT_METHODS, ExperimentError, ExperimentSettings, run_experiment
from tweenlab.experiment_measures import FRAME_FIELDS
from tweenlab.experiment_outputs import write_outputs
from tweenlab.experiment_tables import table_csv, table_markdown
from tweenlab.report import write_report
from tweenlab.animation_files import read_animation

SMALL = dict(width=196, height=91)
ANGLE_RAD = math.radians(30.0)


@pytest.fixture(scope="module")
def result():
    return run_experiment(ExperimentSettings(**SMALL), progress=False)


@pytest.fixture(scope="module")
def written(result, tmp_path_factory):
    out = tmp_path_factory.mktemp("experiment")
    paths = write_outputs(result, out, progress=False)
    paths["report"] = write_report(result, out)
    return out, paths


def test_nine_frames_six_inbetweens_at_the_seeds_times(result):
    assert result.times.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0]
    assert result.interpolated_indices == [1, 2, 3, 5, 6, 7]
    assert len(result.reference_images) == 9
    for name in DEFAULT_METHODS:
        frames = result.methods[name].frames
        assert [frame["index"] for frame in frames] == [1, 2, 3, 5, 6, 7]
        assert [frame["t"] for frame in frames] == [0.25, 0.5, 0.75, 1.25, 1.5, 1.75]
        assert len(result.method_images[name]) == 9
        assert result.method_images[name][0].shape == (91, 196, 3)


def test_pose_reproduces_the_reference_exactly(result):
    """The motion is linear in its parameters and Catmull-Rom with exact phantoms reproduces lines; the
    only difference left is rounding in the weights (~1e-15 relative), far below a pixel."""
    pose = result.methods["pose"]
    for frame in pose.frames:
        assert frame["psnr"] == math.inf and frame["mse"] == 0.0 and frame["ssim"] == pytest.approx(1.0)
        assert frame["max_vertex_error"] < 1e-9
        assert abs(frame["wheel_radius_change_pct"]) < 1e-9


def test_catmull_rom_beats_linear_and_bspline_in_geometry(result):
    mean = {name: result.methods[name].mean for name in DEFAULT_METHODS}
    for other in ("linear", "bspline"):
        assert mean["catmull-rom"]["rms_vertex_error"] < mean[other]["rms_vertex_error"]
        assert mean["catmull-rom"]["max_vertex_error"] < mean[other]["max_vertex_error"]
        assert mean["catmull-rom"]["psnr"] > mean[other]["psnr"]


def blended_scale(weights, angles):
    """|sum_k w_k exp(i theta_k)|: a blend of rotations of the wheel is a rotation scaled by this."""
    return abs(np.sum(np.asarray(weights) * np.exp(1j * np.asarray(angles))))


def test_wheel_radius_change_is_what_the_weights_predict(result):
    """Linear at fraction u scales the wheel by |(1-u) + u e^{i theta}|; the B-spline by the same sum over its
    four weights (exact phantoms make the neighbours true poses).  Checked to 1e-6 percent."""
    bspline = interp.kernel("bspline")
    for frame_l, frame_b in zip(result.methods["linear"].frames, result.methods["bspline"].frames):
        fraction = frame_l["t"] - math.floor(frame_l["t"])
        linear = blended_scale([1 - fraction, fraction], [0.0, ANGLE_RAD])
        spline = blended_scale(bspline.tap_weights(fraction), ANGLE_RAD * np.arange(-1, 3))
        assert frame_l["wheel_radius_change_pct"] == pytest.approx(100 * (linear - 1), abs=1e-6)
        assert frame_b["wheel_radius_change_pct"] == pytest.approx(100 * (spline - 1), abs=1e-6)


def test_bspline_shrinks_the_wheel_and_bspline_interp_does_not(result):
    """Predicted B-spline shrink at 30 degrees per key: about -4.5 % in every frame.  The prefiltered spline
    passes through the keys; what is left is its small interpolation error (< 0.5 %)."""
    for frame in result.methods["bspline"].frames:
        assert frame["wheel_radius_change_pct"] < -4.0
    for frame in result.methods["bspline-interp"].frames:
        assert abs(frame["wheel_radius_change_pct"]) < 0.5


def test_continuity_seen_at_the_interior_key(result):
    jumps = {name: result.methods[name].jumps for name in DEFAULT_METHODS}
    assert jumps["linear"]["velocity_jump"] > 0.1  # C0: the velocity steps at the key
    assert jumps["catmull-rom"]["velocity_jump"] < 1e-9 < 0.1 < jumps["catmull-rom"]["acceleration_jump"]  # C1
    for name in ("bspline", "bspline-interp", "natural"):
        assert jumps[name]["velocity_jump"] < 1e-9 and jumps[name]["acceleration_jump"] < 1e-9  # C2


def test_phantom_keys_change_only_the_first_and_last_interval():
    """Local methods read one key beyond each side: with 4 keys the middle interval never sees a phantom."""
    settings = dict(SMALL, keys=4, methods=("catmull-rom", "bspline"))
    explicit = run_experiment(ExperimentSettings(**settings, ends="explicit"), progress=False)
    for ends in ("extrapolate", "repeat"):
        other = run_experiment(ExperimentSettings(**settings, ends=ends), progress=False)
        for name in settings["methods"]:
            for frame_a, frame_b in zip(explicit.methods[name].frames, other.methods[name].frames):
                same = frame_a["max_vertex_error"] == frame_b["max_vertex_error"]
                middle = 1.0 < frame_a["t"] < 2.0
                assert same == middle, (name, ends, frame_a["t"])
            for index in range(len(explicit.times)):
                same_image = np.array_equal(explicit.method_images[name][index], other.method_images[name][index])
                if 1.0 < explicit.times[index] < 2.0:
                    assert same_image


def test_results_json_schema(result, written):
    out, _ = written
    document = json.loads((out / "results.json").read_text())
    assert document["settings"]["keys"] == 3 and document["settings"]["width"] == 196
    assert set(document["methods"]) == set(DEFAULT_METHODS)
    for name, method in document["methods"].items():
        assert len(method["frames"]) == 6
        for frame in method["frames"]:
            assert set(FRAME_FIELDS) <= set(frame)
        assert set(FRAME_FIELDS[2:]) <= set(method["mean"])
    assert document["methods"]["pose"]["mean"]["psnr"] == "inf"  # JSON has no infinity
    assert all(frame["psnr"] == "inf" for frame in document["methods"]["pose"]["frames"])
    assert isinstance(document["methods"]["linear"]["mean"]["psnr"], float)
    assert document["methods"]["linear"]["multiply_adds_per_value"] == 2
    assert document["comparison"]["ranking_holds"] in (True, False)


def test_every_output_file(result, written):
    out, paths = written
    for name in ("results.json", "table.md", "table.csv", "sheet.png", "report.md", "reference.gif"):
        assert (out / name).is_file(), name
    assert len(list((out / "reference").glob("frame_*.png"))) == 9
    for name in DEFAULT_METHODS:
        assert len(list((out / "frames" / name).glob("frame_*.png"))) == 9
        count, durations = read_animation(out / f"{name}.gif")
        assert count <= 9 and sum(durations) == 9 * 250  # merged still frames keep the total time
    assert not [path for path in out.rglob(".*")], "temporary files left"


def test_tables_carry_every_method_and_the_seed(result):
    markdown = table_markdown(result)
    for name in DEFAULT_METHODS:
        assert f"| {name} |" in markdown
    assert "36.39" in markdown and "54.25" in markdown and "34.68" in markdown  # the seed's means beside ours
    assert "[36.56]" in markdown  # the seed's frame 1 beside ours
    rows = table_csv(result).strip().splitlines()
    assert rows[0].startswith("method,index,t,mse,psnr")
    assert len(rows) == 1 + len(DEFAULT_METHODS) * 7


def test_report_reads_the_numbers(written, result):
    out, _ = written
    text = (out / "report.md").read_text()
    for heading in ("## Table", "## Sheet", "## Reading", "What the seed found", "What we found",
                    "Where PSNR and the eye disagree", "What the methods beyond the seed change"):
        assert heading in text
    assert "(sheet.png)" in text
    found = text[text.index("What we found"):]
    found = found[:found.index("\n\n")]
    best_first = sorted(("linear", "catmull-rom", "bspline"), key=lambda name: -result.methods[name].mean["psnr"])
    positions = [found.index(f"{name} {result.methods[name].mean['psnr']:.2f} dB") for name in best_first]
    assert positions == sorted(positions), "the reading must list the methods in the measured order"


def test_reading_follows_the_numbers_not_the_seed(result):
    """Numbers made to contradict the seed (linear's mid-interval error smallest; a prefiltered wheel that
    shrinks and grows by 1 % in turn, averaging 0) must not be read as the seed's findings."""
    import dataclasses

    from tweenlab.report import reading

    linear = result.methods["linear"]
    flipped = [dict(frame, max_vertex_error=0.01 if frame["t"] % 1 == 0.5 else 0.05) for frame in linear.frames]
    prefiltered = result.methods["bspline-interp"]
    wobbling = [dict(frame, wheel_radius_change_pct=(-1.0) ** row) for row, frame in enumerate(prefiltered.frames)]
    methods = dict(result.methods)
    methods["linear"] = dataclasses.replace(linear, frames=flipped)
    methods["bspline-interp"] = dataclasses.replace(prefiltered, frames=wobbling,
                                                    mean=dict(prefiltered.mean, wheel_radius_change_pct=0.0))
    text = "\n".join(reading(dataclasses.replace(result, methods=methods)))
    assert "Linear's error is not largest mid-interval, unlike what the seed saw" in text
    assert "farthest from the arc" not in text
    assert "so some distortion remains" in text and "the shrinking is gone" not in text
    honest = "\n".join(reading(result))
    assert "as the seed saw" in honest and "the shrinking is gone" in honest  # the real run agrees with the seed


@pytest.mark.parametrize("options, message", [
    (dict(methods=("linear", "cubic")), "unknown method 'cubic'"),
    (dict(ends="mirror"), "unknown end condition 'mirror'"),
    (dict(keys=1), "--keys"),
    (dict(inbetweens=0), "--inbetweens"),
    (dict(width=3), "--width"),
    (dict(shading="toon"), "--shading"),
    (dict(methods=()), "at least one"),
    (dict(pose_method="clamped"), "--pose-method: 'clamped'"),
])
def test_bad_settings(options, message):
    with pytest.raises(ExperimentError, match=message):
        ExperimentSettings(**options).validate()


def test_psionic_jeep(psionic_jeep_path):
    run = run_experiment(ExperimentSettings(model=str(psionic_jeep_path), methods=("linear", "catmull-rom", "pose"),
                                            **SMALL), progress=False)
    assert run.vertex_count >= 1190 and run.triangle_count == 2032
    assert run.methods["catmull-rom"].mean["rms_vertex_error"] < run.methods["linear"].mean["rms_vertex_error"]
    assert run.methods["pose"].mean["max_vertex_error"] < 1e-9


def test_the_experiments_frame_limit_is_the_renders():
    from tweenlab.frame_schedule import MAX_FRAMES

    # (keys - 1)(n + 1) + 1 frames per method: exactly MAX_FRAMES is allowed, one more is not (small frames,
    # so that the bytes held in memory are not what refuses)
    small = dict(width=16, height=8)
    ExperimentSettings(keys=2, inbetweens=MAX_FRAMES - 2, **small).validate()
    with pytest.raises(ExperimentError) as caught:
        ExperimentSettings(keys=2, inbetweens=MAX_FRAMES - 1, **small).validate()
    message = str(caught.value)
    assert f"make {MAX_FRAMES + 1} frames, over the limit of {MAX_FRAMES} frames" in message
    assert "tweenlab.frame_schedule.MAX_FRAMES" in message and "raise it with --max-frames" in message
    ExperimentSettings(keys=2, inbetweens=MAX_FRAMES - 1, max_frames=MAX_FRAMES + 1, **small).validate()
    with pytest.raises(ExperimentError, match="--max-frames: 0"):
        ExperimentSettings(max_frames=0).validate()


@hypothesis_settings(max_examples=200, deadline=None)
@given(keys=st.integers(2, 60), inbetweens=st.integers(1, 300), max_frames=st.integers(1, 2000))
def test_the_experiment_refuses_exactly_what_the_render_would(keys, inbetweens, max_frames):
    from tweenlab.frame_schedule import SequenceError, schedule

    try:
        schedule(np.arange(keys, dtype=float), inbetweens=inbetweens, max_frames=max_frames)
        render_refuses = None
    except SequenceError as error:
        render_refuses = str(error)
    try:
        ExperimentSettings(keys=keys, inbetweens=inbetweens, max_frames=max_frames, width=16, height=8).validate()
        experiment_refuses = None
    except ExperimentError as error:
        experiment_refuses = str(error)
    assert (render_refuses is None) == (experiment_refuses is None)
    if render_refuses is not None:  # the same words after what was asked
        assert render_refuses.split(" make ", 1)[1] == experiment_refuses.split(" make ", 1)[1]


def test_the_experiment_command_refuses_too_many_frames_in_one_line(tmp_path, capsys):
    from tweenlab import cli

    status = cli.main(["experiment", "--keys", "3", "--inbetweens", "5000", "--out", str(tmp_path / "x"), "--quiet"])
    lines = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(lines) == 1, lines
    assert "--keys 3 with --inbetweens 5000 make 10003 frames" in lines[0] and "--max-frames" in lines[0]
    assert not (tmp_path / "x").exists()  # refused before the folder is claimed


def test_the_frames_held_in_memory_are_bounded_before_any_work(monkeypatch):
    """Frames x (methods + reference) x W x H x 3 bytes over the limit is refused by name; the variable raises it."""
    from tweenlab.experiment import HELD_BYTES_LIMIT, HELD_BYTES_VARIABLE, ExperimentError, ExperimentSettings

    # 1001 frames x 7 sequences of 784x364 RGB = 5.6 GiB: over the 4 GiB default, under the frame limit.
    big = ExperimentSettings(keys=2, inbetweens=999)
    assert 1001 * 7 * 784 * 364 * 3 > HELD_BYTES_LIMIT
    with pytest.raises(ExperimentError, match=r"5\.6 GiB in memory, over its limit of 4\.0 GiB.*TWEENLAB_MAX_HELD_BYTES"):
        big.validate()
    monkeypatch.setenv(HELD_BYTES_VARIABLE, "8e9")
    big.validate()  # raised: accepted
    monkeypatch.setenv(HELD_BYTES_VARIABLE, "lots")
    with pytest.raises(ExperimentError, match="TWEENLAB_MAX_HELD_BYTES = 'lots'"):
        big.validate()
    monkeypatch.delenv(HELD_BYTES_VARIABLE)
    ExperimentSettings(keys=2, inbetweens=999, width=98, height=46).validate()  # small frames: the same count fits


EXPERIMENT_MODULES = ("tweenlab.experiment", "tweenlab.experiment_measures", "tweenlab.experiment_framing",
                      "tweenlab.experiment_tables", "tweenlab.experiment_outputs")


@pytest.mark.parametrize("first", EXPERIMENT_MODULES)
def test_the_split_modules_import_in_any_order(first):
    """A fresh interpreter imports any of the experiment's modules first (no cycle); the old lazy re-exports
    of tweenlab.experiment are gone (callers import the tables and the outputs from their own modules)."""
    import subprocess
    import sys

    script = (f"import importlib; importlib.import_module({first!r})\n"
              f"for name in {EXPERIMENT_MODULES!r}: importlib.import_module(name)\n"
              "import tweenlab.experiment as experiment\n"
              "assert not hasattr(experiment, 'write_outputs') and not hasattr(experiment, 'table_markdown')\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
