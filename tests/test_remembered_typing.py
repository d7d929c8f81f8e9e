"""imaging.remembered_typing: a resolution remembered is the one numba makes, only plain answers are remembered, by the
function's type and the compile's flags, and a function compiles to the LLVM code numba's own compiler makes of it."""
from __future__ import annotations

import operator
import re
import types as types_module

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba.core import compiler, targetconfig, types
from numba.core.registry import cpu_target
from numba.extending import models, overload, register_model

from imaging.lean_pipeline import LeanCompiler
from imaging.remembered_typing import RememberingLower, RememberingTyping, Resolutions, _plain_answer, resolutions_of

JIT = not numba.config.DISABLE_JIT
pytestmark = pytest.mark.skipif(not JIT, reason="with NUMBA_DISABLE_JIT=1 nothing is compiled")

NUMBERS = [types.int8, types.uint8, types.int32, types.int64, types.uint64, types.float32, types.float64,
           types.boolean, types.complex128]
OPERATORS = [operator.add, operator.sub, operator.mul, operator.truediv, operator.floordiv, operator.mod,
             operator.lt, operator.le, operator.eq, operator.ne, operator.gt, operator.ge, operator.and_,
             operator.or_, operator.lshift, operator.pow]


def _context():
    context = cpu_target.typing_context
    context.refresh()
    return context


def _answer(typing, function, arguments):
    """The signature ``typing`` (numba's context, or a ``RememberingTyping``) gives the call, or the exception's type
    if it raises."""
    try:
        return typing.resolve_function_type(function, arguments, {})
    except Exception as error:  # noqa: BLE001 (the answer compared is the kind of failure)
        return type(error)


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(OPERATORS), st.sampled_from(NUMBERS), st.sampled_from(NUMBERS))
def test_an_operator_resolves_as_numba_resolves_it_the_first_time_and_when_remembered(function, left, right):
    context = _context()
    resolutions = Resolutions()
    typing = RememberingTyping(context, resolutions, {})
    expected = _answer(context, function, (left, right))
    first = _answer(typing, function, (left, right))
    again = _answer(typing, function, (left, right))
    assert first == expected and again == expected
    if not isinstance(expected, type):  # a signature: the second answer came from memory
        assert resolutions.remembered == 1


def test_casts_and_array_stores_are_remembered_as_numba_resolves_them():
    context = _context()
    resolutions = Resolutions()
    typing = RememberingTyping(context, resolutions, {})
    cast = types.NumberClass(types.int64)
    array = types.Array(types.float64, 1, "C")
    for _ in range(2):
        assert typing.resolve_function_type(cast, (types.float64,), {}) == \
            context.resolve_function_type(cast, (types.float64,), {})
        assert typing.resolve_setitem(array, types.int64, types.float32) == \
            context.resolve_setitem(array, types.int64, types.float32)
    assert resolutions.asked == 4 and resolutions.remembered == 2


def _overloaded(x):
    return x


@overload(_overloaded)
def _overload_overloaded(x):
    if isinstance(x, types.Float):
        return lambda x: x * 2.0
    return None


@numba.njit
def _a_numba_function(x):
    return x + 1.0


def test_overloads_dispatchers_and_failures_are_asked_each_time():
    """An ``@overload``'s answer points numba's lowering at a compile made for the asking compile's flags, a
    dispatcher keeps its own table, and a failure must fail again: none of them is remembered."""
    context = _context()
    resolutions = Resolutions()
    table = {}
    typing = RememberingTyping(context, resolutions, table)
    for _ in range(2):
        assert typing.resolve_function_type(_overloaded, (types.float64,), {}).return_type == types.float64
        assert typing.resolve_function_type(types.Dispatcher(_a_numba_function), (types.float64,), {}) \
            .return_type == types.float64
        with pytest.raises(numba.core.errors.TypingError):
            typing.resolve_function_type(operator.add, (types.unicode_type, types.float64), {})
    assert table == {} and resolutions.remembered == 0


def test_a_table_per_set_of_flags():
    resolutions = Resolutions()
    flags = compiler.Flags()
    same = compiler.Flags()
    checked = compiler.Flags()
    checked.boundscheck = True
    assert resolutions.table_for(flags) is resolutions.table_for(same)
    assert resolutions.table_for(checked) is not resolutions.table_for(flags)
    assert len(resolutions.tables) == 2


class _Nothing(types.Opaque):
    """A type no operator knows, for a template registered by the test."""


register_model(_Nothing)(models.OpaqueModel)


def test_templates_registered_later_make_a_new_function_type_so_nothing_stale_is_remembered():
    """numba augments a function's type when a library registers more templates for it: a question asked before
    is then a different key, and is resolved afresh."""
    context = _context()
    typing = RememberingTyping(context, Resolutions(), {})
    assert typing.resolve_function_type(operator.add, (types.float64, types.float64), {}) is not None
    before = context._lookup_global(operator.add)
    nothing = _Nothing("nothing_for_test_remembered_typing")

    @overload(operator.add)
    def _add_nothings(a, b):
        if a == nothing and b == nothing:
            return lambda a, b: a
        return None

    context.refresh()
    after = context._lookup_global(operator.add)
    assert after != before and len(after.templates) > len(before.templates)
    assert typing.resolve_function_type(operator.add, (nothing, nothing), {}).return_type == nothing


def arithmetic(values, out):
    """Integers, floats, comparisons, casts, truth tests and stores: the operations the memory answers."""
    total = 0.0
    count = np.int64(0)
    for k in range(values.shape[0]):
        value = values[k]
        if value > 0.5 and k % 3 != 1:
            total += value * value - 1.0 / (value + 2.0)
            count += (k << 1) - (k >> 1)
        out[k] = np.float32(total) if count else np.float32(-value)
    return total + np.float64(count)


#: The same code as another function: a second dispatcher, whose type inference asks what the first one's asked.
arithmetic_again = types_module.FunctionType(arithmetic.__code__, arithmetic.__globals__, "arithmetic_again")


def _llvm_without_unique_ids(dispatcher) -> str:
    """The function's LLVM code, without the per-dispatcher numbers and addresses in mangled names."""
    return re.sub(r"B\d+v\d+|0x[0-9a-f]+", "_", dispatcher.inspect_llvm(dispatcher.signatures[0]))


def test_a_function_typed_from_memory_compiles_to_the_llvm_code_numbas_own_compiler_makes():
    """The second function asks what the first asked: its answers come from memory, and its LLVM code is what
    numba's own compiler makes of it, instruction for instruction, as are its numbers."""
    values = np.linspace(0.0, 1.5, 40)
    resolutions = resolutions_of(_context())
    lean_first = numba.njit(pipeline_class=LeanCompiler)(arithmetic)
    lean_first(values, np.zeros(40, np.float32))
    remembered_before, lowered_before = resolutions.remembered, resolutions.call_types_remembered
    lean = numba.njit(pipeline_class=LeanCompiler)(arithmetic_again)
    numbas = numba.njit(pipeline_class=compiler.Compiler)(arithmetic_again)
    out_lean, out_numbas = np.zeros(40, np.float32), np.zeros(40, np.float32)
    assert lean(values, out_lean) == numbas(values, out_numbas) == arithmetic_again(values, np.zeros(40, np.float32))
    assert np.array_equal(out_lean, out_numbas)
    assert resolutions.remembered - remembered_before >= 20
    assert resolutions.call_types_remembered - lowered_before >= 10  # its lowering asked from memory too
    assert _llvm_without_unique_ids(lean) == _llvm_without_unique_ids(numbas)


def _lowering_in(context):
    """What ``RememberingLower._call_types_remembered`` reads of the lowering: its target context's typing context."""
    return types_module.SimpleNamespace(context=types_module.SimpleNamespace(typing_context=context))


def _call_type(function_type, context, arguments):
    """``function_type.get_call_type``'s answer, or the exception's type if it raises."""
    try:
        return function_type.get_call_type(context, arguments, {})
    except Exception as error:  # noqa: BLE001 (the answer compared is the kind of failure)
        return type(error)


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(OPERATORS + [operator.getitem]), st.sampled_from(NUMBERS + [types.float64[:]]),
       st.sampled_from(NUMBERS))
def test_the_lowering_asks_an_operators_signature_again_from_memory_and_gets_numbas_answer(function, left, right):
    """In the lowering's block, an operator's ``get_call_type`` answers the first time and the second as its templates
    do; a signature's second answer comes from memory, a failure is asked again; after the block the function type is
    as it was."""
    context = _context()
    function_type = context.resolve_value_type(function)
    expected = _call_type(function_type, context, (left, right))
    resolutions = resolutions_of(context)
    with targetconfig.ConfigStack().enter(compiler.Flags()):
        with RememberingLower._call_types_remembered(_lowering_in(context), function):
            assert "get_call_type" in vars(function_type)
            first = _call_type(function_type, context, (left, right))
            remembered_before = resolutions.call_types_remembered
            again = _call_type(function_type, context, (left, right))
    assert first == expected and again == expected
    plain = not isinstance(expected, type) and _plain_answer(function_type, expected)
    assert resolutions.call_types_remembered - remembered_before == (1 if plain else 0)
    assert "get_call_type" not in vars(function_type)


def test_the_lowerings_memory_is_taken_off_the_function_type_when_the_block_fails_and_is_one_per_flags():
    context = _context()
    function_type = context.resolve_value_type(operator.mul)
    resolutions = resolutions_of(context)
    checked = compiler.Flags()
    checked.boundscheck = True
    with pytest.raises(ZeroDivisionError):
        with targetconfig.ConfigStack().enter(checked):
            with RememberingLower._call_types_remembered(_lowering_in(context), operator.mul):
                function_type.get_call_type(context, (types.int64, types.int64), {})
                raise ZeroDivisionError
    assert "get_call_type" not in vars(function_type)
    table = resolutions.table_for(checked, resolutions.call_type_tables)
    assert (function_type, (types.int64, types.int64), ()) in table
    assert table is not resolutions.table_for(compiler.Flags(), resolutions.call_type_tables)
    with RememberingLower._call_types_remembered(_lowering_in(context), operator.mul):  # outside a compile: no memory
        assert "get_call_type" not in vars(function_type)
