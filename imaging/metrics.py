"""Image quality: MSE, PSNR and SSIM, with error maps for reports.

- ``mse(a, b) = 1/N sum (a - b)^2`` over every pixel and channel (float64).
- ``psnr(a, b) = 10 log10(R^2 / mse)`` dB with ``R`` the data range (255 for
  uint8).  Identical images have ``mse = 0`` and ``psnr = +inf``: the PSNR is
  the ratio of the peak power to the noise power, and no noise means an infinite
  ratio.  NB: the seed returned 0 dB there, which ranks a perfect reconstruction
  *below* every imperfect one (any 30 dB result would "beat" it) and makes sequence
  means of PSNR silently wrong; +inf sorts correctly and makes a mean with a
  perfect frame +inf, which is the honest answer.
- ``ssim`` as Wang, Bovik, Sheikh and Simoncelli (2004): Gaussian window
  sigma = 1.5 (11 taps, truncated at 3.5 sigma), K1 = 0.01, K2 = 0.03,
  population (co)variances::

      SSIM = (2 mu_a mu_b + C1)(2 cov_ab + C2) / ((mu_a^2 + mu_b^2 + C1)(var_a + var_b + C2))
      C1 = (K1 R)^2,  C2 = (K2 R)^2

  per channel, averaged over the pixels at least 5 from the border and then
  over channels: scikit-image's ``structural_similarity(gaussian_weights=True,
  sigma=1.5, use_sample_covariance=False, channel_axis=-1)`` computes the same.
  Because the mean ignores that strip, the valid region needs no boundary rule;
  the full map (``ssim_map``) extends the image half-sample symmetrically
  (scipy's ``reflect``) as scikit-image does.

Cost of ssim: per channel ~2 * 11 * 5 multiply-adds per pixel (separable
Gaussian, the five moments in one fused pass), float64.
"""
from __future__ import annotations

import numba
import numpy as np

from .compiled import entry, inner, run_parts
from .errors import ImageError
from .resample import INTEGER_MAX, check_array
from .scalar import smaller

SSIM_SIGMA = 1.5
SSIM_TRUNCATE = 3.5
SSIM_K1 = 0.01
SSIM_K2 = 0.03


def _pair(a, b):
    first = check_array(a, "first image")
    second = check_array(b, "second image")
    if first.shape != second.shape:
        raise ImageError(f"images differ in shape: {first.shape} vs {second.shape}")
    return first, second


def _data_range(first: np.ndarray, second: np.ndarray, data_range) -> float:
    if data_range is None:
        if first.dtype != second.dtype or first.dtype not in INTEGER_MAX:
            raise ImageError(f"data_range is required for {first.dtype}/{second.dtype} images "
                             "(it defaults to the dtype's range only for two uint8 or two uint16 images)")
        return INTEGER_MAX[first.dtype]
    try:
        value = float(data_range)
    except (TypeError, ValueError, OverflowError):
        raise ImageError(f"data_range must be one positive finite number, got {data_range!r}") from None
    if not np.isfinite(value) or value <= 0:
        raise ImageError(f"data_range must be a positive finite number, got {data_range!r}")
    return value


def mse(a, b) -> float:
    """Mean squared error over every pixel and channel, in float64. Cost: 3 operations per value.

    Two 8-bit images: the squared differences summed as integers (int16 differences, int32 squares, an
    int64 sum), then divided in float64.  The same number as the float64 way (whose sums of integers below
    2^53 are exact too), with a quarter of its memory traffic: 1.1 ms against 3.2-4.6 ms for a 784x364 RGB frame.
    """
    first, second = _pair(a, b)
    if first.dtype == np.uint8 and second.dtype == np.uint8:  # (never empty: _pair checks H, W >= 1)
        difference = np.subtract(first, second, dtype=np.int16).astype(np.int32)  # -255..255
        return float(np.sum(difference * difference, dtype=np.int64)) / difference.size
    difference = first.astype(np.float64) - second.astype(np.float64)
    return float(np.mean(difference * difference))


def psnr(a, b, data_range=None) -> float:
    """Peak signal-to-noise ratio ``10 log10(R^2 / mse)`` in dB; ``+inf`` for identical images.

    ``data_range`` R defaults to the dtype's range for integer images and is
    required for float images.
    """
    first, second = _pair(a, b)
    return psnr_from_mse(mse(first, second), _data_range(first, second, data_range))


def psnr_from_mse(error: float, data_range: float) -> float:
    """``10 log10(R^2 / mse)`` for an MSE already measured (``+inf`` when it is 0), so a caller that
    reports both does not compute the squared differences twice.  Cost: one logarithm."""
    error, peak = float(error), float(data_range)
    if not np.isfinite(error) or error < 0:
        raise ImageError(f"mse must be a finite number >= 0, got {error!r}")
    if not np.isfinite(peak) or peak <= 0:
        raise ImageError(f"data_range must be a positive finite number, got {data_range!r}")
    if error == 0.0:
        return float("inf")
    return float(10.0 * np.log10(peak * peak / error))


def gaussian_taps(sigma: float = SSIM_SIGMA, truncate: float = SSIM_TRUNCATE) -> np.ndarray:
    """Normalised samples of ``exp(-x^2 / (2 sigma^2))`` for ``|x| <= int(truncate sigma + 0.5)``."""
    radius = int(truncate * sigma + 0.5)
    offsets = np.arange(-radius, radius + 1, dtype=np.float64)
    taps = np.exp(-0.5 * offsets * offsets / (sigma * sigma))
    return taps / taps.sum()


@inner
def _row_moments(first, second, y, channel, taps, signal, out):
    """Horizontal Gaussian of a, b, a^2, b^2, ab along input row ``y`` into out (5, W - 2r).

    The symmetric window costs 6 multiplies for 11 taps:
    ``w_r s[x + r] + sum_{k<r} w_k (s[x + k] + s[x + 2r - k])``.  Views with the
    offsets folded in keep the loop indices plain, so LLVM vectorises them.
    """
    width = first.shape[1]
    size = taps.shape[0]
    radius = size // 2
    width_out = out.shape[1]
    centre = taps[radius]
    row_a = first[y]
    row_b = second[y]
    for x in range(width):
        value_a = np.float64(row_a[x, channel])
        value_b = np.float64(row_b[x, channel])
        signal[0, x] = value_a
        signal[1, x] = value_b
        signal[2, x] = value_a * value_a
        signal[3, x] = value_b * value_b
        signal[4, x] = value_a * value_b
    for m in range(5):
        moments = out[m]
        middle = signal[m, radius:radius + width_out]
        for x in range(width_out):
            moments[x] = centre * middle[x]
        for k in range(radius):
            weight = taps[k]
            left = signal[m, k:k + width_out]
            right = signal[m, size - 1 - k:size - 1 - k + width_out]
            for x in range(width_out):
                moments[x] += weight * (left[x] + right[x])


@entry
def _ssim_valid(first, second, taps, c1, c2, target, part, parts):
    """SSIM map where the whole window fits: first, second (H, W, C) -> target (C, H - 2r, W - 2r).

    Band ``part`` of ``parts``: this call takes that band of output rows and walks down it with
    a ring of the last 2r + 1 rows' horizontal moments (``_row_moments``), which
    stays in cache; each new input row adds one row of moments and yields one
    output row: the vertical Gaussian of the ring, combined into SSIM at once.
    ``_ssim_planes`` runs the bands on threads (``imaging.compiled.run_parts``; the GIL is released): NB not numba's
    ``prange``, whose parallel passes cost seconds of compile time.  Cost: ~2 * 5 * 6 multiply-adds per
    pixel and channel, plus 2r rows of moments recomputed per band.
    """
    channels = first.shape[2]
    width = first.shape[1]
    size = taps.shape[0]
    radius = size // 2
    rows_out = target.shape[1]
    width_out = target.shape[2]
    centre = taps[radius]
    band = (rows_out + parts - 1) // parts
    if part < parts:
        lo = part * band
        hi = smaller(rows_out, lo + band)
        ring = np.empty((size, 5, width_out))
        signal = np.empty((5, width))
        sums = np.empty((5, width_out))
        for channel in range(channels):
            for y in range(lo, hi + size - 1):  # input rows; output row y - 2r once the ring is full
                _row_moments(first, second, y, channel, taps, signal, ring[y % size])
                row = y - (size - 1)
                if row < lo:
                    continue
                for m in range(5):
                    total = sums[m]
                    middle = ring[(row + radius) % size, m]
                    for x in range(width_out):
                        total[x] = centre * middle[x]
                    for k in range(radius):
                        weight = taps[k]
                        above = ring[(row + k) % size, m]
                        below = ring[(row + size - 1 - k) % size, m]
                        for x in range(width_out):
                            total[x] += weight * (above[x] + below[x])
                out = target[channel, row]
                for x in range(width_out):
                    mean_a = sums[0, x]
                    mean_b = sums[1, x]
                    var_a = sums[2, x] - mean_a * mean_a
                    var_b = sums[3, x] - mean_b * mean_b
                    covariance = sums[4, x] - mean_a * mean_b
                    numerator = (2.0 * mean_a * mean_b + c1) * (2.0 * covariance + c2)
                    denominator = (mean_a * mean_a + mean_b * mean_b + c1) * (var_a + var_b + c2)
                    out[x] = numerator / denominator


def _ssim_planes(first: np.ndarray, second: np.ndarray, taps, c1, c2) -> np.ndarray:
    """(C, H - 2r, W - 2r) SSIM of the valid region of (H, W, C) inputs."""
    radius = (taps.shape[0] - 1) // 2
    target = np.empty((first.shape[2], first.shape[0] - 2 * radius, first.shape[1] - 2 * radius))
    # One band per thread; tiny images get fewer bands than threads.
    parts = max(1, min(numba.get_num_threads(), target.shape[1] // (4 * radius + 1)))
    run_parts(_ssim_valid, (first, second, taps, c1, c2, target), parts)
    return target


def _as_planes(array: np.ndarray) -> np.ndarray:
    """(H, W, C) C-contiguous, with C = 1 for a 2-D image; uint8 as is, anything else as float64.

    (Two compiled variants of the kernel, not one per dtype and flag.)
    """
    planes = array if array.ndim == 3 else array[:, :, None]
    # Writable too: numba compiles a separate variant for read-only arrays (e.g. np.asarray of a Pillow image).
    return np.require(planes, dtype=np.uint8 if planes.dtype == np.uint8 else np.float64, requirements=["C", "W"])


def _channels(array: np.ndarray):
    return [array] if array.ndim == 2 else [array[:, :, c] for c in range(array.shape[2])]


#: Largest data range SSIM accepts: its squares (the constant c2, the window moments) stay far from float64's 1.8e308.
SSIM_MAX_DATA_RANGE = 1e150


def _prepare_ssim(a, b, data_range):
    first, second = _pair(a, b)
    peak = _data_range(first, second, data_range)
    if peak > SSIM_MAX_DATA_RANGE:
        # c2 = (K2 R)^2 and the moments of R-sized values must stay finite in float64.
        raise ImageError(f"data_range={data_range!r} is too large for SSIM: (K2 * data_range)^2 and the window "
                         f"moments overflow float64 beyond {SSIM_MAX_DATA_RANGE:g}")
    taps = gaussian_taps()
    window = taps.shape[0]
    if first.shape[0] < window or first.shape[1] < window:
        raise ImageError(f"ssim needs images of at least {window}x{window} pixels, got {first.shape[1]}x{first.shape[0]}")
    return first, second, taps, (SSIM_K1 * peak) ** 2, (SSIM_K2 * peak) ** 2


def ssim_per_channel(a, b, data_range=None) -> np.ndarray:
    """Mean SSIM of each channel (shape (C,), or (1,) for a 2-D image)."""
    first, second, taps, c1, c2 = _prepare_ssim(a, b, data_range)
    planes = _ssim_planes(_as_planes(first), _as_planes(second), taps, c1, c2)
    return planes.reshape(planes.shape[0], -1).mean(axis=1)


def ssim(a, b, data_range=None) -> float:
    """Mean SSIM (Wang et al. 2004), per channel then averaged; 1.0 for identical images."""
    return float(np.mean(ssim_per_channel(a, b, data_range)))


def ssim_map(a, b, data_range=None) -> np.ndarray:
    """The SSIM of every pixel, shape of the input ((H, W) or (H, W, C)), border extended by scipy's 'reflect'."""
    first, second, taps, c1, c2 = _prepare_ssim(a, b, data_range)
    radius = (taps.shape[0] - 1) // 2
    widths = ((radius, radius), (radius, radius), (0, 0))
    padded_a = np.pad(_as_planes(first), widths, mode="symmetric")  # numpy 'symmetric' = scipy 'reflect'
    padded_b = np.pad(_as_planes(second), widths, mode="symmetric")
    planes = _ssim_planes(padded_a, padded_b, taps, c1, c2)
    return planes[0] if first.ndim == 2 else np.moveaxis(planes, 0, -1)


def reference_ssim(a, b, data_range=None) -> float:
    """The slow, obvious SSIM: for every valid pixel, the window's weighted moments by a direct 2-D sum."""
    first, second, taps, c1, c2 = _prepare_ssim(a, b, data_range)
    window = np.outer(taps, taps)
    size = taps.shape[0]
    values = []
    for plane_a, plane_b in zip(_channels(first), _channels(second)):
        plane_a = plane_a.astype(np.float64)
        plane_b = plane_b.astype(np.float64)
        scores = []
        for y in range(plane_a.shape[0] - size + 1):
            for x in range(plane_a.shape[1] - size + 1):
                patch_a = plane_a[y:y + size, x:x + size]
                patch_b = plane_b[y:y + size, x:x + size]
                mean_a = np.sum(window * patch_a)
                mean_b = np.sum(window * patch_b)
                var_a = np.sum(window * (patch_a - mean_a) ** 2)
                var_b = np.sum(window * (patch_b - mean_b) ** 2)
                covariance = np.sum(window * (patch_a - mean_a) * (patch_b - mean_b))
                scores.append((2 * mean_a * mean_b + c1) * (2 * covariance + c2)
                              / ((mean_a ** 2 + mean_b ** 2 + c1) * (var_a + var_b + c2)))
        values.append(np.mean(scores))
    return float(np.mean(values))


def difference_image(a, b, data_range=None, gain: float = 4.0) -> np.ndarray:
    """Absolute difference as a uint8 grey image: ``255 * gain * |a - b| / R``, the channel mean, clipped."""
    first, second = _pair(a, b)
    peak = _data_range(first, second, data_range)
    difference = np.abs(first.astype(np.float64) - second.astype(np.float64))
    if difference.ndim == 3:
        difference = difference.mean(axis=2)
    return np.clip(np.rint(255.0 * gain * difference / peak), 0, 255).astype(np.uint8)


def ssim_image(a, b, data_range=None) -> np.ndarray:
    """``1 - SSIM`` per pixel (channel mean) as a uint8 grey image: black where the images agree."""
    values = ssim_map(a, b, data_range)
    if values.ndim == 3:
        values = values.mean(axis=2)
    return np.clip(np.rint(255.0 * (1.0 - values)), 0, 255).astype(np.uint8)
