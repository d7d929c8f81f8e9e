"""``tweenlab render`` of a keyframe spec: check everything, pose every frame, claim the folder, render, animate.

The pipeline::

    spec keys --(Track over vertices, or over pose parameters)--> verts_world per frame
    camera keys --(Track over eye and target)--> a Camera per frame
    frames --(2 worker processes, one Renderer each)--> frame_0000.png ...  --> animation.gif / .apng

The stages live in their own modules: the frame times in ``tweenlab.frame_schedule``, the worker
processes in ``tweenlab.render_pool``, the frame files and the GIF/APNG in
``tweenlab.animation_files``, the output folder's lock and manifest in ``tweenlab.outputs``.  Here:
the spec's keys and camera as tracks (``spec_poses``, ``key_tracks_*``, ``spec_cameras``), the
checks, and ``render_sequence`` that runs them in order.  Every file is written under a temporary
name and renamed, so an interrupted run leaves whole frames or none; ``resume`` then keeps the
frames that exist.  ``load_mesh`` and ``render_settings`` are how every command gets a model and
``RenderSettings`` from a few fields.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from interp.ends import ENDS

from .animation_files import ANIMATION_FORMATS, FRAME_GLOB, FRAME_PATTERN, LazyFrames, write_animation
from .frame_schedule import MAX_FRAMES, Schedule, SequenceError, schedule
from .motion import Pose, pose_mesh
from .render_pool import default_workers, render_frames

INTERPOLATE = ("vertices", "pose")
#: The end conditions a spec can be rendered with: every one of ``interp.ENDS`` but ``explicit``, whose
#: phantom keys a spec file does not give.
RENDER_ENDS = tuple(name for name in ENDS if name != "explicit")


# --------------------------------------------------------------------------- posing


def key_tracks_vertices(mesh, poses: Sequence[Pose], key_times, method: str, ends: str):
    """A ``Track`` over whole posed meshes ``(K, V, 3)``: the seed's vertex interpolation.

    No ``explicit`` phantoms here: a spec gives no poses beyond its keys (``render`` refuses that end rule).
    """
    import interp

    key_verts = np.stack([pose_mesh(mesh, pose) for pose in poses])
    return interp.Track(np.asarray(key_times, float), key_verts, method=method, ends=ends)


def key_tracks_pose(poses: Sequence[Pose], key_times, part_names, method: str, ends: str):
    """A ``Track`` over pose parameter vectors ``(K, 3 + P)``: translation and each part's angle."""
    import interp

    key_params = np.stack([pose.parameters(part_names) for pose in poses])
    return interp.Track(np.asarray(key_times, float), key_params, method=method, ends=ends)


def frame_vertices(mesh, track, time: float, interpolate: str, part_names) -> np.ndarray:
    """World-space vertices of one frame from a vertex track or a pose track."""
    value = np.asarray(track(np.array([time], dtype=np.float64)))[0]
    if interpolate == "vertices":
        return value
    return pose_mesh(mesh, Pose.from_parameters(value, part_names))


# --------------------------------------------------------------------------- tweenlab render


@dataclass
class SequenceResult:
    """What ``render_sequence`` did: frame paths, how many it rendered (the rest existed), the animation."""

    frame_paths: list[Path]
    rendered: int
    skipped: int
    animation_path: Path
    schedule: Schedule
    animation_frames: int


def spec_poses(spec) -> list[Pose]:
    """One ``Pose`` per key of a ``SequenceSpec``."""
    return [Pose(key.translation, dict(key.rotations)) for key in spec.keys]


def spec_cameras(spec, times: np.ndarray, method: str, ends: str, points_world: np.ndarray, aspect: float) -> list:
    """A camera per frame time: the spec's fixed camera, its keyed camera (eye and target tracked with
    ``method``/``ends``, clamped outside the camera keys), or one framing ``points_world``."""
    import interp
    from raster.camera import Camera, default_camera

    camera_spec = spec.camera
    if camera_spec is None:
        return [default_camera(points_world, aspect)] * len(times)
    fov = camera_spec.fov

    def make(eye, target) -> Camera:
        near, far = camera_limits(camera_spec, points_world, eye)
        return Camera(tuple(map(float, eye)), tuple(map(float, target)), camera_spec.up, fov, near, far)

    if not camera_spec.keys:
        return [make(camera_spec.eye, camera_spec.target)] * len(times)
    if len(camera_spec.keys) == 1:
        only = camera_spec.keys[0]
        return [make(only.eye, only.target)] * len(times)
    key_times = np.array([key.time for key in camera_spec.keys])
    values = np.array([[*key.eye, *key.target] for key in camera_spec.keys])
    track = interp.Track(key_times, values, method=method, ends=ends)
    clamped = np.clip(times, key_times[0], key_times[-1])
    sampled = np.asarray(track(clamped))
    return [make(row[:3], row[3:]) for row in sampled]


def camera_limits(camera_spec, points_world: np.ndarray, eye) -> tuple[float, float]:
    """near/far from the spec, or bracketing the model's bounding sphere (10 % margin) from ``eye``."""
    low, high = points_world.min(axis=0), points_world.max(axis=0)
    centre = (low + high) / 2.0
    radius = float(np.linalg.norm(high - low)) / 2.0 * 1.1
    distance = float(np.linalg.norm(centre - np.asarray(eye, float)))
    near = camera_spec.near or max(distance - radius, distance * 1e-3, 1e-3)
    far = camera_spec.far or max(distance + radius, near * 2.0)
    return near, far


def render_sequence(spec, out_dir: str | Path, method: str = "catmull-rom", interpolate: str = "vertices",
                    ends: str = "extrapolate", inbetweens: int | None = None, fps: float | None = None,
                    resume: bool = False, force: bool = False, workers: int | None = None,
                    animation: str = "gif", progress: bool = True, scheduler: str | None = None,
                    asset_paths: Sequence = (), max_frames: int = MAX_FRAMES,
                    announce: Callable[[], object] | None = None) -> SequenceResult:
    """Render a ``SequenceSpec`` to ``out_dir/frame_NNNN.png`` and ``out_dir/animation.gif`` (or ``.apng``).

    Everything that can fail on bad input (the model, its parts, the method, the
    ends, the camera) is checked before the first file is written.  The folder is claimed
    first (``tweenlab.outputs``: a lock, a manifest of the settings); ``resume`` keeps only
    frames that decode at the right size, and only when the settings equal the manifest's.
    ``scheduler`` (``local`` or ``tcp://HOST:PORT``) renders on a Dask cluster
    (``tweenlab.distributed``) instead of the local worker processes.  ``announce`` is called
    once every check has passed, just before the first frame is rendered (the command line's
    cold-compile notice), and not at all when every frame is kept.
    """
    import interp

    from .spec import check_model_parts

    if interpolate not in INTERPOLATE:
        raise SequenceError(f"--interpolate {interpolate!r}: expected one of {', '.join(INTERPOLATE)}")
    if method not in interp.METHODS and interp.kernels.registered_kernel(method) is None:
        raise SequenceError(f"--method {method!r}: unknown; known: {', '.join(interp.METHODS)}, "
                            "a name given to interp.register_kernel, or module:attribute")
    if ends not in interp.ENDS:
        raise SequenceError(f"--ends {ends!r}: unknown; known: {', '.join(interp.ENDS)}")
    if ends == "explicit":
        raise SequenceError("--ends explicit needs auxiliary keys outside the sequence, which a spec file does not "
                            f"give; use {', '.join(RENDER_ENDS)}")
    if animation not in ANIMATION_FORMATS:
        raise SequenceError(f"--animation {animation!r}: expected one of {', '.join(ANIMATION_FORMATS)}")
    if inbetweens is None and fps is None:
        inbetweens = spec.inbetweens
        fps = None if inbetweens is not None else spec.fps
    mesh = load_mesh(spec.model, asset_paths)
    check_model_parts(spec, mesh)
    frames = schedule(spec.key_times, inbetweens=inbetweens, fps=fps, max_frames=max_frames)
    if spec.animation.loop:
        from .pose import loop_frames

        frames = loop_frames(frames)
    from .pose import animate

    animation_inputs = animate(spec, mesh, frames.times, method, ends, interpolate, spec.width / spec.height)
    settings = render_settings(spec.width, spec.height, spec.shading, spec.ssaa, spec.background)
    _check_frame_budget(spec.width, spec.height, spec.ssaa)
    from .outputs import claim_output_dir, keep_verified_frames

    record = _render_record(spec, method, interpolate, ends, inbetweens, fps, asset_paths, len(frames))
    claim = claim_output_dir(out_dir, "render", record, force=force, resume=resume, own_patterns=RENDER_OUTPUTS)
    try:
        out_dir = claim.path
        paths = [out_dir / FRAME_PATTERN.format(index) for index in range(len(frames))]
        kept = keep_verified_frames(paths, (spec.width, spec.height)) if resume else set()
        jobs = []
        for index, (time, path) in enumerate(zip(frames.times, paths)):
            if index in kept:
                continue
            jobs.append((index, animation_inputs.verts_world(float(time)), animation_inputs.view(index, float(time)), path))
        worker_count = default_workers() if workers is None else workers
        if jobs and announce is not None:
            announce()
        if scheduler is not None:
            from .distributed import render_frames_dask

            render_frames_dask(mesh, settings, jobs, scheduler, progress=progress, description=f"render {method}",
                               workers=worker_count)
        else:
            render_frames(mesh, settings, jobs, workers=worker_count, progress=progress, description=f"render {method}")
        name, _ = ANIMATION_FORMATS[animation]
        animation_path = out_dir / name
        stored = write_animation(LazyFrames(paths), animation_path, frames.durations_ms)
    except BaseException:
        claim.abandon()
        raise
    claim.finish()
    return SequenceResult(paths, len(jobs), len(paths) - len(jobs), animation_path, frames, stored)


def _check_frame_budget(width: int, height: int, ssaa: int) -> None:
    """Refuse frames over imaging's pixel budget (``imaging.io.ImageBudget``, $TWEENLAB_MAX_IMAGE_PIXELS)."""
    from imaging import ImageError
    from imaging.io import ImageBudget

    try:
        ImageBudget.default().check(width * ssaa, height * ssaa, "RGBA", "width x height x ssaa")
    except ImageError as error:
        raise SequenceError(str(error)) from None


#: The files ``render_sequence`` writes (globs in its folder): what ``--force`` may remove.
RENDER_OUTPUTS = (FRAME_GLOB, *(name for name, _ in ANIMATION_FORMATS.values()))


def _render_record(spec, method, interpolate, ends, inbetweens, fps, asset_paths, frame_count) -> dict:
    """The settings that decide a render's frames, for its folder's manifest (``--resume`` compares them)."""
    import hashlib

    # The parsed spec (keys, camera, size, shading...) as text: a changed key changes the digest.
    spec_digest = hashlib.sha256(repr(spec).encode("utf-8")).hexdigest()
    return {"spec": str(getattr(spec, "source", "")), "spec_digest": spec_digest,
            "model": None if spec.model is None else str(spec.model), "method": method, "interpolate": interpolate,
            "ends": ends, "inbetweens": inbetweens, "fps": fps, "frames": frame_count,
            "size": [spec.width, spec.height], "asset_paths": [str(folder) for folder in asset_paths]}


def load_mesh(model: str | Path | None, asset_paths: Sequence = ()):
    """The embedded jeep (``None``) or a model file (``raster.loaders.load_model``; its references
    resolve in its folder or ``asset_paths``)."""
    if model is None:
        from raster.jeep import load_default_jeep

        return load_default_jeep()
    from raster.loaders import load_model

    return load_model(Path(model), asset_paths)


def render_settings(width: int, height: int, shading: str = "none", ssaa: int = 1, background=None):
    """``raster.render.RenderSettings`` from the few fields a sequence sets."""
    from raster.render import RenderSettings

    options = dict(width=int(width), height=int(height), shading=shading, ssaa=int(ssaa))
    if background is not None:
        options["background"] = tuple(background)
    return RenderSettings(**options)
