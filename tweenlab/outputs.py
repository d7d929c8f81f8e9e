"""Output folders claimed before the work, with a manifest of the settings that made them.

A command that writes a folder of outputs (``tweenlab render``, ``tweenlab experiment``, ``tweenlab plot``) calls
``claim_output_dir`` before any work.  The claim:

1. creates the folder if needed and takes its lock, ``.tweenlab-lock``, atomically (``flock`` on
   POSIX, so a killed run's lock is released by the kernel; an ``O_EXCL`` file with the owner's
   process id elsewhere).  A second run on the same folder is refused at once, in one line, instead
   of mixing its files with the first's (check-then-create is a race; a lock is not);
2. removes its own temporary files (``imaging.atomic_output``'s ``.NAME.XXXXXXXX.tmp.SUFFIX``) that
   an interrupted run left behind: only those names, and only while holding the lock;
3. reads the manifest ``tweenlab-output.json`` (command, settings, files written, status) of the
   run that made the folder, and decides: an empty folder is taken; ``resume`` is allowed only when
   the manifest's settings equal this run's (else refused, naming the fields that differ);
   ``force`` removes the files the previous run recorded and those matching this command's own
   patterns (never anything else); otherwise a non-empty folder is refused;
4. writes the manifest with status ``running``, so an interrupted run can still be resumed.

``OutputClaim.finish`` records the files written and status ``complete``, then releases the lock;
``abandon`` (on an error) releases it and removes a folder the claim created if nothing but the
manifest is in it.  ``verify_image`` is how ``--resume`` checks each frame it keeps.
"""
from __future__ import annotations

import contextlib
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator, Sequence

try:
    import fcntl
except ImportError:  # Windows: fall back to an O_EXCL lock file holding the owner's process id
    fcntl = None

MANIFEST_NAME = "tweenlab-output.json"
LOCK_NAME = ".tweenlab-lock"
MANIFEST_VERSION = 1
#: The temporary names ``imaging.atomic_output`` makes: ".{name}." + mkstemp's 8 characters + ".tmp{suffix}".
TEMPORARY_NAME = re.compile(r"^\..+\.[A-Za-z0-9_]{8}\.tmp(\.[A-Za-z0-9]+)?$")


class OutputError(ValueError):
    """An output folder that must not be written into (exists, not empty, in use, made with other settings)."""


@dataclass
class OutputClaim:
    """A folder this process holds: its lock, this run's settings and the previous run's manifest."""

    path: Path
    command: str
    settings: dict
    own_patterns: tuple[str, ...]
    created: bool
    previous: dict | None
    removed: list[Path] = field(default_factory=list)
    _lock: "_Lock | None" = None

    def finish(self, files: Iterable[str | os.PathLike] | None = None) -> None:
        """Record ``files`` (default: every file matching the command's patterns) as complete; release the lock."""
        found = _own_files(self.path, self.own_patterns) if files is None else [Path(name) for name in files]
        self._write_manifest("complete", found)
        self.release()

    def abandon(self) -> None:
        """After an error: release the lock; remove the folder if the claim created it and it holds only the manifest."""
        if self.created:
            with contextlib.suppress(OSError):
                left = [entry.name for entry in self.path.iterdir() if entry.name not in (LOCK_NAME, MANIFEST_NAME)]
                if not left:
                    (self.path / MANIFEST_NAME).unlink(missing_ok=True)
                    self.release()
                    self.path.rmdir()
                    return
        self.release()

    def release(self) -> None:
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def _write_manifest(self, status: str, files: Sequence[Path]) -> None:
        from imaging import atomic_output

        relative = sorted({os.path.relpath(os.path.join(self.path, name), self.path).replace(os.sep, "/")
                           for name in files})
        document = {"tool": "tweenlab", "version": MANIFEST_VERSION, "command": self.command, "status": status,
                    "settings": self.settings, "files": relative}
        with atomic_output(self.path / MANIFEST_NAME) as temporary:
            temporary.write_text(json.dumps(document, indent=1, sort_keys=True, allow_nan=False) + "\n",
                                 encoding="utf-8")


def normalised(settings: dict) -> dict:
    """``settings`` as JSON would give them back (tuples as lists, paths as text), for comparing runs."""
    return json.loads(json.dumps(settings, default=str, sort_keys=True, allow_nan=False))


def settings_differences(before: dict, now: dict) -> list[str]:
    """``name: was X, now Y`` for each setting that differs between two manifests' settings."""
    names = sorted(set(before) | set(now))
    return [f"{name}: was {before.get(name)!r}, now {now.get(name)!r}" for name in names
            if before.get(name) != now.get(name)]


def claim_output_dir(path: str | os.PathLike, command: str, settings: dict, *, force: bool = False,
                     resume: bool = False, own_patterns: Sequence[str] = ()) -> OutputClaim:
    """Claim ``path`` for ``command`` run with ``settings`` (see the module docstring). Raises ``OutputError``."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: exists and is not a folder")
    created = not folder.exists()
    folder.mkdir(parents=True, exist_ok=True)
    lock = _Lock.acquire(folder / LOCK_NAME)
    claim = OutputClaim(folder, command, normalised(settings), tuple(own_patterns), created, None, _lock=lock)
    try:
        claim.removed += remove_temporaries(folder)
        claim.previous = read_manifest(folder)
        entries = [entry for entry in folder.iterdir() if entry.name not in (LOCK_NAME, MANIFEST_NAME)]
        previous = claim.previous
        if entries:
            if resume:
                if previous is None:
                    raise OutputError(f"{folder}: has no {MANIFEST_NAME} saying which settings made its files, so "
                                      "--resume cannot trust them; pass --force to start again")
                if previous.get("command") != command:
                    raise OutputError(f"{folder}: was written by 'tweenlab {previous.get('command')}', not "
                                      f"'tweenlab {command}'; pick another output folder")
                differences = settings_differences(previous.get("settings", {}), claim.settings)
                if differences:
                    raise OutputError(f"{folder}: --resume with other settings than the run that made it ("
                                      + "; ".join(differences) + "); pass --force to re-render everything")
            elif force:
                claim.removed += _remove_own(folder, previous, claim.own_patterns)
            else:
                raise OutputError(f"{folder}: folder exists and is not empty; pass --force to write into it")
        kept = previous.get("files", []) if (resume and previous) else []
        claim._write_manifest("running", [Path(name) for name in kept])
    except BaseException:
        claim.release()
        raise
    return claim


@contextlib.contextmanager
def claimed_output_dir(path: str | os.PathLike, command: str, settings: dict, **options) -> Iterator[OutputClaim]:
    """``claim_output_dir`` as a context: ``finish()`` on success (unless already finished), ``abandon()`` on error."""
    claim = claim_output_dir(path, command, settings, **options)
    try:
        yield claim
    except BaseException:
        claim.abandon()
        raise
    if claim._lock is not None:
        claim.finish()


def read_manifest(folder: str | os.PathLike) -> dict | None:
    """The manifest of ``folder`` as a dict, or None when there is none (or it is not one of ours)."""
    from imaging.io import read_regular_file

    path = Path(folder) / MANIFEST_NAME
    if not path.exists():
        return None
    try:
        document = json.loads(read_regular_file(path, 16 * 2**20, "output manifest", error=OutputError))
    except (OutputError, ValueError):
        return None
    if not isinstance(document, dict) or document.get("tool") != "tweenlab":
        return None
    return document


def remove_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Remove the temporary files ``imaging.atomic_output`` leaves when killed (matching ``TEMPORARY_NAME``)."""
    removed = []
    for root, _, names in os.walk(folder):
        for name in names:
            if TEMPORARY_NAME.match(name):
                candidate = Path(root) / name
                with contextlib.suppress(OSError):
                    if candidate.is_file() and not candidate.is_symlink():
                        candidate.unlink()
                        removed.append(candidate)
    return removed


def _own_files(folder: Path, patterns: Sequence[str]) -> list[Path]:
    found = set()
    for pattern in patterns:
        found.update(path for path in folder.glob(pattern) if path.is_file() and not path.is_symlink())
    return sorted(path.relative_to(folder) for path in found)


def _remove_own(folder: Path, previous: dict | None, patterns: Sequence[str]) -> list[Path]:
    """``--force``: remove what the previous run recorded, and files matching this command's patterns,
    when the folder has our manifest; without one, nothing (files are overwritten one by one)."""
    if previous is None:
        return []
    real_folder = os.path.realpath(folder)
    candidates = {folder / name for name in previous.get("files", []) if isinstance(name, str)}
    candidates.update(folder / name for name in _own_files(folder, patterns))
    removed = []
    for candidate in sorted(candidates):
        real = os.path.realpath(candidate)
        # only regular files inside the folder (a manifest could have been edited to name ../x)
        if os.path.commonpath([real, real_folder]) != real_folder or candidate.is_symlink() or not candidate.is_file():
            continue
        candidate.unlink()
        removed.append(candidate)
    # folders left empty by the removal (frames/<method>/), deepest first
    for directory in sorted({path.parent for path in removed}, key=lambda item: len(item.parts), reverse=True):
        while directory != folder and os.path.commonpath([os.path.realpath(directory), real_folder]) == real_folder:
            try:
                directory.rmdir()
            except OSError:
                break
            directory = directory.parent
    return removed


def verify_image(path: str | os.PathLike, size: tuple[int, int] | None = None) -> bool:
    """True when ``path`` is a complete image Pillow decodes (of ``size`` = (width, height) when given)."""
    from PIL import Image

    try:
        with Image.open(path) as image:
            if size is not None and image.size != tuple(size):
                return False
            image.load()
        return True
    except (OSError, ValueError, SyntaxError, Image.DecompressionBombError):
        return False


def keep_verified_frames(paths: Sequence[Path], size: tuple[int, int]) -> set[int]:
    """``--resume``: indices of frames that exist and decode completely at ``size``; a broken frame is removed."""
    kept = set()
    for index, path in enumerate(paths):
        if not path.exists():
            continue
        if verify_image(path, size):
            kept.add(index)
        else:
            path.unlink(missing_ok=True)
    return kept


class _Lock:
    """An exclusive lock on a file: ``flock`` where there is one, else an ``O_EXCL`` file with our process id."""

    def __init__(self, path: Path, descriptor: int | None):
        self.path, self.descriptor = path, descriptor

    @classmethod
    def acquire(cls, path: Path) -> "_Lock":
        if fcntl is None:
            return cls._acquire_exclusive_file(path)
        for _ in range(5):
            descriptor = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                owner = _owner(descriptor)
                os.close(descriptor)
                raise OutputError(f"{path.parent}: in use by another tweenlab run{owner} (lock {path.name}); "
                                  "wait for it to finish or choose another output folder") from None
            try:
                same = os.fstat(descriptor).st_ino == os.stat(path).st_ino
            except FileNotFoundError:
                same = False
            if same:  # not a lock file its previous owner unlinked while we opened it
                os.ftruncate(descriptor, 0)
                os.write(descriptor, f"{os.getpid()}\n".encode())
                return cls(path, descriptor)
            os.close(descriptor)
        raise OutputError(f"{path.parent}: could not take the lock {path.name}; try again")

    @classmethod
    def _acquire_exclusive_file(cls, path: Path) -> "_Lock":
        for _ in range(2):
            try:
                descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                pid = _pid_in(path)
                if pid is not None and not _alive(pid):
                    path.unlink(missing_ok=True)  # its owner died: the lock is stale
                    continue
                raise OutputError(f"{path.parent}: in use by another tweenlab run (process {pid}, lock "
                                  f"{path.name}); wait for it to finish or choose another output folder") from None
            os.write(descriptor, f"{os.getpid()}\n".encode())
            os.close(descriptor)
            return cls(path, None)
        raise OutputError(f"{path.parent}: could not take the lock {path.name}; try again")

    def release(self) -> None:
        with contextlib.suppress(OSError):
            self.path.unlink()
        if self.descriptor is not None:
            with contextlib.suppress(OSError):
                os.close(self.descriptor)
            self.descriptor = None


def _owner(descriptor: int) -> str:
    try:
        text = os.pread(descriptor, 32, 0).decode("ascii", "replace").strip()
    except OSError:
        return ""
    return f" (process {text})" if text.isdigit() else ""


def _pid_in(path: Path) -> int | None:
    try:
        text = path.read_text(encoding="ascii", errors="replace").strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True
