"""imaging.resize: separable resampling with the kernels of interp.

Pipeline (one axis at a time, horizontal first, as Pillow does)::

    uint8/uint16/float  --(sRGB decode?)--(premultiply alpha?)-->  float32 (H, W, C)
      --horizontal pass-->  float32 (H, W_out, C)
      --vertical pass-->    float32 (H_out, W_out, C)
      --(un-premultiply)--(sRGB encode?)--(round + clip for integers)-->  input dtype

Each pass first builds its table (``imaging.tables.axis_table``), pads the
lines by the boundary rule when the rule needs samples beyond the border, runs
the recursive prefilter along that axis for ``bspline-interp``, then a numba
loop that only multiplies and adds (``imaging._passes``).  An axis whose size
does not change is skipped when the kernel interpolates (it would return its
input); the approximating ``bspline`` still smooths it.

Float64 input is resampled in float64, everything else in float32.  Integer
outputs are rounded to nearest (half up, as Pillow) and clipped (cubic kernels and lanczos3
overshoot); float outputs are not clipped.

NB: Pillow rounds to 8 bits between its two passes on 8-bit images and we keep
float32 between them, so uint8 results can differ from Pillow's by one level on
a small fraction of values; on mode ``F`` images the two agree to 1e-4.
"""
from __future__ import annotations

import numbers

import numpy as np

import interp

from . import _passes
from .errors import ImageError
from .tables import (PAD_MODES, PREFILTER_BOUNDARY, AxisTable, axis_table, boundary_indices, check_boundary,
                     check_convention, kernel_stretch, reference_matrix, scaled_side)

#: Largest output side, and largest float32 working image (bytes), unless ``force=True``.
MAX_SIDE = 20_000
MAX_WORKING_BYTES = int(1.5 * 2**30)

#: The full-scale value of each integer dtype: what the rounding clips to, and the metrics' default data range.
INTEGER_MAX = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}
_FLOATS = (np.dtype(np.float32), np.dtype(np.float64))
_PIL_MODES = {"L": np.uint8, "LA": np.uint8, "RGB": np.uint8, "RGBA": np.uint8, "I;16": np.uint16, "F": np.float32}


def srgb_to_linear(encoded: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1: ``v / 12.92`` below 0.04045, else ``((v + 0.055) / 1.055) ** 2.4`` (values in [0, 1])."""
    encoded = np.asarray(encoded, dtype=np.float64)
    return np.where(encoded <= 0.04045, encoded / 12.92, ((encoded + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(linear: np.ndarray) -> np.ndarray:
    """Inverse of ``srgb_to_linear``: ``12.92 v`` below 0.0031308, else ``1.055 v ** (1/2.4) - 0.055``."""
    linear = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1.0 / 2.4) - 0.055)


def output_size(in_width: int, in_height: int, size=None, scale=None, size_rule: str = "round") -> tuple[int, int]:
    """(width, height) of the output from exactly one of ``size=(w, h)`` or ``scale`` (a number or (sx, sy)).

    A scale gives ``floor(n * scale + 1/2)`` pixels per side (``size_rule='round'``) or MATLAB's
    ``ceil(n * scale)`` (``'ceil'``; see ``imaging.tables.scaled_side``).
    """
    if (size is None) == (scale is None):
        raise ImageError("give exactly one of size=(width, height) or scale")
    if size is not None:
        try:
            width, height = size
        except (TypeError, ValueError):
            raise ImageError(f"size must be (width, height), got {size!r}") from None
        for name, value in (("width", width), ("height", height)):
            if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < 1:
                raise ImageError(f"size {name} must be a positive integer, got {value!r}")
        return int(width), int(height)
    scales = scale if isinstance(scale, (tuple, list)) else (scale, scale)
    if len(scales) != 2:
        raise ImageError(f"scale must be a number or (scale_x, scale_y), got {scale!r}")
    sides = []
    for name, factor, length in (("x", scales[0], in_width), ("y", scales[1], in_height)):
        if not isinstance(factor, numbers.Real) or isinstance(factor, bool) or not np.isfinite(factor) or factor <= 0:
            raise ImageError(f"scale {name} must be a positive finite number, got {factor!r}")
        side = scaled_side(length, factor, size_rule)
        if side < 1:
            raise ImageError(f"scale {name}={factor!r} leaves no pixel of {length} (output side would be 0)")
        sides.append(side)
    return sides[0], sides[1]


def check_output_limit(width: int, height: int, channels: int, force: bool = False) -> None:
    """Refuse outputs beyond MAX_SIDE per side or MAX_WORKING_BYTES of float32 working image."""
    if force:
        return
    working = width * height * channels * 4
    if width > MAX_SIDE or height > MAX_SIDE or working > MAX_WORKING_BYTES:
        raise ImageError(f"output {width}x{height}x{channels} exceeds the limit ({MAX_SIDE} per side, "
                         f"{MAX_WORKING_BYTES / 2**30:.1f} GiB working image): pass force=True (--force) to allow it")


def check_array(image, name: str = "image") -> np.ndarray:
    """A (H, W) or (H, W, C) uint8/uint16/float32/float64 array without NaN or infinity."""
    array = np.asarray(image)
    if array.ndim not in (2, 3) or array.shape[0] < 1 or array.shape[1] < 1:
        raise ImageError(f"{name} must be (H, W) or (H, W, C) with H, W >= 1, got shape {array.shape}")
    if array.ndim == 3 and not 1 <= array.shape[2] <= 4:
        raise ImageError(f"{name} must have 1 to 4 channels, got {array.shape[2]} (shape {array.shape})")
    if array.dtype not in INTEGER_MAX and array.dtype not in _FLOATS:
        raise ImageError(f"{name} dtype {array.dtype} is not supported (uint8, uint16, float32, float64)")
    if array.dtype in _FLOATS and not np.isfinite(array).all():
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise ImageError(f"{name} has a NaN or infinite value at index {bad}")
    return array


def _from_pil(image):
    mode = image.mode
    if mode not in _PIL_MODES:
        hint = " (imaging.load_image converts palette and CMYK images to RGB)" if mode in ("P", "PA", "CMYK") else ""
        raise ImageError(f"Pillow mode {mode!r} is not supported; use one of {', '.join(_PIL_MODES)}{hint}")
    return np.asarray(image, dtype=_PIL_MODES[mode])


def resize(image, size=None, scale=None, kernel=None, boundary: str | None = None, antialias: bool = True,
           linear_light: bool = False, *, cval: float = 0.0, force: bool = False, convention: str = "pillow"):
    """Resample an image to ``size=(width, height)`` or by ``scale`` with an ``interp`` kernel.

    Output pixel ``i`` samples input index coordinate ``(i + 0.5) / scale - 0.5``
    along each axis (``scale = out / in`` per axis; the pixel-area convention of
    Pillow, OpenCV and ``scipy.ndimage.zoom(grid_mode=True)``) and takes
    ``sum_k w((k - x) / stretch) f[k]`` normalised by the sum of its weights,
    ``stretch = 1 / scale`` when downscaling with ``antialias`` (else 1).

    Args:
        image: numpy (H, W) or (H, W, C) uint8/uint16/float32/float64, or a Pillow
            image (L, LA, RGB, RGBA, I;16, F); the same kind comes back.
            Four channels are RGBA and two are LA: colour is resampled
            premultiplied by alpha (alpha in [0, 1] for float images).
        kernel: an ``interp.Kernel`` or a name for ``interp.kernel`` (default: the convention's,
            catmull-rom = Keys a = -1/2 for both).
        boundary: one of ``imaging.tables.BOUNDARIES`` (default: the convention's; ``edge`` is
            Pillow's rule, ``reflect`` MATLAB's 'symmetric').
        antialias: widen the kernel when downscaling (Pillow) or point-sample (OpenCV, scipy).
        linear_light: for uint8/uint16 sRGB, decode to linear light, resample, encode.
        cval: the value beyond the border for ``boundary='constant'``.
        force: allow outputs beyond ``MAX_SIDE`` / ``MAX_WORKING_BYTES``.
        convention: ``"pillow"`` or ``"matlab"`` (``imaging.tables.CONVENTIONS``): the default kernel and
            boundary, and the output-size rule for ``scale`` (``floor(n s + 1/2)`` or MATLAB's
            ``ceil(n s)``).  ``resize(x, scale=1/4, convention="matlab")`` is ``imresize(x, 1/4)``
            (bicubic, antialiased), up to float rounding before the final rounding to integers.

    Cost: per axis ``out_pixels * channels * taps`` multiply-adds, ``taps =
    2 * support * stretch + 1``; bspline-interp adds ~4 per sample and axis.
    """
    from PIL import Image

    was_pil = isinstance(image, Image.Image)
    array = _from_pil(image) if was_pil else check_array(image)
    defaults = check_convention(convention)
    boundary = check_boundary(defaults["boundary"] if boundary is None else boundary)
    kernel = interp.kernel(defaults["kernel"] if kernel is None else kernel)
    in_height, in_width = array.shape[:2]
    out_width, out_height = output_size(in_width, in_height, size, scale, defaults["size_rule"])
    channels = 1 if array.ndim == 2 else array.shape[2]
    check_output_limit(out_width, out_height, channels, force)
    if linear_light and array.dtype not in INTEGER_MAX:
        raise ImageError(f"linear_light needs 8- or 16-bit sRGB input, got {array.dtype} (float input is taken as linear)")

    # C-contiguous and writable (numba compiles a separate variant for read-only arrays; a copy only then).
    data = np.require(array if array.ndim == 3 else array[:, :, None], requirements=["C", "W"])
    float_dtype = np.float64 if array.dtype == np.float64 else np.float32
    # sRGB decoding and premultiplying need a float copy first and a float result to undo them on.
    # uint16 goes through float32 too: rare enough that one fewer compiled variant per pass is worth a copy.
    converts = linear_light or _has_alpha(channels) or array.dtype == np.uint16
    work, full = _to_working(array, linear_light) if converts else (data, INTEGER_MAX.get(array.dtype, 1.0))
    axes = pass_order(data.shape, (out_height, out_width), kernel, antialias)
    for index, axis in enumerate(axes):
        last = index == len(axes) - 1
        target_dtype = array.dtype if last and not converts else float_dtype
        work = resample_axis(work, axis, (out_height, out_width)[axis], kernel, boundary, antialias, cval,
                             target_dtype=target_dtype, float_dtype=float_dtype)
    if converts:
        result = _from_working(np.array(work, dtype=float_dtype, copy=not axes), array.dtype, full, linear_light)
    else:
        result = np.array(work, dtype=array.dtype, copy=not axes)
    if array.ndim == 2:
        result = result[:, :, 0]
    return Image.fromarray(result) if was_pil else result


def pass_order(shape, out_shape, kernel, antialias: bool) -> tuple[int, ...]:
    """Which axes to resample, in which order: (1, 0) is horizontal first.

    An axis is skipped when its size does not change and the kernel interpolates.
    Both orders give the same result (up to float rounding; the tests check it);
    the cheaper one runs.  The vertical pass streams along rows; the horizontal
    one also transposes its blocks in and out, which makes it about twice as
    dear per multiply-add (measured: 2048^2 -> 512^2 catmull-rom takes 9 ms
    vertical-first and 18 ms horizontal-first on one core), so it should run on
    whichever side has fewer rows.
    """
    (in_height, in_width), (out_height, out_width) = shape[:2], out_shape
    axes = [axis for axis in (1, 0) if (in_height, in_width)[axis] != out_shape[axis] or not kernel.interpolating]
    if len(axes) < 2:
        return tuple(axes)
    taps_x = 2 * kernel.support * kernel_stretch(in_width, out_width, antialias) + 1
    taps_y = 2 * kernel.support * kernel_stretch(in_height, out_height, antialias) + 1
    horizontal_cost = 2.0
    rows_first = horizontal_cost * in_height * out_width * taps_x + out_height * out_width * taps_y
    columns_first = out_height * in_width * taps_y + horizontal_cost * out_height * out_width * taps_x
    return (1, 0) if rows_first <= columns_first else (0, 1)


def _has_alpha(channels: int) -> bool:
    return channels in (2, 4)


def _to_working(array: np.ndarray, linear_light: bool):
    """(H, W, C) float working copy: sRGB decoded and alpha premultiplied as asked; returns (work, alpha scale)."""
    work_dtype = np.float64 if array.dtype == np.float64 else np.float32
    data = array if array.ndim == 3 else array[:, :, None]
    channels = data.shape[2]
    full = INTEGER_MAX.get(array.dtype, 1.0)
    work = np.ascontiguousarray(data, dtype=work_dtype)
    colour = slice(0, channels - 1) if _has_alpha(channels) else slice(0, channels)
    if linear_light:
        if array.dtype == np.uint8:
            table = (srgb_to_linear(np.arange(256) / 255.0) * full).astype(work_dtype)
            work[:, :, colour] = table[data[:, :, colour]]
        else:
            work[:, :, colour] = srgb_to_linear(work[:, :, colour] / full) * full
    if _has_alpha(channels):
        # Premultiplied: a transparent pixel contributes nothing, so no dark fringe bleeds in.
        work[:, :, colour] *= work[:, :, -1:] / full
    return work, full


def _from_working(work: np.ndarray, dtype: np.dtype, full: float, linear_light: bool) -> np.ndarray:
    channels = work.shape[2]
    colour = slice(0, channels - 1) if _has_alpha(channels) else slice(0, channels)
    integer = dtype in INTEGER_MAX
    if _has_alpha(channels):
        alpha = work[:, :, -1:].copy()
        # Where alpha is 0 (rounded to 0 for integers, or overshooting below 0) the colour is 0.
        opaque = (np.floor(alpha + 0.5) > 0) if integer else (alpha > 0)
        # Divide by the unrounded alpha: colour and alpha were resampled with the same weights.
        work[:, :, colour] = np.where(opaque, work[:, :, colour] * full / np.where(opaque, alpha, 1.0), 0.0)
    if linear_light:
        work[:, :, colour] = linear_to_srgb(work[:, :, colour] / full) * full
    if integer:
        # Round half up, as the passes (and Pillow) do.
        return np.clip(np.floor(work + 0.5), 0.0, full).astype(dtype)
    return work.astype(dtype, copy=False)


def _padded_lines(work: np.ndarray, axis: int, table: AxisTable, boundary: str, cval: float,
                  float_dtype) -> np.ndarray:
    """Extend the lines along ``axis`` by the boundary rule (numpy.pad), as the table asks; never modifies ``work``.

    A constant ``cval`` needs float samples; otherwise integer images stay
    integer (the pass reads them directly).
    """
    source = work.astype(float_dtype, copy=False) if boundary == "constant" else work
    if table.pad_before or table.pad_after:
        widths = [(0, 0)] * work.ndim
        widths[axis] = (table.pad_before, table.pad_after)
        extra = {"constant_values": cval} if boundary == "constant" else {}
        source = np.pad(source, widths, mode=PAD_MODES[boundary], **extra)
    return np.ascontiguousarray(source)


def resample_axis(work: np.ndarray, axis: int, out_size: int, kernel, boundary: str = "edge",
                  antialias: bool = True, cval: float = 0.0, target_dtype=None, float_dtype=None) -> np.ndarray:
    """Resample an (H, W, C) array along axis 1 (horizontal) or 0 (vertical) to ``out_size``.

    ``float_dtype`` (float32, or float64 for float64 input) is the type of the
    weights and sums; ``target_dtype`` the result's (integers are rounded and
    clipped).  Kernels with a prefilter run the fused gather-prefilter-resample
    passes; the others pad by numpy where the boundary needs it and run the plain passes.
    """
    float_dtype = np.dtype(float_dtype or (np.float64 if work.dtype == np.float64 else np.float32))
    target_dtype = np.dtype(target_dtype or float_dtype)
    work = np.require(work, requirements=["C", "W"])
    in_size = work.shape[axis]
    table = axis_table(in_size, out_size, kernel, boundary, antialias)
    weights = table.weights.astype(float_dtype)
    # (half, low, high) in the sums' type, so rounding needs no conversion; high = 0: a float target.
    rounding = np.array([0.5, 0.0, INTEGER_MAX.get(target_dtype, 0.0)], dtype=float_dtype)
    shape = list(work.shape)
    shape[axis] = out_size
    target = np.empty(shape, dtype=target_dtype)
    if table.prefilter_poles:
        indices = boundary_indices(in_size, table.pad_before, table.pad_after, boundary)
        poles = np.array(table.prefilter_poles, dtype=np.float64)
        gains = ((1.0 - poles) * (1.0 - 1.0 / poles)).astype(float_dtype)
        poles = poles.astype(float_dtype)
        if axis == 1:
            _passes.spline_rows(work, indices, poles, gains, float(cval), table.first, weights, target, rounding)
        else:
            _passes.spline_columns(work.reshape(in_size, -1), indices, poles, gains, float(cval), table.first,
                                   weights, target.reshape(out_size, -1), rounding)
        return target
    source = _padded_lines(work, axis, table, boundary, cval, float_dtype)
    if axis == 1:
        _passes.resample_rows(source, table.first, weights, target, rounding)
    else:
        _passes.resample_columns(source.reshape(source.shape[0], -1), table.first, weights,
                                 target.reshape(out_size, -1), rounding)
    return target


def reference_resize(image, size, kernel="catmull-rom", boundary: str = "edge", antialias: bool = True,
                     cval: float = 0.0) -> np.ndarray:
    """The slow, obvious resize: a direct sum over the kernel, as dense matrices, in float64.

    ``out = M_y @ f @ M_x^T`` per channel, where row ``i`` of ``M`` holds the
    kernel's weights around ``x_in(i)`` with each tap mapped into the image by
    the boundary rule (``imaging.tables.reference_matrix``); ``constant`` adds
    ``cval`` times the weight that fell outside.  For ``bspline-interp`` the image is
    padded by the rule, turned into coefficients by ``interp.bspline_coefficients``
    along each axis, and sampled there.  No skipping, no alpha, no sRGB: float in,
    float64 out.  Cost: O(out_h * in_h * in_w + ...) per channel.
    """
    kernel = interp.kernel(kernel)
    data = np.asarray(image, dtype=np.float64)
    flat = data if data.ndim == 3 else data[:, :, None]
    in_height, in_width = flat.shape[:2]
    out_width, out_height = size
    offset = 0
    if kernel.has_prefilter:
        offset = 64
        extra = {"constant_values": cval} if boundary == "constant" else {}
        flat = np.pad(flat, ((offset, offset), (offset, offset), (0, 0)), mode=PAD_MODES[boundary], **extra)
        for axis in (0, 1):
            flat = interp.bspline_coefficients(flat, axis=axis, boundary=PREFILTER_BOUNDARY[boundary])
    rows, outside_y = reference_matrix(in_height, out_height, kernel, boundary, antialias, flat.shape[0], offset)
    cols, outside_x = reference_matrix(in_width, out_width, kernel, boundary, antialias, flat.shape[1], offset)
    result = np.einsum("ik,klc,jl->ijc", rows, flat, cols)
    if boundary == "constant":
        inside = rows.sum(axis=1)[:, None] * cols.sum(axis=1)[None, :]
        result += cval * (1.0 - inside)[:, :, None]
    return result if data.ndim == 3 else result[:, :, 0]


def kernel_from_text(text: str):
    """A kernel from a command-line word: a name, or ``keys:a=-0.75`` / ``keys:-0.75`` for parameters."""
    name, _, parameters = text.partition(":")
    params = {}
    for item in filter(None, parameters.split(",")):
        key, equals, value = item.partition("=")
        if not equals:  # a bare number is the kernel's only parameter (keys' a)
            key, value = "a", key
        try:
            params[key.strip()] = float(value)
        except ValueError:
            raise ImageError(f"kernel {text!r}: parameter {item!r} is not a number") from None
    return interp.kernel(name.strip(), **params)
