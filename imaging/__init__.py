"""imaging: resampling images with the kernels of interp, quality metrics, image files.

Public names: ``resize`` (and its slow ``reference_resize``), ``mse``, ``psnr``,
``ssim``, ``rgb_to_ycbcr`` / ``ycbcr_to_rgb``, ``load_image``, ``save_image``, ``ImageError``, ``atomic_output``.
"""
from .atomic import atomic_output
from .color import rgb_to_ycbcr, y_channel, ycbcr_to_rgb
from .errors import ImageError
from .io import ImageConversionWarning, load_image, save_image
from .metrics import difference_image, mse, psnr, psnr_from_mse, reference_ssim, ssim, ssim_image, ssim_map, ssim_per_channel
from .resample import MAX_SIDE, MAX_WORKING_BYTES, kernel_from_text, reference_resize, resize
from .tables import BOUNDARIES, CONVENTIONS

__all__ = ["atomic_output", "ImageError", "resize", "reference_resize", "BOUNDARIES", "MAX_SIDE",
           "MAX_WORKING_BYTES", "kernel_from_text", "load_image", "save_image", "ImageConversionWarning", "mse", "psnr", "psnr_from_mse", "ssim",
           "ssim_per_channel", "ssim_map", "reference_ssim", "difference_image", "ssim_image",
           "CONVENTIONS", "rgb_to_ycbcr", "ycbcr_to_rgb", "y_channel"]
