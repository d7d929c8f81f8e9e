"""tweenlab sweep: a 3x3 grid's table equals three single experiment runs, and an interrupted sweep resumes."""
from __future__ import annotations

import csv
import json

import pytest

from tweenlab.cli import main
from tweenlab.experiment import ExperimentSettings, run_experiment
from tweenlab.sweep import SweepError, load_sweep

SWEEP = """
[grid]
spacings = [1.0, 2.0, 3.0]
methods = ["linear", "catmull-rom", "bspline"]
ends = ["explicit"]

[render]
keys = 3
width = 160
height = 80
"""


@pytest.mark.slow
def test_a_3x3_sweep_matches_three_single_runs_and_resumes(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    with open(out / "table.csv") as handle:
        rows = list(csv.DictReader(handle))
    table = json.loads((out / "table.json").read_text())
    assert len(rows) == len(table) and list(rows[0]) == list(table[0])  # the CSV and the JSON hold the same rows
    assert [float(row["psnr"]) for row in rows] == [row["psnr"] for row in table]
    assert len(table) == 3 * 3 * 6  # 3 spacings x 3 methods x 6 in-betweens (3 keys, 3 per interval)
    for spacing in (1.0, 2.0, 3.0):
        single = run_experiment(ExperimentSettings(keys=3, inbetweens=3, angle=30.0 * spacing, step=2.0 * spacing,
                                                   width=160, height=80, methods=("linear", "catmull-rom", "bspline"),
                                                   ends="explicit"), progress=False)
        for name, method in single.methods.items():
            mine = [row for row in table if row["spacing"] == spacing and row["method"] == name]
            assert [row["index"] for row in mine] == [frame["index"] for frame in method.frames]
            for row, frame in zip(mine, method.frames):
                assert row["psnr"] == pytest.approx(frame["psnr"], rel=1e-12)  # the same renders, the same numbers
                assert row["max_vertex_error"] == pytest.approx(frame["max_vertex_error"], rel=1e-12)
    assert (out / "psnr_vs_spacing.png").is_file()
    # interrupted: one run's file lost; the sweep reruns only that one
    run_files = sorted((out / "runs").glob("*.json"))
    assert len(run_files) == 3
    kept = {path.name: path.stat().st_mtime_ns for path in run_files[1:]}
    run_files[0].unlink()
    assert main(["sweep", str(path), "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    assert all((out / "runs" / name).stat().st_mtime_ns == stamp for name, stamp in kept.items())
    untimed = [{key: value for key, value in row.items() if key != "interp_seconds"} for row in table]
    again = json.loads((out / "table.json").read_text())
    assert [{key: value for key, value in row.items() if key != "interp_seconds"} for row in again] == untimed


def test_sweep_errors_name_file_and_field(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(SWEEP.replace("spacings", "spacing"))
    with pytest.raises(SweepError, match=r"bad\.toml: grid\.spacing: unknown field"):
        load_sweep(path)
    path.write_text(SWEEP.replace('"bspline"', '"cubic"'))
    with pytest.raises(SweepError, match=r"bad\.toml: --methods: unknown method 'cubic'"):
        load_sweep(path)
    path.write_text(SWEEP.replace("[render]", 'animations = ["drive"]\n[render]'))
    with pytest.raises(SweepError, match=r"grid\.spacings: does not apply to glTF animations"):
        load_sweep(path)
    path.write_text(SWEEP)
    runs = load_sweep(path)
    assert [run.spacing for run in runs] == [1.0, 2.0, 3.0] and len({run.run for run in runs}) == 3
    assert [run.settings.step for run in runs] == [2.0, 4.0, 6.0] and [run.settings.angle for run in runs] == [30.0, 60.0, 90.0]


@pytest.mark.slow
def test_a_killed_sweep_resumes_where_it_stopped(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP.replace("spacings = [1.0, 2.0, 3.0]", "spacings = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5]"))
    out = tmp_path / "out"
    command = [sys.executable, "-m", "tweenlab", "sweep", str(path), "--out", str(out), "--jobs", "1", "--quiet"]
    process = subprocess.Popen(command, env=dict(os.environ), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 300
    def finished_runs():  # NB: pathlib's glob matches dot files too: leave out the temporary names
        return {run.name for run in (out / "runs").glob("*.json") if not run.name.startswith(".")}

    while time.monotonic() < deadline and process.poll() is None and not finished_runs():
        time.sleep(0.005)
    exited_early = process.poll()
    process.send_signal(signal.SIGKILL)
    _, stderr = process.communicate(timeout=60)
    assert exited_early is None, f"the sweep ended on its own (status {exited_early}): {stderr.decode()[-2000:]}"
    finished = finished_runs()
    assert 1 <= len(finished) < 6, f"the kill came too late to interrupt anything: {len(finished)} runs done"
    assert not (out / "table.csv").exists()
    stamps = {name: (out / "runs" / name).stat().st_mtime_ns for name in finished}
    done = subprocess.run(command, env=dict(os.environ), capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert f"6 runs ({6 - len(finished)} run now, the rest kept)" in done.stdout
    assert all((out / "runs" / name).stat().st_mtime_ns == stamp for name, stamp in stamps.items())
    assert len(json.loads((out / "table.json").read_text())) == 6 * 3 * 6
