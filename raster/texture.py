"""Textures for the rasterizer: mipmaps built once, packed into flat arrays, sampled inside numba.

Texture space (stated once, see ``raster.mesh``): ``u`` grows to the right,
``v`` grows upwards and ``v = 0`` is the bottom edge of the image, whose row 0
is at the top.  A level of ``width x height`` texels has texel centres at::

    s = u * width - 0.5        (column, continuous)
    t = (1 - v) * height - 0.5 (row, continuous)

so nearest sampling reads column ``floor(u * width)``, row ``floor((1 - v) * height)``,
and bilinear blends the four texels around ``(s, t)``.  ``repeat`` first takes the
fractional part of ``u`` and ``v`` (then a neighbour index one past an edge wraps
to the other edge), ``clamp`` clamps texel indices to the edge (GL_CLAMP_TO_EDGE).
Out-of-range reads are never silently black.

Trilinear (GL_LINEAR_MIPMAP_LINEAR): level of detail ``lod = log2(rho)`` with
``rho`` the longer screen-space footprint of one pixel in level-0 texels; for
``lod <= 0`` (magnification) it is bilinear on level 0, otherwise the blend of
bilinear samples of levels ``floor(lod)`` and ``floor(lod) + 1``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imaging.scalar import larger

from .compiled import inner, inner_inlined
from .option_names import FILTERS, WRAPS  # noqa: F401  (defined there, numba-free; raster.render imports them from here)

FILTER_NEAREST, FILTER_BILINEAR, FILTER_TRILINEAR = 0, 1, 2
WRAP_REPEAT, WRAP_CLAMP = 0, 1

#: |u|, |v| beyond this are clamped before flooring: keeps float -> int conversion
#: defined (and equal with and without the JIT) for huge or infinite coordinates.
UV_LIMIT = 1.0e6


def as_rgb8(image: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 from a grey, RGB or RGBA uint8/float image (alpha is ignored).

    Float images (0..1) are scaled in float32, their own precision or less: a float64 copy of a
    large texture would cost 24 bytes a texel for a value that ends as 3."""
    array = np.asarray(image)
    if array.ndim == 2:
        array = array[:, :, None]
    if array.ndim != 3 or array.shape[2] not in (1, 3, 4) or array.shape[0] == 0 or array.shape[1] == 0:
        raise ValueError(f"texture must be (H, W), (H, W, 3) or (H, W, 4), got shape {array.shape}")
    array = array[:, :, :3]
    if array.dtype != np.uint8:
        if np.issubdtype(array.dtype, np.floating):
            scaled = np.nan_to_num(array.astype(np.float32) * np.float32(255.0), nan=0.0, posinf=255.0, neginf=0.0)
            array = np.clip(np.rint(scaled), 0, 255).astype(np.uint8)
        else:
            array = np.clip(array, 0, 255).astype(np.uint8)
    if array.shape[2] == 1:
        array = np.repeat(array, 3, axis=2)
    return np.ascontiguousarray(array)


def _half_level(above: np.ndarray) -> np.ndarray:
    """One mip step of an (H, W, 3) uint8 level: the mean of each 2x2 block, in integers.

    The sum of four uint8 texels fits a uint16; ``sum / 4`` is rounded half to even, exactly as
    ``np.rint`` would round the float mean, so the chain equals the float64 one bit for bit at
    2 bytes a texel of temporaries instead of 8.
    """
    height, width = above.shape[:2]
    new_height, new_width = max(1, height // 2), max(1, width // 2)
    rows0 = np.minimum(2 * np.arange(new_height), height - 1)
    rows1 = np.minimum(rows0 + 1, height - 1)
    cols0 = np.minimum(2 * np.arange(new_width), width - 1)
    cols1 = np.minimum(cols0 + 1, width - 1)
    top, bottom = above[rows0], above[rows1]
    total = top[:, cols0].astype(np.uint16)
    total += top[:, cols1]
    total += bottom[:, cols0]
    total += bottom[:, cols1]
    quotient, remainder = total >> 2, total & 3
    # round half to even: up when the remainder is 3, or 2 with an odd quotient
    quotient += (remainder > 2) | ((remainder == 2) & ((quotient & 1) == 1))
    return quotient.astype(np.uint8)


def build_mipmaps(image: np.ndarray) -> list[np.ndarray]:
    """The mip chain of an (H, W, 3) uint8 image down to 1x1.

    Each level halves each side (``max(1, n // 2)``); a texel is the mean of the
    2x2 block above it (a box filter; with an odd side the block's second index is
    clamped to the edge, so the last row or column counts double), rounded half to even.
    Built in the texture's own 8-bit precision (uint16 sums, see ``_half_level``).
    Cost: 4/3 of the level-0 texels, once per texture; temporaries 2 bytes a texel.
    """
    levels = [as_rgb8(image)]
    while levels[-1].shape[0] > 1 or levels[-1].shape[1] > 1:
        levels.append(_half_level(levels[-1]))
    return levels


@dataclass
class TextureAtlas:
    """Every texture's mip levels in one flat texel array, for numba.

    texels       (N, 3) uint8     all levels of all textures, row-major per level
    packed       (M,) uint32      the same texels as ``r | g << 8 | b << 16`` (one load per texel),
                                  each level in 4x4 blocks, padded to multiples of 4
    levels       (L, 3) int64     (first texel, width, height) of each level in ``texels``
    packed_levels (L, 4) int64    (first texel, width, height, blocks per row) in ``packed``
    first_level  (K,) int64       level index of texture k's level 0
    level_count  (K,) int64       number of levels of texture k
    """

    texels: np.ndarray
    packed: np.ndarray
    levels: np.ndarray
    packed_levels: np.ndarray
    first_level: np.ndarray
    level_count: np.ndarray

    @property
    def texture_count(self) -> int:
        return int(self.first_level.shape[0])


#: Side of the square texel blocks of the packed layout: 4 x 4 uint32 texels = one 64-byte cache line.
BLOCK = 4


def _blocked(packed_level: np.ndarray) -> np.ndarray:
    """(H, W) uint32 -> flat, in 4x4 blocks (row-major blocks, row-major inside), padded to multiples of 4."""
    height, width = packed_level.shape
    padded = np.zeros((-(-height // BLOCK) * BLOCK, -(-width // BLOCK) * BLOCK), np.uint32)
    padded[:height, :width] = packed_level
    rows, columns = padded.shape[0] // BLOCK, padded.shape[1] // BLOCK
    return padded.reshape(rows, BLOCK, columns, BLOCK).transpose(0, 2, 1, 3).reshape(-1)


def pack_textures(images: list[np.ndarray], mipmaps: bool = True) -> TextureAtlas:
    """Pack images (each (H, W[, C])) and, with ``mipmaps``, their mip chains.

    Two layouts of the same texels: ``texels``/``levels`` row-major (for reading),
    ``packed``/``packed_levels`` as uint32 in 4x4 blocks (for the rasterizer: the
    2x2 footprint of a bilinear sample usually sits in one cache line).
    """
    chunks, blocks, levels, packed_levels, first_level, level_count = [], [], [], [], [], []
    offset = packed_offset = 0
    for image in images:
        chain = build_mipmaps(image) if mipmaps else [as_rgb8(image)]
        first_level.append(len(levels))
        level_count.append(len(chain))
        for level in chain:
            height, width = level.shape[:2]
            levels.append((offset, width, height))
            chunks.append(level.reshape(-1, 3))
            offset += width * height
            # r | g << 8 | b << 16 built in place: 4 bytes a texel of temporaries, not three uint32 planes.
            word = level[:, :, 2].astype(np.uint32)
            word <<= 8
            word |= level[:, :, 1]
            word <<= 8
            word |= level[:, :, 0]
            block = _blocked(word)
            del word
            packed_levels.append((packed_offset, width, height, -(-width // BLOCK)))
            blocks.append(block)
            packed_offset += block.size
    if not chunks:  # numba wants arrays of the right type even when nothing is textured
        chunks, levels = [np.zeros((1, 3), np.uint8)], [(0, 1, 1)]
        blocks, packed_levels = [np.zeros(BLOCK * BLOCK, np.uint32)], [(0, 1, 1, 1)]
    return TextureAtlas(
        texels=np.ascontiguousarray(np.concatenate(chunks)),
        packed=np.ascontiguousarray(np.concatenate(blocks)),
        levels=np.asarray(levels, dtype=np.int64).reshape(-1, 3),
        packed_levels=np.asarray(packed_levels, dtype=np.int64).reshape(-1, 4),
        first_level=np.asarray(first_level, dtype=np.int64),
        level_count=np.asarray(level_count, dtype=np.int64),
    )


def clamp_uvs(uvs: np.ndarray) -> np.ndarray:
    """Texture coordinates as the renderers take them: NaN -> 0, then clamped to +-UV_LIMIT (the infinities
    too), the rule of ``_safe_coordinate``.  Applied to the corners, before interpolation, so that the
    interpolated coordinates and the trilinear footprint (their screen derivatives) stay finite and
    the fast path and the reference take the same mip level."""
    return np.clip(np.nan_to_num(np.asarray(uvs, dtype=np.float64), nan=0.0, posinf=UV_LIMIT, neginf=-UV_LIMIT),
                   -UV_LIMIT, UV_LIMIT)


@inner
def _safe_coordinate(value):
    """NaN -> 0 and clamp to +-UV_LIMIT, so flooring is defined."""
    if not (value == value):
        return 0.0
    if value > UV_LIMIT:
        return UV_LIMIT
    if value < -UV_LIMIT:
        return -UV_LIMIT
    return value


@inner
def _wrap_coordinate(value, wrap):
    """``repeat``: the fractional part ``value - floor(value)`` in [0, 1] (1 only by rounding, for a tiny
    negative value); ``clamp``: the value as is (the indices are clamped).  No integer modulo: it is
    by far the slowest instruction of a texel fetch."""
    value = _safe_coordinate(value)
    if wrap == WRAP_REPEAT:
        return value - np.floor(value)
    return value


@inner
def _fix_index(index, size, wrap):
    """An index at most one period outside ``[0, size)`` (repeat), or anywhere (clamp), brought inside."""
    if wrap == WRAP_REPEAT:
        if index < 0:
            return index + size
        if index >= size:
            return index - size
        return index
    if index < 0:
        return 0
    if index >= size:
        return size - 1
    return index


@inner
def _unpack(texel):
    """(r, g, b) floats of a packed ``r | g << 8 | b << 16`` texel."""
    value = np.int64(texel)
    return np.float64(value & 255), np.float64((value >> 8) & 255), np.float64((value >> 16) & 255)


@inner
def sample_nearest(texels, levels, level, u, v, wrap):
    """The texel containing ``(u, v)`` on one level (``texels, levels`` = the atlas's ``packed,
    packed_levels``): (r, g, b) floats 0..255.

    ``column = floor(u' width)``, ``row = floor((1 - v') height)`` with ``u', v'`` the
    wrapped coordinates, then brought inside the level (a coordinate of exactly 1
    after wrapping reads the first texel, as repeat should)."""
    width = levels[level, 1]
    height = levels[level, 2]
    column = _fix_index(np.int64(np.floor(_wrap_coordinate(u, wrap) * width)), width, wrap)
    row = _fix_index(np.int64(np.floor((1.0 - _wrap_coordinate(v, wrap)) * height)), height, wrap)
    return _unpack(texels[texel_index(level_geometry(levels, level), row, column)])


@inner
def level_geometry(levels, level):
    """``(first texel, width, height, blocks per row)`` of one level of the packed layout."""
    return levels[level, 0], levels[level, 1], levels[level, 2], levels[level, 3]


@inner
def texel_index(geometry, row, column):
    """Index into ``packed`` of texel (row, column) of a level (``geometry`` from ``level_geometry``)."""
    first, _width, _height, blocks_per_row = geometry
    return first + ((((row >> 2) * blocks_per_row + (column >> 2)) << 4) + ((row & 3) << 2) + (column & 3))


@inner_inlined  # called per pixel in bilinear_span's first loop: inlined, the loop vectorises
def bilinear_taps(geometry, u, v, wrap):
    """The 4 texels around ``(s, t) = (u' W - 1/2, (1 - v') H - 1/2)`` and the blend fractions:
    ``((i00, i01, i10, i11), fs, ft)`` with ``i`` indices into ``packed`` (row, column order)."""
    _first, width, height, _blocks_per_row = geometry
    s = _wrap_coordinate(u, wrap) * width - 0.5
    t = (1.0 - _wrap_coordinate(v, wrap)) * height - 0.5
    s_floor = np.floor(s)
    t_floor = np.floor(t)
    column0 = np.int64(s_floor)
    row0 = np.int64(t_floor)
    column1 = _fix_index(column0 + 1, width, wrap)
    row1 = _fix_index(row0 + 1, height, wrap)
    column0 = _fix_index(column0, width, wrap)
    row0 = _fix_index(row0, height, wrap)
    taps = (texel_index(geometry, row0, column0), texel_index(geometry, row0, column1),
            texel_index(geometry, row1, column0), texel_index(geometry, row1, column1))
    return taps, s - s_floor, t - t_floor


@inner
def bilinear_blend(texel00, texel01, texel10, texel11, fs, ft):
    """``sum w_ij texel_ij`` per channel, ``w00 = (1 - fs)(1 - ft)``, ``w01 = fs (1 - ft)``, ``w10 = (1 - fs) ft``,
    ``w11 = fs ft`` (summed in that order): (r, g, b) floats 0..255."""
    r00, g00, b00 = _unpack(texel00)
    r01, g01, b01 = _unpack(texel01)
    r10, g10, b10 = _unpack(texel10)
    r11, g11, b11 = _unpack(texel11)
    w00 = (1.0 - fs) * (1.0 - ft)
    w01 = fs * (1.0 - ft)
    w10 = (1.0 - fs) * ft
    w11 = fs * ft
    red = w00 * r00 + w01 * r01 + w10 * r10 + w11 * r11
    green = w00 * g00 + w01 * g01 + w10 * g10 + w11 * g11
    blue = w00 * b00 + w01 * b01 + w10 * b10 + w11 * b11
    return red, green, blue


@inner
def sample_bilinear(texels, levels, level, u, v, wrap):
    """Bilinear blend of the 4 texel centres around ``(u, v)`` on one level: ``bilinear_taps``, read, then
    ``bilinear_blend``."""
    (tap00, tap01, tap10, tap11), fs, ft = bilinear_taps(level_geometry(levels, level), u, v, wrap)
    return bilinear_blend(texels[tap00], texels[tap01], texels[tap10], texels[tap11], fs, ft)


@inner_inlined
def bilinear_span(texels, geometry, wrap, uv, count, span_texture, rgb):
    """``sample_bilinear`` of ``count`` pixels at once (``uv`` (2, n): u and v), into ``rgb`` (3, n), the
    same numbers, in three loops: the taps and fractions of every pixel, the texel reads (gathers), the
    blends.  NB: LLVM vectorises the taps (``bilinear_taps`` is ``@inner_inlined``: without it LLVM
    left a call per pixel and the loop scalar; 1920x1080 frames are ~12 % faster with it) and the
    blends; the texel reads stay scalar loads (the machine code has no gather instruction).
    ``span_texture = (taps (4, n) int64, fractions (2, n), texel_values (4, n) uint32)`` is scratch (see
    ``raster.tiles.tile_scratch``, its ``span`` part)."""
    taps, fractions, texel_values = span_texture
    for k in range(count):
        (tap00, tap01, tap10, tap11), fs, ft = bilinear_taps(geometry, uv[0, k], uv[1, k], wrap)
        taps[0, k] = tap00
        taps[1, k] = tap01
        taps[2, k] = tap10
        taps[3, k] = tap11
        fractions[0, k] = fs
        fractions[1, k] = ft
    for corner in range(4):
        for k in range(count):
            texel_values[corner, k] = texels[taps[corner, k]]
    for k in range(count):
        red, green, blue = bilinear_blend(texel_values[0, k], texel_values[1, k], texel_values[2, k],
                                          texel_values[3, k], fractions[0, k], fractions[1, k])
        rgb[0, k] = red
        rgb[1, k] = green
        rgb[2, k] = blue


@inner
def sample_trilinear(texels, levels, first_level, level_count, u, v, lod, wrap):
    """GL_LINEAR_MIPMAP_LINEAR at level of detail ``lod`` (see the module docstring)."""
    if not (lod > 0.0):  # magnification, or NaN footprint: level 0
        return sample_bilinear(texels, levels, first_level, u, v, wrap)
    top = np.float64(level_count - 1)
    if lod >= top:
        return sample_bilinear(texels, levels, first_level + level_count - 1, u, v, wrap)
    below = np.floor(lod)
    fraction = lod - below
    level = first_level + np.int64(below)
    r0, g0, b0 = sample_bilinear(texels, levels, level, u, v, wrap)
    r1, g1, b1 = sample_bilinear(texels, levels, level + 1, u, v, wrap)
    return r0 + (r1 - r0) * fraction, g0 + (g1 - g0) * fraction, b0 + (b1 - b0) * fraction


@inner
def level_of_detail(du_dx, dv_dx, du_dy, dv_dy, width, height):
    """``log2(max(|(du/dx W, dv/dx H)|, |(du/dy W, dv/dy H)|))``, the OpenGL footprint rule."""
    du_x, dv_x, du_y, dv_y = du_dx * width, dv_dx * height, du_dy * width, dv_dy * height
    along_x = du_x * du_x + dv_x * dv_x
    along_y = du_y * du_y + dv_y * dv_y
    rho_squared = larger(along_x, along_y)
    if not (rho_squared > 0.0):
        return 0.0
    return 0.5 * np.log2(rho_squared)
