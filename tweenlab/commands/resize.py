"""``tweenlab resize IN OUT``: resample an image file with one of interp's kernels."""
from __future__ import annotations

import re


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "resize",
        help="resize an image with one of interp's kernels (antialiased, premultiplied alpha, optional linear light)",
        description=(
            "Resample IN to OUT with the pixel-area convention of Pillow and OpenCV: output pixel i samples "
            "input coordinate (i + 0.5) / scale - 0.5. Palette and CMYK images are converted to RGB(A) on "
            "loading (a warning says so). See docs/imaging.md."
        ),
    )
    parser.add_argument("input", metavar="IN", help="image file to read")
    parser.add_argument("output", metavar="OUT", help="image file to write (format from its suffix)")
    amount = parser.add_mutually_exclusive_group(required=True)
    amount.add_argument("--scale", help="scale factor S, or SX,SY for unequal factors (e.g. 0.5 or 2,1.5)")
    amount.add_argument("--size", help="output size WxH in pixels (e.g. 640x480)")
    parser.add_argument("--kernel", default="catmull-rom",
                        help="nearest, linear, catmull-rom, keys[:a=-0.75], bspline, bspline-interp, lanczos3 "
                             "(default catmull-rom)")
    parser.add_argument("--boundary", default="edge",
                        help="edge (Pillow), nearest, reflect, mirror, wrap or constant (default edge)")
    parser.add_argument("--no-antialias", action="store_true",
                        help="point-sample when downscaling (OpenCV's and scipy's behaviour) instead of widening the kernel")
    parser.add_argument("--linear-light", action="store_true", help="decode sRGB to linear light, resample, encode back")
    parser.add_argument("--force", action="store_true",
                        help="allow outputs beyond 20000 pixels per side or 1.5 GiB of working image")
    parser.set_defaults(run=run)


def parse_size(text: str) -> tuple[int, int]:
    from imaging import ImageError

    match = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not match:
        raise ImageError(f"--size {text!r}: expected WxH, e.g. 640x480")
    width, height = int(match.group(1)), int(match.group(2))
    if width < 1 or height < 1:
        raise ImageError(f"--size {text!r}: width and height must be positive")
    return width, height


def parse_scale(text: str):
    from imaging import ImageError

    try:
        factors = [float(part) for part in text.split(",")]
    except ValueError:
        raise ImageError(f"--scale {text!r}: expected a number or SX,SY") from None
    if len(factors) not in (1, 2):
        raise ImageError(f"--scale {text!r}: expected a number or SX,SY")
    return factors[0] if len(factors) == 1 else tuple(factors)


def run(args) -> int:
    import imaging

    kernel = imaging.kernel_from_text(args.kernel)
    size = parse_size(args.size) if args.size else None
    scale = parse_scale(args.scale) if args.scale else None
    image = imaging.load_image(args.input)
    result = imaging.resize(image, size=size, scale=scale, kernel=kernel, boundary=args.boundary,
                            antialias=not args.no_antialias, linear_light=args.linear_light, force=args.force)
    imaging.save_image(result, args.output)
    print(f"{args.input} {image.shape[1]}x{image.shape[0]} -> {args.output} {result.shape[1]}x{result.shape[0]} "
          f"({kernel.name}, boundary {args.boundary}{', no antialias' if args.no_antialias else ''}"
          f"{', linear light' if args.linear_light else ''})")
    return 0
