"""numba's on-disk cache, keyed on what each function's machine code is made from.

numba's own ``cache=True`` keys a function's machine code on the modification time of its
source file, and names the cache file after the function's first line.  So an edit to one
stage of a file recompiles every function of that file, an added line recompiles every
function below it, undoing an edit recompiles it all again, and a function that calls a stage
of *another* file keeps the old stage's machine code (numba links the stages it calls into the
caller's machine code, and does not look at their files).

Here each function's cache is keyed on its **fingerprint** instead: a SHA-256 of

- its code (bytecode, constants, names; not comments, docstring or line numbers),
- the value of each global it reads (a number, a tuple, an array's bytes, and for a numba
  function that it calls, *that* function's fingerprint, so an edit to a stage reaches every
  function that calls it, in any file, and nothing else; for a numba intrinsic, such as
  ``pass_calls.call_pass``, the source of the module that makes its code),
- how it is compiled (the dispatcher's class and options, its compiler pipeline, and the source of the
  modules that define them and the pipeline's own passes: ``imaging/compiled.py``, where the loop-tail setting
  lives, ``imaging/final_module.py``, ``imaging/lean_pipeline.py``, ``imaging/remembered_typing.py`` and this
  file).

The fingerprint is part of the cache file's name, so the last ``KEEP_VERSIONS`` versions of a
function stay in the cache side by side: try an edit, undo it, and the undone version loads
instead of compiling.  The cache folder is numba's (``__pycache__`` beside the source, or
``NUMBA_CACHE_DIR``).  An edit to ``raster/stages.py:interpolate`` recompiles it and the functions
that call it, up to the shading pass (the tile kernel calls the passes by address: ``pass_calls``),
and loads the other stages of the file (tested in
``tests/test_kernel_cache.py``; docs/raster.md, "Changing a stage").

NB: what numba reads besides globals and closures (an ``@overload`` elsewhere, numba's own
version: numba keeps that in the index) is not fingerprinted; tweenlab's kernels use neither.
"""
from __future__ import annotations

import glob
import hashlib
import inspect
import os
import sys
import types
from functools import lru_cache

import numpy as np
from numba.core.caching import FunctionCache, IndexDataCacheFile
from numba.core.dispatcher import Dispatcher
from numba.core.extending import _Intrinsic

#: Bump when the fingerprint's recipe changes (every kernel then compiles once more).
FINGERPRINT_FORMAT = "tweenlab-kernel-cache-1"
#: Versions of one function kept in its cache folder (the newest used), so that undoing an edit loads.
KEEP_VERSIONS = 4
#: Hex digits of the fingerprint in a cache file's name.
NAME_DIGITS = 16


def fingerprint(dispatcher: Dispatcher) -> str:
    """The SHA-256 (hex) of what ``dispatcher``'s machine code is made from (see the module docstring)."""
    return _fingerprint(dispatcher, in_progress=set())


def _fingerprint(dispatcher: Dispatcher, in_progress: set) -> str:
    known = getattr(dispatcher, "_tweenlab_fingerprint", None)
    if known is not None:
        return known
    if id(dispatcher) in in_progress:  # a function that calls itself, directly or not
        return "recursive " + _qualified_name(dispatcher.py_func)
    in_progress.add(id(dispatcher))
    py_func = dispatcher.py_func
    digest = hashlib.sha256(FINGERPRINT_FORMAT.encode())
    for part in _code_parts(py_func.__code__, py_func.__doc__):
        digest.update(part)
    for label, value in _values_read(py_func):
        digest.update(f"\0{label}=".encode() + _describe(value, in_progress))
    options = sorted((key, repr(value)) for key, value in dispatcher.targetoptions.items())
    pipeline = getattr(getattr(dispatcher, "_compiler", None), "pipeline_class", None)
    digest.update(f"\0compiled by {type(dispatcher).__module__}.{type(dispatcher).__qualname__} {options}"
                  f" locals {sorted(dispatcher.locals.items())!r} pipeline {_qualified_name(pipeline)}".encode())
    for source in _compile_setting_sources(type(dispatcher), pipeline):
        digest.update(b"\0settings " + source)
    digest.update(f"\0numba settings {_numba_settings()!r}".encode())
    in_progress.discard(id(dispatcher))
    dispatcher._tweenlab_fingerprint = digest.hexdigest()
    return dispatcher._tweenlab_fingerprint


def _code_parts(code: types.CodeType, docstring: str | None):
    """The bytes of what a code object does: bytecode, names and constants (nested code objects by their
    own parts), without line numbers, so a comment or a moved function changes nothing."""
    yield code.co_code
    yield repr((code.co_names, code.co_varnames, code.co_freevars, code.co_cellvars, code.co_argcount,
                code.co_kwonlyargcount, code.co_flags)).encode()
    for index, constant in enumerate(code.co_consts):
        if isinstance(constant, types.CodeType):
            yield b"\0code"
            yield from _code_parts(constant, None)
        elif not (index == 0 and docstring is not None and constant == docstring):
            yield b"\0const " + repr(constant).encode()


def _names_read(code: types.CodeType) -> set[str]:
    names = set(code.co_names)
    for constant in code.co_consts:
        if isinstance(constant, types.CodeType):
            names |= _names_read(constant)
    return names


def _values_read(py_func) -> list[tuple[str, object]]:
    """What ``py_func``'s code reads besides its arguments, labelled: each global (sorted by name), closure cell
    and default value."""
    return ([(f"global {name}", value) for name, value in sorted(_globals_read(py_func).items())]
            + [("cell", cell.cell_contents) for cell in py_func.__closure__ or ()]
            + [("default", value) for value in py_func.__defaults__ or ()])


def _globals_read(py_func) -> dict:
    """The globals (and attributes of global modules, e.g. ``clip.GUARD``) that ``py_func``'s code names."""
    names = _names_read(py_func.__code__)
    scope = py_func.__globals__
    read = {name: scope[name] for name in names if name in scope}
    for module_name, module in list(read.items()):
        if isinstance(module, types.ModuleType):
            read.update({f"{module_name}.{name}": getattr(module, name) for name in names
                         if name in vars(module)})
    return read


def _describe(value, in_progress: set) -> bytes:
    """A value as the bytes that decide what numba compiles for it."""
    if isinstance(value, Dispatcher):
        return b"numba function " + _fingerprint(value, in_progress).encode()
    if value is None or isinstance(value, (bool, int, float, complex, str, bytes, np.generic, np.dtype)):
        return repr(value).encode()
    if isinstance(value, (tuple, list)):
        return b"(" + b",".join(_describe(item, in_progress) for item in value) + b")"
    if isinstance(value, np.ndarray):
        return f"array {value.dtype.str} {value.shape}".encode() + hashlib.sha256(np.ascontiguousarray(value)).digest()
    if isinstance(value, types.ModuleType):
        return f"module {value.__name__}".encode()
    if isinstance(value, _Intrinsic):  # code made by Python code at compile time: that Python code's module
        return f"intrinsic {value._name} ".encode() + _module_source(value._defn.__module__)
    if isinstance(value, type):
        return f"type {_qualified_name(value)} {getattr(value, '_fields', '')}".encode()
    if callable(value):
        return f"callable {_qualified_name(value)}".encode()
    return f"{type(value).__module__}.{type(value).__qualname__} {value!r}".encode()


def _numba_settings() -> tuple:
    """numba's settings (environment variables) that change the machine code it makes and that its cache
    index does not record (it records the CPU and numba's version): a bounds-checked run, say, compiles
    into files of its own instead of loading the unchecked ones."""
    from numba import config

    return tuple((name, getattr(config, name, None)) for name in
                 ("BOUNDSCHECK", "OPT", "LOOP_VECTORIZE", "SLP_VECTORIZE", "DEBUGINFO_DEFAULT"))


def _qualified_name(value) -> str:
    return f"{getattr(value, '__module__', '?')}.{getattr(value, '__qualname__', getattr(value, '__name__', '?'))}"


def _compile_setting_sources(kind: type, pipeline: type | None) -> list[bytes]:
    """The source of each module that defines ``kind``, the compile's ``pipeline`` class or a class either derives
    from, or a pass the pipeline runs in place of numba's (its ``pass_modules``), numba's own (a version numba's
    index records) and compiled ones excepted."""
    classes = kind.__mro__ + (pipeline.__mro__ if isinstance(pipeline, type) else ())
    modules = ({cls.__module__ for cls in classes} | set(getattr(pipeline, "pass_modules", ()))) - {"builtins"}
    return [_module_source(name) for name in sorted(modules)
            if name.split(".")[0] not in ("numba", "_dispatcher") and name in sys.modules]


@lru_cache(maxsize=None)
def _module_source(module_name: str) -> bytes:
    path = inspect.getsourcefile(sys.modules[module_name])
    with open(path, "rb") as file:
        return file.read()


class FingerprintCache(FunctionCache):
    """numba's per-function cache (index file and data files, in numba's cache folder) with the function's
    fingerprint as its stamp and in its file names: ``MODULE.FUNCTION-FINGERPRINT.pyXY.nbi``."""

    def __init__(self, py_func, function_fingerprint: str):
        super().__init__(py_func)
        module = os.path.splitext(os.path.basename(inspect.getfile(py_func)))[0]
        self._name_stem = f"{module}.{py_func.__qualname__}".replace("<", "").replace(">", "")
        base = (f"{self._name_stem}-{function_fingerprint[:NAME_DIGITS]}.py{sys.version_info[0]}{sys.version_info[1]}"
                f"{getattr(sys, 'abiflags', '')}")
        self._cache_file = IndexDataCacheFile(cache_path=self._cache_path, filename_base=base,
                                              source_stamp=function_fingerprint)

    @property
    def index_path(self) -> str:
        return self._cache_file._index_path

    def load_overload(self, sig, target_context):
        loaded = super().load_overload(sig, target_context)
        if loaded is not None:
            _touch(self.index_path)  # the newest used version is kept longest
        return loaded

    def save_overload(self, sig, data):
        super().save_overload(sig, data)
        self.drop_old_versions()

    def drop_old_versions(self) -> None:
        """Delete all but the ``KEEP_VERSIONS`` most recently used versions of this function's cache files, and
        the files numba's own cache named after the function's first line (``stages.edge_span-108.py311.nbi``,
        from before the fingerprints: nothing reads them)."""
        pattern = os.path.join(glob.escape(self._cache_path), glob.escape(self._name_stem) + "-*.nbi")
        indexes, numba_named = [], []
        for path in glob.glob(pattern):
            version = os.path.basename(path)[len(self._name_stem) + 1:].split(".", 1)[0]
            if len(version) != NAME_DIGITS and version.isdigit():
                numba_named.append(path)
                continue
            try:
                indexes.append((os.stat(path).st_mtime, path))
            except OSError:
                continue  # deleted meanwhile by another process
        for index in [*numba_named, *(path for _, path in sorted(indexes, reverse=True)[KEEP_VERSIONS:])]:
            for path in [index, *glob.glob(glob.escape(index[:-len(".nbi")]) + ".*.nbc")]:
                try:
                    os.unlink(path)
                except OSError:
                    pass


def _touch(path: str) -> None:
    try:
        os.utime(path)
    except OSError:
        pass  # a read-only cache still loads


class FingerprintCaching:
    """Mixin for a numba dispatcher class: ``enable_caching`` uses a ``FingerprintCache``, made when the
    function first compiles or loads (by then the functions it calls are defined, whatever the order of
    the module)."""

    _tweenlab_caching = False

    def enable_caching(self):
        self._tweenlab_caching = True

    def kernel_cache(self) -> FingerprintCache | None:
        """This function's cache (None without caching)."""
        if not self._tweenlab_caching:
            return None
        if not isinstance(self._cache, FingerprintCache):
            self._cache = FingerprintCache(self.py_func, fingerprint(self))
        return self._cache

    def compile(self, sig):
        self.kernel_cache()
        return super().compile(sig)


def kernels_called(dispatcher) -> list:
    """The numba functions ``dispatcher``'s code calls by name (among what it reads, ``_values_read``, as its
    fingerprint does), each once; none for a plain function (``NUMBA_DISABLE_JIT=1``)."""
    py_func = getattr(dispatcher, "py_func", None)
    if not isinstance(dispatcher, Dispatcher) or py_func is None:
        return []
    values = [value for _label, value in _values_read(py_func)]
    called, seen = [], set()
    while values:
        value = values.pop(0)
        if isinstance(value, (tuple, list)):
            values.extend(value)
        elif isinstance(value, Dispatcher) and id(value) not in seen and value is not dispatcher:
            seen.add(id(value))
            called.append(value)
    return called


def kernels_to_compile(dispatchers, cached=None) -> list:
    """The numba functions that calling each of ``dispatchers`` will compile, callers before callees: each one the
    cache does not hold, and of the functions it calls, those the cache does not hold, and so on.  (A function
    loaded from the cache needs nothing of what it calls: their machine code is in its own.)  ``cached``:
    whether the cache holds a function (``is_cached``; ``lambda kernel: False`` gives all that a cold cache
    compiles)."""
    cached = is_cached if cached is None else cached
    pending, seen, queue = [], set(), list(dispatchers)
    while queue:
        kernel = queue.pop(0)
        if id(kernel) in seen:
            continue
        seen.add(id(kernel))
        if not cached(kernel):
            pending.append(kernel)
            queue.extend(kernels_called(kernel))
    return pending


def is_cached(dispatcher) -> bool:
    """True when the cache holds machine code of ``dispatcher`` as its sources are now (to load instead of
    compiling).  A function without a ``FingerprintCache`` counts as cold."""
    cache = dispatcher.kernel_cache() if isinstance(dispatcher, FingerprintCaching) else None
    return cache is not None and os.path.isfile(cache.index_path)
