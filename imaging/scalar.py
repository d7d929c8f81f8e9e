"""The smaller and the larger of two numbers, for numba code: Python's ``min(a, b)`` and ``max(a, b)``.

numba's own ``min`` and ``max`` compile a function of their own for each signature they are called with, and
turn it into machine code, though every caller inlines it: the rasterizer's stages call them with six
signatures (integers and floats, two and three arguments), 0.2 s of the jeep's cold first frame.  These two are ``@inner_inlined``: their callers
inline their LLVM code, and they make no machine code of their own.

Python's rule, which numba's follows: ``min(a, b)`` is ``b`` when ``b < a``, else ``a`` (so ``a`` when either is
NaN); ``max(a, b)`` is ``b`` when ``b > a``, else ``a``.  Of an integer and a float, the float type (numba
unifies the two).  ``min(a, b, c)`` is ``smaller(smaller(a, b), c)``, as Python takes its arguments in turn.
"""
from __future__ import annotations

from .compiled import inner_inlined


@inner_inlined
def smaller(a, b):
    """``min(a, b)``: ``b`` when ``b < a``, else ``a``."""
    return b if b < a else a


@inner_inlined
def larger(a, b):
    """``max(a, b)``: ``b`` when ``b > a``, else ``a``."""
    return b if b > a else a
