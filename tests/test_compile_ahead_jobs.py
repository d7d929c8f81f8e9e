"""tweenlab.compile_ahead's plan, with a renderer that compiles nothing: which jobs the helper gets, who takes each shared
job, the tile kernel taken only once what it links is cached, and no collections while compiling, what was compiled kept
frozen after."""
from __future__ import annotations

import numba
import pytest

from tweenlab import compile_ahead


class _RecordingRenderer:
    """Stands in for ``_tiny_renderer()``: records what would compile, compiles nothing."""

    def __init__(self, record):
        self.record = record

    def compile_tile_pass(self, name):
        self.record.append(name)

    def compile_tile_driver(self):
        self.record.append("tile kernel")

    def compile_front_end_kernel(self, name):
        self.record.append(name)


#: What the helper's tile-kernel jobs compile, by name.
VISIBILITY_STAGES = {"primitive_corners", "pixel_bbox", "triangle_setup", "span_coverage", "depth_test_span"}
SHADING_STAGES = {"primitive_corners", "level_geometry", "bilinear_span"}
#: What this process compiles first, before it takes the shared jobs.
HERE = ["clear_tile", "store_depth", "shading_pass"]
#: The shared jobs of a cold cache, in the order both processes go through them.
SHARED = ["binning", "projection", "tile-kernel", "visibility-pass", "triangle-setup"]
#: What this process compiles for each shared job, by the job's name.
COMPILED_FOR = {"binning": "bin_chunk", "projection": "project_vertex_range", "triangle-setup": "setup_triangle_range",
                "tile-kernel": "tile kernel", "visibility-pass": "visibility_pass"}
#: The tile kernel and what it links, cached after an edit to a stage (it calls the passes by address).
TILE_DRIVER = {"raster_tile_list", "clear_tile", "store_depth"}


def _plan_compile_ahead(monkeypatch, cached, record, start_helper, jobs=("front-end",)):
    """``compile_ahead(jobs)`` with the kernels named in ``cached`` in the cache (``"front-end"``: the front end's
    three), nothing compiled (``record`` gets what would be), the helper ``start_helper(jobs, claims)``."""
    import imaging.kernel_cache

    front_end = set(compile_ahead.job_kernels("front-end"))

    def is_cached(dispatcher):
        return dispatcher.py_func.__name__ in cached or ("front-end" in cached and dispatcher in front_end)

    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)  # the logic only: nothing compiles
    monkeypatch.setattr(imaging.kernel_cache, "is_cached", is_cached)
    monkeypatch.setattr(compile_ahead, "usable_cores", lambda: 2)
    monkeypatch.setattr(compile_ahead, "_start_helper", start_helper)
    monkeypatch.setattr(compile_ahead, "_tiny_renderer", lambda: _RecordingRenderer(record))
    monkeypatch.setattr(compile_ahead, "_wait_for_line", lambda helper, line: record.append(f"wait {line}"))
    monkeypatch.setattr(compile_ahead, "_finish", lambda helper, timeout=None: record.append("finish"))
    monkeypatch.setitem(compile_ahead.HELPER_JOBS, "ssim", lambda: record.append("ssim"))
    return compile_ahead.compile_ahead(jobs)


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
@pytest.mark.parametrize("cached, helper_jobs", [
    # an edit to a shading stage: the front end for the helper while this process compiles the shading pass
    (VISIBILITY_STAGES | SHADING_STAGES | TILE_DRIVER | {"visibility_pass"}, ["binning", "projection", "triangle-setup"]),
    (VISIBILITY_STAGES | SHADING_STAGES | TILE_DRIVER | {"visibility_pass", "front-end"}, None),  # the same, the
    # front end cached: no helper for nothing
    (VISIBILITY_STAGES | SHADING_STAGES | TILE_DRIVER | {"front-end"}, ["visibility-pass"]),  # both passes to compile
    ({"shading_pass", "front-end"} | SHADING_STAGES | TILE_DRIVER, None),  # an edit to a visibility stage: its pass
    # waits for it, one process's work
    (VISIBILITY_STAGES | TILE_DRIVER | {"front-end", "visibility_pass"}, ["shading-stages"]),  # a texture stage
    (set(), ["shading-stages", "visibility-stages", *SHARED]),  # a cold cache
])
def test_the_helper_gets_only_the_jobs_with_something_to_compile(monkeypatch, cached, helper_jobs):
    """Only jobs with something to compile, the helper's first then the shared ones in their order, and no helper
    where one process has all the work (a chain of jobs each waiting for the one before)."""
    from raster import clip, rasterize

    assert {clip.project_vertex_range, rasterize.setup_triangle_range, rasterize.bin_chunk} == set(
        compile_ahead.job_kernels("front-end"))
    started, record = [], []

    def start_helper(jobs, claims):
        started.append(jobs)
        for job in jobs:  # it has begun them all: this process takes none
            assert compile_ahead.claim(claims, job)
        return object()

    assert _plan_compile_ahead(monkeypatch, cached, record, start_helper) is (helper_jobs is not None)
    assert started == ([helper_jobs] if helper_jobs else [])
    waits = ["wait visibility-stages"] if helper_jobs and "visibility-stages" in helper_jobs else []
    assert record == ([*HERE, *waits, "finish"] if helper_jobs else [])


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
@pytest.mark.parametrize("begun", range(len(SHARED) + 1))
def test_each_shared_job_is_compiled_by_the_process_that_comes_to_it_first(monkeypatch, begun):
    """The helper, done with its first jobs, has begun the first ``begun`` shared jobs when this process is done
    with the shading pass: this process takes the rest, in the same order (the visibility pass once the helper has
    said its stages are done), and leaves the helper's to it."""
    record = []

    def start_helper(jobs, claims):
        assert jobs == ["shading-stages", "visibility-stages", *SHARED]
        for job in jobs[:2 + begun]:
            assert compile_ahead.claim(claims, job)
        return object()

    assert _plan_compile_ahead(monkeypatch, set(), record, start_helper) is True
    ours = []
    for job in SHARED[begun:]:
        ours += (["wait visibility-stages"] if job == "visibility-pass" else []) + [COMPILED_FOR[job]]
    if "visibility-pass" in SHARED[:begun]:
        ours = ["wait visibility-stages", *ours]  # (it waits before it looks whether the pass is taken)
    assert record == [*HERE, *ours, "finish"]


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
def test_the_experiments_ssim_is_shared_first_and_the_helper_skips_what_this_process_took(monkeypatch, tmp_path):
    """SSIM, the longest job, is the first shared one: a helper still on its stages when this process is done with the
    shading pass leaves it and the rest to this process; the helper then skips what was taken, and the tile kernel
    while what it links is not in the cache."""
    record = []

    def start_helper(jobs, claims):
        assert jobs == ["shading-stages", "visibility-stages", "ssim", *SHARED]
        assert compile_ahead.claim(claims, "shading-stages") and compile_ahead.claim(claims, "visibility-stages")
        return object()

    assert _plan_compile_ahead(monkeypatch, set(), record, start_helper, jobs=("ssim", "front-end")) is True
    assert record == [*HERE, "ssim", "bin_chunk", "project_vertex_range", "tile kernel", "wait visibility-stages",
                      "visibility_pass", "setup_triangle_range", "finish"]

    for ready, done in ((False, ["binning", "projection"]), (True, ["binning", "tile-kernel", "projection"])):
        claims = tmp_path / f"ready {ready}"
        claims.mkdir()
        assert compile_ahead.claim(str(claims), "ssim")  # taken by this process
        said, compiled = [], []
        monkeypatch.setattr(compile_ahead, "_tile_driver_ready", lambda ready=ready: ready)
        for job in ("ssim", "binning", "tile-kernel", "projection"):
            monkeypatch.setitem(compile_ahead.HELPER_JOBS, job, lambda job=job: compiled.append(job))
        compile_ahead.run_helper_jobs(["ssim", "binning", "tile-kernel", "projection"], str(claims), said.append)
        assert said == compiled == done
        assert compile_ahead.claim(str(claims), "tile-kernel") is not ready  # this process may take it if skipped


def test_every_job_is_the_helpers_first_or_shared_and_a_group_names_shared_jobs():
    assert set(compile_ahead.TILE_KERNEL_JOBS) | set(compile_ahead.EITHER_PROCESS) == set(compile_ahead.HELPER_JOBS)
    assert not set(compile_ahead.TILE_KERNEL_JOBS) & set(compile_ahead.EITHER_PROCESS)
    assert len(set(compile_ahead.EITHER_PROCESS)) == len(compile_ahead.EITHER_PROCESS)
    assert set(compile_ahead.TILE_KERNEL_REST) <= set(compile_ahead.EITHER_PROCESS)
    for parts in compile_ahead.JOB_GROUPS.values():
        assert set(parts) <= set(compile_ahead.EITHER_PROCESS)
    with pytest.raises(ValueError, match="unknown job 'tiles'"):
        compile_ahead.job_kernels("tiles")


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
def test_the_helper_is_ready_for_the_tile_kernel_once_the_clear_and_the_store_are_cached(monkeypatch):
    import imaging.kernel_cache
    from raster import tiles

    for cached, ready in (({tiles.clear_tile, tiles.store_depth}, True), ({tiles.clear_tile}, False), (set(), False)):
        monkeypatch.setattr(imaging.kernel_cache, "is_cached", lambda dispatcher, cached=cached: dispatcher in cached)
        assert compile_ahead._tile_driver_ready() is ready


class _CollectorWatchingRenderer(_RecordingRenderer):
    """A ``_RecordingRenderer`` that records, for each compile, whether Python's collector was on."""

    def compile_tile_pass(self, name):
        import gc

        self.record.append(gc.isenabled())


def _compile_ahead_compiling_nothing(monkeypatch, renderer, start_helper=None):
    """``compile_ahead`` with its helper and its compiles stood in for (the logic only: nothing compiles)."""
    import imaging.kernel_cache

    def record_start(jobs, claims):
        if start_helper is not None:
            start_helper()
        for job in jobs:
            assert compile_ahead.claim(claims, job)
        return object()

    monkeypatch.setattr(numba.config, "DISABLE_JIT", False)
    monkeypatch.setattr(imaging.kernel_cache, "is_cached", lambda dispatcher: False)
    monkeypatch.setattr(compile_ahead, "usable_cores", lambda: 2)
    monkeypatch.setattr(compile_ahead, "_start_helper", record_start)
    monkeypatch.setattr(compile_ahead, "_tiny_renderer", lambda: renderer)
    monkeypatch.setattr(compile_ahead, "_wait_for_line", lambda helper, line: None)
    monkeypatch.setattr(compile_ahead, "_finish", lambda helper, timeout=None: None)
    return compile_ahead.compile_ahead(("front-end",))


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
@pytest.mark.parametrize("collecting_before", [True, False])
def test_no_collections_while_compiling_ahead_and_what_was_compiled_is_kept_frozen(monkeypatch, collecting_before,
                                                                                    collector_restored):
    """The collector is off from before the helper starts (a forked helper inherits that) to the end of the compiles
    here; then every object is in the permanent generation (``gc.freeze``), and the collector is on again if it was
    on before."""
    import gc

    seen = []
    (gc.enable if collecting_before else gc.disable)()
    gc.unfreeze()
    assert _compile_ahead_compiling_nothing(monkeypatch, _CollectorWatchingRenderer(seen),
                                            start_helper=lambda: seen.append(gc.isenabled()))
    assert seen == [False] * (1 + len(compile_ahead.HERE_FIRST))  # the helper's start, then each compile here
    assert gc.get_freeze_count() > 0
    assert gc.isenabled() is collecting_before


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with NUMBA_DISABLE_JIT=1 there are no kernels to cache")
def test_a_failed_compile_ahead_freezes_nothing_and_turns_the_collector_back_on(monkeypatch, collector_restored):
    """A compile that fails here (or a Ctrl-C) leaves the objects to the collector, which is on again."""
    import gc

    class FailingRenderer(_RecordingRenderer):
        def compile_tile_pass(self, name):
            raise RuntimeError("a compile that failed")

    gc.enable()
    gc.unfreeze()
    with pytest.raises(RuntimeError, match="a compile that failed"):
        _compile_ahead_compiling_nothing(monkeypatch, FailingRenderer([]))
    assert gc.get_freeze_count() == 0
    assert gc.isenabled()
