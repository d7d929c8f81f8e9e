"""glTF speed: loading a ~2M-triangle .glb against trimesh, and skinning against a numpy floor, same run.

    python benchmarks/bench_gltf.py [--repeats N] [--triangles T] [--vertices V]

* Load: a grid of ``T`` triangles (POSITION, NORMAL, TEXCOORD_0, uint32 indices) in one .glb,
  written once to a temporary folder; ``raster.gltf.load_gltf`` (to our Mesh with per-corner UVs
  and normals) against ``trimesh.load(path, process=False)`` (its scene of meshes).  Target
  (issue 11): ours / trimesh <= 1.5.
* Skinning: ``V`` vertices, 4 influences each over 64 joints; ``raster.gltf_pose.skin`` (numba,
  each influence's 3x4 matrix applied to the point, weighted and summed) against the numpy floor
  written here: one batched matrix-vector product per vertex and influence, weighted and
  summed.  Target: ours / floor <= 2.
* Skinned normals: ``raster.gltf_pose.skin_directions`` (numba: the blended 3x3 part's cofactors,
  renormalised) against the numpy floor: the blends by einsum, ``np.linalg.inv`` of each, its
  transpose applied, renormalised.  Target: ours / floor <= 2.

Times are medians over the repeats (after one warm-up call: numba compilation or cache load is
excluded); the machine is shared, so quote the ratios.
"""
from __future__ import annotations

import argparse
import json
import struct
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from raster.gltf import load_gltf  # noqa: E402
from raster.gltf_pose import skin, skin_directions  # noqa: E402


def grid_glb(path: Path, triangles: int) -> Path:
    """A square grid of about ``triangles`` triangles as a .glb, packed with numpy (not our writer)."""
    side = int(np.sqrt(triangles / 2)) + 1
    u, v = np.meshgrid(np.linspace(0, 1, side, dtype=np.float32), np.linspace(0, 1, side, dtype=np.float32))
    positions = np.column_stack([u.ravel(), v.ravel(), 0.1 * np.sin(8 * u.ravel())]).astype(np.float32)
    normals = np.tile(np.float32([0, 0, 1]), (len(positions), 1))
    uvs = np.column_stack([u.ravel(), 1 - v.ravel()]).astype(np.float32)
    corner = (np.arange(side - 1)[None, :] + side * np.arange(side - 1)[:, None]).ravel()
    quads = np.stack([corner, corner + 1, corner + side + 1, corner, corner + side + 1, corner + side], axis=1)
    indices = quads.astype(np.uint32).ravel()
    blobs = [positions.tobytes(), normals.tobytes(), uvs.tobytes(), indices.tobytes()]
    views, offset = [], 0
    for blob in blobs:
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(blob)})
        offset += len(blob)
    count = len(positions)
    document = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"name": "grid", "mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3}]}],
        "buffers": [{"byteLength": offset}], "bufferViews": views,
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3",
             "min": positions.min(axis=0).tolist(), "max": positions.max(axis=0).tolist()},
            {"bufferView": 1, "componentType": 5126, "count": count, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": count, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5125, "count": len(indices), "type": "SCALAR"},
        ],
    }
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    binary = b"".join(blobs)
    binary += b"\0" * (-len(binary) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(binary), 0x004E4942) + binary
    path.write_bytes(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)
    return path


def median_seconds(function, repeats: int) -> float:
    function()  # warm-up: compilation, cache load, page cache
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return float(np.median(times))


def skin_floor(points, joints, weights, matrices):
    """The numpy floor: for each influence, one matrix-vector product per vertex, weighted and summed."""
    linear, offset = matrices[:, :3, :3], matrices[:, :3, 3]
    out = np.zeros_like(points)
    for i in range(joints.shape[1]):
        chosen = joints[:, i]
        out += weights[:, i, None] * (np.einsum("vij,vj->vi", linear[chosen], points) + offset[chosen])
    return out


def skin_normals_floor(normals, joints, weights, matrices):
    """The numpy floor for normals: each vertex's blended 3x3 part inverted, transposed, applied, renormalised."""
    blends = np.einsum("vi,virc->vrc", weights, matrices[joints][:, :, :3, :3])
    moved = np.einsum("vcr,vc->vr", np.linalg.inv(blends), normals)  # inv(A)^T n
    return moved / np.linalg.norm(moved, axis=1, keepdims=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--triangles", type=int, default=2_000_000)
    parser.add_argument("--vertices", type=int, default=100_000)
    args = parser.parse_args()

    try:
        import trimesh
    except ImportError:
        trimesh = None
        print("trimesh is not installed (pip install trimesh): load peer skipped")
    with tempfile.TemporaryDirectory() as folder:
        path = grid_glb(Path(folder) / "grid.glb", args.triangles)
        mesh = load_gltf(path)
        print(f"load: {mesh.triangle_count} triangles, {mesh.vertex_count} vertices, {path.stat().st_size / 1e6:.1f} MB")
        ours = median_seconds(lambda: load_gltf(path), args.repeats)
        print(f"  ours    load_gltf            {ours * 1e3:8.1f} ms")
        if trimesh is not None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                theirs = median_seconds(lambda: trimesh.load(path, process=False), args.repeats)
            print(f"  peer    trimesh.load         {theirs * 1e3:8.1f} ms")
            print(f"  load_ratio_ours_over_trimesh={ours / theirs:.2f}  (target <= 1.5)")

    rng = np.random.default_rng(0)
    vertices = args.vertices
    points = rng.normal(size=(vertices, 3))
    joints = rng.integers(0, 64, size=(vertices, 4))
    weights = rng.random((vertices, 4))
    weights /= weights.sum(axis=1, keepdims=True)
    matrices = rng.normal(size=(64, 4, 4))
    matrices[:, 3] = [0, 0, 0, 1]
    np.testing.assert_allclose(skin(points, joints, weights, matrices), skin_floor(points, joints, weights, matrices), atol=1e-9)
    ours = median_seconds(lambda: skin(points, joints, weights, matrices), args.repeats)
    floor = median_seconds(lambda: skin_floor(points, joints, weights, matrices), args.repeats)
    print(f"skinning: {vertices} vertices x 4 influences")
    print(f"  ours    gltf_pose.skin       {ours * 1e3:8.2f} ms")
    print(f"  floor   numpy einsum         {floor * 1e3:8.2f} ms")
    print(f"  skin_ratio_ours_over_floor={ours / floor:.2f}  (target <= 2)")
    normals = rng.normal(size=(vertices, 3))
    np.testing.assert_allclose(skin_directions(normals, joints, weights, matrices),
                               skin_normals_floor(normals, joints, weights, matrices), atol=1e-6)
    ours = median_seconds(lambda: skin_directions(normals, joints, weights, matrices), args.repeats)
    floor = median_seconds(lambda: skin_normals_floor(normals, joints, weights, matrices), args.repeats)
    print(f"  ours    gltf_pose.skin_directions {ours * 1e3:8.2f} ms")
    print(f"  floor   numpy einsum + inv   {floor * 1e3:8.2f} ms")
    print(f"  skin_normals_ratio_ours_over_floor={ours / floor:.2f}  (target <= 2)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
