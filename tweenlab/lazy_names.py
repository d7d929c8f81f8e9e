"""A vocabulary of another package read where it is defined, but imported only when first read.

The rasterizer's option names (``raster.option_names``: texture filters, wraps, shadings) are
defined once, there.  Importing any ``raster`` module runs ``raster/__init__.py``, which loads
numba (about 0.3 s) and the kernels' cache, work that only the commands that render need; the
command line builds every command's parser on every call, so it must not import them then.
``ImportedNames("raster.option_names", "FILTERS")`` is a read-only sequence of those names that
imports the module the first time it is indexed, iterated or asked ``in``: argparse does so only
when it checks a value given for the option or prints a help text (give the option a ``metavar``:
argparse formats the metavar, not the choices, when the option is added).  Nothing is cached
here (``sys.modules`` is the cache), so no state lives in this module.  When the import fails (numba
missing or broken), the ``ImportError`` leaves argparse as it is; ``tweenlab.cli`` turns it into one line
naming the package and the fix (``tweenlab.import_failures``), as it does for the commands' own imports.
"""
from __future__ import annotations

import importlib
from collections.abc import Sequence


class ImportedNames(Sequence):
    """The tuple ``module.attribute``, imported on first use; behaves as that tuple for reading."""

    def __init__(self, module: str, attribute: str):
        self.module, self.attribute = module, attribute

    @property
    def names(self) -> tuple[str, ...]:
        """The tuple itself (imports ``module`` the first time)."""
        return tuple(getattr(importlib.import_module(self.module), self.attribute))

    def __getitem__(self, index):
        return self.names[index]

    def __len__(self) -> int:
        return len(self.names)

    def __iter__(self):
        return iter(self.names)

    def __contains__(self, value) -> bool:
        return value in self.names

    def __eq__(self, other) -> bool:
        if isinstance(other, ImportedNames):
            other = other.names
        return isinstance(other, tuple) and self.names == other

    __hash__ = None  # equal to a tuple, so not hashable as one would be by identity

    def __repr__(self) -> str:
        return f"ImportedNames({self.module!r}, {self.attribute!r})"
