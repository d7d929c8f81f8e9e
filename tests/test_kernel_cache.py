"""numba's cache keyed on each function's fingerprint (imaging/kernel_cache.py): an edit recompiles what it
changes (in any file) and nothing else; undoing it loads; comments and moved lines recompile nothing."""
from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import pytest

from imaging import kernel_cache
from imaging.compiled import CachedDispatcher, InnerDispatcher, MaskedTailsDispatcher
from kernel_modules import kernels_by_module

REPO = Path(__file__).resolve().parents[1]
needs_jit = pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no dispatchers")

#: A kernel module: ``top`` calls ``middle`` calls ``leaf``; ``other`` calls nothing of theirs.
MODULE = '''\
"""A small kernel module."""
import numpy as np

from imaging.compiled import entry, inner, inner_inlined

SCALE = {scale}


@{leaf_kind}
def leaf(x):
    return x * {factor}


@inner
def middle(x):
    return leaf(x) + SCALE


@entry
def top(x):
    return middle(x)


@entry
def other(x):
    return np.float64(x) - 1.0
'''
NAMES = ("leaf", "middle", "top", "other")


def module_source(scale="2.0", factor="3.0", leaf_kind="inner", preamble=""):
    return preamble + MODULE.format(scale=scale, factor=factor, leaf_kind=leaf_kind)


def fingerprints(folder: Path, source: str, name: str) -> dict[str, str]:
    """Import ``source`` as module ``name`` (a file in ``folder``) and fingerprint its four functions."""
    path = folder / f"{name}.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
        return {function: kernel_cache.fingerprint(getattr(module, function)) for function in NAMES}
    finally:
        del sys.modules[name]


def changed(before: dict, after: dict) -> set[str]:
    return {name for name in NAMES if before[name] != after[name]}


@needs_jit
def test_an_edit_changes_the_fingerprints_of_the_edited_function_and_of_its_callers_only(tmp_path):
    base = fingerprints(tmp_path, module_source(), "kernels_base")
    assert fingerprints(tmp_path, module_source(), "kernels_again") == base  # the module's name is not in it
    assert changed(base, fingerprints(tmp_path, module_source(factor="4.0"), "kernels_leaf")) == {"leaf", "middle", "top"}
    assert changed(base, fingerprints(tmp_path, module_source(scale="5.0"), "kernels_scale")) == {"middle", "top"}
    inlined = fingerprints(tmp_path, module_source(leaf_kind="inner_inlined"), "kernels_inlined")
    assert changed(base, inlined) == {"leaf", "middle", "top"}  # how a function compiles is part of it


@needs_jit
def test_comments_docstrings_and_moved_lines_leave_the_fingerprints_alone(tmp_path):
    base = fingerprints(tmp_path, module_source(), "kernels_plain")
    moved = module_source(preamble="# a comment\n\n\n").replace('"""A small kernel module."""', '"""Edited."""')
    moved = moved.replace("    return x * 3.0", "    # why three\n    return x * 3.0  # three")
    assert fingerprints(tmp_path, moved, "kernels_moved") == base


@needs_jit
def test_an_intrinsic_is_fingerprinted_by_the_source_that_makes_its_code():
    """The tile kernel reads ``pass_calls.call_pass``, whose code is made by Python code at compile time: an edit to
    that module must reach the tile kernel's fingerprint, as an edit to a numba function it calls does."""
    from imaging import pass_calls

    described = kernel_cache._describe(pass_calls.call_pass, set())
    assert described.startswith(b"intrinsic _call_pass_numba ")
    assert described.endswith(Path(pass_calls.__file__).read_bytes())


@needs_jit
def test_the_passes_run_in_place_of_numbas_are_part_of_how_a_kernel_is_compiled():
    """The lean pipeline's type inference (``imaging/remembered_typing.py``) types every kernel: an edit to it must
    reach every fingerprint, as an edit to ``imaging/compiled.py`` or to the pipeline's own module does."""
    from imaging import compiled, lean_pipeline, remembered_typing
    from raster import stages, tiles

    for dispatcher in (tiles.shading_pass, tiles.raster_tile_list, stages.interpolate):
        sources = kernel_cache._compile_setting_sources(type(dispatcher), dispatcher._compiler.pipeline_class)
        for module in (remembered_typing, lean_pipeline, compiled):
            assert Path(module.__file__).read_bytes() in sources, (dispatcher, module.__name__)


@needs_jit
def test_every_numba_function_of_raster_and_imaging_is_cached_under_its_fingerprint():
    for package in ("raster", "imaging"):
        kernels = [kernel for found in kernels_by_module(package).values() for kernel in found]
        assert kernels, package
        assert all(isinstance(kernel, kernel_cache.FingerprintCaching) for kernel in kernels), package
        assert all(kernel._tweenlab_caching for kernel in kernels), package
    assert issubclass(InnerDispatcher, CachedDispatcher) and issubclass(MaskedTailsDispatcher, CachedDispatcher)


RUN = textwrap.dedent("""
    import importlib.util, json, sys
    sys.path.insert(0, {repo!r})
    spec = importlib.util.spec_from_file_location("kernels", {path!r})
    module = sys.modules["kernels"] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    from imaging.kernel_cache import fingerprint, kernels_to_compile
    pending = [kernel.py_func.__name__ for kernel in kernels_to_compile([module.top, module.other])]
    assert module.top(1.0) == {expected!r} and module.other(1.0) == 0.0
    stats = {{name: [sum(getattr(module, name).stats.cache_hits.values()),
                     sum(getattr(module, name).stats.cache_misses.values())] for name in {names!r}}}
    print(json.dumps(dict(stats=stats, top=fingerprint(module.top), pending=pending)))
""")


def run(folder: Path, cache: Path, source: str, expected: float) -> dict:
    """Import the module in a new process (numba's cache in ``cache``), call ``top`` and ``other``: the
    cache hits and misses of each function, ``top``'s fingerprint there, and what ``kernels_to_compile``
    said before the calls would compile (``pending``, callers first)."""
    path = folder / "kernels.py"
    path.write_text(source)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    script = RUN.format(repo=str(REPO), path=str(path), expected=expected, names=NAMES)
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


def compiled(run_result: dict) -> set[str]:
    """The functions that compiled in the run, which are those ``kernels_to_compile`` named before it."""
    names = {name for name, (_, misses) in run_result["stats"].items() if misses}
    assert set(run_result["pending"]) == names and len(run_result["pending"]) == len(names)
    return names


@needs_jit
def test_an_edit_recompiles_what_it_changes_and_undoing_it_loads(tmp_path):
    cache = tmp_path / "cache"
    first = run(tmp_path, cache, module_source(), 1.0 * 3.0 + 2.0)
    assert compiled(first) == set(NAMES)
    again = run(tmp_path, cache, module_source(), 5.0)
    assert compiled(again) == set()
    assert again["stats"]["top"][0] == 1 and again["stats"]["other"][0] == 1  # loaded, not compiled
    assert again["top"] == first["top"]  # the same fingerprint in another process
    edited = run(tmp_path, cache, module_source(factor="4.0"), 6.0)
    assert compiled(edited) == {"leaf", "middle", "top"}  # not `other`, of the same file
    undone = run(tmp_path, cache, module_source(), 5.0)
    assert compiled(undone) == set() and undone["stats"]["top"][0] == 1
    moved = run(tmp_path, cache, module_source(preamble="# moved down\n\n"), 5.0)
    assert compiled(moved) == set()


def plant_versions(folder: Path, stem: str, count: int) -> list[Path]:
    """``count`` versions of one function's cache files, the first the oldest."""
    indexes = []
    for number in range(count):
        index = folder / f"{stem}-{number:016x}.py311.nbi"
        for path in (index, folder / f"{stem}-{number:016x}.py311.1.nbc"):
            path.write_bytes(b"cache")
            os.utime(path, (1_000_000 + number, 1_000_000 + number))
        indexes.append(index)
    return indexes


def test_old_versions_and_numba_named_files_are_dropped_beyond_the_newest_ones(tmp_path):
    indexes = plant_versions(tmp_path, "kernels.leaf", kernel_cache.KEEP_VERSIONS + 2)
    neighbours = plant_versions(tmp_path, "kernels.leaf_two", 1)  # another function, whose name starts alike
    numba_named = [tmp_path / "kernels.leaf-33.py311.nbi", tmp_path / "kernels.leaf-33.py311.1.nbc"]  # numba's own
    neighbours += [tmp_path / "kernels.leaf_two-40.py311.nbi"]
    for path in numba_named + neighbours[-1:]:
        path.write_bytes(b"cache")  # the newest files of all: numba's names go whatever their age
    cache = object.__new__(kernel_cache.FingerprintCache)
    cache._cache_path, cache._name_stem = str(tmp_path), "kernels.leaf"
    cache.drop_old_versions()
    kept = sorted(path.name for path in tmp_path.glob("kernels.leaf-*.nbi"))
    assert kept == sorted(path.name for path in indexes[2:])
    assert len(list(tmp_path.glob("kernels.leaf-*.nbc"))) == kernel_cache.KEEP_VERSIONS
    assert not any(path.exists() for path in numba_named)
    assert all(path.exists() for path in neighbours)


@needs_jit
def test_an_edit_to_one_stage_of_the_rasterizer_reaches_its_callers_only():
    """docs/raster.md's example: an edit to stages.interpolate changes the fingerprints of the functions
    that call it, directly or not (so they recompile), and of no other raster function (so they load)."""
    from raster import stages

    kernels = {f"{kernel.py_func.__module__}.{kernel.py_func.__name__}": kernel
               for found in kernels_by_module("raster").values() for kernel in found}
    memos = {name: kernel.__dict__.pop("_tweenlab_fingerprint", None) for name, kernel in kernels.items()}
    try:
        before = {name: kernel_cache.fingerprint(kernel) for name, kernel in kernels.items()}
        for kernel in kernels.values():
            del kernel._tweenlab_fingerprint
        stages.interpolate._tweenlab_fingerprint = "an edited interpolate"
        after = {name: kernel_cache.fingerprint(kernel) for name, kernel in kernels.items()}
    finally:
        for name, kernel in kernels.items():
            kernel.__dict__.pop("_tweenlab_fingerprint", None)
            if memos[name] is not None:
                kernel._tweenlab_fingerprint = memos[name]
    assert {name for name in kernels if before[name] != after[name]} == {
        "raster.stages.interpolate", "raster.stages.interpolate_span", "raster.stages.shade_intensity",
        "raster.tiles.shade_span", "raster.tiles.shading_pass"}  # (the tile kernel calls the passes by address)


FINGERPRINTS = textwrap.dedent("""
    import json, sys
    sys.path.insert(0, {repo!r})
    sys.path.insert(0, {tests!r})
    from imaging.kernel_cache import fingerprint
    from kernel_modules import kernels_by_module
    print(json.dumps({{f"{{kernel.py_func.__module__}}.{{kernel.py_func.__name__}}": fingerprint(kernel)
                      for package in ("raster", "imaging") for found in kernels_by_module(package).values()
                      for kernel in found}}))
""")


@needs_jit
def test_every_kernels_fingerprint_is_the_same_in_every_process():
    """What a fingerprint reads has no per-process part (an address, a hash seed): else a process would never
    load what another compiled (compile_ahead's helper, the next command)."""
    script = FINGERPRINTS.format(repo=str(REPO), tests=str(Path(__file__).parent))
    runs = []
    for seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=300)
        assert result.returncode == 0, result.stderr
        runs.append(json.loads(result.stdout.strip().splitlines()[-1]))
    assert len(runs[0]) > 60 and runs[0] == runs[1]
    here = {f"{kernel.py_func.__module__}.{kernel.py_func.__name__}": kernel_cache.fingerprint(kernel)
            for package in ("raster", "imaging") for found in kernels_by_module(package).values() for kernel in found}
    assert here == runs[0]
