"""glTF cameras: read from the file, placed by their node, turned into our ``Camera``.

glTF cameras look down their node's -z with +y up; perspective ones give ``yfov`` (radians),
``znear`` and an optional ``zfar``, orthographic ones ``xmag``/``ymag``.  The node's world matrix
places the camera: the rest pose's, or an animation's at a time (``world=``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .gltf_container import Document
from .gltf_pose import world_matrices
from .mesh import ModelFormatError


@dataclass
class CameraInstance:
    name: str  # the camera's name (or the node's, or cameraN)
    node: int
    kind: str  # perspective | orthographic
    yfov: float = 0.8
    aspect: float | None = None
    znear: float = 0.01
    zfar: float | None = None
    ymag: float = 1.0


def read_camera(document: Document, camera_index: int, node_index: int, node) -> CameraInstance:
    """``cameras[camera_index]`` as placed by ``nodes[node_index]``; each field is read and checked once."""
    where = f"cameras[{camera_index}]"
    spec = document.array("cameras")[camera_index]
    kind = document.get(spec, "type", where, str)
    name = document.get(spec, "name", where, str, "") or node.name or f"camera{camera_index}"

    def positive(obj, key, sub, default=...):
        value = document.get(obj, key, f"{where}.{sub}", float) if default is ... else document.get(obj, key, f"{where}.{sub}", float, default)
        if value is not None and not value > 0:
            raise document.error(f"{where}.{sub}.{key}", f"must be > 0, found {value}")
        return value

    if kind == "perspective":
        p = document.get(spec, "perspective", where, dict)
        znear = positive(p, "znear", "perspective")
        zfar = positive(p, "zfar", "perspective", None)
        aspect = positive(p, "aspectRatio", "perspective", None)
        yfov = positive(p, "yfov", "perspective")
        if not yfov < math.pi:
            raise document.error(f"{where}.perspective.yfov", f"must be between 0 and pi radians, found {p['yfov']}")
        if zfar is not None and not zfar > znear:
            raise document.error(f"{where}.perspective.zfar", f"must be beyond znear {p['znear']}, found {p['zfar']}")
        return CameraInstance(name=name, node=node_index, kind=kind, yfov=yfov, aspect=aspect, znear=znear, zfar=zfar)
    if kind == "orthographic":
        o = document.get(spec, "orthographic", where, dict)
        ymag = positive(o, "ymag", "orthographic")
        zfar = positive(o, "zfar", "orthographic")
        znear = document.get(o, "znear", f"{where}.orthographic", float)
        if not znear >= 0 or not zfar > znear:
            raise document.error(f"{where}.orthographic.znear", f"must be 0 <= znear < zfar, found {o['znear']}, {o['zfar']}")
        return CameraInstance(name=name, node=node_index, kind=kind, ymag=ymag, znear=znear, zfar=zfar)
    raise document.error(f"{where}.type", f"expected 'perspective' or 'orthographic', found {kind!r}")


def scene_camera(scene, which: str, world: np.ndarray | None = None, points_world: np.ndarray | None = None):
    """Our ``Camera`` for the file's camera named ``which`` (camera or node name) or its index.

    glTF cameras look down their node's -z with +y up.  The target is put on that axis at the
    distance of the points' centre (or 1), so the view is exactly the file's.
    """
    chosen = None
    if which.strip().lstrip("-").isdigit():
        index = int(which)
        if not 0 <= index < len(scene.cameras):
            raise ModelFormatError(f"{scene.path}: camera index {index} out of range ({len(scene.cameras)} cameras in the scene)")
        chosen = scene.cameras[index]
    else:
        for camera in scene.cameras:
            if which in (camera.name, scene.nodes[camera.node].name):
                chosen = camera
                break
    if chosen is None:
        names = ", ".join(camera.name for camera in scene.cameras) or "none"
        raise ModelFormatError(f"{scene.path}: no camera {which!r}; cameras are {names}")
    if world is None:
        world = world_matrices(scene.rest_local_matrices(), scene.order, [n.parent for n in scene.nodes])
    matrix = world[chosen.node]
    eye = matrix[:3, 3]
    forward = -matrix[:3, 2] / max(np.linalg.norm(matrix[:3, 2]), 1e-300)
    up = matrix[:3, 1] / max(np.linalg.norm(matrix[:3, 1]), 1e-300)
    distance = 1.0
    if points_world is not None and len(points_world):
        along = float(np.dot(points_world.mean(axis=0) - eye, forward))
        distance = along if along > 1e-6 else 1.0
    extent = float(np.ptp(points_world, axis=0).max()) if points_world is not None and len(points_world) else 1.0
    far = chosen.zfar if chosen.zfar else (distance + extent) * 4.0
    target = tuple(float(v) for v in eye + forward * distance)
    try:
        return _our_camera(chosen, eye, target, up, far)
    except ValueError as error:  # a camera node placed where no view can be built (a degenerate or huge matrix)
        raise ModelFormatError(f"{scene.path}: nodes[{chosen.node}] (camera {chosen.name!r}): {error}") from None


def _our_camera(chosen: CameraInstance, eye, target, up, far):
    from .camera import Camera

    if chosen.kind == "perspective":
        return Camera(eye=tuple(map(float, eye)), target=target, up=tuple(map(float, up)), fov_y_deg=math.degrees(chosen.yfov),
                      near=chosen.znear, far=far)
    return Camera(eye=tuple(map(float, eye)), target=target, up=tuple(map(float, up)), near=chosen.znear, far=far,
                  projection="orthographic", ortho_height=2.0 * chosen.ymag)
