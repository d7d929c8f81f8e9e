"""Calling a numba function through the address of its machine code: a *pass* (``@inner_pass``).

When a numba function calls another by name, numba links the callee's LLVM code into the caller's
module and turns the whole into machine code again: an edit to the callee recompiles the caller
too, and the callee's machine code is made once more inside every caller.  The rasterizer's tile
kernel (``raster.tiles.raster_tile_list``) calls two passes, which hold the per-pixel work; linked,
an edit to one stage of the shading pass recompiled the tile kernel too, the largest compile after
such an edit (1.44 s of 3.7 s on the 2-core Zen 3 machine, 0.54 s of it the machine code of both
passes made again).

A pass is instead compiled with machine code of its own (``imaging.compiled.inner_pass``), and its
caller gets the address of that code as a number (``pass_address``, on the Python side) and calls it
there (``call_pass``, in numba code), with numba's own calling convention: the arguments as numba
passes them, an exception raised in the pass raised in the caller.  The caller's code does not
depend on the pass's, so an edit to the pass recompiles the pass alone, and a cached caller loads.

The address is only as right as its types: ``pass_address`` compiles the pass for the numba types of
example ``arguments``, which must be those the caller's ``call_pass`` gives it (the caller does not
check; ``tests/test_pass_calls.py`` checks the rasterizer's).  Cost: one indirect call per call, no
inlining across it (a pass is a whole loop over a tile).

With ``NUMBA_DISABLE_JIT=1`` the "address" is the Python function itself, and ``call_pass`` calls it.
"""
from __future__ import annotations

from numba import config, typeof, types
from numba.core import cgutils
from numba.extending import intrinsic


def pass_address(dispatcher, arguments: tuple):
    """The address (an int) of ``dispatcher``'s machine code for the numba types of ``arguments`` (compiling it, or
    loading it from the cache, the first time), for ``call_pass``; with the JIT off, the function itself."""
    if config.DISABLE_JIT:
        return dispatcher
    signature = tuple(typeof(argument) for argument in arguments)
    dispatcher.compile(signature)  # (returns at once when it is compiled already)
    compiled = dispatcher.overloads[signature]
    if compiled.signature.return_type != types.none:
        raise TypeError(f"{dispatcher.py_func.__qualname__} returns {compiled.signature.return_type}: "
                        "call_pass calls passes that return nothing")
    address = compiled.library.get_pointer_to_function(compiled.fndesc.mangled_name)
    if not address:
        raise TypeError(f"{dispatcher.py_func.__qualname__} has no machine code of its own: "
                        "compile it as an @inner_pass (imaging.compiled)")
    return address


def _call_pass_python(address, arguments):
    return address(*arguments)


@intrinsic
def _call_pass_numba(typingctx, address, arguments):
    """numba's code for ``call_pass``: the address made a function pointer of numba's calling convention for the
    argument types, called; its status checked (an exception in the pass returns from here with it)."""
    if not isinstance(address, types.Integer) or not isinstance(arguments, types.BaseTuple):
        return None

    def codegen(context, builder, signature, values):
        argument_types = tuple(signature.args[1].types)
        function_type = context.call_conv.get_function_type(types.none, argument_types)
        pointer = builder.inttoptr(values[0], function_type.as_pointer())
        unpacked = cgutils.unpack_tuple(builder, values[1], len(argument_types))
        status, _ = context.call_conv.call_function(builder, pointer, types.none, argument_types, unpacked)
        with cgutils.if_unlikely(builder, status.is_error):
            context.call_conv.return_status_propagate(builder, status)
        return context.get_dummy_value()

    return types.none(address, arguments), codegen


#: ``call_pass(address, arguments)``: call the pass whose machine code is at ``address`` (``pass_address``) with the
#: tuple ``arguments``, from numba code (with the JIT off: ``address(*arguments)``).
call_pass = _call_pass_python if config.DISABLE_JIT else _call_pass_numba
