"""imaging.compiled: an @inner function refuses a call from Python (it would crash the interpreter) and runs
through callable_from_python; how each kind of function compiles (masked tails, no loop strength reduction, no
collections, driver, link-only and unoptimised libraries). Its threads (run_parts, run_chunks) are tested in
test_compiled_threads.py."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

import imaging._passes as passes
from imaging.compiled import (InnerDispatcher, InnerFunctionCalledFromPython, callable_from_python, python_callables,
                              run_parts)

JIT = not numba.config.DISABLE_JIT


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 an @inner function is the plain Python function")
def test_an_inner_function_called_from_python_is_refused_naming_it():
    values, out = np.array([0.4, 0.6]), np.zeros(2)
    assert isinstance(passes._write_line, InnerDispatcher)
    with pytest.raises(InnerFunctionCalledFromPython, match=r"imaging\._passes\._write_line .*callable_from_python"):
        passes._write_line(values, out, 0.5, 0.0, 255.0)
    assert isinstance(InnerFunctionCalledFromPython("x"), TypeError)  # a programming error, not bad input
    assert not out.any()


def test_callable_from_python_runs_the_inner_function():
    values = np.array([-3.0, 0.49, 0.5, 254.5, 300.0])
    rounded = np.zeros(5)
    callable_from_python(passes._write_line)(values, rounded, 0.5, 0.0, 255.0)  # an integer target: round, clip
    assert rounded.tolist() == np.clip(np.floor(values + 0.5), 0, 255).tolist()
    copied = np.zeros(5)
    python_callables(passes)._write_line(values, copied, 0.5, 0.0, 0.0)  # high = 0: a float target, copied
    assert copied.tolist() == values.tolist()
    assert python_callables(passes).run_parts is run_parts  # other names stay as they are


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 an @inner function is the plain Python function")
def test_an_inlined_inner_function_is_an_inner_one_that_llvm_always_inlines():
    import raster.texture as texture

    taps = texture.bilinear_taps
    assert isinstance(taps, InnerDispatcher) and taps.targetoptions.get("forceinline") is True
    assert not texture.sample_bilinear.targetoptions.get("forceinline")
    with pytest.raises(InnerFunctionCalledFromPython, match="bilinear_taps"):
        taps((0, 4, 4, 1), 0.5, 0.5, 0)


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 the decorators return the plain Python functions")
def test_raster_kernels_compile_with_masked_loop_tails_and_imaging_kernels_without():
    """Every numba function of raster's kernel modules but gltf_pose's is a masked-tails dispatcher
    (raster/compiled.py); imaging's are not (its long loops are faster with scalar tails)."""
    from imaging.compiled import MaskedTailsDispatcher
    from kernel_modules import kernels_by_module

    raster_kernels = kernels_by_module("raster")
    assert {"raster.tiles", "raster.stages", "raster.texture", "raster.gltf_pose"} <= set(raster_kernels)
    for name, kernels in raster_kernels.items():
        masked = {isinstance(kernel, MaskedTailsDispatcher) for kernel in kernels}
        assert masked == {name != "raster.gltf_pose"}, name
    imaging_kernels = kernels_by_module("imaging")
    assert "imaging._passes" in imaging_kernels
    assert not any(isinstance(kernel, MaskedTailsDispatcher) for kernels in imaging_kernels.values() for kernel in kernels)


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 the decorators return the plain Python functions")
def test_raster_entries_but_the_allocating_one_compile_without_numbas_runtime(monkeypatch, tmp_path):
    """raster's entries write into the arrays they are given and compile without numba's runtime
    (``entry_in_place_masked``), the polygon clipper, which allocates its scratch, with it; an in-place entry that
    allocates does not compile, and the same function as an allocating entry does."""
    import imaging.compiled as compiled
    from kernel_modules import kernels_by_module

    entries = [kernel for kernels in kernels_by_module("raster").values() for kernel in kernels
               if not isinstance(kernel, InnerDispatcher) and kernel.py_func.__module__ != "raster.gltf_pose"]
    runtime = {kernel.py_func.__name__: kernel.targetoptions.get("_nrt", True) for kernel in entries}
    assert runtime.pop("clip_triangles") is True
    assert {"project_vertex_range", "setup_triangle_range", "bin_chunk", "raster_tile_list"} <= set(runtime)
    assert set(runtime.values()) == {False}, runtime

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))  # a fresh cache: this process compiles

    def squares(count):
        values = np.zeros(count)
        for k in range(count):
            values[k] = k * k
        return values.sum()

    with pytest.raises(numba.core.errors.TypingError, match="zeros"):
        compiled.entry_in_place_masked(squares)(4)
    assert compiled.entry_masked(squares)(4) == 14.0


@pytest.mark.parametrize("cpu_name, has_avx512, masked", [
    ("znver3", False, False), ("znver2", False, False), ("znver1", False, False), ("bdver4", False, False),
    ("btver2", False, False), ("znver4", True, True), ("znver5", True, True),
    ("skylake", False, True), ("haswell", False, True), ("alderlake", False, True), ("skylake-avx512", True, True),
    ("generic", False, True),
])
def test_masked_tails_are_used_where_masked_stores_are_fast(cpu_name, has_avx512, masked):
    from imaging.compiled import masked_tails_pay_off

    assert masked_tails_pay_off(cpu_name, has_avx512) is masked


def test_the_tails_follow_the_cpu_numba_compiles_for(monkeypatch):
    import imaging.compiled as compiled

    try:
        for name, features, masked in [("znver3", "+avx2,+fma", False), ("skylake", "+avx2", True),
                                       ("znver4", "+avx2,+avx512f", True), ("znver3", "", False)]:
            monkeypatch.setattr(numba.config, "CPU_NAME", name)
            monkeypatch.setattr(numba.config, "CPU_FEATURES", features)
            compiled.masked_tails_here.cache_clear()
            assert compiled.masked_tails_here() is masked, (name, features)
    finally:
        compiled.masked_tails_here.cache_clear()  # (the next compile asks about this machine again)


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 nothing compiles")
@pytest.mark.parametrize("masked_here", [True, False])
def test_a_masked_tails_function_compiles_inside_the_setting_and_gives_the_plain_numbers(monkeypatch, masked_here):
    """The compile runs inside ``masked_loop_tails`` (the LLVM setting on where masked tails pay off, then back
    to the default), and a short loop compiled so gives the same values as the plain decorator's, whether the
    CPU takes masked tails or not."""
    import contextlib

    import imaging.compiled as compiled

    monkeypatch.setattr(compiled, "masked_tails_here", lambda: masked_here)
    calls = []
    real = compiled.masked_loop_tails

    @contextlib.contextmanager
    def recorded():
        calls.append("on")
        with real():
            yield
        calls.append("off")

    monkeypatch.setattr(compiled, "masked_loop_tails", recorded)

    def scaled_sum(values, count, out):
        total = 0.0
        for k in range(count):
            out[k] = values[k] * 0.5 + 1.0
            total += out[k]
        return total + 0.0 * masked_here  # (reads the case's value: each case has a fingerprint of its own)

    masked = compiled.entry_masked(scaled_sum)
    plain = numba.njit(error_model="numpy")(scaled_sum)
    values = np.linspace(-3.0, 7.0, 11)
    for count in (0, 1, 3, 7, 11):
        got, expected = np.full(11, np.nan), np.full(11, np.nan)
        assert masked(values, count, got) == plain(values, count, expected)
        np.testing.assert_array_equal(got, expected)  # nothing written past count either
    assert calls == ["on", "off"]  # one compile, inside the setting


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 nothing compiles")
def test_a_masked_tails_function_makes_its_machine_code_without_loop_strength_reduction(monkeypatch, tmp_path):
    """LLVM's loop strength reduction is off while a ``*_masked`` entry compiles, and stays off for its own machine
    code, made after the inner function it calls has compiled inside it (the setting is re-entrant: checked by
    mutation, an inner compile's end turned it back on before); back on after the entry, for any other compile.
    The same numbers as the plain decorator's."""
    import llvmlite.binding as llvm
    from numba.core.codegen import CPUCodeLibrary

    import imaging.compiled as compiled

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))  # a fresh cache: this process compiles
    settings, machine_code = [], []
    real_set_option, real_emit = llvm.set_option, CPUCodeLibrary._finalize_final_module

    def recording_set_option(name, option):
        if "lsr" in option:
            settings.append(option)
        real_set_option(name, option)

    def recording_emit(library):
        machine_code.append((library.name, settings[-1] if settings else None))
        return real_emit(library)

    monkeypatch.setattr(llvm, "set_option", recording_set_option)
    monkeypatch.setattr(CPUCodeLibrary, "_finalize_final_module", recording_emit)

    def quarter(value):
        return value * 0.25

    def summing_steps(step):
        def running_sum(values, out):
            total = 0.0
            for k in range(values.shape[0]):
                total += step(values[k])
                out[k] = total
            return total

        return running_sum

    entry = compiled.entry_masked(summing_steps(compiled.inner_masked(quarter)))
    plain = numba.njit(summing_steps(numba.njit(quarter)))
    values, got, expected = np.linspace(-2.0, 5.0, 13), np.zeros(13), np.zeros(13)
    total = entry(values, got)
    ours, machine_code[:] = list(machine_code), []
    assert total == plain(values, expected)
    np.testing.assert_array_equal(got, expected)
    assert settings == [compiled.NO_LSR, compiled.LSR]  # once on for the entry and what it calls, then the default
    assert ours and {setting for _name, setting in ours} == {compiled.NO_LSR}, ours
    assert machine_code and {setting for _name, setting in machine_code} == {compiled.LSR}  # the plain njit's after


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 nothing compiles")
@pytest.mark.parametrize("enabled_before", [True, False])
def test_a_compile_runs_without_garbage_collections_and_leaves_the_collector_as_it_was(monkeypatch, tmp_path,
                                                                                        enabled_before):
    """No collection starts while an entry and the inner function it calls compile (numba's compile events:
    with the collector on there were dozens, checked by mutation), and afterwards the collector is on or off
    as it was before.  (With it on, the compile's garbage goes in the first collection after.)"""
    import gc

    from numba.core import event

    import imaging.compiled as compiled

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))  # a fresh cache: this process compiles

    def offset(values, k):
        return values[k] * 3.0 + 0.5

    total = compiled.entry(summing(compiled.inner(offset)))
    compiling, started = [], []

    class Compiling(event.Listener):
        def on_start(self, event_):
            compiling.append(event_.data["dispatcher"])

        def on_end(self, event_):
            compiling.pop()

    def count(phase, info):
        if phase == "start" and compiling:
            started.append(info["generation"])

    values = np.arange(4.0)
    signature = (numba.typeof(values),)
    was_enabled = gc.isenabled()
    (gc.enable if enabled_before else gc.disable)()
    gc.callbacks.append(count)
    try:
        with event.install_listener("numba:compile", Compiling()):
            total.compile(signature)
        assert started == []
        assert gc.isenabled() == enabled_before
    finally:
        gc.callbacks.remove(count)
        (gc.enable if was_enabled else gc.disable)()
    assert total(values) == 3.0 * 6.0 + 4 * 0.5


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 nothing compiles")
def test_a_driver_compiles_into_a_driver_library_and_gives_the_plain_numbers(monkeypatch, tmp_path):
    """``entry_driver_masked`` compiles through ``DriverCompiler`` into a ``CheapFinalModule`` library (LLVM's cheap module
    passes, not the full ones again over the code it links); the numbers are those of a plain njit function, also
    when numba's pass-manager method is missing (the fallback to numba's own optimisation)."""
    import imaging.compiled as compiled
    from imaging.final_module import CheapFinalModule as DriverLibrary

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))  # a fresh cache: this process compiles
    optimised = []
    real = DriverLibrary._optimize_final_module

    def recorded(library):
        optimised.append(library.name)
        real(library)

    monkeypatch.setattr(DriverLibrary, "_optimize_final_module", recorded)

    def halve(values, k):
        return values[k] * 0.5

    halve_inner = compiled.inner_masked(halve)

    def drive(values, out):
        for k in range(values.shape[0]):
            out[k] = halve_inner(values, k) + 1.0

    def drive_plain(values, out):
        for k in range(values.shape[0]):
            out[k] = values[k] * 0.5 + 1.0

    values, expected = np.linspace(-2.0, 5.0, 9), np.zeros(9)
    numba.njit(error_model="numpy")(drive_plain)(values, expected)
    driver = compiled.entry_driver_masked(drive)
    got = np.zeros(9)
    driver(values, got)
    np.testing.assert_array_equal(got, expected)
    assert [name.rsplit(".", 1)[-1] for name in optimised] == ["drive"]
    assert all(isinstance(result.library, DriverLibrary) for result in driver.overloads.values())

    codegen = type(next(iter(driver.overloads.values())).library._codegen)
    real_passes, calls = codegen._module_pass_manager, []

    def older_numba_once(self, **kwargs):  # the first call (the driver's) fails as on a numba with other internals
        calls.append(kwargs.get("cost"))
        if len(calls) == 1:
            raise TypeError("cannot unpack non-iterable PassManager object")
        return real_passes(self, **kwargs)

    def drive_more(values, out):  # another function: compiled, not loaded from the cache
        for k in range(values.shape[0]):
            out[k] = halve_inner(values, k) + 2.0

    monkeypatch.setattr(codegen, "_module_pass_manager", older_numba_once)
    monkeypatch.setattr(DriverLibrary, "_optimize_final_module", real)
    again = np.zeros(9)
    compiled.entry_driver_masked(drive_more)(values, again)
    np.testing.assert_array_equal(again, expected + 1.0)
    assert calls[:3] == ["cheap", "cheap", None]  # ours failed, then numba's own: cheap and full


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 there are no dispatchers")
def test_the_tile_kernel_is_a_driver_and_inlined_functions_are_optimised_where_inlined():
    from imaging.final_module import DriverCompiler, InlinedCompiler
    from raster import texture, tiles

    assert tiles.raster_tile_list._compiler.pipeline_class is DriverCompiler
    for inlined in (tiles.shade_span, texture.bilinear_taps):
        assert inlined._compiler.pipeline_class is InlinedCompiler
    for optimised in (tiles.shading_pass, tiles.visibility_pass, texture.sample_bilinear):  # the per-pixel work
        assert optimised._compiler.pipeline_class not in (DriverCompiler, InlinedCompiler)


def summing(stage):
    """A plain function summing ``stage(values, k)`` over ``values``: to compile as a function that calls ``stage``."""
    def total(values):
        sum_ = 0.0
        for k in range(values.shape[0]):
            sum_ += stage(values, k)
        return sum_

    return total


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 nothing compiles")
def test_an_inlined_function_compiles_into_an_unoptimised_module_and_gives_the_plain_numbers(monkeypatch, tmp_path):
    """An ``@inner_inlined`` function's own module gets no LLVM module passes (its code is optimised in its
    caller's); the caller's numbers are those of a plain njit function."""
    import imaging.compiled as compiled
    from imaging.final_module import UnoptimisedFinalModule

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))  # a fresh cache: this process compiles

    def scale(values, k):
        return values[k] * 0.25 - 1.0

    scale_inlined = compiled.inner_inlined_masked(scale)
    total = summing(scale_inlined)

    def total_plain(values):
        sum_ = 0.0
        for k in range(values.shape[0]):
            sum_ += values[k] * 0.25 - 1.0
        return sum_

    values = np.linspace(-3.0, 4.0, 13)
    assert compiled.entry_masked(total)(values) == numba.njit(error_model="numpy")(total_plain)(values)
    assert all(isinstance(result.library, UnoptimisedFinalModule) for result in scale_inlined.overloads.values())
    assert scale_inlined.overloads  # it was compiled (for its caller's typing), into such a library


#: A kernel module for the test below: ``total`` (an entry) sums ``double`` (an inner function) over an array.
LINKED_MODULE = """
from imaging.compiled import entry, inner


@inner
def double(values, k):
    return values[k] * 2.0


@entry
def total(values):
    sum_ = {start}
    for k in range(values.shape[0]):
        sum_ += double(values, k)
    return sum_
"""

LINKED_RUN = """
import importlib.util, json, sys
import numpy as np
sys.path.insert(0, {repo!r})
spec = importlib.util.spec_from_file_location("linked", {path!r})
module = sys.modules["linked"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
result = module.total(np.arange(5.0))
print(json.dumps([result, sum(module.double.stats.cache_hits.values()), sum(module.total.stats.cache_misses.values())]))
"""


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 nothing compiles")
def test_an_inner_function_has_no_machine_code_of_its_own_and_links_into_its_callers(monkeypatch, tmp_path):
    """An ``@inner`` function compiles into a ``LinkOnly`` library: its LLVM code for the callers to link, and no
    machine code for its functions (numba's own library makes it, and nothing runs it); the cache keeps the machine
    code of its environment made as it finalized.  Its callers give the plain numbers: one compiled beside it,
    and, in new processes, one loaded from the cache and one compiled after an edit to it, linking the inner
    function loaded from the cache."""
    import imaging.compiled as compiled
    from imaging.final_module import LinkOnly

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))  # a fresh cache: this process compiles

    def halve(values, k):
        return values[k] * 0.5

    halve_inner = compiled.inner(halve)
    values = np.linspace(-3.0, 4.0, 13)
    assert compiled.entry(summing(halve_inner))(values) == float(np.sum(values * 0.5))
    (result,) = halve_inner.overloads.values()
    assert isinstance(result.library, LinkOnly)
    engine = result.library._codegen._engine
    defined = [function.name for function in result.library.get_defined_functions()]
    assert defined and not any(engine.is_symbol_defined(name) for name in defined)
    environment_code = result.library._compiled_object  # its environment's machine code, made when it finalized
    assert environment_code and result.library.serialize_using_object_code()[2][0] is environment_code  # saved

    repo = Path(__file__).resolve().parents[1]
    path = tmp_path / "linked.py"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}

    def run(start: str) -> list:
        path.write_text(LINKED_MODULE.format(start=start))
        script = LINKED_RUN.format(repo=str(repo), path=str(path))
        done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout.strip().splitlines()[-1])

    assert run("0.0") == [20.0, 0, 1]  # both compiled
    assert run("0.0") == [20.0, 0, 0]  # the caller loaded (the machine code of both: double is not asked for)
    assert run("1.0") == [21.0, 1, 1]  # the caller compiled, linking the inner function loaded from the cache


@pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 nothing compiles")
def test_an_entrys_python_wrapper_is_left_unoptimised_and_its_function_is_not(monkeypatch, tmp_path):
    """An entry's (and the tile kernel's) wrapper for calls from Python gets no LLVM optimisation
    (``final_module._WrapperAsIs``: ``optnone``), the function it calls gets numba's, and a call gives the numbers."""
    import re

    import imaging.compiled as compiled
    from imaging.final_module import CheapFinalModule, EntryLibrary
    from raster import tiles

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))  # a fresh cache: this process compiles

    def total_of_squares(values):
        total = 0.0
        for k in range(values.shape[0]):
            total += values[k] * values[k]
        return total

    summing_entry = compiled.entry(total_of_squares)
    assert summing_entry(np.arange(4.0)) == 14.0
    (result,) = summing_entry.overloads.values()
    assert isinstance(result.library, EntryLibrary)
    code = summing_entry.inspect_llvm(summing_entry.signatures[0])
    groups = dict(re.findall(r"^attributes (#\d+) = \{ ([^}]*) \}", code, re.MULTILINE))

    def attributes_of(prefix: str) -> set:
        line = next(line for line in code.splitlines() if line.startswith("define") and f"@{prefix}" in line)
        return {word for group in re.findall(r"#\d+", line) for word in groups[group].split()}

    assert {"optnone", "noinline"} <= attributes_of("_ZN7cpython")  # the wrapper
    functions = [line for line in code.splitlines() if line.startswith("define") and "total_of_squares" in line
                 and "@_ZN7cpython" not in line]
    assert functions and not any("optnone" in " ".join(groups.get(group, "") for group in re.findall(r"#\d+", line))
                                 for line in functions)  # the function itself: optimised
    assert issubclass(tiles.raster_tile_list._compiler.pipeline_class.library_pass.library_class, CheapFinalModule)
