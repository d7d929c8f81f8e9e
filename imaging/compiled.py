"""How tweenlab's numba functions are compiled, and the one pool of threads that runs them.

Two kinds of numba function, defined here once and used by ``imaging`` and ``raster``:

- ``@inner``: called only from other numba functions (the stages of a pipeline).  No
  CPython wrapper (the code that unboxes Python arguments) and no C wrapper: a
  cold compile skips building both, which was ~20 % of the rasterizer's first
  frame; and no machine code of its own (``final_module.LinkOnly``: its callers link its LLVM code
  and make their own, so numba's was never run).  No numba runtime (``_nrt=False``): inner functions
  allocate nothing, so arrays passed in are not reference-counted.  ``callable_from_python`` wraps one
  for a test.  ``@inner_inlined``: the same, always inlined by LLVM (for a stage called per
  pixel in a loop that should vectorise).  ``@inner_pass``: the same, but with machine code of its
  own, which its caller calls through its address (``imaging/pass_calls.py``) instead of linking
  it: an edit to a pass recompiles the pass alone (the rasterizer's two passes over a tile).
- ``@entry``: called from Python (``entry_parallel`` for the few ``prange`` loops, those of
  ``raster.gltf_pose``).  It releases the GIL, so ``run_parts`` and ``run_chunks`` can run several
  at once on threads.  ``entry_in_place_masked``: one that allocates nothing (it writes into the arrays it is
  given), compiled without numba's runtime, as the inner functions are (the rasterizer's entries).

Both compile through numba's own passes, two of which (the ones looking for closures and for whole-array
expressions) run only where a function has one (``imaging/lean_pipeline.py``: 0.95x the instructions of the
jeep's cold first frame), and whose type inference and lowering remember what the operators resolved to
(``imaging/remembered_typing.py``: 0.94x, then 0.98x); the parallel entries keep numba's compiler as it is,
for its parfor passes.
Both are cached on disk and use numpy's error model: a division by zero gives inf or nan
instead of a check and a raise compiled into every loop (the kernels never divide by zero on
purpose; the Python side checks the input before calling them).  NB: the error model is part of
the compiled code, so a function and the functions it calls agree on it.  The cache is keyed on
each function's fingerprint (``imaging/kernel_cache.py``): its code, the globals and numba
functions it reads, and this file, so an edit anywhere recompiles exactly what it changes.  They
compile with Python's garbage collector off (``no_collections_while_compiling``).

Loop tails: the ``*_masked`` decorators (``inner_masked``, ``entry_masked``...) are the same kinds,
compiling with LLVM's loop vectoriser told to do the last, partial vector of a loop with masked
vector instructions instead of a scalar remainder loop, where it can
(``-prefer-predicate-over-epilogue``, switched on only while such a function compiles, under numba's
compiler lock), on the CPUs where masked stores are fast (``masked_tails_pay_off``: not AMD's before
Zen 4).  The rasterizer's loops are short (a run of 8 pixels of one triangle, a row of a
small triangle), so without it most of their pixels went through the scalar remainder: ``raster``
uses them (``raster/compiled.py``): its 784x364 jeep frame 9-18 % faster, 1920x1080 7-8 %, the
same numbers, on the machine of the third session; on a Zen 3 the same frames took 1.2-2x the time
with them.  Imaging's loops run over whole image rows, where the masks cost more than the tail
saves (SSIM 25 % slower with them): it keeps the plain ones.

Loop strength reduction: the same ``*_masked`` functions compile without LLVM's loop strength reduction, a pass
of its machine-code generation that rewrites a loop's address arithmetic (``-disable-lsr``, switched on and off
as the tails are, ``no_loop_strength_reduction``).  It took 40 % of the binning kernel's machine-code generation
(57 of 105 ms) and 12 % of the shading pass's, for frames no faster: with it and without, the jeep's 784x364 and
1920x1080 frames and the 20k- and 200k-triangle scenes, one thread and two, took the same time within the
machine's noise (four and three alternating runs), the same images.  Imaging's kernels keep it: without it SSIM took
3-5 % and the 2x downscale 10-15 % longer (five alternating runs).  The jeep's cold first frame in one process:
20.62 -> 20.04 billion instructions (valgrind; with one compile less of ``scalar.larger``, 0.05 of them).
Both settings are re-entrant (``LlvmSetting``): a compile compiles the functions it calls inside itself, and a
callee's end set the tails back before its caller was optimised, so on the CPUs where masked tails pay off the
passes, which call stages, got scalar tails after all (not measurable on this Zen 3, which takes none).

Parallelism: ``run_parts(kernel, arguments)`` calls ``kernel(*arguments, part, parts)``
once per part on a pool of Python threads (the calling thread takes part 0), instead of
numba's ``prange``, whose parallel passes cost seconds of compile time for a loop whose
body is one call.  ``run_chunks(work, chunk_count)`` hands chunks out to the calling thread and
the pool's as each comes free, and returns when the chunks are done (not waiting for a pool
thread the OS has not run yet): the rasterizer's tiles and front end; a pool thread that wakes on the core of
another of the call's threads moves itself to another core (``imaging/placement.py``: beside a busy process,
the two threads had shared one core).  Cost of the pool: ~0.1 ms a call.
"""
from __future__ import annotations

import gc
import os
import threading
from concurrent.futures import ThreadPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from types import SimpleNamespace

from numba import config, get_num_threads, njit
from numba.core.compiler import Compiler
from numba.core.compiler_lock import global_compiler_lock
from numba.core.registry import CPUDispatcher

# what LLVM does with a function's own module:
from .final_module import DriverCompiler, EntryCompiler, InlinedCompiler, InnerCompiler
from .lean_pipeline import LeanCompiler  # numba's passes, two of them where they have something to do
from .frame_room import COMPILE_ROOM
from .kernel_cache import FingerprintCaching
from .placement import core_spread

#: numba's options of the two kinds (caching is ``enable_caching``: ``kernel_cache.FingerprintCaching``).
INNER_OPTIONS = dict(no_cpython_wrapper=True, no_cfunc_wrapper=True, error_model="numpy", _nrt=False)
ENTRY_OPTIONS = dict(no_cfunc_wrapper=True, error_model="numpy", nogil=True)
#: An entry that allocates nothing (it writes into the arrays it is given): without numba's runtime, as an inner
#: function, so its wrapper does not reference-count the arrays passed in (``entry_in_place_masked``).
IN_PLACE_ENTRY_OPTIONS = dict(ENTRY_OPTIONS, _nrt=False)


#: LLVM's setting for loop tails while a ``*_masked`` function compiles, and its default (see "Loop tails").
MASKED_TAILS, SCALAR_TAILS = ("-prefer-predicate-over-epilogue=predicate-else-scalar-epilogue",
                              "-prefer-predicate-over-epilogue=scalar-epilogue")


#: LLVM's setting for loop strength reduction while a ``*_masked`` function compiles, and its default (see "Loop
#: strength reduction").
NO_LSR, LSR = "-disable-lsr", "-disable-lsr=false"


#: LLVM's names of AMD's x86 cores without AVX-512 (``llvm.get_host_cpu_name()``): their masked AVX stores
#: (``vmaskmovps``...) are slow, microcoded (see ``masked_tails_pay_off``).
AMD_CORES_WITHOUT_AVX512 = ("znver1", "znver2", "znver3", "bdver", "btver", "amdfam10", "barcelona", "k8",
                            "athlon", "opteron")


def masked_tails_pay_off(cpu_name: str, has_avx512: bool) -> bool:
    """Whether masked loop tails make the rasterizer faster on the CPU that numba compiles for: yes with AVX-512
    (its masks are registers) and on the other x86 cores of the last decade, whose masked AVX loads and stores
    run about as fast as plain ones (Intel's since Haswell); no on AMD's cores before Zen 4 (``AMD_CORES_WITHOUT_AVX512``), whose masked
    stores are microcoded.  Measured: the jeep's frames 0.89-0.93x the time with masked tails on the machine of
    the third session; on a Zen 3 (``znver3``), 1.2-2x, alternating trees (docs/raster-speed.md)."""
    return has_avx512 or not cpu_name.startswith(AMD_CORES_WITHOUT_AVX512)


@lru_cache(maxsize=1)
def masked_tails_here() -> bool:
    """``masked_tails_pay_off`` for numba's target: the CPU it names (``NUMBA_CPU_NAME``, ``NUMBA_CPU_FEATURES``) or
    this machine's.  (numba's cache index records the CPU a function was compiled for, so a cache shared by
    machines of both kinds keeps each one's machine code.)"""
    import llvmlite.binding as llvm

    name = config.CPU_NAME or llvm.get_host_cpu_name()
    if config.CPU_FEATURES:
        has_avx512 = "+avx512f" in config.CPU_FEATURES.split(",")
    else:
        has_avx512 = bool(llvm.get_host_cpu_features().get("avx512f")) if not config.CPU_NAME else False
    return masked_tails_pay_off(name, has_avx512)


@dataclass
class LlvmSetting:
    """An LLVM option (``on``) for the compiles inside ``with setting.while_compiling():`` and its default (``off``)
    after them.  Re-entrant: a compile compiles the functions it calls inside itself, and only the outermost block
    sets the option back (``depth``), so the caller's own optimisation and machine code, made after its callees'
    compiles, are made with it too.  Under numba's compiler lock, so no other thread's compile sees it.  (LLVM's
    options are the process's: ``MASKED_TAILS_SETTING`` and ``NO_LSR_SETTING`` are its only two instances.)"""

    on: str
    off: str
    depth: int = 0

    @contextmanager
    def while_compiling(self):
        import llvmlite.binding as llvm

        with global_compiler_lock:
            if self.depth == 0:
                llvm.set_option("tweenlab", self.on)
            self.depth += 1
            try:
                yield
            finally:
                self.depth -= 1
                if self.depth == 0:
                    llvm.set_option("tweenlab", self.off)


MASKED_TAILS_SETTING = LlvmSetting(MASKED_TAILS, SCALAR_TAILS)
NO_LSR_SETTING = LlvmSetting(NO_LSR, LSR)


@contextmanager
def masked_loop_tails():
    """``MASKED_TAILS`` in LLVM for the compiles inside the block, where they pay off (``masked_tails_here``):
    ``MASKED_TAILS_SETTING``.  An LLVM without the option ignores it."""
    if not masked_tails_here():
        with global_compiler_lock:
            yield
        return
    with MASKED_TAILS_SETTING.while_compiling():
        yield


def no_loop_strength_reduction():
    """``NO_LSR`` in LLVM for the compiles inside the block (see "Loop strength reduction"): ``NO_LSR_SETTING``."""
    return NO_LSR_SETTING.while_compiling()


@contextmanager
def no_collections_while_compiling():
    """Python's cyclic garbage collector off for the compiles inside the block (re-entrant: the functions a
    compile calls compile inside it, and the outermost block turns it back on, if it was on), under numba's
    compiler lock.  A compile builds millions of short-lived objects (numba's IR and types, LLVM's text),
    which set off hundreds of collections, each walking what the compile holds: 0.47-0.58 s of the jeep's cold
    first frame (49 functions, ~7 %).  Off, the compile's garbage goes in the first collection after it: the
    process's collections took 0.25-0.35 s less (cold first frame 0.77-0.89x the wall time, alternating
    runs), and its peak memory was 32 MB higher (260 MB instead of 228)."""
    with global_compiler_lock:
        was_enabled = gc.isenabled()
        gc.disable()
        try:
            yield
        finally:
            if was_enabled:
                gc.enable()


class CachedDispatcher(FingerprintCaching, CPUDispatcher):
    """numba's dispatcher, with its machine code cached on disk under the function's fingerprint, compiling
    without garbage collections (``no_collections_while_compiling``) and with room on the interpreter's frame
    stack (``frame_room.COMPILE_ROOM``).  Loading from the cache is a compile call too."""

    def compile(self, sig):
        with no_collections_while_compiling():
            return COMPILE_ROOM.call(super().compile, sig)


class MaskedTailsDispatcher(CachedDispatcher):
    """numba's dispatcher, compiling with masked loop tails (``masked_loop_tails``) and without loop strength
    reduction (``no_loop_strength_reduction``).  Loading from the cache compiles nothing and is unchanged."""

    def compile(self, sig):
        with masked_loop_tails(), no_loop_strength_reduction():
            return super().compile(sig)


class InnerFunctionCalledFromPython(TypeError):
    """An ``@inner`` numba function was called from Python (it has no wrapper to take Python arguments)."""


class InnerDispatcher(CachedDispatcher):
    """numba's dispatcher, refusing calls from Python: without a CPython wrapper such a call would crash
    the interpreter.  Calls from numba code do not go through ``__call__``."""

    def __call__(self, *args, **kwargs):
        raise InnerFunctionCalledFromPython(
            f"{self.py_func.__module__}.{self.py_func.__name__} is an inner numba function, compiled without "
            "a Python wrapper: call it from numba code, or wrap it with imaging.compiled.callable_from_python")


class MaskedTailsInnerDispatcher(MaskedTailsDispatcher, InnerDispatcher):
    """An ``InnerDispatcher`` compiling with masked loop tails."""


def inner(function):
    """Decorator: a numba function called only from numba code (see the module docstring)."""
    return _dispatcher(function, InnerDispatcher, INNER_OPTIONS, {}, pipeline_class=InnerCompiler)


def inner_inlined(function):
    """Decorator: an ``@inner`` function that LLVM always inlines where it is called.  For a stage called once
    per pixel inside a loop that should vectorise, when the stage is too big for LLVM's inliner to take on its
    own (then the loop keeps a call per pixel and stays scalar): ``raster.texture.bilinear_taps``; and for a
    stage called once per short run of pixels, where passing its arrays costs more than its work (the
    span stages of ``raster.tiles``)."""
    return _dispatcher(function, InnerDispatcher, INNER_OPTIONS, {"forceinline": True}, pipeline_class=InlinedCompiler)


def inner_pass(function):
    """Decorator: an ``@inner`` function with machine code of its own, called through its address
    (``pass_calls.pass_address``, ``pass_calls.call_pass``), so that its callers do not link its code: an edit to
    it recompiles it alone, and a caller's compile does not make its machine code again."""
    return _dispatcher(function, InnerDispatcher, INNER_OPTIONS, {})


def _dispatcher(function, kind, options: dict, extra_options: dict, pipeline_class=LeanCompiler):
    """``function`` as a cached numba dispatcher of class ``kind`` (the function itself with the JIT off), compiled
    by ``pipeline_class`` (numba's own passes, ``lean_pipeline``'s way, by default)."""
    if config.DISABLE_JIT:
        return function
    dispatcher = kind(py_func=function, locals={}, targetoptions=dict(nopython=True, **options, **extra_options),
                      pipeline_class=pipeline_class)
    dispatcher.enable_caching()
    return dispatcher


def entry(function):
    """Decorator: a numba function called from Python; releases the GIL."""
    return _dispatcher(function, CachedDispatcher, ENTRY_OPTIONS, {}, pipeline_class=EntryCompiler)


def entry_parallel(function):
    """Decorator: an ``entry`` whose ``prange`` loops numba parallelises (seconds more to compile)."""
    return _dispatcher(function, CachedDispatcher, ENTRY_OPTIONS, {"parallel": True}, pipeline_class=Compiler)


def inner_masked(function):
    """Decorator: ``inner`` with masked loop tails (see "Loop tails")."""
    return _dispatcher(function, MaskedTailsInnerDispatcher, INNER_OPTIONS, {}, pipeline_class=InnerCompiler)


def inner_inlined_masked(function):
    """Decorator: ``inner_inlined`` with masked loop tails."""
    return _dispatcher(function, MaskedTailsInnerDispatcher, INNER_OPTIONS, {"forceinline": True},
                       pipeline_class=InlinedCompiler)


def inner_pass_masked(function):
    """Decorator: ``inner_pass`` with masked loop tails."""
    return _dispatcher(function, MaskedTailsInnerDispatcher, INNER_OPTIONS, {})


def entry_masked(function):
    """Decorator: ``entry`` with masked loop tails."""
    return _dispatcher(function, MaskedTailsDispatcher, ENTRY_OPTIONS, {}, pipeline_class=EntryCompiler)


def entry_in_place_masked(function):
    """Decorator: ``entry_masked`` for a function that allocates nothing (it writes into the arrays it is given):
    compiled without numba's runtime (``IN_PLACE_ENTRY_OPTIONS``), which is less code for LLVM (the rasterizer's
    front end and tile kernel: 0.97x the instructions of the jeep's cold first frame).  NB: an ``np.empty`` or
    ``np.zeros`` in such a function fails to compile, with numba's "No implementation of function zeros"; an
    entry that allocates is an ``entry_masked``."""
    return _dispatcher(function, MaskedTailsDispatcher, IN_PLACE_ENTRY_OPTIONS, {},
                       pipeline_class=EntryCompiler)


def entry_driver_masked(function):
    """Decorator: ``entry_masked`` for a driver, a function whose work is calls to other numba functions (a loop
    over tiles calling the passes): LLVM optimises it with its cheap module passes only, and the code it calls
    stays as those functions' own compile optimised it, instead of being optimised again
    (``imaging/final_module.py``).  It allocates nothing: no numba runtime (``IN_PLACE_ENTRY_OPTIONS``)."""
    return _dispatcher(function, MaskedTailsDispatcher, IN_PLACE_ENTRY_OPTIONS, {}, pipeline_class=DriverCompiler)


def callable_from_python(function):
    """A numba function that calls the ``@inner`` function ``function`` with the same arguments, so that a
    test can call it from Python (not cached: tests compile it in their own process)."""

    @njit(error_model="numpy")
    def call(*arguments):
        return function(*arguments)

    return call


def python_callables(module) -> SimpleNamespace:
    """The names of ``module`` with each ``@inner`` function replaced by ``callable_from_python`` of it: e.g.
    ``python_callables(raster.stages).triangle_setup(corners_fixed, 0, 0)`` in a test or at the prompt."""
    return SimpleNamespace(**{name: callable_from_python(value) if isinstance(value, InnerDispatcher) else value
                              for name, value in vars(module).items() if not name.startswith("__")})


@lru_cache(maxsize=4)
def thread_pool(workers: int, process: int) -> ThreadPoolExecutor:
    """One pool of ``workers`` threads per worker count, made on first use and shared by imaging and raster;
    keyed on the process too (a forked child must not use its parent's pool, whose threads it does not have)."""
    return ThreadPoolExecutor(max_workers=workers, thread_name_prefix="tweenlab-kernels")


def helper_threads(workers: int) -> ThreadPoolExecutor:
    """The pool of ``workers`` helper threads for this process."""
    return thread_pool(workers, os.getpid())


def run_parts(kernel, arguments: tuple, parts: int | None = None) -> None:
    """``kernel(*arguments, part, parts)`` for every part (numba's thread count by default): the kernels
    take interleaved blocks ``part, part + parts, ...`` and release the GIL, so the parts run at once."""
    parts = get_num_threads() if parts is None else parts
    if parts == 1:
        kernel(*arguments, 0, 1)
        return
    done = [helper_threads(parts - 1).submit(kernel, *arguments, part, parts) for part in range(1, parts)]
    try:
        kernel(*arguments, 0, parts)
    finally:
        wait(done)  # every part has ended before the caller goes on or raises: they write into its arrays
    for future in done:
        future.result()


def run_chunks(work, chunk_count: int, per_thread=None, workers: int | None = None) -> None:
    """``work(chunk, state)`` for every chunk ``0 .. chunk_count - 1``, each exactly once, the chunks taken one by one,
    as each thread comes free, by the calling thread and up to ``workers - 1`` pool threads (numba's thread count by
    default); ``state`` is ``per_thread()``, made once by each thread that takes a chunk (None without it).

    Returns when every chunk is done, not when every helper is: a pool thread the OS has not run yet (its core
    given to another process) finds no chunk left when it runs, and the caller does not wait for it.  That is
    the difference from a fork-join loop (numba's ``prange``), whose end waits for every thread: beside a busy
    process, the 200k-triangle front end took 3.8x its quiet time so.  After a chunk raises no other chunk
    starts, and the first error is raised here once no chunk is running."""
    workers = get_num_threads() if workers is None else workers
    if workers == 1 or chunk_count < 2:
        state = per_thread() if per_thread is not None and chunk_count else None
        for chunk in range(chunk_count):
            work(chunk, state)
        return
    chunks = iter(range(chunk_count))  # next() on a shared iterator (under the GIL): each chunk to one thread
    left, errors, finished = [chunk_count], [], threading.Condition()
    spread, cores, caller = core_spread(), {}, threading.get_ident()  # cores: thread -> core of its chunk

    def take():
        state, restore, thread = None, None, threading.get_ident()
        try:
            for chunk in chunks:
                if errors:  # a chunk failed: no more are started (those left are counted off by the caller)
                    with finished:
                        left[0] -= 1
                    continue
                try:
                    if spread is not None:  # a helper on another thread's core moves (imaging/placement.py)
                        restore = spread.keep_apart(cores, thread, thread != caller, restore)
                    if state is None and per_thread is not None:
                        state = per_thread()
                    work(chunk, state)
                except Exception as error:  # handed to the caller, which raises it (a Ctrl-C in the caller goes on up)
                    errors.append(error)
                finally:
                    with finished:
                        left[0] -= 1
                        finished.notify_all()
        finally:
            cores.pop(thread, None)
            if restore is not None:
                spread.give_back(restore)

    pool = helper_threads(workers - 1)
    if spread is not None:
        spread.keep_apart(cores, caller, False, None)  # the caller's core, known before a helper wakes
    for _ in range(min(workers, chunk_count) - 1):
        pool.submit(take)
    try:
        take()
    finally:
        for _ in chunks:  # a Ctrl-C here: no helper starts another chunk (the arrays are the caller's)
            with finished:
                left[0] -= 1
        with finished:
            finished.wait_for(lambda: left[0] == 0)  # the chunks still running on helpers (short)
    if errors:
        raise errors[0]
