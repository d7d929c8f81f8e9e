"""Before the pixels: triangles classified, clipped and binned into tiles (numba).

The frame's stages up to the tile lists, in pipeline order::

    setup_triangle_range   culled, drawn as is, or sent to the clipper; pixel bbox
    clip_triangles         Sutherland-Hodgman (raster.clip) and a fan per clipped triangle
    bin_primitives         per-tile lists of primitives, in submission order (bin_chunk: one chunk's part)

Then ``raster/tiles.py`` rasterizes each tile with the per-pixel stages of
``raster/stages.py`` (edge functions, the top-left rule, the depth test, bary_screen ->
bary_clip, the texel fetch, the light).  Their plain twins: ``reference.py:clip_polygon_reference``
for the clipper, ``reference.py:reference_render`` for the whole frame.

Culling and orientation: screen y points down, so a triangle counter-clockwise in
NDC (front-facing, OpenGL's default) has a negative doubled area ``E_ab(c)``;
back-face culling drops ``area > 0``, and the tile walker swaps b and c of the
others so that every primitive it rasterizes has ``area > 0``.

Parallelism: the setup and binning passes run in chunks from ``PARALLEL_MIN`` triangles up
(below, waking threads costs more than the work), each chunk one call of a serial kernel, the
chunks taken by threads as they come free (``imaging.compiled.run_chunks``, not numba's
``prange``: a fork-join loop waits for a thread the OS has put aside, and parallel loops
cost seconds to compile); the lists keep submission order within each tile, so the image
does not depend on the thread count.
"""
from __future__ import annotations

import numpy as np
from numba import get_num_threads

from imaging.compiled import run_chunks
from imaging.scalar import larger, smaller

from .clip import (HALF, MAX_FAN, NEEDS_CLIP, OUT_NONFINITE, OUTSIDE_PLANES, POLYGON_ROWS, SUBPIXEL_BITS,
                   SUBPIXEL_ONE, clip_polygon, to_screen)
from .compiled import entry, entry_allocating, inner

TILE_SIZE = 64


def tile_size_for(width: int, height: int) -> int:
    """64-pixel tiles up to a megapixel (enough tiles to share between threads), 128 above (fewer
    triangles set up twice at tile borders); measured on the jeep at 784x364 and 1920x1080."""
    return TILE_SIZE if width * height <= 1 << 20 else 2 * TILE_SIZE
#: Below this many vertices or triangles the setup passes run on the calling thread.
PARALLEL_MIN = 16384
STATUS_CULLED, STATUS_DRAW, STATUS_CLIP = 0, 1, 2


@inner
def pixel_bbox(ax, ay, bx, by, cx, cy, width, height):
    """Pixels whose centres ``(i + 1/2) * 256`` lie in the triangle's fixed-point bounding box,
    clamped to the image: ``(i0, j0, i1, j1)`` inclusive (empty when ``i0 > i1`` or ``j0 > j1``)."""
    min_x = smaller(ax, smaller(bx, cx))
    max_x = larger(ax, larger(bx, cx))
    min_y = smaller(ay, smaller(by, cy))
    max_y = larger(ay, larger(by, cy))
    # smallest i with i*256 + 128 >= min_x, largest with <= max_x (>> floors, also for negatives)
    i0 = (min_x - HALF + SUBPIXEL_ONE - 1) >> SUBPIXEL_BITS
    i1 = (max_x - HALF) >> SUBPIXEL_BITS
    j0 = (min_y - HALF + SUBPIXEL_ONE - 1) >> SUBPIXEL_BITS
    j1 = (max_y - HALF) >> SUBPIXEL_BITS
    i0 = larger(i0, np.int64(0))  # (an int64 0, not a literal: one compile of larger for both)
    j0 = larger(j0, np.int64(0))
    i1 = smaller(i1, width - 1)
    j1 = smaller(j1, height - 1)
    return i0, j0, i1, j1


@entry
def setup_triangle_range(start, stop, triangles, screen, image, classified):
    """Classify triangles ``start .. stop-1``: culled, drawn as is, or sent to the clipper; store the pixel bbox.

    ``screen = (vert_fixed, vert_code)`` from the projection, ``image = (width, height,
    cull_backfaces)``, ``classified = (status (T,) int8, bbox (T, 4) int32)``, written here.

    Culled: a non-finite vertex, all three vertices outside one plane of the view
    volume, zero area in fixed point, back-facing (when culling), or no pixel
    centre inside its bounding box.  O(stop - start), serial.
    """
    vert_fixed, vert_code = screen
    width, height, cull_backfaces = image
    status, bbox = classified
    for tri in range(start, stop):
        a = triangles[tri, 0]
        b = triangles[tri, 1]
        c = triangles[tri, 2]
        code_a = vert_code[a]
        code_b = vert_code[b]
        code_c = vert_code[c]
        result = STATUS_CULLED
        if ((code_a | code_b | code_c) & OUT_NONFINITE) != 0 or (code_a & code_b & code_c & OUTSIDE_PLANES) != 0:
            result = STATUS_CULLED
        elif ((code_a | code_b | code_c) & NEEDS_CLIP) != 0:
            result = STATUS_CLIP
        else:
            ax = vert_fixed[a, 0]
            ay = vert_fixed[a, 1]
            bx = vert_fixed[b, 0]
            by = vert_fixed[b, 1]
            cx = vert_fixed[c, 0]
            cy = vert_fixed[c, 1]
            area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
            if area != 0 and not (cull_backfaces and area > 0):
                i0, j0, i1, j1 = pixel_bbox(ax, ay, bx, by, cx, cy, width, height)
                if i0 <= i1 and j0 <= j1:
                    bbox[tri, 0] = i0
                    bbox[tri, 1] = j0
                    bbox[tri, 2] = i1
                    bbox[tri, 3] = j1
                    result = STATUS_DRAW
        status[tri] = result


@entry_allocating  # (its polygons' scratch arrays: the others allocate nothing)
def clip_triangles(clip_list, triangles, verts_clip, viewport, cull_backfaces, first_vertex, extras):
    """Clip the triangles listed in ``clip_list`` (Sutherland-Hodgman, see ``clip.clip_polygon``) and
    fan-triangulate what is left into extra primitives.

    New vertices go to ``extra_*`` (index ``first_vertex + k`` in the combined vertex
    arrays).  Each extra primitive keeps its source triangle and a 3x3 matrix
    ``extra_bary[e, corner, j]``: the weight of source corner ``j`` in its corner, so
    the rasterizer reads the source's attributes.  Capacity: ``MAX_FAN`` primitives
    and ``MAX_FAN + 2`` vertices per listed triangle.  Serial: clipped triangles are
    few.  ``viewport = (width, height, guard_x, guard_y)``, ``extras = (extra_fixed, extra_zw,
    extra_tris, extra_src, extra_bary, extra_bbox)``.  Returns ``(vertex_count, primitive_count)``.
    """
    width, height, guard_x, guard_y = viewport
    extra_fixed, extra_zw, extra_tris, extra_src, extra_bary, extra_bbox = extras
    polygon = np.zeros((POLYGON_ROWS, 7))
    scratch = np.zeros((POLYGON_ROWS, 7))
    vertex_count = 0
    prim_count = 0
    for item in range(clip_list.shape[0]):
        tri = clip_list[item]
        for corner in range(3):
            vertex = triangles[tri, corner]
            for k in range(4):
                polygon[corner, k] = verts_clip[vertex, k]
            for k in range(3):
                polygon[corner, 4 + k] = 1.0 if k == corner else 0.0
        count = clip_polygon(polygon, 3, scratch, guard_x, guard_y)
        if count < 3 or count > MAX_FAN + 2:
            continue
        ok_all = True
        for index in range(count):
            x_fixed, y_fixed, depth, inv_w, ok = to_screen(polygon[index, 0], polygon[index, 1],
                                                           polygon[index, 2], polygon[index, 3], width, height)
            ok_all = ok_all and ok
            extra_fixed[vertex_count + index, 0] = x_fixed
            extra_fixed[vertex_count + index, 1] = y_fixed
            extra_zw[vertex_count + index, 0] = depth
            extra_zw[vertex_count + index, 1] = inv_w
        if not ok_all:
            continue
        for fan in range(1, count - 1):
            corners = (0, fan, fan + 1)
            ax = extra_fixed[vertex_count, 0]
            ay = extra_fixed[vertex_count, 1]
            bx = extra_fixed[vertex_count + fan, 0]
            by = extra_fixed[vertex_count + fan, 1]
            cx = extra_fixed[vertex_count + fan + 1, 0]
            cy = extra_fixed[vertex_count + fan + 1, 1]
            area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
            if area == 0 or (cull_backfaces and area > 0):
                continue
            i0, j0, i1, j1 = pixel_bbox(ax, ay, bx, by, cx, cy, width, height)
            if i0 > i1 or j0 > j1:
                continue
            for k in range(3):
                extra_tris[prim_count, k] = first_vertex + vertex_count + corners[k]
                for j in range(3):
                    extra_bary[prim_count, k, j] = polygon[corners[k], 4 + j]
            extra_src[prim_count] = tri
            extra_bbox[prim_count, 0] = i0
            extra_bbox[prim_count, 1] = j0
            extra_bbox[prim_count, 2] = i1
            extra_bbox[prim_count, 3] = j1
            prim_count += 1
        vertex_count += count
    return vertex_count, prim_count


@inner
def _prim_bbox(prim, status, bbox, extra_bbox, triangle_count):
    """``(drawn, i0, j0, i1, j1)`` of primitive ``prim`` (mesh triangle or extra)."""
    if prim < triangle_count:
        if status[prim] != STATUS_DRAW:
            return False, 0, 0, -1, -1
        return True, bbox[prim, 0], bbox[prim, 1], bbox[prim, 2], bbox[prim, 3]
    extra = prim - triangle_count
    return True, extra_bbox[extra, 0], extra_bbox[extra, 1], extra_bbox[extra, 2], extra_bbox[extra, 3]


@inner
def _count_chunk(chunk, chunk_count, prims, grid, counts):
    """``counts[chunk, tile]`` for the primitives of one chunk.  ``prims = (status, bbox, extra_bbox,
    extra_count)``, ``grid = (tile_shift, tiles_x)``: tiles of ``2**tile_shift`` pixels, so a pixel's tile
    is a shift (the bounding boxes are inside the image: no negative pixel), not an integer division,
    the slowest arithmetic instruction, four of them per primitive and pass."""
    status, bbox, extra_bbox, extra_count = prims
    tile_shift, tiles_x = grid
    triangle_count = status.shape[0]
    total = triangle_count + extra_count
    for prim in range(total * chunk // chunk_count, total * (chunk + 1) // chunk_count):
        drawn, i0, j0, i1, j1 = _prim_bbox(prim, status, bbox, extra_bbox, triangle_count)
        if drawn:
            for tile_y in range(j0 >> tile_shift, (j1 >> tile_shift) + 1):
                for tile_x in range(i0 >> tile_shift, (i1 >> tile_shift) + 1):
                    counts[chunk, tile_y * tiles_x + tile_x] += 1


@inner
def _fill_chunk(chunk, prims, grid, offsets, tile_prims):
    """One chunk's primitives into the tile lists, from ``offsets[chunk]`` on (which this advances)."""
    status, bbox, extra_bbox, extra_count = prims
    tile_shift, tiles_x = grid
    triangle_count = status.shape[0]
    total = triangle_count + extra_count
    chunk_count = offsets.shape[0]
    cursor = offsets[chunk]  # advanced in place: the offsets are the fill's own scratch
    for prim in range(total * chunk // chunk_count, total * (chunk + 1) // chunk_count):
        drawn, i0, j0, i1, j1 = _prim_bbox(prim, status, bbox, extra_bbox, triangle_count)
        if drawn:
            for tile_y in range(j0 >> tile_shift, (j1 >> tile_shift) + 1):
                for tile_x in range(i0 >> tile_shift, (i1 >> tile_shift) + 1):
                    tile = tile_y * tiles_x + tile_x
                    tile_prims[cursor[tile]] = prim
                    cursor[tile] += 1


@entry
def bin_chunk(chunk, prims, grid, counts, pass_number, offsets, tile_prims):
    """One chunk's part of a binning pass (``counts.shape[0]`` chunks in all): pass 0 counts its primitives
    per tile into ``counts[chunk]``, pass 1 writes them into the tile lists from ``offsets[chunk]`` on."""
    if pass_number == 0:
        _count_chunk(chunk, counts.shape[0], prims, grid, counts)
    else:
        _fill_chunk(chunk, prims, grid, offsets, tile_prims)


def chunk_count_for(items: int) -> int:
    """Chunks for a front-end pass over ``items`` vertices, triangles or primitives: one below ``PARALLEL_MIN``
    (waking threads costs more than the work), else four per thread, so that a thread slowed by another
    process takes fewer (``imaging.compiled.run_chunks``)."""
    return 1 if items < PARALLEL_MIN else 4 * get_num_threads()


def run_in_ranges(range_kernel, items: int, *arguments) -> None:
    """``range_kernel(start, stop, *arguments)`` over ``0 .. items - 1`` in ``chunk_count_for(items)`` ranges of
    (nearly) equal size, on ``run_chunks`` (a serial kernel over a range of vertices or triangles)."""
    chunks = chunk_count_for(items)
    run_chunks(lambda chunk, _: range_kernel(items * chunk // chunks, items * (chunk + 1) // chunks, *arguments),
               chunks)


def bin_chunk_arguments(status, bbox, extra_bbox, extra_count, tile_size, tiles_x, chunk_count, tile_count):
    """The counting pass's call of ``bin_chunk`` for chunk 0, ``(0, prims, grid, counts, 0, counts, counts[0])``
    with zero counts (``chunk_count x tile_count``): what ``bin_primitives`` calls it with, and the types a compile
    without binning needs (the filling pass's offsets and tile lists have the types of the counts and their row)."""
    counts = np.zeros((chunk_count, tile_count), np.int64)
    prims = (status, bbox, extra_bbox, int(extra_count))
    grid = (int(tile_size).bit_length() - 1, int(tiles_x))  # (tile_shift, tiles_x)
    return 0, prims, grid, counts, 0, counts, counts[0]


def bin_primitives(status, bbox, extra_bbox, extra_count, width, height, tile_size=TILE_SIZE):
    """Per-tile primitive lists: ``(tile_start (tiles+1,), tile_prims)``; tile ``t``'s list is
    ``tile_prims[tile_start[t]:tile_start[t+1]]``.  Two passes in chunks (count, fill) and a prefix sum.
    ``tile_size`` is a power of two."""
    if tile_size < 1 or tile_size & (tile_size - 1):
        raise ValueError(f"bin_primitives: tile_size must be a power of two, got {tile_size}")
    tiles_x = (width + tile_size - 1) // tile_size
    tiles_y = (height + tile_size - 1) // tile_size
    tile_count = tiles_x * tiles_y
    chunk_count = chunk_count_for(status.shape[0] + extra_count)
    _chunk, prims, grid, counts, _pass, _offsets, _row = bin_chunk_arguments(status, bbox, extra_bbox, extra_count,
                                                                            tile_size, tiles_x, chunk_count, tile_count)
    run_chunks(lambda chunk, _: bin_chunk(chunk, prims, grid, counts, 0, counts, counts[0]), chunk_count)
    order = counts.T.ravel()  # tile-major, chunk-minor: chunk 0's primitives first within each tile
    starts = np.zeros(order.size + 1, np.int64)
    np.cumsum(order, out=starts[1:])
    offsets = np.ascontiguousarray(starts[:-1].reshape(tile_count, chunk_count).T)
    tile_start = np.append(starts[:-1:chunk_count], starts[-1]) if tile_count else np.zeros(1, np.int64)
    tile_prims = np.empty(int(starts[-1]), np.int64)
    run_chunks(lambda chunk, _: bin_chunk(chunk, prims, grid, counts, 1, offsets, tile_prims), chunk_count)
    return tile_start, tile_prims, tiles_x, tiles_y
