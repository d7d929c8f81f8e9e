"""The stale-cache guard: an edit to any kernel module drops raster's numba cache, and only then."""
import re
from pathlib import Path

import raster
from raster import numba_cache


def make_package(folder: Path) -> Path:
    for name in numba_cache.KERNEL_MODULES:
        (folder / name).write_text(f"# {name}\n")
    cache = folder / "__pycache__"
    cache.mkdir()
    return cache


def plant_cache(cache: Path, stem: str = "tiles") -> list[Path]:
    files = [cache / f"{stem}.raster_tile_list-373.py311.nbi", cache / f"{stem}.raster_tile_list-373.py311.1.nbc"]
    for path in files:
        path.write_bytes(b"machine code")
    return files


def test_an_edit_to_a_helper_module_drops_the_cache(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    cache = make_package(tmp_path)
    numba_cache.drop_stale_cache(tmp_path)  # first import: stamps the sources
    files = plant_cache(cache)
    assert numba_cache.drop_stale_cache(tmp_path) is False
    assert all(path.exists() for path in files)
    (tmp_path / "texture.py").write_text("# texture.py, edited\n")
    assert numba_cache.drop_stale_cache(tmp_path) is True
    assert not any(path.exists() for path in files)
    # The new stamp holds: the next import keeps the cache that numba builds from the edited sources.
    files = plant_cache(cache)
    assert numba_cache.drop_stale_cache(tmp_path) is False
    assert all(path.exists() for path in files)


def test_a_cache_folder_of_the_callers_is_left_alone(tmp_path, monkeypatch):
    cache = make_package(tmp_path)
    files = plant_cache(cache)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "elsewhere"))
    assert numba_cache.drop_stale_cache(tmp_path) is False
    assert all(path.exists() for path in files)


def test_the_fingerprint_covers_exactly_the_modules_that_define_numba_functions():
    package = Path(raster.__file__).parent
    decorators = re.compile(r"^@(njit|inner|inner_inlined|entry|entry_parallel)\b", re.M)  # numba's and imaging.compiled's
    defining = {path.name for path in package.glob("*.py") if decorators.search(path.read_text())}
    assert defining == set(numba_cache.KERNEL_MODULES)


def test_an_edit_drops_the_edited_module_and_its_dependents_only(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    cache = make_package(tmp_path)
    numba_cache.drop_stale_cache(tmp_path)
    planted = {stem: plant_cache(cache, stem) for stem in ("clip", "texture", "rasterize", "stages", "tiles")}
    (tmp_path / "stages.py").write_text("# stages.py, edited\n")
    assert numba_cache.drop_stale_cache(tmp_path) is True
    for stem, files in planted.items():
        assert all(path.exists() == (stem in ("clip", "texture", "rasterize")) for path in files), stem
    planted = {stem: plant_cache(cache, stem) for stem in ("stages", "tiles")}
    (tmp_path / "clip.py").write_text("# clip.py, edited\n")  # everything but texture.py reads clip.py
    assert numba_cache.drop_stale_cache(tmp_path) is True
    assert all(path.exists() for path in cache.glob("texture.*"))
    assert not any(cache.glob("stages.*")) and not any(cache.glob("tiles.*")) and not any(cache.glob("rasterize.*"))


def test_the_dependencies_are_the_kernel_modules_imports():
    """Each kernel module's `from .X import` of another kernel module is listed as a dependency."""
    package = Path(raster.__file__).parent
    for name, needs in numba_cache.KERNEL_DEPENDENCIES.items():
        source = (package / name).read_text()
        imported = {other for other in numba_cache.KERNEL_MODULES if f"from .{other[:-3]} import" in source}
        assert imported == set(needs), name


def test_a_change_to_how_kernels_compile_drops_every_kernel_module(tmp_path, monkeypatch):
    """raster/compiled.py (and imaging's) decide how every kernel compiles: editing one drops the whole cache."""
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    cache = make_package(tmp_path)
    (tmp_path / "compiled.py").write_text("# compiled.py\n")
    numba_cache.drop_stale_cache(tmp_path)
    planted = [plant_cache(cache, name[:-3]) for name in numba_cache.KERNEL_MODULES]
    assert numba_cache.drop_stale_cache(tmp_path) is False
    (tmp_path / "compiled.py").write_text("# compiled.py, edited\n")
    assert numba_cache.drop_stale_cache(tmp_path) is True
    assert not any(path.exists() for files in planted for path in files)
