"""``tweenlab render SPEC``: a keyframe file rendered to numbered PNGs and an animated GIF/APNG."""
from __future__ import annotations

from pathlib import Path


def register(subparsers) -> None:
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
    parser.add_argument("--interpolate", choices=("vertices", "pose"), default=None,
                        help="interpolate vertex positions (the seed) or the pose's numbers (default: the spec's, else vertices)")
    parser.add_argument("--ends", default=None, help="end condition: extrapolate, repeat or periodic (default: the spec's, else extrapolate)")
    parser.add_argument("--animation", choices=("gif", "apng"), default="gif", help="animated output format (default gif)")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default 2: both cores)")
    parser.add_argument("--resume", action="store_true", help="keep frames already in --out, render only the missing ones")
    parser.add_argument("--force", action="store_true", help="write into an existing non-empty folder, re-rendering everything")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(run=run)


def run(args) -> int:
    from ..sequence import SequenceError, render_sequence
    from ..spec import load_spec

    spec = load_spec(Path(args.spec))
    if args.jobs is not None and args.jobs < 1:
        raise SequenceError(f"--jobs {args.jobs}: must be at least 1")
    from . import compile_notice

    compile_notice()
    result = render_sequence(
        spec, args.out,
        method=args.method or spec.method or "catmull-rom",
        interpolate=args.interpolate or spec.interpolate or "vertices",
        ends=args.ends or spec.ends or "extrapolate",
        inbetweens=args.inbetweens, fps=args.fps, resume=args.resume, force=args.force,
        workers=args.jobs, animation=args.animation, progress=not args.quiet,
    )
    print(f"{len(result.frame_paths)} frames in {args.out}: rendered {result.rendered}, kept {result.skipped}; "
          f"animation {result.animation_path} ({result.animation_frames} frames stored)")
    return 0
