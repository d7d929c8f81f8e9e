"""Pictures for docs/imaging.md, made by the code: ``python -m imaging.figures [docs]``.

``imaging_pixel_area.png`` shows the pixel-area convention: pixels are cells
``[k, k + 1)`` with their samples at the centres, and output pixel ``i`` samples
the input at index coordinate ``(i + 0.5) / scale - 0.5``; when downscaling with
antialias the kernel's footprint widens by ``1 / scale``.  Needs matplotlib.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import interp

from .atomic import atomic_output
from .tables import axis_table, kernel_stretch, sample_positions


def pixel_area_figure(path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(2, 1, figsize=(8.0, 4.6))
    for axis, (n_in, n_out, title) in zip(axes, ((4, 6, "upscale 4 -> 6 (scale 1.5)"),
                                                   (8, 3, "downscale 8 -> 3 (scale 0.375), antialiased"))):
        scale = n_out / n_in
        # The arrows and the footprint come from the resampler's own functions, so the picture cannot drift from it.
        positions = sample_positions(n_in, n_out)
        # Both rows span the same width: the image's extent, in input pixel units.
        for k in range(n_in):
            axis.add_patch(plt.Rectangle((k, 1.0), 1.0, 0.6, fill=False, lw=1.2))
            axis.plot(k + 0.5, 1.3, "o", color="black", ms=4)
            axis.text(k + 0.5, 1.72, f"in {k}", ha="center", fontsize=8)
        width_out = 1.0 / scale
        for i in range(n_out):
            axis.add_patch(plt.Rectangle((i * width_out, 0.0), width_out, 0.6, fill=False, lw=1.2, color="tab:blue"))
            centre = (i + 0.5) * width_out
            axis.plot(centre, 0.3, "o", color="tab:blue", ms=4)
            axis.text(centre, -0.3, f"out {i}", ha="center", fontsize=8, color="tab:blue")
            # positions[i] = (i + 0.5) / scale - 0.5 is an index coordinate: sample k sits at x = k (drawn at k + 0.5).
            axis.annotate("", xy=(positions[i] + 0.5, 1.0), xytext=(centre, 0.6),
                          arrowprops=dict(arrowstyle="->", color="tab:blue", lw=0.8))
        # The catmull-rom footprint of the middle output pixel (stretched by 1/scale when downscaling).
        middle = n_out // 2
        table = axis_table(n_in, n_out, "catmull-rom", boundary="edge", antialias=True)
        kernel = interp.kernel("catmull-rom")
        stretch = kernel_stretch(n_in, n_out, antialias=True)
        offsets = np.linspace(-kernel.support * stretch, kernel.support * stretch, 200)
        x_in = positions[middle]
        curve = kernel(offsets / stretch)
        axis.plot(x_in + 0.5 + offsets, 1.95 + 0.5 * curve / curve.max(), color="tab:red", lw=1.0)
        axis.axhline(1.95, color="tab:red", lw=0.4, ls=":")
        taps = [table.first[middle] + t for t in range(table.taps) if table.weights[middle, t] != 0]
        axis.text(n_in + 0.1, 1.3, f"out {middle} reads in {taps[0]}..{taps[-1]}", fontsize=8, color="tab:red",
                  va="center")
        axis.set_xlim(-0.6, n_in + 2.6)
        axis.set_ylim(-0.6, 2.6)
        axis.set_title(f"{title}:  x_in(i) = (i + 0.5) / scale - 0.5", fontsize=9)
        axis.axis("off")
    figure.tight_layout()
    with atomic_output(path) as temporary:
        figure.savefig(temporary, dpi=90)
    plt.close(figure)


def main(argv: list[str] | None = None) -> int:
    folder = Path((argv or sys.argv[1:] or ["docs"])[0])
    pixel_area_figure(folder / "imaging_pixel_area.png")
    print(f"wrote {folder / 'imaging_pixel_area.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
