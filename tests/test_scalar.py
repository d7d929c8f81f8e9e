"""imaging.scalar: ``smaller`` and ``larger`` are Python's ``min`` and ``max`` of two numbers, NaN, infinities and
signed zeros included, compiled (through ``callable_from_python``) and with the JIT off alike."""
from __future__ import annotations

import math
import struct

import numba
from hypothesis import example, given
from hypothesis import strategies as st

from imaging.compiled import callable_from_python
from imaging.scalar import larger, smaller

SMALLER, LARGER = callable_from_python(smaller), callable_from_python(larger)
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)
INT64 = st.integers(min_value=-2**63, max_value=2**63 - 1)
#: The type numba gives the result of an integer and a float (with the JIT off: Python's, the argument's own).
MIXED_TYPE = (int, float) if numba.config.DISABLE_JIT else float


def _same_float(got: float, expected: float) -> bool:
    """The same float, bit for bit (so -0.0 is not 0.0), or both NaN."""
    return (math.isnan(got) and math.isnan(expected)) or struct.pack("<d", got) == struct.pack("<d", expected)


@given(ANY_FLOAT, ANY_FLOAT)
@example(0.0, -0.0)
@example(-0.0, 0.0)
@example(math.nan, 1.0)
@example(1.0, math.nan)
@example(-math.inf, math.inf)
def test_of_two_floats_the_one_python_gives(a, b):
    assert _same_float(SMALLER(a, b), min(a, b))
    assert _same_float(LARGER(a, b), max(a, b))


@given(INT64, INT64)
def test_of_two_integers_the_one_python_gives(a, b):
    assert SMALLER(a, b) == min(a, b)
    assert LARGER(a, b) == max(a, b)


@given(st.integers(min_value=-2**52, max_value=2**52), st.floats(allow_nan=False, allow_infinity=True))
def test_of_an_integer_and_a_float_the_number_python_gives(a, b):
    """(compiled, numba unifies the two types: the integer comes back as a float, exact below 2^53)"""
    assert SMALLER(a, b) == min(a, b) and isinstance(SMALLER(a, b), MIXED_TYPE)
    assert LARGER(b, a) == max(b, a) and isinstance(LARGER(b, a), MIXED_TYPE)
