"""How much LLVM optimises a numba function's *final module*: the function and the code it links.

When a numba function calls another, numba links the callee's optimised LLVM code into the
caller's module and runs LLVM's whole optimisation pipeline over the result: the callee's code
is optimised again in every caller, then turned into machine code again.  Two kinds of function
do not need that, and compile faster without it:

- a *driver* (``DriverCompiler``), whose work is calls to other numba functions, such as
  ``raster.tiles.raster_tile_list`` (a loop over tiles calling a tile's clear and store, and the
  visibility pass and the shading pass, which hold the per-pixel work).  Its module gets LLVM's
  *cheap* module pipeline (the one numba runs first on every module: inlining, simplification), not
  the full one: the callees' code stays as their own compile optimised it.  While the tile kernel
  linked the passes, the full pass over it was the largest single cost of recompiling after an edit to
  a stage (0.84 s of LLVM's module passes on the 2-core machine); it now calls them through their
  addresses (``imaging/pass_calls.py``), and links only the clear and the store.
- an *inlined* function (``InlinedCompiler``, for ``@inner_inlined``): LLVM always inlines it where
  it is called and optimises it there, in the caller's full pipeline, so its own module gets no module
  passes (numba's per-function passes have run).  ``tiles.shade_span`` is the biggest: an edit to a
  shading stage recompiles it and its caller.

Measured on the 2-core machine in alternating runs (a slow spell), an edit to one shading stage and the
next frame in a new process: 4.2-5.3 s against 5.2-6.2 s with the driver, then 3.8-5.8 s against
5.2-8.8 s with the inlined functions too; frames 0.94-1.02x the time (alternating in one process) and
the same images (the tests compare every frame with the reference).

And no function called only from numba code (``@inner``, ``@inner_inlined``) is turned into machine code of
its own (``LinkOnly``): numba would, but nothing ever runs that code, since every caller links the function's
LLVM code and turns it into machine code with its own.  The cache keeps the LLVM code callers link.  Counted
with valgrind (instructions, the same in a busy minute as in a quiet one): the cold first frame 0.92x, the
edit loop 0.88x the instructions; numba's LLVM timings: 0.91 -> 0.04 s of the inner functions' machine code.
The machine code of a ``LinkOnly`` function's environment (what numba's loading of a cached library adds to its
engine) is saved to the cache as it was made when the function finalized, not made a second time: the cold
first frame 0.99x the instructions (21.87 -> 21.66 billion).

NB: ``CheapFinalModule`` calls numba's own (private) pass-manager method, as numba's method does; on a
numba without it, it falls back to numba's full optimisation.  ``LinkOnly`` names itself on its environment's
module by numba's private attribute, for numba's engine hook; on a numba whose hook reads another, it makes the
machine code again for the cache.
"""
from __future__ import annotations

import weakref

import llvmlite.binding as llvm
from llvmlite import ir
from numba.core.codegen import JITCodeLibrary
from numba.core.compiler_machinery import LoweringPass, register_pass
from numba.core.typed_passes import AnnotateTypes

from .lean_pipeline import LeanCompiler, lean_nopython_pipeline


class _WrapperAsIs:
    """For a code library of a function called from Python: the wrapper numba writes for the calls (its module
    named ``"wrapper"``: it unboxes the Python arguments, calls the function and boxes its result) is not
    optimised by LLVM (``optnone``, with the ``noinline`` LLVM asks of it), and gets LLVM's quick instruction
    selection.  It runs once per call, and unboxing a tuple of arrays is a long straight run of checks: the tile
    kernel's wrapper, which unboxes the bundles' ~45 arrays, was three quarters of its LLVM code, and optimising
    it most of the tile kernel's 0.25 s of LLVM time.  A call costs ~0.5 us more (the tile kernel's, with no
    tile: 4.0-4.1 us against 3.0-3.9 us), a handful of calls a frame."""

    def add_ir_module(self, ir_module):
        if ir_module.name == "wrapper":
            for function in ir_module.functions:
                if not function.is_declaration:
                    function.attributes.add("optnone")
                    function.attributes.add("noinline")
        super().add_ir_module(ir_module)


class EntryLibrary(_WrapperAsIs, JITCodeLibrary):
    """numba's code library for a function called from Python, its wrapper not optimised (``_WrapperAsIs``)."""


class CheapFinalModule(_WrapperAsIs, JITCodeLibrary):
    """numba's code library, whose final module gets LLVM's cheap module passes only (and its wrapper none:
    ``_WrapperAsIs``)."""

    def _optimize_final_module(self):
        codegen = self._codegen
        try:
            passes, builder = codegen._module_pass_manager(loop_vectorize=codegen._loopvect, slp_vectorize=False,
                                                           opt=codegen._opt_level, cost="cheap")
        except (AttributeError, TypeError):  # another numba's internals: its own optimisation
            super()._optimize_final_module()
            return
        passes.run(self._final_module, builder)


class LinkOnly(JITCodeLibrary):
    """numba's code library for a function called only from numba code: optimised LLVM code for its callers to
    link, and machine code for nothing but its environment pointer (which numba fills in when the compile ends;
    numba's own library turns the whole function into machine code, for a function pointer nobody asks for).

    Saved to the cache as numba saves a library (``"object"``: machine code, and the LLVM code to link), so that
    numba's own loading reads it back."""

    def _finalize_final_module(self):
        self._finalize_dynamic_globals()  # (what the cache checks: a function with dynamic globals is not cached)
        self._verify_declare_only_symbols()
        environment = self._environment_module()
        # numba's hook on the engine hands a module's machine code to the library named on the module (its
        # private, name-mangled attribute): the cache then saves that code, not the same made a second time
        setattr(environment, "_CPUCodeLibrary__library", weakref.proxy(self))
        self._codegen._engine.add_module(environment)
        self._codegen._engine.finalize_object()
        self._finalized = True

    def _environment_module(self):
        """A module of the function's environment pointers (numba's ``_ZN08NumbaEnv...`` globals, as its
        ``declare_env_global`` makes them), and nothing else."""
        module = self._codegen._create_empty_module(self.name + ".environment")
        for variable in self._final_module.global_variables:
            if variable.name.startswith("_ZN08NumbaEnv") and not variable.is_declaration:
                pointer = ir.GlobalVariable(module, ir.IntType(8).as_pointer(), name=variable.name)
                pointer.linkage = "common"
                pointer.initializer = ir.Constant(pointer.type.pointee, None)
        return llvm.parse_assembly(str(module))

    def get_pointer_to_function(self, name):
        self._ensure_finalized()
        return 0  # no function's machine code here (numba asks for the Python wrapper, which there is none of)

    def serialize_using_object_code(self):
        self._ensure_finalized()
        environment_code = self._compiled_object  # (see _finalize_final_module)
        if environment_code is None:  # another numba's hook: made again
            environment_code = self._codegen._tm.emit_object(self._environment_module())
        return self.name, "object", (environment_code, self._get_module_for_linking().as_bitcode())


class UnoptimisedFinalModule(LinkOnly):
    """A ``LinkOnly`` library whose final module gets no module passes: for code optimised where it is inlined."""

    def _optimize_final_module(self):
        pass


class _UseLibrary(LoweringPass):
    """A compiler pass, before numba's lowering, giving the function's code a ``library_class`` library."""

    library_class = None

    def __init__(self):
        LoweringPass.__init__(self)

    def run_pass(self, state):
        if state.library is not None:  # a library given by the caller of the compile: left as it is
            return False
        state.library = self.library_class(state.targetctx.codegen(), state.func_id.func_qualname)
        state.library.enable_object_caching()  # as numba's lowering does for its own, so the cache can keep it
        return True


@register_pass(mutates_CFG=False, analysis_only=False)
class UseCheapFinalModule(_UseLibrary):
    _name = "tweenlab_cheap_final_module"
    library_class = CheapFinalModule


@register_pass(mutates_CFG=False, analysis_only=False)
class UseEntryLibrary(_UseLibrary):
    _name = "tweenlab_entry_library"
    library_class = EntryLibrary


@register_pass(mutates_CFG=False, analysis_only=False)
class UseLinkOnly(_UseLibrary):
    _name = "tweenlab_link_only"
    library_class = LinkOnly


@register_pass(mutates_CFG=False, analysis_only=False)
class UseUnoptimisedFinalModule(_UseLibrary):
    _name = "tweenlab_unoptimised_final_module"
    library_class = UnoptimisedFinalModule


class _FinalModuleCompiler(LeanCompiler):
    """numba's nopython pipeline (``lean_pipeline``'s), compiling into the library that ``library_pass`` gives."""

    library_pass = None

    def define_pipelines(self):
        pipeline = lean_nopython_pipeline(self.state)
        pipeline.add_pass_after(self.library_pass, AnnotateTypes)
        pipeline.finalize()
        return [pipeline]


class EntryCompiler(_FinalModuleCompiler):
    """For a function called from Python: numba's optimisation, its wrapper's left out (``EntryLibrary``)."""

    library_pass = UseEntryLibrary


class DriverCompiler(_FinalModuleCompiler):
    """For a driver: its final module gets LLVM's cheap module passes (``CheapFinalModule``)."""

    library_pass = UseCheapFinalModule


class InnerCompiler(_FinalModuleCompiler):
    """For a function called only from numba code: optimised, and no machine code of its own (``LinkOnly``)."""

    library_pass = UseLinkOnly


class InlinedCompiler(_FinalModuleCompiler):
    """For an always-inlined function: its final module gets no module passes and no machine code
    (``UnoptimisedFinalModule``)."""

    library_pass = UseUnoptimisedFinalModule
