"""Hostile files: things that are not files, decompression bombs, paths out of the model's folder, and
peak memory of the loaders (issue 9, items 1-3); glTF's own cases are in test_hostile_gltf.py."""
from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from imaging import ImageError, load_image
from imaging.io import ImageBudget, read_regular_file
from raster.loaders import (MissingTextureWarning, ReferencePathWarning, load_model, read_texture,
                            resolve_reference)
from raster.mesh import ModelFormatError
from raster.obj import load_obj
from tweenlab.spec import SpecError, load_spec

from hostile_helpers import REPO, posix_only, run_python
from loader_helpers import ms3d_naming_texture



# ------------------------------------------------------------------ files that are not files


@posix_only
@pytest.mark.parametrize("suffix", [".ms3d", ".obj"])
def test_a_fifo_as_a_model_is_refused_at_once(tmp_path, suffix):
    fifo = tmp_path / f"model{suffix}"
    os.mkfifo(fifo)
    with pytest.raises(ModelFormatError, match="not a regular file.*FIFO"):
        load_model(fifo)  # would block forever on open() without a writer


@posix_only
def test_a_fifo_as_a_spec_is_refused_at_once(tmp_path):
    fifo = tmp_path / "spec.toml"
    os.mkfifo(fifo)
    with pytest.raises(SpecError, match="not a regular file"):
        load_spec(fifo)


@posix_only
def test_tweenlab_render_of_a_fifo_spec_is_one_line_not_a_hang(tmp_path):
    # ``tweenlab render`` first looks for a glTF animation spec (tweenlab.gltf_render): that read too
    # must refuse a FIFO instead of blocking on open().
    fifo = tmp_path / "spec.toml"
    os.mkfifo(fifo)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    result = subprocess.run([sys.executable, "-m", "tweenlab", "render", str(fifo), "--out", str(tmp_path / "out")],
                            capture_output=True, text=True, timeout=60, env=env, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "not a regular file (a FIFO)" in lines[0], lines


@posix_only
@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_a_symlink_to_dev_zero_is_refused_without_reading(tmp_path):
    link = tmp_path / "model.ms3d"
    link.symlink_to("/dev/zero")
    with pytest.raises(ModelFormatError, match="character device"):
        load_model(link)
    image_link = tmp_path / "zero.png"
    image_link.symlink_to("/dev/zero")
    with pytest.raises(ImageError, match="not a regular file"):
        load_image(image_link)


@posix_only
def test_a_fifo_named_by_mtllib_or_as_a_texture_is_skipped_with_a_warning(tmp_path):
    os.mkfifo(tmp_path / "fifo.mtl")
    os.mkfifo(tmp_path / "fifo.png")
    (tmp_path / "m.obj").write_text("mtllib fifo.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mesh = load_obj(tmp_path / "m.obj")
    assert mesh.triangle_count == 1
    assert any("fifo.mtl" in str(w.message) for w in caught)
    with pytest.warns(MissingTextureWarning, match="not a regular file"):
        _, missing = read_texture(tmp_path / "fifo.png")
    assert missing


def test_the_size_cap_is_checked_before_reading(tmp_path):
    path = tmp_path / "big.bin"
    path.write_bytes(b"x" * 1000)
    assert read_regular_file(path, 1000) == b"x" * 1000
    with pytest.raises(ImageError, match="1000 bytes, over the limit of 999"):
        read_regular_file(path, 999)


@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="no procfs")
def test_procfs_files_that_report_size_zero_are_still_capped():
    # procfs says st_size = 0; the read stops one byte past the cap instead of trusting it.
    with pytest.raises(ImageError, match="longer than the limit of 10 bytes"):
        read_regular_file("/proc/self/status", 10)


# ------------------------------------------------------------------ decompression bombs


def test_an_image_over_the_budget_is_refused_from_its_header(tmp_path, monkeypatch):
    path = tmp_path / "big.png"
    Image.new("L", (1200, 1000)).save(path)
    budget = ImageBudget(max_pixels=1_000_000)
    with pytest.raises(ImageError, match=r"1200x1000 = 1200000 pixels exceeds the budget of 1000000"):
        load_image(path, budget=budget)
    # the environment variable is the command line's way to lower or raise the default
    monkeypatch.setenv("TWEENLAB_MAX_IMAGE_PIXELS", "1e6")
    with pytest.raises(ImageError, match="TWEENLAB_MAX_IMAGE_PIXELS"):
        load_image(path)
    with pytest.warns(MissingTextureWarning, match="exceeds the budget"):
        texture, missing = read_texture(path)
    assert missing and texture.shape == (64, 64, 3)
    monkeypatch.setenv("TWEENLAB_MAX_IMAGE_PIXELS", "2e6")
    assert load_image(path).shape == (1000, 1200, 3)


@pytest.fixture(scope="module")
def bomb_png(tmp_path_factory) -> Path:
    """A 9000 x 9000 16-bit grey PNG of ~157 KB, made by Pillow in a subprocess (162 MB there, not here)."""
    path = tmp_path_factory.mktemp("bomb") / "bomb.png"
    result = run_python(f"from PIL import Image; Image.new('I;16', (9000, 9000)).save({str(path)!r})")
    assert result.returncode == 0, result.stderr
    assert path.stat().st_size < 1_000_000
    return path


#: Peak-memory probe: the growth of ru_maxrss (KiB on Linux, bytes on macOS) over a load.
MEMORY_PROBE = """
import resource, sys, warnings
warnings.simplefilter("ignore")
import numpy as np
import raster.obj, raster.loaders, raster.texture
scale = 1 if sys.platform == "darwin" else 1024
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale
kind, path = sys.argv[1], sys.argv[2]
if kind == "obj":
    count = raster.obj.load_obj(path).triangle_count
else:
    image, missing = raster.loaders.read_texture(path)
    count = 0 if missing else image.shape[0] * image.shape[1]
    if not missing:
        raster.texture.pack_textures([image])
print(count, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale - before)
"""


def peak_growth(kind: str, path: Path) -> tuple[int, int]:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    result = subprocess.run([sys.executable, "-c", MEMORY_PROBE, kind, str(path)], capture_output=True, text=True,
                            timeout=120, env=env, cwd=REPO)
    assert result.returncode == 0, result.stderr
    count, growth = result.stdout.split()
    return int(count), int(growth)


@pytest.mark.skipif(sys.platform == "win32", reason="resource.getrusage is POSIX")
def test_a_bomb_texture_costs_its_file_not_its_pixels(bomb_png):
    count, growth = peak_growth("tex", bomb_png)
    assert count == 0  # refused: the checker stands in
    # Decoding would cost 162 MB (plus 1 GB of mipmaps); the header check costs the file (157 KB)
    # and Pillow's parser: 16 MB is two orders of magnitude under the decode and far above noise.
    assert growth < 16 * 2**20, growth


@pytest.mark.skipif(sys.platform == "win32", reason="resource.getrusage is POSIX")
def test_texture_preparation_peak_is_a_few_bytes_a_texel(tmp_path):
    path = tmp_path / "noise.png"
    Image.fromarray(np.random.default_rng(0).integers(0, 256, (1024, 2048, 3), dtype=np.uint8)).save(path)
    count, growth = peak_growth("tex", path)
    assert count == 2048 * 1024
    # What must exist at once: the decode (3 B) and its array (3 B), the mip chain (1 B), the atlas's
    # row-major texels (4 B) and 4x4-blocked uint32s (5.3 B) with one level's temporaries (~8 B): ~24 B.
    # The float64 mip builder of before needed ~51 B a texel; 32 B separates the two.
    assert growth < 32 * count, growth / count


@pytest.mark.skipif(sys.platform == "win32", reason="resource.getrusage is POSIX")
def test_obj_with_one_huge_face_peaks_at_a_bounded_cost_per_triangle(tmp_path):
    path = tmp_path / "fan.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf " + " ".join(["1", "2", "3"] * 100_000) + "\n")
    count, growth = peak_growth("obj", path)
    assert count == 300_000 - 2
    # The Mesh itself holds 76 B a triangle (indices 12, uvs 24, normals 36, part 4); parsing adds the
    # flat corner arrays (40 B) and np.unique's sort (~100 B): ~220 B.  Lists of tuples cost ~580 B.
    assert growth < 350 * count, growth / count


@pytest.mark.skipif(sys.platform == "win32", reason="resource.getrusage is POSIX")
def test_obj_peak_memory_is_a_small_multiple_of_the_file(tmp_path):
    rows = [f"v {i % 100} 0 {i // 100}" for i in range(60_000)]
    rows += [f"f {i + 1} {i + 2} {i + 3}" for i in range(59_997)]
    path = tmp_path / "strip.obj"
    path.write_text("\n".join(rows) + "\n")
    count, growth = peak_growth("obj", path)
    assert count == 59_997
    # Measured 12.6x the file at 300k triangles (31x before: Python lists of tuples); 20x is the bound.
    assert growth < 20 * path.stat().st_size, growth / path.stat().st_size


def test_too_many_triangles_is_an_error_before_they_cost_memory(tmp_path):
    path = tmp_path / "fan.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf " + " ".join(["1", "2", "3"] * 100) + "\n")
    with pytest.raises(ModelFormatError, match="more than 100 triangles.*max_triangles"):
        load_obj(path, max_triangles=100)


# ------------------------------------------------------------------ paths a model names


@pytest.fixture
def outside_image(tmp_path) -> Path:
    """A real image outside the model's folder (``tmp/outside.png``); the model lives in ``tmp/a/b``."""
    Image.new("RGB", (4, 4), (0, 255, 0)).save(tmp_path / "outside.png")
    (tmp_path / "a" / "b").mkdir(parents=True)
    return tmp_path / "outside.png"


@pytest.mark.parametrize("name", ["..\\..\\outside.png", "../../outside.png", "{absolute}", "..\\../a/../outside.png"])
def test_a_texture_outside_the_model_folder_is_refused_and_not_opened(outside_image, name, monkeypatch):
    model = ms3d_naming_texture(outside_image.parent / "a" / "b", name.format(absolute=outside_image))
    opened = []
    real_open = os.open
    monkeypatch.setattr(os, "open", lambda path, *a, **k: (opened.append(os.fspath(path)), real_open(path, *a, **k))[1])
    with pytest.warns(ReferencePathWarning, match="outside.png"):
        mesh = load_model(model)
    assert mesh.materials[0].texture_missing
    assert not [path for path in opened if path.endswith("outside.png")]


def test_an_asset_path_lets_the_same_texture_in(outside_image):
    model = ms3d_naming_texture(outside_image.parent / "a" / "b", "../../outside.png")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ReferencePathWarning)
        mesh = load_model(model, asset_paths=[outside_image.parent])
    assert not mesh.materials[0].texture_missing
    assert tuple(mesh.materials[0].texture[0, 0]) == (0, 255, 0)


@posix_only
def test_a_symlink_out_of_the_folder_is_refused(outside_image):
    folder = outside_image.parent / "a" / "b"
    (folder / "tex.png").symlink_to(outside_image)
    with pytest.warns(ReferencePathWarning, match="tex.png"):
        assert resolve_reference(folder / "model.ms3d", "tex.png") is None
    # a symlink that stays inside is fine
    Image.new("RGB", (2, 2)).save(folder / "real.png")
    (folder / "alias.png").symlink_to(folder / "real.png")
    assert resolve_reference(folder / "model.ms3d", "alias.png") == folder / "alias.png"


def test_system_files_are_never_opened_as_textures(tmp_path, monkeypatch):
    opened = []
    real_open = os.open
    monkeypatch.setattr(os, "open", lambda path, *a, **k: (opened.append(os.fspath(path)), real_open(path, *a, **k))[1])
    for name in ("/etc/passwd", "/etc/shadow", "/proc/self/environ", "C:\\Windows\\win.ini"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            assert resolve_reference(tmp_path / "m.ms3d", name) is None
    assert opened == []


def test_mtllib_and_map_kd_follow_the_same_rule(outside_image):
    folder = outside_image.parent / "a" / "b"
    (outside_image.parent / "evil.mtl").write_text("newmtl m\nmap_Kd outside.png\n")
    (folder / "m.obj").write_text(f"mtllib ../../evil.mtl {outside_image.parent / 'evil.mtl'}\n"
                                  "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n")
    (folder / "inside.mtl").write_text("newmtl m\nmap_Kd ../../outside.png\n")
    (folder / "n.obj").write_text("mtllib inside.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_obj(folder / "m.obj")
    refusals = [str(w.message) for w in caught if w.category is ReferencePathWarning]
    assert len(refusals) == 2 and all("evil.mtl" in text and "refused, not opened" in text for text in refusals)
    with pytest.warns(ReferencePathWarning, match="outside.png"):
        mesh = load_obj(folder / "n.obj")
    assert mesh.materials[0].texture_missing
    # named by --asset-path, the MTL's texture resolves relative to the MTL
    with warnings.catch_warnings():
        warnings.simplefilter("error", ReferencePathWarning)
        allowed = load_obj(folder / "n.obj", asset_paths=[outside_image.parent])
    assert not allowed.materials[0].texture_missing


# ------------------------------------------------------------------ animations, frame by frame


class CountingFrames:
    """A sequence of moving frames that counts how many of them are alive at once."""

    def __init__(self, count: int):
        import weakref

        self.count, self.alive, self.most, self._weakref = count, 0, 0, weakref

    def __len__(self):
        return self.count

    def __getitem__(self, index):
        if not 0 <= index < self.count:
            raise IndexError(index)
        frame = np.zeros((48, 64, 3), np.uint8)
        frame[:, :, 2] = 40
        frame[10:20, index % 60:index % 60 + 4] = (255, 200, 0)
        if index == 5:
            frame[:] = self[4]  # a still frame: merged into the one before
        self.alive += 1
        self.most = max(self.most, self.alive)
        self._weakref.finalize(frame, self._gone)
        return frame

    def _gone(self):
        self.alive -= 1


@pytest.mark.parametrize("suffix", ["gif", "apng"])
def test_animations_are_written_frame_by_frame_and_read_back(tmp_path, suffix):
    from PIL import ImageSequence

    from tweenlab.animation_files import read_animation, write_animation

    frames = CountingFrames(120)
    stored = write_animation(frames, tmp_path / f"a.{suffix}", 50)
    # the palette looks at up to four frames together; after that, one frame and the one before it
    assert frames.most <= 6, frames.most
    assert stored == 119 and read_animation(tmp_path / f"a.{suffix}") == (119, [50] * 4 + [100] + [50] * 114)
    with Image.open(tmp_path / f"a.{suffix}") as animation:
        shown = [np.asarray(frame.convert("RGB")) for frame in ImageSequence.Iterator(animation)]
    expected = [frames[index] for index in range(120) if index != 5]
    # APNG is exact; GIF's palette holds these three colours exactly as well
    assert all(np.array_equal(got, want) for got, want in zip(shown, expected))
