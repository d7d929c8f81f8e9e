"""``tweenlab sweep SWEEP.toml``: the experiment over a grid, one tidy CSV + JSON and a summary plot."""
from __future__ import annotations


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "sweep",
        help="run the experiment over a grid (models, angles or glTF animations, key spacings, in-betweens, methods, end rules)",
        description="Run tweenlab experiment for every grid point of a TOML sweep file (see tweenlab/sweep.py); "
                    "one row per run, method and frame in DIR/table.csv and table.json; an interrupted sweep resumes.",
    )
    parser.add_argument("sweep", help="sweep file (.toml)")
    parser.add_argument("--out", default="tweenlab-sweep", help="output folder (default ./tweenlab-sweep)")
    parser.add_argument("--jobs", type=int, default=2, help="local worker processes (default 2)")
    parser.add_argument("--scheduler", default=None, help="run on Dask: tcp://HOST:8786 or local")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(run=run)


def run(args) -> int:
    from ..sweep import SweepError, run_sweep

    if args.jobs < 1:
        raise SweepError(f"--jobs {args.jobs}: must be at least 1")
    if args.scheduler is not None:
        from ..distributed import check_scheduler, require_distributed

        check_scheduler(args.scheduler)
        require_distributed()
    result = run_sweep(args.sweep, args.out, workers=args.jobs, scheduler=args.scheduler, progress=not args.quiet)
    print(f"{result['runs']} runs ({result['ran']} run now, the rest kept): {result['csv']}, {result['json']}"
          + (f", {result['plot']}" if "plot" in result else ""))
    return 0
