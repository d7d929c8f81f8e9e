"""One module per subcommand; each defines ``register(subparsers)`` that adds its parser and sets ``run``."""


#: Seconds a cold compile of the kernels took on the 2-core reference machine (quiet, compiling on both
#: cores: ``tweenlab.compile_ahead``), for the notice.
COLD_COMPILE_SECONDS = 5


def compile_notice(*dispatchers, ahead: tuple[str, ...] = ("front-end",)) -> bool:
    """Print one line on stderr when numba will compile (its cache holds no machine code for the
    rasterizer's tile kernel, or for any of ``dispatchers``); nothing with ``NUMBA_DISABLE_JIT=1``.
    Then compile on two cores at once (``tweenlab.compile_ahead``: the tile kernel here, the ``ahead``
    jobs in a helper process).  Returns whether it printed."""
    import sys

    import numba

    from raster import tiles
    from imaging.kernel_cache import is_cached

    if numba.config.DISABLE_JIT or all(is_cached(d) for d in (tiles.raster_tile_list, *dispatchers)):
        return False
    print(f"compiling tweenlab's kernels for this machine (once, ~{COLD_COMPILE_SECONDS} s)", file=sys.stderr)
    from ..compile_ahead import compile_ahead

    compile_ahead(ahead)
    return True
