"""How numba compiles a *driver*: a function whose work is calls to other numba functions.

When a numba function calls another, numba links the callee's optimised LLVM code into the
caller's module and runs LLVM's whole optimisation pipeline over the result: the callee's code
is optimised again in every caller, then turned into machine code again.  For a driver such as
``raster.tiles.raster_tile_list`` (a loop over tiles calling the visibility pass and the shading
pass, which hold all the per-pixel work) that second full optimisation changes nothing it runs
and was the largest single cost of recompiling after an edit to a stage: 0.84 s of LLVM's module
passes, measured on the 2-core machine.

``DriverCompiler`` is numba's nopython pipeline with one pass more, ``UseDriverLibrary``, which
gives the function a ``DriverLibrary``: its module gets LLVM's *cheap* module pipeline (the one
numba runs first on every module: inlining, simplification) and not the full one.  The callees'
code is linked as their own compile optimised it.  Measured: the edit loop's recompile 3.5-4.7 s
against 5.7-7.8 s (alternating runs, a slow spell), frames the same time (0.99-1.01x, alternating
in one process) and the same images (the tests compare every frame with the reference).

NB: ``DriverLibrary`` calls numba's own (private) pass-manager method, as numba's method does; on a
numba without it, it falls back to numba's full optimisation.
"""
from __future__ import annotations

from numba.core.codegen import JITCodeLibrary
from numba.core.compiler import CompilerBase, DefaultPassBuilder
from numba.core.compiler_machinery import LoweringPass, register_pass
from numba.core.typed_passes import AnnotateTypes


class DriverLibrary(JITCodeLibrary):
    """numba's code library, whose final module (the function and the code it links) gets LLVM's cheap module
    passes only."""

    def _optimize_final_module(self):
        codegen = self._codegen
        try:
            passes, builder = codegen._module_pass_manager(loop_vectorize=codegen._loopvect, slp_vectorize=False,
                                                           opt=codegen._opt_level, cost="cheap")
        except (AttributeError, TypeError):  # another numba's internals: its own optimisation
            super()._optimize_final_module()
            return
        passes.run(self._final_module, builder)


@register_pass(mutates_CFG=False, analysis_only=False)
class UseDriverLibrary(LoweringPass):
    """Before numba's lowering: the function's code goes into a ``DriverLibrary``."""

    _name = "tweenlab_use_driver_library"

    def __init__(self):
        LoweringPass.__init__(self)

    def run_pass(self, state):
        if state.library is not None:  # a library given by the caller of the compile: left as it is
            return False
        state.library = DriverLibrary(state.targetctx.codegen(), state.func_id.func_qualname)
        state.library.enable_object_caching()  # as numba's lowering does for its own, so the cache can keep it
        return True


class DriverCompiler(CompilerBase):
    """numba's nopython pipeline, compiling into a ``DriverLibrary``."""

    def define_pipelines(self):
        pipeline = DefaultPassBuilder.define_nopython_pipeline(self.state)
        pipeline.add_pass_after(UseDriverLibrary, AnnotateTypes)
        pipeline.finalize()
        return [pipeline]
