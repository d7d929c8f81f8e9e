"""The experiment on a file's own animation: no seed or wheel columns, and a report read from its numbers."""
from __future__ import annotations

import csv
import json


from test_gltf_experiment import _swinging_quad
from tweenlab.cli import main


def test_animation_tables_drop_the_seed_and_wheels_and_the_report_reads_the_numbers(tmp_path):
    out = tmp_path / "out"
    assert main(["experiment", "--model", str(_swinging_quad(tmp_path)), "--animation", "swing", "--keep-every", "2",
                 "--inbetweens", "2", "--width", "64", "--height", "48", "--methods", "linear,catmull-rom,bspline,pose",
                 "--pose-method", "linear", "--out", str(out), "--quiet", "--report"]) == 0
    table = (out / "table.md").read_text()
    assert "seed" not in table.lower() and "wheel" not in table.lower()
    with open(out / "table.csv", newline="") as handle:
        header = next(csv.reader(handle))
    assert "seed_psnr" not in header and "wheel_radius_change_pct" not in header and "psnr" in header
    document = json.loads((out / "results.json").read_text())
    assert "seed" not in document and "comparison" not in document
    report = (out / "report.md").read_text()
    assert "seed" not in report.lower()

    # The best method and its lead, as the numbers in results.json give them.
    means = {name: method["mean"]["psnr"] for name, method in document["methods"].items()}
    best, second = sorted(means, key=lambda name: -means[name])[:2]
    assert f"{best} scores best ({means[best]:.2f} dB)" in report
    if means[best] - means[second] >= 0.1:
        assert f"ahead by {means[best] - means[second]:.2f} dB of {second}" in report
    # Where linear's error peaks: its worst in-between by max vertex error.
    frames = document["methods"]["linear"]["frames"]
    worst = max(frames, key=lambda frame: frame["max_vertex_error"])
    assert f"linear at t = {worst['t']:.4g} (interval" in report
    # Key frames: the interpolating methods score infinite there, the approximating B-spline does not.
    assert "linear, catmull-rom, pose pass through every kept key" in report
    assert "bspline misses its keys" in report
    # The HTML page carries the same reading and no seed column.
    page = (out / "report.html").read_text()
    assert "seed PSNR dB" not in page and "wheel radius %" not in page and "Where the error peaks in time" in page


def test_the_wheel_experiment_keeps_the_seed_columns(tmp_path):
    out = tmp_path / "jeep"
    assert main(["experiment", "--width", "64", "--height", "32", "--methods", "linear,catmull-rom", "--out", str(out),
                 "--quiet"]) == 0
    table = (out / "table.md").read_text()
    assert "seed mean PSNR dB" in table and "mean wheel radius %" in table
    assert "seed_psnr" in (out / "table.csv").read_text().splitlines()[0]
