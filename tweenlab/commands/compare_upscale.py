"""``tweenlab compare-upscale [IMAGES or FOLDERS ...]``: upscalers scored by the super-resolution protocol."""
from __future__ import annotations


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "compare-upscale",
        help="score upscalers on images or datasets by the super-resolution protocol (or plain RGB), with a sheet",
        description=(
            "For every image (a folder is a dataset of its images) and every --scale: mod-crop, shrink with "
            "--downscaler, enlarge back with each of our methods and each installed peer (Pillow, OpenCV, scipy), "
            "score by --protocol (sr: Y of BT.601, scale pixels shaved, PSNR and SSIM as the SR papers; rgb: the "
            "whole RGB frame), time per megapixel, and write per-image and per-dataset tables (markdown, CSV, "
            "results.json), a reading of the numbers, one sheet per image at the largest scale, and the crops as "
            "PNG. Without inputs a generated test card is used, scored per region. See docs/imaging.md."
        ),
    )
    parser.add_argument("inputs", nargs="*", metavar="IMAGE_OR_FOLDER", help="images and folders of images")
    parser.add_argument("--scale", type=int, nargs="+", default=[2, 3, 4], help="integer scales (default 2 3 4)")
    parser.add_argument("--protocol", default="sr", help="sr (default) or rgb")
    parser.add_argument("--downscaler", default=None,
                        help="matlab (default for sr), catmull-rom (Pillow BICUBIC; default for rgb) or box")
    parser.add_argument("--methods", nargs="+", default=None, help="our methods to run, by label (default: all)")
    parser.add_argument("--peers", default=None,
                        help="comma-separated peers: pillow, opencv, scipy, or none (default: every installed one)")
    parser.add_argument("--sheet-crops", type=int, default=3, help="crops chosen by the data per sheet (default 3)")
    parser.add_argument("--crop", action="append", default=[], metavar="X,Y,W,H",
                        help="a chosen crop (high-resolution pixels), shown before the data's; repeatable")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--repeats", type=int, default=1, help="timed runs per method and image; median (default 1)")
    parser.add_argument("--force", action="store_true", help="overwrite the report files if they exist")
    parser.add_argument("--html-inline", action="store_true", help="embed report.html's crops as data URIs")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(run=run)


def run(args) -> int:
    from imaging import ImageError
    from imaging.compare import build_methods, compare, gather_pictures, parse_peers
    from imaging.compare_report import check_out_dir, write_report
    from imaging.protocol import check_downscaler, check_protocol
    from imaging.sheet import check_crop_fits, parse_crop

    # Every argument is checked before any image is read or any file written.
    check_protocol(args.protocol)
    if args.downscaler is not None:
        check_downscaler(args.downscaler)
    if not 0 <= args.sheet_crops <= 12:
        raise ImageError(f"--sheet-crops must be 0..12, got {args.sheet_crops}")
    chosen = [parse_crop(text) for text in args.crop]
    peers, missing = parse_peers(args.peers)
    methods = build_methods(args.methods, peers)
    check_out_dir(args.out, args.force)
    pictures = gather_pictures(args.inputs)
    largest = max(args.scale)
    for picture in pictures:
        shape = (picture.pixels.shape[0] // largest * largest, picture.pixels.shape[1] // largest * largest)
        for crop in chosen:
            check_crop_fits(crop, shape, f"{picture.dataset}/{picture.name}")
    comparison = compare(pictures, scales=args.scale, protocol=args.protocol, downscaler=args.downscaler,
                         methods=methods, repeats=args.repeats, progress=not args.quiet)
    document = write_report(comparison, args.out, force=args.force, sheet_crops=args.sheet_crops, chosen=chosen)
    if missing:
        print(f"compare-upscale: peers not installed, skipped: {', '.join(missing)}")
    print(f"{len(pictures)} image(s), scales {' '.join(map(str, comparison.scales))}, protocol {comparison.protocol}, "
          f"downscaler {comparison.downscaler}")
    for line in document["reading"]:
        print(line)
    from ..html import write_compare_page

    page = write_compare_page(args.out, inline=args.html_inline)
    print(f"wrote {args.out}/compare_upscale.md, .csv, _means.csv, results.json, {len(document['sheets'])} sheet(s), {page.name}")
    return 0

