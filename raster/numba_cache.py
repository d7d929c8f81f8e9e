"""Keep numba's on-disk cache honest when a student edits one of raster's kernel modules.

numba's ``cache=True`` keys a compiled function on its own source file only.  A
kernel in ``rasterize.py`` inlines samplers from ``texture.py`` and clippers from
``clip.py``; edit one of those and ``rasterize.py``'s cached machine code, built
from the old helpers, would still be loaded.  So before any kernel is compiled or
loaded, the package compares one fingerprint of all its kernel sources with the one
stored beside the cache, and drops the cache files when they differ.

Only the default cache location (``raster/__pycache__``) is managed; with
``NUMBA_CACHE_DIR`` set the caller owns the cache (CI points it at a fresh folder).
Cost: hashing a few hundred kilobytes of source once per process.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

#: The modules that define numba functions (they call each other across files).  NB: render.py
#: only calls kernels, so an edit there cannot make cached machine code stale.
KERNEL_MODULES = ("clip.py", "rasterize.py", "stages.py", "texture.py", "tiles.py")
FINGERPRINT_FILE = "numba-sources.sha256"


def sources_fingerprint(package_dir: Path) -> str:
    """SHA-256 over the kernel modules' bytes, in a fixed order."""
    digest = hashlib.sha256()
    for name in KERNEL_MODULES:
        path = package_dir / name
        digest.update(name.encode())
        digest.update(path.read_bytes() if path.is_file() else b"")
    return digest.hexdigest()


def is_cached(dispatcher) -> bool:
    """True when numba's cache already holds an index for the njit function ``dispatcher`` (machine code
    for this machine, to load instead of compiling).  A function without ``cache=True`` counts as cold."""
    index_path = getattr(getattr(getattr(dispatcher, "_cache", None), "_cache_file", None), "_index_path", None)
    return bool(index_path) and os.path.isfile(index_path)


def drop_stale_cache(package_dir: Path) -> bool:
    """Delete the package's numba cache files if its kernel sources changed; True when it did."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    cache_dir = package_dir / "__pycache__"
    stamp = cache_dir / FINGERPRINT_FILE
    fingerprint = sources_fingerprint(package_dir)
    try:
        if stamp.read_text().strip() == fingerprint:
            return False
    except OSError:
        pass  # no stamp yet: a fresh cache, or one from before the stamp existed
    try:
        cache_dir.mkdir(exist_ok=True)
        stale = [path for pattern in ("*.nbi", "*.nbc") for path in cache_dir.glob(pattern)]
        for path in stale:
            path.unlink(missing_ok=True)
        stamp.write_text(fingerprint + "\n")
    except OSError:
        return False  # a read-only install: numba then keeps no cache here either
    return bool(stale)
