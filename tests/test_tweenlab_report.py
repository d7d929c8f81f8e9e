"""The report explains: its formulas predict what the experiment measures, at more than one angle."""
from __future__ import annotations

import math

import numpy as np
import pytest

import interp
from interp.kernels import REGISTRY
from tweenlab.experiment import ExperimentSettings, run_experiment
from tweenlab.experiment_tables import table_markdown
from tweenlab.explain import circle_prediction, key_frame_psnr, method_explanations, tread_radius
from tweenlab.report import write_report
from tweenlab.sequence import load_mesh

SMALL = dict(width=96, height=48, methods=("linear", "catmull-rom", "bspline", "natural", "pose"))


@pytest.fixture(scope="module", params=[30.0, 20.0])
def run(request):
    return run_experiment(ExperimentSettings(angle=request.param, **SMALL), progress=False)


def test_bspline_shrink_at_the_keys_is_the_closed_form():
    for angle in (10.0, 20.0, 30.0, 45.0):
        circle = circle_prediction("bspline", angle, 3, [0.0, 1.0, 2.0], "explicit")
        expected = 100 * ((4 + 2 * math.cos(math.radians(angle))) / 6 - 1)
        np.testing.assert_allclose(circle.radius_pct, expected, atol=1e-10)
        linear = circle_prediction("linear", angle, 3, [0.5], "explicit")
        np.testing.assert_allclose(linear.radius_pct, 100 * (math.cos(math.radians(angle) / 2) - 1), atol=1e-10)


def test_predictions_match_the_measurements(run):
    mesh = load_mesh(None)
    theta = math.radians(run.settings.angle)
    rho = tread_radius(mesh, ("frw", "rrw", "flw", "rlw"))
    times = [frame["t"] for frame in run.methods["linear"].frames]
    for name in ("linear", "catmull-rom", "bspline", "natural"):
        mean = run.methods[name].mean
        circle = circle_prediction(name, run.settings.angle, run.settings.keys, times,
                                   "extrapolate" if name == "natural" else "explicit")
        # The wheel's RMS radius about its vertex mean scales by exactly |z|; 1e-3 % covers the mesh's rounding.
        assert np.mean(circle.radius_pct) == pytest.approx(mean["wheel_radius_change_pct"], abs=1e-3), name
        assert rho * np.mean(circle.error_per_radius) == pytest.approx(mean["max_vertex_error"], rel=1e-3), name
    # The jump formulas, and the 30-degree coincidence that is not one at 20 degrees.
    linear_jump = run.methods["linear"].jumps["velocity_jump"]
    catmull_rom_jump = run.methods["catmull-rom"].jumps["acceleration_jump"]
    assert linear_jump == pytest.approx(2 * rho * (1 - math.cos(theta)), rel=1e-6)
    assert catmull_rom_jump == pytest.approx(4 * rho * math.sin(theta) * (1 - math.cos(theta)), rel=1e-6)
    if run.settings.angle == 30.0:
        assert catmull_rom_jump == pytest.approx(linear_jump, rel=1e-6)
    else:
        assert catmull_rom_jump < 0.8 * linear_jump


def test_report_explains_and_scores_the_keys(run, tmp_path):
    path = write_report(run, tmp_path)
    text = path.read_text()
    assert "## Why: formulas, predicted beside measured" in text
    assert "sagitta r (1 - cos(theta/2))" in text and "(4 + 2 cos theta) / 6" in text
    assert "reproduced exactly" in text  # Catmull-Rom and quadratics
    coincidence = "a coincidence of the angle" in text
    assert coincidence == (run.settings.angle == 30.0)
    assert "they differ" not in text
    assert (tmp_path / "plots" / "rim.png").stat().st_size > 0
    assert "(plots/rim.png)" in text
    scores = key_frame_psnr(run)
    assert all(math.isinf(value) for name in ("linear", "catmull-rom", "natural", "pose") for value in scores[name])
    assert all(20 < value < 60 for value in scores["bspline"])
    assert "| bspline | " + " | ".join(f"{value:.2f} dB" for value in scores["bspline"]) + " |" in text
    header = table_markdown(run).splitlines()[4]
    columns = [cell.strip() for cell in header.strip("|").split("|")][1:]
    assert all(column.startswith(("mean", "seed mean")) for column in columns), columns


def test_a_student_kernel_runs_through_the_experiment_and_report(tmp_path):
    saved = dict(REGISTRY.kernels)
    try:
        interp.register_kernel("my-catmull-rom", interp.kernel("catmull-rom").basis())
        settings = ExperimentSettings(width=64, height=32, methods=("catmull-rom", "my-catmull-rom"))
        result = run_experiment(settings, progress=False)
        ours, theirs = result.methods["my-catmull-rom"].mean, result.methods["catmull-rom"].mean
        assert ours["max_vertex_error"] == pytest.approx(theirs["max_vertex_error"], rel=1e-9)
        assert "student's kernel 'my-catmull-rom': C1" in result.methods["my-catmull-rom"].description
        paragraphs = method_explanations(result, load_mesh(None))
        assert any(p.startswith("**my-catmull-rom**") for p in paragraphs)
    finally:
        REGISTRY.kernels.clear()
        REGISTRY.kernels.update(saved)


def test_experiment_result_shows_itself_briefly(run):
    import io

    from PIL import Image

    from tweenlab.experiment_outputs import contact_sheet

    text = repr(run)
    assert text.startswith("ExperimentResult(") and len(text) < 300 and "linear" in text
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(run._repr_png_())).convert("RGB")), contact_sheet(run))
