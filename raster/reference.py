"""A slow, obvious rasterizer: the specification the fast one in ``raster.rasterize`` is tested against.

Plain Python and numpy, one triangle after another, in submission order:

1. ``verts_clip = [verts_world, 1] @ world_to_clip^T``.
2. Clip each triangle as a polygon against near, far and the guard band
   (Sutherland-Hodgman, see ``raster.clip``), carrying barycentric weights on the
   source triangle; fan-triangulate.
3. Viewport to 8-bit fixed point; for *every pixel centre of the image* the three
   edge functions, with the top-left rule; the covered pixels pass the depth test
   (float32, less-than) as a whole array.
4. ``bary_screen = (E_bc, E_ca, E_ab) / area``; depth from it; ``bary_clip`` from
   it and 1/w; texture coordinates and shading from ``bary_clip``; texels fetched
   with numpy fancy indexing.

Same formulas as the fast path, written for reading.  Cost: O(T x W x H).
"""
from __future__ import annotations

import numpy as np

from .camera import Camera
from .clip import GUARD_PIXELS, SCREEN_LIMIT, SUBPIXEL_ONE
from .mesh import Mesh
from .render import FrameBuffer, Renderer, RenderSettings
from .stages import NO_MATERIAL_GREY
from .texture import UV_LIMIT


def _plane_distances(vertex, guard_x, guard_y):
    x, y, z, w = vertex[:4]
    return [z + w, w - z, x + guard_x * w, guard_x * w - x, y + guard_y * w, guard_y * w - y]


def clip_polygon_reference(polygon: list[np.ndarray], guard_x: float, guard_y: float,
                           planes=range(6)) -> list[np.ndarray]:
    """Sutherland-Hodgman on a list of 7-vectors ``(x, y, z, w, b0, b1, b2)``; new points from the inside end.
    ``planes``: near, far, left, right, bottom, top (guard band) by number, in that order."""
    for plane in planes:
        if not polygon:
            return []
        result = []
        for index, current in enumerate(polygon):
            previous = polygon[index - 1]
            d_current = _plane_distances(current, guard_x, guard_y)[plane]
            d_previous = _plane_distances(previous, guard_x, guard_y)[plane]
            if (d_current >= 0.0) != (d_previous >= 0.0):
                inside, outside, d_in, d_out = ((previous, current, d_previous, d_current) if d_previous >= 0.0
                                                else (current, previous, d_current, d_previous))
                t = d_in / (d_in - d_out)
                result.append(np.array([inside[k] + t * (outside[k] - inside[k]) for k in range(7)]))
            if d_current >= 0.0:
                result.append(current.copy())
        polygon = result
    return polygon


def _to_fixed(vertex, width, height):
    x, y, z, w = (float(c) for c in vertex[:4])
    if not w > 0.0:
        return None
    inv_w = 1.0 / w
    x_screen = (x * inv_w + 1.0) * 0.5 * width
    y_screen = (1.0 - y * inv_w) * 0.5 * height
    depth = (z * inv_w + 1.0) * 0.5
    if not (abs(x_screen) < SCREEN_LIMIT and abs(y_screen) < SCREEN_LIMIT and np.isfinite(depth)):
        return None
    return (int(np.floor(x_screen * SUBPIXEL_ONE + 0.5)), int(np.floor(y_screen * SUBPIXEL_ONE + 0.5)), depth, inv_w)


def _mix(corner_weights: np.ndarray, source: np.ndarray) -> np.ndarray:
    """Attributes of the sub-triangle's corners: ``w0 s0 + w1 s1 + w2 s2`` per corner (exact for unit weights)."""
    return np.stack([corner_weights[k, 0] * source[0] + corner_weights[k, 1] * source[1]
                     + corner_weights[k, 2] * source[2] for k in range(3)])


# -- the stages, each the plain twin of a function in raster/stages.py ---------------------------

def edge_functions(corners_fixed, pixel_x: np.ndarray, pixel_y: np.ndarray):
    """``(E_ab, E_bc, E_ca)`` at fixed-point pixel centres, exact integers:
    ``E_ab(p) = (b.x - a.x)(p.y - a.y) - (b.y - a.y)(p.x - a.x)``.  Twin of ``stages.triangle_setup``."""
    ax, ay, bx, by, cx, cy = corners_fixed
    e_ab = (bx - ax) * (pixel_y - ay) - (by - ay) * (pixel_x - ax)
    e_bc = (cx - bx) * (pixel_y - by) - (cy - by) * (pixel_x - bx)
    e_ca = (ax - cx) * (pixel_y - cy) - (ay - cy) * (pixel_x - cx)
    return e_ab, e_bc, e_ca


def _top_left(dx: int, dy: int) -> bool:
    return dy < 0 or (dy == 0 and dx > 0)


def covered(edges, corners_fixed, fill_rule: bool = True) -> np.ndarray:
    """Pixels inside the (area > 0) triangle: every edge function positive, or zero on a top-left
    edge.  ``fill_rule=False`` counts a centre exactly on any edge as inside (``E >= 0``): the pixels
    on an edge two triangles share are then drawn twice (with ``E > 0`` they would be drawn by
    neither).  Twin of ``stages.span_coverage`` with the edge test of ``stages.depth_test_span``."""
    ax, ay, bx, by, cx, cy = corners_fixed
    inside = np.ones(np.broadcast(*edges).shape, bool)
    for edge, (dx, dy) in zip(edges, ((bx - ax, by - ay), (cx - bx, cy - by), (ax - cx, ay - cy))):
        inside &= (edge > 0) | ((edge == 0) & (_top_left(dx, dy) or not fill_rule))
    return inside


def depth_test_stage(depth_window: np.ndarray, depth: np.ndarray, inside: np.ndarray, depth_test: bool = True) -> np.ndarray:
    """The pixels the fragment wins: covered and closer than what is stored (float32, less-than).
    ``depth_test=False``: every covered pixel (the painter's order: the last triangle submitted wins).
    Twin of ``stages.depth_test_span``."""
    return inside & (depth_window < depth) if depth_test else inside


def bary_clip_from_screen(bary_screen: np.ndarray, inv_w: np.ndarray, perspective_correct: bool = True) -> np.ndarray:
    """(N, 3) ``bary_clip_k = (bary_screen_k inv_w_k) / sum_j bary_screen_j inv_w_j``, with the fast
    path's operation order.  ``perspective_correct=False`` keeps ``bary_screen`` (affine in screen
    space: textures warp along the diagonal).  Twin of ``stages.bary_screen_to_clip``."""
    if not perspective_correct:
        return bary_screen.copy()
    weighted = bary_screen * inv_w[None, :]
    inv_q = 1.0 / (weighted[:, 0] + weighted[:, 1] + weighted[:, 2])
    return weighted * inv_q[:, None]


def interpolate(bary_clip: np.ndarray, corner_values: np.ndarray) -> np.ndarray:
    """``sum_k bary_clip_k value_k`` for each pixel, summed left to right.  Twin of ``stages.interpolate``."""
    return bary_clip[:, 0] * corner_values[0] + bary_clip[:, 1] * corner_values[1] + bary_clip[:, 2] * corner_values[2]


def sample(levels: list[np.ndarray], level: np.ndarray, u, v, filter_name, wrap):
    """Texels for arrays of (u, v) on per-pixel levels: nearest or bilinear, repeat or clamp.
    Twin of ``stages.fetch_texel`` (with ``reference.py:_trilinear`` for trilinear)."""
    u = np.clip(np.nan_to_num(u, nan=0.0), -UV_LIMIT, UV_LIMIT)
    v = np.clip(np.nan_to_num(v, nan=0.0), -UV_LIMIT, UV_LIMIT)
    if wrap == "repeat":  # the fractional part; indices then reach at most one texel past an edge
        u, v = u - np.floor(u), v - np.floor(v)
    result = np.zeros(u.shape + (3,))
    for index in np.unique(level):
        image = levels[index].astype(np.float64)
        height, width = image.shape[:2]
        here = level == index

        def fix(k, size):
            return np.where(k < 0, k + size, np.where(k >= size, k - size, k)) if wrap == "repeat" else np.clip(k, 0, size - 1)

        if filter_name == "nearest":
            column = fix(np.floor(u[here] * width).astype(np.int64), width)
            row = fix(np.floor((1.0 - v[here]) * height).astype(np.int64), height)
            result[here] = image[row, column]
        else:
            s = u[here] * width - 0.5
            t = (1.0 - v[here]) * height - 0.5
            fs, ft = s - np.floor(s), t - np.floor(t)
            c0, r0 = np.floor(s).astype(np.int64), np.floor(t).astype(np.int64)
            c1, r1 = fix(c0 + 1, width), fix(r0 + 1, height)
            c0, r0 = fix(c0, width), fix(r0, height)
            result[here] = (((1 - fs) * (1 - ft))[:, None] * image[r0, c0] + (fs * (1 - ft))[:, None] * image[r0, c1]
                            + ((1 - fs) * ft)[:, None] * image[r1, c0] + (fs * ft)[:, None] * image[r1, c1])
    return result


def shade(shading: str, bary_clip: np.ndarray, flat_intensity: float, corner_intensity: np.ndarray,
          corner_normals: np.ndarray, light: np.ndarray, ambient: float) -> np.ndarray:
    """The light's factor per pixel: 1 (none), the face's (flat), the corners' intensities interpolated
    (gouraud) or ``ambient + (1 - ambient) max(0, n.l / |n|)`` of the interpolated normal (phong).
    Twin of ``stages.shade_intensity``."""
    count = len(bary_clip)
    if shading == "flat":
        return np.full(count, flat_intensity)
    if shading == "gouraud":
        return interpolate(bary_clip, corner_intensity)
    if shading == "phong":
        normal = np.stack([interpolate(bary_clip, corner_normals[:, k]) for k in range(3)], axis=1)
        length = np.sqrt(normal[:, 0] * normal[:, 0] + normal[:, 1] * normal[:, 1] + normal[:, 2] * normal[:, 2])
        dot = normal[:, 0] * light[0] + normal[:, 1] * light[1] + normal[:, 2] * light[2]
        lambert = np.where(length > 0, dot / np.where(length > 0, length, 1.0), 0.0)
        return ambient + (1.0 - ambient) * np.maximum(lambert, 0.0)
    return np.ones(count)


def reference_render(mesh: Mesh, verts_world: np.ndarray, camera: Camera, settings: RenderSettings | None = None,
                     part_normal_matrices: np.ndarray | None = None, *, perspective_correct: bool = True,
                     depth_test: bool = True, fill_rule: bool = True, clip_near: bool = True,
                     mipmaps: bool = True) -> FrameBuffer:
    """The frame ``Renderer(mesh, settings).render(verts_world, camera, want_depth=True)`` must produce
    (``ssaa`` is not applied here: render at the size you compare).

    The switches turn one idea of the rasterizer off, to see what it is for (the
    failure gallery; the fast path has no such switches):

    - ``perspective_correct=False``: attributes interpolated with ``bary_screen``
      (affine): a texture on a receding quad bends along the diagonal;
    - ``depth_test=False``: no z-buffer, the painter's order by submission: the last
      triangle drawn over a pixel wins, near or far;
    - ``fill_rule=False``: a pixel centre exactly on an edge belongs to every triangle
      sharing it (``E >= 0``), so shared-edge pixels are drawn twice (see
      ``coverage_counts``);
    - ``clip_near=False``: the near plane is left out of the clipper.  The guard
      band's planes ``|x| <= g w`` still keep ``w >= 0``, so what lies between the eye
      and the near plane is drawn with window depth below 0 (in front of
      everything) and stretched towards the guard band as it nears the eye plane;
    - ``mipmaps=False``: trilinear filtering reads level 0 only (bilinear): a
      minified texture aliases and shimmers as it moves.
    """
    settings = settings or RenderSettings()
    width, height = settings.width, settings.height
    prepared = Renderer(mesh, settings)  # only for its tables: corner normals, materials, mip levels
    guard_x, guard_y = 1.0 + 2.0 * GUARD_PIXELS / width, 1.0 + 2.0 * GUARD_PIXELS / height
    world_to_clip = camera.view_projection(width / height)
    verts_world = np.asarray(verts_world, dtype=np.float64)
    with np.errstate(all="ignore"):
        verts_clip = np.hstack([verts_world, np.ones((len(verts_world), 1))]) @ world_to_clip.T
    light = np.asarray(settings.light_direction, dtype=np.float64)
    light = light / np.linalg.norm(light)
    ambient = settings.ambient
    corner_normals = prepared.corner_normals
    if part_normal_matrices is not None:
        corner_normals = np.einsum("tij,tkj->tki", np.asarray(part_normal_matrices)[mesh.triangle_parts], corner_normals)
    with np.errstate(all="ignore"):
        corner_normals = np.nan_to_num(corner_normals / np.linalg.norm(corner_normals, axis=2, keepdims=True))

    atlas = prepared.atlas
    mip_chains = []
    for texture in range(atlas.texture_count):
        chain = []
        for level in range(atlas.first_level[texture], atlas.first_level[texture] + atlas.level_count[texture]):
            offset, level_width, level_height = atlas.levels[level]
            chain.append(atlas.texels[offset:offset + level_width * level_height].reshape(level_height, level_width, 3))
        mip_chains.append(chain if mipmaps else chain[:1])

    color = np.empty((height, width, 3), np.uint8)
    color[:] = settings.background
    depth = np.ones((height, width), np.float32)
    pixel_x = (np.arange(width, dtype=np.int64) * SUBPIXEL_ONE + SUBPIXEL_ONE // 2)[None, :]
    pixel_y = (np.arange(height, dtype=np.int64) * SUBPIXEL_ONE + SUBPIXEL_ONE // 2)[:, None]
    planes = range(6) if clip_near else range(1, 6)

    for tri, corners in enumerate(mesh.triangles):
        clip_corners = verts_clip[corners]
        if not np.all(np.isfinite(clip_corners)):
            continue
        polygon = [np.concatenate([clip_corners[k], np.eye(3)[k]]) for k in range(3)]
        polygon = clip_polygon_reference(polygon, guard_x, guard_y, planes)
        if len(polygon) < 3:
            continue
        screen = [_to_fixed(vertex, width, height) for vertex in polygon]
        if any(s is None for s in screen):
            continue
        for fan in range(1, len(polygon) - 1):
            sub = [0, fan, fan + 1]
            (ax, ay, za, iwa), (bx, by, zb, iwb), (cx, cy, zc, iwc) = (screen[k] for k in sub)
            weights = [polygon[k][4:7] for k in sub]  # barycentric weights of each corner on the source
            area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
            if area == 0 or (settings.cull_backfaces and area > 0):
                continue
            if area < 0:
                bx, cx, by, cy, zb, zc, iwb, iwc = cx, bx, cy, by, zc, zb, iwc, iwb
                weights = [weights[0], weights[2], weights[1]]
                area = -area
            corners_fixed = (ax, ay, bx, by, cx, cy)
            e_ab, e_bc, e_ca = edge_functions(corners_fixed, pixel_x, pixel_y)
            inside = covered((e_ab, e_bc, e_ca), corners_fixed, fill_rule)
            inv_area = 1.0 / float(area)
            bary_screen_a, bary_screen_b, bary_screen_c = e_bc * inv_area, e_ca * inv_area, e_ab * inv_area
            depth_window = (bary_screen_a * za + bary_screen_b * zb + bary_screen_c * zc).astype(np.float32)
            passed = depth_test_stage(depth_window, depth, inside, depth_test)
            if not passed.any():
                continue
            depth[passed] = depth_window[passed]
            bary_screen = np.stack([bary_screen_a[passed], bary_screen_b[passed], bary_screen_c[passed]], axis=1)
            inv_w = np.array([iwa, iwb, iwc]) if perspective_correct else np.ones(3)
            bary_clip = bary_clip_from_screen(bary_screen, inv_w, perspective_correct)
            q = bary_screen @ inv_w if perspective_correct else np.ones(len(bary_screen))
            corner_weights = np.array(weights)  # (3 sub corners, 3 source corners)
            sub_uvs = _mix(corner_weights, prepared.corner_uvs[tri])
            material = prepared.tri_material[tri]
            texture = prepared.material_texture[material] if material >= 0 else -1
            if texture >= 0:
                u = interpolate(bary_clip, sub_uvs[:, 0])
                v = interpolate(bary_clip, sub_uvs[:, 1])
                chain = mip_chains[texture]
                if settings.texture_filter == "trilinear":
                    rgb = _trilinear(chain, u, v, corners_fixed, area, tuple(inv_w), sub_uvs, q, settings.texture_wrap)
                else:
                    rgb = sample(chain, np.zeros(u.shape, np.int64), u, v, settings.texture_filter, settings.texture_wrap)
            else:
                base = prepared.material_colour[material] if material >= 0 else np.full(3, NO_MATERIAL_GREY)
                rgb = np.repeat(base[None], len(bary_clip), axis=0)
            flat_intensity = 1.0
            if settings.shading == "flat":
                p0, p1, p2 = verts_world[corners]
                normal = np.cross(p1 - p0, p2 - p0)
                length = np.linalg.norm(normal)
                lambert = (normal @ light) / length if length > 0 else 0.0
                flat_intensity = ambient + (1.0 - ambient) * max(lambert, 0.0)
            corner_intensity = ambient + (1.0 - ambient) * np.maximum(corner_normals[tri] @ light, 0.0)
            intensity = shade(settings.shading, bary_clip, flat_intensity,
                              _mix(corner_weights, corner_intensity[:, None])[:, 0],
                              _mix(corner_weights, corner_normals[tri]), light, ambient)
            shaded = rgb * intensity[:, None]
            color[passed] = np.where(shaded > 0, np.clip(np.floor(shaded + 0.5), 0, 255), 0).astype(np.uint8)
    return FrameBuffer(color=color, depth=depth)


def coverage_counts(mesh: Mesh, verts_world: np.ndarray, camera: Camera, settings: RenderSettings | None = None,
                    *, fill_rule: bool = True, clip_near: bool = True) -> np.ndarray:
    """(H, W) int64: how many of the mesh's triangles cover each pixel centre (each triangle rasterized
    on its own, no depth test).  With the fill rule a watertight mesh gives 0 or 1 everywhere;
    ``fill_rule=False`` shows 2 on the pixels of shared edges that pass through pixel centres."""
    settings = settings or RenderSettings()
    counts = np.zeros((settings.height, settings.width), np.int64)
    verts_world = np.asarray(verts_world, dtype=np.float64)
    for tri in range(mesh.triangle_count):
        single = _one_triangle(mesh, tri)
        frame = reference_render(single, verts_world, camera, settings, depth_test=False, fill_rule=fill_rule,
                                 clip_near=clip_near)
        counts += frame.depth < 1.0
    return counts


def _one_triangle(mesh: Mesh, tri: int) -> Mesh:
    """The mesh with only triangle ``tri`` (same vertices, parts and materials)."""
    from dataclasses import replace

    keep = slice(tri, tri + 1)
    return replace(mesh, triangles=mesh.triangles[keep], corner_uvs=mesh.corner_uvs[keep],
                   corner_normals=mesh.corner_normals[keep], triangle_parts=mesh.triangle_parts[keep])


def _trilinear(chain, u, v, fixed, area, inv_ws, sub_uvs, q, wrap):
    """Trilinear: footprint from the analytic screen derivatives of u = (sum l_k u_k / w_k) / (sum l_k / w_k)."""
    ax, ay, bx, by, cx, cy = fixed
    iwa, iwb, iwc = inv_ws
    (ua, va), (ub, vb), (uc, vc) = sub_uvs
    inv_area = 1.0 / float(area)
    # d(bary_screen)/d(pixel): an edge function changes by -(dy) * 256 per column and dx * 256 per row
    dla_dx, dlb_dx, dlc_dx = (-(cy - by) * SUBPIXEL_ONE * inv_area, -(ay - cy) * SUBPIXEL_ONE * inv_area,
                              -(by - ay) * SUBPIXEL_ONE * inv_area)
    dla_dy, dlb_dy, dlc_dy = ((cx - bx) * SUBPIXEL_ONE * inv_area, (ax - cx) * SUBPIXEL_ONE * inv_area,
                              (bx - ax) * SUBPIXEL_ONE * inv_area)
    dq_dx = dla_dx * iwa + dlb_dx * iwb + dlc_dx * iwc
    dq_dy = dla_dy * iwa + dlb_dy * iwb + dlc_dy * iwc
    dsu_dx = dla_dx * iwa * ua + dlb_dx * iwb * ub + dlc_dx * iwc * uc
    dsu_dy = dla_dy * iwa * ua + dlb_dy * iwb * ub + dlc_dy * iwc * uc
    dsv_dx = dla_dx * iwa * va + dlb_dx * iwb * vb + dlc_dx * iwc * vc
    dsv_dy = dla_dy * iwa * va + dlb_dy * iwb * vb + dlc_dy * iwc * vc
    inv_q = 1.0 / q
    du_dx, du_dy = (dsu_dx - u * dq_dx) * inv_q, (dsu_dy - u * dq_dy) * inv_q
    dv_dx, dv_dy = (dsv_dx - v * dq_dx) * inv_q, (dsv_dy - v * dq_dy) * inv_q
    height, width = chain[0].shape[:2]
    rho_squared = np.maximum((du_dx * width) ** 2 + (dv_dx * height) ** 2, (du_dy * width) ** 2 + (dv_dy * height) ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        lod = np.where(rho_squared > 0, 0.5 * np.log2(rho_squared), 0.0)
    lod = np.nan_to_num(lod, nan=0.0)
    top = len(chain) - 1
    lod = np.clip(lod, 0.0, top)
    below = np.minimum(np.floor(lod).astype(np.int64), top)
    above = np.minimum(below + 1, top)
    fraction = (lod - below)[:, None]
    low = sample(chain, below, u, v, "bilinear", wrap)
    high = sample(chain, above, u, v, "bilinear", wrap)
    return low + (high - low) * fraction
