"""Benchmark: imaging.resize and imaging.ssim against Pillow, OpenCV, scipy and scikit-image.

Run as ``python benchmarks/bench_imaging.py [--repeats N]``.  Every peer is
timed in the same run on the same input; the table prints medians in ms and our
time over each peer's (lower is better for us).  Targets (issue 4): catmull-rom
at most Pillow's BICUBIC time both ways; bspline-interp at least 10x faster than
``scipy.ndimage.zoom(order=3)`` (one channel at a time) with the same result;
ssim at least 3x faster than scikit-image with the same value.  The machine is
shared: read the ratios, not the absolute times.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

# OpenMP's default wait policy spins idle threads; on a shared 2-core machine a spinning worker steals the
# core its own master needs and every parallel region waits a scheduler tick (~15 ms floors). PASSIVE
# puts them to sleep at once. It must be set before numba starts its thread pool; export
# OMP_WAIT_POLICY=ACTIVE to measure the default instead.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import imaging  # noqa: E402
import interp  # noqa: E402
from imaging.testimages import test_card as make_test_card  # noqa: E402

KERNELS = ("nearest", "linear", "catmull-rom", "keys(a=-0.75)", "bspline", "bspline-interp", "lanczos3")
PILLOW = {"nearest": "NEAREST", "linear": "BILINEAR", "catmull-rom": "BICUBIC", "lanczos3": "LANCZOS"}
OPENCV_UP = {"nearest": "INTER_NEAREST", "linear": "INTER_LINEAR", "keys(a=-0.75)": "INTER_CUBIC",
             "catmull-rom": "INTER_CUBIC", "lanczos3": "INTER_LANCZOS4", "bspline-interp": "INTER_CUBIC"}


def median_ms(functions: dict, repeats: int) -> dict:
    """Median wall time (ms) of each function, run round-robin so that load on the shared machine
    falls on every contender alike; one untimed warm-up each (numba compilation is not measured)."""
    for function in functions.values():
        function()
    times = {name: [] for name in functions}
    for _ in range(repeats):
        for name, function in functions.items():
            start = time.perf_counter()
            function()
            times[name].append(time.perf_counter() - start)
    return {name: 1e3 * float(np.median(values)) for name, values in times.items()}


def our_kernel(label: str):
    return interp.kernel("keys", a=-0.75) if label == "keys(a=-0.75)" else label


def scipy_zoom(image: np.ndarray, size, order: int = 3) -> np.ndarray:
    from scipy import ndimage

    zoom = (size[1] / image.shape[0], size[0] / image.shape[1])
    planes = [ndimage.zoom(image[:, :, c].astype(np.float32), zoom, order=order, grid_mode=True, mode="mirror")
              for c in range(image.shape[2])]
    return np.stack(planes, axis=-1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--scipy-repeats", type=int, default=5, help="repeats for the rows that include scipy")
    options = parser.parse_args()
    try:
        from PIL import Image
    except ImportError:
        Image = None
    try:
        import cv2
    except ImportError:
        cv2 = None
    try:
        import scipy.ndimage  # noqa: F401
        have_scipy = True
    except ImportError:
        have_scipy = False

    rng = np.random.default_rng(0)
    small = np.clip(make_test_card(512, 512).astype(np.float64) + rng.normal(0, 8, (512, 512, 3)), 0, 255)
    small = np.rint(small).astype(np.uint8)
    large = np.rint(np.clip(imaging.resize(small.astype(np.float32), size=(2048, 2048)), 0, 255)).astype(np.uint8)
    cases = (("up 512->2048", small, (2048, 2048)), ("down 2048->512", large, (512, 512)))

    import numba

    print(f"imaging.resize, RGB uint8, median of {options.repeats} (ms); ratio = ours / peer (< 1: we are faster); "
          f"numba {numba.get_num_threads()} threads, OMP_WAIT_POLICY={os.environ['OMP_WAIT_POLICY']}")
    header = f"{'case':<15} {'kernel':<15} {'ours':>8} {'Pillow':>8} {'/Pil':>6} {'OpenCV':>8} {'/CV':>6} {'scipy':>8} {'/sci':>6}"
    print(header)
    print("-" * len(header))
    for case, image, size in cases:
        downscale = size[0] < image.shape[1]
        for label in KERNELS:
            kernel = our_kernel(label)
            # scipy's zoom and OpenCV's INTER_CUBIC point-sample: the rows compared with them do too.
            antialias = not (downscale and label in ("bspline-interp", "keys(a=-0.75)"))
            # bspline-interp: the same boundary rule as the scipy call it is compared with.
            boundary = "mirror" if label == "bspline-interp" else "edge"
            contenders = {"ours": lambda: imaging.resize(image, size=size, kernel=kernel, boundary=boundary,
                                                         antialias=antialias)}
            if Image is not None and label in PILLOW:
                # Antialiased, our nearest is the box average: Pillow's BOX, not its point-sampling NEAREST.
                pillow_name = "BOX" if downscale and label == "nearest" else PILLOW[label]
                pil_image, pil_flag = Image.fromarray(image), getattr(Image.Resampling, pillow_name)
                contenders["pillow"] = lambda: pil_image.resize(size, pil_flag)
            if cv2 is not None:
                antialiased = ("nearest", "linear", "catmull-rom", "lanczos3")
                name = "INTER_AREA" if downscale and label in antialiased else OPENCV_UP.get(label)
                if name:
                    cv_flag = getattr(cv2, name)
                    contenders["opencv"] = lambda: cv2.resize(image, size, interpolation=cv_flag)
            note = ""
            if have_scipy and label == "bspline-interp":
                contenders["scipy"] = lambda: scipy_zoom(image, size)
                ours_float = imaging.resize(image.astype(np.float32), size=size, kernel=kernel, boundary="mirror",
                                            antialias=False)
                note = f"  max |ours - scipy| = {np.abs(ours_float - scipy_zoom(image, size)).max():.2e} (float32, levels)"
            repeats = options.scipy_repeats if "scipy" in contenders else options.repeats
            medians = median_ms(contenders, repeats)
            ours = medians["ours"]
            pillow, opencv, scipy_time = medians.get("pillow"), medians.get("opencv"), medians.get("scipy")

            def cell(value):
                return f"{value:8.2f}" if value is not None else f"{'-':>8}"

            def ratio(value):
                return f"{ours / value:6.2f}" if value else f"{'-':>6}"

            print(f"{case:<15} {label:<15} {ours:8.2f} {cell(pillow)} {ratio(pillow)} {cell(opencv)} {ratio(opencv)} "
                  f"{cell(scipy_time)} {ratio(scipy_time)}{note}")
    print("Peers: Pillow NEAREST/BILINEAR/BICUBIC/LANCZOS (BOX for the nearest downscale, our box average); OpenCV "
          "INTER_AREA for the antialiased downscales (its only antialiasing filter), else INTER_NEAREST/LINEAR/CUBIC/"
          "LANCZOS4; scipy.ndimage.zoom(order=3, grid_mode=True, mode='mirror') per channel. bspline-interp runs "
          "with boundary='mirror' and, downscaling, antialias=False, to be the same work as scipy's; keys(a=-0.75) "
          "downscales with antialias=False, as INTER_CUBIC does.")

    first = np.clip(make_test_card(784, 364).astype(np.float64) + rng.normal(0, 6, (364, 784, 3)), 0, 255).astype(np.uint8)
    second = np.clip(first + rng.normal(0, 10, first.shape), 0, 255).astype(np.uint8)
    print()
    try:
        from skimage.metrics import structural_similarity
    except ImportError:
        ours = median_ms({"ours": lambda: imaging.ssim(first, second)}, options.repeats)["ours"]
        print(f"ssim, two 784x364 RGB uint8 frames: ours {ours:.2f} ms (scikit-image not installed)")
        return
    arguments = dict(gaussian_weights=True, sigma=1.5, use_sample_covariance=False, channel_axis=-1, data_range=255)
    medians = median_ms({"ours": lambda: imaging.ssim(first, second),
                         "skimage": lambda: structural_similarity(first, second, **arguments)}, options.repeats)
    ours, theirs = medians["ours"], medians["skimage"]
    print(f"ssim, two 784x364 RGB uint8 frames: ours {ours:.2f} ms", end="")
    difference = abs(imaging.ssim(first, second) - structural_similarity(first, second, **arguments))
    print(f", scikit-image {theirs:.2f} ms, ours / theirs {ours / theirs:.3f} (speed-up {theirs / ours:.1f}x), "
          f"|difference| {difference:.1e}")


if __name__ == "__main__":
    main()
