"""``tweenlab experiment``: the seed's study (its Table 1) reproduced, measured and explained."""
from __future__ import annotations

from pathlib import Path

DEFAULT_OUT = "tweenlab-experiment"


def _check_frame_budget(settings) -> None:
    """Refuse frames over imaging's pixel budget (``imaging.io.ImageBudget``, $TWEENLAB_MAX_IMAGE_PIXELS)
    before the work: 8192 x 8192 at ssaa 8 would be 4 G pixels a frame."""
    from imaging.io import ImageBudget

    from ..experiment import ExperimentError

    try:
        ImageBudget.default().check(settings.width * settings.ssaa, settings.height * settings.ssaa, "RGBA",
                                    "--width/--height/--ssaa")
    except ValueError as error:
        raise ExperimentError(str(error)) from None


def register(subparsers) -> None:
    from ..experiment import DEFAULT_METHODS, EXPERIMENT_ENDS, SHADINGS
    from ..frame_schedule import MAX_FRAMES

    parser = subparsers.add_parser(
        "experiment",
        help="reproduce the seed's experiment: in-between the driving jeep, render, measure against the exact pose",
        description=(
            "In-between a jeep whose wheels turn while it drives, with several interpolation methods, render every "
            "frame and the exact pose, and measure image error (MSE, PSNR, SSIM), geometric error and cost. "
            "The defaults are the seed's set-up (its Table 1)."
        ),
    )
    parser.add_argument("--model", help="model file (.ms3d/.obj) with parts frw rrw flw rlw; default: the embedded jeep "
                                        "(the seed's is ../shared/assets/psionic-jeep/jeep1.ms3d)")
    parser.add_argument("--keys", type=int, default=None,
                        help="number of keys, equally spaced in time (default 3; with --animation: the file's keys)")
    parser.add_argument("--inbetweens", type=int, default=3, help="in-betweens per key interval, at t = q/(n+1) (default 3)")
    parser.add_argument("--max-frames", type=int, default=None, metavar="N",
                        help=f"refuse more than N frames per method (default tweenlab.frame_schedule.MAX_FRAMES = {MAX_FRAMES}, "
                             "the render's limit)")
    parser.add_argument("--angle", type=float, default=30.0, help="degrees every wheel turns per key interval, rolling forward (default 30)")
    parser.add_argument("--step", type=float, default=2.0, help="units the model moves towards -z (its front) per key interval (default 2)")
    parser.add_argument("--width", type=int, default=784)
    parser.add_argument("--height", type=int, default=364)
    parser.add_argument("--ssaa", type=int, default=1, help="supersampling factor per axis (default 1, as the seed)")
    parser.add_argument("--shading", default="none", choices=SHADINGS, metavar="SHADING",
                        help="one of %(choices)s (default none: texture only)")
    parser.add_argument("--camera", help="camera fields overriding the default framing, e.g. 'eye=20,8,-20 fov=30'")
    parser.add_argument("--methods", default=None,
                        help=f"comma-separated, from {','.join(DEFAULT_METHODS)} (default all)")
    parser.add_argument("--ends", default="explicit",
                        help=f"phantom end keys: {', '.join(EXPERIMENT_ENDS)} (default explicit: exact poses one key "
                             "before the first and after the last, as the seed)")
    parser.add_argument("--pose-method", default="catmull-rom", help="kernel the 'pose' method runs over the pose's numbers")
    parser.add_argument("--fps", type=float, default=4.0, help="playback rate of the animated GIFs (default 4)")
    parser.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default ./{DEFAULT_OUT})")
    parser.add_argument("--force", action="store_true", help="write into an existing non-empty folder")
    parser.add_argument("--report", action="store_true", help="also write DIR/report.md with plots and a plain reading")
    parser.add_argument("--html-inline", action="store_true",
                        help="embed the images of DIR/report.html as data URIs (one file to send; default: relative paths)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    # Issue 11: the experiment on a glTF model's own animation, and the jeep's motion as glTF.
    parser.add_argument("--animation", default=None, metavar="NAME|INDEX",
                        help="with a glTF --model: in-between this animation of the file (see tweenlab.animation_experiment)")
    parser.add_argument("--keep-every", type=int, default=None, metavar="K",
                        help="with --animation: keep every K-th of the file's key times (default 1); or give --keys N")
    parser.add_argument("--export-gltf", default=None, metavar="FILE.glb",
                        help="write the experiment's motion as a glTF animation of the model and stop")
    parser.add_argument("--asset-path", action="append", default=[], metavar="DIR",
                        help="a folder the model's textures may come from besides its own (repeatable)")
    parser.set_defaults(run=run, compiles=True)  # its start ends where it compiles: cli.start_collecting


def run(args) -> int:
    import time

    from ..experiment import DEFAULT_METHODS, ExperimentSettings, run_experiment
    from ..experiment_outputs import EXPERIMENT_OUTPUTS, write_outputs
    from ..experiment_tables import table_markdown
    from ..option_lists import comma_separated
    from ..outputs import claimed_output_dir

    started = time.perf_counter()
    methods = DEFAULT_METHODS if args.methods is None else comma_separated(args.methods, "--methods")
    settings = ExperimentSettings(
        model=args.model, keys=3 if args.keys is None else args.keys, inbetweens=args.inbetweens, angle=args.angle, step=args.step,
        width=args.width, height=args.height, ssaa=args.ssaa, shading=args.shading, camera=args.camera,
        methods=methods, ends=args.ends, pose_method=args.pose_method, fps=args.fps,
        asset_paths=tuple(getattr(args, "asset_path", ())),
        **({} if getattr(args, "max_frames", None) is None else {"max_frames": args.max_frames}),
    )
    settings.validate()
    if args.export_gltf is not None:
        from ..animation_experiment import export_jeep_motion

        from ..cli import start_collecting

        start_collecting()  # (nothing compiles)
        print(f"wrote {export_jeep_motion(args.export_gltf, settings)} (animation 'drive', one key interval = 1 s)")
        return 0
    _check_frame_budget(settings)
    out_dir = Path(args.out)
    from imaging.metrics import _ssim_valid

    from . import compile_notice

    compile_notice(_ssim_valid, ahead=("ssim", "front-end"))  # SSIM first: this process can take the front end
    # Claim the folder (a lock, a manifest) before the work: a second run on it is refused at once,
    # and --force removes what the previous run wrote.  A failed run leaves no folder it created.
    with claimed_output_dir(out_dir, "experiment", settings.as_json(), force=args.force,
                            own_patterns=EXPERIMENT_OUTPUTS):
        if args.animation is not None or args.keep_every is not None:
            from ..animation_experiment import AnimationSettings, run_animation_experiment

            choice = AnimationSettings(args.animation if args.animation is not None else "0", args.keep_every, args.keys)
            result = run_animation_experiment(settings, choice, progress=not args.quiet)
        else:
            result = run_experiment(settings, progress=not args.quiet)
        paths = write_outputs(result, out_dir, progress=not args.quiet)
        if args.report:
            from ..report import write_report

            paths["report"] = write_report(result, out_dir)
        paths["html"] = write_html_report(result, out_dir, inline=args.html_inline)
    print(table_markdown(result))
    # The whole command's time (run, then every file written), not only the run's results.json records.
    print(f"wrote {out_dir}/ (results.json, report.html, table.md, table.csv, sheet.png, reference/, frames/, *.gif"
          + (", report.md" if args.report else "") + f") in {time.perf_counter() - started:.1f} s "
          f"(experiment {result.elapsed_seconds:.1f} s)")
    return 0



def write_html_report(result, out_dir: Path, inline: bool = False) -> Path:
    """DIR/report.html (``tweenlab.html``) from the results.json just written, with the reading and the wheel crop."""
    from ..html import write_experiment_page
    from ..report import reading

    return write_experiment_page(out_dir, reading=reading(result), wheel_crop=result.wheel_crop, inline=inline)
