"""The experiment on any glTF animation: drop keys, re-interpolate, render, measure against the file.

    tweenlab experiment --model MODEL.glb --animation NAME [--keep-every K | --keys N] [--inbetweens N]

* Keys: the animation's own key times (every sampler's, merged), every K-th kept
  (``--keep-every``, default 1; the last key is always kept); or N equally spaced times over its
  duration (``--keys``).  The key poses are the file's animation evaluated exactly at those times.
* Frames: ``interp.inbetween_times`` over the kept times, n in-betweens per interval.
* Reference: the file's animation evaluated exactly at every frame time (nodes, skins, morphs).
* Methods: the vertex methods re-interpolate the posed vertices (as the seed did) with
  ``interp.Track`` (ends ``extrapolate``; ``natural`` sets its own); ``pose`` re-interpolates the
  channels: translation, scale and morph weights with ``--pose-method``, rotations with
  ``interp.RotationTrack`` -- slerp for ``linear`` and ``step`` held keys, squad for every cubic
  method (NB: a B-spline or natural spline run on quaternion components would leave the unit
  sphere and need renormalising; squad stays on it and passes the keys, so it stands in for them).
  A STEP channel in the file is still re-interpolated: the experiment asks how well each method
  recovers what the file does between the kept keys, and reports it.
* Measures, table, sheet and results.json: those of the jeep experiment
  (``tweenlab.experiment``) without the wheel-radius column (no wheels) and without the seed's
  figures (they do not apply); ``--report`` reads it with ``tweenlab.animation_report``.  The camera frames the animation's bounding box over its whole duration.
"""
from __future__ import annotations

import dataclasses
import sys
import time as time_module
from dataclasses import dataclass

import numpy as np

from .experiment import ExperimentError, ExperimentResult, ExperimentSettings, MethodResult
from .experiment_framing import framing_camera, mid_interval_index
from .experiment_measures import frame_record, mean_fields, method_frame_images, timed_evaluations

DESCRIPTIONS = {
    "linear": "posed vertices, linear: C0, passes through the keys",
    "catmull-rom": "posed vertices, Catmull-Rom (three-point tangents on uneven times): C1, passes through the keys",
    "bspline": "posed vertices, cubic B-spline on the keys as control points: C2, approximates",
    "bspline-interp": "posed vertices, prefiltered cubic B-spline: C2, passes through the keys",
    "natural": "posed vertices, natural cubic spline: C2, passes through the keys",
}


@dataclass(frozen=True)
class AnimationSettings:
    """What the animation experiment adds to ``ExperimentSettings``."""

    animation: str
    keep_every: int | None = None
    keys: int | None = None

    def validate(self) -> None:
        if self.keep_every is not None and self.keys is not None:
            raise ExperimentError("--keep-every and --keys: give one of them, not both")
        if self.keep_every is not None and (not isinstance(self.keep_every, int) or self.keep_every < 1):
            raise ExperimentError(f"--keep-every: {self.keep_every!r} must be a whole number >= 1")
        if self.keys is not None and (not isinstance(self.keys, int) or self.keys < 2):
            raise ExperimentError(f"--keys: {self.keys!r} keys; in-betweening needs at least 2")


def kept_key_times(animation, choice: AnimationSettings) -> np.ndarray:
    """The key times the experiment keeps (see the module docstring)."""
    if animation.duration <= 0:
        raise ExperimentError(f"--animation {animation.name!r}: lasts 0 s; nothing to in-between")
    if choice.keys is not None:
        return np.linspace(animation.start, animation.end, choice.keys)
    every = choice.keep_every or 1
    file_times = animation.key_times()
    kept = file_times[::every]
    if kept[-1] != file_times[-1]:
        kept = np.append(kept, file_times[-1])
    if len(kept) < 2:
        raise ExperimentError(f"--animation {animation.name!r}: fewer than 2 keys to keep")
    return kept


def _channel_tracks(animation, kept: np.ndarray, pose_method: str):
    """One re-interpolating function of time per channel, built from the channel sampled at the kept times."""
    import interp

    tracks = []
    for channel in animation.channels:
        sampler = animation.samplers[channel.sampler]
        values = sampler.evaluate(kept, channel.path == "rotation")
        if channel.path == "rotation":
            method = "slerp" if pose_method in ("linear", "step") else "squad"
            track = interp.RotationTrack(kept, values[:, [3, 0, 1, 2]], method=method)  # glTF (x,y,z,w) -> (w,x,y,z)
            tracks.append((channel, lambda t, track=track: track(np.array([t]))[0][[1, 2, 3, 0]]))
        else:
            track = interp.Track(kept, values, method=pose_method)
            tracks.append((channel, lambda t, track=track: track(np.array([t]))[0]))
    return tracks


def _pose_from_tracks(scene, tracks, t: float) -> np.ndarray:
    from raster.gltf_scene import pose_scene

    driven: dict[int, dict[str, np.ndarray]] = {}
    weights: dict[int, np.ndarray] = {}
    for channel, evaluate in tracks:
        value = evaluate(t)
        if channel.path == "weights":
            weights[channel.node] = value
        else:
            driven.setdefault(channel.node, {})[channel.path] = value
    local = scene.rest_local_matrices()
    for node, paths in driven.items():
        local[node] = scene.nodes[node].local_matrix(paths.get("translation"), paths.get("rotation"), paths.get("scale"))
    return pose_scene(scene, local, weights)[0]


def run_animation_experiment(settings: ExperimentSettings, choice: AnimationSettings,
                             progress: bool = True) -> ExperimentResult:
    """The experiment on ``choice.animation`` of the glTF model ``settings.model`` (nothing written)."""
    import interp
    from raster.camera import parse_camera
    from raster.gltf import find_animation, load_gltf_scene, pose_at
    from raster.render import Renderer
    from tqdm import tqdm

    from .gltf_model import is_gltf
    from .sequence import render_settings

    started = time_module.perf_counter()
    choice.validate()
    if not is_gltf(settings.model):
        raise ExperimentError(f"--animation: the model must be a glTF file (.gltf/.glb), got {settings.model!r}")
    scene = load_gltf_scene(settings.model, settings.asset_paths)
    animation = find_animation(scene, choice.animation)
    kept = kept_key_times(animation, choice)
    settings = dataclasses.replace(settings, keys=len(kept), ends="extrapolate")
    settings.validate()
    times, is_key = interp.inbetween_times(kept, settings.inbetweens)
    times, is_key = np.asarray(times, np.float64), np.asarray(is_key, bool)
    exact_verts = [pose_at(scene, animation, t) for t in times]
    key_verts = np.stack([exact_verts[i] for i in np.flatnonzero(is_key)])
    # Frame the whole animation, not only the frames the experiment renders.
    sweep = np.linspace(animation.start, animation.end, 17)
    bounds = np.concatenate([pose_at(scene, animation, t) for t in sweep] + exact_verts[:1])
    low, high = bounds.min(axis=0), bounds.max(axis=0)
    corners = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])])
    camera = framing_camera(corners, settings.width / settings.height)
    if settings.camera:
        camera = parse_camera(settings.camera, base=camera)
    mesh = scene.mesh
    renderer = Renderer(mesh, render_settings(settings.width, settings.height, settings.shading, settings.ssaa))
    renderer.render(exact_verts[0], camera)  # warm-up, not timed
    bar = tqdm(total=len(times) * (1 + len(settings.methods)), desc="experiment", unit="frame", file=sys.stderr,
               disable=not progress)
    render_seconds = []

    def render(verts_world):
        start = time_module.perf_counter()
        color = renderer.render(verts_world, camera).color
        render_seconds.append(time_module.perf_counter() - start)
        bar.update(1)
        return np.ascontiguousarray(color)

    methods, method_images = {}, {}
    interpolated = np.flatnonzero(~is_key)
    try:
        reference_images = [render(verts) for verts in exact_verts]
        for name in settings.methods:
            setup_start = time_module.perf_counter()
            if name == "pose":
                tracks = _channel_tracks(animation, kept, settings.pose_method)

                def evaluate(t, tracks=tracks):
                    return _pose_from_tracks(scene, tracks, t)
                multiply_adds = None
                rotation = "slerp" if settings.pose_method in ("linear", "step") else "squad"
                description = (f"channels re-interpolated: translation/scale/weights with {settings.pose_method}, "
                               f"rotations with {rotation}; then the scene posed (skins, morphs)")
            else:
                ends = "extrapolate"
                track = interp.Track(kept, key_verts, method=name, ends=ends)

                def evaluate(t, track=track):
                    return np.asarray(track(np.array([t])))[0]
                multiply_adds = getattr(track, "multiply_adds_per_value", None)
                description = DESCRIPTIONS[name]
            setup_seconds = time_module.perf_counter() - setup_start
            frame_verts, eval_seconds = timed_evaluations(times, evaluate)
            images = method_frame_images(frame_verts, exact_verts, reference_images, render, bar)
            method_images[name] = images
            setup_share = setup_seconds / max(len(interpolated), 1)
            frames = [frame_record(index, times[index], images[index], reference_images[index], frame_verts[index],
                                   exact_verts[index], float("nan"),  # no wheels in a general model
                                   eval_seconds[index] + setup_share)
                      for index in interpolated]
            jumps = {}
            if name != "pose" and len(kept) > 2:
                jumps = {"velocity_jump": 0.0, "acceleration_jump": 0.0}
                for key in range(1, len(kept) - 1):
                    for order, field_name in ((1, "velocity_jump"), (2, "acceleration_jump")):
                        left, right = track.one_sided_derivatives(key, order)
                        jumps[field_name] = max(jumps[field_name], float(np.max(np.linalg.norm(right - left, axis=-1))))
            methods[name] = MethodResult(name, frames, mean_fields(frames), multiply_adds, setup_seconds,
                                         description, jumps)
    finally:
        bar.close()
    sheet_index = mid_interval_index(times, is_key)
    result = ExperimentResult(
        settings, methods, times, is_key, camera.describe(), f"{scene.path.name} animation {animation.name!r}",
        mesh.vertex_count, mesh.triangle_count, float(np.median(render_seconds)) if render_seconds else float("nan"),
        reference_images, method_images, sheet_index, wheel_crop=None, animation=animation.name,
    )
    result.elapsed_seconds = time_module.perf_counter() - started
    return result


def export_jeep_motion(path, settings: ExperimentSettings):
    """The jeep experiment's motion (every wheel turning, the model driving towards -z) as a glTF
    animation ``drive`` of the mesh, written with ``save_gltf``; one key interval is one second.

    LINEAR keys, at least 8 per key interval and at most 90 degrees of wheel turn apart: slerp between
    them is the uniform turn itself, so the file's animation is the experiment's exact motion.
    """
    from raster.gltf_writer import Clip, ClipChannel, save_gltf

    from .motion import RollingMotion, check_parts
    from .sequence import load_mesh

    mesh = load_mesh(settings.model)
    motion = RollingMotion(settings.angle, settings.step)
    check_parts(mesh, motion.part_names, "the experiment's motion (every wheel turns)")
    per_interval = max(8, int(np.ceil(abs(settings.angle) / 90.0)))
    times = np.linspace(0.0, settings.keys - 1.0, (settings.keys - 1) * per_interval + 1)
    poses = [motion.pose(t) for t in times]
    channels = []
    for wheel in motion.part_names:
        half = np.radians([pose.part_angles_deg[wheel] for pose in poses]) / 2.0
        zeros = np.zeros_like(half)
        channels.append(ClipChannel(wheel, "rotation", times, np.column_stack([np.sin(half), zeros, zeros, np.cos(half)])))
    channels.append(ClipChannel("root", "translation", times, np.array([pose.translation for pose in poses])))
    return save_gltf(mesh, path, animation=Clip("drive", channels))
