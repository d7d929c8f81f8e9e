"""imaging.lean_pipeline: numba's passes for closures and for array expressions run where a function has one, are
skipped where it has none, and either way a function compiles to what numba's own compiler makes of it."""
from __future__ import annotations

import re

import numba
import numpy as np
import pytest

import imaging.lean_pipeline as lean_pipeline
from imaging.lean_pipeline import LeanCompiler

JIT = not numba.config.DISABLE_JIT
pytestmark = pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 nothing is compiled")


def plain(values):
    total = 0.0
    for k in range(values.shape[0]):
        total += values[k] * values[k] if values[k] > 0.0 else -values[k]
    return total


def closure(values):
    def twice(x):
        return 2.0 * x

    total = 0.0
    for k in range(values.shape[0]):
        total += twice(values[k])
    return total


def comprehension(values):
    return np.array([value * value for value in values]).sum()


def array_expression(values):
    return (values * values + 1.0).sum()


#: Each function, and what the two looks must find in it: (closure-like, array rewrite).
CASES = {plain: (False, False), closure: (True, False), comprehension: (True, True), array_expression: (False, True)}


def _recorded_looks(monkeypatch) -> dict:
    """What ``has_closure_likes`` and ``has_array_rewrites`` answer, by function name, while a test compiles."""
    seen = {"closure": {}, "rewrites": {}}
    closure_look, rewrites_look = lean_pipeline.has_closure_likes, lean_pipeline.has_array_rewrites

    def look_closures(func_ir):
        seen["closure"][func_ir.func_id.func_name] = answer = closure_look(func_ir)
        return answer

    def look_rewrites(state):
        seen["rewrites"][state.func_id.func_name] = answer = rewrites_look(state)
        return answer

    monkeypatch.setattr(lean_pipeline, "has_closure_likes", look_closures)
    monkeypatch.setattr(lean_pipeline, "has_array_rewrites", look_rewrites)
    return seen


@pytest.mark.parametrize("function", list(CASES), ids=lambda function: function.__name__)
def test_each_look_finds_what_its_pass_acts_on_and_the_numbers_are_numbas(monkeypatch, function):
    seen = _recorded_looks(monkeypatch)
    values = np.linspace(-1.5, 2.0, 11)
    lean = numba.njit(pipeline_class=LeanCompiler)(function)(values)
    assert lean == numba.njit(function)(values) == pytest.approx(function(values), rel=1e-12)
    assert (seen["closure"][function.__name__], seen["rewrites"][function.__name__]) == CASES[function]


def _llvm_without_unique_ids(dispatcher) -> str:
    """The function's LLVM code, with the per-dispatcher number numba puts in every mangled name (``B2v17``) and
    the object addresses in the names of the functions it makes for an array expression taken out."""
    return re.sub(r"B\d+v\d+|0x[0-9a-f]+", "_", dispatcher.inspect_llvm(dispatcher.signatures[0]))


@pytest.mark.parametrize("function", [plain, array_expression], ids=lambda function: function.__name__)
def test_a_function_compiles_to_the_llvm_code_numbas_own_compiler_makes(function):
    """Where a look finds nothing, skipping the pass changes nothing, and where it finds something the pass runs
    as in numba's compiler (which runs both passes on every function): the same LLVM code, instruction for
    instruction."""
    values = np.linspace(-1.5, 2.0, 11)
    lean, numbas = numba.njit(pipeline_class=LeanCompiler)(function), numba.njit(function)
    lean(values), numbas(values)
    assert _llvm_without_unique_ids(lean) == _llvm_without_unique_ids(numbas)


def test_a_rewrite_registered_by_another_library_makes_every_function_go_through_the_pass(monkeypatch):
    from numba.core.rewrites import Rewrite, rewrite_registry

    class SomeoneElsesRewrite(Rewrite):  # finds nothing to rewrite, but has to be asked
        asked = 0

        def match(self, func_ir, block, typemap, calltypes):
            SomeoneElsesRewrite.asked += 1
            return False

    seen = _recorded_looks(monkeypatch)
    monkeypatch.setitem(rewrite_registry.rewrites, "after-inference",
                        [*rewrite_registry.rewrites["after-inference"], SomeoneElsesRewrite])

    def plain_again(values):
        total = 0.0
        for k in range(values.shape[0]):
            total += values[k]
        return total

    assert numba.njit(pipeline_class=LeanCompiler)(plain_again)(np.ones(3)) == 3.0
    assert seen["rewrites"]["plain_again"] is True and SomeoneElsesRewrite.asked > 0


def test_our_kernels_compile_through_the_lean_pipeline():
    """Every kind of function of ``imaging.compiled`` but the parallel entry (numba's parfor passes, left as numba
    has them) compiles through ``LeanCompiler`` or a compiler derived from it."""
    from imaging.compiled import entry_parallel
    from raster import rasterize, stages, tiles

    for dispatcher in (rasterize.bin_chunk, rasterize.pixel_bbox, stages.interpolate, tiles.shading_pass,
                       tiles.raster_tile_list):
        assert issubclass(dispatcher._compiler.pipeline_class, LeanCompiler), dispatcher
    assert not issubclass(entry_parallel(plain)._compiler.pipeline_class, LeanCompiler)
