"""Keyframe files for ``tweenlab render``: TOML in, a checked ``SequenceSpec`` out.

A spec names a model, an output size and frame rate, an optional camera (fixed,
or keyed: eye and target over time) and at least two keys, each with a time
(seconds), a translation of the whole model and per-part rotations (degrees
about the x axis through the part's pivot)::

    model = "default"          # the embedded jeep, or a path relative to this file
    fps = 24                   # frames per second of the output
    width = 784
    height = 364
    shading = "none"           # none | flat | gouraud | phong
    ssaa = 1
    method = "catmull-rom"     # optional defaults for the command line
    ends = "extrapolate"

    [camera]                   # optional: omitted, a camera framing every key pose
    eye = [24.0, 10.0, 18.0]
    target = [0.0, 2.0, -4.0]
    up = [0.0, 1.0, 0.0]
    fov = 35.0
    near = 0.5
    far = 300.0

    [[camera.keys]]            # optional: eye and target over time (seconds)
    time = 0.0
    eye = [24.0, 10.0, 18.0]
    target = [0.0, 2.0, 0.0]

    [[keys]]
    time = 0.0
    translation = [0.0, 0.0, 0.0]
    rotations = { frw = 0.0, rrw = 0.0, flw = 0.0, rlw = 0.0 }

The animator's controls (part orientations as axis-angle, Euler angles with a stated order or
quaternions; part scales and parents; per-key interpolation, easing and holds; camera up/fov and
light keys; ``loop``; ``video``) are described and parsed in ``tweenlab.spec_keys``.

Every error is a ``SpecError`` (a ``ValueError``) whose message starts with the
file and names the field, e.g. ``drive.toml: keys[2].time: 1.0 is not after
keys[1].time = 1.0``.  Parts are checked against the model later
(``check_model_parts``), once the model is loaded.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import spec_keys
from .lazy_names import ImportedNames

#: raster.option_names.SHADINGS, imported when first read (``tweenlab.lazy_names``): the command line
#: lists these without importing numba; every tweenlab module takes the shading names from here.
SHADINGS = ImportedNames("raster.option_names", "SHADINGS")
TOP_LEVEL_FIELDS = {"model", "fps", "width", "height", "shading", "ssaa", "background", "method", "ends",
                    "interpolate", "inbetweens", "camera", "keys", "title"} | spec_keys.TOP_LEVEL_FIELDS
KEY_FIELDS = {"time", "translation", "rotations"} | spec_keys.KEY_FIELDS
CAMERA_FIELDS = {"eye", "target", "up", "fov", "near", "far", "keys"}
CAMERA_KEY_FIELDS = {"time", "eye", "target"} | spec_keys.CAMERA_KEY_FIELDS
#: Output sizes beyond this are refused (a typo such as width = 78400 would otherwise fill the disk).
MAX_SIDE = 8192


class SpecError(ValueError):
    """A keyframe file that cannot be used: the message names the file and the field."""


@dataclass(frozen=True)
class KeySpec:
    """One keyframe: time in seconds, the model's translation, per-part angles in degrees."""

    time: float
    translation: tuple[float, float, float]
    rotations: dict[str, float]


@dataclass(frozen=True)
class CameraKey:
    """One camera keyframe: time in seconds, the eye and the point it looks at (world space)."""

    time: float
    eye: tuple[float, float, float]
    target: tuple[float, float, float]


@dataclass(frozen=True)
class CameraSpec:
    """A fixed camera (``eye``, ``target``) or a keyed one (``keys``: eye and target over time)."""

    eye: tuple[float, float, float] | None
    target: tuple[float, float, float] | None
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = 35.0
    near: float | None = None
    far: float | None = None
    keys: tuple[CameraKey, ...] = ()


@dataclass(frozen=True)
class SequenceSpec:
    """A checked keyframe file; ``model`` is None for the embedded jeep."""

    source: Path
    model: Path | None
    fps: float
    width: int
    height: int
    keys: tuple[KeySpec, ...]
    camera: CameraSpec | None = None
    shading: str = "none"
    ssaa: int = 1
    background: tuple[int, int, int] | None = None
    method: str | None = None
    ends: str | None = None
    interpolate: str | None = None
    inbetweens: int | None = None
    title: str = ""
    part_names: tuple[str, ...] = field(default=())
    #: The animator's controls (part orientations, scales, parents, per-key timing, light, loop, video).
    animation: spec_keys.AnimationSpec = field(default_factory=spec_keys.AnimationSpec)

    @property
    def key_times(self) -> np.ndarray:
        """The keys' times (seconds), strictly increasing."""
        return np.array([key.time for key in self.keys], dtype=np.float64)

    @property
    def duration(self) -> float:
        """Seconds from the first key to the last."""
        return self.keys[-1].time - self.keys[0].time


#: Largest keyframe file read, bytes (a spec is a few kilobytes of TOML).
MAX_SPEC_BYTES = 4 * 2**20
#: Bounds of the spec's frame-rate and in-between fields (the frame count itself is bounded by
#: ``tweenlab.frame_schedule.MAX_FRAMES``, raised with ``tweenlab render --max-frames``).
MAX_FPS = 1000.0
MAX_INBETWEENS = 1000


def load_spec(path: str | Path) -> SequenceSpec:
    """Read and check a keyframe file (see the module docstring for the format).

    Only a regular file of at most ``MAX_SPEC_BYTES`` is read, without blocking (a FIFO is refused)."""
    from imaging.io import read_regular_file

    path = Path(path)
    data = read_regular_file(path, MAX_SPEC_BYTES, "keyframe file", error=SpecError)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise SpecError(f"{path}: not UTF-8 text ({error.reason} at byte {error.start})") from None
    return parse_spec(text, path)


def parse_spec(text: str, source: str | Path = "<spec>") -> SequenceSpec:
    """Parse the TOML ``text`` of a keyframe file; ``source`` names it in errors and anchors relative model paths."""
    source = Path(source)
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise SpecError(f"{source}: TOML syntax error: {error}") from None
    checker = _Checker(source)
    checker.unknown(document, TOP_LEVEL_FIELDS, "")
    model = _model_path(checker, document.get("model", "default"), source)
    fps = checker.positive_number(document, "fps", "", default=24.0)
    if fps > MAX_FPS:
        checker.fail("fps", f"must be at most {MAX_FPS:g} frames per second, got {document['fps']!r}")
    width = checker.side(document, "width", default=784)
    height = checker.side(document, "height", default=364)
    shading = checker.choice(document, "shading", SHADINGS, default="none")
    ssaa = checker.integer(document, "ssaa", "", default=1, low=1, high=8)
    background = None
    if "background" in document:
        values = checker.vector(document["background"], "background", 3)
        if any(not 0 <= value <= 255 or value != int(value) for value in values):
            raise SpecError(f"{source}: background: {document['background']!r} must be three integers 0..255")
        background = tuple(int(value) for value in values)
    method = checker.optional_string(document, "method")
    ends = checker.optional_string(document, "ends")
    interpolate = checker.optional_string(document, "interpolate")
    if interpolate is not None and interpolate not in ("vertices", "pose"):
        raise SpecError(f"{source}: interpolate: {interpolate!r} must be 'vertices' or 'pose'")
    inbetweens = None
    if "inbetweens" in document:
        inbetweens = checker.integer(document, "inbetweens", "", default=None, low=0, high=MAX_INBETWEENS)
    title = document.get("title", "")
    if not isinstance(title, str):
        raise SpecError(f"{source}: title: must be a string, got {title!r}")
    keys = _keys(checker, document)
    camera = _camera(checker, document["camera"]) if "camera" in document else None
    part_names = tuple(sorted({name for key in keys for name in key.rotations}))
    animation = spec_keys.parse_animation(checker, document, part_names)
    return SequenceSpec(source, model, fps, width, height, keys, camera, shading, ssaa, background, method, ends,
                        interpolate, inbetweens, title, part_names, animation)


def check_model_parts(spec: SequenceSpec, mesh) -> None:
    """Raise ``SpecError`` naming the first key whose rotations name a part the model lacks."""
    for index, key in enumerate(spec.keys):
        for name in key.rotations:
            if name not in mesh.part_names:
                raise SpecError(
                    f"{spec.source}: keys[{index}].rotations.{name}: model {mesh.source or 'default jeep'} has no part "
                    f"{name!r}; its parts are {', '.join(mesh.part_names)}"
                )
    spec_keys.check_animation_parts(spec, mesh)


def _model_path(checker: "_Checker", value: Any, source: Path) -> Path | None:
    if not isinstance(value, str) or not value:
        raise SpecError(f"{source}: model: must be a non-empty string (a path, or 'default'), got {value!r}")
    if value == "default":
        return None
    candidate = Path(value).expanduser()
    if not candidate.is_absolute():
        candidate = source.parent / candidate
    if not candidate.is_file():
        raise SpecError(f"{source}: model: no file at {candidate}")
    return candidate


def _keys(checker: "_Checker", document: dict) -> tuple[KeySpec, ...]:
    source = checker.source
    if "keys" not in document:
        raise SpecError(f"{source}: keys: missing; give at least two [[keys]] tables")
    raw_keys = document["keys"]
    if not isinstance(raw_keys, list) or not all(isinstance(entry, dict) for entry in raw_keys):
        raise SpecError(f"{source}: keys: must be an array of tables ([[keys]]), got {type(raw_keys).__name__}")
    if len(raw_keys) < 2:
        raise SpecError(f"{source}: keys: {len(raw_keys)} key(s) given; a sequence needs at least 2")
    keys = []
    for where, entry, time in checker.timed_entries(raw_keys, KEY_FIELDS, "keys"):
        translation = tuple(checker.vector(entry.get("translation", [0.0, 0.0, 0.0]), f"{where}.translation", 3))
        rotations_table = entry.get("rotations", {})
        if not isinstance(rotations_table, dict):
            raise SpecError(f"{source}: {where}.rotations: must be a table of part = degrees, got {rotations_table!r}")
        rotations = {}
        for name, degrees in rotations_table.items():
            rotations[name] = checker.finite(degrees, f"{where}.rotations.{name}")
        keys.append(KeySpec(time, translation, rotations))
    # A part keyed in one key but not another would silently snap to 0 degrees: refuse it.
    names = [set(key.rotations) for key in keys]
    every = set().union(*names)
    for index, present in enumerate(names):
        absent = sorted(every - present)
        if absent:
            raise SpecError(f"{source}: keys[{index}].rotations: missing part(s) {', '.join(absent)} that other keys rotate")
    return tuple(keys)


def _camera(checker: "_Checker", table: Any) -> CameraSpec:
    source = checker.source
    if not isinstance(table, dict):
        raise SpecError(f"{source}: camera: must be a table, got {table!r}")
    checker.unknown(table, CAMERA_FIELDS, "camera")
    camera_keys = []
    if "keys" in table:
        raw = table["keys"]
        if not isinstance(raw, list) or not raw or not all(isinstance(entry, dict) for entry in raw):
            raise SpecError(f"{source}: camera.keys: must be a non-empty array of tables ([[camera.keys]])")
        for where, entry, time in checker.timed_entries(raw, CAMERA_KEY_FIELDS, "camera.keys"):
            for name in ("eye", "target"):
                if name not in entry:
                    raise SpecError(f"{source}: {where}.{name}: missing")
            eye = tuple(checker.vector(entry["eye"], f"{where}.eye", 3))
            target = tuple(checker.vector(entry["target"], f"{where}.target", 3))
            camera_keys.append(CameraKey(time, eye, target))
    eye = target = None
    if not camera_keys:
        for name in ("eye", "target"):
            if name not in table:
                raise SpecError(f"{source}: camera.{name}: missing (give eye and target, or [[camera.keys]])")
        eye = tuple(checker.vector(table["eye"], "camera.eye", 3))
        target = tuple(checker.vector(table["target"], "camera.target", 3))
    up = tuple(checker.vector(table.get("up", [0.0, 1.0, 0.0]), "camera.up", 3))
    fov = checker.positive_number(table, "fov", "camera", default=35.0)
    if fov >= 180.0:
        raise SpecError(f"{source}: camera.fov: {fov} must be below 180 degrees")
    near = checker.positive_number(table, "near", "camera", default=None)
    far = checker.positive_number(table, "far", "camera", default=None)
    if near is not None and far is not None and not far > near:
        raise SpecError(f"{source}: camera.far: {far} must exceed camera.near = {near}")
    return CameraSpec(eye, target, up, fov, near, far, tuple(camera_keys))


def spec_number(value: Any, where: str, source: str | Path, error: type[ValueError] = SpecError) -> float:
    """``value`` as a float if it is a finite number of magnitude at most ``raster.camera.COORDINATE_LIMIT``
    (1e150); else ``error`` naming the file, the field and its index: ``spec.toml: keys[1].translation[0] =
    1e+308 is beyond +-1e+150``.

    Every number of a spec (times, translations, camera points, angles, scales...) is held to the limit
    a camera coordinate has, so that the squares and products made from them later stay finite in float64:
    a huge value is refused here, by its name, not later as a NaN camera or "the points to frame".  A TOML
    integer too large for a float is refused the same way (no OverflowError)."""
    from raster.camera import COORDINATE_LIMIT

    if isinstance(value, bool) or not isinstance(value, (int, float)) or (isinstance(value, float)
                                                                         and not math.isfinite(value)):
        raise error(f"{source}: {where}: must be a finite number, got {value!r}")
    if abs(value) > COORDINATE_LIMIT:
        shown = f"{value:g}" if isinstance(value, float) else f"an integer of {len(str(abs(value)))} digits"
        raise error(f"{source}: {where} = {shown} is beyond +-{COORDINATE_LIMIT:g} (raster.camera.COORDINATE_LIMIT, "
                    "where lengths and projections overflow float64)")
    return float(value)


@dataclass
class _Checker:
    """Small field checks, each raising ``SpecError`` with the file and the field's dotted name."""

    source: Path

    def fail(self, where: str, message: str):
        raise SpecError(f"{self.source}: {where}: {message}")

    def unknown(self, table: dict, allowed: set[str], where: str) -> None:
        for name in table:
            if name not in allowed:
                dotted = f"{where}.{name}" if where else name
                self.fail(dotted, f"unknown field; expected one of {', '.join(sorted(allowed))}")

    def finite(self, value: Any, where: str) -> float:
        """``value`` as a float if it is a number within +-``COORDINATE_LIMIT`` (see ``spec_number``)."""
        return spec_number(value, where, self.source)

    def number(self, table: dict, name: str, where: str) -> float:
        dotted = f"{where}.{name}" if where else name
        if name not in table:
            self.fail(dotted, "missing")
        return self.finite(table[name], dotted)

    def timed_entries(self, entries: list[dict], allowed: set[str], name: str):
        """Yield ``(where, entry, time)`` over the array of tables ``name``, each checked for unknown fields
        and for a ``time`` strictly after the one before."""
        previous = None
        for index, entry in enumerate(entries):
            where = f"{name}[{index}]"
            self.unknown(entry, allowed, where)
            time = self.number(entry, "time", where)
            if previous is not None and not time > previous:
                self.fail(f"{where}.time", f"{time} is not after {name}[{index - 1}].time = {previous}")
            previous = time
            yield where, entry, time

    def positive_number(self, table: dict, name: str, where: str, default):
        if name not in table:
            return default
        dotted = f"{where}.{name}" if where else name
        value = self.finite(table[name], dotted)
        if not value > 0:
            self.fail(dotted, f"must be positive, got {table[name]!r}")
        return value

    def integer(self, table: dict, name: str, where: str, default, low: int, high: int):
        if name not in table:
            return default
        dotted = f"{where}.{name}" if where else name
        value = table[name]
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            self.fail(dotted, f"must be an integer in {low}..{high}, got {value!r}")
        return int(value)

    def side(self, table: dict, name: str, default: int) -> int:
        return self.integer(table, name, "", default=default, low=1, high=MAX_SIDE)

    def choice(self, table: dict, name: str, choices, default: str) -> str:
        value = table.get(name, default)
        if value not in choices:
            self.fail(name, f"{value!r} is not one of {', '.join(choices)}")
        return value

    def optional_string(self, table: dict, name: str) -> str | None:
        value = table.get(name)
        if value is not None and not isinstance(value, str):
            self.fail(name, f"must be a string, got {value!r}")
        return value

    def vector(self, value: Any, where: str, length: int) -> list[float]:
        if not isinstance(value, list) or len(value) != length:
            self.fail(where, f"must be an array of {length} numbers, got {value!r}")
        return [self.finite(item, f"{where}[{index}]") for index, item in enumerate(value)]
