"""The project's own jeep: built by code from boxes and cylinders, painted by numpy.

It stands in for the seed's Psionic jeep (which the project does not ship) with the same seven
parts, names and placement (see ../shared/assets/psionic-jeep/README.md)::

    part    what                      solid                                   pivot (bbox centre)
    frw     front right wheel         cylinder r 1.67, axle along x, 48 sides  ( 4.58, 1.66, -5.00)
    rrw     rear right wheel          same                                     ( 4.58, 1.66,  5.58)
    flw     front left wheel          same                                     (-4.58, 1.66, -5.00)
    rlw     rear left wheel           same                                     (-4.58, 1.66,  5.58)
    rsteer  right steering wheel      thin 9-sided cylinder, tilted            ( 1.39, 5.37, -1.71)
    lsteer  left steering wheel       same                                     (-1.39, 5.37, -1.71)
    main    body                      boxes: tub, fenders, hood, frame, seats  spans x +-5.5, y 0.75..7.6, z -8.5..8.1

y is up and the front is at -z, as in the Psionic model.  Every solid is closed, its
triangles wind counter-clockwise seen from outside and carry per-corner normals (flat on the
boxes and caps, radial on the tyres).  Texture coordinates live on a 1/8192 grid and positions
are float32 values, so the MS3D file written by ``python -m raster.jeep`` loads back bit for bit.

The 512 x 512 texture (row 0 at the top), painted by ``paint_texture``::

    rows   0..191   body sides (z across, y up): olive panels, panel lines, rivets, star, dirt
    rows 192..319   hood/top (x, z) | front (x, y): grille, headlights | back: tail lights
    rows 320..447   wheel disc: tyre wall, 5-spoke rim, hub, red valve | steering wheel | seat | glass
    rows 448..511   tyre tread (angle across): 24 chevron blocks, so a turning wheel is plain to see
"""
from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

from .mesh import Material, Mesh, bounding_box_centres

PART_NAMES = ("frw", "rrw", "flw", "rlw", "rsteer", "lsteer", "main")
WHEEL_RADIUS = 1.67
WHEEL_WIDTH = 1.9
WHEEL_SIDES = 48
WHEEL_CENTRES = {
    "frw": (4.58, 1.66, -5.00),
    "rrw": (4.58, 1.66, 5.58),
    "flw": (-4.58, 1.66, -5.00),
    "rlw": (-4.58, 1.66, 5.58),
}
STEERING_CENTRES = {"rsteer": (1.39, 5.37, -1.71), "lsteer": (-1.39, 5.37, -1.71)}
STEERING_RADIUS = 0.62
STEERING_THICKNESS = 0.12
STEERING_SIDES = 9
STEERING_TILT_DEG = 50.0  # the wheel's axis leans from +z (towards the driver) up by this much
TEXTURE_SIZE = 512
TEXTURE_FILE = "jeep.png"
UV_GRID = 8192  # uvs are multiples of 1/8192: exact in float32, and so is 1 - v
#: Body extent used by the planar texture projections (x, y, z) minimum and maximum.
BODY_MIN = np.array([-5.5, 0.0, -8.54])
BODY_MAX = np.array([5.5, 7.6, 8.11])

# Texture regions as pixel rectangles (column0, row0, column1, row1), row 0 at the top.
REGIONS = {
    "side": (0, 0, 512, 192),
    "top": (0, 192, 256, 320),
    "front": (256, 192, 384, 320),
    "back": (384, 192, 512, 320),
    "wheel_disc": (0, 320, 128, 448),
    "steering_disc": (128, 320, 256, 448),
    "seat": (256, 320, 384, 448),
    "glass": (384, 320, 512, 448),
    "tread": (0, 448, 512, 512),
}
_INSET_PIXELS = 1.5  # keep bilinear and mipmapped samples inside a region


def default_jeep_path() -> Path:
    """Where the repository keeps the generated jeep: ``assets/jeep.ms3d`` beside the packages."""
    return Path(__file__).resolve().parent.parent / "assets" / "jeep.ms3d"


def load_default_jeep() -> Mesh:
    """The embedded jeep from ``default_jeep_path()``; built in memory (with a warning) if the file is absent."""
    from .ms3d import load_ms3d

    path = default_jeep_path()
    if not path.is_file():
        warnings.warn(f"{path} is missing (regenerate it with `python -m raster.jeep`); building the jeep in memory",
                      stacklevel=2)
        return build_jeep()
    return load_ms3d(path)


def _region_uv(region: str, fraction_u, fraction_v) -> np.ndarray:
    """(u, v) inside a texture region for fractions in [0, 1] (v upwards), snapped to the 1/8192 grid."""
    column0, row0, column1, row1 = REGIONS[region]
    u0, u1 = (column0 + _INSET_PIXELS) / TEXTURE_SIZE, (column1 - _INSET_PIXELS) / TEXTURE_SIZE
    v0, v1 = 1.0 - (row1 - _INSET_PIXELS) / TEXTURE_SIZE, 1.0 - (row0 + _INSET_PIXELS) / TEXTURE_SIZE
    u = u0 + np.clip(fraction_u, 0.0, 1.0) * (u1 - u0)
    v = v0 + np.clip(fraction_v, 0.0, 1.0) * (v1 - v0)
    return np.round(np.stack([u, v], axis=-1) * UV_GRID) / UV_GRID


class _Builder:
    """Collects vertices and triangles part by part; every triangle is turned to face its outward normal."""

    def __init__(self) -> None:
        self.positions: list[np.ndarray] = []
        self.vertex_parts: list[int] = []
        self.triangles: list[tuple[int, int, int]] = []
        self.uvs: list[np.ndarray] = []
        self.normals: list[np.ndarray] = []
        self.parts: list[int] = []

    def vertex(self, position, part: int) -> int:
        # Stored as float32 values so the MS3D file (float32) holds them exactly.
        self.positions.append(np.asarray(position, np.float64).astype(np.float32).astype(np.float64))
        self.vertex_parts.append(part)
        return len(self.positions) - 1

    def triangle(self, part: int, corners, uvs, normals, outward) -> None:
        """Add a triangle; if its corners wind clockwise seen from ``outward``, swap two of them."""
        corners, uvs, normals = list(corners), list(uvs), list(normals)
        a, b, c = (self.positions[index] for index in corners)
        if np.dot(np.cross(b - a, c - a), outward) < 0:
            corners[1], corners[2] = corners[2], corners[1]
            uvs[1], uvs[2] = uvs[2], uvs[1]
            normals[1], normals[2] = normals[2], normals[1]
        self.triangles.append(tuple(corners))
        self.uvs.append(np.asarray(uvs, np.float64))
        unit = np.asarray(normals, np.float64)
        self.normals.append(unit / np.linalg.norm(unit, axis=1, keepdims=True))
        self.parts.append(part)

    def box(self, part: int, low, high, regions=None) -> None:
        """An axis-aligned box; each face's uvs are a planar projection of the body into its region."""
        low, high = np.asarray(low, float), np.asarray(high, float)
        regions = regions or {}
        corner_index = {}
        for bits in np.ndindex(2, 2, 2):
            corner_index[bits] = self.vertex(np.where(np.array(bits) == 1, high, low), part)
        for axis in range(3):
            # (axis, other1, other2) cyclic, so other1 x other2 = +axis: a square walked in that order is CCW from +axis.
            other1, other2 = (axis + 1) % 3, (axis + 2) % 3
            for side in (0, 1):
                normal = np.zeros(3)
                normal[axis] = 1.0 if side else -1.0
                square = []
                for first, second in ((0, 0), (1, 0), (1, 1), (0, 1)):
                    bits = [0, 0, 0]
                    bits[axis], bits[other1], bits[other2] = side, first, second
                    square.append(tuple(bits))
                face = {0: "side", 1: "top", 2: "front" if side == 0 else "back"}[axis]
                region = regions.get(face, face)
                uv = [self._body_uv(region, axis, np.where(np.array(bits) == 1, high, low)) for bits in square]
                indices = [corner_index[bits] for bits in square]
                for triple in ((0, 1, 2), (0, 2, 3)):
                    self.triangle(part, [indices[k] for k in triple], [uv[k] for k in triple], [normal] * 3, normal)

    @staticmethod
    def _body_uv(region: str, axis: int, point: np.ndarray) -> np.ndarray:
        fraction = (point - BODY_MIN) / (BODY_MAX - BODY_MIN)
        if region in ("side",):
            return _region_uv(region, fraction[2], fraction[1])  # z across, y up
        if region == "top":
            return _region_uv(region, fraction[0], 1.0 - fraction[2])  # x across, front (-z) at the top
        if region in ("front", "back"):
            return _region_uv(region, fraction[0], fraction[1])
        # Small solid-colour-ish regions (seat, glass): project the face's own two axes.
        other1, other2 = (axis + 1) % 3, (axis + 2) % 3
        return _region_uv(region, fraction[other1] * 4 % 1.0, fraction[other2] * 4 % 1.0)

    def cylinder(self, part: int, centre, axis, radius: float, length: float, sides: int,
                 side_region: str, cap_region: str, side_turns: float = 1.0) -> None:
        """A closed cylinder: ``sides`` quads round the mantle (radial normals) and two fan caps.

        Mantle uvs: the angle runs across ``side_region`` (``side_turns`` times round), the length
        up it; caps map the disc onto the circle inscribed in ``cap_region``, so a painted rim
        turns with the wheel.
        """
        centre, axis = np.asarray(centre, float), np.asarray(axis, float) / np.linalg.norm(axis)
        helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        # Two unit vectors across the axis (for an x axle: radial_a = -z, radial_b = +y); the winding
        # does not depend on this choice, ``triangle`` turns every face outwards.
        radial_b = np.cross(helper, axis)
        radial_b /= np.linalg.norm(radial_b)
        radial_a = np.cross(radial_b, axis)
        angles = 2.0 * np.pi * np.arange(sides) / sides
        directions = np.cos(angles)[:, None] * radial_a + np.sin(angles)[:, None] * radial_b
        ends = (centre - axis * length / 2.0, centre + axis * length / 2.0)
        rings = [[self.vertex(end + radius * direction, part) for direction in directions] for end in ends]
        hubs = [self.vertex(end, part) for end in ends]
        for k in range(sides):
            following = (k + 1) % sides
            u_this, u_next = side_turns * k / sides, side_turns * (k + 1) / sides
            quad = [rings[0][k], rings[0][following], rings[1][following], rings[1][k]]
            quad_uv = [_region_uv(side_region, u_this, 0.0), _region_uv(side_region, u_next, 0.0),
                       _region_uv(side_region, u_next, 1.0), _region_uv(side_region, u_this, 1.0)]
            quad_normals = [directions[k], directions[following], directions[following], directions[k]]
            outward = directions[k] + directions[following]
            for triple in ((0, 1, 2), (0, 2, 3)):
                self.triangle(part, [quad[i] for i in triple], [quad_uv[i] for i in triple],
                              [quad_normals[i] for i in triple], outward)
            for end in (0, 1):
                normal = axis if end else -axis
                disc = [(0.5, 0.5),
                        (0.5 + 0.5 * np.cos(angles[k]), 0.5 + 0.5 * np.sin(angles[k])),
                        (0.5 + 0.5 * np.cos(angles[following]), 0.5 + 0.5 * np.sin(angles[following]))]
                self.triangle(part, [hubs[end], rings[end][k], rings[end][following]],
                              [_region_uv(cap_region, *point) for point in disc], [normal] * 3, normal)

    def mesh(self) -> Mesh:
        positions = np.array(self.positions, np.float64)
        vertex_parts = np.array(self.vertex_parts, np.int32)
        material = Material(
            name="jeep",
            diffuse=np.array([0.8, 0.8, 0.8, 1.0], np.float32),
            ambient=np.array([0.2, 0.2, 0.2, 1.0], np.float32),
            specular=np.array([0.1, 0.1, 0.1, 1.0], np.float32),
            emissive=np.zeros(4, np.float32),
            shininess=16.0, transparency=1.0, texture_file=TEXTURE_FILE, texture=paint_texture(),
        )
        return Mesh(
            positions=positions,
            triangles=np.array(self.triangles, np.int32).reshape(-1, 3),
            corner_uvs=np.array(self.uvs, np.float32).reshape(-1, 3, 2),
            corner_normals=np.array(self.normals, np.float32).reshape(-1, 3, 3),
            triangle_parts=np.array(self.parts, np.int32),
            vertex_parts=vertex_parts,
            part_names=list(PART_NAMES),
            part_pivots=bounding_box_centres(positions, vertex_parts, len(PART_NAMES)),
            part_materials=np.zeros(len(PART_NAMES), np.int32),
            materials=[material],
            source="raster.jeep.build_jeep()",
        )


def _body_boxes():
    """(low, high, regions) of the body's boxes; mirrored pairs written once with ``side`` = +-1."""
    boxes = [
        ((-3.45, 1.0, -8.0), (3.45, 3.9, 7.9), None),  # tub between the wheels
        ((-3.3, 3.9, -8.3), (3.3, 4.7, -2.6), None),  # hood
        ((-3.0, 1.6, -8.45), (3.0, 4.6, -8.0), None),  # grille block, just behind the bumper's face
        ((-4.6, 1.1, -8.54), (4.6, 1.7, -8.2), None),  # front bumper
        ((-4.6, 1.1, 7.8), (4.6, 1.7, 8.11), None),  # rear bumper
        ((-3.35, 7.3, -2.7), (3.35, 7.6, -2.45), None),  # windshield top bar
        ((-3.1, 4.7, -2.62), (3.1, 7.3, -2.55), {"front": "glass", "back": "glass"}),  # windshield glass
        ((-3.3, 6.7, 4.0), (3.3, 7.0, 4.3), None),  # roll bar top
    ]
    for side in (1.0, -1.0):
        def mirrored(low, high, regions=None):
            xs = sorted((side * low[0], side * high[0]))
            return (xs[0], low[1], low[2]), (xs[1], high[1], high[2]), regions

        boxes += [
            mirrored((3.4, 3.45, -7.0), (5.5, 3.85, -3.0)),  # front fender over the wheel
            mirrored((3.4, 3.45, 3.5), (5.5, 3.85, 7.6)),  # rear fender
            mirrored((3.45, 1.9, -3.0), (5.0, 2.2, 3.5)),  # running board
            mirrored((3.1, 4.7, -2.7), (3.35, 7.3, -2.45)),  # windshield post
            mirrored((3.0, 3.9, 4.0), (3.3, 6.7, 4.3)),  # roll bar post
            mirrored((0.4, 3.9, -0.8), (2.6, 4.6, 1.2), {"side": "seat", "top": "seat", "front": "seat", "back": "seat"}),
            mirrored((0.4, 4.6, 1.0), (2.6, 6.2, 1.4), {"side": "seat", "top": "seat", "front": "seat", "back": "seat"}),
        ]
    return boxes


def build_jeep() -> Mesh:
    """The jeep as a ``Mesh``: seven parts (``PART_NAMES``), one textured material. Cost: ~1 ms of numpy plus painting."""
    builder = _Builder()
    for name, centre in WHEEL_CENTRES.items():
        builder.cylinder(PART_NAMES.index(name), centre, (1.0, 0.0, 0.0), WHEEL_RADIUS, WHEEL_WIDTH, WHEEL_SIDES,
                         side_region="tread", cap_region="wheel_disc")
    tilt = np.radians(STEERING_TILT_DEG)
    for name, centre in STEERING_CENTRES.items():
        builder.cylinder(PART_NAMES.index(name), centre, (0.0, np.sin(tilt), np.cos(tilt)), STEERING_RADIUS,
                         STEERING_THICKNESS, STEERING_SIDES, side_region="steering_disc", cap_region="steering_disc",
                         side_turns=0.25)
    main = PART_NAMES.index("main")
    for low, high, regions in _body_boxes():
        builder.box(main, low, high, regions)
    return builder.mesh()


# ---------------------------------------------------------------------------------------------- texture


def _smooth_noise(rng: np.random.Generator, shape: tuple[int, int], cells: int) -> np.ndarray:
    """Value noise in [-1, 1]: a cells x cells random grid, bilinearly upsampled to ``shape``."""
    grid = rng.uniform(-1.0, 1.0, (cells + 1, cells + 1))
    rows = np.linspace(0, cells, shape[0], endpoint=False)
    columns = np.linspace(0, cells, shape[1], endpoint=False)
    row0, column0 = rows.astype(int), columns.astype(int)
    row_t, column_t = (rows - row0)[:, None], (columns - column0)[None, :]
    top = grid[row0][:, column0] * (1 - column_t) + grid[row0][:, column0 + 1] * column_t
    bottom = grid[row0 + 1][:, column0] * (1 - column_t) + grid[row0 + 1][:, column0 + 1] * column_t
    return top * (1 - row_t) + bottom * row_t


def _star(across: np.ndarray, up: np.ndarray, radius: float) -> np.ndarray:
    """A five-pointed star, one point towards +``up``, centred at 0: a mask over coordinate arrays (isotropic units)."""
    distance, angle = np.hypot(across, up), np.arctan2(across, up)  # angle 0 = towards +up
    sector = np.abs((angle % (2 * np.pi / 5)) - np.pi / 5) / (np.pi / 5)  # 1 at a point, 0 between points
    inner = radius * 0.382
    return distance < inner + (radius - inner) * sector


def _region_world(name: str) -> tuple[np.ndarray, np.ndarray]:
    """Model-space coordinates of each texel centre of a body region: the inverse of ``_Builder._body_uv``.

    side -> (z, y), top -> (x, z), front and back -> (x, y); each (height, width), so details
    are painted where the geometry is, in model units.
    """
    column0, row0, column1, row1 = REGIONS[name]
    columns = (np.arange(column0, column1) + 0.5) / TEXTURE_SIZE
    rows = (np.arange(row0, row1) + 0.5) / TEXTURE_SIZE
    u, v = np.meshgrid(columns, 1.0 - rows)
    u_fraction = (u - (column0 + _INSET_PIXELS) / TEXTURE_SIZE) / ((column1 - column0 - 2 * _INSET_PIXELS) / TEXTURE_SIZE)
    v_fraction = (v - (1.0 - (row1 - _INSET_PIXELS) / TEXTURE_SIZE)) / ((row1 - row0 - 2 * _INSET_PIXELS) / TEXTURE_SIZE)
    span = BODY_MAX - BODY_MIN
    if name == "side":
        return BODY_MIN[2] + u_fraction * span[2], BODY_MIN[1] + v_fraction * span[1]
    if name == "top":
        return BODY_MIN[0] + u_fraction * span[0], BODY_MIN[2] + (1.0 - v_fraction) * span[2]
    return BODY_MIN[0] + u_fraction * span[0], BODY_MIN[1] + v_fraction * span[1]


def paint_texture(seed: int = 1941) -> np.ndarray:
    """The jeep's texture, (TEXTURE_SIZE, TEXTURE_SIZE, 3) uint8, row 0 at the top; deterministic for a given seed.

    The size is fixed: ``REGIONS`` lays the texture out in texels.  ``seed`` drives the dirt and mud noise.
    """
    rng = np.random.default_rng(seed)
    image = np.zeros((TEXTURE_SIZE, TEXTURE_SIZE, 3), np.float64)
    olive = np.array([92.0, 101.0, 54.0])

    def region(name):
        column0, row0, column1, row1 = REGIONS[name]
        return (slice(row0, row1), slice(column0, column1)), row1 - row0, column1 - column0

    def round_region(name):
        """A disc's region: its slice and height, then per texel centre the offset (dx, dy) from
        the middle in texels, the radius (1 at the top and bottom edges) and the angle."""
        where, height, width = region(name)
        rows, columns = np.mgrid[0:height, 0:width] + 0.5
        dy, dx = rows - height / 2, columns - width / 2
        return where, height, dx, dy, np.hypot(dx, dy) / (height / 2), np.arctan2(dy, dx)

    # Body panels: olive drab with a top-lit gradient, dirt that thickens near the ground, panel lines, rivets.
    for name in ("side", "top", "front", "back"):
        where, height, width = region(name)
        rows = np.arange(height)[:, None] / height
        shade = 1.08 - 0.22 * rows if name in ("side", "front", "back") else np.full((height, 1), 1.0)
        dirt = 0.07 * _smooth_noise(rng, (height, width), 12) + 0.03 * _smooth_noise(rng, (height, width), 48)
        panel = olive * (shade + dirt)[:, :, None]
        if name in ("side", "front", "back"):
            mud = np.clip((rows - 0.72) / 0.28, 0, 1) * (0.6 + 0.4 * _smooth_noise(rng, (height, width), 20))
            panel = panel * (1 - mud[:, :, None] * 0.5) + np.array([70.0, 55.0, 35.0]) * (mud[:, :, None] * 0.5)
        image[where] = panel

    paint = (235.0, 235.0, 225.0)
    seam = 0.045  # half-width of a panel line, model units

    # Sides (z across, y up): cowl and door seams, belt line, rivets, a star in a ring on the tub.
    where, _, _ = region("side")
    side = image[where]
    z, y = _region_world("side")
    for seam_z in (-2.6, 1.6, 3.5):
        side[(np.abs(z - seam_z) < seam) & (y > 1.0) & (y < 3.9)] *= 0.55
    for seam_y in (1.6, 3.75):
        side[np.abs(y - seam_y) < seam] *= 0.6
    rivets = (np.hypot((z + 8.0) % 0.8 - 0.4, y - 1.8) < 0.06) & (z > -8.0) & (z < 7.9)
    side[rivets] = side[rivets] * 0.5 + 80.0
    # Centred between the running board (top at y 2.2) and the tub's top (3.9).
    ring = np.hypot(z - 0.2, y - 3.0)
    side[(ring > 0.72) & (ring < 0.8)] = paint
    side[_star(z - 0.2, y - 3.0, 0.66)] = paint

    # Top (x across, front at the top): hood hinges and centre seam, the cowl line, a star pointing forwards.
    where, _, _ = region("top")
    top = image[where]
    x, z = _region_world("top")
    on_hood = (np.abs(x) < 3.3) & (z < -2.6)
    for seam_x in (-1.65, 0.0, 1.65):
        top[on_hood & (np.abs(x - seam_x) < seam)] *= 0.65
    top[(np.abs(z + 2.7) < seam) & (np.abs(x) < 3.45)] *= 0.55
    top[_star(x, -(z + 5.4), 1.05)] = paint

    # Front (x, y): nine grille slots between two round headlights; a darker bumper.
    where, _, _ = region("front")
    front = image[where]
    x, y = _region_world("front")
    slots = (np.abs(x) < 1.7) & ((x + 1.7) % 0.4 < 0.2) & (y > 1.9) & (y < 4.25)
    front[slots] = (25.0, 28.0, 20.0)
    for lamp_x in (-2.3, 2.3):
        distance = np.hypot(x - lamp_x, y - 3.45)
        front[(distance >= 0.42) & (distance < 0.55)] = (190.0, 190.0, 185.0)
        front[distance < 0.42] = (240.0, 235.0, 190.0)
        front[distance < 0.15] = (255.0, 255.0, 240.0)
    front[y < 1.7] *= 0.7

    # Back (x, y): tailgate seam and two red tail lights.
    where, _, _ = region("back")
    back = image[where]
    x, y = _region_world("back")
    back[(np.abs(y - 3.0) < seam) & (np.abs(x) < 3.2)] *= 0.6
    for lamp_x in (-2.8, 2.8):
        back[(np.abs(x - lamp_x) < 0.3) & (np.abs(y - 3.45) < 0.2)] = (190.0, 20.0, 20.0)
    back[y < 1.7] *= 0.7

    # Wheel disc: tyre wall, 5-spoke steel rim, hub with lug nuts, a red valve cap off-centre.
    where, height, dx, dy, radius, angle = round_region("wheel_disc")
    disc = np.full((*radius.shape, 3), 28.0)
    disc[(radius > 0.80) & (radius < 0.83)] = (55, 55, 55)  # bead line on the tyre wall
    rim = radius < 0.62
    disc[rim] = (175, 175, 168)
    spokes = np.cos(5 * angle) > 0.35
    disc[rim & (radius > 0.25) & ~spokes] = (45, 45, 48)  # the gaps between spokes
    disc[(radius > 0.58) & (radius < 0.62)] = (120, 120, 115)
    disc[radius < 0.22] = (95, 95, 92)
    for k in range(5):
        nut_angle = 2 * np.pi * k / 5 + np.pi / 5
        nut = np.hypot(dx - 0.14 * height / 2 * np.cos(nut_angle), dy - 0.14 * height / 2 * np.sin(nut_angle)) < 2.5
        disc[nut] = (200, 200, 195)
    valve = np.hypot(dx - 0.5 * height / 2, dy) < 3.5
    disc[valve] = (220, 30, 30)
    image[where] = disc

    # Steering wheel: black ring, three spokes, grey boss.
    where, _, _, _, radius, angle = round_region("steering_disc")
    wheel = np.full((*radius.shape, 3), 60.0)
    wheel[radius > 0.75] = (20, 20, 20)
    spoke = (np.abs(((angle + np.pi / 2) % (2 * np.pi / 3)) - np.pi / 3) > np.pi / 3 - 0.18) & (radius < 0.75)
    wheel[spoke] = (30, 30, 30)
    wheel[radius < 0.2] = (140, 140, 140)
    image[where] = wheel

    where, height, width = region("seat")
    rows, columns = np.mgrid[0:height, 0:width]
    seat = np.array([78.0, 52.0, 34.0]) * (1.0 + 0.08 * _smooth_noise(rng, (height, width), 8))[:, :, None]
    seat[(rows % 32 < 2) | (columns % 32 < 2)] *= 0.6  # quilting seams
    image[where] = seat

    where, height, width = region("glass")
    rows, columns = np.mgrid[0:height, 0:width]
    glass = np.ones((height, width, 3)) * np.array([150.0, 185.0, 205.0])
    glass[np.abs((rows + columns) % 90 - 30) < 6] = (215, 232, 240)  # a diagonal reflection
    image[where] = glass

    # Tread: 24 chevron blocks round the tyre (across u), a centre groove along it.
    where, height, width = region("tread")
    rows, columns = np.mgrid[0:height, 0:width] + 0.5
    period = width / 24
    chevron = ((columns + np.abs(rows - height / 2) * 0.6) % period) / period
    tread = np.full((height, width, 3), 40.0)
    tread[chevron < 0.45] = (70, 70, 68)
    tread[np.abs(rows - height / 2) < 2.5] = (15, 15, 15)
    tread[(rows < 4) | (rows >= height - 4)] = (30, 30, 30)  # shoulders
    image[where] = tread

    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def main(argv: list[str] | None = None) -> int:
    """``python -m raster.jeep [FOLDER]``: write jeep.ms3d and jeep.png (default: the repository's assets/)."""
    import argparse

    from .ms3d_writer import save_ms3d

    parser = argparse.ArgumentParser(prog="python -m raster.jeep",
                                     description="Build tweenlab's own jeep from boxes and cylinders and write "
                                                 "jeep.ms3d and its texture jeep.png.")
    parser.add_argument("folder", nargs="?", help="where to write (default: the repository's assets/)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    target = Path(args.folder) / "jeep.ms3d" if args.folder else default_jeep_path()
    mesh = build_jeep()
    save_ms3d(mesh, target, comment="tweenlab's own jeep, built by raster/jeep.py from boxes and cylinders")
    print(f"wrote {target} ({mesh.vertex_count} vertices, {mesh.triangle_count} triangles, "
          f"parts {' '.join(mesh.part_names)}) and {target.parent / TEXTURE_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
