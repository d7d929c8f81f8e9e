"""``tweenlab compare-upscale [IMAGE]``: every upscaler on the same picture, scored and timed."""
from __future__ import annotations


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "compare-upscale",
        help="downscale a picture, upscale it back with every kernel and peer library, score and time them",
        description=(
            "Downscale IMAGE by --factor (antialiased catmull-rom), upscale it back with each of our kernels and "
            "with Pillow's, OpenCV's and scipy's upscalers where installed, and write a table (markdown and CSV) "
            "of PSNR, SSIM and median time, best first, plus a contact sheet of the same crop from each method. "
            "Without IMAGE a generated test card (zone plate and sharp edges) is used."
        ),
    )
    parser.add_argument("image", nargs="?", metavar="IMAGE", help="picture to use (default: the generated test card)")
    parser.add_argument("--factor", type=int, default=4, help="integer downscale/upscale factor (default 4)")
    parser.add_argument("--out", required=True, help="folder for compare_upscale.md, .csv and contact_sheet.png")
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per method; the median is reported (default 3)")
    parser.add_argument("--force", action="store_true", help="overwrite the report files if they exist")
    parser.add_argument("--html-inline", action="store_true", help="embed report.html's crops as data URIs")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(run=run)


def run(args) -> int:
    import imaging
    from imaging.compare import compare_upscale, markdown_table, write_report
    from imaging.testimages import test_card

    if args.image:
        image = imaging.load_image(args.image)
        source = args.image
    else:
        image = test_card()
        source = "generated test card (zone plate + sharp edges)"
    if image.shape[2] == 4:
        print("compare-upscale: alpha channel dropped; scores are on RGB")
    comparison = compare_upscale(image, factor=args.factor, repeats=args.repeats, progress=not args.quiet)
    paths = write_report(comparison, args.out, force=args.force)
    paths += write_html_report(comparison, args.out, source, inline=args.html_inline)
    print(f"source: {source}")
    print(markdown_table(comparison), end="")
    print("wrote " + ", ".join(str(path) for path in paths))
    return 0


def write_html_report(comparison, out_dir, source: str, inline: bool = False) -> list:
    """OUT/results.json (one row per method, with its crop in OUT/crops/) and OUT/report.html (``tweenlab.html``)."""
    import json
    from pathlib import Path

    from imaging import atomic_output

    from ..html import write_compare_page
    from ..html.compare_page import comparison_document

    results = comparison_document(comparison, out_dir, source)
    path = Path(out_dir) / "results.json"
    with atomic_output(path) as temporary:
        temporary.write_text(json.dumps(results, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return [path, write_compare_page(out_dir, inline=inline)]
