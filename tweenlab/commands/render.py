"""``tweenlab render SPEC``: a keyframe file rendered to numbered PNGs and an animated GIF/APNG."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np


def register(subparsers) -> None:
    from ..animation_files import ANIMATION_FORMATS
    from ..frame_schedule import MAX_FRAMES
    from ..sequence import INTERPOLATE, RENDER_ENDS
    from ..video import DEFAULT_CRF, MAX_CRF

    parser = subparsers.add_parser(
        "render",
        help="render a keyframe file (TOML) to numbered PNGs and an animated GIF/APNG",
        description=(
            "Interpolate the keys of a TOML keyframe file (model, camera, frame rate, size, keys with time, "
            "translation and per-part rotations; see examples/) and render every frame on both cores."
        ),
    )
    parser.add_argument("spec", help="keyframe file (.toml)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--method", default=None, help="interpolation method (default: the spec's, else catmull-rom)")
    timing = parser.add_mutually_exclusive_group()
    timing.add_argument("--inbetweens", type=int, help="n in-betweens per key interval (the seed's t = q/(n+1))")
    timing.add_argument("--fps", type=float, help="frames per second (default: the spec's fps)")
    parser.add_argument("--interpolate", choices=INTERPOLATE, default=None,
                        help="interpolate vertex positions (the seed) or the pose's numbers (default: the spec's, else vertices)")
    parser.add_argument("--ends", default=None, help=f"end condition: {', '.join(RENDER_ENDS)} (default: the spec's, else extrapolate)")
    parser.add_argument("--animation", choices=tuple(ANIMATION_FORMATS), default="gif", help="animated output format (default gif)")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default 2: both cores; with --scheduler local, the LocalCluster's workers)")
    parser.add_argument("--resume", action="store_true",
                        help="keep frames already in --out (each checked), render only the missing ones; refused when the "
                             "settings differ from the folder's manifest")
    parser.add_argument("--force", action="store_true", help="write into an existing non-empty folder, re-rendering everything")
    parser.add_argument("--html", action="store_true",
                        help="also write OUT/report.html: the sequence as a player, and the spec that made it")
    parser.add_argument("--html-inline", action="store_true", help="as --html, the frames embedded as data URIs")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--scheduler", default=None,
                        help="render on Dask: tcp://HOST:8786 (an existing scheduler) or local (a 2-worker LocalCluster); "
                             "needs the [distributed] extra (default: local worker processes)")
    parser.add_argument("--video", default=None,
                        help="also write a video: out.mp4 / out.mkv (H.264 yuv420p) or out.webm (VP9); needs the [video] extra")
    parser.add_argument("--crf", type=int, default=None, help=f"video quality: 0 (lossless) .. {MAX_CRF}, default {DEFAULT_CRF} (or the spec's)")
    parser.add_argument("--asset-path", action="append", default=[], metavar="DIR",
                        help="a folder the model's textures and material libraries may come from besides its own (repeatable)")
    parser.add_argument("--max-frames", type=int, default=None, metavar="N",
                        help=f"refuse schedules of more than N frames (default tweenlab.frame_schedule.MAX_FRAMES = {MAX_FRAMES})")
    parser.set_defaults(run=run, compiles=True)  # its start ends where it compiles: cli.start_collecting


def run(args) -> int:
    from ..gltf_render import render_animation_spec
    from ..frame_schedule import MAX_FRAMES, SequenceError
    from ..sequence import render_sequence
    from ..spec import load_spec

    if (done := render_animation_spec(args)) is not None:  # a spec naming a glTF model's animation (issue 11)
        return done
    spec = load_spec(Path(args.spec))
    if args.max_frames is not None and args.max_frames < 1:
        raise SequenceError(f"--max-frames {args.max_frames}: must be at least 1")
    if args.jobs is not None and args.jobs < 1:
        raise SequenceError(f"--jobs {args.jobs}: must be at least 1")
    from ..video import video_request

    video = video_request(args.video, args.crf, args.out, spec.animation.video)  # before any frame is rendered
    if args.scheduler is not None:
        from ..distributed import check_scheduler, require_distributed

        check_scheduler(args.scheduler)
        require_distributed()
    from . import compile_notice

    # the command line's choice, else the spec's, else the default; the same three go to the HTML page
    settings = {"method": args.method or spec.method or "catmull-rom",
                "interpolate": args.interpolate or spec.interpolate or "vertices",
                "ends": args.ends or spec.ends or "extrapolate"}
    result = render_sequence(
        spec, args.out, **settings,
        inbetweens=args.inbetweens, fps=args.fps, resume=args.resume, force=args.force,
        workers=args.jobs, animation=args.animation, progress=not args.quiet, scheduler=args.scheduler,
        asset_paths=tuple(args.asset_path), max_frames=MAX_FRAMES if args.max_frames is None else args.max_frames,
        announce=compile_notice,  # after every check: a refused command prints its one line only
    )
    from ..cli import start_collecting

    start_collecting()  # (where every frame was there already, nothing compiled)
    if args.html or args.html_inline:
        from ..html import write_render_page

        write_render_page(args.out, result, spec, inline=args.html_inline, settings=settings)
    print(f"{len(result.frame_paths)} frames in {args.out}: rendered {result.rendered}, kept {result.skipped}; "
          f"animation {result.animation_path} ({result.animation_frames} frames stored)")
    if video is not None:
        from ..video import write_video

        path, crf, codec = video
        if args.fps:
            fps = args.fps
        elif args.inbetweens is None and spec.inbetweens is None:
            fps = spec.fps
        else:  # in-betweens: the frames' own spacing (uniform when the keys are)
            fps = 1000.0 / float(np.median(result.schedule.durations_ms))
        writer = write_video(result.frame_paths, path, fps, crf=crf, codec=codec)
        if writer.padding_note:
            print(f"tweenlab render: {writer.padding_note}", file=sys.stderr)
        print(f"video {path}: {writer.frames} frames at {fps:g} fps ({writer.codec}, crf {crf})")
    return 0
