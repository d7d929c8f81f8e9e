"""numba's type inference and lowering, remembering what the operators and number casts resolved to.

To type ``a * b`` numba asks its typing context for the signature of ``operator.mul`` with the
argument types, and the context tries the templates registered for ``mul`` in turn (numba's cases
for numbers, numpy's rules for arrays, the ``@overload`` templates for lists, strings, dates...) until
one answers.  It asks afresh for every operation of every function: in the jeep's first frame about
1,900 questions this module can answer, of which some 1,700 were asked before (float times float,
int64 plus int64, an array's item...).

``NopythonTypeInferenceRemembering`` is numba's type inference pass with the typing context wrapped
(``RememberingTyping``) for the duration of the pass: a question it asked before, for a function
compiled with the same flags, gets the signature it got then, without the search.  What it remembers:

- only calls to registered functions and number classes (``operator.mul``, ``bool``, ``range``,
  ``np.int64(x)``...), and array stores (``a[i] = x``).  A call to another numba function (a
  ``Dispatcher``: numba keeps its own table of compiled signatures) and methods are asked each time;
- only answers whose implementation numba looks up by the function itself, from a template found the
  same way every time.  An ``@overload``'s answer compiles the overload, for the flags of the function
  being compiled, and points numba's lowering at that compile; an intrinsic's likewise.  Those are asked
  each time, as numba asks them;
- by the function's *type*: numba makes a new one when a library registers more templates for it
  (``types.Function.augment``), so a question asked again then finds nothing remembered;
- by the compile's flags (a table for each set of flags: three for our kernels).  A failure is never
  remembered (it raises again, the same way).

numba's lowering then asks an operator's type for the same signature once more, for each ``a * b``, ``a[i]`` and
``a[i] = x`` it lowers: ``NativeLoweringRemembering`` lowers with a ``RememberingLower``, where those answer from
memory too (596 questions in the jeep's first frame, 501 from memory: 20.59 -> 20.26 billion instructions, 0.98x).

The memory lives on the typing context (``Resolutions``, ``resolutions_of``), as long as it does.
Counted with valgrind (instructions), the jeep's cold first frame in one process: 26.77 -> 25.04 billion
(0.94x); the same frame the command line's way 0.91x the time (four alternating pairs, medians 3.45 / 3.78
s).  The LLVM code is numba's own, instruction for instruction (``tests/test_remembered_typing.py``).
"""
from __future__ import annotations

import operator
from contextlib import contextmanager
from dataclasses import dataclass, field

from numba.core import targetconfig, types
from numba.core.compiler_machinery import register_pass
from numba.core.lowering import Lower
from numba.core.typed_passes import NativeLowering, NopythonTypeInference

#: Where ``resolutions_of`` keeps a typing context's memory (an attribute of the context).
ATTRIBUTE = "tweenlab_resolutions"


@dataclass
class Resolutions:
    """What one typing context resolved, by the flags of the compiles that asked: ``tables`` is a list of
    ``(flags, {(function type, argument types, keyword items): signature})``; ``asked`` and ``remembered`` count
    the questions that could be remembered, and those answered from memory."""

    tables: list = field(default_factory=list)
    asked: int = 0
    remembered: int = 0
    #: The same for the lowering's questions (``RememberingLower``): a list of ``(flags, {(function type, argument
    #: types, keyword items): signature})``, and the counts.
    call_type_tables: list = field(default_factory=list)
    call_types_asked: int = 0
    call_types_remembered: int = 0

    def table_for(self, flags, tables: list | None = None) -> dict:
        """The table of ``tables`` (``self.tables`` by default) for the compiles whose flags equal ``flags`` (numba's
        ``Flags`` compare their options)."""
        tables = self.tables if tables is None else tables
        for known, table in tables:
            if known == flags:
                return table
        table = {}
        tables.append((flags.copy(), table))
        return table


def resolutions_of(context) -> Resolutions:
    """The ``Resolutions`` of numba typing context ``context`` (made the first time)."""
    resolutions = getattr(context, ATTRIBUTE, None)
    if resolutions is None:
        resolutions = Resolutions()
        setattr(context, ATTRIBUTE, resolutions)
    return resolutions


def _rememberable_type(context, function):
    """The numba type under which a call to ``function`` may be remembered, or None: a registered function's
    ``types.Function`` (from the Python object, e.g. ``operator.mul``, or the type itself) or a number class."""
    if isinstance(function, (types.Function, types.NumberClass)):
        return function
    if isinstance(function, types.Type):
        return None  # a dispatcher, a method, a first-class function...: asked each time
    try:
        function_type = context._lookup_global(function)
    except TypeError:  # an unhashable object
        return None
    return function_type if isinstance(function_type, types.Function) else None


def _plain_answer(function_type, signature) -> bool:
    """Whether numba finds ``signature``'s implementation by the function itself (a number class, or a template
    whose implementation key is the function's key): the same whichever compile asked, so it may be remembered."""
    if isinstance(function_type, types.NumberClass):
        return True
    return function_type._impl_keys.get(signature.args, None) == function_type.typing_key


def _answer_remembered(table: dict, key: tuple, function_type, resolve) -> tuple:
    """``(signature, from_memory)``: ``table[key]`` where the question was asked before (``from_memory`` True), else
    ``resolve()``, kept in ``table`` when it is a plain answer (``_plain_answer``; a failure raises, and is not
    kept).  ``from_memory`` is None when ``key`` cannot be remembered (an unhashable argument type)."""
    try:
        signature = table.get(key)
    except TypeError:
        return resolve(), None
    if signature is not None:
        return signature, True
    signature = resolve()
    if signature is not None and _plain_answer(function_type, signature):
        table[key] = signature
    return signature, False


class RememberingTyping:
    """numba's typing context ``context``, for one function's type inference, with ``resolve_function_type`` and
    ``resolve_setitem`` answering from ``table`` what they resolved before; everything else is the context's."""

    def __init__(self, context, resolutions: Resolutions, table: dict):
        self._context = context
        self._resolutions = resolutions
        self._table = table

    def __getattr__(self, name):
        return getattr(self._context, name)

    def _remembered(self, function_type, arguments: tuple, keywords: tuple, resolve):
        if function_type is None:
            return resolve()
        signature, from_memory = _answer_remembered(self._table, (function_type, arguments, keywords), function_type,
                                                    resolve)
        if from_memory is not None:
            self._resolutions.asked += 1
            self._resolutions.remembered += from_memory
        return signature

    def resolve_function_type(self, func, args, kws):
        context = self._context
        return self._remembered(_rememberable_type(context, func), tuple(args), tuple(kws.items()) if kws else (),
                                lambda: context.resolve_function_type(func, args, kws))

    def resolve_setitem(self, target, index, value):
        context = self._context
        return self._remembered(_rememberable_type(context, operator.setitem), (target, index, value), (),
                                lambda: context.resolve_setitem(target, index, value))


@register_pass(mutates_CFG=True, analysis_only=False)
class NopythonTypeInferenceRemembering(NopythonTypeInference):
    """numba's ``NopythonTypeInference``, asking a ``RememberingTyping`` of the compile's typing context."""

    _name = "tweenlab_nopython_type_inference_remembering"

    def run_pass(self, state):
        context = state.typingctx
        resolutions = resolutions_of(context)
        state.typingctx = RememberingTyping(context, resolutions, resolutions.table_for(state.flags))
        try:
            return super().run_pass(state)
        finally:
            state.typingctx = context


class RememberingLower(Lower):
    """numba's lowering, where an operator's signature is asked again from memory.  To lower ``a * b``, ``a[i]`` or
    ``a[i] = x``, numba's ``Lower`` asks the operator's function type for its signature once more
    (``get_call_type``, the search over its templates that type inference made), though type inference found it:
    in the jeep's first frame 596 questions, 55 of them distinct.  Here each of those three lowers with the
    operator's ``get_call_type`` answering from a table of the compile's flags (``Resolutions.call_type_tables``)
    what it answered before, for plain answers only (``_plain_answer``), as type inference remembers; a failure is
    asked again.  The answer is the function type's own: it is only not searched for twice."""

    def lower_binop(self, resty, expr, op):
        with self._call_types_remembered(op):
            return super().lower_binop(resty, expr, op)

    def lower_getitem(self, resty, expr, value, index, signature):
        with self._call_types_remembered(operator.getitem):
            return super().lower_getitem(resty, expr, value, index, signature)

    def lower_setitem(self, target_var, index_var, value_var, signature):
        with self._call_types_remembered(operator.setitem):
            return super().lower_setitem(target_var, index_var, value_var, signature)

    @contextmanager
    def _call_types_remembered(self, function):
        """For the block: ``get_call_type`` of ``function``'s numba type (a ``types.Function``) answering from memory.
        NB: an attribute of that one type object, which numba shares between compiles, removed after the block; the
        compile lock keeps other compiles out meanwhile, and a compile nested in the block (an implementation may
        compile a helper) finds the attribute there and leaves it."""
        context = self.context.typing_context
        function_type = context.resolve_value_type(function)
        flags = targetconfig.ConfigStack.top_or_none()
        if not isinstance(function_type, types.Function) or flags is None or "get_call_type" in vars(function_type):
            yield
            return
        resolutions = resolutions_of(context)
        table = resolutions.table_for(flags, resolutions.call_type_tables)
        ask = function_type.get_call_type  # the search over its templates (the class's method)

        def get_call_type(typing_context, args, kws):
            key = (function_type, tuple(args), tuple(kws.items()) if kws else ())
            signature, from_memory = _answer_remembered(table, key, function_type,
                                                        lambda: ask(typing_context, args, kws))
            if from_memory is not None:
                resolutions.call_types_asked += 1
                resolutions.call_types_remembered += from_memory
            return signature

        function_type.get_call_type = get_call_type
        try:
            yield
        finally:
            del function_type.get_call_type


@register_pass(mutates_CFG=True, analysis_only=False)
class NativeLoweringRemembering(NativeLowering):
    """numba's ``NativeLowering``, lowering with a ``RememberingLower``."""

    _name = "tweenlab_native_lowering_remembering"

    @property
    def lowering_class(self):
        return RememberingLower
