"""``tweenlab render SPEC`` for a glTF model's own animation: a spec with ``animation = "NAME"``.

    model = "walker.glb"       # a .gltf/.glb, relative to this file
    animation = "walk"         # its name, or its index as a string
    fps = 24                   # frames per second (``--fps`` overrides)
    start = 0.0                # optional time range (seconds; default the animation's)
    end = 1.2
    width = 784
    height = 364
    shading = "none"
    ssaa = 1
    background = [0, 0, 0]
    camera = "gltf:Camera"     # optional: a camera in the file, or a table {eye, target, up, fov, near, far}

Frames are the file's animation evaluated at ``start + k / fps`` up to ``end`` (nothing is
interpolated by us: the samplers are).  Textures are sampled with the file's filter and wrap
(``GltfScene.sampler_modes``).  Without a camera, one fixed camera frames the
animation's bounding box over its whole range.  Such a spec has no ``[[keys]]``.
The output folder is claimed as ``render_sequence`` claims it (``tweenlab.outputs``: a lock and a
manifest of what decides the frames -- the spec's fields, the model file's digest, the animation,
the times, size, shading, camera); ``--resume`` keeps only frames that decode at the right size and
only when that record equals the manifest's; ``--force`` removes only the files a render writes.
``--scheduler``, ``--video``/``--crf``, ``--html``, ``--jobs``, ``--max-frames`` and ``--asset-path``
behave as for an ordinary spec.
``render_animation_spec`` is the hook ``tweenlab render`` calls first; it returns None for every
other spec, which then goes to ``tweenlab.spec`` as before.
"""
from __future__ import annotations

import math
import sys
import tomllib
from pathlib import Path

import numpy as np

from .frame_schedule import MAX_FRAMES, check_frame_limit  # the one frame limit (``--max-frames`` raises it)
from .spec import MAX_SIDE, spec_number

FIELDS = {"model", "animation", "fps", "start", "end", "width", "height", "shading", "ssaa", "background", "camera",
          "title"}
CAMERA_FIELDS = {"eye", "target", "up", "fov", "near", "far"}


class AnimationSpecError(ValueError):
    """A glTF animation spec that cannot be rendered: the message names the file and the field."""


def _number(source, document, name, default, low=None):
    """A finite number within ``raster.camera.COORDINATE_LIMIT`` (``tweenlab.spec.spec_number``), at least ``low``."""
    value = document.get(name, default)
    if value is None:
        return None
    number = spec_number(value, name, source, AnimationSpecError)
    if low is not None and number < low:
        raise AnimationSpecError(f"{source}: {name}: {value!r} must be a finite number >= {low}")
    return number


def _triple(source, value, name):
    """Three numbers, each held to ``spec_number``'s limit and named by its index (``camera.eye[0]``)."""
    if not isinstance(value, list) or len(value) != 3:
        raise AnimationSpecError(f"{source}: {name}: {value!r} must be three finite numbers")
    return tuple(spec_number(item, f"{name}[{index}]", source, AnimationSpecError) for index, item in enumerate(value))


def render_animation_spec(args):
    """Render ``args.spec`` when it names a glTF animation; None when it is an ordinary keyframe spec."""
    from imaging.io import read_regular_file

    from .spec import MAX_SPEC_BYTES, SpecError

    source = Path(args.spec)
    try:  # a regular file under the cap, read without blocking (a FIFO as the spec must not hang here)
        document = tomllib.loads(read_regular_file(source, MAX_SPEC_BYTES, "keyframe file", error=SpecError).decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError, OSError, SpecError):
        return None  # tweenlab.spec reports these in its own words
    if "animation" not in document:
        return None
    return _render(source, document, args)


def _render(source: Path, document: dict, args) -> int:
    from raster.camera import Camera, default_camera
    from raster.gltf import find_animation, load_gltf_scene, pose_at, scene_camera

    from .gltf_model import CAMERA_PREFIX, is_gltf
    from .animation_files import ANIMATION_FORMATS, FRAME_PATTERN, LazyFrames, write_animation
    from .frame_schedule import Schedule, SequenceError
    from .render_pool import default_workers, render_frames
    from .sequence import RENDER_OUTPUTS, SequenceResult, render_settings
    from .outputs import claim_output_dir, keep_verified_frames

    unknown = sorted(set(document) - FIELDS)
    if unknown:
        raise AnimationSpecError(f"{source}: {unknown[0]}: unknown field for a glTF animation spec; known: {', '.join(sorted(FIELDS))}")
    model = document.get("model")
    if not isinstance(model, str) or not is_gltf(model):
        raise AnimationSpecError(f"{source}: model: {model!r} must name a .gltf/.glb file when animation is given")
    model_path = Path(model).expanduser()
    if not model_path.is_absolute():
        model_path = source.parent / model_path
    which = document["animation"]
    if not isinstance(which, (str, int)) or isinstance(which, bool):
        raise AnimationSpecError(f"{source}: animation: {which!r} must be a name or an index")
    if getattr(args, "inbetweens", None) is not None or getattr(args, "method", None) or getattr(args, "interpolate", None):
        raise AnimationSpecError(f"{source}: animation: the file's own samplers give every frame; "
                                 "--inbetweens/--method/--interpolate do not apply (use --fps)")
    fps = args.fps if getattr(args, "fps", None) is not None else _number(source, document, "fps", 24.0, low=1e-6)
    if not (math.isfinite(fps) and fps > 0):
        raise AnimationSpecError(f"--fps {fps!r}: must be a positive number")
    width, height = (int(_number(source, document, name, default, low=1)) for name, default in (("width", 784), ("height", 364)))
    if width > MAX_SIDE or height > MAX_SIDE:
        raise AnimationSpecError(f"{source}: width/height: {width}x{height} is over {MAX_SIDE}")
    shading = document.get("shading", "none")
    ssaa = int(_number(source, document, "ssaa", 1, low=1))
    background = document.get("background")
    if background is not None:
        background = tuple(int(v) for v in _triple(source, background, "background"))

    if getattr(args, "jobs", None) is not None and args.jobs < 1:
        raise SequenceError(f"--jobs {args.jobs}: must be at least 1")
    from .video import video_request

    video = video_request(getattr(args, "video", None), getattr(args, "crf", None), args.out)  # before any frame
    scheduler = getattr(args, "scheduler", None)
    if scheduler is not None:
        from .distributed import check_scheduler, require_distributed

        check_scheduler(scheduler)
        require_distributed()
    asset_paths = tuple(getattr(args, "asset_path", ()) or ())
    scene = load_gltf_scene(model_path, asset_paths)
    animation = find_animation(scene, which)
    start = _number(source, document, "start", animation.start)
    end = _number(source, document, "end", animation.end)
    if not end >= start:
        raise AnimationSpecError(f"{source}: end: {end} is before start {start}")
    max_frames = MAX_FRAMES if getattr(args, "max_frames", None) is None else args.max_frames
    if max_frames < 1:
        raise SequenceError(f"--max-frames {max_frames}: must be at least 1")
    span_frames = (end - start) * fps  # a Python float: inf on overflow, no warning
    frames_float = math.floor(span_frames + 1e-9) + 1 if math.isfinite(span_frames) else math.inf  # int if finite
    check_frame_limit(frames_float, max_frames, f"{source}: fps {fps:g} from {start:g} to {end:g} s", AnimationSpecError)
    count = int(frames_float)
    times = start + np.arange(count) / fps
    frames_world = [pose_at(scene, animation, float(t)) for t in times]
    sweep = np.concatenate([pose_at(scene, animation, float(t)) for t in np.linspace(start, end, 17)] + frames_world[:1])
    aspect = width / height
    camera_value = document.get("camera")
    if camera_value is None:
        camera = default_camera(sweep, aspect)
    elif isinstance(camera_value, str) and camera_value.startswith(CAMERA_PREFIX):
        camera = scene_camera(scene, camera_value[len(CAMERA_PREFIX):], points_world=sweep)
    elif isinstance(camera_value, dict):
        unknown = sorted(set(camera_value) - CAMERA_FIELDS)
        if unknown:
            raise AnimationSpecError(f"{source}: camera.{unknown[0]}: unknown field; known: {', '.join(sorted(CAMERA_FIELDS))}")
        base = default_camera(sweep, aspect)
        camera = Camera(
            eye=_triple(source, camera_value["eye"], "camera.eye") if "eye" in camera_value else base.eye,
            target=_triple(source, camera_value["target"], "camera.target") if "target" in camera_value else base.target,
            up=_triple(source, camera_value["up"], "camera.up") if "up" in camera_value else base.up,
            fov_y_deg=_number(source, camera_value, "fov", base.fov_y_deg, low=1e-3),
            near=_number(source, camera_value, "near", base.near, low=0), far=_number(source, camera_value, "far", base.far, low=0))
    else:
        raise AnimationSpecError(f"{source}: camera: {camera_value!r} must be 'gltf:NAME' or a table with eye, target, ...")
    settings = render_settings(width, height, shading, ssaa, background)
    if scene.sampler_modes is not None:  # the file's own texture filter and wrap (the first textured material's)
        import dataclasses

        settings = dataclasses.replace(settings, texture_filter=scene.sampler_modes[0], texture_wrap=scene.sampler_modes[1])
    record = _render_record(source, document, model_path, animation.name, fps, start, end, count, settings, camera,
                            asset_paths)
    claim = claim_output_dir(args.out, "render", record, force=args.force, resume=args.resume,
                             own_patterns=RENDER_OUTPUTS)
    try:
        out_dir = claim.path
        paths = [out_dir / FRAME_PATTERN.format(index) for index in range(count)]
        kept = keep_verified_frames(paths, (width, height)) if args.resume else set()
        jobs = [(index, verts, camera, path) for index, (verts, path) in enumerate(zip(frames_world, paths))
                if index not in kept]
        workers = default_workers() if args.jobs is None else args.jobs
        description = f"render {animation.name}"
        if jobs:  # every check has passed: now say that numba will compile, if it will
            from .commands import compile_notice

            compile_notice()
        else:
            from .cli import start_collecting

            start_collecting()  # (nothing to render)
        if scheduler is not None:
            from .distributed import render_frames_dask

            render_frames_dask(scene.mesh, settings, jobs, scheduler, progress=not args.quiet, description=description,
                               workers=workers)
        else:
            render_frames(scene.mesh, settings, jobs, workers=workers, progress=not args.quiet, description=description)
        name, _ = ANIMATION_FORMATS[args.animation]
        durations = np.full(count, 1000.0 / fps)
        stored = write_animation(LazyFrames(paths), out_dir / name, durations)
        result = SequenceResult(paths, len(jobs), count - len(jobs), out_dir / name,
                                Schedule(times, np.zeros(count, bool), durations), stored)
        if getattr(args, "html", False) or getattr(args, "html_inline", False):
            from types import SimpleNamespace

            from .html import write_render_page

            shown = SimpleNamespace(source=source, title=document.get("title"), width=width, height=height, keys=())
            write_render_page(out_dir, result, shown, inline=args.html_inline,
                              settings={"animation": f"{model_path.name}: {animation.name}", "fps": f"{fps:g}"})
        if video is not None:
            from .video import write_video

            video_path, crf, codec = video
            writer = write_video(paths, video_path, fps, crf=crf, codec=codec)
    except BaseException:
        claim.abandon()
        raise
    claim.finish()
    print(f"{count} frames of {model_path.name} animation {animation.name!r} ({start:g} .. {end:g} s at {fps:g} fps) in "
          f"{args.out}: rendered {len(jobs)}, kept {count - len(jobs)}; animation {out_dir / name} ({stored} frames stored)")
    if video is not None:
        if writer.padding_note:
            print(f"tweenlab render: {writer.padding_note}", file=sys.stderr)
        print(f"video {video_path}: {writer.frames} frames at {fps:g} fps ({writer.codec}, crf {crf})")
    return 0




def _render_record(source: Path, document: dict, model_path: Path, animation: str, fps: float, start: float, end: float,
                   count: int, settings, camera, asset_paths) -> dict:
    """What decides this render's frames, for the folder's manifest (``--resume`` refuses when it differs):
    the spec's fields, the model file's digest, the animation, the frame times, the render settings, the camera."""
    import hashlib
    import json

    digest = hashlib.sha256()
    with open(model_path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return {"spec": str(source), "spec_digest": hashlib.sha256(json.dumps(document, sort_keys=True, default=str)
                                                               .encode()).hexdigest(),
            "model": str(model_path), "model_digest": digest.hexdigest(), "animation": animation, "fps": fps,
            "start": start, "end": end, "frames": count, "size": [settings.width, settings.height],
            "shading": settings.shading, "ssaa": settings.ssaa, "background": [int(v) for v in settings.background],
            "texture": [settings.texture_filter, settings.texture_wrap],
            "camera": camera.describe(), "asset_paths": [str(folder) for folder in asset_paths]}
