"""numba's nopython pipeline, with two passes run only where they have something to do, and type inference and
lowering remembering what the operators resolved to (``imaging/remembered_typing.py``).

numba compiles a function through a pipeline of about thirty passes over its IR.  Two of them look for
constructs a kernel of ours does not have, and pay for looking even when there are none: each
first rebuilds the IR's variable lifetimes (numba's ``PostProcessor``, which walks every statement) and
then scans every block.

- ``InlineClosureLikes`` inlines what a function defines and calls in itself: closures and lambdas
  (``make_function``), list comprehensions turned into arrays (``build_list``), ``functools.reduce``
  and stencils.
- ``NopythonRewrites`` (after typing) fuses whole-array expressions into one loop (``a * b + c`` on
  arrays), turns ``np.array([constants])`` into stores, and string-literal indices into static ones
  (a record's field, ``record["x"]``).

``lean_nopython_pipeline`` keeps every pass, in numba's order, and gives those two a look first
(``has_closure_likes``, ``has_array_rewrites``): a function with any of those constructs goes through
the pass as before, one without skips it, and its IR is what the pass would have left.  A scan is one
walk over the statements, without the lifetimes.  If another library registers a rewrite of its own
after typing, every function goes through the pass (``KNOWN_REWRITES``).

Counted with valgrind (instructions, the same in a busy minute as in a quiet one), the jeep's cold first
frame in one process: 31.02 -> 29.47 billion (0.95x), the same images.  Type inference is
``remembered_typing.NopythonTypeInferenceRemembering``, lowering ``remembered_typing.NativeLoweringRemembering``
(see there).

The passes run one after another (``LeanPassManager``) without what numba's pass manager does around each for
its debugging: an event sent to its listeners, with the function's argument and return types written out as
text, three timers, and after each pass over the untyped IR a walk of every statement checking that the pass
left no ``ir.Del``.  About 35 passes for each of the first frame's 45 functions: the jeep's cold first frame in
one process 19.93 -> 19.56 billion instructions (0.98x, valgrind), the same machine code.  Where those are
wanted (a listener for the passes' events, as numba's ``NUMBA_CHROME_TRACE`` registers; the IR printed around
passes, ``NUMBA_DEBUG_PRINT_AFTER`` and the like), numba's own runs each pass.
"""
from __future__ import annotations

import functools

from numba.core import errors, event, ir, types
from numba.core.compiler import CompilerBase, DefaultPassBuilder
from numba.core.compiler_machinery import PassManager, register_pass
from numba.core.rewrites import rewrite_registry
from numba.core.typed_passes import NativeLowering, NopythonRewrites, NopythonTypeInference
from numba.core.untyped_passes import InlineClosureLikes

from .remembered_typing import NativeLoweringRemembering, NopythonTypeInferenceRemembering

#: The IR expressions ``InlineClosureLikes`` acts on: a closure or lambda made in the function, a list built
#: (which a comprehension turned into an array starts with).
CLOSURE_LIKE_OPS = frozenset({"make_function", "build_list"})
#: The after-typing rewrites numba registers (``numba.core.rewrites``, ``numba.np.ufunc.array_exprs``,
#: ``numba.core.inline_closurecall``), by class name, which ``has_array_rewrites`` knows what to look for.
KNOWN_REWRITES = frozenset({"RewriteArrayExprs", "RewriteArrayOfConsts", "RewriteStringLiteralGetitems",
                            "RewriteStringLiteralSetitems"})
#: The expressions whose array result ``RewriteArrayExprs`` can fuse.
ARRAY_EXPRESSION_OPS = frozenset({"binop", "inplace_binop", "unary", "call"})


def _statements(func_ir):
    for block in func_ir.blocks.values():
        yield from block.body


def has_closure_likes(func_ir) -> bool:
    """Whether ``InlineClosureLikes`` may have something to do in ``func_ir``: a closure, lambda or list made in
    it, or a global it reads that is ``functools.reduce`` or a stencil."""
    for statement in _statements(func_ir):
        if not isinstance(statement, ir.Assign):
            continue
        value = statement.value
        if isinstance(value, ir.Expr) and value.op in CLOSURE_LIKE_OPS:
            return True
        if isinstance(value, (ir.Global, ir.FreeVar)) and (
                value.value is functools.reduce or type(value.value).__name__ == "StencilFunc"):
            return True
    return False


def has_array_rewrites(state) -> bool:
    """Whether ``NopythonRewrites`` may have something to do in the typed function of ``state``: a list built, an
    expression with an array result, an index typed as a string literal, or a rewrite registered that
    ``KNOWN_REWRITES`` does not list."""
    if not {rewrite.__name__ for rewrite in rewrite_registry.rewrites["after-inference"]} <= KNOWN_REWRITES:
        return True
    typemap = state.typemap
    for statement in _statements(state.func_ir):
        if isinstance(statement, ir.Assign):
            value = statement.value
            if not isinstance(value, ir.Expr):
                continue
            if value.op == "build_list":
                return True
            if value.op in ARRAY_EXPRESSION_OPS and isinstance(typemap.get(statement.target.name), types.Array):
                return True
            if value.op == "getitem" and isinstance(typemap.get(value.index.name), types.StringLiteral):
                return True
        elif isinstance(statement, ir.SetItem) and isinstance(typemap.get(statement.index.name), types.StringLiteral):
            return True
    return False


@register_pass(mutates_CFG=True, analysis_only=False)
class InlineClosureLikesWhereAny(InlineClosureLikes):
    """numba's ``InlineClosureLikes``, for a function that ``has_closure_likes``."""

    _name = "tweenlab_inline_closure_likes_where_any"

    def run_pass(self, state):
        return has_closure_likes(state.func_ir) and super().run_pass(state)


@register_pass(mutates_CFG=True, analysis_only=False)
class NopythonRewritesWhereAny(NopythonRewrites):
    """numba's ``NopythonRewrites``, for a function that ``has_array_rewrites``."""

    _name = "tweenlab_nopython_rewrites_where_any"

    def run_pass(self, state):
        return has_array_rewrites(state) and super().run_pass(state)


#: numba's passes, and what runs in their place in the lean pipeline: the two that look first, and the type
#: inference and the lowering that remember.
IN_PLACE_OF = {InlineClosureLikes: InlineClosureLikesWhereAny, NopythonRewrites: NopythonRewritesWhereAny,
               NopythonTypeInference: NopythonTypeInferenceRemembering, NativeLowering: NativeLoweringRemembering}


#: The event numba's pass manager sends around each pass.
PASS_EVENT = "numba:run_pass"


class LeanPassManager(PassManager):
    """numba's pass manager, running each pass (its initialization, the pass, its finalizer, within numba's context
    for errors: "During: Pass ...") without numba's debugging around it: no event, no timers (``exec_times`` stays
    empty), no check for ``ir.Del`` after it.  numba's own ``_runPass`` where the debugging is asked for
    (``wants_numbas_runner``)."""

    def wants_numbas_runner(self) -> bool:
        """Whether someone listens to the passes' events, or asked numba to print the IR around some of them."""
        listeners = getattr(event, "_registered", None)  # (numba's own registry; another numba's: its runner)
        return (listeners is None or bool(listeners.get(PASS_EVENT)) or bool(self._print_before)
                or bool(self._print_after) or bool(self._print_wrap) or self._ENFORCING)

    def _runPass(self, index, pss, internal_state):
        if self.wants_numbas_runner():
            return super()._runPass(index, pss, internal_state)
        pss.analysis = self._analysis
        with errors.new_error_context("Pass {name}", name=pss.name()):
            pss.run_initialization(internal_state)
            pss.run_pass(internal_state)
            pss.run_finalizer(internal_state)


def lean_nopython_pipeline(state):
    """numba's nopython pipeline (``DefaultPassBuilder.define_nopython_pipeline``) in a ``LeanPassManager``, the
    passes of ``IN_PLACE_OF`` replaced: by the ones that look first, and type inference by the one that remembers;
    not finalized (a caller may add passes)."""
    numbas = DefaultPassBuilder.define_nopython_pipeline(state)
    pipeline = LeanPassManager(numbas.pipeline_name)
    pipeline.passes = [(IN_PLACE_OF.get(pass_class, pass_class), description)
                       for pass_class, description in numbas.passes]
    return pipeline


class LeanCompiler(CompilerBase):
    """numba's compiler (``numba.core.compiler.Compiler``, nopython mode) with ``lean_nopython_pipeline``."""

    #: The modules of the passes it runs in place of numba's, besides this one: their source is part of every
    #: function's fingerprint (``kernel_cache``), so an edit to one recompiles what they compiled.
    pass_modules = tuple(sorted({pass_class.__module__ for pass_class in IN_PLACE_OF.values()} - {__name__}))

    def define_pipelines(self):
        pipeline = lean_nopython_pipeline(self.state)
        pipeline.finalize()
        return [pipeline]
