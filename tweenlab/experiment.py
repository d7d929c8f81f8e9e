"""The seed's experiment, end to end: in-between a jeep whose wheels turn while it drives, render, measure.

What runs (defaults = the seed's Table 1 set-up)::

    keys      K = 3 exact poses of RollingMotion at t = 0, 1, 2 (key intervals); wheels turn 30 deg
              per interval rolling forward, the model moves 2 units towards -z (its front)
    frames    interp.inbetween_times: every key plus n = 3 in-betweens per interval at t = i + q/(n+1)
    methods   linear, catmull-rom, bspline (approximating, the seed's three), and bspline-interp,
              natural, pose (interpolate the pose's numbers, then pose the mesh)
    ends      explicit: the exact poses at t = -1 and t = K (the seed's auxiliary keys)
    reference the mesh posed exactly at each frame time, rendered by the same Renderer
    measures  per interpolated frame: MSE, PSNR (dB), SSIM against the reference image; max and
              RMS vertex distance to the exact pose; wheel-radius change (%); interpolation time

Everything is computed first and written last, each file atomically, so bad
input (unknown method, too few keys, a model without wheels) fails before any
file exists.  Here: the settings and their checks, the result's dataclasses, and
``run_experiment``.  The per-frame measurements are in ``tweenlab.experiment_measures``, the
camera and the sheet's frame and wheel crop in ``tweenlab.experiment_framing``, the tables and
results.json in ``tweenlab.experiment_tables``, the pictures and the files in
``tweenlab.experiment_outputs``.
"""
from __future__ import annotations

import dataclasses
import math
import os
import sys
import time as time_module
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .experiment_framing import framing_camera, mid_interval_index, wheel_crop_box
from .experiment_measures import (derivative_jumps, frame_record, mean_fields, method_frame_images,
                                  timed_evaluations)
from .frame_schedule import MAX_FRAMES, check_frame_limit
from .motion import Pose, RollingMotion, check_parts, pose_mesh, wheel_radius_change_pct
from .spec import SHADINGS

#: The seed's Table 1: PSNR (dB) of its six interpolated frames (784x364, Psionic jeep, OpenGL).
SEED_PSNR = {
    "linear": (36.5557, 35.3799, 36.8967, 36.9633, 35.5383, 36.9807),
    "catmull-rom": (54.3896, 52.9648, 55.1563, 55.0251, 52.4994, 55.4495),
    "bspline": (34.6266, 34.6247, 34.7564, 34.6427, 34.6608, 34.7665),
}
SEED_MEAN_PSNR = {"linear": 36.3858, "catmull-rom": 54.2475, "bspline": 34.6796}
SEED_METHODS = ("linear", "catmull-rom", "bspline")

#: Vertex methods the experiment offers, plus ``pose`` (parameters, not vertices).
VERTEX_METHODS = ("linear", "catmull-rom", "bspline", "bspline-interp", "natural")
DEFAULT_METHODS = VERTEX_METHODS + ("pose",)
EXPERIMENT_ENDS = ("explicit", "extrapolate", "repeat")
#: Methods that set their own end conditions and take no phantom keys.
OWN_ENDS = ("natural",)
#: Difference images on the sheet are |reference - frame| times this, so a 1-level error is visible.
DIFFERENCE_GAIN = 8
#: The experiment holds every frame of the reference and of each method (RGB, 8 bits) until it writes them:
#: at most this many bytes, checked before any work; $TWEENLAB_MAX_HELD_BYTES raises it.
HELD_BYTES_LIMIT = 4 * 2**30
HELD_BYTES_VARIABLE = "TWEENLAB_MAX_HELD_BYTES"


class ExperimentError(ValueError):
    """Experiment settings that cannot run: the message names the option and the value."""


@dataclass(frozen=True)
class ExperimentSettings:
    """Every knob of ``tweenlab experiment``; the defaults are the seed's set-up.

    ``pose_method`` is the kernel the ``pose`` method runs over the pose's
    numbers (translation, wheel angle); ``fps`` only sets the animations' speed.
    """

    model: str | None = None
    keys: int = 3
    inbetweens: int = 3
    angle: float = 30.0
    step: float = 2.0
    width: int = 784
    height: int = 364
    ssaa: int = 1
    shading: str = "none"
    camera: str | None = None
    methods: tuple[str, ...] = DEFAULT_METHODS
    ends: str = "explicit"
    pose_method: str = "catmull-rom"
    fps: float = 4.0
    asset_paths: tuple[str, ...] = ()  # folders the model's textures may come from besides its own
    max_frames: int = MAX_FRAMES  # frames per method (tweenlab.frame_schedule.MAX_FRAMES, --max-frames raises it)

    def validate(self) -> None:
        """Raise ``ExperimentError`` naming the first bad option."""
        import interp

        if not self.methods:
            raise ExperimentError("--methods: give at least one method")
        for name in self.methods:
            # A student's kernel: registered with interp.register_kernel, or 'module:attribute' (imported here).
            if name not in DEFAULT_METHODS and interp.kernels.registered_kernel(name) is None:
                raise ExperimentError(f"--methods: unknown method {name!r}; known: {', '.join(DEFAULT_METHODS)}, "
                                      "a name given to interp.register_kernel, or module:attribute")
        if len(set(self.methods)) != len(self.methods):
            raise ExperimentError(f"--methods: a method is named twice in {','.join(self.methods)}")
        if self.ends not in EXPERIMENT_ENDS:
            raise ExperimentError(f"--ends: unknown end condition {self.ends!r}; known: {', '.join(EXPERIMENT_ENDS)}")
        # clamped needs the end slopes and hermite the tangents per key, which the experiment does not give.
        pose_methods = tuple(name for name in interp.METHODS if name not in ("clamped", "hermite"))
        if self.pose_method not in pose_methods:
            raise ExperimentError(f"--pose-method: {self.pose_method!r} is not one of {', '.join(pose_methods)}")
        if not isinstance(self.keys, int) or self.keys < 2:
            raise ExperimentError(f"--keys: {self.keys!r} keys; in-betweening needs at least 2")
        if not isinstance(self.inbetweens, int) or self.inbetweens < 1:
            raise ExperimentError(f"--inbetweens: {self.inbetweens!r}; the experiment needs at least 1 per interval")
        if isinstance(self.max_frames, bool) or not isinstance(self.max_frames, int) or self.max_frames < 1:
            raise ExperimentError(f"--max-frames: {self.max_frames!r} must be a whole number >= 1")
        # The frames of one method's sequence, as interp.inbetween_times makes them: the render's limit.
        check_frame_limit((self.keys - 1) * (self.inbetweens + 1) + 1, self.max_frames,
                          f"--keys {self.keys} with --inbetweens {self.inbetweens}", ExperimentError)
        for name, value in (("--width", self.width), ("--height", self.height)):
            if not isinstance(value, int) or not 8 <= value <= 8192:
                raise ExperimentError(f"{name}: {value!r} must be a whole number of pixels in 8..8192")
        if not isinstance(self.ssaa, int) or not 1 <= self.ssaa <= 8:
            raise ExperimentError(f"--ssaa: {self.ssaa!r} must be 1..8")
        self._check_held_bytes()
        if self.shading not in SHADINGS:
            raise ExperimentError(f"--shading: {self.shading!r} is not one of {', '.join(SHADINGS)}")
        for name, value in (("--angle", self.angle), ("--step", self.step), ("fps", self.fps)):
            if not math.isfinite(value):
                raise ExperimentError(f"{name}: {value!r} must be finite")
        if not self.fps > 0:
            raise ExperimentError(f"fps: {self.fps!r} must be positive")

    def _check_held_bytes(self) -> None:
        """Refuse a run whose frames (reference + each method, W x H x 3 bytes each) exceed HELD_BYTES_LIMIT."""
        limit = held_bytes_limit()
        frames = (self.keys - 1) * (self.inbetweens + 1) + 1
        held = frames * (len(self.methods) + 1) * self.width * self.height * 3
        if held > limit:
            raise ExperimentError(
                f"--keys {self.keys}, --inbetweens {self.inbetweens}, {len(self.methods)} methods at "
                f"{self.width}x{self.height}: the experiment would hold {frames} frames x {len(self.methods) + 1} "
                f"sequences = {held / 2**30:.1f} GiB in memory, over its limit of {limit / 2**30:.1f} GiB "
                f"(tweenlab.experiment.HELD_BYTES_LIMIT; raise it with ${HELD_BYTES_VARIABLE}=BYTES)")

    def as_json(self) -> dict:
        values = dataclasses.asdict(self)
        values["methods"] = list(self.methods)
        values["asset_paths"] = list(self.asset_paths)
        values["model"] = self.model or "default (embedded jeep)"
        return values


@dataclass
class MethodResult:
    """One method's measurements: one dict per interpolated frame (``FRAME_FIELDS``) and their means."""

    name: str
    frames: list[dict]
    mean: dict
    multiply_adds_per_value: int | None
    setup_seconds: float
    description: str
    #: Largest jump over all vertices and interior keys of the velocity and acceleration (per key
    #: interval, per key interval squared): what the eye sees as a jerk.  0 with a single interval.
    jumps: dict = field(default_factory=dict)


@dataclass
class ExperimentResult:
    """Everything measured, plus the images (kept in memory until ``write_outputs``)."""

    settings: ExperimentSettings
    methods: dict[str, MethodResult]
    times: np.ndarray
    is_key: np.ndarray
    camera_text: str
    model_name: str
    vertex_count: int
    triangle_count: int
    render_seconds_median: float
    reference_images: list[np.ndarray] = field(repr=False)
    method_images: dict[str, list[np.ndarray]] = field(repr=False)
    sheet_index: int = 0
    wheel_crop: tuple[int, int, int, int] | None = None
    elapsed_seconds: float = 0.0
    #: The glTF animation in-betweened (``tweenlab.animation_experiment``); None for the wheel experiment.
    animation: str | None = None

    @property
    def is_wheel_study(self) -> bool:
        """True for the seed's study (wheels turning, the model driving): the seed's Table 1, its sentence
        and the wheel-radius column apply; False for a file's own animation, where none of them does."""
        return self.animation is None

    @property
    def interpolated_indices(self) -> list[int]:
        return [int(index) for index in np.flatnonzero(~self.is_key)]

    def __repr__(self) -> str:
        psnr = ", ".join(f"{name} {method.mean['psnr']:.2f} dB" for name, method in self.methods.items())
        return (f"ExperimentResult({self.model_name}, {len(self.times)} frames at "
                f"{self.settings.width}x{self.settings.height}; mean PSNR: {psnr})")

    def to_image(self):
        """The contact sheet (``sheet.png``) as a Pillow image."""
        from PIL import Image

        from .experiment_outputs import contact_sheet

        return Image.fromarray(contact_sheet(self))

    def _repr_png_(self) -> bytes:
        """PNG bytes of the contact sheet, so that a notebook shows it."""
        import io

        buffer = io.BytesIO()
        self.to_image().save(buffer, format="PNG")
        return buffer.getvalue()


METHOD_DESCRIPTIONS = {
    "linear": "vertex positions, linear: C0, passes through the keys",
    "catmull-rom": "vertex positions, uniform Catmull-Rom: C1, passes through the keys",
    "bspline": "vertex positions, uniform cubic B-spline on the keys as control points: C2, approximates",
    "bspline-interp": "vertex positions, prefiltered cubic B-spline: C2, passes through the keys",
    "natural": "vertex positions, natural cubic spline (global solve, Q'' = 0 at the ends, no phantoms): C2, passes through the keys",
    "pose": "pose parameters (translation, wheel angle) interpolated, then the mesh posed from them",
}


def student_description(name: str) -> str:
    """The description of a kernel registered by a student (``interp.register_kernel`` or module:attribute)."""
    import interp

    kern = interp.kernels.registered_kernel(name)
    passes = "passes through the keys" if kern.interpolating else "approximates"
    return f"vertex positions, the student's kernel {name!r}: C{kern.continuity}, {passes}"


def run_experiment(settings: ExperimentSettings, progress: bool = True) -> ExperimentResult:
    """Run the experiment (nothing is written; see ``write_outputs``)."""
    import interp
    from raster.camera import parse_camera
    from raster.render import Renderer
    from tqdm import tqdm

    from .sequence import load_mesh, render_settings

    started = time_module.perf_counter()
    settings.validate()
    mesh = load_mesh(settings.model, settings.asset_paths)
    motion = RollingMotion(settings.angle, settings.step)
    check_parts(mesh, motion.part_names, "the experiment's motion (every wheel turns)")

    key_times = np.arange(settings.keys, dtype=np.float64)
    times, is_key = interp.inbetween_times(key_times, settings.inbetweens)
    times = np.asarray(times, dtype=np.float64)
    is_key = np.asarray(is_key, dtype=bool)
    key_poses = [motion.pose(t) for t in key_times]
    # The seed's auxiliary keys: exact poses one interval before the first key and after the last.
    phantom_poses = (motion.pose(key_times[0] - 1.0), motion.pose(key_times[-1] + 1.0))
    exact_verts = [pose_mesh(mesh, motion.pose(t)) for t in times]
    key_verts = np.stack([pose_mesh(mesh, pose) for pose in key_poses])
    phantom_verts = tuple(pose_mesh(mesh, pose) for pose in phantom_poses)
    key_params = np.stack([pose.parameters(motion.part_names) for pose in key_poses])
    phantom_params = tuple(pose.parameters(motion.part_names) for pose in phantom_poses)

    aspect = settings.width / settings.height
    path_points = np.concatenate([exact_verts[0], exact_verts[-1]])
    camera = framing_camera(path_points, aspect)
    if settings.camera:
        camera = parse_camera(settings.camera, base=camera)
    renderer = Renderer(mesh, render_settings(settings.width, settings.height, settings.shading, settings.ssaa))

    renderer.render(exact_verts[0], camera)  # warm-up (compiles when the numba cache is cold): not timed
    total = len(times) * (1 + len(settings.methods))
    bar = tqdm(total=total, desc="experiment", unit="frame", file=sys.stderr, disable=not progress)
    render_seconds = []

    def render(verts_world: np.ndarray) -> np.ndarray:
        start = time_module.perf_counter()
        color = renderer.render(verts_world, camera).color
        render_seconds.append(time_module.perf_counter() - start)
        bar.update(1)
        return np.ascontiguousarray(color)

    try:
        reference_images = [render(verts) for verts in exact_verts]
        methods: dict[str, MethodResult] = {}
        method_images: dict[str, list[np.ndarray]] = {}
        interpolated = np.flatnonzero(~is_key)
        for name in settings.methods:
            explicit = settings.ends == "explicit"
            # Keys are posed before the clock starts: the cost measured is the interpolation's alone.
            if name == "pose":
                key_values = key_params
                phantoms = phantom_params if explicit else None
                method, ends = settings.pose_method, settings.ends
                if method in OWN_ENDS:
                    phantoms, ends = None, "extrapolate"
            elif name in OWN_ENDS:
                # The natural spline sets its own ends (Q'' = 0 at the first and last key): no phantom keys.
                key_values, phantoms, method, ends = key_verts, None, name, "extrapolate"
            else:
                key_values, phantoms, method, ends = key_verts, (phantom_verts if explicit else None), name, settings.ends
            setup_start = time_module.perf_counter()
            track = interp.Track(key_times, key_values, method=method, ends=ends, phantoms=phantoms)
            setup_seconds = time_module.perf_counter() - setup_start

            def evaluate(t, track=track, name=name):
                value = np.asarray(track(np.array([t])))[0]
                if name == "pose":
                    value = pose_mesh(mesh, Pose.from_parameters(value, motion.part_names))
                return value
            frame_verts, eval_seconds = timed_evaluations(times, evaluate)
            images = method_frame_images(frame_verts, exact_verts, reference_images, render, bar)
            method_images[name] = images
            setup_share = setup_seconds / max(len(interpolated), 1)
            frames = [frame_record(index, times[index], images[index], reference_images[index], frame_verts[index],
                                   exact_verts[index],
                                   wheel_radius_change_pct(frame_verts[index], exact_verts[index], mesh, motion.wheels),
                                   eval_seconds[index] + setup_share)
                      for index in interpolated]
            jumps = derivative_jumps(track, mesh, motion, name, key_times)
            description = METHOD_DESCRIPTIONS.get(name) or student_description(name)
            if name == "pose":
                description += f" ({settings.pose_method} over the parameters)"
            methods[name] = MethodResult(name, frames, mean_fields(frames),
                                         getattr(track, "multiply_adds_per_value", None), setup_seconds, description,
                                         jumps)
    finally:
        bar.close()
    sheet_index = mid_interval_index(times, is_key)
    result = ExperimentResult(
        settings, methods, times, is_key, camera.describe(), Path(mesh.source).name if mesh.source else "embedded jeep",
        mesh.vertex_count, mesh.triangle_count, float(np.median(render_seconds)) if render_seconds else float("nan"),
        reference_images, method_images, sheet_index,
        wheel_crop=wheel_crop_box(exact_verts[sheet_index], mesh, camera, settings.width, settings.height),
    )
    result.elapsed_seconds = time_module.perf_counter() - started
    return result


def held_bytes_limit() -> int:
    """HELD_BYTES_LIMIT, or $TWEENLAB_MAX_HELD_BYTES when set (a positive number of bytes, e.g. 8e9)."""
    text = os.environ.get(HELD_BYTES_VARIABLE)
    if text is None:
        return HELD_BYTES_LIMIT
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 1):
        raise ExperimentError(f"${HELD_BYTES_VARIABLE} = {text!r}: expected a positive number of bytes")
    return int(value)
