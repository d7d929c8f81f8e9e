"""The numba functions each module of a package defines (for tests about how kernels are compiled)."""
from __future__ import annotations

import importlib
import pkgutil

import numba


def kernels_by_module(package_name: str) -> dict[str, list]:
    """{module name: the numba dispatchers it defines} for every module of ``package_name`` that defines any."""
    package = importlib.import_module(package_name)
    found = {}
    for info in pkgutil.iter_modules(package.__path__):
        module = importlib.import_module(f"{package_name}.{info.name}")
        kernels = [value for value in vars(module).values()
                   if isinstance(value, numba.core.registry.CPUDispatcher) and value.py_func.__module__ == module.__name__]
        if kernels:
            found[module.__name__] = kernels
    return found
