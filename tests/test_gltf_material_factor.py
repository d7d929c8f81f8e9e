"""glTF base colour = texel x baseColorFactor (baked at load), and render-model's file-sampler defaults."""
from __future__ import annotations

import io

import numpy as np
from hypothesis import given, strategies as st
from PIL import Image

from gltf_raw import RawGltf, quad_strip
from raster.gltf_materials import bake_factor
from tweenlab.cli import main

TEXEL = (200, 120, 30)
TEXTURED_FACTOR = [0.5, 0.75, 0.3, 1.0]
PLAIN_FACTOR = [0.2, 0.4, 0.6, 1.0]


def _png(image: Image.Image) -> bytes:
    stream = io.BytesIO()
    image.save(stream, format="PNG")
    return stream.getvalue()


def _two_quads(tmp_path):
    """A textured quad (one-colour texture, factor != 1) at x 0..1 and an untextured one at x 1.5..2.5."""
    raw = RawGltf()
    raw.add("images", {"bufferView": raw.view(_png(Image.new("RGB", (4, 4), TEXEL))), "mimeType": "image/png"})
    raw.add("samplers", {"magFilter": 9728, "minFilter": 9728})
    raw.add("textures", {"source": 0, "sampler": 0})
    raw.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "baseColorFactor": TEXTURED_FACTOR}})
    raw.add("materials", {"pbrMetallicRoughness": {"baseColorFactor": PLAIN_FACTOR}})
    quad_strip(raw, "textured", material=0)
    quad_strip(raw, "plain", translation=(1.5, 0.0, 0.0), material=1)
    raw.add("scenes", {"nodes": [0, 1]})
    return raw.write_glb(tmp_path / "quads.glb")


def test_rendered_colour_is_texel_times_factor(tmp_path, capsys):
    out = tmp_path / "quads.png"
    assert main(["render-model", str(_two_quads(tmp_path)), "--out", str(out), "--width", "100", "--height", "40",
                 "--camera", "eye=1.25,0.5,4 target=1.25,0.5,0 fov=30"]) == 0
    image = np.asarray(Image.open(out).convert("RGB")).astype(int)
    expected_textured = np.array(TEXEL) * np.array(TEXTURED_FACTOR[:3])
    expected_plain = np.array(PLAIN_FACTOR[:3]) * 255.0
    # The middles of the two quads (18.7 pixels a unit at this distance: x = 36 and 64, each 18 wide).
    for column, expected in ((36, expected_textured), (64, expected_plain)):
        patch = image[15:25, column - 4:column + 4].reshape(-1, 3)
        assert np.all(np.abs(patch - expected) <= 1.0), (column, patch[:3], expected)
    assert "texture nearest/repeat" in capsys.readouterr().out  # the file's sampler, not the bilinear default


@given(st.lists(st.integers(0, 255), min_size=12, max_size=12),
       st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4))
def test_bake_factor_is_within_half_a_level_in_the_textures_dtype(texels, factor):
    texture = np.array(texels, np.uint8).reshape(2, 2, 3)
    baked = bake_factor(texture, np.array(factor))
    assert baked.dtype == np.uint8 and baked.shape == texture.shape
    assert np.all(np.abs(baked - texture * np.array(factor[:3])) <= 0.5 + 1e-9)


def _stripes(tmp_path, name: str, sampler: dict | None):
    """A quad whose 2 x 1 texture is black | white, magnified: nearest shows two levels, bilinear a ramp."""
    raw = RawGltf()
    stripes = Image.fromarray(np.array([[[0, 0, 0], [255, 255, 255]]], np.uint8))
    raw.add("images", {"bufferView": raw.view(_png(stripes)), "mimeType": "image/png"})
    texture = {"source": 0}
    if sampler is not None:
        texture["sampler"] = raw.add("samplers", sampler)
    raw.add("textures", texture)
    raw.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})
    quad_strip(raw, "quad", material=0)
    raw.add("scenes", {"nodes": [0]})
    return raw.write_glb(tmp_path / f"{name}.glb")


def _levels(tmp_path, model, *options) -> int:
    out = tmp_path / f"{model.stem}{len(options)}.png"
    assert main(["render-model", str(model), "--out", str(out), "--width", "64", "--height", "64",
                 "--camera", "eye=0.5,0.5,2 target=0.5,0.5,0 fov=20", *options]) == 0
    grey = np.asarray(Image.open(out).convert("L"))[32]
    return len(set(grey.tolist()))


def test_render_model_takes_the_files_sampler_unless_told(tmp_path):
    nearest = _stripes(tmp_path, "nearest", {"magFilter": 9728, "wrapS": 33071, "wrapT": 33071})
    unnamed = _stripes(tmp_path, "unnamed", None)
    assert _levels(tmp_path, nearest) <= 2  # black and white only (the quad fills the row)
    assert _levels(tmp_path, nearest, "--texture-filter", "bilinear") > 8  # the option wins: a ramp
    assert _levels(tmp_path, unnamed) > 8  # no sampler in the file: bilinear, as for MS3D/OBJ
