"""glTF 2.0 animations evaluated with ``interp``: channels, samplers, and the posed scene at any time.

A channel drives one node's ``translation``, ``rotation``, ``scale`` or morph ``weights`` with a
sampler (key times ``t_k``, key values, a mode).  The modes, as the specification's Appendix C
states them (``td = t_{k+1} - t_k``, ``u = (t - t_k) / td``):

* ``STEP``: ``v_k`` for ``t_k <= t < t_{k+1}`` (``interp.Track`` method ``step``).
* ``LINEAR``: ``(1 - u) v_k + u v_{k+1}`` (``linear``); for rotations the shortest-arc slerp
  ``interp.slerp(q_k, q_{k+1}, u)`` (the sign of ``q_{k+1}`` is flipped when ``q_k . q_{k+1} < 0``).
* ``CUBICSPLINE``: each key stores (in-tangent ``a_k``, value ``v_k``, out-tangent ``b_k``), tangents
  per second; ``p(u) = (2u^3-3u^2+1) v_k + td (u^3-2u^2+u) b_k + (-2u^3+3u^2) v_{k+1} + td (u^3-u^2) a_{k+1}``
  -- ``interp.Track(method="hermite", tangents=(a, b))``; rotations are normalised after the cubic.

Before the first key and after the last the value holds (the tracks clamp).  A sampler with one
key is constant.  Nodes a channel does not drive keep their rest TRS.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from interp import Track, slerp

from .gltf_container import Document, GltfWarning
from .mesh import ModelFormatError

PATHS = ("translation", "rotation", "scale", "weights")
MODES = ("STEP", "LINEAR", "CUBICSPLINE")
#: Track method per glTF sampler mode (rotations under LINEAR use slerp instead).
TRACK_METHODS = {"STEP": "step", "LINEAR": "linear", "CUBICSPLINE": "hermite"}


class AnimationError(ModelFormatError):
    """An animation that does not exist or a time that is not a number."""


@dataclass
class Sampler:
    """Key times (K,), key values (K, C), and for CUBICSPLINE the in/out tangents (K, C)."""

    times: np.ndarray
    values: np.ndarray
    mode: str
    in_tangents: np.ndarray | None = None
    out_tangents: np.ndarray | None = None
    _track: Track | None = field(default=None, repr=False)

    def evaluate(self, t: np.ndarray, rotation: bool = False) -> np.ndarray:
        """Values at the times ``t`` (M,) -> (M, C)."""
        t = np.asarray(t, dtype=np.float64).reshape(-1)
        if len(self.times) == 1:
            return np.repeat(self.values[:1], len(t), axis=0)
        if rotation and self.mode == "LINEAR":
            clamped = np.clip(t, self.times[0], self.times[-1])
            k = np.clip(np.searchsorted(self.times, clamped, side="right") - 1, 0, len(self.times) - 2)
            u = (clamped - self.times[k]) / (self.times[k + 1] - self.times[k])
            return slerp(self.values[k], self.values[k + 1], u)
        if self._track is None:
            tangents = (self.in_tangents, self.out_tangents) if self.mode == "CUBICSPLINE" else None
            self._track = Track(self.times, self.values, TRACK_METHODS[self.mode], tangents=tangents)
        values = self._track(t)
        if rotation:
            length = np.linalg.norm(values, axis=-1, keepdims=True)
            values = values / np.where(length > 0, length, 1.0)
        return values


@dataclass
class Channel:
    node: int
    path: str
    sampler: int


@dataclass
class Animation:
    name: str
    index: int
    channels: list[Channel]
    samplers: list[Sampler]

    @property
    def start(self) -> float:
        return min(float(s.times[0]) for s in self.samplers) if self.samplers else 0.0

    @property
    def end(self) -> float:
        return max(float(s.times[-1]) for s in self.samplers) if self.samplers else 0.0

    @property
    def duration(self) -> float:
        return self.end - self.start

    def key_times(self) -> np.ndarray:
        """Every key time of every sampler, sorted, unique."""
        return np.unique(np.concatenate([s.times for s in self.samplers])) if self.samplers else np.zeros(1)

    def node_values(self, t: float) -> dict[tuple[int, str], np.ndarray]:
        """{(node, path): value} at time ``t`` for every channel."""
        return {(c.node, c.path): self.samplers[c.sampler].evaluate(np.array([t]), c.path == "rotation")[0]
                for c in self.channels}


def local_matrices_at(scene, animation: Animation | None, t: float):
    """(local matrices (N, 4, 4), morph weights {node: (K,)}) of the scene at time ``t``."""
    if animation is None:
        return scene.rest_local_matrices(), {}
    values = animation.node_values(t)
    driven: dict[int, dict[str, np.ndarray]] = {}
    weights: dict[int, np.ndarray] = {}
    for (node, path), value in values.items():
        if path == "weights":
            weights[node] = value
        else:
            driven.setdefault(node, {})[path] = value
    local = scene.rest_local_matrices()
    for node, paths in driven.items():
        local[node] = scene.nodes[node].local_matrix(paths.get("translation"), paths.get("rotation"), paths.get("scale"))
    return local, weights


def pose_at(scene, animation: Animation | None, t: float) -> np.ndarray:
    """``verts_world`` (V, 3) of the scene at time ``t`` of ``animation`` (None: the rest pose)."""
    from .gltf_scene import pose_scene

    local, weights = local_matrices_at(scene, animation, t)
    return pose_scene(scene, local, weights)[0]


def find_animation(scene, which: str | int) -> Animation:
    """The animation named ``which`` or with that index; AnimationError listing them otherwise."""
    animations = scene.animations
    if not animations:
        raise AnimationError(f"{scene.path}: the model has no animation")
    text = str(which).strip()
    if text.isdigit():
        index = int(text)
        if index < len(animations):
            return animations[index]
    for animation in animations:
        if animation.name == text:
            return animation
    names = ", ".join(f"{a.index}: {a.name!r}" for a in animations)
    raise AnimationError(f"{scene.path}: no animation {which!r}; animations are {names}")


def _sampler(document: Document, animation_index: int, index: int, spec: dict, path: str, width: int) -> Sampler:
    where = f"animations[{animation_index}].samplers[{index}]"
    mode = document.get(spec, "interpolation", where, str, "LINEAR")
    if mode not in MODES:
        raise document.error(f"{where}.interpolation", f"expected one of {', '.join(MODES)}, found {mode!r}")
    input_index = document.index(spec, "input", where, "accessors")
    output_index = document.index(spec, "output", where, "accessors")
    times = document.accessor(input_index, f"{where}.input")
    if times.ndim != 1 or times.dtype.kind != "f":
        raise document.error(f"accessors[{input_index}]", "animation input must be SCALAR floats")
    times = times.astype(np.float64)
    if not np.all(np.isfinite(times)):
        raise document.error(f"accessors[{input_index}]", "animation key times must be finite")
    if np.any(np.diff(times) <= 0):
        bad = int(np.argmax(np.diff(times) <= 0)) + 1
        raise document.error(f"accessors[{input_index}]", f"key times must increase: [{bad}] = {times[bad]} <= [{bad - 1}] = {times[bad - 1]}")
    output = document.accessor(output_index, f"{where}.output").astype(np.float64)
    if not np.all(np.isfinite(output)):
        raise document.error(f"accessors[{output_index}]", "animation values must be finite")
    per_key = 3 if mode == "CUBICSPLINE" else 1
    flat = output.reshape(len(output), -1)
    if path == "weights":
        flat = flat.reshape(-1, 1)
        if len(flat) % width:
            raise document.error(f"accessors[{output_index}].count", f"{len(flat)} weights is not a multiple of {width} targets")
    if flat.shape[1] != (1 if path == "weights" else width):
        raise document.error(f"accessors[{output_index}].type", f"{path} needs {width}-component values, found {flat.shape[1]}")
    flat = flat.reshape(-1, width)
    if len(flat) != len(times) * per_key:
        raise document.error(f"accessors[{output_index}].count",
                             f"{len(flat)} values for {len(times)} keys x {per_key} ({mode}, {path}); expected {len(times) * per_key}")
    if mode == "CUBICSPLINE":
        grouped = flat.reshape(len(times), 3, width)
        return Sampler(times=times, values=grouped[:, 1].copy(), mode=mode, in_tangents=grouped[:, 0].copy(),
                       out_tangents=grouped[:, 2].copy())
    return Sampler(times=times, values=flat.copy(), mode=mode)


def read_animations(document: Document, nodes, primitives) -> list[Animation]:
    targets_of: dict[int, int] = {}
    for primitive in primitives:
        if primitive.target_positions is not None:
            targets_of[primitive.node] = len(primitive.target_positions)
    animations = []
    for animation_index, spec in enumerate(document.array("animations")):
        where = f"animations[{animation_index}]"
        name = document.get(spec, "name", where, str, "") or f"animation{animation_index}"
        sampler_specs = document.get(spec, "samplers", where, list)
        channel_specs = document.get(spec, "channels", where, list)
        uses: dict[int, str] = {}
        channels = []
        for channel_index, channel in enumerate(channel_specs):
            channel_where = f"{where}.channels[{channel_index}]"
            if not isinstance(channel, dict):
                raise document.error(channel_where, "expected an object")
            sampler = document.get(channel, "sampler", channel_where, int)
            if not 0 <= sampler < len(sampler_specs) or not isinstance(sampler_specs[sampler], dict):
                raise document.error(f"{channel_where}.sampler", f"index {sampler} out of range ({len(sampler_specs)} samplers)")
            target = document.get(channel, "target", channel_where, dict)
            path = document.get(target, "path", f"{channel_where}.target", str)
            node = document.index(target, "node", f"{channel_where}.target", "nodes", None)
            if path not in PATHS or node is None:
                warnings.warn(f"{document.path}: {channel_where}: target path {path!r} (node {node}) is not one we animate; skipped",
                              GltfWarning, stacklevel=3)
                continue
            if nodes[node].matrix is not None:
                raise document.error(f"{channel_where}.target.node", f"node {node} has a matrix; only TRS nodes may be animated")
            if path == "weights" and node not in targets_of:
                raise document.error(f"{channel_where}.target.node", f"node {node} has no morph targets to weigh")
            if uses.get(sampler, path) != path:
                raise document.error(f"{channel_where}.sampler", f"sampler {sampler} drives both {uses[sampler]} and {path}")
            uses[sampler] = path
            channels.append(Channel(node=node, path=path, sampler=sampler))
        widths = {"translation": 3, "rotation": 4, "scale": 3}
        samplers: list[Sampler | None] = [None] * len(sampler_specs)
        for channel in channels:
            if samplers[channel.sampler] is None:
                width = targets_of[channel.node] if channel.path == "weights" else widths[channel.path]
                samplers[channel.sampler] = _sampler(document, animation_index, channel.sampler,
                                                     sampler_specs[channel.sampler], channel.path, width)
        # Samplers no channel uses are dropped; channels point at the kept ones.
        kept = [i for i, s in enumerate(samplers) if s is not None]
        remap = {old: new for new, old in enumerate(kept)}
        for channel in channels:
            channel.sampler = remap[channel.sampler]
        animations.append(Animation(name=name, index=animation_index, channels=channels,
                                    samplers=[samplers[i] for i in kept]))
    return animations
