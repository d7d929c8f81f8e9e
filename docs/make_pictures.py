"""Regenerate the README's pictures from a real run: ``python docs/make_pictures.py``.

Runs ``tweenlab experiment --report`` at the defaults on the embedded jeep into a temporary
folder and copies here: ``sheet.png`` (the contact sheet), ``table.md`` (the printed table),
and the plots ``motion.png``, ``bounce.png``, ``kernels.png``; then puts the table into the README
between its ``table:start`` and ``table:end`` markers.  Nothing here is drawn or typed by hand.
"""
from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))


def main() -> int:
    from tweenlab.cli import main as tweenlab

    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "run"
        status = tweenlab(["experiment", "--out", str(out), "--report", "--quiet"])
        if status:
            return status
        for source, name in ((out / "sheet.png", "sheet.png"), (out / "table.md", "table.md"),
                             (out / "plots" / "motion.png", "motion.png"), (out / "plots" / "bounce.png", "bounce.png"),
                             (out / "plots" / "kernels.png", "kernels.png")):
            shutil.copyfile(source, HERE / name)
            print(f"docs/{name}")
    paste_table(HERE.parent / "README.md", (HERE / "table.md").read_text())
    return 0


def paste_table(readme: Path, table: str) -> None:
    """Replace what stands between the README's table markers with ``table``."""
    start, end = "<!-- table:start -->", "<!-- table:end -->"
    text = readme.read_text()
    if start not in text or end not in text:
        raise SystemExit(f"{readme}: markers {start} and {end} not found")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    readme.write_text(f"{head}{start}\n{table.strip()}\n{end}{tail}")
    print(readme.name)


if __name__ == "__main__":
    sys.exit(main())
