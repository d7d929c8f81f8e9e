"""Where the experiments look: a camera that fills the frame with the model, the frame and the wheel to show.

``framing_camera`` slides ``raster.camera.default_camera`` along its view line until the model
fills the frame; ``mid_interval_index`` picks the in-between the contact sheet shows (mid-interval,
where chords deform a turning wheel most); ``wheel_crop_box`` the screen box of the wheel nearest
the camera, enlarged on the sheet.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .motion import WHEEL_PARTS


def framing_camera(points_world: np.ndarray, aspect: float, fill: float = 0.9):
    """``raster.camera.default_camera`` moved along its view line until the points fill ``fill`` of the frame.

    The default camera fits the bounding *sphere*, which leaves a long, low
    jeep small in a wide frame; here the eye slides towards the target until
    the projected points span ``fill`` of the width or the height (a few
    fixed-point steps: the projected size is nearly inversely proportional to
    the distance).  near/far are re-bracketed around the points.
    """
    from raster.camera import default_camera

    camera = default_camera(points_world, aspect)
    eye, target = np.asarray(camera.eye), np.asarray(camera.target)
    direction = eye - target
    distance = float(np.linalg.norm(direction))
    direction /= distance
    homogeneous = np.c_[points_world, np.ones(len(points_world))]
    for _ in range(6):
        clip = homogeneous @ camera.view_projection(aspect).T
        ndc = clip[:, :2] / clip[:, 3:4]
        extent = float(np.max(np.abs(ndc)))
        if not np.isfinite(extent) or extent <= 0:
            break
        distance *= extent / fill
        depths = (target + direction * distance - points_world) @ direction
        near = max(float(depths.min()) * 0.5, distance * 1e-3)
        far = float(depths.max()) * 1.5 + near
        camera = dataclasses.replace(camera, eye=tuple((target + direction * distance).tolist()), near=near, far=far)
    return camera


def mid_interval_index(times: np.ndarray, is_key: np.ndarray) -> int:
    """The in-between nearest the middle of the first interval (where chords deform the wheel most)."""
    interpolated = np.flatnonzero(~is_key)
    fractions = times[interpolated] - np.floor(times[interpolated])
    return int(interpolated[np.argmin(np.abs(fractions - 0.5) + 1e-9 * times[interpolated])])


def wheel_crop_box(verts_world: np.ndarray, mesh, camera, width: int, height: int, wheels=WHEEL_PARTS):
    """Screen box (left, top, right, bottom) around the wheel nearest the camera, square, with a margin."""
    present = [name for name in wheels if name in mesh.part_names]
    if not present:
        return None
    eye = np.asarray(camera.eye)

    def members(name):
        return verts_world[mesh.vertex_parts == mesh.part_index(name)]

    nearest = min(present, key=lambda name: float(np.linalg.norm(members(name).mean(axis=0) - eye)))
    points = members(nearest)
    clip = np.c_[points, np.ones(len(points))] @ camera.view_projection(width / height).T
    visible = clip[:, 3] > 1e-9
    if not visible.any():
        return None
    ndc = clip[visible, :2] / clip[visible, 3:4]
    xs = (ndc[:, 0] + 1.0) / 2.0 * width
    ys = (1.0 - ndc[:, 1]) / 2.0 * height  # image row 0 at the top
    centre_x, centre_y = (xs.min() + xs.max()) / 2.0, (ys.min() + ys.max()) / 2.0
    half = max(xs.max() - xs.min(), ys.max() - ys.min()) * 0.6 + 2.0
    left, top = int(max(0, np.floor(centre_x - half))), int(max(0, np.floor(centre_y - half)))
    right, bottom = int(min(width, np.ceil(centre_x + half))), int(min(height, np.ceil(centre_y + half)))
    if right - left < 4 or bottom - top < 4:
        return None
    return left, top, right, bottom
