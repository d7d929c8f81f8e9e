"""The command line's glTF hooks: ``--animation NAME|INDEX --at SECONDS`` and ``--camera gltf:NAME|INDEX``.

Kept here so that the commands gain one call each (render-model, render).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

GLTF_SUFFIXES = (".gltf", ".glb")
CAMERA_PREFIX = "gltf:"


class GltfOptionError(ValueError):
    """A glTF option given for a model that cannot take it, or a bad time."""


def is_gltf(path) -> bool:
    return path is not None and Path(path).suffix.lower() in GLTF_SUFFIXES


def load_posed(path, animation: str | None, at: float | None, asset_paths=()):
    """(mesh posed at ``at`` seconds of ``animation`` (rest pose without one), the GltfScene or None).

    Non-glTF models load as before; asking them for an animation is an error naming the option.
    """
    from raster.loaders import load_model

    if not is_gltf(path):
        if animation is not None or at is not None:
            raise GltfOptionError(f"--animation/--at: {path} is not a glTF model (.gltf/.glb); only glTF files carry animations")
        return load_model(path, asset_paths), None
    from raster.gltf import animated_mesh, find_animation, load_gltf_scene

    scene = load_gltf_scene(path, asset_paths)
    if animation is None:
        if at is not None:
            raise GltfOptionError("--at: give --animation NAME|INDEX as well")
        return scene.mesh, scene
    chosen = find_animation(scene, animation)
    t = chosen.start if at is None else at
    if not math.isfinite(t):
        raise GltfOptionError(f"--at {at}: must be a finite number of seconds")
    return animated_mesh(scene, chosen, t), scene


def file_camera(scene, text: str | None, verts_world: np.ndarray, animation: str | None = None, at: float | None = None):
    """The file's camera when ``text`` is ``gltf:NAME|INDEX`` (placed by ``animation`` at ``at`` seconds
    when given, so an animated camera follows its node); None for any other text (parsed as before)."""
    if not text or not text.startswith(CAMERA_PREFIX):
        return None
    if scene is None:
        raise GltfOptionError(f"--camera {text!r}: only a glTF model has cameras of its own")
    from raster.gltf import find_animation, local_matrices_at, scene_camera
    from raster.gltf_pose import world_matrices

    world = None
    if animation is not None:
        chosen = find_animation(scene, animation)
        local, _ = local_matrices_at(scene, chosen, chosen.start if at is None else at)
        world = world_matrices(local, scene.order, [node.parent for node in scene.nodes])
    return scene_camera(scene, text[len(CAMERA_PREFIX):], world=world, points_world=verts_world)
