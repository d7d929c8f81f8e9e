"""Run a Markdown file's code blocks, as CI does: ``python -m tweenlab.lessons docs/lessons/01-keys.md [--out DIR]``.

The rule every page of README.md and docs/ follows (``tests/test_docs.py`` enforces it):

* ```` ```python ```` blocks run in order, in one namespace per file, with the working folder a
  temporary (or given) folder and the repository importable;
* ```` ```bash ```` / ```` ```sh ```` blocks run with ``bash -euo pipefail`` in that same folder;
* a block whose fence is immediately preceded by the line ``<!-- not run: REASON -->`` is skipped
  (the reason is required); blocks in other languages (or none) are text, never run.

A lesson's figure is the PNG its code writes into the working folder: ``docs/make_pictures.py`` copies
it to ``docs/lessons/figures/`` and the docs test compares what the code makes with what is committed.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
RUN_LANGUAGES = {"python": "python", "py": "python", "bash": "bash", "sh": "bash", "shell": "bash"}
NOT_RUN = re.compile(r"^<!--\s*not run:\s*(?P<reason>.*?)\s*-->\s*$")
FENCE = re.compile(r"^(?P<indent>\s*)(?P<fence>`{3,}|~{3,})(?P<info>[^`]*)$")
#: A bash block may take this long (seconds) before it counts as hung.
BASH_TIMEOUT = 300


class LessonError(ValueError):
    """A Markdown file whose blocks cannot be read (an unclosed fence, a not-run marker without a reason)."""


@dataclass(frozen=True)
class Block:
    """One fenced block: its language (lower case, '' when none), code, 1-based line of the fence, skip reason."""

    path: Path
    line: int
    language: str
    code: str
    skip_reason: str | None

    @property
    def runs(self) -> bool:
        return self.language in RUN_LANGUAGES and self.skip_reason is None

    @property
    def kind(self) -> str:
        return RUN_LANGUAGES.get(self.language, "")


def code_blocks(path: str | Path) -> list[Block]:
    """Every fenced block of ``path`` in order (CommonMark fences of ``` or ~~~, any indent)."""
    path = Path(path)
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks, index = [], 0
    while index < len(lines):
        match = FENCE.match(lines[index])
        if not match:
            index += 1
            continue
        fence, info = match.group("fence"), match.group("info").strip()
        language = info.split()[0].lower() if info else ""
        previous = lines[index - 1].strip() if index > 0 else ""
        marker = NOT_RUN.match(previous)
        reason = None
        if marker:
            reason = marker.group("reason")
            if not reason:
                raise LessonError(f"{path}:{index}: '<!-- not run: REASON -->' needs its reason")
        body, end = [], index + 1
        while end < len(lines) and not (lines[end].strip().startswith(fence[0] * len(fence))
                                        and lines[end].strip().strip(fence[0]) == ""):
            body.append(lines[end])
            end += 1
        if end == len(lines):
            raise LessonError(f"{path}:{index + 1}: the code block opened here is never closed")
        indent = len(match.group("indent"))
        code = "\n".join(line[indent:] if line[:indent].strip() == "" else line for line in body) + "\n"
        blocks.append(Block(path, index + 1, language, code, reason))
        index = end + 1
    return blocks


@contextmanager
def _working_folder(folder: Path):
    before_cwd, before_path = Path.cwd(), list(sys.path)
    os.chdir(folder)
    if str(REPO) not in sys.path:
        sys.path.insert(0, str(REPO))
    try:
        yield
    finally:
        os.chdir(before_cwd)
        sys.path[:] = before_path


def run_blocks(blocks: list[Block], folder: str | Path) -> dict:
    """Run the blocks that run, in order, in ``folder``; python blocks share one namespace (returned).

    A failing block raises ``AssertionError`` naming the file and the line of its fence.
    """
    folder = Path(folder)
    namespace: dict = {"__name__": "__lesson__"}
    environment = dict(os.environ)
    environment["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), environment.get("PYTHONPATH", "")]))
    environment.setdefault("MPLBACKEND", "Agg")
    with _working_folder(folder):
        for block in blocks:
            if not block.runs:
                continue
            where = f"{block.path.name}:{block.line}"
            if block.kind == "python":
                try:
                    exec(compile(block.code, f"{block.path}:{block.line}", "exec"), namespace)
                except Exception as error:
                    raise AssertionError(f"{where}: the python block failed: {type(error).__name__}: {error}") from error
            else:
                done = subprocess.run(["bash", "-euo", "pipefail", "-c", block.code], cwd=folder, env=environment,
                                      capture_output=True, text=True, timeout=BASH_TIMEOUT)
                if done.returncode:
                    raise AssertionError(f"{where}: the bash block exited {done.returncode}:\n{done.stdout[-2000:]}"
                                         f"\n{done.stderr[-2000:]}")
    return namespace


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tweenlab.lessons", description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+", help="Markdown files")
    parser.add_argument("--out", help="working folder (kept); default: a temporary one")
    args = parser.parse_args(argv)
    for name in args.files:
        try:
            blocks = code_blocks(name)
            if args.out:
                Path(args.out).mkdir(parents=True, exist_ok=True)
                run_blocks(blocks, Path(args.out).resolve())
            else:
                with tempfile.TemporaryDirectory() as folder:
                    run_blocks(blocks, folder)
        except (LessonError, OSError, AssertionError) as error:
            print(f"python -m tweenlab.lessons: {error}", file=sys.stderr)
            return 1
        print(f"{name}: {sum(block.runs for block in blocks)} blocks ran, "
              f"{sum(block.skip_reason is not None for block in blocks)} marked not run")
    return 0


if __name__ == "__main__":
    sys.exit(main())
