"""interp: kernels and keyframe curves (depends on numpy only).

One kernel for time and space: ``interp.kernel`` objects weight the keys of a
``Track`` exactly as they weight the pixels of an image row in ``imaging``.
``interp.register_kernel`` adds a student's own 4x4 basis or ``w(x)`` by name;
``interp.testing`` (imported explicitly: it needs hypothesis) holds the strategies
and checkers to test it.
"""
from .kernels import KERNEL_NAMES, Kernel, KernelError, kernel, register_kernel
from .prefilter import BoundaryError, bspline_coefficients, horizon_for
from .rotations import (
    QuaternionError,
    RotationTrack,
    angle_between,
    conjugate,
    from_axis_angle,
    multiply,
    normalize,
    rotate,
    slerp,
    squad,
    to_matrix,
)
from .speed import ArcLength, SpeedError, ease_in_out, ease_times
from .checks import TrackError
from .ends import ENDS
from .schedule import inbetween_times
from .splines import solve_tridiagonal, spline_slopes
from .tracks import METHODS, Track

__all__ = [
    "KERNEL_NAMES",
    "Kernel",
    "KernelError",
    "kernel",
    "register_kernel",
    "BoundaryError",
    "bspline_coefficients",
    "horizon_for",
    "ENDS",
    "METHODS",
    "Track",
    "TrackError",
    "inbetween_times",
    "solve_tridiagonal",
    "spline_slopes",
    "QuaternionError",
    "RotationTrack",
    "angle_between",
    "conjugate",
    "from_axis_angle",
    "multiply",
    "normalize",
    "rotate",
    "slerp",
    "squad",
    "to_matrix",
    "ArcLength",
    "SpeedError",
    "ease_in_out",
    "ease_times",
]
