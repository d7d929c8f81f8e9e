"""The animator's controls of a keyframe file: part orientations, scales and parents, per-key timing,
camera and light keys, looping and the video output.  ``tweenlab.spec`` parses the base format and
calls ``parse_animation`` for these fields; ``tweenlab.pose`` evaluates them.

The fields (all optional; a file without them renders exactly as before)::

    loop = true                 # periodic ends for every track: the last key must equal the first
    video = "drive.mp4"         # or a table: video = { path = "drive.mp4", crf = 18, codec = "h264" }

    [parts.frw]                 # static structure: a part's parent (its transform applies first)
    parent = "rsteer"

    [light]                     # the directional light and ambient term, fixed ...
    direction = [-0.35, 0.8, -0.5]
    ambient = 0.35
    [[light.keys]]              # ... or keyed (same methods, same per-key controls as the model keys)
    time = 0.0
    direction = [-1.0, 1.0, 0.0]
    ambient = 0.2

    [[keys]]
    time = 0.0
    interpolation = "linear"    # method of the interval leaving this key (default: the sequence's)
    ease = "in-out"             # none | in | out | in-out: retimes the interval leaving this key
    hold = 0.25                 # seconds this key's value is held before that interval starts
    [keys.parts.rsteer]         # a part's orientation and scale at this key, in one of three forms:
    axis = [0.0, 1.0, 0.0]      #   axis-angle (degrees) ...
    angle = 20.0
    # euler = [10.0, 20.0, 0.0] #   ... Euler angles (degrees) with order = "XYZ" (extrinsic: x first) ...
    # quaternion = [1.0, 0.0, 0.0, 0.0]   # ... or a quaternion (w, x, y, z)
    scale = 1.5                 # one number or three

Every orientation becomes a unit quaternion here, once: Euler angles never reach the interpolation
(``tweenlab.pose`` interpolates quaternions with slerp or squad).  ``order = "XYZ"`` means
extrinsic rotations about the fixed axes, x first: ``R = R_z R_y R_x`` (Blender's convention;
three.js's intrinsic "XYZ" is our "ZYX").  A quaternion key reaches the next along the shorter
arc, so two axis-angle keys about one axis may differ by less than 180 degrees (checked); a wheel
that rolls further per key keeps its roll in ``rotations`` (degrees about x, any size).

Errors are ``SpecError`` naming the file and the field, as in ``tweenlab.spec``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: Per-key easing of the interval leaving a key: (ease_in, ease_out) fractions of ``interp.ease_in_out``.
EASES = {"none": (0.0, 0.0), "in": (1.0, 0.0), "out": (0.0, 1.0), "in-out": (0.5, 0.5)}
#: Interval methods a key may ask for (``clamped`` needs end slopes a file does not give).
KEY_METHODS = ("step", "linear", "catmull-rom", "catmull-rom-centripetal", "catmull-rom-chordal", "bspline",
               "bspline-interp", "natural", "kochanek-bartels")
EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
VIDEO_CODECS = ("h264", "vp9")
#: Fields these controls add to the base format's tables.
TOP_LEVEL_FIELDS = {"loop", "video", "parts", "light"}
KEY_TIMING_FIELDS = {"interpolation", "ease", "hold"}
KEY_FIELDS = KEY_TIMING_FIELDS | {"parts"}
CAMERA_KEY_FIELDS = KEY_TIMING_FIELDS | {"up", "fov"}
PART_KEY_FIELDS = {"axis", "angle", "euler", "order", "quaternion", "scale"}
PART_FIELDS = {"parent"}
LIGHT_FIELDS = {"direction", "ambient", "keys"}
LIGHT_KEY_FIELDS = KEY_TIMING_FIELDS | {"time", "direction", "ambient"}
VIDEO_FIELDS = {"path", "crf", "codec"}


@dataclass(frozen=True)
class KeyTiming:
    """How the interval leaving a key is played: its method (None: the sequence's), easing and hold (s)."""

    interpolation: str | None = None
    ease: str = "none"
    hold: float = 0.0


@dataclass(frozen=True)
class PartKey:
    """A part's orientation (unit quaternion w, x, y, z; None: not keyed) and scale (None: not keyed) at one key."""

    quaternion: tuple[float, float, float, float] | None = None
    scale: tuple[float, float, float] | None = None
    #: Axis-angle keys remember their axis and degrees, to check that consecutive keys turn < 180 degrees.
    axis_angle: tuple[tuple[float, float, float], float] | None = None


@dataclass(frozen=True)
class LightKey:
    """The light at one time: direction towards the light (world space) and ambient fraction."""

    time: float
    direction: tuple[float, float, float]
    ambient: float
    timing: KeyTiming = KeyTiming()


@dataclass(frozen=True)
class LightSpec:
    """A fixed light (``direction``, ``ambient``) or keyed (``keys``)."""

    direction: tuple[float, float, float] = (-0.35, 0.8, -0.5)
    ambient: float = 0.35
    keys: tuple[LightKey, ...] = ()


@dataclass(frozen=True)
class VideoSpec:
    """A video file to write beside the frames (path relative to the output folder unless absolute)."""

    path: str
    crf: int = 18
    codec: str | None = None  # None: the container's (h264 in .mp4/.mkv, vp9 in .webm)


@dataclass(frozen=True)
class AnimationSpec:
    """The controls above, one entry per ``keys[i]`` / ``camera.keys[i]`` where per key."""

    key_timing: tuple[KeyTiming, ...] = ()
    part_keys: tuple[dict[str, PartKey], ...] = ()
    parents: dict[str, str] = field(default_factory=dict)
    camera_timing: tuple[KeyTiming, ...] = ()
    camera_up: tuple[tuple[float, float, float] | None, ...] = ()
    camera_fov: tuple[float | None, ...] = ()
    light: LightSpec | None = None
    loop: bool = False
    video: VideoSpec | None = None

    @property
    def rotated_parts(self) -> tuple[str, ...]:
        """Parts whose orientation is keyed (sorted)."""
        return tuple(sorted({name for keys in self.part_keys for name, key in keys.items() if key.quaternion}))

    @property
    def scaled_parts(self) -> tuple[str, ...]:
        """Parts whose scale is keyed (sorted)."""
        return tuple(sorted({name for keys in self.part_keys for name, key in keys.items() if key.scale}))

    @property
    def is_plain(self) -> bool:
        """True when nothing here changes the pose, camera or light: the base format's pipeline applies."""
        timed = any(timing != KeyTiming() for timing in self.key_timing + self.camera_timing)
        camera_keyed = any(value is not None for value in self.camera_up + self.camera_fov)
        return not (timed or camera_keyed or self.rotated_parts or self.scaled_parts or self.parents
                    or self.light is not None or self.loop)


def parse_animation(checker, document: dict, part_names: tuple[str, ...]) -> AnimationSpec:
    """Read the controls from an already base-checked ``document`` (``checker`` is spec's ``_Checker``)."""
    raw_keys = document["keys"]
    key_timing = tuple(_timing(checker, entry, f"keys[{index}]") for index, entry in enumerate(raw_keys))
    _check_holds(checker, raw_keys, key_timing, "keys")
    part_keys = tuple(_part_keys(checker, entry, f"keys[{index}]") for index, entry in enumerate(raw_keys))
    _check_parts_in_every_key(checker, part_keys)
    parents = _parents(checker, document.get("parts", {}))
    camera_timing, camera_up, camera_fov = (), (), ()
    camera = document.get("camera")
    if isinstance(camera, dict) and isinstance(camera.get("keys"), list):
        raw_camera = camera["keys"]
        camera_timing = tuple(_timing(checker, entry, f"camera.keys[{index}]") for index, entry in enumerate(raw_camera))
        _check_holds(checker, raw_camera, camera_timing, "camera.keys")
        camera_up = tuple(tuple(checker.vector(entry["up"], f"camera.keys[{index}].up", 3)) if "up" in entry else None
                          for index, entry in enumerate(raw_camera))
        camera_fov = tuple(_fov(checker, entry, f"camera.keys[{index}]") for index, entry in enumerate(raw_camera))
    light = _light(checker, document["light"]) if "light" in document else None
    loop = document.get("loop", False)
    if not isinstance(loop, bool):
        checker.fail("loop", f"must be true or false, got {loop!r}")
    if loop and len(raw_keys) < 3:
        checker.fail("loop", f"a loop needs at least 3 keys (the last equal to the first), got {len(raw_keys)}")
    video = _video(checker, document["video"]) if "video" in document else None
    return AnimationSpec(key_timing, part_keys, parents, camera_timing, camera_up, camera_fov, light, loop, video)


def check_animation_parts(spec, mesh) -> None:
    """Raise ``SpecError`` naming the first part (keyed or a parent) the model lacks, or a parent cycle."""
    from .spec import SpecError

    animation = spec.animation
    known = ", ".join(mesh.part_names)
    for index, keys in enumerate(animation.part_keys):
        for name in keys:
            if name not in mesh.part_names:
                raise SpecError(f"{spec.source}: keys[{index}].parts.{name}: model {mesh.source or 'default jeep'} has "
                                f"no part {name!r}; its parts are {known}")
    for child, parent in animation.parents.items():
        for where, name in ((f"parts.{child}", child), (f"parts.{child}.parent", parent)):
            if name not in mesh.part_names:
                raise SpecError(f"{spec.source}: {where}: model {mesh.source or 'default jeep'} has no part {name!r}; "
                                f"its parts are {known}")


def _timing(checker, entry: dict, where: str) -> KeyTiming:
    interpolation = entry.get("interpolation")
    if interpolation is not None and interpolation not in KEY_METHODS:
        checker.fail(f"{where}.interpolation", f"{interpolation!r} is not one of {', '.join(KEY_METHODS)}")
    ease = entry.get("ease", "none")
    if ease not in EASES:
        checker.fail(f"{where}.ease", f"{ease!r} is not one of {', '.join(EASES)}")
    hold = 0.0
    if "hold" in entry:
        hold = checker.finite(entry["hold"], f"{where}.hold")
        if hold < 0:
            checker.fail(f"{where}.hold", f"must be at least 0 seconds, got {entry['hold']!r}")
    return KeyTiming(interpolation, ease, hold)


def _check_holds(checker, entries: list[dict], timings: tuple[KeyTiming, ...], name: str) -> None:
    """A hold must end before the next key starts (the last key's hold lengthens nothing: refused)."""
    for index, timing in enumerate(timings):
        if timing.hold == 0:
            continue
        if index == len(entries) - 1:
            checker.fail(f"{name}[{index}].hold", "the last key has no interval to hold into")
        start, stop = float(entries[index]["time"]), float(entries[index + 1]["time"])
        if not start + timing.hold < stop:
            checker.fail(f"{name}[{index}].hold", f"{timing.hold} s ends at {start + timing.hold}, not before "
                         f"{name}[{index + 1}].time = {stop}")


def _part_keys(checker, entry: dict, where: str) -> dict[str, PartKey]:
    table = entry.get("parts", {})
    if not isinstance(table, dict):
        checker.fail(f"{where}.parts", f"must be a table of part tables ([{where.split('[')[0]}.parts.NAME]), got {table!r}")
    result = {}
    for name, part in table.items():
        part_where = f"{where}.parts.{name}"
        if not isinstance(part, dict):
            checker.fail(part_where, f"must be a table (axis/angle, euler/order, quaternion, scale), got {part!r}")
        checker.unknown(part, PART_KEY_FIELDS, part_where)
        result[name] = _part_key(checker, part, part_where)
    return result


def _part_key(checker, part: dict, where: str) -> PartKey:
    forms = [form for form, fields in (("axis-angle", ("axis", "angle")), ("euler", ("euler", "order")),
                                         ("quaternion", ("quaternion",))) if any(name in part for name in fields)]
    if len(forms) > 1:
        checker.fail(where, f"give one rotation form, not {' and '.join(forms)}")
    quaternion = axis_angle = None
    if forms == ["axis-angle"]:
        for name in ("axis", "angle"):
            if name not in part:
                checker.fail(f"{where}.{name}", "missing (axis-angle needs axis and angle)")
        axis = np.array(checker.vector(part["axis"], f"{where}.axis", 3))
        length = float(np.linalg.norm(axis))
        if not length > 1e-12:
            checker.fail(f"{where}.axis", f"{part['axis']!r} has zero length")
        degrees = checker.finite(part["angle"], f"{where}.angle")
        quaternion = _axis_angle_quaternion(axis / length, degrees)
        axis_angle = (tuple(float(value) for value in axis / length), degrees)
    elif forms == ["euler"]:
        for name in ("euler", "order"):
            if name not in part:
                checker.fail(f"{where}.{name}", f"missing (Euler angles need euler and order, one of {', '.join(EULER_ORDERS)})")
        order = part["order"]
        if order not in EULER_ORDERS:
            checker.fail(f"{where}.order", f"{order!r} is not one of {', '.join(EULER_ORDERS)}")
        angles = checker.vector(part["euler"], f"{where}.euler", 3)
        quaternion = euler_quaternion(angles, order)
    elif forms == ["quaternion"]:
        values = np.array(checker.vector(part["quaternion"], f"{where}.quaternion", 4))
        length = float(np.linalg.norm(values))
        if not length > 1e-12:
            checker.fail(f"{where}.quaternion", f"{part['quaternion']!r} has zero length: no rotation")
        quaternion = tuple(float(value) for value in values / length)
    scale = None
    if "scale" in part:
        value = part["scale"]
        factors = [checker.finite(value, f"{where}.scale")] * 3 if not isinstance(value, list) else \
            checker.vector(value, f"{where}.scale", 3)
        if not all(factor > 0 for factor in factors):
            checker.fail(f"{where}.scale", f"must be positive (no mirroring or collapse), got {value!r}")
        scale = tuple(factors)
    return PartKey(quaternion, scale, axis_angle)


def _axis_angle_quaternion(axis_unit: np.ndarray, degrees: float) -> tuple[float, float, float, float]:
    """``(cos(a/2), sin(a/2) n)`` for the unit axis ``n`` and ``a`` in degrees."""
    half = math.radians(degrees) / 2.0
    return (math.cos(half), *(math.sin(half) * axis_unit).tolist())


def euler_quaternion(angles_deg, order: str) -> tuple[float, float, float, float]:
    """The quaternion of Euler angles ``(about x, about y, about z)`` in degrees, applied in ``order``
    about the fixed (extrinsic) axes: for ``"XYZ"``, ``q = q_z q_y q_x`` (``R = R_z R_y R_x``)."""
    import interp

    axes = {"X": (0, np.array([1.0, 0.0, 0.0])), "Y": (1, np.array([0.0, 1.0, 0.0])), "Z": (2, np.array([0.0, 0.0, 1.0]))}
    result = np.array([1.0, 0.0, 0.0, 0.0])
    for letter in order:  # each later rotation multiplies from the left: it is applied after
        index, axis = axes[letter]
        result = interp.multiply(np.array(_axis_angle_quaternion(axis, float(angles_deg[index]))), result)
    return tuple(float(value) for value in result)


def _check_parts_in_every_key(checker, part_keys: tuple[dict[str, PartKey], ...]) -> None:
    """A part rotated or scaled in one key is so in every key (it would snap otherwise); axis-angle keys
    about one axis turn less than 180 degrees from key to key (a quaternion takes the shorter arc)."""
    for attribute, label in (("quaternion", "a rotation"), ("scale", "a scale")):
        keyed = {name for keys in part_keys for name, key in keys.items() if getattr(key, attribute) is not None}
        for index, keys in enumerate(part_keys):
            absent = sorted(name for name in keyed if name not in keys or getattr(keys[name], attribute) is None)
            if absent:
                checker.fail(f"keys[{index}].parts", f"part(s) {', '.join(absent)} lack {label} that other keys give")
    for index in range(1, len(part_keys)):
        for name, key in part_keys[index].items():
            before = part_keys[index - 1][name].axis_angle
            if key.axis_angle is None or before is None or not np.allclose(before[0], key.axis_angle[0], atol=1e-9):
                continue
            turn = abs(key.axis_angle[1] - before[1])
            if turn >= 180.0:
                checker.fail(f"keys[{index}].parts.{name}.angle",
                             f"turns {turn:g} degrees from keys[{index - 1}]; a rotation key takes the shorter arc "
                             f"(< 180): add a key between them, or key a roll about x in rotations.{name} (any size)")


def _parents(checker, table: Any) -> dict[str, str]:
    if not isinstance(table, dict):
        checker.fail("parts", f"must be a table of part tables ([parts.NAME] parent = ...), got {table!r}")
    parents = {}
    for name, part in table.items():
        if not isinstance(part, dict):
            checker.fail(f"parts.{name}", f"must be a table, got {part!r}")
        checker.unknown(part, PART_FIELDS, f"parts.{name}")
        if "parent" in part:
            parent = part["parent"]
            if not isinstance(parent, str) or not parent:
                checker.fail(f"parts.{name}.parent", f"must be a part name, got {parent!r}")
            parents[name] = parent
    for start in parents:
        seen, name = [start], start
        while name in parents:
            name = parents[name]
            if name in seen:
                checker.fail(f"parts.{start}.parent", f"parents form a cycle: {' -> '.join(seen + [name])}")
            seen.append(name)
    return parents


def _fov(checker, entry: dict, where: str) -> float | None:
    if "fov" not in entry:
        return None
    fov = checker.finite(entry["fov"], f"{where}.fov")
    if not 0.0 < fov < 180.0:
        checker.fail(f"{where}.fov", f"{fov} must be in (0, 180) degrees")
    return fov


def _light_values(checker, table: dict, where: str, default_direction, default_ambient):
    direction = tuple(checker.vector(table.get("direction", list(default_direction)), f"{where}.direction", 3))
    if not any(direction):
        checker.fail(f"{where}.direction", "must not be the zero vector")
    ambient = checker.finite(table.get("ambient", default_ambient), f"{where}.ambient")
    if not 0.0 <= ambient <= 1.0:
        checker.fail(f"{where}.ambient", f"{ambient} must be in [0, 1]")
    return direction, ambient


def _light(checker, table: Any) -> LightSpec:
    if not isinstance(table, dict):
        checker.fail("light", f"must be a table, got {table!r}")
    checker.unknown(table, LIGHT_FIELDS, "light")
    default = LightSpec()
    direction, ambient = _light_values(checker, table, "light", default.direction, default.ambient)
    keys = []
    if "keys" in table:
        raw = table["keys"]
        if not isinstance(raw, list) or len(raw) < 2 or not all(isinstance(entry, dict) for entry in raw):
            checker.fail("light.keys", "must be an array of at least 2 tables ([[light.keys]])")
        timings = []
        for where, entry, time in checker.timed_entries(raw, LIGHT_KEY_FIELDS, "light.keys"):
            key_direction, key_ambient = _light_values(checker, entry, where, direction, ambient)
            timing = _timing(checker, entry, where)
            timings.append(timing)
            keys.append(LightKey(time, key_direction, key_ambient, timing))
        _check_holds(checker, raw, tuple(timings), "light.keys")
    return LightSpec(direction, ambient, tuple(keys))


def _video(checker, value: Any) -> VideoSpec:
    if isinstance(value, str):
        value = {"path": value}
    if not isinstance(value, dict):
        checker.fail("video", f"must be a file name (.mp4, .webm, .mkv) or a table {{ path, crf, codec }}, got {value!r}")
    checker.unknown(value, VIDEO_FIELDS, "video")
    path = value.get("path")
    if not isinstance(path, str) or not path:
        checker.fail("video.path", f"must be a file name ending in .mp4, .webm or .mkv, got {path!r}")
    from .video import CONTAINERS

    if not any(path.lower().endswith(suffix) for suffix in CONTAINERS):
        checker.fail("video.path", f"{path!r} must end in one of {', '.join(CONTAINERS)}")
    from .video import DEFAULT_CRF, MAX_CRF

    crf = checker.integer(value, "crf", "video", default=DEFAULT_CRF, low=0, high=MAX_CRF)
    codec = value.get("codec")
    if codec is not None and codec not in VIDEO_CODECS:
        checker.fail("video.codec", f"{codec!r} is not one of {', '.join(VIDEO_CODECS)}")
    from .video import VideoError, check_video_path

    try:
        check_video_path(path, codec)
    except VideoError as error:
        checker.fail("video.codec", str(error))
    return VideoSpec(path, crf, codec)
