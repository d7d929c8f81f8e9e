"""Hostile glTF files, under the rules the other loaders keep (issue 9): buffers and images named outside the
model's folder, through symlinks, as FIFOs or /dev/zero; image bombs from their headers; data URIs over the limit."""
from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

import pytest
from PIL import Image

from imaging.io import ImageBudget
from raster.loaders import MissingTextureWarning, ReferencePathWarning, load_model
from raster.mesh import ModelFormatError

from hostile_helpers import REPO, posix_only, run_python


def quad_gltf(folder: Path, name: str = "m.gltf", buffer_uri: str | None = None, image: dict | None = None) -> Path:
    """A one-quad .gltf in ``folder`` with its .bin beside it; ``buffer_uri`` replaces the buffer's uri and
    ``image`` (an ``images[0]`` object) textures the quad."""
    import json

    from gltf_raw import RawGltf, quad_strip

    raw = RawGltf()
    material = None
    if image is not None:
        raw.add("images", image)
        raw.add("textures", {"source": 0})
        material = raw.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})
    quad_strip(raw, material=material)
    path = raw.write_gltf(folder / name)
    if buffer_uri is not None:
        document = json.loads(path.read_text())
        document["buffers"][0]["uri"] = buffer_uri
        path.write_text(json.dumps(document))
    return path


def spy_on_open(monkeypatch) -> list[str]:
    opened: list[str] = []
    real_open = os.open
    monkeypatch.setattr(os, "open", lambda path, *a, **k: (opened.append(os.fspath(path)), real_open(path, *a, **k))[1])
    return opened


@pytest.mark.parametrize("uri", ["../../etc/passwd", "/etc/passwd", "..%2F..%2Fetc%2Fpasswd", "file:///etc/passwd"])
def test_a_gltf_buffer_uri_outside_the_folder_is_refused_unopened(tmp_path, uri, monkeypatch):
    import raster.gltf_scene  # noqa: F401 - imported (and its bytecode cached) before the spy starts

    model = quad_gltf(tmp_path, buffer_uri=uri)
    opened = spy_on_open(monkeypatch)
    with pytest.warns(ReferencePathWarning, match="buffers\\[0\\].uri.*refused, not opened"), \
            pytest.raises(ModelFormatError, match=r"buffers\[0\].uri: buffer file .* is refused"):
        load_model(model)
    # the model itself, nothing it named (the interpreter's own bytecode files aside)
    assert [path for path in opened if not path.startswith(str(REPO))] == [os.fspath(model)]


@posix_only
def test_a_gltf_buffer_through_a_symlink_out_of_the_folder_is_refused(tmp_path):
    quad_gltf(tmp_path, "outside.gltf")  # tmp/outside.bin is a real buffer
    folder = tmp_path / "model"
    folder.mkdir()
    model = quad_gltf(folder)
    (folder / "m.bin").unlink()
    (folder / "m.bin").symlink_to(tmp_path / "outside.bin")
    with pytest.warns(ReferencePathWarning, match="m.bin"), pytest.raises(ModelFormatError, match="refused"):
        load_model(model)
    # named as an asset folder, the target's folder lets the same link in
    assert load_model(model, asset_paths=[tmp_path]).triangle_count == 2


@posix_only
def test_a_fifo_as_a_gltf_buffer_is_refused_at_once(tmp_path):
    model = quad_gltf(tmp_path)
    (tmp_path / "m.bin").unlink()
    os.mkfifo(tmp_path / "m.bin")  # opening it for reading would block forever without a writer
    with pytest.raises(ModelFormatError, match=r"buffers\[0\].uri: buffer file 'm.bin' is not found as a regular file"):
        load_model(model)


@posix_only
@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_dev_zero_or_a_fifo_as_a_gltf_model_is_refused_without_reading(tmp_path, suffix):
    link = tmp_path / f"zero{suffix}"
    link.symlink_to("/dev/zero")
    with pytest.raises(ModelFormatError, match="glTF model file is not a regular file \\(a character device\\)"):
        load_model(link)
    fifo = tmp_path / f"fifo{suffix}"
    os.mkfifo(fifo)
    with pytest.raises(ModelFormatError, match="not a regular file \\(a FIFO\\)"):
        load_model(fifo)


def huge_png_header(width: int, height: int) -> bytes:
    """A PNG whose header claims width x height RGBA pixels, with one tiny IDAT: what a bomb shows before
    decoding (20000^2 RGBA claims 1.6 GB); only a decoder that trusts it would allocate that."""
    import struct
    import zlib

    def chunk(kind: bytes, payload: bytes) -> bytes:
        return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))

    header = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(b"\0" * 5)) + chunk(b"IEND", b"")


def bomb_gltf(folder: Path, bomb: bytes, where: str) -> Path:
    """A quad textured by ``bomb`` held as a file beside the model, in a data URI, or in a bufferView."""
    import base64
    import json

    if where == "file":
        (folder / "bomb.png").write_bytes(bomb)
        return quad_gltf(folder, image={"uri": "bomb.png"})
    if where == "data URI":
        return quad_gltf(folder, image={"uri": "data:image/png;base64," + base64.b64encode(bomb).decode()})
    model = quad_gltf(folder, image={"uri": "placeholder"})
    document = json.loads(model.read_text())
    binary = (folder / "m.bin").read_bytes()
    binary += b"\0" * (-len(binary) % 4)
    document["bufferViews"].append({"buffer": 0, "byteOffset": len(binary), "byteLength": len(bomb)})
    document["images"][0] = {"bufferView": len(document["bufferViews"]) - 1, "mimeType": "image/png"}
    document["buffers"][0]["byteLength"] = len(binary) + len(bomb)
    (folder / "m.bin").write_bytes(binary + bomb)
    model.write_text(json.dumps(document))
    return model


@pytest.mark.parametrize("where", ["file", "data URI", "bufferView"])
def test_an_image_bomb_as_a_gltf_texture_is_refused_from_its_header(tmp_path, where):
    model = bomb_gltf(tmp_path, huge_png_header(20_000, 20_000), where)
    # 1.6 GB claimed: over our budget and Pillow's own limit, both from the header; the message says ours
    with pytest.warns(MissingTextureWarning, match="image of 400000000 pixels exceeds the budget of 67108864 pixels"):
        mesh = load_model(model)
    assert mesh.materials[0].texture_missing and mesh.materials[0].texture.shape == (64, 64, 3)


def test_a_gltf_texture_within_the_budget_is_read_from_all_three_places(tmp_path):
    import io

    stream = io.BytesIO()
    Image.new("RGB", (3, 2), (10, 200, 30)).save(stream, format="PNG")
    for where in ("file", "data URI", "bufferView"):
        folder = tmp_path / where.replace(" ", "_")
        folder.mkdir()
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            mesh = load_model(bomb_gltf(folder, stream.getvalue(), where))
        assert not mesh.materials[0].texture_missing, where
        assert mesh.materials[0].texture.shape == (2, 3, 3) and (mesh.materials[0].texture == (10, 200, 30)).all()


@pytest.mark.skipif(sys.platform == "win32", reason="resource.getrusage is POSIX")
@pytest.mark.parametrize("where", ["data URI", "bufferView"])
def test_a_gltf_image_bomb_costs_its_bytes_not_its_pixels(tmp_path, where):
    model = bomb_gltf(tmp_path, huge_png_header(20_000, 20_000), where)
    result = run_python(f"""
        import resource, sys, warnings
        warnings.simplefilter("ignore")
        from raster.loaders import load_model
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        mesh = load_model({str(model)!r})
        growth = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) * (1 if sys.platform == "darwin" else 1024)
        print(int(mesh.materials[0].texture_missing), growth)
    """)
    assert result.returncode == 0, result.stderr
    missing, growth = map(int, result.stdout.split())
    assert missing
    # Decoding would allocate 1.6 GB; the refusal costs the (tiny) file, JSON and a Pillow parser: the
    # bound is 16 MB, two orders of magnitude under the decode and above the interpreter's noise.
    assert growth < 16 * 2**20, growth


def test_a_data_uri_over_the_limit_is_refused_before_it_is_decoded(tmp_path, monkeypatch):
    import base64

    import raster.gltf_container as container

    payload = base64.b64encode(b"\0" * 3000).decode()
    decoded = []
    monkeypatch.setattr(container.base64, "b64decode", lambda *a, **k: decoded.append(a) or b"")
    from gltf_raw import RawGltf, quad_strip

    raw = RawGltf()
    quad_strip(raw)
    model = raw.write_gltf(tmp_path / "e.gltf", embed=True)
    text = model.read_text()
    start = text.index("base64,") + len("base64,")
    model.write_text(text[:start] + payload + text[text.index('"', start):])
    # The limit is a gigabyte; lowered here so that the test holds its payload in kilobytes.
    monkeypatch.setattr(container, "MAX_EXTERNAL_BYTES", 1000)
    with pytest.raises(ModelFormatError, match=r"buffers\[0\].uri: data URI decodes to up to 3000 bytes, over the "
                                               r"limit of 1000 bytes"):
        load_model(model)
    assert decoded == []  # refused from the payload's length: not a byte decoded
    # An image's data URI is bounded by the image budget's file_bytes the same way: a warning, the checker.
    monkeypatch.setattr(container, "MAX_EXTERNAL_BYTES", 1 << 30)
    monkeypatch.setattr(ImageBudget, "default", classmethod(lambda cls: cls(file_bytes=1000)))
    with pytest.warns(MissingTextureWarning, match=r"images\[0\].uri: data URI decodes to up to 3000 bytes"):
        mesh = load_model(quad_gltf(tmp_path, "i.gltf", image={"uri": "data:image/png;base64," + payload}))
    assert mesh.materials[0].texture_missing and decoded == []
