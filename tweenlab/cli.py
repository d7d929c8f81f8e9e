"""The ``tweenlab`` command: subcommands, and one policy for errors.

Every error the project raises for bad input is a ``ValueError`` subclass whose
message names the file, field, index or value; here it becomes one line on
stderr and exit status 2, never a traceback.  Unreadable or missing files
(``OSError``) and running out of memory (``MemoryError``, numpy's ``_ArrayMemoryError`` included)
are treated the same way; a usage error is one line plus "see --help", not argparse's usage block;
characters that would break the line (a newline in a file name) are shown escaped, as ``repr`` does;
warnings are one line each.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings

from . import __version__

#: Subcommand modules under tweenlab.commands, in the order ``--help`` lists them.
COMMANDS = ("experiment", "render", "render_model", "resize", "compare_upscale", "plot", "info", "sweep")

EXIT_BAD_INPUT = 2

# numba's OpenMP workers spin while idle by default; on a 2-core laptop a spinning worker takes the core
# its own master needs, and every parallel region then waits for a scheduler tick. The command line owns
# its process, so it asks for sleeping workers before numba starts them (a user's setting wins).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
# numba formats an error message for every overload it tries and rejects while typing, thousands in a cold
# compile. Where colorama is installed (not a dependency of numba or ours; tqdm and pytest bring it on
# Windows), each goes through colorama's terminal set-up, which asks the system whether stdout and stderr are
# terminals, though numba's default scheme has no colours, only bold. Plain messages: the jeep's cold first
# frame in 0.97x the CPU (medians 5.73 s against 5.93 s, four alternating pairs on a quiet machine; the pairs
# 0.93-1.01x). numba reads the setting when it is imported.
os.environ.setdefault("NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING", "1")


class ProbeLeftOut:
    """An import hook that keeps one optional package out of one of numba's probes for it: the import of ``name``
    made by ``function`` of numba's module ``module`` fails, once, and then the hook removes itself; any other
    import of ``name`` is untouched.  The command line owns its process, so it installs one for each probe of
    ``PROBES_LEFT_OUT`` (numba makes them when it is imported or first loads its implementations)."""

    name = module = function = ""

    def find_spec(self, name, path=None, target=None):
        if name != self.name:
            return None
        frame = sys._getframe(1)
        while frame is not None:
            if frame.f_code.co_name == self.function and frame.f_globals.get("__name__") == self.module:
                sys.meta_path.remove(self)
                raise ImportError(f"{self.name} left out of numba's probe in {self.module} "
                                  f"(tweenlab.cli.{type(self).__name__})")
            frame = frame.f_back
        return None


class NoBlasProbe(ProbeLeftOut):
    """``scipy`` kept out of numba's BLAS probe.  When numba first loads its implementations (the first
    compile, or the first kernel loaded from the cache), its ``numba.np.arraymath`` imports ``scipy.linalg`` where
    scipy is installed (our ``[test]`` extra brings it), to see whether BLAS is there: 0.19-0.25 s of every
    command's start on the 2-core machine, a fifth of a warm start.  The probe only chooses how numba code
    computes ``np.correlate``'s and ``np.convolve``'s inner products, which tweenlab's kernels do not use
    (``np.dot`` in numba code still imports scipy when it is compiled).  The hook refuses ``scipy`` itself, which
    Python imports first, so that with ``NoScipyVersionCheck`` numba's start imports no part of scipy."""

    name, module, function = "scipy", "numba.np.arraymath", "_check_blas"


class NoScipyVersionCheck(ProbeLeftOut):
    """``scipy`` kept out of numba's check of the versions it needs.  ``import numba`` imports ``scipy``, where it is
    installed, only to refuse a scipy older than 1.0 (our extras that bring it ask for 1.11): 0.011-0.015 s of every
    command's start on the 2-core machine, before the compile helper is forked.  tweenlab imports scipy where it
    uses it (``imaging.compare``'s scipy upscalers)."""

    name, module, function = "scipy", "numba", "_ensure_critical_deps"


class NoCffiProbe(ProbeLeftOut):
    """``cffi`` kept out of numba's cffi support.  When numba loads its typing registries, its
    ``numba.core.typing.cffi_utils`` imports ``cffi`` where it is installed (``cryptography`` brings it) and makes
    an ``FFI``, which imports cffi's C parser: 0.02-0.03 s of every command's start on the 2-core machine, before
    the compile helper is forked.  Then every value numba types without a rule of its own is asked whether it is a
    cffi function.  tweenlab's kernels call no cffi function (numba code calling one would fail to compile in
    this process)."""

    name, module, function = "cffi", "numba.core.typing.cffi_utils", "<module>"


class NoYamlWithoutConfigFile(ProbeLeftOut):
    """``yaml`` kept out of numba's start where there is no numba configuration file.  ``import numba`` imports
    ``yaml`` (PyYAML, installed here as a dependency of dask) only to read a ``.numba_config.yaml`` in the current
    folder, numba's file of settings: 0.025 s on the 2-core machine timed alone, before the compile helper is forked
    (``import numba`` took 0.391 s of CPU without it against 0.404 s, medians of 20 alternating in a slow spell).
    Where that file is there, ``yaml`` is imported as before and numba reads the file."""

    name, module, function = "yaml", "numba.core.config", "<module>"
    #: numba's configuration file, in the current folder (numba's documentation, "Environment variables").
    CONFIG_FILE = ".numba_config.yaml"

    def find_spec(self, name, path=None, target=None):
        if name == self.name and os.path.isfile(self.CONFIG_FILE):
            sys.meta_path.remove(self)  # numba reads the file: yaml as usual
            return None
        return super().find_spec(name, path, target)


#: The probes the command line leaves out.
PROBES_LEFT_OUT = (NoBlasProbe, NoScipyVersionCheck, NoCffiProbe, NoYamlWithoutConfigFile)


class NoExtensionSearchWithoutExtensions:
    """numba's search for its extensions skipped where no installed package declares one.  When numba first loads
    its implementations, ``numba.core.entrypoints.init_all`` asks ``importlib.metadata`` for the entry points of
    every installed package, to run those of the group ``numba_extensions``: 0.03-0.04 s on the 2-core machine
    (about 200 packages) timed alone, and numba's set-up before the compile helper is forked took 0.186 s of CPU
    without it against 0.195 s (medians of 12 alternating).  This import hook lets numba import that module,
    then looks for the group itself, in the ``entry_points.txt`` of the packages in ``sys.path``'s folders
    (0.004 s), and where none names it marks numba's extensions as loaded: numba would have found nothing to
    load.  Where one does, or where ``sys.path`` holds a zip file (whose packages it does not read), numba
    searches as usual."""

    module = "numba.core.entrypoints"
    group = "numba_extensions"

    def find_spec(self, name, path=None, target=None):
        if name != self.module:
            return None
        sys.meta_path.remove(self)  # once, and numba's own finders find the module
        from importlib.util import find_spec

        spec = find_spec(name)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        run_module = spec.loader.exec_module

        def exec_module(module):
            run_module(module)
            if not self.extensions_may_be_installed():
                module._already_initialized = True  # (numba's flag: init_all then returns at once)

        spec.loader.exec_module = exec_module
        return spec

    @classmethod
    def extensions_may_be_installed(cls) -> bool:
        """Whether a package in ``sys.path``'s folders declares an entry point of numba's group, or ``sys.path`` has
        a zip file, whose packages this does not read."""
        for folder in sys.path:
            if os.path.isfile(folder):
                return True
            try:
                names = os.listdir(folder or ".")
            except OSError:
                continue
            for name in names:
                if name.endswith((".dist-info", ".egg-info")):
                    try:
                        with open(os.path.join(folder or ".", name, "entry_points.txt"), encoding="utf-8",
                                  errors="replace") as declared:
                            if cls.group in declared.read():
                                return True
                    except OSError:
                        continue
        return False


#: The import hooks the command line installs for numba's start: the probes it leaves out, and the search spared.
START_UP_HOOKS = (*PROBES_LEFT_OUT, NoExtensionSearchWithoutExtensions)


def _leave_out_probes() -> None:
    """Each of ``START_UP_HOOKS``, unless numba has imported its module already (made the probe, or the search's
    module) or the hook is there."""
    for kind in START_UP_HOOKS:
        if kind.module not in sys.modules and not any(isinstance(hook, kind) for hook in sys.meta_path):
            sys.meta_path.insert(0, kind())


_leave_out_probes()


def one_line(text: str) -> str:
    """``text`` with every non-printable character (newline, tab, escape...) escaped as ``repr`` shows it."""
    return "".join(character if character.isprintable() else repr(character)[1:-1] for character in str(text))


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (and exit status 2) ending in "see --help"."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {one_line(message)}; see {self.prog} --help\n")


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    return f"tweenlab: warning: {one_line(message)}\n"


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="tweenlab",
        description="Keyframe interpolation you can see, read and measure: in-betweening, rendering, resampling.",
    )
    parser.add_argument("--version", action="version", version=f"tweenlab {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"tweenlab.commands.{name}").register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    previous, warnings.formatwarning = warnings.formatwarning, _one_line_warning
    try:
        return _main(argv)
    finally:
        warnings.formatwarning = previous


def _import_failed(prefix: str, error: ImportError) -> int:
    """A package we need is missing or broken: one line naming it and the fix (``tweenlab.import_failures``)."""
    from .import_failures import import_failure_line

    line = import_failure_line(error)
    if line is None:  # an import of our own code failed: a bug, shown in full
        raise error
    print(f"{prefix}: error: {one_line(line)}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)  # may import raster: tweenlab.lazy_names
    except ImportError as error:
        return _import_failed("tweenlab", error)
    if not getattr(args, "run", None):
        parser.print_help()
        return 0
    if not getattr(args, "compiles", False):
        start_collecting()  # (a command that compiles does, once it has compiled: commands.compile_notice)
    try:
        with warnings.catch_warnings():
            # A warning is for the user: one plain line naming the command, not our source line.
            warnings.showwarning = lambda message, category, *_, **__: print(
                f"tweenlab {args.command}: warning: {one_line(message)}", file=sys.stderr)
            return int(args.run(args) or 0)
    except (ValueError, OSError) as error:
        print(f"tweenlab {args.command}: error: {one_line(error)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ImportError as error:
        return _import_failed(f"tweenlab {args.command}", error)
    except MemoryError as error:
        detail = f" ({one_line(error)})" if str(error) else ""
        print(f"tweenlab {args.command}: error: out of memory{detail}; ask for less (smaller sizes, fewer frames)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"tweenlab {args.command}: interrupted", file=sys.stderr)
        return 130


def run_program() -> int:
    """The ``tweenlab`` program (its console script and ``python -m tweenlab``): ``main`` on ``sys.argv``, Python's
    garbage collector off while the command starts (``start_collecting``), then ``skip_final_collection`` before the
    interpreter exits.  Tests call ``main``."""
    import gc

    gc.disable()
    status = main()
    skip_final_collection()
    return status


def start_collecting() -> None:
    """The end of the command line's start, which ``run_program`` makes with the collector off: every object made so
    far (the modules imported, numba's registries; for a command that compiles, its kernels) moves to the
    collector's permanent generation (``gc.freeze``), where no collection walks it, and the collector is on again.
    A command that compiles calls it once it has (``commands.compile_notice``, or where it renders nothing), any
    other before it runs; nothing when the collector is on (``main`` called by a test or another program).

    The imports of a first frame set off about 220 collections (numpy, numba and its registries, ours), which walk
    the modules' objects again and again: 0.04-0.07 s of the jeep's cold first frame on the 2-core machine (Zen 5,
    ``gc.callbacks`` timing them), all of it before the compile helper is forked, while the other core waits."""
    import gc

    if not gc.isenabled():
        gc.freeze()
        gc.enable()


def skip_final_collection() -> None:
    """At the end of a process, once its work is done: flush stdout and stderr, then move every object to
    the garbage collector's permanent generation (``gc.freeze``), so that the collection Python runs as it
    exits does not walk them.  A process that compiled or loaded numba kernels holds millions of objects
    (numba's types and IR, LLVM's handles); walking them took 0.2-0.7 s of every command's wall time on
    the 2-core machine, 0.04-0.06 s frozen.  Objects are still freed as their last reference goes; only
    reference cycles stay (the process's memory goes back to the system with it).  NB: only at the end of a
    process: every output is closed by then (``imaging.atomic_output``)."""
    import gc

    sys.stdout.flush()
    sys.stderr.flush()
    gc.freeze()


if __name__ == "__main__":
    sys.exit(run_program())
