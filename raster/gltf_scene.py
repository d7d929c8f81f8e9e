"""glTF 2.0 scenes into our Mesh: nodes, meshes and primitives, materials and images, cameras, skins.

* The scene drawn is ``scene`` (default ``scenes[0]``; a file without scenes: every node that is
  no node's child).  Node hierarchies must be trees: a node listed as the child of two parents, or
  a cycle, raises naming ``nodes[i].children``.
* Each node that holds a mesh becomes one part named after the node (``node{i}`` when unnamed, a
  ``#i`` suffix when two nodes share a name); its pivot is the node's origin in the scene.  A
  node whose primitives use several materials becomes ``name``, ``name:material``, ... (a part
  has one material).  Positions are posed at rest (``mesh.positions`` = the scene at rest, default
  morph weights and the skins' rest joints), in scene space.
* Primitives: TRIANGLES, TRIANGLE_STRIP (triangle ``i`` is ``v_i, v_{i+1+i%2}, v_{i+2-i%2}``) and
  TRIANGLE_FAN (``v_{i+1}, v_{i+2}, v_0``); POINTS and LINES* are skipped with a warning.
  Without ``indices`` the vertices are taken in order.  Vertices are not merged or dropped.
* Materials and images: ``gltf_materials``; glTF's UV origin is the image's top-left, so our
  ``v = 1 - v_gltf``.  Our render settings hold one wrap and one filter for the whole frame, so
  ``GltfScene.sampler_modes`` reports the first textured material's modes and warns when
  materials disagree.  Cameras: ``gltf_camera`` (``scene_camera`` is re-exported here).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .gltf_camera import CameraInstance, read_camera, scene_camera  # noqa: F401  (scene_camera: re-exported)
from .gltf_container import Document, GltfWarning, read_document
from .gltf_materials import read_materials
from .gltf_pose import apply_matrix, morph, skin, skin_directions, trs_matrix, world_matrices
from .mesh import Mesh

MODE_NAMES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP", 4: "TRIANGLES", 5: "TRIANGLE_STRIP", 6: "TRIANGLE_FAN"}


@dataclass
class GltfNode:
    name: str
    translation: np.ndarray
    rotation: np.ndarray  # (x, y, z, w), glTF's order
    scale: np.ndarray
    matrix: np.ndarray | None  # when the file gives a matrix instead of TRS
    children: list[int]
    parent: int = -1
    mesh: int | None = None
    skin: int | None = None
    camera: int | None = None
    weights: np.ndarray | None = None

    def local_matrix(self, translation=None, rotation=None, scale=None) -> np.ndarray:
        if self.matrix is not None and translation is None and rotation is None and scale is None:
            return self.matrix
        return trs_matrix(self.translation if translation is None else translation,
                          self.rotation if rotation is None else rotation,
                          self.scale if scale is None else scale)


@dataclass
class Primitive:
    """One drawn primitive instance: where its vertices sit in the Mesh and what poses them."""

    node: int
    part: int
    where: str  # meshes[m].primitives[p]
    vertex_start: int
    positions: np.ndarray  # (n, 3) float64, the mesh's own space (before node or skin)
    normals: np.ndarray | None
    target_positions: np.ndarray | None  # (K, n, 3)
    target_normals: np.ndarray | None
    default_weights: np.ndarray | None  # (K,)
    joints: np.ndarray | None = None  # (n, I) int64 indices into the skin's joints
    weights: np.ndarray | None = None  # (n, I) float64, rows sum to 1
    skin: int | None = None

    @property
    def vertex_count(self) -> int:
        return int(self.positions.shape[0])


@dataclass
class Skin:
    name: str
    joints: list[int]
    inverse_bind: np.ndarray  # (J, 4, 4)


@dataclass
class GltfScene:
    """Everything the renderer and the animation need from one glTF file."""

    path: Path
    mesh: Mesh
    nodes: list[GltfNode]
    order: list[int]  # scene nodes, each after its parent
    primitives: list[Primitive]
    skins: list[Skin]
    cameras: list[CameraInstance]
    animations: list = field(default_factory=list)  # gltf_animation.Animation, filled by load_gltf_scene
    sampler_modes: tuple[str, str] | None = None  # (filter, wrap) of the first textured material
    document: Document | None = None

    def rest_local_matrices(self) -> np.ndarray:
        return np.array([node.local_matrix() for node in self.nodes]) if self.nodes else np.zeros((0, 4, 4))

    def pose(self, local_matrices: np.ndarray | None = None, morph_weights: dict | None = None) -> np.ndarray:
        """``verts_world`` (V, 3) for the given node local matrices (default: rest) and per-node morph weights."""
        return pose_scene(self, local_matrices, morph_weights)[0]


def pose_scene(scene: GltfScene, local_matrices=None, morph_weights=None, want_normals=False):
    """(verts_world (V, 3), normals_world (V, 3) or None, world matrices (N, 4, 4))."""
    local = scene.rest_local_matrices() if local_matrices is None else local_matrices
    parents = [node.parent for node in scene.nodes]
    world = world_matrices(local, scene.order, parents)
    verts_world = np.empty((scene.mesh.vertex_count, 3))
    normals_world = np.empty((scene.mesh.vertex_count, 3), np.float32) if want_normals else None
    identity = np.eye(4)
    joint_cache: dict[int, np.ndarray] = {}
    for primitive in scene.primitives:
        weights = (morph_weights or {}).get(primitive.node, primitive.default_weights)
        points = morph(primitive.positions, primitive.target_positions, weights)
        directions = None
        if want_normals and primitive.normals is not None:
            directions = morph(primitive.normals, primitive.target_normals, weights)
        rows = slice(primitive.vertex_start, primitive.vertex_start + primitive.vertex_count)
        if primitive.skin is not None:
            if primitive.skin not in joint_cache:
                skin_spec = scene.skins[primitive.skin]
                joint_cache[primitive.skin] = world[skin_spec.joints] @ skin_spec.inverse_bind
            matrices = joint_cache[primitive.skin]
            verts_world[rows] = skin(points, primitive.joints, primitive.weights, matrices)
            if directions is not None:
                normals_world[rows] = skin_directions(directions, primitive.joints, primitive.weights, matrices)
        elif np.array_equal(world[primitive.node], identity):
            verts_world[rows] = points  # the common static file: nothing to multiply
            if directions is not None:
                normals_world[rows] = directions
        else:
            verts_world[rows] = apply_matrix(world[primitive.node], points)
            if directions is not None and np.array_equal(world[primitive.node][:3, :3], identity[:3, :3]):
                normals_world[rows] = directions  # a translated node: normals as given
            elif directions is not None:
                directions = np.asarray(directions, np.float64)
                linear = np.linalg.inv(world[primitive.node][:3, :3]).T
                moved = directions @ linear.T
                # Keep each normal's length (unit in a valid file): exact when the node only translates.
                ratio = np.linalg.norm(directions, axis=1, keepdims=True) / np.maximum(
                    np.linalg.norm(moved, axis=1, keepdims=True), 1e-300)
                normals_world[rows] = moved * ratio
        if directions is None and want_normals:
            normals_world[rows] = np.nan
    return verts_world, normals_world, world


# ------------------------------------------------------------------------ nodes


def _read_nodes(document: Document) -> list[GltfNode]:
    nodes = []
    for index, spec in enumerate(document.array("nodes")):
        where = f"nodes[{index}]"
        name = document.get(spec, "name", where, str, "") or f"node{index}"
        matrix = document.numbers(spec, "matrix", where, 16, None)
        if matrix is not None:
            matrix = matrix.reshape(4, 4).T  # column-major in the file
            if any(key in spec for key in ("translation", "rotation", "scale")):
                raise document.error(where, "has both matrix and translation/rotation/scale")
        translation = document.numbers(spec, "translation", where, 3, np.zeros(3))
        rotation = document.numbers(spec, "rotation", where, 4, np.array([0.0, 0.0, 0.0, 1.0]))
        scale = document.numbers(spec, "scale", where, 3, np.ones(3))
        if np.linalg.norm(rotation) == 0:
            raise document.error(f"{where}.rotation", "zero-length quaternion")
        children = document.get(spec, "children", where, list, [])
        for position, child in enumerate(children):
            if not isinstance(child, int) or isinstance(child, bool) or not 0 <= child < len(document.array("nodes")):
                raise document.error(f"{where}.children[{position}]", f"node index {child!r} out of range")
        weights = document.get(spec, "weights", where, list, None)
        nodes.append(GltfNode(
            name=name, translation=translation, rotation=rotation, scale=scale, matrix=matrix,
            children=list(children),
            mesh=document.index(spec, "mesh", where, "meshes", None),
            skin=document.index(spec, "skin", where, "skins", None),
            camera=document.index(spec, "camera", where, "cameras", None),
            weights=None if weights is None else _finite_list(document, weights, f"{where}.weights"),
        ))
    for index, node in enumerate(nodes):
        for child in node.children:
            if nodes[child].parent >= 0 or child == index:
                raise document.error(f"nodes[{index}].children",
                                     f"node {child} already has parent {nodes[child].parent if child != index else index} "
                                     f"(node hierarchies must be trees)")
            nodes[child].parent = index
    # Duplicate names get the node index appended, so parts stay addressable by name.
    seen: dict[str, int] = {}
    for node in nodes:
        seen[node.name] = seen.get(node.name, 0) + 1
    for index, node in enumerate(nodes):
        if seen[node.name] > 1:
            node.name = f"{node.name}#{index}"
    return nodes


def _finite_list(document: Document, values, where: str) -> np.ndarray:
    if not isinstance(values, list) or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values
    ):
        raise document.error(where, "expected an array of finite numbers")
    return np.asarray(values, dtype=np.float64)


def _scene_roots(document: Document, nodes: list[GltfNode]) -> list[int]:
    scenes = document.array("scenes")
    if not scenes:
        return [index for index, node in enumerate(nodes) if node.parent < 0]
    scene_index = document.index(document.json, "scene", "", "scenes", 0)
    where = f"scenes[{scene_index}]"
    roots = document.get(scenes[scene_index], "nodes", where, list, [])
    for position, root in enumerate(roots):
        if not isinstance(root, int) or isinstance(root, bool) or not 0 <= root < len(nodes):
            raise document.error(f"{where}.nodes[{position}]", f"node index {root!r} out of range")
        if nodes[root].parent >= 0:
            raise document.error(f"{where}.nodes[{position}]", f"node {root} is not a root (its parent is {nodes[root].parent})")
    return list(roots)


def _traversal(document: Document, nodes: list[GltfNode], roots: list[int]) -> list[int]:
    """Every node below ``roots``, each after its parent; a cycle (a loop with no root) cannot be reached
    from a root because every node has one parent, so it is found by walking parents."""
    for index in range(len(nodes)):
        seen, current = set(), index
        while current >= 0:
            if current in seen:
                raise document.error(f"nodes[{current}].children", "the node hierarchy has a cycle")
            seen.add(current)
            current = nodes[current].parent
    order, stack = [], list(reversed(roots))
    while stack:
        node = stack.pop()
        order.append(node)
        stack.extend(reversed(nodes[node].children))
    return order


# ------------------------------------------------------------------------ primitives


def _triangles(document: Document, mode: int, indices: np.ndarray, where: str) -> np.ndarray:
    if mode == 4:
        usable = len(indices) - len(indices) % 3
        return indices[:usable].reshape(-1, 3)
    count = len(indices) - 2
    if count < 1:
        return np.zeros((0, 3), np.int64)
    i = np.arange(count)
    if mode == 5:
        return np.stack([indices[i], indices[i + 1 + i % 2], indices[i + 2 - i % 2]], axis=1)
    return np.stack([indices[i + 1], indices[i + 2], np.full(count, indices[0])], axis=1)


def _attribute(document: Document, attributes: dict, name: str, where: str, count: int | None, shapes, kinds="f"):
    index = document.index(attributes, name, f"{where}.attributes", "accessors", None)
    if index is None:
        return None
    values = document.accessor(index, f"{where}.attributes.{name}")
    if values.shape[1:] not in shapes:
        raise document.error(f"accessors[{index}].type", f"{name} must be {' or '.join(map(str, shapes))}-shaped, found {values.shape[1:]}")
    if values.dtype.kind not in kinds:
        raise document.error(f"accessors[{index}].componentType", f"{name} cannot be {values.dtype}")
    if count is not None and len(values) != count:
        raise document.error(f"accessors[{index}].count", f"{name} has {len(values)} elements, POSITION has {count}")
    if values.dtype.kind == "f" and not np.all(np.isfinite(values)):
        raise document.error(f"accessors[{index}]", f"{name} holds non-finite values")
    return values


def _read_skins(document: Document, nodes: list[GltfNode]) -> list[Skin]:
    skins = []
    for index, spec in enumerate(document.array("skins")):
        where = f"skins[{index}]"
        joints = document.get(spec, "joints", where, list)
        if not joints:
            raise document.error(f"{where}.joints", "must list at least one joint")
        for position, joint in enumerate(joints):
            if not isinstance(joint, int) or isinstance(joint, bool) or not 0 <= joint < len(nodes):
                raise document.error(f"{where}.joints[{position}]", f"node index {joint!r} out of range")
        accessor = document.index(spec, "inverseBindMatrices", where, "accessors", None)
        if accessor is None:
            inverse = np.repeat(np.eye(4)[None], len(joints), axis=0)
        else:
            inverse = document.accessor(accessor, f"{where}.inverseBindMatrices").astype(np.float64)
            if inverse.shape != (len(joints), 4, 4):
                raise document.error(f"accessors[{accessor}]", f"inverseBindMatrices must be {len(joints)} MAT4, found {inverse.shape}")
            if not np.all(np.isfinite(inverse)):
                raise document.error(f"accessors[{accessor}]", "inverseBindMatrices hold non-finite values")
        skins.append(Skin(name=document.get(spec, "name", where, str, "") or f"skin{index}", joints=list(joints),
                          inverse_bind=inverse))
    return skins


def _read_primitive(document, node_index, node, mesh_index, prim_index, spec, skins, uv_sets):
    where = f"meshes[{mesh_index}].primitives[{prim_index}]"
    attributes = document.get(spec, "attributes", where, dict)
    position_index = document.index(attributes, "POSITION", f"{where}.attributes", "accessors", None)
    if position_index is None:
        warnings.warn(f"{document.path}: {where} has no POSITION; skipped", GltfWarning, stacklevel=4)
        return None
    # Integer positions, normals and UVs are KHR_mesh_quantization's (gltfpack writes them): read as numbers.
    positions = _attribute(document, attributes, "POSITION", where, None, [(3,)], "fiu").astype(np.float64)
    count = len(positions)
    normals = _attribute(document, attributes, "NORMAL", where, count, [(3,)], "fiu")
    material = document.index(spec, "material", where, "materials", None)
    uv_set = uv_sets[material] if material is not None else 0
    uvs = _attribute(document, attributes, f"TEXCOORD_{uv_set}", where, count, [(2,)], "fiu")
    index_accessor = document.index(spec, "indices", where, "accessors", None)
    if index_accessor is None:
        indices = np.arange(count, dtype=np.int32)
    else:
        indices = document.accessor(index_accessor, f"{where}.indices")
        if indices.ndim != 1 or indices.dtype.kind != "u":
            raise document.error(f"accessors[{index_accessor}]", "indices must be SCALAR unsigned integers")
        if len(indices) and int(indices.max()) >= count:
            bad = int(np.argmax(indices >= count))
            raise document.error(f"accessors[{index_accessor}]", f"index [{bad}] = {int(indices[bad])} is past POSITION's count {count}")
        indices = indices.astype(np.int32)  # < count, which fits: the file holds count positions
    mode = document.get(spec, "mode", where, int, 4)
    triangles = _triangles(document, mode, indices, where)
    targets_spec = document.get(spec, "targets", where, list, [])
    if len(targets_spec) * count * 48 > document.expansion_budget():  # two float64 (n, 3) deltas per target
        raise document.error(f"{where}.targets", f"{len(targets_spec)} targets x {count} vertices is more than the file justifies")
    target_positions, target_normals = [], []
    for target_index, target in enumerate(targets_spec):
        target_where = f"{where}.targets[{target_index}]"
        if not isinstance(target, dict):
            raise document.error(target_where, "expected an object")
        delta = _attribute(document, {"attributes": target}["attributes"], "POSITION", target_where, count, [(3,)], "fi")
        target_positions.append(np.zeros((count, 3)) if delta is None else delta.astype(np.float64))
        delta_n = _attribute(document, target, "NORMAL", target_where, count, [(3,)], "fi")
        target_normals.append(np.zeros((count, 3)) if delta_n is None else delta_n.astype(np.float64))
    default_weights = None
    if targets_spec:
        mesh_spec = document.array("meshes")[mesh_index]
        mesh_weights = mesh_spec.get("weights")
        weights = node.weights if node.weights is not None else (
            _finite_list(document, mesh_weights, f"meshes[{mesh_index}].weights") if mesh_weights is not None else None)
        default_weights = np.zeros(len(targets_spec)) if weights is None else np.resize(weights, len(targets_spec))
        if weights is not None and len(weights) != len(targets_spec):
            raise document.error(f"meshes[{mesh_index}].weights", f"{len(weights)} weights for {len(targets_spec)} targets")
    primitive = Primitive(
        node=node_index, part=-1, where=where, vertex_start=0, positions=positions,
        normals=normals,
        target_positions=np.array(target_positions) if targets_spec else None,
        target_normals=np.array(target_normals) if targets_spec else None,
        default_weights=default_weights,
    )
    if node.skin is not None and "JOINTS_0" in attributes:
        joint_sets, weight_sets = [], []
        for set_index in range(8):
            joints = _attribute(document, attributes, f"JOINTS_{set_index}", where, count, [(4,)], "u")
            weights = _attribute(document, attributes, f"WEIGHTS_{set_index}", where, count, [(4,)], "fu")
            if joints is None and weights is None:
                break
            if joints is None or weights is None:
                raise document.error(f"{where}.attributes", f"JOINTS_{set_index} and WEIGHTS_{set_index} must come together")
            if weights.dtype.kind == "u":
                raise document.error(f"{where}.attributes.WEIGHTS_{set_index}", "integer weights must be normalized")
            joint_sets.append(joints.astype(np.int64))
            weight_sets.append(weights.astype(np.float64))
        joints = np.concatenate(joint_sets, axis=1)
        weights = np.concatenate(weight_sets, axis=1)
        joint_count = len(skins[node.skin].joints)
        if np.any(joints >= joint_count):
            raise document.error(f"{where}.attributes.JOINTS_0", f"a joint index is past skins[{node.skin}]'s {joint_count} joints")
        if np.any(weights < 0):
            raise document.error(f"{where}.attributes.WEIGHTS_0", "negative skin weight")
        total = weights.sum(axis=1, keepdims=True)
        weights = np.where(total > 0, weights / np.where(total > 0, total, 1.0), 0.0)
        # A vertex with no weight at all follows its first joint rather than collapsing to the origin.
        weights[total[:, 0] <= 0, 0] = 1.0
        primitive.joints, primitive.weights, primitive.skin = joints, weights, node.skin
    if uvs is None:
        corner_uvs = np.zeros((len(triangles), 3, 2), np.float32)
    else:
        flipped = np.empty((count, 2), np.float32)
        flipped[:, 0] = uvs[:, 0]
        flipped[:, 1] = 1.0 - uvs[:, 1].astype(np.float32)  # glTF's v runs down the image, ours up
        corner_uvs = np.take(flipped, triangles.reshape(-1), axis=0).reshape(-1, 3, 2)
    return primitive, triangles, corner_uvs, material, mode


def load_gltf_scene(path, asset_folders=()) -> GltfScene:
    """Read a .gltf or .glb file into a GltfScene (``scene.mesh`` is the rest-pose Mesh)."""
    from .gltf_animation import read_animations

    document = read_document(path, asset_folders)
    nodes = _read_nodes(document)
    roots = _scene_roots(document, nodes)
    order = _traversal(document, nodes, roots)
    skins = _read_skins(document, nodes)
    materials, uv_sets, modes = read_materials(document)
    primitives, triangle_blocks, uv_blocks, triangle_parts = [], [], [], []
    part_names, part_materials, part_nodes = [], [], []
    part_of: dict[tuple[int, int | None], int] = {}
    cameras: list[CameraInstance] = []
    vertex_start = 0
    for node_index in order:
        node = nodes[node_index]
        if node.camera is not None:
            cameras.append(read_camera(document, node.camera, node_index, node))
        if node.mesh is None:
            continue
        mesh_spec = document.array("meshes")[node.mesh]
        prims = document.get(mesh_spec, "primitives", f"meshes[{node.mesh}]", list)
        for prim_index, spec in enumerate(prims):
            if not isinstance(spec, dict):
                raise document.error(f"meshes[{node.mesh}].primitives[{prim_index}]", "expected an object")
            mode = document.get(spec, "mode", f"meshes[{node.mesh}].primitives[{prim_index}]", int, 4)
            if mode not in (4, 5, 6):
                warnings.warn(f"{document.path}: meshes[{node.mesh}].primitives[{prim_index}]: mode {mode} "
                              f"({MODE_NAMES.get(mode, 'unknown')}) is not triangles; skipped", GltfWarning, stacklevel=2)
                continue
            result = _read_primitive(document, node_index, node, node.mesh, prim_index, spec, skins, uv_sets)
            if result is None:
                continue
            primitive, triangles, corner_uvs, material, _ = result
            key = (node_index, material)
            if key not in part_of:
                name = node.name if node_index not in part_nodes else (
                    f"{node.name}:{materials[material].name if material is not None else 'default'}")
                part_of[key] = len(part_names)
                part_names.append(name)
                part_materials.append(-1 if material is None else material)
                part_nodes.append(node_index)
            primitive.part = part_of[key]
            primitive.vertex_start = vertex_start
            vertex_start += primitive.vertex_count
            if vertex_start * 24 > document.expansion_budget():  # float64 positions of every instance
                raise document.error(f"nodes[{node_index}].mesh", f"instancing meshes makes {vertex_start} vertices, "
                                                                  "more than the file justifies")
            primitives.append(primitive)
            triangle_blocks.append(triangles + primitive.vertex_start if primitive.vertex_start else triangles)
            uv_blocks.append(corner_uvs)
            triangle_parts.append(np.full(len(triangles), primitive.part, np.int32))
    vertex_count = vertex_start
    if vertex_count == 0:
        raise document.error("meshes", "the scene draws no triangle primitive")
    placeholder = Mesh(
        positions=np.zeros((vertex_count, 3)), triangles=np.ascontiguousarray(
            triangle_blocks[0] if len(triangle_blocks) == 1 else np.concatenate(triangle_blocks), np.int32),
        corner_uvs=np.concatenate(uv_blocks), corner_normals=np.zeros((0, 3, 3), np.float32),
        triangle_parts=np.concatenate(triangle_parts), vertex_parts=np.zeros(vertex_count, np.int32),
        part_names=part_names, part_pivots=np.zeros((len(part_names), 3)),
        part_materials=np.asarray(part_materials, np.int32), materials=materials, source=str(document.path),
        file_vertex_count=vertex_count,
    )
    for primitive in primitives:
        placeholder.vertex_parts[primitive.vertex_start:primitive.vertex_start + primitive.vertex_count] = primitive.part
    scene = GltfScene(path=document.path, mesh=placeholder, nodes=nodes, order=order, primitives=primitives,
                      skins=skins, cameras=cameras, document=document)
    verts_world, normals_world, world = pose_scene(scene, want_normals=True)
    if not np.all(np.isfinite(verts_world)):
        raise document.error("nodes", "the posed positions are not finite (a node matrix or skin overflows)")
    placeholder.positions = verts_world
    placeholder.part_pivots = np.array([world[node][:3, 3] for node in part_nodes]).reshape(-1, 3)
    placeholder.corner_normals = corner_normals(verts_world, normals_world, placeholder.triangles)
    textured = [mode for mode, material in zip(modes, materials) if mode is not None and material.texture is not None]
    if textured:
        scene.sampler_modes = textured[0]
        if len(set(textured)) > 1:
            warnings.warn(f"{document.path}: materials use different sampler modes {sorted(set(textured))}; "
                          f"the renderer uses one for the frame: {textured[0]}", GltfWarning, stacklevel=2)
    scene.animations = read_animations(document, nodes, primitives)
    return scene


def corner_normals(verts_world: np.ndarray, normals_world: np.ndarray | None, triangles: np.ndarray) -> np.ndarray:
    """(T, 3, 3) float32: the file's normals per corner, or the face normal where a primitive has none."""
    if normals_world is not None:
        # np.take along axis 0 is the fast gather (fancy indexing with a 2-D index array is not).
        result = np.take(normals_world.astype(np.float32, copy=False), triangles.reshape(-1), axis=0).reshape(-1, 3, 3)
        vertex_known = np.isfinite(normals_world).all(axis=1)
        if vertex_known.all():
            return result
        faceless = np.flatnonzero(~vertex_known[triangles].all(axis=1))
    else:
        result = np.empty((len(triangles), 3, 3), np.float32)
        faceless = np.arange(len(triangles))
    # Triangles with a corner the file gives no normal for: the face normal at all three corners.
    corners = verts_world[triangles[faceless]]
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    face /= np.maximum(np.linalg.norm(face, axis=1, keepdims=True), 1e-300)
    result[faceless] = face[:, None, :]
    return result


def load_gltf(path, asset_folders=()) -> Mesh:
    """The rest-pose Mesh of a .gltf/.glb file (see ``load_gltf_scene`` for nodes, animations, cameras)."""
    return load_gltf_scene(path, asset_folders).mesh
