"""Benchmark and measurements for compare-upscale (issue 12), on scikit-image's bundled photographs.

Run as ``python benchmarks/bench_upscale.py [--repeats N] [--photos DIR]``.  Three parts, every peer
measured in the same run:

1. How far the bicubics are from each other: our MATLAB convention (the reference here), our Pillow
   convention, Pillow BICUBIC, OpenCV INTER_CUBIC (and INTER_AREA for shrinking), as downscalers and as
   upscalers: max and mean |level difference| over the photographs, and how many dB each moves the
   bicubic baseline (the same one used for both steps, scored by the sr protocol).
2. Time per output megapixel on a realistic-size photograph (retina, 1404x1404 = 2 MP output), median
   of ``repeats`` runs round-robin, and our time over each peer's.
3. The dataset run (``imaging.compare.compare``, the command's engine): per-method mean PSNR/SSIM at
   x2/x3/x4 with the published Set5/Set14 bicubic figures beside the baseline, and the run's time per
   image and per method.

``--photos DIR`` also saves the photographs there as PNG (a dataset folder for the command).
The machine is shared: read the ratios, not the absolute times.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # see bench_imaging.py

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import imaging  # noqa: E402
from imaging import protocol  # noqa: E402
from imaging.compare import BASELINE, Picture, build_methods, compare, dataset_means, parse_peers  # noqa: E402
from imaging.compare_report import PUBLISHED_BICUBIC  # noqa: E402

PHOTOGRAPHS = ("astronaut", "camera", "chelsea", "coffee", "immunohistochemistry", "motorcycle", "rocket")


def photographs() -> dict[str, np.ndarray]:
    import skimage.data

    out = {}
    for name in PHOTOGRAPHS:
        image = skimage.data.stereo_motorcycle()[0] if name == "motorcycle" else getattr(skimage.data, name)()
        out[name] = np.ascontiguousarray(np.repeat(image[:, :, None], 3, axis=2) if image.ndim == 2 else image[:, :, :3])
    return out


def bicubics():
    """(name, shrink(image, scale), enlarge(image, scale)) for every bicubic compared."""
    from PIL import Image

    def pillow(image, size):
        return np.asarray(Image.fromarray(image).resize(size, Image.Resampling.BICUBIC))

    entries = [
        ("ours, matlab", lambda im, s: imaging.resize(im, scale=1 / s, convention="matlab"),
         lambda im, s: imaging.resize(im, scale=s, convention="matlab")),
        ("ours, pillow", lambda im, s: imaging.resize(im, size=(im.shape[1] // s, im.shape[0] // s)),
         lambda im, s: imaging.resize(im, scale=s)),
        ("Pillow BICUBIC", lambda im, s: pillow(im, (im.shape[1] // s, im.shape[0] // s)),
         lambda im, s: pillow(im, (im.shape[1] * s, im.shape[0] * s))),
    ]
    try:
        import cv2

        entries.append(("OpenCV INTER_CUBIC",
                        lambda im, s: cv2.resize(im, (im.shape[1] // s, im.shape[0] // s), interpolation=cv2.INTER_CUBIC),
                        lambda im, s: cv2.resize(im, (im.shape[1] * s, im.shape[0] * s), interpolation=cv2.INTER_CUBIC)))
        entries.append(("OpenCV INTER_AREA",
                        lambda im, s: cv2.resize(im, (im.shape[1] // s, im.shape[0] // s), interpolation=cv2.INTER_AREA),
                        None))
    except ImportError:
        pass
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import resize_right

        def rr(im, factor):
            out = resize_right.resize(im.astype(np.float64), scale_factors=[factor, factor, 1],
                                      interp_method=resize_right.interp_methods.cubic, pad_mode="symmetric")
            return np.clip(np.floor(out + 0.5), 0, 255).astype(np.uint8)

        entries.append(("resize-right", lambda im, s: rr(im, 1 / s), lambda im, s: rr(im, s)))
    except ImportError:
        pass
    return entries


def differences(photos, scales=(2, 3, 4)) -> None:
    entries = bicubics()
    print("1. Level differences from our MATLAB convention (max / mean |difference| over all photographs), "
          "and the dB each moves the bicubic baseline (sr protocol, mean over photographs)\n")
    print("| bicubic | scale | shrink max | shrink mean | enlarge max | enlarge mean | baseline dB | moved dB |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for scale in scales:
        crops = {name: protocol.mod_crop(image, scale) for name, image in photos.items()}
        reference = {name: (entries[0][1](hr, scale), None) for name, hr in crops.items()}
        reference = {name: (low, entries[0][2](low, scale)) for name, (low, _) in reference.items()}
        base = np.mean([protocol.score(crops[n], reference[n][1], scale).psnr for n in crops])
        for label, shrink, enlarge in entries:
            shrink_diffs, enlarge_diffs, scores = [], [], []
            for name, hr in crops.items():
                low = shrink(hr, scale)
                shrink_diffs.append(np.abs(low.astype(np.int16) - reference[name][0]))
                if enlarge is not None:
                    # Enlarging the same (MATLAB) LR isolates the upscaler; the baseline uses the method both ways.
                    enlarge_diffs.append(np.abs(enlarge(reference[name][0], scale).astype(np.int16) - reference[name][1]))
                    scores.append(protocol.score(hr, enlarge(low, scale), scale).psnr)
                else:
                    scores.append(protocol.score(hr, entries[0][2](low, scale), scale).psnr)
            shrink_all = np.concatenate([d.ravel() for d in shrink_diffs])
            enlarge_all = np.concatenate([d.ravel() for d in enlarge_diffs]) if enlarge_diffs else None
            mean_psnr = float(np.mean(scores))
            up = f"{enlarge_all.max()} | {enlarge_all.mean():.3f}" if enlarge_all is not None else "(matlab) | -"
            print(f"| {label} | {scale} | {shrink_all.max()} | {shrink_all.mean():.3f} | {up} | {mean_psnr:.3f} | "
                  f"{mean_psnr - base:+.3f} |")
    print()


def timings(repeats: int) -> None:
    import skimage.data

    retina = skimage.data.retina()[:1404, :1404, :3].copy()
    methods = build_methods(None, parse_peers(None)[0])
    print(f"2. Time per output megapixel, 1404x1404 output from the retina photograph, median of {repeats}\n")
    print("| method | x2 s/MP | x4 s/MP |")
    print("|---|---:|---:|")
    table = {}
    for scale in (2, 4):
        low = protocol.downscale(retina, scale, "matlab")
        size = (retina.shape[1], retina.shape[0])
        times = {m.name: [] for m in methods}
        for method in methods:
            method.upscale(low, size)  # warm-up
        for _ in range(repeats):
            for method in methods:  # round-robin: load falls on every contender alike
                start = time.perf_counter()
                method.upscale(low, size)
                times[method.name].append(time.perf_counter() - start)
        for name, values in times.items():
            table.setdefault(name, {})[scale] = float(np.median(values)) / (size[0] * size[1] / 1e6)
    for name, by_scale in table.items():
        print(f"| {name} | {by_scale[2]:.4f} | {by_scale[4]:.4f} |")
    pairs = [("catmull-rom", "Pillow BICUBIC"), (BASELINE, "Pillow BICUBIC"),
             ("keys(a=-0.75)", "OpenCV INTER_CUBIC"), ("lanczos3", "Pillow LANCZOS"),
             ("bspline-interp", "scipy zoom order=3")]
    print("\nours / peer (time, same run):", ", ".join(
        f"{a} / {b} = {table[a][2] / table[b][2]:.2f} (x2), {table[a][4] / table[b][4]:.2f} (x4)"
        for a, b in pairs if a in table and b in table))
    print()


def dataset_run(photos) -> None:
    pictures = [Picture(name, "skimage", image) for name, image in photos.items()]
    methods = build_methods(None, parse_peers(None)[0])
    start = time.perf_counter()
    comparison = compare(pictures, scales=(2, 3, 4), methods=methods)
    elapsed = time.perf_counter() - start
    means = dataset_means(comparison.rows)
    print(f"3. The dataset run: {len(pictures)} photographs x 3 scales x {len(methods)} methods in {elapsed:.1f} s "
          f"({elapsed / len(pictures):.2f} s per image)\n")
    print("| method | x2 PSNR / SSIM | x3 | x4 | mean s per image (all scales) |")
    print("|---|---:|---:|---:|---:|")
    for method in [m.name for m in methods]:
        cells = []
        for scale in (2, 3, 4):
            m = next(e for e in means if e["method"] == method and e["scale"] == scale)
            cells.append(f"{m['psnr']:.2f} / {m['ssim']:.4f}")
        seconds = sum(r["seconds"] for r in comparison.rows if r["method"] == method) / len(pictures)
        print(f"| {method} | " + " | ".join(cells) + f" | {seconds:.4f} |")
    print("\nPublished bicubic baseline (VDSR Table 2): " + "; ".join(
        f"{name} " + " / ".join(f"{v:.2f}" for v in values.values()) for name, values in PUBLISHED_BICUBIC.items())
        + " dB at x2 / x3 / x4 (those datasets are not available offline).")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--photos", help="also save the photographs as PNG into this folder")
    parser.add_argument("--skip", nargs="*", default=[], choices=["differences", "timings", "dataset"])
    args = parser.parse_args(argv)
    photos = photographs()
    if args.photos:
        for name, image in photos.items():
            imaging.save_image(image, os.path.join(args.photos, f"{name}.png"))
    if "differences" not in args.skip:
        differences(photos)
    if "timings" not in args.skip:
        timings(args.repeats)
    if "dataset" not in args.skip:
        dataset_run(photos)
    return 0


if __name__ == "__main__":
    sys.exit(main())
