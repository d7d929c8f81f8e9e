"""The measurements an experiment takes of each in-between frame, shared by the wheel and the glTF experiments.

Per frame (``frame_record``, one row of ``FRAME_FIELDS``): MSE, PSNR (8-bit, dB) and SSIM of the
method's image against the reference image of the exact pose; the max and RMS distance of its
vertices to the exact pose's; the wheel-radius change; and the interpolation time, the median of
``TIMING_REPEATS`` evaluations (``timed_evaluations``) plus the frame's share of building the
track.  Per method: plain means of those over the in-betweens (``mean_fields``) and the largest
velocity and acceleration jumps at the interior keys (``derivative_jumps``).
"""
from __future__ import annotations

import time as time_module
from typing import Sequence

import numpy as np

from .motion import Pose, RollingMotion, pose_mesh, vertex_errors

#: One in-between's row of results (``frame_record``); the per-method means cover ``MEAN_FIELDS``.
FRAME_FIELDS = ("index", "t", "mse", "psnr", "ssim", "max_vertex_error", "rms_vertex_error",
                "wheel_radius_change_pct", "interp_seconds")
MEAN_FIELDS = FRAME_FIELDS[2:]
#: Each in-between is evaluated this many times and the median time kept.
TIMING_REPEATS = 5


def timed_evaluations(times: np.ndarray, evaluate) -> tuple[list[np.ndarray], list[float]]:
    """``evaluate(t)`` at each time, and its cost: the median seconds of ``TIMING_REPEATS`` calls (one alone is too
    short to time on a busy machine). Returns (values, seconds), one of each per time."""
    values, seconds = [], []
    for t in times:
        repeats = []
        for _ in range(TIMING_REPEATS):
            start = time_module.perf_counter()
            value = evaluate(t)
            repeats.append(time_module.perf_counter() - start)
        seconds.append(float(np.median(repeats)))
        values.append(value)
    return values, seconds


def method_frame_images(frame_verts, exact_verts, reference_images, render, bar) -> list[np.ndarray]:
    """A method's frames as images: ``render`` of its vertices, or the reference image (and a tick of ``bar``) where
    they equal the exact vertices, since the same vertices render the same image."""
    images = []
    for index, verts in enumerate(frame_verts):
        if np.array_equal(verts, exact_verts[index]):
            images.append(reference_images[index])
            bar.update(1)
        else:
            images.append(render(verts))
    return images


def frame_record(index: int, t: float, image: np.ndarray, reference: np.ndarray, verts_world: np.ndarray,
                 exact_world: np.ndarray, wheel_change_pct: float, interp_seconds: float) -> dict:
    """One in-between frame's row of results: image errors against the reference (MSE, PSNR of 8-bit frames, SSIM),
    vertex errors against the exact pose, the wheel-radius change, and ``interp_seconds`` (the evaluation of this frame
    plus its share of building the track: a global solve for bspline-interp and natural, little for local methods)."""
    from imaging import mse, psnr_from_mse, ssim

    max_error, rms_error = vertex_errors(verts_world, exact_world)
    frame_mse = mse(image, reference)
    return {
        "index": int(index),
        "t": float(t),
        "mse": frame_mse,
        "psnr": psnr_from_mse(frame_mse, 255.0),
        "ssim": float(ssim(image, reference)),
        "max_vertex_error": max_error,
        "rms_vertex_error": rms_error,
        "wheel_radius_change_pct": wheel_change_pct,
        "interp_seconds": interp_seconds,
    }


def derivative_jumps(track, mesh, motion: RollingMotion, name: str, key_times: np.ndarray) -> dict:
    """Velocity and acceleration jumps at the interior keys, the largest over all vertices (model units).

    Vertex tracks give the two one-sided derivatives exactly
    (``Track.one_sided_derivatives``); for ``pose`` the vertices are a
    nonlinear function of the parameters, so one-sided differences with a
    small step ``h`` stand in (error O(h) times the next derivative).
    """
    jumps = {"velocity_jump": 0.0, "acceleration_jump": 0.0}
    for key in range(1, len(key_times) - 1):
        if name != "pose":
            for order, field_name in ((1, "velocity_jump"), (2, "acceleration_jump")):
                left, right = track.one_sided_derivatives(key, order)
                jumps[field_name] = max(jumps[field_name], float(np.max(np.linalg.norm(right - left, axis=-1))))
            continue
        step = 1e-4

        def verts_at(t: float) -> np.ndarray:
            return pose_mesh(mesh, Pose.from_parameters(np.asarray(track(np.array([t])))[0], motion.part_names))

        samples = [verts_at(key_times[key] + offset * step) for offset in (-2, -1, 0, 1, 2)]
        velocity_left, velocity_right = (samples[2] - samples[1]) / step, (samples[3] - samples[2]) / step
        accel_left = (samples[2] - 2 * samples[1] + samples[0]) / step**2
        accel_right = (samples[4] - 2 * samples[3] + samples[2]) / step**2
        jumps["velocity_jump"] = max(jumps["velocity_jump"],
                                     float(np.max(np.linalg.norm(velocity_right - velocity_left, axis=-1))))
        jumps["acceleration_jump"] = max(jumps["acceleration_jump"],
                                         float(np.max(np.linalg.norm(accel_right - accel_left, axis=-1))))
    return jumps


def mean_fields(frames: Sequence[dict]) -> dict:
    """Plain means over the interpolated frames, as the seed averaged its PSNR (inf if any frame is inf)."""
    return {name: float(np.mean([frame[name] for frame in frames])) for name in MEAN_FIELDS}


