"""The rendering pipeline: settings, a frame buffer, and a Renderer that prepares a mesh once.

One frame, stage by stage (numpy for whole arrays, numba for the loops)::

    verts_world --world_to_clip--> verts_clip     clip.project_vertex_range   (in chunks over vertices)
    verts_clip  --classify-------> draw / clip    rasterize.setup_triangle_range (in chunks over triangles)
    clip list   --Sutherland-Hodgman--> extras    rasterize.clip_triangles (serial, few triangles)
    primitives  --bbox---------> tile lists      rasterize.bin_primitives (count + fill, in chunks)
    tiles       --edge functions, z, texture--> color, depth   tiles.raster_tile_list (a thread pool over
                                                               tile lists: tile_lists.run_tiles; its stages in
                                                               raster/stages.py)
    (ssaa k)    --k x k box filter--> the output size

Shading (one directional light towards ``light_direction``, world space, plus ambient)::

    intensity = ambient + (1 - ambient) * max(0, n . l)       color = base * intensity

with ``n`` the face normal (flat), per-corner intensities interpolated (gouraud)
or the interpolated, renormalised normal (phong); ``none`` shows the texture (or the
material's diffuse colour) unlit.  Base colour: the texel, or the diffuse colour
of an untextured material.
"""
from __future__ import annotations

import functools
import threading
from dataclasses import dataclass

import numpy as np

from imaging import resize  # raster may import imaging (never tweenlab)

from . import clip as clip_module
from . import rasterize, stages, tiles
from .camera import Camera
from .mesh import Mesh
from .option_names import NORMAL_SHADINGS, SHADINGS
from .texture import FILTERS, WRAPS, TextureAtlas, clamp_uvs, pack_textures
from .tile_lists import run_tiles


class RenderError(ValueError):
    """Bad render settings or vertex arrays: the message names the field and the value."""


@dataclass(frozen=True)
class RenderSettings:
    """How to render a frame.  ``background`` is 0..255 RGB; ``ssaa = k`` renders at k x k the size."""

    width: int = 784
    height: int = 364
    shading: str = "none"
    texture_filter: str = "bilinear"
    texture_wrap: str = "repeat"
    ssaa: int = 1
    background: tuple[int, int, int] = (0, 0, 0)
    cull_backfaces: bool = False
    light_direction: tuple[float, float, float] = (-0.35, 0.8, -0.5)
    ambient: float = 0.35

    def __post_init__(self):
        for name in ("width", "height", "ssaa"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
                raise RenderError(f"render setting {name} must be a positive integer, got {value!r}")
        if self.width * self.ssaa > 16384 or self.height * self.ssaa > 16384:
            raise RenderError(f"render size {self.width}x{self.height} with ssaa {self.ssaa} exceeds 16384 pixels a side")
        if self.shading not in SHADINGS:
            raise RenderError(f"render setting shading must be one of {SHADINGS}, got {self.shading!r}")
        if self.texture_filter not in FILTERS:
            raise RenderError(f"render setting texture_filter must be one of {FILTERS}, got {self.texture_filter!r}")
        if self.texture_wrap not in WRAPS:
            raise RenderError(f"render setting texture_wrap must be one of {WRAPS}, got {self.texture_wrap!r}")
        background = tuple(self.background)
        if len(background) != 3 or not all(isinstance(c, (int, np.integer)) and 0 <= c <= 255 for c in background):
            raise RenderError(f"render setting background must be three integers 0..255, got {self.background!r}")
        light = np.asarray(self.light_direction, dtype=np.float64)
        if light.shape != (3,) or not np.all(np.isfinite(light)) or not np.any(light):
            raise RenderError(f"render setting light_direction must be a non-zero 3-vector, got {self.light_direction!r}")
        if not (0.0 <= self.ambient <= 1.0):
            raise RenderError(f"render setting ambient must be in [0, 1], got {self.ambient!r}")


@dataclass
class FrameBuffer:
    """A rendered frame: ``color`` (H, W, 3) uint8, row 0 at the top; ``depth`` (H, W) float32 window
    depth in [0, 1] (1 where nothing was drawn), or None when not requested."""

    color: np.ndarray
    depth: np.ndarray | None = None

    def __repr__(self) -> str:
        height, width = self.color.shape[:2]
        depth = "none" if self.depth is None else f"{int(np.count_nonzero(self.depth < 1.0))} pixels drawn"
        return f"FrameBuffer({width}x{height}, depth: {depth})"

    def to_image(self):
        """The colour as a Pillow RGB image."""
        from PIL import Image

        return Image.fromarray(np.ascontiguousarray(self.color), "RGB")

    def _repr_png_(self) -> bytes:
        """PNG bytes, so that a notebook shows the frame."""
        import io

        buffer = io.BytesIO()
        self.to_image().save(buffer, format="PNG")
        return buffer.getvalue()


@dataclass
class _Scratch:
    """Per-vertex and per-triangle arrays reused from frame to frame (sizes fixed by the mesh)."""

    verts_clip: np.ndarray
    vert_fixed: np.ndarray
    vert_zw: np.ndarray
    vert_code: np.ndarray
    status: np.ndarray
    bbox: np.ndarray


@dataclass(frozen=True)
class _FrontEnd:
    """What the front end hands the tiles: the frame's size, the tile lists (``rasterize.bin_primitives``), the
    primitives made by clipping and the screen-space vertices (fixed point, z/w and 1/w)."""

    width: int
    height: int
    tile_size: int
    tile_start: np.ndarray
    tile_prims: np.ndarray
    tiles_x: int
    tile_count: int
    extra_tris: np.ndarray
    extra_src: np.ndarray
    extra_bary: np.ndarray
    vert_fixed: np.ndarray
    vert_zw: np.ndarray


def downsample_ssaa(color_hi: np.ndarray, factor: int, width: int, height: int) -> np.ndarray:
    """SSAA resolve: the mean over ``factor x factor`` blocks, as ``imaging.resize`` with the box kernel.

    ``nearest`` with ``antialias`` is the box stretched to ``factor`` input pixels, so each
    output pixel is its block's mean, rounded.  Cost: O(width * height * factor**2).
    """
    return np.asarray(resize(color_hi, size=(width, height), kernel="nearest", antialias=True), dtype=np.uint8)


class RendererBusyError(RuntimeError):
    """A Renderer asked to render while it is already rendering (from another thread)."""


def _one_at_a_time(method):
    """Refuse a second, concurrent call on the same Renderer: it would share the scratch arrays and
    silently mix two frames.  NB: refusing, not queueing, so that the mistake (one Renderer shared
    by threads) is seen at once rather than hidden as a slowdown."""

    @functools.wraps(method)
    def exclusive(self, *args, **kwargs):
        if not self._busy.acquire(blocking=False):
            raise RendererBusyError("this Renderer is already rendering in another thread; it reuses scratch "
                                    "arrays between frames, so give each thread its own Renderer")
        try:
            return method(self, *args, **kwargs)
        finally:
            self._busy.release()

    return exclusive


#: The front end's kernels, which ``Renderer.compile_front_end_kernel`` compiles one by one.
FRONT_END_KERNELS = ("project_vertex_range", "setup_triangle_range", "bin_chunk")


class Renderer:
    """Renders one mesh many times: textures, mipmaps and per-triangle tables are prepared once.

    ``render(verts_world, camera)`` takes the posed vertices (V, 3) (see
    ``transforms.pose_vertices``) and returns a ``FrameBuffer``.  With
    ``part_normal_matrices`` (P, 3, 3) the corner normals follow the parts (gouraud,
    phong); by default they are taken as the model's.  A Renderer reuses per-vertex scratch
    arrays between frames: use one Renderer per thread (processes each have their own); a concurrent
    second call raises ``RendererBusyError``.
    """

    def __init__(self, mesh: Mesh, settings: RenderSettings | None = None):
        self.mesh = mesh
        self.settings = settings or RenderSettings()
        triangle_count = mesh.triangle_count
        triangles = np.ascontiguousarray(mesh.triangles, dtype=np.int64).reshape(-1, 3)
        if triangle_count and (triangles.min() < 0 or triangles.max() >= mesh.vertex_count):
            raise RenderError(f"{mesh.source or 'mesh'}: triangle indices outside 0..{mesh.vertex_count - 1}")
        self.triangles = triangles
        # clamped at the corners (both renderers read this table): finite footprints, one mip level
        self.corner_uvs = np.ascontiguousarray(clamp_uvs(mesh.corner_uvs)).reshape(-1, 3, 2)
        part_materials = np.asarray(mesh.part_materials, dtype=np.int64)
        triangle_parts = np.asarray(mesh.triangle_parts, dtype=np.int64)
        material_count = len(mesh.materials)
        tri_material = part_materials[triangle_parts] if triangle_count else np.zeros(0, np.int64)
        tri_material = np.where((tri_material >= 0) & (tri_material < material_count), tri_material, -1)
        self.tri_material = np.ascontiguousarray(tri_material, dtype=np.int64)
        images, material_texture = [], []
        for material in mesh.materials:
            if material.texture is not None:
                material_texture.append(len(images))
                images.append(material.texture)
            else:
                material_texture.append(-1)
        self.atlas: TextureAtlas = pack_textures(images, mipmaps=True)  # mipmaps once per texture
        self.material_texture = np.asarray(material_texture + [-1], dtype=np.int64)
        colours = [np.asarray(m.diffuse, dtype=np.float64)[:3] * 255.0 for m in mesh.materials]
        self.material_colour = np.asarray(colours + [[stages.NO_MATERIAL_GREY] * 3], dtype=np.float64).reshape(-1, 3)
        self._scratch: _Scratch | None = None
        self._background = np.asarray(self.settings.background, dtype=np.uint8)
        self._camera_key = None
        self._camera_matrix = None
        self._passes = None  # the tile kernel's two passes, by address (tiles.pass_addresses), from the first frame
        self._filtered_texels = None  # the sampler bundle's last item (tiles.filtered_texels_address), likewise
        self._busy = threading.Lock()  # see _one_at_a_time

    # -- one frame -------------------------------------------------------------------------

    def _scratch_arrays(self) -> _Scratch:
        vertex_count, triangle_count = self.mesh.vertex_count, self.triangles.shape[0]
        if self._scratch is None:
            self._scratch = _Scratch(
                verts_clip=np.empty((vertex_count, 4)),
                vert_fixed=np.empty((vertex_count, 2), np.int64),
                vert_zw=np.empty((vertex_count, 2)),
                vert_code=np.empty(vertex_count, np.int32),
                status=np.empty(triangle_count, np.int8),
                bbox=np.empty((triangle_count, 4), np.int32),
            )
        return self._scratch

    @functools.cached_property
    def corner_normals(self) -> np.ndarray:
        """(T, 3, 3) float64 model-space corner normals, made on first use (gouraud, phong)."""
        return np.ascontiguousarray(self.mesh.corner_normals, dtype=np.float64).reshape(-1, 3, 3)

    def _world_to_clip(self, camera: Camera, width: int, height: int) -> np.ndarray:
        """``camera.view_projection``, kept while the same camera is rendered again (a look-at costs ~0.3 ms)."""
        key = (camera, width, height)
        if self._camera_key != key:
            self._camera_matrix = np.ascontiguousarray(camera.view_projection(width / height))
            self._camera_key = key
        return self._camera_matrix

    def _shading_inputs(self, verts_world, part_normal_matrices, light):
        shading = self.settings.shading
        dummy_tri = np.ones(1)
        dummy_corner = np.zeros((1, 3, 3))
        ambient = float(self.settings.ambient)
        if shading == "flat":
            corners = verts_world[self.triangles]
            normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
            lengths = np.linalg.norm(normals, axis=1)
            with np.errstate(invalid="ignore", divide="ignore"):
                lambert = np.nan_to_num((normals @ light) / lengths)
            return stages.SHADE_FLAT, ambient + (1.0 - ambient) * np.maximum(lambert, 0.0), dummy_corner
        if shading in NORMAL_SHADINGS:
            normals = self.corner_normals
            if part_normal_matrices is not None:
                per_triangle = np.asarray(part_normal_matrices, dtype=np.float64)[self.mesh.triangle_parts]
                normals = np.einsum("tij,tkj->tki", per_triangle, normals)
            with np.errstate(invalid="ignore", divide="ignore"):
                normals = np.nan_to_num(normals / np.linalg.norm(normals, axis=2, keepdims=True))
            if shading == "phong":
                return stages.SHADE_PHONG, dummy_tri, np.ascontiguousarray(normals)
            intensity = ambient + (1.0 - ambient) * np.maximum(normals @ light, 0.0)
            shade = np.zeros_like(normals)
            shade[:, :, 0] = intensity
            return stages.SHADE_GOURAUD, dummy_tri, shade
        return stages.SHADE_NONE, dummy_tri, dummy_corner

    @_one_at_a_time
    def render(self, verts_world: np.ndarray, camera: Camera, want_depth: bool = False,
               part_normal_matrices: np.ndarray | None = None) -> FrameBuffer:
        """Render posed vertices ``verts_world`` (V, 3) seen by ``camera``."""
        settings = self.settings
        verts_world = np.ascontiguousarray(verts_world, dtype=np.float64)
        if verts_world.shape != (self.mesh.vertex_count, 3):
            raise RenderError(f"verts_world must have shape ({self.mesh.vertex_count}, 3), got {verts_world.shape}")
        factor = settings.ssaa
        width, height = settings.width * factor, settings.height * factor
        front = self._front_end(verts_world, camera, width, height)
        color, depth = self._back_end(front, verts_world, part_normal_matrices, want_depth)
        if factor > 1:
            color = downsample_ssaa(color, factor, settings.width, settings.height)
            if want_depth:
                # nearest surface in each block: a depth image that keeps thin parts visible
                depth = depth.reshape(settings.height, factor, settings.width, factor).min(axis=(1, 3))
        return FrameBuffer(color=color, depth=depth if want_depth else None)

    @_one_at_a_time
    def compile_tile_driver(self) -> None:
        """Compile (or load from numba's cache) the tile kernel alone, ``tiles.raster_tile_list`` with the argument
        types ``run_tiles`` gives it, without the two passes it calls by address (``compile_tile_pass`` compiles
        those): for a process that has not compiled the passes, while another does.  It links a tile's clear
        and store, which it compiles unless they are in the cache."""
        from numba import typeof

        _front, bundles, scratch = self._empty_frame()
        passes = (0, 0)  # addresses, as tiles.pass_addresses gives them (Python ints)
        arguments = (np.zeros(0, np.int64), passes, *bundles, scratch)
        tiles.raster_tile_list.compile(tuple(typeof(argument) for argument in arguments))

    def _front_end(self, verts_world, camera, width: int, height: int) -> _FrontEnd:
        """Vertices to tile lists: projection (``verts_world -> verts_clip``, fixed point), triangle setup
        (culled / drawn / clipped), near-plane clipping, binning into tiles.  ``verts_world=None``: the
        front end of a frame with no primitive and no tile, without calling a kernel."""
        settings = self.settings
        scratch = self._scratch_arrays()
        vert_fixed, vert_zw = scratch.vert_fixed, scratch.vert_zw
        nothing = np.zeros(0, np.int64)
        extras = (np.zeros((1, 3), np.int64), np.zeros(1, np.int64), np.zeros((1, 3, 3)))
        tile_size = rasterize.tile_size_for(width, height)
        if verts_world is None:
            return _FrontEnd(width, height, tile_size, np.zeros(1, np.int64), nothing, 1, 0, *extras, vert_fixed, vert_zw)
        vertex_count, triangle_count = self.mesh.vertex_count, self.triangles.shape[0]
        projection = self._projection_arguments(verts_world, self._world_to_clip(camera, width, height), width, height)
        rasterize.run_in_ranges(clip_module.project_vertex_range, vertex_count, *projection)
        rasterize.run_in_ranges(rasterize.setup_triangle_range, triangle_count, *self._setup_arguments(width, height))
        viewport, cull = projection[2], bool(settings.cull_backfaces)
        clip_list = np.flatnonzero(scratch.status == rasterize.STATUS_CLIP)
        capacity = clip_list.size
        extra_fixed = np.zeros((max(1, capacity * (clip_module.MAX_FAN + 2)), 2), np.int64)
        extra_zw = np.zeros((extra_fixed.shape[0], 2))
        extra_tris = np.zeros((max(1, capacity * clip_module.MAX_FAN), 3), np.int64)
        extra_src = np.zeros(extra_tris.shape[0], np.int64)
        extra_bary = np.zeros((extra_tris.shape[0], 3, 3))
        extra_bbox = np.zeros((extra_tris.shape[0], 4), np.int32)
        extra_count = 0
        if capacity:
            vertex_count, extra_count = rasterize.clip_triangles(
                clip_list, self.triangles, scratch.verts_clip, viewport, cull, self.mesh.vertex_count,
                (extra_fixed, extra_zw, extra_tris, extra_src, extra_bary, extra_bbox))
            if vertex_count:
                vert_fixed = np.concatenate([vert_fixed, extra_fixed[:vertex_count]])
                vert_zw = np.concatenate([vert_zw, extra_zw[:vertex_count]])
        tile_start, tile_prims, tiles_x, tiles_y = rasterize.bin_primitives(
            scratch.status, scratch.bbox, extra_bbox, extra_count, width, height, tile_size)
        return _FrontEnd(width, height, tile_size, tile_start, tile_prims, tiles_x, tiles_x * tiles_y, extra_tris,
                         extra_src, extra_bary, vert_fixed, vert_zw)

    def _projection_arguments(self, verts_world, world_to_clip, width: int, height: int) -> tuple:
        """``clip.project_vertex_range``'s arguments after ``start, stop``: ``(verts_world, world_to_clip, viewport,
        projected)``, the last into this Renderer's scratch arrays."""
        scratch = self._scratch_arrays()
        guard_x, guard_y = clip_module.guard_factors(width, height)
        viewport = (width, height, float(guard_x), float(guard_y))
        projected = (scratch.verts_clip, scratch.vert_fixed, scratch.vert_zw, scratch.vert_code)
        return verts_world, world_to_clip, viewport, projected

    def _setup_arguments(self, width: int, height: int) -> tuple:
        """``rasterize.setup_triangle_range``'s arguments after ``start, stop``: ``(triangles, screen, image,
        classified)``, the screen positions from this Renderer's scratch arrays and the classes into them."""
        scratch = self._scratch_arrays()
        image = (width, height, bool(self.settings.cull_backfaces))
        return self.triangles, (scratch.vert_fixed, scratch.vert_code), image, (scratch.status, scratch.bbox)

    @_one_at_a_time
    def compile_front_end_kernel(self, name: str) -> None:
        """Compile (or load from numba's cache) one of the front end's kernels (``FRONT_END_KERNELS``) with the
        argument types a frame of this Renderer's tables gives it, without running it: ``tweenlab.compile_ahead``
        compiles the three in whichever of its two processes is free first."""
        from numba import config, typeof

        if name not in FRONT_END_KERNELS:
            raise ValueError(f"compile_front_end_kernel: {name!r} is not one of {', '.join(FRONT_END_KERNELS)}")
        if config.DISABLE_JIT:
            return
        if name == "bin_chunk":
            scratch = self._scratch_arrays()
            kernel, arguments = rasterize.bin_chunk, rasterize.bin_chunk_arguments(
                scratch.status, scratch.bbox, np.zeros((1, 4), np.int32), 0, rasterize.TILE_SIZE, 1, 1, 1)
        elif name == "project_vertex_range":
            positions = np.ascontiguousarray(self.mesh.positions, dtype=np.float64)  # as render() hands them over
            kernel, arguments = clip_module.project_vertex_range, (
                0, 0, *self._projection_arguments(positions, np.ascontiguousarray(np.eye(4)), 8, 8))
        else:
            kernel, arguments = rasterize.setup_triangle_range, (0, 0, *self._setup_arguments(8, 8))
        kernel.compile(tuple(typeof(argument) for argument in arguments))

    def _back_end(self, front: _FrontEnd, verts_world: np.ndarray, part_normal_matrices, want_depth: bool) -> tuple:
        """Tile lists to pixels: ``run_tiles`` over the bundles of ``raster.tiles``; returns ``(color, depth)``
        (depth None unless ``want_depth``)."""
        bundles, color, depth = self._tile_bundles(front, verts_world, part_normal_matrices, want_depth)
        if self._passes is None:  # (1.5 ms of typing the bundles: once, as their types are the same in every frame)
            self._passes = tiles.pass_addresses(bundles, tiles.tile_scratch(front.tile_size))
        run_tiles(front.tile_count, self._passes, bundles)
        return color, depth

    def _tile_bundles(self, front: _FrontEnd, verts_world: np.ndarray, part_normal_matrices,
                      want_depth: bool = False) -> tuple:
        """``((bins, geometry, materials, sampler, lighting, frame), color, depth)``: the bundles of
        ``raster.tiles`` (see its docstring) and the image buffers the tiles fill (depth None unless
        ``want_depth``: the tiles keep their depths in their own buffers)."""
        settings = self.settings
        width, height, tile_size = front.width, front.height, front.tile_size
        light = np.asarray(settings.light_direction, dtype=np.float64)
        light = light / np.linalg.norm(light)
        shading, tri_intensity, corner_shade = self._shading_inputs(verts_world, part_normal_matrices, light)
        color = np.empty((height, width, 3), np.uint8)  # cleared tile by tile in tiles.raster_tile_list
        depth = np.empty((height, width), np.float32) if want_depth else None
        atlas = self.atlas
        bins = (front.tile_start, front.tile_prims, front.tiles_x, tile_size)
        geometry = (self.triangles, front.extra_tris, front.extra_src, front.extra_bary, front.vert_fixed,
                    front.vert_zw)
        materials = (self.corner_uvs, self.tri_material, self.material_texture, self.material_colour)
        sampler = (atlas.packed, atlas.packed_levels, atlas.first_level, atlas.level_count,
                   FILTERS.index(settings.texture_filter), WRAPS.index(settings.texture_wrap))
        if self._filtered_texels is None:  # (compiled, or loaded, once: its types are the same in every frame)
            self._filtered_texels = tiles.filtered_texels_address(geometry, sampler, tiles.tile_scratch(tile_size)[1])
        sampler = (*sampler, self._filtered_texels)
        lighting = (shading, tri_intensity, corner_shade, light, float(settings.ambient))
        frame = (color.reshape(-1), depth.reshape(-1) if want_depth else np.zeros(0, np.float32),
                 np.tile(self._background, tile_size), width, height)
        return (bins, geometry, materials, sampler, lighting, frame), color, depth

    @_one_at_a_time
    def compile_tile_pass(self, name: str) -> None:
        """Compile (or load from numba's cache) one function that ``raster.tiles.raster_tile_list`` calls, a pass
        (``"visibility_pass"``, ``"shading_pass"``) or a tile's ``"clear_tile"`` or ``"store_depth"``, with the
        argument types the tile kernel gives it (from an empty frame's bundles), so that compiling the tile kernel
        later finds it in the cache.  ``tweenlab.compile_ahead`` compiles them in two processes at once."""
        from numba import typeof

        _front, bundles, scratch = self._empty_frame()
        arguments = tiles.tile_kernel_arguments(bundles, scratch)
        if name not in arguments:
            raise ValueError(f"compile_tile_pass: {name!r} is not called by raster.tiles.raster_tile_list "
                             f"({', '.join(arguments)})")
        getattr(tiles, name).compile(tuple(typeof(argument) for argument in arguments[name]))

    @_one_at_a_time
    def compile_shading_stages(self) -> None:
        """Compile (or load from numba's cache) what the shading pass's chain of calls needs first, the primitive's
        corners and the bilinear texel fetch (``tiles.compile_shading_stages``), for this Renderer's tables:
        ``tweenlab.compile_ahead``'s helper compiles them while this process compiles the rest of the shading pass."""
        _front, bundles, scratch = self._empty_frame()
        _bins, geometry, _materials, sampler, _lighting, _frame = bundles
        tiles.compile_shading_stages(geometry, sampler, scratch[1])

    @_one_at_a_time
    def compile_visibility_stages(self) -> None:
        """Compile (or load from numba's cache) the stages that the visibility pass calls
        (``tiles.compile_visibility_stages``), for this Renderer's tables: ``tweenlab.compile_ahead``'s helper
        compiles them while this process compiles the shading pass, then the visibility pass itself."""
        _front, bundles, scratch = self._empty_frame()
        tiles.compile_visibility_stages(bundles[1], scratch[0])

    def _empty_frame(self) -> tuple:
        """``(front, bundles, scratch)`` of a frame with no primitive and no tile: the types the tile kernel's
        calls have in any frame of this Renderer's tables, for compiling them without rendering."""
        front = self._front_end(None, None, 1, 1)
        bundles, _color, _depth = self._tile_bundles(front, self.mesh.positions, None)
        return front, bundles, tiles.tile_scratch(front.tile_size)


def render(mesh: Mesh, camera: Camera, settings: RenderSettings | None = None,
           verts_world: np.ndarray | None = None, want_depth: bool = False) -> FrameBuffer:
    """One-off frame: ``Renderer(mesh, settings).render(verts_world or mesh.positions, camera)``."""
    positions = mesh.positions if verts_world is None else verts_world
    return Renderer(mesh, settings).render(positions, camera, want_depth=want_depth)
