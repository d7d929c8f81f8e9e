"""glTF 2.0 in one import: loading, posing, cameras and writing (the modules below hold the code).

* ``gltf_container``: JSON, GLB chunks, buffers, accessors decoded into numpy (byteStride,
  normalized integers, sparse); files beside the model follow ``raster.loaders``' one path rule
  (``resolve_reference``) and are read by ``imaging.io.read_regular_file``.
* ``gltf_scene``: nodes and hierarchy, meshes and primitives, materials and images, skins,
  cameras -> ``GltfScene`` whose ``mesh`` is our rest-pose ``Mesh``.
* ``gltf_pose``: node matrices, morph targets, linear blend skinning (numba).
* ``gltf_animation``: channels and samplers (STEP, LINEAR, CUBICSPLINE per Appendix C) evaluated
  with ``interp``; ``pose_at(scene, animation, t)``.
* ``gltf_writer``: ``save_gltf(mesh, path, animation=None)``.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .gltf_animation import Animation, AnimationError, find_animation, local_matrices_at, pose_at
from .gltf_scene import GltfScene, load_gltf, load_gltf_scene, pose_scene, scene_camera
from .gltf_writer import Clip, ClipChannel, save_gltf
from .mesh import Mesh

__all__ = ["Animation", "AnimationError", "Clip", "ClipChannel", "GltfScene", "animated_mesh", "animation_times",
           "find_animation", "load_gltf", "local_matrices_at", "load_gltf_scene", "pose_at", "save_gltf", "scene_camera"]


def animated_mesh(scene: GltfScene, animation: Animation | None, t: float) -> Mesh:
    """The scene's Mesh posed at time ``t``: positions and part pivots (the nodes' origins) moved,
    everything else shared with ``scene.mesh``."""
    local, weights = local_matrices_at(scene, animation, t)
    verts_world, _, world = pose_scene(scene, local, weights)
    part_nodes = {}
    for primitive in scene.primitives:
        part_nodes.setdefault(primitive.part, primitive.node)
    pivots = np.array([world[part_nodes[part]][:3, 3] for part in range(len(scene.mesh.part_names))]).reshape(-1, 3)
    return dataclasses.replace(scene.mesh, positions=verts_world, part_pivots=pivots)


def animation_times(animation: Animation, fps: float) -> np.ndarray:
    """Frame times ``start, start + 1/fps, ...`` up to and including the animation's end."""
    count = int(np.floor(animation.duration * fps + 1e-9)) + 1
    return animation.start + np.arange(count) / fps
