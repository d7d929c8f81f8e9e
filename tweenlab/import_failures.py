"""What the command line says when a package it needs cannot be imported (numba missing or broken, say).

The commands import ``raster`` and ``imaging`` (and through them numba) when they run, or when argparse
first reads a lazily imported vocabulary (``tweenlab.lazy_names``); without this an absent or broken
package would end the command in an ``ImportError`` traceback.  ``import_failure_line`` names the package
that failed and how to fix it, for ``tweenlab.cli`` to print as its one line.  The package is the module
the error names (``ModuleNotFoundError.name``), else the module whose code raised it (the innermost frame
outside importlib's own).  An import of our own packages failing is a bug, not a missing dependency: no
line (``None``), so the traceback shows where.
"""
from __future__ import annotations

#: Our packages: an ImportError raised in them (not in a dependency they import) is a bug to show in full.
OUR_PACKAGES = ("interp", "imaging", "raster", "tweenlab")
#: Import names whose pip name differs (the rest install under their import name).
PIP_NAMES = {"PIL": "Pillow", "cv2": "opencv-python-headless", "skimage": "scikit-image", "yaml": "PyYAML"}


def failed_module(error: ImportError) -> str:
    """The dotted name of the module that could not be imported, or "" when nothing says."""
    if error.name:
        return error.name
    traceback, name = error.__traceback__, ""
    while traceback is not None:
        module = traceback.tb_frame.f_globals.get("__name__", "")
        if module and not module.startswith(("importlib", "_frozen_importlib")):
            name = module
        traceback = traceback.tb_next
    return name


def import_failure_line(error: ImportError) -> str | None:
    """One line: which package failed to import and the pip command that fixes it; ``None`` for our own."""
    module = failed_module(error)
    package = module.split(".")[0]
    if not package or package in OUR_PACKAGES:
        return None
    install = PIP_NAMES.get(package, package)
    if isinstance(error, ModuleNotFoundError) and error.name == package:  # the package itself is absent
        return f"{package} is not installed ({error}); install it: python -m pip install {install}"
    return (f"{package} is installed but fails to import ({type(error).__name__}: {error}); reinstall it: "
            f"python -m pip install --force-reinstall --no-deps {install}")
