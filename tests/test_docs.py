"""Every code block in README.md and docs/ runs, and every figure in docs/ is what its code makes.

The rule (``tweenlab.lessons``): ```python blocks run in order in one namespace per file, the working folder
a temporary one and the repository importable; ```bash / ```sh blocks run with bash in that folder; a block
preceded immediately by ``<!-- not run: REASON -->`` is skipped.  The README's first two fenced blocks are the
set-up commands (install, then install the test extra and run the suite) that ``.ci/run`` itself runs; they are
skipped here by identity (running the suite from inside the suite would recurse) and checked to be those two.
"""
from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from tweenlab.lessons import LessonError, code_blocks, run_blocks

REPO = Path(__file__).resolve().parent.parent
DOC_FILES = [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]
#: The README's set-up blocks, run by .ci/run itself.
README_SETUP_BLOCKS = 2


def blocks_of(path: Path):
    blocks = code_blocks(path)
    if path.name == "README.md" and path.parent == REPO:
        setup, blocks = blocks[:README_SETUP_BLOCKS], blocks[README_SETUP_BLOCKS:]
        assert [("pip install" in block.code) for block in setup] == [True] * README_SETUP_BLOCKS, \
            "the README's first two blocks should be the set-up commands .ci/run runs"
    return blocks


@pytest.mark.parametrize("path", DOC_FILES, ids=[str(path.relative_to(REPO)) for path in DOC_FILES])
def test_code_blocks_run(path, tmp_path):
    from interp.kernels import REGISTRY

    blocks = blocks_of(path)
    registered = dict(REGISTRY.kernels)
    try:
        run_blocks(blocks, tmp_path)
    finally:
        # A lesson may register kernels of its own; the next page starts from the registry as it was.
        REGISTRY.kernels.clear()
        REGISTRY.kernels.update(registered)
        import matplotlib.pyplot as plt

        plt.close("all")
    # A lesson's figures, made just now by its code, are the committed ones.
    if path.parent.name == "lessons":
        sys.path.insert(0, str(REPO / "docs"))
        try:
            from make_pictures import figures_match
        finally:
            sys.path.remove(str(REPO / "docs"))
        made = sorted((tmp_path / "figures").glob("*.png"))
        text = path.read_text()
        for figure in made:
            assert f"figures/{figure.name}" in text, f"{path.name} makes {figure.name} but does not show it"
            problem = figures_match(figure, path.parent / "figures" / figure.name)
            assert problem is None, f"{problem}; run python docs/make_pictures.py --only lessons"


def test_lessons_follow_the_pattern():
    lessons = sorted((REPO / "docs" / "lessons").glob("[0-9][0-9]-*.md"))
    assert len(lessons) >= 10
    readme = (REPO / "README.md").read_text()
    positions = []
    for lesson in lessons:
        text = lesson.read_text()
        assert text.startswith("# "), lesson.name
        assert sum(block.runs for block in code_blocks(lesson)) >= 1, f"{lesson.name} has no code that runs"
        assert "](figures/" in text, f"{lesson.name} shows no figure"
        assert "Where it lives" in text, f"{lesson.name} does not say where the idea lives in the code"
        link = f"docs/lessons/{lesson.name}"
        assert link in readme, f"the README's course does not link {link}"
        positions.append(readme.index(link))
    assert positions == sorted(positions), "the README lists the lessons out of order"


def test_block_rules(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(textwrap.dedent("""\
        # A page
        ```python
        x = 2
        ```
        Text between.
        <!-- not run: shows a failure on purpose -->
        ```python
        raise SystemExit("must not run")
        ```
        ```bash
        echo "$((1 + 1))" > made.txt
        ```
        ```
        plain text, never run
        ```
        ```python
        assert x == 2 and open("made.txt").read().strip() == "2"
        y = x + 1
        ```
        """))
    blocks = code_blocks(page)
    assert [(block.language, block.runs) for block in blocks] == [
        ("python", True), ("python", False), ("bash", True), ("", False), ("python", True)]
    assert blocks[1].skip_reason == "shows a failure on purpose"
    assert run_blocks(blocks, tmp_path)["y"] == 3
    page.write_text("<!-- not run: -->\n```python\npass\n```\n")
    with pytest.raises(LessonError, match="needs its reason"):
        code_blocks(page)
    page.write_text("```python\npass\n")
    with pytest.raises(LessonError, match="never closed"):
        code_blocks(page)
    page.write_text("```python\nraise ValueError('boom')\n```\n")
    with pytest.raises(AssertionError, match=r"page.md:1: the python block failed: ValueError: boom"):
        run_blocks(code_blocks(page), tmp_path)


@pytest.mark.slow
def test_figures_are_what_make_pictures_makes():
    """The README's figures, the table and imaging's figure, regenerated and compared (lessons: above)."""
    done = subprocess.run([sys.executable, str(REPO / "docs" / "make_pictures.py"), "--check", "--only", "experiment",
                           "--only", "imaging"], capture_output=True, text=True, timeout=900, cwd=REPO)
    assert done.returncode == 0, done.stderr[-3000:]


def _defined_names(source: Path) -> set[str]:
    """Functions, classes and module-level names a Python file defines (nested ones included)."""
    import ast

    names = set()
    for node in ast.walk(ast.parse(source.read_text(encoding="utf-8"))):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names.update(target.id for target in node.targets if isinstance(target, ast.Name))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names


def test_every_file_function_the_docs_name_exists():
    """``path.py:name`` in README.md and docs/ (the lessons' "where it lives"), and a test as pytest names it
    (``tests/test_x.py::test_y``), names a real definition: a refactor that renames a stage or moves a test must
    update the page that sends a student there.  A bare ``stages.py`` is looked up in each package folder."""
    import re

    reference = re.compile(r"([\w/]+\.py)::?([A-Za-z_]\w*)")
    missing = []
    for page in [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]:
        for match in reference.finditer(page.read_text(encoding="utf-8")):
            path, name = match.groups()
            candidates = [REPO / path] + [REPO / package / path for package in ("raster", "interp", "imaging", "tweenlab")]
            source = next((candidate for candidate in candidates if candidate.is_file()), None)
            if source is None or name not in _defined_names(source):
                missing.append(f"{page.relative_to(REPO)}: {path}:{name}")
    assert not missing, "names no definition: " + "; ".join(missing)
