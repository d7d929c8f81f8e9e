"""``tweenlab experiment``: the seed's study (its Table 1) reproduced, measured and explained."""
from __future__ import annotations

import argparse
from pathlib import Path

DEFAULT_OUT = "tweenlab-experiment"


def _method_list(text: str) -> tuple[str, ...]:
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    if not names:
        raise argparse.ArgumentTypeError("give a comma-separated list of methods")
    return names


def register(subparsers) -> None:
    from ..experiment import DEFAULT_METHODS, EXPERIMENT_ENDS, SHADINGS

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
    parser.add_argument("--keys", type=int, default=3, help="number of keys, equally spaced in time (default 3)")
    parser.add_argument("--inbetweens", type=int, default=3, help="in-betweens per key interval, at t = q/(n+1) (default 3)")
    parser.add_argument("--angle", type=float, default=30.0, help="degrees every wheel turns per key interval, rolling forward (default 30)")
    parser.add_argument("--step", type=float, default=2.0, help="units the model moves towards -z (its front) per key interval (default 2)")
    parser.add_argument("--width", type=int, default=784)
    parser.add_argument("--height", type=int, default=364)
    parser.add_argument("--ssaa", type=int, default=1, help="supersampling factor per axis (default 1, as the seed)")
    parser.add_argument("--shading", default="none", help=f"one of {', '.join(SHADINGS)} (default none: texture only)")
    parser.add_argument("--camera", help="camera fields overriding the default framing, e.g. 'eye=20,8,-20 fov=30'")
    parser.add_argument("--methods", type=_method_list, default=DEFAULT_METHODS,
                        help=f"comma-separated, from {','.join(DEFAULT_METHODS)} (default all)")
    parser.add_argument("--ends", default="explicit",
                        help=f"phantom end keys: {', '.join(EXPERIMENT_ENDS)} (default explicit: exact poses one key "
                             "before the first and after the last, as the seed)")
    parser.add_argument("--pose-method", default="catmull-rom", help="kernel the 'pose' method runs over the pose's numbers")
    parser.add_argument("--fps", type=float, default=4.0, help="playback rate of the animated GIFs (default 4)")
    parser.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default ./{DEFAULT_OUT})")
    parser.add_argument("--force", action="store_true", help="write into an existing non-empty folder")
    parser.add_argument("--report", action="store_true", help="also write DIR/report.md with plots and a plain reading")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.set_defaults(run=run)


def run(args) -> int:
    import time

    from ..experiment import ExperimentSettings, run_experiment, table_markdown, write_outputs
    from ..sequence import prepare_output_dir

    started = time.perf_counter()
    settings = ExperimentSettings(
        model=args.model, keys=args.keys, inbetweens=args.inbetweens, angle=args.angle, step=args.step,
        width=args.width, height=args.height, ssaa=args.ssaa, shading=args.shading, camera=args.camera,
        methods=tuple(args.methods), ends=args.ends, pose_method=args.pose_method, fps=args.fps,
    )
    settings.validate()
    out_dir = Path(args.out)
    # Refuse a non-empty folder before any work, and create nothing until the experiment has run.
    prepare_output_dir(out_dir, force=args.force, create=False)
    from imaging.metrics import _ssim_valid

    from . import compile_notice

    compile_notice(_ssim_valid)
    result = run_experiment(settings, progress=not args.quiet)
    prepare_output_dir(out_dir, force=True)
    paths = write_outputs(result, out_dir, progress=not args.quiet)
    if args.report:
        from ..report import write_report

        paths["report"] = write_report(result, out_dir)
    print(table_markdown(result))
    # The whole command's time (run, then every file written), not only the run's results.json records.
    print(f"wrote {out_dir}/ (results.json, table.md, table.csv, sheet.png, reference/, frames/, *.gif"
          + (", report.md" if args.report else "") + f") in {time.perf_counter() - started:.1f} s "
          f"(experiment {result.elapsed_seconds:.1f} s)")
    return 0

