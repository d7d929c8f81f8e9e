"""Regenerate the README's pictures from a real run: ``python docs/make_pictures.py``.

Runs ``tweenlab experiment --report`` at the defaults on the embedded jeep into a temporary
folder and copies here: ``sheet.png`` (the contact sheet), ``table.md`` (the printed table),
and the plots ``motion.png``, ``bounce.png``, ``kernels.png``.  Nothing here is drawn by hand.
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
