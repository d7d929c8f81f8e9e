"""interp: kernels and keyframe curves (depends on numpy only)."""
from .kernels import KERNEL_NAMES, Kernel, KernelError, kernel
from .prefilter import BoundaryError, bspline_coefficients

__all__ = ["KERNEL_NAMES", "Kernel", "KernelError", "kernel", "BoundaryError", "bspline_coefficients"]
