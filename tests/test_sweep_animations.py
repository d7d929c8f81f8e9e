"""tweenlab sweep over a glTF file's own animation: its rows equal single ``experiment --animation`` runs."""
from __future__ import annotations

import csv
import json
import math

import pytest

from test_gltf_experiment import _swinging_quad
from tweenlab.cli import main
from tweenlab.sweep import SweepError, load_sweep

SWEEP = """
[grid]
models = ["swing.glb"]
animations = ["swing"]
keep_every = [1, 2]
inbetweens = [1, 2]
methods = ["linear", "catmull-rom"]

[render]
width = 48
height = 32
"""
MEASURES = ("psnr", "mse", "ssim", "max_vertex_error", "rms_vertex_error")


def _measure(value):
    return math.inf if value == "inf" else float(value)


def test_an_animation_sweep_matches_single_experiment_runs_and_resumes(tmp_path):
    _swinging_quad(tmp_path)
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    table = json.loads((out / "table.json").read_text())
    with open(out / "table.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == len(table) and list(rows[0]) == list(table[0])
    assert {"animation", "keep_every", "keys"} <= set(rows[0]) and "wheel_radius_change_pct" not in rows[0]
    assert {(row["keep_every"], row["inbetweens"]) for row in table} == {(1, 1), (1, 2), (2, 1), (2, 2)}
    for keep_every in (1, 2):
        for inbetweens in (1, 2):
            single = tmp_path / f"single{keep_every}{inbetweens}"
            assert main(["experiment", "--model", str(tmp_path / "swing.glb"), "--animation", "swing", "--keep-every",
                         str(keep_every), "--inbetweens", str(inbetweens), "--width", "48", "--height", "32",
                         "--methods", "linear,catmull-rom", "--out", str(single), "--quiet"]) == 0
            document = json.loads((single / "results.json").read_text())
            for name, method in document["methods"].items():
                mine = [row for row in table if row["keep_every"] == keep_every and row["inbetweens"] == inbetweens
                        and row["method"] == name]
                assert [row["index"] for row in mine] == [frame["index"] for frame in method["frames"]]
                for row, frame in zip(mine, method["frames"]):
                    for field in MEASURES:  # the same renders, the same numbers
                        assert _measure(row[field]) == pytest.approx(_measure(frame[field]), rel=1e-12), field
    # Dropping keys costs accuracy: keeping every second key is worse for linear than keeping all.
    def mean_psnr(keep_every):
        values = [_measure(row["psnr"]) for row in table if row["keep_every"] == keep_every and row["method"] == "linear"]
        return sum(values) / len(values)
    assert mean_psnr(2) < mean_psnr(1)
    assert (out / "psnr_vs_spacing.png").is_file()
    # Resume: nothing reruns, the table is the same.
    assert main(["sweep", str(path), "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    again = json.loads((out / "table.json").read_text())
    strip = lambda rows: [{k: v for k, v in row.items() if k != "interp_seconds"} for row in rows]  # noqa: E731
    assert strip(again) == strip(table)


def test_animation_sweep_errors_name_file_and_field(tmp_path):
    _swinging_quad(tmp_path)
    path = tmp_path / "bad.toml"
    cases = [(SWEEP.replace('["swing"]', '["walk"]'), r"bad\.toml: grid\.animations: .*no animation 'walk'"),
             (SWEEP.replace("keep_every = [1, 2]", "keep_every = [1]\nkeys = [3]"), r"grid\.keep_every and grid\.keys"),
             (SWEEP.replace("keep_every = [1, 2]", "keep_every = [0]"), r"--keep-every: 0"),
             (SWEEP.replace("[render]", "spacings = [1.0]\n[render]"), r"grid\.spacings: does not apply"),
             (SWEEP.replace('"swing.glb"', '"swing.obj"'), r"grid\.models: 'swing\.obj' must be a \.gltf/\.glb"),
             (SWEEP.replace("animations = [\"swing\"]\n", ""), r"grid\.keep_every: a key spacing of a glTF animation")]
    for text, message in cases:
        path.write_text(text)
        with pytest.raises(SweepError, match=message):
            load_sweep(path)
    path.write_text(SWEEP)
    runs = load_sweep(path)
    assert len(runs) == 4 and len({run.run for run in runs}) == 4
    assert [(run.keep_every, run.inbetweens) for run in runs] == [(1, 1), (1, 2), (2, 1), (2, 2)]
