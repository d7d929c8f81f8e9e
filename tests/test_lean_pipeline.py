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


class _PassNames(numba.core.event.Listener):
    """Records the names of the passes whose events it hears."""

    def __init__(self):
        self.names = []

    def on_start(self, event):
        self.names.append(event.data["name"])

    def on_end(self, event):
        pass


def test_the_passes_run_without_numbas_debugging_unless_someone_listens(monkeypatch):
    """The lean pass manager sends no event for its passes (numba's sends one around each); with a listener for
    them, as ``NUMBA_CHROME_TRACE`` registers, numba's own runner runs them and the listener hears every one."""
    from numba.core import event

    def quiet(values):
        return values[0] + 1.0

    def told(values):
        return values[0] + 1.5

    def heard(values):
        return values[0] + 2.0

    sent = []
    trigger = event.trigger_event

    def recording_trigger(kind, data=None):
        sent.append((kind, (data or {}).get("name", "") if isinstance(data, dict) else ""))
        return trigger(kind, data)

    monkeypatch.setattr(event, "trigger_event", recording_trigger)
    assert numba.njit(pipeline_class=LeanCompiler)(quiet)(np.ones(2)) == 2.0
    assert numba.njit(told)(np.ones(2)) == 2.5  # numba's own compiler, for comparison
    assert not [name for kind, name in sent if kind == lean_pipeline.PASS_EVENT and "quiet]" in name]
    assert len([name for kind, name in sent if kind == lean_pipeline.PASS_EVENT and "told]" in name]) >= 25
    listener = _PassNames()
    event.register(lean_pipeline.PASS_EVENT, listener)
    try:
        assert numba.njit(pipeline_class=LeanCompiler)(heard)(np.ones(2)) == 3.0
    finally:
        event.unregister(lean_pipeline.PASS_EVENT, listener)
    names = [name for name in listener.names if "heard]" in name]
    assert any(name.startswith("tweenlab_nopython_type_inference_remembering") for name in names)
    assert len(names) >= 25  # every pass of the pipeline


def test_the_lean_pass_manager_asks_for_numbas_runner_where_debugging_is_wanted(monkeypatch):
    from numba.core import event

    manager = lean_pipeline.LeanPassManager("test")
    manager.passes = [(lean_pipeline.NopythonTypeInferenceRemembering, "typing")]
    manager.finalize()
    assert not manager.wants_numbas_runner()
    manager._print_after = ["tweenlab_nopython_type_inference_remembering"]  # as NUMBA_DEBUG_PRINT_AFTER asks
    assert manager.wants_numbas_runner()
    manager._print_after = []
    listener = _PassNames()
    event.register(lean_pipeline.PASS_EVENT, listener)
    try:
        assert manager.wants_numbas_runner()
    finally:
        event.unregister(lean_pipeline.PASS_EVENT, listener)
    monkeypatch.delattr(event, "_registered")  # another numba, whose listeners we cannot see: its runner
    assert manager.wants_numbas_runner()


def test_an_error_in_a_pass_still_names_the_pass():
    """numba's context for errors stays: a typing error says during which pass it happened."""

    def wrong(values):
        return values + "text"

    with pytest.raises(numba.core.errors.TypingError, match="During: Pass tweenlab_nopython_type_inference"):
        numba.njit(pipeline_class=LeanCompiler)(wrong)(np.ones(2))
