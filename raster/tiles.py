"""The tile rasterizer: each tile of the image cleared, made visible, then shaded (numba).

The per-pixel ideas live in ``raster/stages.py`` (one function each, with their
plain twins in ``raster/reference.py``); this module only walks tiles, rows and
primitives and calls them in pipeline order.  The bundles (tuples numba accepts,
so no function takes more than a handful of parameters)::

    bins      = (tile_start, tile_prims, tiles_x, tile_size)          raster.rasterize.bin_primitives
    geometry  = (triangles, extra_tris, extra_src, extra_bary, vert_fixed, vert_zw)
    materials = (corner_uvs, tri_material, material_texture, material_colour)
    sampler   = (packed, packed_levels, first_level, level_count, texture_filter, texture_wrap, filtered)
                (filtered: the address of ``filtered_texels``, 0 when the filter is bilinear)
    lighting  = (shading, tri_intensity, corner_shade, light_direction, ambient)
    frame     = (color (H*W*3,) uint8, depth (H*W,) float32 (or (0,): no depth image wanted),
                 background_row (3 * tile_size,) uint8, width, height)
    scratch   = tile_scratch(tile_size): one per thread, ``(buffers, span)``: the tile's own depth and
                visible buffers, and the per-pixel values of a run

Parallelism: ``raster_tile_list`` releases the GIL, and ``raster.render`` hands
interleaved lists of whole tile rows to a pool of Python threads, whichever is free (a thread
the OS has put aside does not hold the frame up).  Each tile's pixels are written
only by the thread that took it, and within a tile primitives go in submission
order, so the image does not depend on the thread count or the tile size.  NB: not
numba's ``prange``: its parallel passes cost seconds of compile time for a loop
whose body is one call, and the pool costs ~0.1 ms a frame.

Per tile, two passes:

1. visibility, in submission order: ``triangle_setup`` at the first pixel centre of
   the primitive's bounding box (clipped to the tile), then per row ``span_coverage``
   (a span holding every covered pixel, from float estimates of the edges' bounds) and
   ``depth_test_span`` (the exact edge test per pixel, then the depth test, float32,
   less-than), which records the primitive in ``visible``;
2. shading, once per visible pixel (deferred: with 3-4x overdraw on the jeep most
   fragments never get textured), a run of pixels of one primitive along a row at a time
   (``shade_span``), stage after stage over the whole run: ``bary_screen_span`` and
   ``bary_clip_span``, ``interpolate_span``, the texel fetch (bilinear: ``texture.bilinear_span``;
   nearest and trilinear: ``filtered_texels``, ``fetch_texel`` per pixel), then ``shade_intensity`` and
   ``clamp_byte`` per pixel.  Each stage is a loop of the same formula over the run, which
   LLVM can turn into vector instructions (in the machine code it does for ``bary_clip_span``,
   ``interpolate_span`` and the bilinear taps and blends; the texel reads stay scalar loads):
   the same numbers as one pixel at a time; frames 1.2x (784x364) to 1.6x (1920x1080) faster.  A primitive's
   setup (``primitive_setup``) is shared by its runs until another primitive comes.

NB: what runs once per run or per row is ``@inner_inlined`` (``shade_span`` and the span stages it calls,
``primitive_setup``, ``bary_screen_span``, ``span_coverage``): a run is ~8 pixels on the jeep, and a call
hands over every array as seven to nine machine words (data, shape, strides...), which cost more than
the run's arithmetic.  Inlined, the same numbers: frames 0.77x (784x364), 0.88x (1920x1080), 0.80x (20k
triangles) the time, measured in one process against the calls.  The two passes are ``@inner_pass``: each has
machine code of its own, which the tile kernel, ``raster_tile_list``, calls through its address
(``imaging/pass_calls.py``; ``pass_addresses`` gets them) instead of linking the passes' code into its own.  So an
edit to a stage recompiles the pass that calls it, and the tile kernel loads: linked, the tile kernel's compile made
the machine code of both passes again, the largest part of recompiling after an edit (the next frame after an edit
to ``stages.interpolate``, in a new process: 2.8-3.9 s against 4.0-5.0 s, five alternating pairs).  The tile kernel is an ``@entry_driver``
(``imaging/final_module.py``): LLVM does not optimise the code of a tile's clear and store over again inside it.
The texel fetch of the nearest and trilinear filters is a pass too (``filtered_texels``), which ``shade_span``
calls through the address in the sampler bundle: a frame that samples bilinear, the default, does not compile
it (nor ``fetch_texel``, its samplers and trilinear's footprint: 0.5-0.6 s of the first frame's compile CPU).

Cost: O(rows of bounding boxes + covered pixels) + O(visible pixels x filter taps).
"""
from __future__ import annotations

import numpy as np

from imaging.pass_calls import call_pass, pass_address
from imaging.scalar import larger, smaller

from .compiled import entry_driver, inner, inner_inlined, inner_pass
from .rasterize import pixel_bbox
from .stages import (FILTER_BILINEAR, NO_MATERIAL_GREY, SHADE_FLAT, SHADE_GOURAUD, SHADE_PHONG, bary_clip_span,
                     bary_screen_span, clamp_byte, corner_triple, depth_test_span, fetch_texel, interpolate_span,
                     shade_intensity, span_coverage, triangle_setup, uv_footprint)
from .texture import bilinear_span, level_geometry


@inner
def primitive_corners(prim, geometry):
    """Vertices of primitive ``prim`` (a mesh triangle, or past them a clipped extra) oriented so that
    ``area > 0``.

    Returns ``(source, extra, vertices, corner_b_c, corners_fixed, area)``: the source
    triangle, the extra index (-1 for a mesh triangle), the vertex indices playing a,
    b, c, which corners of the primitive play b and c (a is corner 0), their
    fixed-point positions ``(ax, ay, bx, by, cx, cy)`` and the doubled area (0: degenerate).
    """
    triangles, extra_tris, extra_src, _extra_bary, vert_fixed, _vert_zw = geometry
    triangle_count = triangles.shape[0]
    if prim >= triangle_count:
        extra = prim - triangle_count
        source = extra_src[extra]
        va = extra_tris[extra, 0]
        vb = extra_tris[extra, 1]
        vc = extra_tris[extra, 2]
    else:
        extra = -1
        source = prim
        va = triangles[prim, 0]
        vb = triangles[prim, 1]
        vc = triangles[prim, 2]
    kb, kc = 1, 2
    ax = vert_fixed[va, 0]
    ay = vert_fixed[va, 1]
    bx = vert_fixed[vb, 0]
    by = vert_fixed[vb, 1]
    cx = vert_fixed[vc, 0]
    cy = vert_fixed[vc, 1]
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if area < 0:  # front-facing (culling was decided at setup): swap b and c
        vb, vc = vc, vb
        kb, kc = kc, kb
        bx, cx = cx, bx
        by, cy = cy, by
        area = -area
    return source, extra, (va, vb, vc), (kb, kc), (ax, ay, bx, by, cx, cy), area


@inner
def clear_tile(frame, buffers, tile_box):
    """Depth 1 and no primitive in the tile's buffers, the background colour over the tile's pixels of
    the image (plain loops, which LLVM turns into fills and copies)."""
    color, _depth_image, background_row, width, _height = frame
    depth, visible = buffers
    tile_x0, tile_y0, tile_x1, tile_y1 = tile_box
    span = tile_x1 - tile_x0 + 1
    depth[:] = 1.0  # a scalar into a slice: a fill, no shape check to compile
    visible[:] = -1
    for j in range(tile_y0, tile_y1 + 1):
        first = j * width + tile_x0
        row = color[3 * first:3 * (first + span)]
        for k in range(3 * span):
            row[k] = background_row[k]


@inner
def store_depth(frame, buffers, tile_box, tile_size):
    """The tile's depths into the depth image, when one is wanted (``frame``'s depth not empty)."""
    _color, depth_image, _background_row, width, _height = frame
    depth = buffers[0]
    if depth_image.shape[0] == 0:
        return
    tile_x0, tile_y0, tile_x1, tile_y1 = tile_box
    span = tile_x1 - tile_x0 + 1
    for j in range(tile_y0, tile_y1 + 1):
        image_row = depth_image[j * width + tile_x0:j * width + tile_x0 + span]
        tile_row = depth[(j - tile_y0) * tile_size:(j - tile_y0) * tile_size + span]
        for k in range(span):
            image_row[k] = tile_row[k]


@inner_pass
def visibility_pass(tile, bins, geometry, frame, buffers, tile_box):
    """Pass 1: every primitive of the tile's list, in submission order, depth-tested into the tile's
    ``buffers = (depth, visible)`` (tile_size x tile_size, row by row from the tile's first pixel)."""
    tile_start, tile_prims, _tiles_x, tile_size = bins
    _color, _depth_image, _background_row, width, height = frame
    depth, visible = buffers
    vert_zw = geometry[5]
    tile_x0, tile_y0, tile_x1, tile_y1 = tile_box
    for item in range(tile_start[tile], tile_start[tile + 1]):
        prim = tile_prims[item]
        _source, _extra, vertices, _corner_b_c, corners_fixed, area = primitive_corners(prim, geometry)
        if area == 0:
            continue
        ax, ay, bx, by, cx, cy = corners_fixed
        i0, j0, i1, j1 = pixel_bbox(ax, ay, bx, by, cx, cy, width, height)
        i0 = larger(i0, tile_x0)
        j0 = larger(j0, tile_y0)
        i1 = smaller(i1, tile_x1)
        j1 = smaller(j1, tile_y1)
        if i0 > i1 or j0 > j1:
            continue
        edge_row, step_x, step_y, bias, inv_step_x = triangle_setup(corners_fixed, i0, j0)
        inv_area = 1.0 / np.float64(area)
        depth_abc = (vert_zw[vertices[0], 0], vert_zw[vertices[1], 0], vert_zw[vertices[2], 0])
        for j in range(j0, j1 + 1):
            first_k, last_k = span_coverage(edge_row, step_x, inv_step_x, bias, np.int64(i1 - i0))
            if first_k <= last_k:
                edge_first = (edge_row[0] + first_k * step_x[0], edge_row[1] + first_k * step_x[1],
                              edge_row[2] + first_k * step_x[2])
                pixels = ((j - tile_y0) * tile_size + i0 - tile_x0 + first_k, last_k - first_k + 1)  # in the tile
                edges = (edge_first, step_x, bias)
                depth_test_span(edges, inv_area, depth_abc, pixels, np.int32(prim), depth, visible)
            edge_row = (edge_row[0] + step_y[0], edge_row[1] + step_y[1], edge_row[2] + step_y[2])


@inner_inlined
def primitive_setup(prim, geometry, materials, sampler, lighting):
    """What every pixel of one primitive shares: corners, 1/w, texture coordinates, material and the
    lighting inputs at its corners.

    Returns ``(corners_fixed, inv_area, inv_w, uv_u, uv_v, texture, sampling, base_rgb,
    flat_intensity, corner_shade)``; ``sampling = (level0, level_count, filter, wrap)``
    of the texture (see ``stages.fetch_texel``); ``corner_shade`` is 3 channels x 3 corners
    (gouraud uses channel 0).
    """
    corner_uvs, tri_material, material_texture, material_colour = materials
    extra_bary = geometry[3]
    vert_zw = geometry[5]
    shading, tri_intensity, corner_normals_or_shade, _light, _ambient = lighting
    source, extra, vertices, corner_b_c, corners_fixed, area = primitive_corners(prim, geometry)
    inv_area = 1.0 / np.float64(area)
    inv_w = (vert_zw[vertices[0], 1], vert_zw[vertices[1], 1], vert_zw[vertices[2], 1])
    uv_u = corner_triple(corner_uvs, source, np.int64(0), extra_bary, extra, corner_b_c)
    uv_v = corner_triple(corner_uvs, source, np.int64(1), extra_bary, extra, corner_b_c)
    material = tri_material[source]
    texture = material_texture[material] if material >= 0 else -1
    base_rgb = (NO_MATERIAL_GREY, NO_MATERIAL_GREY, NO_MATERIAL_GREY)
    if material >= 0:
        base_rgb = (material_colour[material, 0], material_colour[material, 1], material_colour[material, 2])
    flat_intensity = 1.0
    if shading == SHADE_FLAT:
        flat_intensity = tri_intensity[source]
    no_shade = (0.0, 0.0, 0.0)
    shade_0 = shade_1 = shade_2 = no_shade
    if shading == SHADE_GOURAUD or shading == SHADE_PHONG:
        shade_0 = corner_triple(corner_normals_or_shade, source, np.int64(0), extra_bary, extra, corner_b_c)
    if shading == SHADE_PHONG:
        shade_1 = corner_triple(corner_normals_or_shade, source, np.int64(1), extra_bary, extra, corner_b_c)
        shade_2 = corner_triple(corner_normals_or_shade, source, np.int64(2), extra_bary, extra, corner_b_c)
    corner_shade = (shade_0, shade_1, shade_2)
    _texels, _texel_levels, first_level, level_count, texture_filter, texture_wrap, _filtered = sampler
    sampling = (np.int64(0), np.int64(1), texture_filter, texture_wrap)
    if texture >= 0:
        sampling = (first_level[texture], level_count[texture], texture_filter, texture_wrap)
    return corners_fixed, inv_area, inv_w, uv_u, uv_v, texture, sampling, base_rgb, flat_intensity, corner_shade


def tile_scratch(tile_size: int) -> tuple:
    """One thread's scratch: ``(buffers, span)``.  ``buffers = (depth (n * n) float32, visible (n * n) int32)``
    for the tile being drawn (``n = tile_size``, row by row): kept per thread rather than over the whole
    image, they stay in the cache and never go out to memory (at 1920x1080 that was 16 MB a frame).  ``span``
    is ``shade_span``'s: the per-pixel values of a run of at most ``n`` pixels, ``(bary_clip (3, n), inv_q (n),
    uv (2, n), rgb (3, n), (taps (4, n) int64, fractions (2, n), texel_values (4, n) uint32))``, 136 bytes a
    pixel of a tile row (17 KB for 128-pixel tiles): it stays in the L1 cache."""
    n = int(tile_size)
    buffers = (np.empty(n * n, np.float32), np.empty(n * n, np.int32))
    span = (np.empty((3, n)), np.empty(n), np.empty((2, n)), np.empty((3, n)),
            (np.empty((4, n), np.int64), np.empty((2, n)), np.empty((4, n), np.uint32)))
    return buffers, span


@inner_pass
def filtered_texels(texels, texel_levels, sampling, corners, uv, inv_q, count, rgb):
    """The texels of a run of ``count`` pixels with the nearest or the trilinear filter, into ``rgb``:
    ``fetch_texel`` per pixel (trilinear reads its level of detail from the primitive's footprint, worked
    out here once per run from ``corners = (corners_fixed, inv_area, inv_w, uv_u, uv_v)``).  A pass of its
    own, which ``shade_span`` calls through its address (the sampler bundle's ``filtered``): a frame
    sampled bilinear compiles none of it."""
    footprint = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    if sampling[2] > FILTER_BILINEAR:
        corners_fixed, inv_area, inv_w, uv_u, uv_v = corners
        footprint = uv_footprint(corners_fixed, inv_area, inv_w, uv_u, uv_v)
    for k in range(count):
        rgb[0, k], rgb[1, k], rgb[2, k] = fetch_texel(texels, texel_levels, sampling, uv[0, k], uv[1, k], footprint,
                                                      inv_q[k])


@inner_inlined
def shade_span(setup, textures, light, span, color, scratch):
    """Shade ``count`` pixels of one primitive along a row, one stage at a time over all of them (each
    stage a loop LLVM can vectorise): bary_screen (exact edges) -> bary_clip -> u, v -> texels ->
    light -> bytes.  ``setup`` from ``primitive_setup`` (numbers only), ``textures = (texels, texel_levels,
    filtered)`` from the sampler bundle, ``light = (shading, (l_x, l_y, l_z, ambient))``, ``span = (i, j, count,
    first_pixel)``, ``scratch`` the ``span`` part of ``tile_scratch``."""
    corners_fixed, inv_area, inv_w, uv_u, uv_v, texture, sampling, base_rgb, flat_intensity, corner_shade = setup
    texels, texel_levels, filtered = textures
    shading, light_ambient = light
    i, j, count, first_pixel = span
    bary_clip, inv_q, uv, rgb, span_texture = scratch
    edge, step = bary_screen_span(corners_fixed, i, j)
    bary_clip_span(edge, step, inv_area, inv_w, count, bary_clip, inv_q)
    if texture >= 0:
        interpolate_span(bary_clip, uv_u, count, uv[0])
        interpolate_span(bary_clip, uv_v, count, uv[1])
        level0, _level_count, texture_filter, texture_wrap = sampling
        if texture_filter == FILTER_BILINEAR:  # the default: taps, texel reads and blends as vector loops
            bilinear_span(texels, level_geometry(texel_levels, level0), texture_wrap, uv, count, span_texture, rgb)
        else:  # nearest, trilinear: filtered_texels, compiled for the first frame that samples so
            call_pass(filtered, (texels, texel_levels, sampling, (corners_fixed, inv_area, inv_w, uv_u, uv_v), uv,
                                 inv_q, count, rgb))
    else:
        for k in range(count):
            rgb[0, k], rgb[1, k], rgb[2, k] = base_rgb
    for k in range(count):
        intensity = shade_intensity(shading, light_ambient, (bary_clip[0, k], bary_clip[1, k], bary_clip[2, k]),
                                    flat_intensity, corner_shade)
        pixel = first_pixel + k
        color[3 * pixel] = clamp_byte(rgb[0, k] * intensity)
        color[3 * pixel + 1] = clamp_byte(rgb[1, k] * intensity)
        color[3 * pixel + 2] = clamp_byte(rgb[2, k] * intensity)


def compile_shading_stages(geometry: tuple, sampler: tuple, span: tuple) -> None:
    """Compile (or load from numba's cache) what the shading pass's chain of calls needs first: the primitive's
    corners (``primitive_corners``, ``primitive_setup``'s first call; the visibility pass calls it too) and the
    bilinear texel fetch (``compile_span_texture_stages``), for the ``geometry`` and ``sampler`` bundles and a
    thread's ``span`` scratch.  ``tweenlab.compile_ahead``'s helper compiles them while this process compiles the
    rest of the shading pass, which then finds them in the cache."""
    compile_primitive_corners(geometry)
    compile_span_texture_stages(sampler, span)


def compile_primitive_corners(geometry: tuple):
    """Compile (or load from numba's cache) ``primitive_corners`` for a primitive (int64) of the ``geometry`` bundle,
    as both passes call it; its return type (None with the JIT off)."""
    from numba import config, typeof, types

    if config.DISABLE_JIT:
        return None
    arguments = (types.int64, typeof(geometry))
    primitive_corners.compile(arguments)
    return primitive_corners.overloads[arguments].signature.return_type


def compile_span_texture_stages(sampler: tuple, span: tuple) -> None:
    """Compile (or load from numba's cache) the texture stage that ``shade_span`` calls for bilinear sampling,
    ``bilinear_span`` (and what it calls), with the argument types ``shade_span`` gives it: from the ``sampler``
    bundle and a thread's ``span`` scratch (``tile_scratch``).  A process compiling the shading pass then finds
    it in the cache: ``tweenlab.compile_ahead`` has its helper process compile it meanwhile.
    NB: these are the types of ``shade_span``'s call: change the call and this together
    (``tests/test_compile_ahead.py`` checks they agree)."""
    from numba import config, typeof, types

    if config.DISABLE_JIT:
        return
    texels, texel_levels, _first_level, _level_count, _texture_filter, texture_wrap = sampler[:6]
    _bary_clip, _inv_q, uv, rgb, span_texture = span
    integer = types.int64
    level_arguments = (typeof(texel_levels), integer)
    level_geometry.compile(level_arguments)
    geometry = level_geometry.overloads[level_arguments].signature.return_type
    bilinear_span.compile((typeof(texels), geometry, typeof(texture_wrap), typeof(uv), integer, typeof(span_texture),
                           typeof(rgb)))


def filtered_texels_arguments(geometry: tuple, sampler: tuple, span: tuple) -> tuple:
    """Arguments of the types ``shade_span`` gives ``filtered_texels``, for a frame's ``geometry`` bundle, the first
    six items of its ``sampler`` bundle and a thread's ``span`` scratch (``tile_scratch``): the texture's
    ``sampling`` integers, the primitive's corners (``vert_fixed``'s integers), area and 1/w (``vert_zw``'s numbers)
    and corner coordinates.  NB: change ``shade_span``'s call and this together (``tests/test_pass_calls.py``
    checks they agree)."""
    texels, texel_levels = sampler[:2]
    _bary_clip, inv_q, uv, rgb, _span_texture = span
    fixed, number = geometry[4].dtype.type(0), geometry[5].dtype.type(0)
    sampling = (np.int64(0),) * 4
    corners = ((fixed,) * 6, 0.0, (number,) * 3, (0.0,) * 3, (0.0,) * 3)
    return texels, texel_levels, sampling, corners, uv, inv_q, np.int64(0), rgb


def filtered_texels_address(geometry: tuple, sampler: tuple, span: tuple):
    """The sampler bundle's ``filtered``: 0 when the filter (``sampler[4]``) is bilinear, as ``shade_span`` then
    never calls ``filtered_texels``; else the address of its machine code for ``filtered_texels_arguments``
    (compiling it, or loading it from the cache, the first time)."""
    if sampler[4] == FILTER_BILINEAR:
        return 0
    return pass_address(filtered_texels, filtered_texels_arguments(geometry, sampler, span))


def compile_visibility_stages(geometry: tuple, buffers: tuple) -> None:
    """Compile (or load from numba's cache) the stages that ``visibility_pass`` calls, ``primitive_corners``,
    ``pixel_bbox``, ``triangle_setup``, ``span_coverage`` and ``depth_test_span`` (and what they call), with the
    argument types the pass gives them: from the ``geometry`` bundle and a thread's tile ``buffers``.  A process
    compiling the pass itself then finds them in the cache: ``tweenlab.compile_ahead`` has its helper process
    compile them while this process compiles the shading pass.  NB: these are the types of the pass's calls:
    change the calls and this together (``tests/test_compile_ahead.py`` checks they agree)."""
    from numba import config, typeof, types

    if config.DISABLE_JIT:
        return
    depth, visible = buffers
    integer, number = types.int64, types.float64
    corners_fixed = compile_primitive_corners(geometry)[4]
    pixel_bbox.compile((*corners_fixed, integer, integer))
    setup_arguments = (corners_fixed, integer, integer)
    triangle_setup.compile(setup_arguments)
    edge_row, step_x, _step_y, bias, inv_step_x = triangle_setup.overloads[setup_arguments].signature.return_type
    span_coverage.compile((edge_row, step_x, inv_step_x, bias, integer))
    edges = types.Tuple((edge_row, step_x, bias))  # edge_first: edge_row's type (its sums stay int64)
    depth_test_span.compile((edges, number, types.UniTuple(number, 3), types.UniTuple(integer, 2), types.int32,
                             typeof(depth), typeof(visible)))


@inner_pass
def shading_pass(where, bins, geometry, materials, sampler, lighting, frame, scratch):
    """Pass 2: shade each visible pixel of the tile once, a run of pixels of one primitive at a time
    (``shade_span``), sharing the primitive's setup across its runs until another primitive
    comes.  ``where = (tile, tile_box)``.  The bundles are unpacked here, once: the spans take numbers,
    the two texel arrays and the scratch."""
    tile, tile_box = where
    tile_start, tile_prims, _tiles_x, tile_size = bins
    color, _depth_image, _background_row, width, _height = frame
    (_depth, visible), span_scratch = scratch
    texels, texel_levels, _first_level, _level_count, _texture_filter, _texture_wrap, filtered = sampler
    textures = (texels, texel_levels, filtered)
    shading, _tri_intensity, _corner_shade, light_direction, ambient = lighting
    light = (shading, (light_direction[0], light_direction[1], light_direction[2], ambient))
    tile_x0, tile_y0, tile_x1, tile_y1 = tile_box
    if tile_start[tile] == tile_start[tile + 1]:
        return  # nothing touches the tile: all background
    current = np.int64(tile_prims[tile_start[tile]])
    setup = primitive_setup(current, geometry, materials, sampler, lighting)
    for j in range(tile_y0, tile_y1 + 1):
        row_first = j * width
        in_tile = (j - tile_y0) * tile_size - tile_x0  # visible[in_tile + i]: pixel (i, j) of the image
        i = tile_x0
        while i <= tile_x1:
            prim = np.int64(visible[in_tile + i])  # one type for primitive_setup: int64, as in the tile lists
            end = i + 1
            while end <= tile_x1 and visible[in_tile + end] == prim:
                end += 1
            if prim >= 0:  # (else background, already cleared)
                if prim != current:
                    current = prim
                    setup = primitive_setup(prim, geometry, materials, sampler, lighting)
                shade_span(setup, textures, light, (i, j, end - i, row_first + i), color, span_scratch)
            i = end


@entry_driver
def raster_tile_list(tile_list, passes, bins, geometry, materials, sampler, lighting, frame, scratch):
    """Clear, make visible and shade the tiles in ``tile_list`` (int64), one after another.  Releases
    the GIL: ``raster.render`` runs one list at a time per worker thread, each thread with its own
    ``scratch`` (``tile_scratch``).  ``passes = pass_addresses(...)``: the two passes are called through the
    addresses of their machine code (``imaging/pass_calls.py``), so an edit to a stage recompiles its pass
    alone, not this function too."""
    visibility, shading = passes
    _tile_start, _tile_prims, tiles_x, tile_size = bins
    width, height = frame[3], frame[4]
    for item in range(tile_list.shape[0]):
        tile = tile_list[item]
        tile_x0 = (tile % tiles_x) * tile_size
        tile_y0 = (tile // tiles_x) * tile_size
        tile_box = (tile_x0, tile_y0, smaller(tile_x0 + tile_size, width) - 1,
                    smaller(tile_y0 + tile_size, height) - 1)
        buffers = scratch[0]
        clear_tile(frame, buffers, tile_box)
        call_pass(visibility, (tile, bins, geometry, frame, buffers, tile_box))  # visibility_pass
        store_depth(frame, buffers, tile_box, tile_size)
        call_pass(shading, ((tile, tile_box), bins, geometry, materials, sampler, lighting, frame,  # shading_pass
                            scratch))


def tile_kernel_arguments(bundles: tuple, scratch: tuple) -> dict:
    """Arguments of the types ``raster_tile_list`` gives each function it calls, by name, for a frame's ``bundles``
    (``(bins, geometry, materials, sampler, lighting, frame)``) and one thread's ``scratch``: a tile and its box
    are int64 there, as ``tile_list`` is."""
    bins, geometry, materials, sampler, lighting, frame = bundles
    tile, tile_box, tile_size = np.int64(0), (0, 0, 0, 0), np.int64(bins[3])
    return {"visibility_pass": (tile, bins, geometry, frame, scratch[0], tile_box),
            "shading_pass": ((tile, tile_box), bins, geometry, materials, sampler, lighting, frame, scratch),
            "clear_tile": (frame, scratch[0], tile_box),
            "store_depth": (frame, scratch[0], tile_box, tile_size)}


def pass_addresses(bundles: tuple, scratch: tuple) -> tuple:
    """``(visibility, shading)``, the addresses of the two passes' machine code for these bundles' types, for
    ``raster_tile_list`` (compiling them, or loading them from the cache, the first time)."""
    arguments = tile_kernel_arguments(bundles, scratch)
    return (pass_address(visibility_pass, arguments["visibility_pass"]),
            pass_address(shading_pass, arguments["shading_pass"]))


#: The numba functions the tile kernel is made of: the driver and the passes it calls by address (which its own
#: code does not link, so ``kernel_cache.kernels_called`` of the driver does not reach them).
TILE_KERNEL = (raster_tile_list, visibility_pass, shading_pass)
