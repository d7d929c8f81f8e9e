"""imaging: resampling RGB images with the kernels of interp, and quality metrics."""
from .atomic import atomic_output

__all__ = ["atomic_output"]
