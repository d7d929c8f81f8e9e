"""The stale-cache guard: an edit to any kernel module drops raster's numba cache, and only then."""
from pathlib import Path

import raster
from raster import numba_cache


def make_package(folder: Path) -> Path:
    for name in numba_cache.KERNEL_MODULES:
        (folder / name).write_text(f"# {name}\n")
    cache = folder / "__pycache__"
    cache.mkdir()
    return cache


def plant_cache(cache: Path) -> list[Path]:
    files = [cache / "rasterize.raster_tiles-373.py311.nbi", cache / "rasterize.raster_tiles-373.py311.1.nbc"]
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
    defining = {path.name for path in package.glob("*.py") if "@njit" in path.read_text()}
    assert defining == set(numba_cache.KERNEL_MODULES)
