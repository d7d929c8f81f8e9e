"""``tweenlab sweep SWEEP.toml``: the experiment over a grid of settings, one tidy table out.

A sweep file::

    [grid]                       # every combination of these is one run of ``tweenlab experiment``
    models = ["default"]         # the embedded jeep, or model paths relative to this file
    angles = [30.0]              # degrees every wheel turns per key interval at spacing 1
    spacings = [1.0, 2.0, 3.0]   # key spacing: angle and step per key interval are multiplied by it
    inbetweens = [3]
    ends = ["explicit"]
    methods = ["linear", "catmull-rom", "bspline"]   # all measured within each run

    [render]                     # fixed for every run
    keys = 3
    step = 2.0
    width = 160
    height = 80
    shading = "none"

A sweep over a glTF model's own animations (``tweenlab experiment --model M --animation NAME``,
see ``tweenlab.animation_experiment``) gives ``animations`` and a key spacing instead of
angles/spacings/ends::

    [grid]
    models = ["walk.glb"]        # glTF files (.gltf/.glb), relative to this file
    animations = ["walk"]        # names or indices (as strings) of each model's animations
    keep_every = [1, 2, 3, 4]    # keep every K-th of the file's key times (the last always); or
    # keys = [3, 5, 9]           # N equally spaced keys over the animation (one of the two)
    inbetweens = [3]
    methods = ["linear", "catmull-rom", "pose"]

Its rows carry ``run, model, animation, keep_every, keys, inbetweens`` (the one spacing not used is
empty) and the per-frame fields without the wheel radius; the plot draws mean PSNR against
``keep_every`` (or ``keys``).  ``[render]`` takes ``pose_method`` for both kinds.

Outputs in the output folder: ``runs/RUN.json`` (one per grid point, written atomically as it
finishes: an interrupted sweep resumes by skipping the runs found there), ``table.csv`` and
``table.json`` (one row per run, method and in-between frame: the run's settings, then the
experiment's per-frame fields) and ``psnr_vs_spacing.png`` (mean PSNR against key spacing, one
line per method; needs matplotlib, skipped with a message otherwise).  Runs go to local worker
processes, or to a Dask scheduler (``--scheduler``, as ``tweenlab render``).
"""
from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

GRID_FIELDS = {"models", "angles", "spacings", "inbetweens", "ends", "methods", "animations", "keep_every", "keys"}
RENDER_FIELDS = {"keys", "step", "width", "height", "shading", "ssaa", "pose_method"}
RUN_FIELDS = ("run", "model", "angle", "spacing", "inbetweens", "ends")
ANIMATION_RUN_FIELDS = ("run", "model", "animation", "keep_every", "keys", "inbetweens")
#: Grid axes of the wheel experiment that a glTF animation sweep has no use for.
WHEEL_AXES = ("angles", "spacings", "ends")


class SweepError(ValueError):
    """A sweep file that cannot run: the message names the file and the field."""


@dataclass(frozen=True)
class SweepRun:
    """One grid point: the run's identity fields and the experiment settings that realise it."""

    run: str
    model: str
    angle: float
    spacing: float
    inbetweens: int
    ends: str
    settings: object
    #: glTF animation runs: the animation and the key spacing (``AnimationSettings``); None for the wheel experiment.
    animation: str | None = None
    keep_every: int | None = None
    keys: int | None = None

    @property
    def choice(self):
        from .animation_experiment import AnimationSettings

        return AnimationSettings(self.animation, self.keep_every, self.keys)


def load_sweep(path: str | Path) -> list[SweepRun]:
    """Read a sweep file and expand its grid into runs (each checked by ``ExperimentSettings.validate``)."""
    from .experiment import DEFAULT_METHODS, ExperimentError, ExperimentSettings

    path = Path(path)
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as error:
        raise SweepError(f"{path}: TOML syntax error: {error}") from None
    for name in document:
        if name not in ("grid", "render"):
            raise SweepError(f"{path}: {name}: unknown table; expected grid, render")
    grid, render = document.get("grid", {}), document.get("render", {})
    for table, allowed, label in ((grid, GRID_FIELDS, "grid"), (render, RENDER_FIELDS, "render")):
        for name in table:
            if name not in allowed:
                raise SweepError(f"{path}: {label}.{name}: unknown field; expected one of {', '.join(sorted(allowed))}")

    def axis(name, default):
        values = grid.get(name, default)
        if not isinstance(values, list) or not values:
            raise SweepError(f"{path}: grid.{name}: must be a non-empty array, got {values!r}")
        return values

    methods = tuple(axis("methods", list(DEFAULT_METHODS)))
    if "animations" in grid:
        return _animation_runs(path, grid, render, axis, methods)
    for name in ("keep_every", "keys"):
        if name in grid:
            raise SweepError(f"{path}: grid.{name}: a key spacing of a glTF animation; give grid.animations too "
                             "(the wheel experiment's spacing is grid.spacings)")
    models = axis("models", ["default"])
    runs = []
    for model, angle, spacing, inbetweens, ends in itertools.product(
            models, axis("angles", [30.0]), axis("spacings", [1.0]), axis("inbetweens", [3]), axis("ends", ["explicit"])):
        model_path = None
        if model != "default":
            model_path = Path(model) if Path(model).is_absolute() else path.parent / model
            if not model_path.is_file():
                raise SweepError(f"{path}: grid.models: no file at {model_path}")
            model_path = str(model_path)
        for name, value in (("angles", angle), ("spacings", spacing)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise SweepError(f"{path}: grid.{name}: {value!r} must be a finite number")
        if not spacing > 0:
            raise SweepError(f"{path}: grid.spacings: {spacing!r} must be positive")
        settings = ExperimentSettings(
            model=model_path, keys=int(render.get("keys", 3)), inbetweens=inbetweens, angle=float(angle) * spacing,
            step=float(render.get("step", 2.0)) * spacing, width=int(render.get("width", 160)),
            height=int(render.get("height", 80)), ssaa=int(render.get("ssaa", 1)),
            shading=render.get("shading", "none"), methods=methods, ends=ends,
            pose_method=render.get("pose_method", "catmull-rom"))
        try:
            settings.validate()
        except ExperimentError as error:
            raise SweepError(f"{path}: {error}") from None
        identity = json.dumps([model, angle, spacing, inbetweens, ends, settings.as_json()], sort_keys=True)
        run_id = hashlib.sha256(identity.encode()).hexdigest()[:12]
        runs.append(SweepRun(run_id, str(model), float(angle), float(spacing), int(inbetweens), str(ends), settings))
    return runs


def _animation_runs(path: Path, grid: dict, render: dict, axis, methods) -> list[SweepRun]:
    """models x animations x (keep_every | keys) x inbetweens, each checked before any run."""
    from raster.gltf import find_animation, load_gltf_scene

    from .animation_experiment import AnimationSettings
    from .experiment import ExperimentError, ExperimentSettings
    from .gltf_model import is_gltf

    for name in WHEEL_AXES:
        if name in grid:
            raise SweepError(f"{path}: grid.{name}: does not apply to glTF animations (their motion is the file's); "
                             "the key spacing is grid.keep_every or grid.keys")
    if "keep_every" in grid and "keys" in grid:
        raise SweepError(f"{path}: grid.keep_every and grid.keys: give one key spacing, not both")
    spacing_name = "keys" if "keys" in grid else "keep_every"
    spacings = axis(spacing_name, [1])
    for value in spacings:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SweepError(f"{path}: grid.{spacing_name}: {value!r} must be a whole number")
    animations = axis("animations", [])
    for value in animations:
        if not isinstance(value, str):
            raise SweepError(f"{path}: grid.animations: {value!r} must be a name or an index written as a string")
    runs = []
    for model in axis("models", []):
        if not isinstance(model, str) or not is_gltf(model):
            raise SweepError(f"{path}: grid.models: {model!r} must be a .gltf/.glb file when grid.animations is given")
        model_path = Path(model) if Path(model).is_absolute() else path.parent / model
        if not model_path.is_file():
            raise SweepError(f"{path}: grid.models: no file at {model_path}")
        scene = load_gltf_scene(model_path)
        for animation in animations:
            try:
                find_animation(scene, animation)
            except ValueError as error:
                raise SweepError(f"{path}: grid.animations: {error}") from None
        for animation, spacing, inbetweens in itertools.product(animations, spacings, axis("inbetweens", [3])):
            choice = AnimationSettings(animation, **{spacing_name: spacing})
            settings = ExperimentSettings(
                model=str(model_path), inbetweens=inbetweens, width=int(render.get("width", 160)),
                height=int(render.get("height", 80)), ssaa=int(render.get("ssaa", 1)),
                shading=render.get("shading", "none"), methods=methods, ends="extrapolate",
                pose_method=render.get("pose_method", "catmull-rom"))
            try:
                settings.validate()
                choice.validate()
            except ExperimentError as error:
                raise SweepError(f"{path}: {error}") from None
            identity = json.dumps([model, animation, choice.keep_every, choice.keys, inbetweens, settings.as_json()],
                                  sort_keys=True)
            run_id = hashlib.sha256(identity.encode()).hexdigest()[:12]
            runs.append(SweepRun(run_id, model, float("nan"), float("nan"), int(inbetweens), "extrapolate", settings,
                                 animation=animation, keep_every=choice.keep_every, keys=choice.keys))
    return runs


def run_rows(run: SweepRun) -> list[dict]:
    """Run one grid point's experiment: one row per method and in-between frame."""
    from .experiment import run_experiment
    from .experiment_measures import FRAME_FIELDS

    if run.animation is not None:
        from .animation_experiment import run_animation_experiment

        result = run_animation_experiment(run.settings, run.choice, progress=False)
        run_fields = ANIMATION_RUN_FIELDS
        frame_fields = [field for field in FRAME_FIELDS if field != "wheel_radius_change_pct"]  # no wheels
    else:
        result = run_experiment(run.settings, progress=False)
        run_fields, frame_fields = RUN_FIELDS, FRAME_FIELDS
    rows = []
    for name, method in result.methods.items():
        for frame in method.frames:
            row = {field: getattr(run, field) for field in run_fields}
            row["method"] = name
            row.update({field: frame[field] for field in frame_fields})
            rows.append(row)
    return rows


def _run_and_store(run: SweepRun, runs_dir: str) -> str:
    """Worker task: run and write ``runs/RUN.json`` atomically (so an interrupted sweep keeps it)."""
    from imaging import atomic_output

    from imaging.compare_report import json_safe

    rows = run_rows(run)
    target = Path(runs_dir) / f"{run.run}.json"
    with atomic_output(target) as temporary:  # infinite PSNR (an exact method) as "inf", NaN as null
        temporary.write_text(json.dumps(json_safe(rows), default=_json_value, allow_nan=False))
    return run.run


def _read_row(row: dict) -> dict:
    """A stored row with its measures as floats again ("inf" -> inf, null -> nan)."""
    from .experiment_measures import FRAME_FIELDS

    for field in FRAME_FIELDS[2:]:
        if field in row:
            value = row[field]
            row[field] = float("nan") if value is None else float(value)
    return row


def _json_value(value):
    return float(value) if hasattr(value, "__float__") else str(value)


def run_sweep(path: str | Path, out_dir: str | Path, workers: int = 2, scheduler: str | None = None,
              progress: bool = True) -> dict:
    """Run every grid point not already in ``out_dir/runs`` and write the table, JSON and plot."""
    import concurrent.futures
    import multiprocessing

    from tqdm import tqdm

    runs = load_sweep(path)
    out_dir = Path(out_dir)
    runs_dir = out_dir / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    pending = [run for run in runs if not (runs_dir / f"{run.run}.json").is_file()]
    bar = tqdm(total=len(runs), initial=len(runs) - len(pending), desc="sweep", unit="run", file=sys.stderr,
               disable=not progress)
    try:
        if scheduler is not None:
            from .distributed import connect, require_distributed

            distributed = require_distributed()
            with connect(scheduler, workers=workers) as session:
                futures = [session.client.submit(_run_and_store, run, str(runs_dir), pure=False) for run in pending]
                for future in distributed.as_completed(futures):
                    future.result()
                    bar.update(1)
        elif workers <= 1 or len(pending) <= 1:
            for run in pending:
                _run_and_store(run, str(runs_dir))
                bar.update(1)
        else:
            context = multiprocessing.get_context("spawn")
            with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
                futures = [pool.submit(_run_and_store, run, str(runs_dir)) for run in pending]
                for future in concurrent.futures.as_completed(futures):
                    future.result()
                    bar.update(1)
    finally:
        bar.close()
    rows = [_read_row(row) for run in runs for row in json.loads((runs_dir / f"{run.run}.json").read_text())]
    return write_tables(rows, out_dir) | {"runs": len(runs), "ran": len(pending)}


def write_tables(rows: list[dict], out_dir: Path) -> dict:
    """``table.csv``, ``table.json`` and (with matplotlib) ``psnr_vs_spacing.png``; returns their paths."""
    from imaging import atomic_output

    columns = list(rows[0]) if rows else list(RUN_FIELDS)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    paths = {"csv": out_dir / "table.csv", "json": out_dir / "table.json"}
    with atomic_output(paths["csv"]) as temporary:
        temporary.write_text(buffer.getvalue())
    with atomic_output(paths["json"]) as temporary:
        from imaging.compare_report import json_safe

        temporary.write_text(json.dumps(json_safe(rows), indent=1, allow_nan=False))
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("tweenlab sweep: matplotlib not installed: no psnr_vs_spacing.png (pip install matplotlib)", file=sys.stderr)
        return paths
    figure, axes = plt.subplots(figsize=(6, 4))
    x_field, x_label = "spacing", "key spacing (x angle and step per key interval)"
    if rows and "animation" in rows[0]:
        x_field = "keys" if rows[0]["keys"] is not None else "keep_every"
        x_label = "keys kept over the animation" if x_field == "keys" else "keep every K-th of the file's keys"
    for method in sorted({row["method"] for row in rows}):
        spacings = sorted({row[x_field] for row in rows if row["method"] == method})
        means = []
        for spacing in spacings:
            values = [row["psnr"] for row in rows if row["method"] == method and row[x_field] == spacing
                      and math.isfinite(row["psnr"])]
            means.append(sum(values) / len(values) if values else float("nan"))
        axes.plot(spacings, means, marker="o", label=method)
    axes.set_xlabel(x_label)
    axes.set_ylabel("mean PSNR of the in-betweens (dB)")
    axes.legend()
    figure.tight_layout()
    paths["plot"] = out_dir / "psnr_vs_spacing.png"
    with atomic_output(paths["plot"]) as temporary:
        figure.savefig(temporary)
    plt.close(figure)
    return paths
