"""The attack's glTF families (``benchmarks/attack.py``): the driving jeep as .glb and as .gltf + .bin, mutated byte by
byte or field by field (``HOSTILE_VALUES``), loaded with its scene and posed along its animation, under the watch on
opens; and the image bombs a glTF can carry (``gltf_bombs``)."""
from __future__ import annotations

import json
import os
import random
import sys
from pathlib import Path

import numpy as np

from attack_common import HOSTILE_NAMES, OpenWatch, Tally, make_sandbox


def _peak_kib() -> int:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def driving_jeep_gltf(folder: Path, name: str) -> Path:
    """The embedded jeep with a 'drive' animation as ``folder/name`` (.glb, or .gltf with its .bin)."""
    from raster.gltf_writer import Clip, ClipChannel, save_gltf
    from raster.jeep import build_jeep

    clip = Clip("drive", [ClipChannel("root", "translation", np.array([0.0, 1.0, 2.0]), [[0, 0, 0], [0, 0, -6], [2, 0, -12]]),
                          ClipChannel("frw", "rotation", np.array([0.0, 2.0]), [[1, 0, 0, 0], [0, 1, 0, 0]])])
    return save_gltf(build_jeep(), folder / name, animation=clip)


def _load_and_pose(path: Path) -> None:
    from raster.gltf import load_gltf_scene, pose_at

    scene = load_gltf_scene(path)
    for animation in scene.animations:
        for t in (animation.start, 0.5 * (animation.start + animation.end), animation.end + 1.0):
            pose_at(scene, animation, t)


HOSTILE_VALUES = [-1, 0, 1, 3, 2**31 - 1, 2**32 + 4, 2**63, 10**30, 1e308, -1e308, 0.5, float("nan"), float("inf"), True,
                  None, "", "x", "SCALAR", "MAT4", [], [0], [0, 0, 0], [1e308] * 16, {}, {"bufferView": 0}, 5126, 5125,
                  "../secret.png", "/etc/passwd", "data:,", "data:application/octet-stream;base64,AAAA"]


def _json_slots(tree, path=()):
    """Every (container, key) of the JSON tree, depth first."""
    items = tree.items() if isinstance(tree, dict) else enumerate(tree) if isinstance(tree, list) else ()
    for key, value in items:
        yield tree, key
        if isinstance(value, (dict, list)) and len(path) < 8:
            yield from _json_slots(value, path + (key,))


def attack_gltf(tally: Tally, watch: OpenWatch, mutations: int, seed: int, top: Path, spike_mib: float) -> None:
    """Mutated GLB bytes, mutated glTF JSON fields and hostile URIs, loaded in this process (opens audited,
    peak RSS growth per case against ``spike_mib``)."""
    import urllib.parse

    model = make_sandbox(top)
    allowed = [model]
    rng = random.Random(seed + 11)
    glb = driving_jeep_gltf(top, "source.glb").read_bytes()
    json_length = int.from_bytes(glb[12:16], "little")
    target = model / "m.glb"

    def run(family, function):
        before = _peak_kib()
        error, outside, hang = watch.run(function, allowed)
        spike = int((_peak_kib() - before) / 1024 > spike_mib)
        if error is not None:
            print(f"{family}: {type(error).__name__}: {error}"[:300], file=sys.stderr)
        tally.add(family, tracebacks=int(error is not None), hangs=int(hang), outside_opens=outside, memory_spikes=spike)

    for case in range(mutations):
        data = bytearray(glb)
        for _ in range(rng.randint(1, 6)):
            # three edits in four in the JSON chunk (where a byte changes a field), the rest anywhere
            where = rng.randrange(20, 20 + json_length) if rng.random() < 0.75 else rng.randrange(len(data))
            data[where] = rng.randrange(256) if rng.random() < 0.5 else rng.choice(b'0123456789-.e",:{}[] ')
        cut = len(data) if rng.random() < 0.85 else rng.randrange(len(data))
        target.write_bytes(bytes(data[:cut]))
        run("mutated GLB", lambda: _load_and_pose(target))

    gltf = driving_jeep_gltf(model, "j.gltf")
    document = json.loads(gltf.read_text())
    for case in range(mutations // 2):
        tree = json.loads(json.dumps(document))
        for _ in range(rng.randint(1, 3)):
            slots = list(_json_slots(tree))
            container, key = slots[rng.randrange(len(slots))]
            if isinstance(container, dict) and rng.random() < 0.15:
                del container[key]
            else:
                container[key] = rng.choice(HOSTILE_VALUES)
        (model / "mutant.gltf").write_text(json.dumps(tree))
        run("mutated glTF JSON", lambda: _load_and_pose(model / "mutant.gltf"))

    names = [name.format(top=top) for name in HOSTILE_NAMES]
    names += [urllib.parse.quote(name) for name in names] + ["file:///etc/passwd", "http://127.0.0.1:9/j.bin",
                                                            "file:j.bin", "j.bin#../../secret.png", "j.bin?x=1"]
    for name in names:
        tree = json.loads(json.dumps(document))
        tree["buffers"][0]["uri"] = name
        (model / "uri.gltf").write_text(json.dumps(tree))
        run("hostile glTF uris", lambda: _load_and_pose(model / "uri.gltf"))
        tree = json.loads(json.dumps(document))
        tree["images"][0] = {"uri": name}
        (model / "uri.gltf").write_text(json.dumps(tree))
        run("hostile glTF uris", lambda: _load_and_pose(model / "uri.gltf"))
    for link in ("link", "fifo", "zero"):
        tree = json.loads(json.dumps(document))
        (model / "special.bin").unlink(missing_ok=True)
        if link == "link":
            (top / "outside.bin").write_bytes((model / "j.bin").read_bytes())
            (model / "special.bin").symlink_to(top / "outside.bin")
        elif link == "fifo":
            os.mkfifo(model / "special.bin")
        else:
            (model / "special.bin").symlink_to("/dev/zero")
        tree["buffers"][0]["uri"] = "special.bin"
        (model / "uri.gltf").write_text(json.dumps(tree))
        run("hostile glTF uris", lambda: _load_and_pose(model / "uri.gltf"))


def gltf_bombs(folder: Path, bomb_png: Path) -> list[Path]:
    """The driving jeep with its texture replaced by the bomb: in a bufferView (.glb), in a data URI and as
    a file (.gltf), and a 20000^2 RGBA header in a data URI."""
    import base64
    import struct
    import zlib

    def chunk(kind: bytes, payload: bytes) -> bytes:
        return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))

    header = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 20_000, 20_000, 8, 6, 0, 0, 0))
              + chunk(b"IDAT", zlib.compress(b"\0" * 5)) + chunk(b"IEND", b""))
    bomb = bomb_png.read_bytes()
    source = driving_jeep_gltf(folder, "bombsource.gltf")
    document = json.loads(source.read_text())
    binary = (folder / "bombsource.bin").read_bytes()
    binary += b"\0" * (-len(binary) % 4)
    paths = []
    for name, image in (("bomb_view.gltf", None), ("bomb_data.gltf", "data:image/png;base64," + base64.b64encode(bomb).decode()),
                        ("bomb_file.gltf", bomb_png.name),
                        ("bomb_header.gltf", "data:image/png;base64," + base64.b64encode(header).decode())):
        tree = json.loads(json.dumps(document))
        if image is None:
            tree["bufferViews"].append({"buffer": 0, "byteOffset": len(binary), "byteLength": len(bomb)})
            tree["images"][0] = {"bufferView": len(tree["bufferViews"]) - 1, "mimeType": "image/png"}
            tree["buffers"][0] = {"uri": "bomb_view.bin", "byteLength": len(binary) + len(bomb)}
            (folder / "bomb_view.bin").write_bytes(binary + bomb)
        else:
            tree["images"][0] = {"uri": image}
        (folder / name).write_text(json.dumps(tree))
        paths.append(folder / name)
    return paths
