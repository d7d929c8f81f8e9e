"""One module per subcommand; each defines ``register(subparsers)`` that adds its parser and sets ``run``."""


#: Seconds a cold compile of the kernels takes on the 2-core reference machine (compiling on both cores:
#: ``tweenlab.compile_ahead``), for the notice: the README's first command cold less the same warm, 1.5-3.4 s in
#: the fifteenth session (docs/raster-speed.md).
COLD_COMPILE_SECONDS = 3
#: Functions named in the line about a partial compile (after an edit), before "and N more".
NAMES_SHOWN = 8


def compile_notice(*dispatchers, ahead: tuple[str, ...] = ("front-end",)) -> bool:
    """Print one line on stderr when numba will compile (its cache holds no machine code for the
    rasterizer's tile kernel, or for any of ``dispatchers``); nothing with ``NUMBA_DISABLE_JIT=1``.
    The line says what: the kernels, once, on a machine whose cache holds none of them; else the functions
    that will compile, by name (after an edit, those it changed: ``kernel_cache.kernels_to_compile``).
    Then compile on two cores at once (``tweenlab.compile_ahead``: the tile kernel here, the ``ahead``
    jobs in a helper process).  Returns whether it printed.  The command line's start ends here
    (``cli.start_collecting``): a command that compiles is marked so (``compiles=True``) and calls this."""
    import sys

    import numba

    from raster import tiles
    from imaging import kernel_cache

    from ..cli import start_collecting

    wanted = (*tiles.TILE_KERNEL, *dispatchers)
    pending = [] if numba.config.DISABLE_JIT else kernel_cache.kernels_to_compile(wanted)
    if not pending:
        start_collecting()
        return False
    everything = {id(kernel) for kernel in kernel_cache.kernels_to_compile(wanted, cached=lambda kernel: False)}
    if len(pending) < len(everything):
        names = [_kernel_name(kernel) for kernel in reversed(pending)]
        if len(names) > NAMES_SHOWN:
            names[NAMES_SHOWN:] = [f"and {len(names) - NAMES_SHOWN} more"]
        functions = "function" if len(pending) == 1 else "functions"
        print(f"compiling the {len(pending)} numba {functions} not in the cache (new or changed): {', '.join(names)}",
              file=sys.stderr)
    else:
        print(f"compiling tweenlab's kernels for this machine (once, ~{COLD_COMPILE_SECONDS} s)", file=sys.stderr)
    from ..compile_ahead import compile_ahead

    try:
        compile_ahead(ahead)  # its compiles with the collector off too, and then frozen
    finally:
        start_collecting()
    return True


def _kernel_name(kernel) -> str:
    """``stages.interpolate``: a kernel by its module's last name and its own."""
    function = getattr(kernel, "py_func", kernel)
    return f"{function.__module__.rsplit('.', 1)[-1]}.{function.__name__}"
