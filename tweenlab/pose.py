"""Evaluating the animator's controls (``tweenlab.spec_keys``): keyed channels with per-key methods,
easing and holds; part orientations, scales and parents; camera and light over time.

A *channel* is one quantity keyed over time (the model's pose numbers, the part orientations, the
camera, the light).  On the interval ``[t_i, t_(i+1)]`` of length ``h_i`` the key ``i`` decides:

* the method: ``step`` holds ``Q_i``; ``linear`` and the cubic methods evaluate an ``interp.Track``
  built over *all* keys with that method (so a Catmull-Rom interval still sees its neighbours);
  orientations use ``interp.RotationTrack`` instead: ``slerp`` for linear, ``squad`` for the cubic
  methods (never Euler angles);
* the easing: the track is read at ``t_i + h_i e(u)``, ``u = (t - t_i) / h_i``, with ``e`` the
  trapezoidal retiming ``interp.ease_in_out`` (in: ``e(u) = u^2``, out: ``1 - (1 - u)^2``, in-out:
  accelerate over the first half, decelerate over the second); ``e(0) = 0`` and ``e(1) = 1`` so the
  keys are still passed;
* the hold: a key with ``hold = d`` is followed by a copy of itself at ``t_i + d`` and a ``step``
  interval between them; the key's method and easing apply from the copy on.

The sequence's ``ends`` apply to the vector channels; an orientation track takes its end keys'
orientation as end control points (``RotationTrack``: zero angular acceleration at the ends).
``loop = true`` makes every channel periodic (``ends = "periodic"``; times outside the keys wrap; the
orientation track sees the key before the last and the second key as the neighbours of the ends).
Otherwise times outside the keys are clamped.

A part's model matrix, with ``p`` its pivot, ``q`` its keyed orientation, ``a`` its angle about x
(``rotations``), ``s`` its scale, and its parent's matrix ``C_parent`` (identity without one)::

    L_part = T(p) R(q) R_x(a) S(s) T(-p)        C_part = C_parent L_part        M_part = T(translation) C_part

so a steered wheel rolls about its own axle (``R_x(a)`` first) and then turns with the steering.
Cost per frame: one 4x4 product chain per part, one 3x3 product per vertex of a moved part.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spec_keys import EASES, KeyTiming


@dataclass(frozen=True)
class FrameView:
    """What a frame is seen with beyond its camera: the keyed light (None: the settings'), and the parts'
    normal matrices (P, 3, 3) so gouraud/phong normals turn with posed parts (None: the model's normals)."""

    camera: object
    light_direction: tuple[float, float, float] | None = None
    ambient: float | None = None
    part_normal_matrices: np.ndarray | None = None

    def settings(self, settings):
        """``settings`` with this frame's light (``raster.render.RenderSettings`` is frozen: a copy)."""
        import dataclasses

        if self.light_direction is None:
            return settings
        return dataclasses.replace(settings, light_direction=self.light_direction, ambient=self.ambient)


class KeyedChannel:
    """Values keyed at times, each interval with its key's method, easing and hold (module docstring).

    ``KeyedChannel(times, values, timings, method, ends, loop, rotations=False)``; ``values`` has shape
    ``(K, ...)`` (quaternions ``(K, P, 4)`` when ``rotations``); ``channel(t)`` returns
    ``t.shape + values.shape[1:]``.
    """

    def __init__(self, times, values, timings, method: str, ends: str, loop: bool = False, rotations: bool = False):
        times = np.asarray(times, dtype=np.float64)
        values = np.asarray(values, dtype=np.float64)
        timings = list(timings) if timings else [KeyTiming()] * len(times)
        expanded_times, expanded_values, segments = [], [], []
        for index, (time, timing) in enumerate(zip(times, timings)):
            own = (timing.interpolation or method, timing.ease)
            expanded_times.append(time)
            expanded_values.append(values[index])
            if timing.hold > 0:
                segments.append(("step", "none"))
                expanded_times.append(time + timing.hold)
                expanded_values.append(values[index])
            segments.append(own)
        self.times = np.array(expanded_times)
        self.values = np.stack(expanded_values)
        self.segments = segments[: len(self.times) - 1]
        self.loop = loop
        self.rotations = rotations
        ends = "periodic" if loop else ends
        self.tracks = {}
        for name in sorted({segment_method for segment_method, _ in self.segments} - {"step"}):
            self.tracks[name] = self._track(name, ends)

    def _track(self, method: str, ends: str):
        import interp

        if not self.rotations:
            return interp.Track(self.times, self.values, method=method, ends=ends)
        rotation_method = "slerp" if method == "linear" else "squad"
        if not self.loop:
            return interp.RotationTrack(self.times, self.values, method=rotation_method)
        # Periodic: the keys before the first and after the last are the loop's own neighbours.
        span = self.times[-1] - self.times[0]
        times = np.concatenate([[self.times[-2] - span], self.times, [self.times[1] + span]])
        values = np.concatenate([self.values[-2:-1], self.values, self.values[1:2]])
        return interp.RotationTrack(times, values, method=rotation_method)

    def __call__(self, t) -> np.ndarray:
        import interp

        t = np.asarray(t, dtype=np.float64)
        flat = t.ravel()
        first, last = self.times[0], self.times[-1]
        if self.loop:
            flat = first + np.mod(flat - first, last - first)
        else:
            flat = np.clip(flat, first, last)
        segment = np.clip(np.searchsorted(self.times, flat, side="right") - 1, 0, len(self.times) - 2)
        steps = np.diff(self.times)
        fraction = (flat - self.times[segment]) / steps[segment]
        result = np.empty((flat.shape[0],) + self.values.shape[1:])
        for kind in set(self.segments):
            method, ease = kind
            mask = np.array([self.segments[index] == kind for index in segment], dtype=bool)
            if not mask.any():
                continue
            if method == "step":
                result[mask] = self.values[segment[mask] + (fraction[mask] >= 1.0)]
                continue
            read = flat[mask]
            if ease != "none":
                ease_in, ease_out = EASES[ease]
                read = self.times[segment[mask]] + steps[segment[mask]] * interp.ease_in_out(fraction[mask], ease_in, ease_out)
            result[mask] = self.tracks[method](read)
        return result.reshape(t.shape + self.values.shape[1:])


def check_closed(spec, name: str, first, last) -> None:
    """``loop = true``: the last key of ``name`` must repeat its first (a ``SpecError`` otherwise)."""
    from .spec import SpecError

    first, last = np.asarray(first, float), np.asarray(last, float)
    scale = max(1.0, float(np.max(np.abs(first), initial=0.0)))
    if first.shape != last.shape or np.any(np.abs(first - last) > 1e-9 * scale):
        raise SpecError(f"{spec.source}: {name}: loop = true needs the last key to repeat the first "
                        f"(they differ by up to {float(np.max(np.abs(first - last))):g})")


@dataclass
class PoseModel:
    """The pose channels of a spec for one mesh: translation, angles about x, scales, orientations, parents."""

    spec: object
    mesh: object
    channel: KeyedChannel
    orientation: KeyedChannel | None
    angle_parts: tuple[str, ...]
    scale_parts: tuple[str, ...]
    rotated_parts: tuple[str, ...]

    @classmethod
    def build(cls, spec, mesh, method: str, ends: str) -> "PoseModel":
        animation = spec.animation
        angle_parts, scale_parts, rotated_parts = spec.part_names, animation.scaled_parts, animation.rotated_parts
        rows, quaternions = [], []
        for key, part_keys in zip(spec.keys, animation.part_keys):
            scales = [value for name in scale_parts for value in part_keys[name].scale]
            rows.append([*key.translation, *(key.rotations[name] for name in angle_parts), *scales])
            quaternions.append([part_keys[name].quaternion for name in rotated_parts])
        rows = np.array(rows, dtype=np.float64)
        if animation.loop:
            check_closed(spec, f"keys[{len(rows) - 1}]", rows[0], rows[-1])
        timings = animation.key_timing
        channel = KeyedChannel(spec.key_times, rows, timings, method, ends, animation.loop)
        orientation = None
        if rotated_parts:
            keys = np.array(quaternions, dtype=np.float64)
            if animation.loop:
                same = np.abs(np.sum(keys[0] * keys[-1], axis=-1))  # q and -q are one orientation
                check_closed(spec, f"keys[{len(keys) - 1}].parts", np.ones_like(same), same)
            orientation = KeyedChannel(spec.key_times, keys, timings, method, ends, animation.loop, rotations=True)
        return cls(spec, mesh, channel, orientation, angle_parts, scale_parts, rotated_parts)

    def part_matrices(self, time: float) -> np.ndarray:
        """``M_part`` (P, 4, 4) at ``time`` (module docstring)."""
        row = self.channel(np.array([time]))[0]
        quaternions = self.orientation(np.array([time]))[0] if self.orientation is not None else None
        return self.matrices_from(row, quaternions)

    def matrices_from(self, row: np.ndarray, quaternions: np.ndarray | None) -> np.ndarray:
        """``M_part`` from a pose row ``[translation, angles, scales]`` and orientations ``(P_rotated, 4)``."""
        import interp
        from raster.transforms import rotation_x, scaling, translate

        mesh = self.mesh
        angle_count = len(self.angle_parts)
        angles = dict(zip(self.angle_parts, row[3:3 + angle_count]))
        scales = row[3 + angle_count:].reshape(-1, 3)
        scale_of = dict(zip(self.scale_parts, scales))
        rotation_of = {}
        if quaternions is not None:
            for name, matrix in zip(self.rotated_parts, interp.to_matrix(quaternions)):
                rotation = np.eye(4)
                rotation[:3, :3] = matrix
                rotation_of[name] = rotation
        local = []
        for part, name in enumerate(mesh.part_names):
            pivot = np.asarray(mesh.part_pivots[part], dtype=np.float64)
            matrix = np.eye(4)
            if name in rotation_of:
                matrix = matrix @ rotation_of[name]
            if name in angles:
                matrix = matrix @ rotation_x(float(angles[name]))
            if name in scale_of:
                matrix = matrix @ scaling(scale_of[name])
            local.append(translate(pivot) @ matrix @ translate(-pivot))
        parents = self.spec.animation.parents
        composed: dict[str, np.ndarray] = {}

        def chain(name: str) -> np.ndarray:
            if name not in composed:
                own = local[mesh.part_index(name)]
                composed[name] = chain(parents[name]) @ own if name in parents else own
            return composed[name]

        offset = translate(row[:3])
        return np.stack([offset @ chain(name) for name in mesh.part_names])

    def verts_world(self, time: float) -> np.ndarray:
        """World-space vertices (V, 3) at ``time``."""
        return pose_with_matrices(self.mesh, self.part_matrices(time))

    def key_verts(self) -> np.ndarray:
        """World-space vertices at every key (K, V, 3): the keys' own poses, no interpolation."""
        animation = self.spec.animation
        meshes = []
        for index, key in enumerate(self.spec.keys):
            scales = [value for name in self.scale_parts for value in animation.part_keys[index][name].scale]
            row = np.array([*key.translation, *(key.rotations[name] for name in self.angle_parts), *scales], float)
            quaternions = (np.array([animation.part_keys[index][name].quaternion for name in self.rotated_parts])
                           if self.rotated_parts else None)
            meshes.append(pose_with_matrices(self.mesh, self.matrices_from(row, quaternions)))
        return np.stack(meshes)


def pose_with_matrices(mesh, matrices: np.ndarray) -> np.ndarray:
    """Each vertex moved by its part's 4x4 matrix: ``v_world = M[:3, :3] v + M[:3, 3]``."""
    verts_model = np.asarray(mesh.positions, dtype=np.float64)
    linear = matrices[mesh.vertex_parts, :3, :3]
    return np.einsum("vij,vj->vi", linear, verts_model) + matrices[mesh.vertex_parts, :3, 3]


def loop_frames(frames):
    """A looping sequence's schedule: the frame at the last key (a repeat of the first) is left out, so the
    animation file plays on from the last in-between to the first frame without showing one pose twice."""
    from .frame_schedule import Schedule

    if len(frames) < 2 or not frames.is_key[-1]:
        return frames
    return Schedule(frames.times[:-1], frames.is_key[:-1], frames.durations_ms[:-1])


@dataclass
class SequenceAnimation:
    """Everything a frame needs from a spec: ``verts_world(time)`` and ``views[index]`` (a Camera or a FrameView)."""

    verts_world: object
    views: list
    key_points: np.ndarray
    #: ``time -> (P, 3, 3)`` normal matrices of the posed parts (pose interpolation), else None.
    normal_matrices: object = None

    def view(self, index: int, time: float):
        """The camera of frame ``index`` (a ``FrameView`` when it carries a light or part normals)."""
        view = self.views[index]
        if self.normal_matrices is None:
            return view
        if not isinstance(view, FrameView):
            view = FrameView(view)
        return FrameView(view.camera, view.light_direction, view.ambient, self.normal_matrices(time))


def animate(spec, mesh, times: np.ndarray, method: str, ends: str, interpolate: str, aspect: float) -> SequenceAnimation:
    """The frame inputs of ``render_sequence``: the base pipeline for a plain spec (byte for byte as
    before), this module's channels when the spec uses any of ``tweenlab.spec_keys``' controls."""
    from raster.option_names import NORMAL_SHADINGS

    from .motion import pose_mesh
    from .sequence import frame_vertices, key_tracks_pose, key_tracks_vertices, spec_cameras, spec_poses

    animation = getattr(spec, "animation", None)
    if animation is None or animation.is_plain:
        poses = spec_poses(spec)
        part_names = spec.part_names
        if interpolate == "vertices":
            track = key_tracks_vertices(mesh, poses, spec.key_times, method, ends)
        else:
            track = key_tracks_pose(poses, spec.key_times, part_names, method, ends)
        key_points = np.concatenate([pose_mesh(mesh, pose) for pose in poses])
        cameras = spec_cameras(spec, times, method, ends, key_points, aspect)
        return SequenceAnimation(lambda time: frame_vertices(mesh, track, time, interpolate, part_names), cameras,
                                 key_points)
    import interp

    from .spec import SpecError

    try:
        model = PoseModel.build(spec, mesh, method, ends)
        key_verts = model.key_verts()
        if interpolate == "vertices":
            channel = KeyedChannel(spec.key_times, key_verts, animation.key_timing, method, ends, animation.loop)
            verts_world = lambda time: channel(np.array([time]))[0]  # noqa: E731 (a small closure reads best)
        else:
            verts_world = model.verts_world
        key_points = key_verts.reshape(-1, 3)
        cameras = animated_cameras(spec, times, method, ends, key_points, aspect)
        directions = ambients = None
        if animation.light is not None:
            directions, ambients = animated_light(spec, times, method, ends)
    except interp.TrackError as error:  # a per-key method that cannot take these ends (natural with a loop, ...)
        raise SpecError(f"{spec.source}: keys: {error}") from None
    views = cameras
    if directions is not None:
        views = [FrameView(camera, tuple(map(float, direction)), float(ambient))
                 for camera, direction, ambient in zip(cameras, directions, ambients)]
    normal_matrices = None
    if interpolate == "pose" and spec.shading in NORMAL_SHADINGS:
        from raster.transforms import normal_matrices as inverse_transposes

        normal_matrices = lambda time: inverse_transposes(model.part_matrices(time))  # noqa: E731
    return SequenceAnimation(verts_world, views, key_points, normal_matrices)


def animated_cameras(spec, times, method: str, ends: str, points_world: np.ndarray, aspect: float) -> list:
    """A camera per frame: eye, target, up and fov keyed (up renormalised), with the per-key controls."""
    from raster.camera import Camera

    from .sequence import camera_limits, spec_cameras

    camera_spec, animation = spec.camera, spec.animation
    if camera_spec is None or len(camera_spec.keys) < 2:
        return spec_cameras(spec, times, method, ends, points_world, aspect)
    rows = [[*key.eye, *key.target, *(up or camera_spec.up), fov or camera_spec.fov]
            for key, up, fov in zip(camera_spec.keys, animation.camera_up, animation.camera_fov)]
    rows = np.array(rows, dtype=np.float64)
    if animation.loop:
        check_closed(spec, f"camera.keys[{len(rows) - 1}]", rows[0], rows[-1])
    key_times = np.array([key.time for key in camera_spec.keys])
    channel = KeyedChannel(key_times, rows, animation.camera_timing, method, ends, animation.loop)
    cameras = []
    for row in channel(np.asarray(times, float)):
        up = row[6:9] / np.linalg.norm(row[6:9])
        near, far = camera_limits(camera_spec, points_world, row[:3])
        fov = float(np.clip(row[9], 1e-3, 179.0))  # a cubic may overshoot a key's fov a little
        cameras.append(Camera(tuple(map(float, row[:3])), tuple(map(float, row[3:6])), tuple(map(float, up)), fov,
                              near, far))
    return cameras


def animated_light(spec, times, method: str, ends: str) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame light direction (unit, world space) and ambient (clipped to [0, 1]) from ``[light]``."""
    light, animation = spec.animation.light, spec.animation
    times = np.asarray(times, float)
    if len(light.keys) < 2:
        direction = np.asarray(light.direction, float) / np.linalg.norm(light.direction)
        return np.repeat(direction[None], len(times), axis=0), np.full(len(times), light.ambient)
    rows = np.array([[*key.direction, key.ambient] for key in light.keys], dtype=np.float64)
    if animation.loop:
        check_closed(spec, f"light.keys[{len(rows) - 1}]", rows[0], rows[-1])
    key_times = np.array([key.time for key in light.keys])
    channel = KeyedChannel(key_times, rows, [key.timing for key in light.keys], method, ends, animation.loop)
    sampled = channel(times)
    directions = sampled[:, :3] / np.linalg.norm(sampled[:, :3], axis=1, keepdims=True)
    return directions, np.clip(sampled[:, 3], 0.0, 1.0)
