"""``tweenlab plot``: a tracked point's position, velocity and acceleration per method; kernels in two domains."""
from __future__ import annotations

import sys
from pathlib import Path

DEFAULT_OUT = "tweenlab-plots"


def register(subparsers) -> None:
    from ..plots import PLOT_METHODS

    parser = subparsers.add_parser(
        "plot",
        help="plot position/velocity/acceleration of a tracked point per method, and the kernels (needs matplotlib)",
        description=(
            "Writes DIR/motion.png (a point on a wheel's rim under the seed's rolling motion; with --bounce "
            "DIR/bounce.png, the seed's bouncing ball) so that C0, C1 and C2 are visible, and DIR/kernels.png "
            "(each kernel's shape and frequency response: one kernel, two domains). Needs matplotlib: "
            "python -m pip install 'tweenlab[plots]'."
        ),
    )
    parser.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default ./{DEFAULT_OUT})")
    parser.add_argument("--bounce", action="store_true", help="track the seed's bouncing ball instead of a rim point")
    parser.add_argument("--model", help="model for the rim point (default: the embedded jeep)")
    parser.add_argument("--keys", type=int, default=5, help="keys, one time unit apart (default 5)")
    parser.add_argument("--angle", type=float, default=30.0, help="wheel degrees per key interval (default 30)")
    parser.add_argument("--step", type=float, default=2.0, help="units along -z per key interval (default 2)")
    parser.add_argument("--methods", default=",".join(PLOT_METHODS), help=f"comma-separated (default {','.join(PLOT_METHODS)})")
    parser.add_argument("--no-kernels", action="store_true", help="skip kernels.png")
    parser.add_argument("--force", action="store_true",
                        help="write into an existing non-empty folder: removes only what an earlier plot run recorded "
                             "there and its own file names (motion.png, bounce.png, kernels.png); other files stay")
    parser.set_defaults(run=run)


def run(args) -> int:
    from ..option_lists import comma_separated
    from ..outputs import claimed_output_dir
    from ..plots import PLOT_FILES, PlotsUnavailable, check_plot_request, write_plots
    from ..sequence import load_mesh

    try:
        from ..plots import require_matplotlib

        require_matplotlib()
    except PlotsUnavailable as error:
        print(f"tweenlab plot: {error}", file=sys.stderr)
        return 2
    methods = comma_separated(args.methods, "--methods")
    check_plot_request(methods, args.keys)
    mesh = None if args.bounce else load_mesh(args.model)
    settings = {"bounce": args.bounce, "model": None if args.bounce or args.model is None else str(args.model),
                "keys": args.keys, "angle": args.angle, "step": args.step, "methods": list(methods),
                "kernels": not args.no_kernels}
    # The folder is claimed as render and experiment claim theirs (tweenlab.outputs): a lock, a manifest of the
    # files written; --force removes only those and PLOT_FILES' names.  A failed run leaves no folder it made.
    with claimed_output_dir(Path(args.out), "plot", settings, force=args.force,
                            own_patterns=tuple(PLOT_FILES.values())) as claim:
        paths = write_plots(claim.path, mesh=mesh, bounce=args.bounce, keys=args.keys, angle=args.angle,
                            step=args.step, methods=methods, kernels=not args.no_kernels)
        claim.finish([path.name for path in paths.values()])  # names in the folder
    for role, path in paths.items():
        print(f"{role}: {path}")
    return 0
