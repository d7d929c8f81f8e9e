"""Regenerate every figure in docs/ from a real run: ``python docs/make_pictures.py [--check] [--only lessons]``.

* Runs ``tweenlab experiment --report`` at the defaults on the embedded jeep into a temporary folder
  and copies here: ``sheet.png`` (the contact sheet), ``table.md`` (the printed table), and the plots
  ``motion.png``, ``bounce.png``, ``kernels.png``; then puts the table into the README between its
  ``table:start`` and ``table:end`` markers.
* Draws ``imaging_pixel_area.png`` with ``imaging.figures``.
* Runs every lesson's code blocks (``docs/lessons/*.md``, as ``tweenlab.lessons`` does) in a temporary
  folder; each lesson writes its figures to ``figures/NAME.png`` there, copied to ``docs/lessons/figures/``.

Nothing here is drawn or typed by hand.  ``--check`` writes nothing: it regenerates into a temporary
folder and compares with what is committed, exiting 1 and naming every figure that differs.  Images
compare decoded pixels (``figures_match``); the table compares everything but its cost section, whose
timings are measured on the machine that runs it.
"""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(REPO))

LESSONS = HERE / "lessons"
EXPERIMENT_FIGURES = (("sheet.png", "sheet.png"), ("table.md", "table.md"), ("plots/motion.png", "motion.png"),
                      ("plots/bounce.png", "bounce.png"), ("plots/kernels.png", "kernels.png"))
#: Anti-aliased text and lines may differ by a few levels between FreeType/matplotlib builds: a figure
#: matches when its size is the same and at most this share of its pixels differ by more than
#: ``PIXEL_LEVELS`` (a moved curve or a changed number changes far more).  Renders made by our own
#: code match exactly on one machine; the tolerance is for another machine's fonts.
PIXEL_SHARE = 0.002
PIXEL_LEVELS = 8
COST_HEADING = "Cost:"


def figures_match(made: Path, committed: Path) -> str | None:
    """``None`` when the two PNGs show the same picture (see ``PIXEL_SHARE``), else what differs."""
    from PIL import Image

    if not committed.is_file():
        return f"{committed.relative_to(REPO)} is not committed"
    with Image.open(made) as image_a, Image.open(committed) as image_b:
        a = np.asarray(image_a.convert("RGBA"), dtype=np.int16)
        b = np.asarray(image_b.convert("RGBA"), dtype=np.int16)
    if a.shape != b.shape:
        return f"{committed.relative_to(REPO)}: size {b.shape[1]}x{b.shape[0]} committed, {a.shape[1]}x{a.shape[0]} made"
    share = float(np.mean(np.abs(a - b).max(axis=2) > PIXEL_LEVELS))
    if share > PIXEL_SHARE:
        return f"{committed.relative_to(REPO)}: {100 * share:.2f} % of the pixels differ from what the code makes"
    return None


def table_without_cost(text: str) -> str:
    """The table text up to its cost section (timings differ from run to run)."""
    return text.split(COST_HEADING, 1)[0].strip()


def make_experiment(out: Path) -> dict[str, Path]:
    """The experiment's figures and table, made in ``out``; returns {docs name: made file}."""
    from tweenlab.cli import main as tweenlab

    run = out / "run"
    status = tweenlab(["experiment", "--out", str(run), "--report", "--quiet"])
    if status:
        raise SystemExit(status)
    return {name: run / source for source, name in EXPERIMENT_FIGURES}


def make_pixel_area(out: Path) -> dict[str, Path]:
    from imaging.figures import pixel_area_figure

    path = out / "imaging_pixel_area.png"
    pixel_area_figure(path)
    return {"imaging_pixel_area.png": path}


def lesson_files() -> list[Path]:
    return sorted(LESSONS.glob("[0-9][0-9]-*.md"))


def make_lessons(out: Path) -> dict[str, Path]:
    """Run every lesson in its own folder under ``out``; returns {"lessons/figures/NAME.png": made file}."""
    from tweenlab.lessons import code_blocks, run_blocks

    made = {}
    for lesson in lesson_files():
        folder = out / lesson.stem
        folder.mkdir(parents=True)
        run_blocks(code_blocks(lesson), folder)
        for figure in sorted((folder / "figures").glob("*.png")):
            made[f"lessons/figures/{figure.name}"] = figure
    return made


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the committed figures; write nothing")
    parser.add_argument("--only", choices=("experiment", "imaging", "lessons"), action="append",
                        help="make only these groups (repeatable; default: all)")
    args = parser.parse_args(argv)
    groups = args.only or ["experiment", "imaging", "lessons"]
    makers = {"experiment": make_experiment, "imaging": make_pixel_area, "lessons": make_lessons}
    problems = []
    with tempfile.TemporaryDirectory() as folder:
        made: dict[str, Path] = {}
        for group in groups:
            target = Path(folder) / group
            target.mkdir()
            made.update(makers[group](target))
        for name, path in made.items():
            committed = HERE / name
            if args.check:
                if name == "table.md":
                    if not committed.is_file() or table_without_cost(path.read_text()) != table_without_cost(committed.read_text()):
                        problems.append("docs/table.md differs from what the experiment prints (cost section aside)")
                    readme_table = readme_table_text(REPO / "README.md")
                    if table_without_cost(readme_table) != table_without_cost(path.read_text()):
                        problems.append("README.md's table differs from what the experiment prints (cost section aside)")
                    continue
                problem = figures_match(path, committed)
                if problem:
                    problems.append(problem)
            else:
                committed.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(path, committed)
                print(f"docs/{name}")
        if args.check and "lessons" in groups:
            names = set(made)
            for stale in sorted((LESSONS / "figures").glob("*.png")):
                if f"lessons/figures/{stale.name}" not in names:
                    problems.append(f"{stale.relative_to(REPO)} is committed but no lesson makes it")
    if not args.check and "experiment" in groups:
        paste_table(REPO / "README.md", (HERE / "table.md").read_text())
    for problem in problems:
        print(problem, file=sys.stderr)
    if args.check:
        print(f"{len(made)} figures checked, {len(problems)} differ" if problems else f"{len(made)} figures match")
    return 1 if problems else 0


START, END = "<!-- table:start -->", "<!-- table:end -->"


def readme_table_text(readme: Path) -> str:
    text = readme.read_text()
    if START not in text or END not in text:
        raise SystemExit(f"{readme}: markers {START} and {END} not found")
    return text.split(START, 1)[1].split(END, 1)[0]


def paste_table(readme: Path, table: str) -> None:
    """Replace what stands between the README's table markers with ``table``."""
    text = readme.read_text()
    if START not in text or END not in text:
        raise SystemExit(f"{readme}: markers {START} and {END} not found")
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(f"{head}{START}\n{table.strip()}\n{END}{tail}")
    print(readme.name)


if __name__ == "__main__":
    sys.exit(main())
