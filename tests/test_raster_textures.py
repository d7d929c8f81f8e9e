"""Textures beside a model: paths as Windows-made files name them, found in any case; a missing or undecodable
texture warns and falls back to a marked checker; every Pillow mode read as RGB or RGBA uint8, top row first."""
from __future__ import annotations

import shutil
import warnings

import numpy as np
import pytest
from PIL import Image

from raster.loaders import MissingTextureWarning, checker_texture, load_model, load_texture, resolve_texture_path
from raster.ms3d import load_ms3d

from loader_helpers import ms3d_naming_texture


@pytest.mark.parametrize("texture_file", [".\\Maps\\JEEP.PNG", "maps/jeep.png", "C:\\Users\\art\\maps\\Jeep.png",
                                          "..\\elsewhere\\JEEP.png"])
def test_windows_and_case_insensitive_texture_paths_resolve_beside_the_model(tmp_path, texture_file):
    (tmp_path / "maps").mkdir()
    painted = np.zeros((4, 8, 3), np.uint8)
    painted[0] = (255, 0, 0)  # top row red: row 0 stays the top row
    Image.fromarray(painted).save(tmp_path / "maps" / "jeep.png")
    if "elsewhere" not in texture_file:
        model = ms3d_naming_texture(tmp_path, texture_file)
    else:
        # A path that climbs out of the model's folder still falls back to the bare name beside the model.
        shutil.copy(tmp_path / "maps" / "jeep.png", tmp_path / "jeep.png")
        model = ms3d_naming_texture(tmp_path, texture_file)
    with warnings.catch_warnings():
        warnings.simplefilter("error", MissingTextureWarning)
        material = load_ms3d(model).materials[0]
    assert not material.texture_missing and material.texture_path is not None
    assert np.array_equal(material.texture, painted)


def test_missing_texture_warns_and_falls_back_to_a_marked_checker(tmp_path):
    model = ms3d_naming_texture(tmp_path, ".\\gone.jpg")
    with pytest.warns(MissingTextureWarning, match="gone.jpg"):
        mesh = load_model(model)
    material = mesh.materials[0]
    assert material.texture_missing and material.texture_path is None
    assert np.array_equal(material.texture, checker_texture())
    # Magenta and black only: no real texture looks like that.
    assert {tuple(colour) for colour in material.texture.reshape(-1, 3)} == {(255, 0, 255), (0, 0, 0)}


def test_undecodable_texture_warns_and_falls_back(tmp_path):
    (tmp_path / "broken.png").write_bytes(b"not a png at all")
    with pytest.warns(MissingTextureWarning, match="cannot read"):
        material = load_ms3d(ms3d_naming_texture(tmp_path, "broken.png")).materials[0]
    assert material.texture_missing


def test_resolve_texture_path_prefers_exact_match_and_returns_none_when_absent(tmp_path):
    (tmp_path / "Tex.png").write_bytes(b"")
    (tmp_path / "tex.png").write_bytes(b"")
    assert resolve_texture_path(tmp_path / "m.ms3d", ".\\tex.png") == tmp_path / "tex.png"
    assert resolve_texture_path(tmp_path / "m.ms3d", ".\\Tex.png") == tmp_path / "Tex.png"
    assert resolve_texture_path(tmp_path / "m.ms3d", "other.png") is None
    assert resolve_texture_path(tmp_path / "m.ms3d", "  ") is None


@pytest.mark.parametrize("mode", ["P", "P+transparency", "L", "LA", "I;16", "RGBA", "RGB", "CMYK", "1"])
def test_load_texture_converts_every_mode_to_rgb_or_rgba_uint8_top_row_first(tmp_path, mode):
    rgb = np.zeros((6, 10, 3), np.uint8)
    rgb[0] = (250, 250, 250)  # a bright top row in every mode, including 1-bit
    rgb[1:, :5] = (10, 200, 60)
    image = Image.fromarray(rgb)
    if mode == "I;16":
        image = Image.fromarray(rgb[:, :, 0].astype(np.uint16) * 257)
    elif mode == "P+transparency":
        image = image.convert("P")
        image.info["transparency"] = 0  # palette entry 0 transparent: the array gets an alpha channel
    else:
        image = image.convert(mode)
    suffix = ".tif" if mode in ("CMYK", "I;16") else ".png"
    path = tmp_path / f"texture{suffix}"
    image.save(path)
    array = load_texture(path)
    assert array.dtype == np.uint8 and array.ndim == 3 and array.shape[:2] == (6, 10) and array.shape[2] in (3, 4)
    # Row 0 is the top of the picture: brighter than the dark rest on the right.
    assert array[0, :, :3].astype(int).mean() > 200 and array[3, 7, :3].astype(int).mean() < 60
    if mode == "P+transparency":
        assert array.shape[2] == 4


def test_load_texture_of_a_missing_file_warns_and_returns_the_checker(tmp_path):
    with pytest.warns(MissingTextureWarning):
        assert np.array_equal(load_texture(tmp_path / "none.png"), checker_texture())
