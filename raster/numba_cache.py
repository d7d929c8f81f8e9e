"""Keep numba's on-disk cache honest when a student edits one of raster's kernel modules.

numba's ``cache=True`` keys a compiled function on its own source file only.  A
kernel in ``tiles.py`` links the stages of ``stages.py``, the samplers of ``texture.py``
and constants of ``clip.py``; edit one of those and ``tiles.py``'s cached machine
code, built from the old helpers, would still be loaded.  So before any kernel is
compiled or loaded, the package compares each kernel module's fingerprint with the
one stored beside the cache, and drops the cache files of the changed modules and of
the modules that depend on them (so an edit to one stage recompiles the stages and
the tile walker, not the clipper or the samplers).

Only the default cache location (``raster/__pycache__``) is managed; with
``NUMBA_CACHE_DIR`` set the caller owns the cache (CI points it at a fresh folder).
Cost: hashing a few hundred kilobytes of source once per process.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

#: The modules that define numba functions, each with the kernel modules it calls (or takes constants
#: from) inside numba code.  NB: render.py only calls kernels, so an edit there cannot make cached
#: machine code stale.
KERNEL_DEPENDENCIES = {
    "clip.py": (),
    "gltf_pose.py": (),
    "texture.py": (),
    "rasterize.py": ("clip.py",),
    "stages.py": ("clip.py", "texture.py"),
    "tiles.py": ("rasterize.py", "stages.py", "texture.py"),
}
KERNEL_MODULES = tuple(sorted(KERNEL_DEPENDENCIES))
#: The sources that say how every kernel is compiled (numba's options, LLVM's loop tails), relative to the
#: package: a change to one of them drops the whole cache.
COMPILE_SETTINGS = ("compiled.py", "../imaging/compiled.py")
FINGERPRINT_FILE = "numba-sources.json"


def module_fingerprints(package_dir: Path) -> dict[str, str]:
    """SHA-256 of each kernel module's and compile setting's bytes ("" for a missing file)."""
    fingerprints = {}
    for name in KERNEL_MODULES + COMPILE_SETTINGS:
        path = package_dir / name
        fingerprints[name] = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else ""
    return fingerprints


def stale_modules(changed: set[str]) -> set[str]:
    """The changed modules and every kernel module that depends on one of them, directly or not (all of
    them after a change to a compile setting)."""
    if set(changed) & set(COMPILE_SETTINGS):
        return set(KERNEL_MODULES)
    stale = set(changed)
    grew = True
    while grew:
        grew = False
        for name, needs in KERNEL_DEPENDENCIES.items():
            if name not in stale and stale.intersection(needs):
                stale.add(name)
                grew = True
    return stale


def is_cached(dispatcher) -> bool:
    """True when numba's cache already holds an index for the njit function ``dispatcher`` (machine code
    for this machine, to load instead of compiling).  A function without ``cache=True`` counts as cold."""
    index_path = getattr(getattr(getattr(dispatcher, "_cache", None), "_cache_file", None), "_index_path", None)
    return bool(index_path) and os.path.isfile(index_path)


def drop_stale_cache(package_dir: Path) -> bool:
    """Delete the numba cache files of the kernel modules whose source changed, and of the modules
    that depend on them (see ``KERNEL_DEPENDENCIES``); True when it deleted any.

    An edit to ``tiles.py`` keeps the samplers' and the clipper's machine code; an edit
    to ``texture.py`` drops the samplers, the stages and the tile walker.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    cache_dir = package_dir / "__pycache__"
    stamp = cache_dir / FINGERPRINT_FILE
    fingerprints = module_fingerprints(package_dir)
    try:
        stored = json.loads(stamp.read_text())
    except (OSError, ValueError):
        stored = {}  # no stamp yet (a fresh cache, or one from before the stamp existed): drop it all
    if not isinstance(stored, dict):
        stored = {}
    changed = {name for name in fingerprints if stored.get(name) != fingerprints[name]}
    if not changed:
        return False
    stems = {name[:-len(".py")] for name in stale_modules(changed)}
    try:
        cache_dir.mkdir(exist_ok=True)
        stale = [path for pattern in ("*.nbi", "*.nbc") for path in cache_dir.glob(pattern)
                 if path.name.split(".", 1)[0] in stems]
        for path in stale:
            path.unlink(missing_ok=True)
        stamp.write_text(json.dumps(fingerprints, indent=1, sort_keys=True) + "\n")
    except OSError:
        return False  # a read-only install: numba then keeps no cache here either
    return bool(stale)
