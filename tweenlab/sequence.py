"""Animated sequences: frame schedules, posing every frame, parallel rendering, numbered PNGs and GIF/APNG.

The pipeline of ``tweenlab render``::

    spec keys --(Track over vertices, or over pose parameters)--> verts_world per frame
    camera keys --(Track over eye and target)--> a Camera per frame
    frames --(2 worker processes, one Renderer each)--> frame_0000.png ...  --> animation.gif / .apng

Every file is written under a temporary name and renamed (``imaging.atomic_output``),
so an interrupted run leaves whole frames or none; ``resume`` then skips the
frames that exist.  Worker *processes*, not threads: the rasterizer's numba
kernels hold the GIL unless compiled with ``nogil=True``, and a process pool
needs nothing from them.  Each worker runs numba single-threaded, so two workers
use the two cores without oversubscribing them.
"""
from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from interp.ends import ENDS

from .motion import Pose, pose_mesh
from .workers import exit_with_parent

FRAME_PATTERN = "frame_{:04d}.png"
ANIMATION_FORMATS = {"gif": ("animation.gif", "GIF"), "apng": ("animation.apng", "PNG")}
INTERPOLATE = ("vertices", "pose")
#: The end conditions a spec can be rendered with: every one of ``interp.ENDS`` but ``explicit``, whose
#: phantom keys a spec file does not give.
RENDER_ENDS = tuple(name for name in ENDS if name != "explicit")
#: Most frames one rendered sequence may have (checked from the arithmetic, before any allocation), the
#: one frame limit of the project: ``tweenlab render`` (keyframe and glTF animation specs) and ``tweenlab
#: experiment`` (per method) import it, and ``--max-frames N`` raises it on both.  5000 frames = 3.5
#: minutes at 24 fps.
MAX_FRAMES = 5000


def check_frame_limit(count: float, max_frames: int, asked: str, error: type[ValueError] | None = None) -> None:
    """Refuse ``count`` frames (an int, or a float that may be inf) over ``max_frames``, in the one wording:
    what was ``asked``, how many frames it makes, the limit, what it is and how to raise it.  ``error``
    defaults to ``SequenceError``."""
    if count <= max_frames:  # an infinite or NaN count is refused too
        return
    if isinstance(count, int) and count < 10**12:
        shown = str(count)
    else:
        try:
            shown = f"{float(count):.4g}"
        except OverflowError:  # an int past float64
            shown = "more than 1.8e+308"
    what = "tweenlab.sequence.MAX_FRAMES" if max_frames == MAX_FRAMES else "--max-frames"
    raise (error or SequenceError)(
        f"{asked} make {shown} frames, over the limit of {max_frames} frames ({what}, the most frames one "
        "sequence may have; raise it with --max-frames)")


class SequenceError(ValueError):
    """A sequence request that cannot be rendered (bad frame rate, unsupported end condition, ...)."""


# --------------------------------------------------------------------------- schedule


@dataclass(frozen=True)
class Schedule:
    """Frame times (seconds, or key intervals), which frames are keys, and each frame's display duration (ms)."""

    times: np.ndarray
    is_key: np.ndarray
    durations_ms: np.ndarray

    def __len__(self) -> int:
        return int(self.times.shape[0])


def schedule(key_times: Sequence[float], inbetweens: int | None = None, fps: float | None = None,
             seconds_per_unit: float = 1.0, max_frames: int = MAX_FRAMES) -> Schedule:
    """Frame times for a keyed sequence.

    ``inbetweens = n``: the seed's schedule, every key plus ``n`` frames at
    ``t = t_i + (t_(i+1) - t_i) q / (n + 1)``, q = 1..n, in each interval
    (``interp.inbetween_times``).  ``fps = f``: frames at ``t_0 + k / f``
    up to the last key.  Exactly one of the two.  A frame is shown until the
    next one starts (``seconds_per_unit`` converts time units to seconds);
    the last frame for as long as the one before it.  More than ``max_frames`` frames is a
    ``SequenceError`` raised before anything is allocated (``_check_frame_count``).
    """
    key_times = np.asarray(key_times, dtype=np.float64)
    if (inbetweens is None) == (fps is None):
        raise SequenceError("give exactly one of inbetweens and fps")
    _check_frame_count(key_times, inbetweens, fps, seconds_per_unit, max_frames)
    if inbetweens is not None:
        if int(inbetweens) != inbetweens or inbetweens < 0:
            raise SequenceError(f"inbetweens={inbetweens!r} must be a whole number >= 0")
        import interp

        times, is_key = interp.inbetween_times(key_times, int(inbetweens), max_frames=max_frames)
        times = np.asarray(times, dtype=np.float64)
        is_key = np.asarray(is_key, dtype=bool)
    else:
        if not np.isfinite(fps) or fps <= 0:
            raise SequenceError(f"fps={fps!r} must be a positive number")
        span = (key_times[-1] - key_times[0]) * seconds_per_unit
        # The small allowance keeps the last key when the span is a whole number of frames.
        count = int(np.floor(span * fps + 1e-9)) + 1
        times = key_times[0] + np.arange(count) / (fps * seconds_per_unit)
        is_key = np.isclose(times[:, None], key_times[None, :], rtol=0, atol=1e-9 / fps).any(axis=1)
    if len(times) > 1:
        gaps = np.diff(times) * seconds_per_unit * 1000.0
        durations = np.append(gaps, gaps[-1])
    else:
        durations = np.array([1000.0 / (fps or 1.0)])
    return Schedule(times, is_key, durations)


def _check_frame_count(key_times: np.ndarray, inbetweens, fps, seconds_per_unit: float, max_frames: int) -> None:
    """Refuse a schedule of more than ``max_frames`` frames from its arithmetic alone (no array of that size)."""
    if inbetweens is not None:
        try:
            count = (len(key_times) - 1) * (int(inbetweens) + 1) + 1
        except (TypeError, ValueError, OverflowError):
            return  # schedule's own check names the bad value
        asked = f"{inbetweens} in-betweens between {len(key_times)} keys"
    else:
        try:
            fps_value = float(fps)
        except (TypeError, ValueError, OverflowError):
            return
        if not (np.isfinite(fps_value) and fps_value > 0) or len(key_times) < 1:
            return
        with np.errstate(all="ignore"):
            count = float((key_times[-1] - key_times[0]) * seconds_per_unit * fps_value) + 1
        asked = f"fps {fps_value:g} over {float(key_times[-1] - key_times[0]) * seconds_per_unit:g} s"
    check_frame_limit(count, max_frames, asked)


# --------------------------------------------------------------------------- animation files


def write_animation(frames: Sequence[np.ndarray], path: str | Path, durations_ms, loop: int = 0) -> int:
    """Write an animated GIF (``.gif``) or APNG (``.apng``/``.png``) atomically; return the frames stored.

    ``frames`` is a sequence (``len`` and indexing; e.g. ``LazyFrames`` over PNG files): the frames
    are read and written one at a time (``tweenlab.animation_writer``), so memory is a frame or
    two, whatever the length.  ``durations_ms`` is one number or one per frame.  GIF stores
    durations in hundredths of a second (rounded here to the nearest 10 ms) and at most 256
    colours (one palette for the whole animation, see ``_palette_image``); APNG keeps full colour
    and millisecond durations.  NB: a frame identical to the one before it is merged into that one
    (adding the durations), as Pillow does, so a still stretch of the animation stores fewer frames
    than it shows; the count returned says how many.
    """
    from imaging import atomic_output

    from .animation_writer import write_frames

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        image_format = "GIF"
    elif suffix in (".apng", ".png"):
        image_format = "PNG"
    else:
        raise SequenceError(f"{path}: animation must end in .gif, .apng or .png")
    count = len(frames)
    if not count:
        raise SequenceError(f"{path}: no frames to write")
    durations = np.broadcast_to(np.asarray(durations_ms, dtype=np.float64), (count,))
    if image_format == "GIF":
        durations = np.maximum(10.0, np.round(durations / 10.0) * 10.0)
    rgb = (np.ascontiguousarray(np.asarray(frames[index])[..., :3]).astype(np.uint8, copy=False) for index in range(count))
    palette = None
    if image_format == "GIF":
        palette = _palette_image(frames)
        rgb = (_quantize(frame, palette) for frame in rgb)
    with atomic_output(path) as temporary, open(temporary, "wb") as handle:
        return write_frames(handle, image_format, rgb, durations, palette_image=palette, loop=loop)


class LazyFrames:
    """The images of ``paths`` as a read-only sequence, each loaded when indexed (``imaging.load_image``)."""

    def __init__(self, paths: Sequence[Path]):
        self.paths = list(paths)

    def __len__(self) -> int:
        return len(self.paths)

    def __getitem__(self, index: int) -> np.ndarray:
        from imaging import load_image

        return load_image(self.paths[index])


def _palette_image(frames: Sequence[np.ndarray]):
    """One 256-colour palette (a Pillow P image) taken from up to four frames, for every frame.

    One palette for the whole animation keeps still regions still (no palette
    flicker) and is several times faster than Pillow's per-frame adaptive
    palette; frames are then quantised without dithering, which would add noise
    that differs from frame to frame.
    """
    from PIL import Image

    picks = list(range(0, len(frames), max(1, len(frames) // 4)))[:4]
    mosaic = np.concatenate([np.asarray(frames[index])[::2, ::2, :3].astype(np.uint8, copy=False) for index in picks], axis=0)
    return Image.fromarray(np.ascontiguousarray(mosaic)).quantize(colors=256, method=Image.Quantize.FASTOCTREE)


def _quantize(frame: np.ndarray, palette) -> np.ndarray:
    """(H, W) palette indices of an (H, W, 3) uint8 frame, nearest colours of ``palette``, no dithering."""
    from PIL import Image

    return np.asarray(Image.fromarray(frame).quantize(palette=palette, dither=Image.Dither.NONE))


def read_animation(path: str | Path) -> tuple[int, list[int]]:
    """(frame count, per-frame durations in ms) of a GIF or APNG, as a viewer would play it."""
    from PIL import Image, ImageSequence

    with Image.open(path) as image:
        durations = [int(frame.info.get("duration", 0)) for frame in ImageSequence.Iterator(image)]
    return len(durations), durations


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


# --------------------------------------------------------------------------- rendering


def _render_chunk(mesh, settings, chunk: list[tuple[int, np.ndarray, object, str]], threads: int | None) -> list[int]:
    """Render a few frames with one Renderer (built here: no state lives in the worker between tasks)."""
    from imaging import save_image
    from raster.render import Renderer

    if threads is not None:
        # Frames are parallel across processes: keep each process's numba to its share of the cores.
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    renderer = Renderer(mesh, settings)
    for index, verts_world, camera, path in chunk:
        normals = None
        if hasattr(camera, "light_direction"):  # a tweenlab.pose.FrameView: this frame's light and normals
            renderer.settings, normals, camera = camera.settings(settings), camera.part_normal_matrices, camera.camera
        save_image(renderer.render(verts_world, camera, part_normal_matrices=normals).color, path)
    return [index for index, *_ in chunk]


def render_frames(mesh, settings, jobs: list[tuple[int, np.ndarray, object, Path]], workers: int = 2,
                  progress: bool = True, description: str = "frames") -> None:
    """Render ``(index, verts_world, camera, path)`` jobs to PNG files, in ``workers`` processes.

    The jobs go out in small chunks (one ``Renderer`` per chunk, so its texture
    preparation is amortised over a few frames) to a pool of ``workers``
    spawned processes; ``workers <= 1`` (or a single chunk) renders in this
    process.  Files appear atomically; on an interruption the pending chunks are
    cancelled and no partial file stays.
    """
    from tqdm import tqdm

    jobs = [(index, verts, camera, str(path)) for index, verts, camera, path in jobs]
    chunk_size = max(1, min(8, -(-len(jobs) // (max(workers, 1) * 4))))
    chunks = [jobs[start:start + chunk_size] for start in range(0, len(jobs), chunk_size)]
    bar = tqdm(total=len(jobs), desc=description, unit="frame", file=sys.stderr, disable=not progress)
    try:
        if workers <= 1 or len(chunks) <= 1:
            for chunk in chunks:
                _render_chunk(mesh, settings, chunk, None)
                bar.update(len(chunk))
            return
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                                    initializer=exit_with_parent, initargs=(os.getpid(),)) as pool:
            futures = [pool.submit(_render_chunk, mesh, settings, chunk, 1) for chunk in chunks]
            try:
                for future in concurrent.futures.as_completed(futures):
                    bar.update(len(future.result()))
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    finally:
        bar.close()


def default_workers() -> int:
    """Two workers on this 2-core machine; never more than the cores there are."""
    return max(1, min(2, os.cpu_count() or 1))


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
RENDER_OUTPUTS = ("frame_*.png", "animation.gif", "animation.apng")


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
