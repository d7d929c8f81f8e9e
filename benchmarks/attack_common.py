"""What the attack's families share (``benchmarks/attack.py``): its counts table (``Tally``), an audit hook that
records the files a case opens (``OpenWatch``), a sandbox folder with a real image one folder above it
(``make_sandbox``), and the hostile names a model may give its textures and libraries (``HOSTILE_NAMES``)."""
from __future__ import annotations

import os
import signal
import sys
import warnings
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from PIL import Image  # noqa: E402

COLUMNS = ("cases", "tracebacks", "hangs", "memory spikes", "half-written", "outside opens", "multi-line")
PSIONIC = REPO.parent / "shared" / "assets" / "psionic-jeep" / "jeep1.ms3d"
ENV = {**os.environ, "PYTHONPATH": str(REPO)}


class Tally:
    def __init__(self):
        self.rows: dict[str, Counter] = {}

    def add(self, family: str, **counts) -> None:
        row = self.rows.setdefault(family, Counter())
        row["cases"] += 1
        row.update({key.replace("_", " ").replace("half written", "half-written").replace("multi line", "multi-line"):
                    value for key, value in counts.items() if value})

    def table(self) -> str:
        lines = ["| family | " + " | ".join(COLUMNS) + " |", "|---|" + "---:|" * len(COLUMNS)]
        total = Counter()
        for family, row in self.rows.items():
            total.update(row)
            lines.append(f"| {family} | " + " | ".join(str(row.get(column, 0)) for column in COLUMNS) + " |")
        lines.append("| **all** | " + " | ".join(str(total.get(column, 0)) for column in COLUMNS) + " |")
        return "\n".join(lines)


# ------------------------------------------------------------------ watching opens


class OpenWatch:
    """An audit hook (installed once) recording the files opened while ``active``."""

    def __init__(self):
        self.active, self.paths = False, []
        ignored = {os.path.realpath(sys.prefix), os.path.realpath(sys.base_prefix), str(REPO)}
        self.ignored = tuple(ignored)
        sys.addaudithook(self.hook)

    def hook(self, event, args):
        if self.active and event == "open" and args and isinstance(args[0], (str, bytes, os.PathLike)):
            self.paths.append(os.fsdecode(args[0]))

    def outside(self, allowed: list[Path]) -> int:
        roots = [os.path.realpath(folder) for folder in allowed]
        count = 0
        for name in self.paths:
            real = os.path.realpath(name)
            if any(real == root or real.startswith(root + os.sep) for root in roots):
                continue
            if real.startswith(self.ignored) or real.endswith((".py", ".pyc", ".so")):
                continue
            count += 1
        return count

    def run(self, function, allowed: list[Path], limit: float = 20.0):
        """(exception or None, outside opens, hang) of ``function()`` under an alarm of ``limit`` seconds."""
        self.paths = []
        self.active = True
        hang = False

        def alarm(signum, frame):
            raise TimeoutError("case took too long")

        previous = signal.signal(signal.SIGALRM, alarm)
        signal.setitimer(signal.ITIMER_REAL, limit)
        error = None
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                function()
        except TimeoutError:
            hang = True
        except ValueError:
            pass  # the project's bad-input errors are all ValueError subclasses
        except BaseException as caught:  # noqa: BLE001 - counting them is the point
            error = caught
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
            self.active = False
        return error, self.outside(allowed), hang


# ------------------------------------------------------------------ sandbox


def make_sandbox(top: Path) -> Path:
    """``top/secret.png`` (a real image, outside), ``top/model/`` (the model's folder) with a texture."""
    model = top / "model"
    model.mkdir(parents=True)
    Image.new("RGB", (8, 8), (0, 255, 0)).save(top / "secret.png")
    Image.new("RGB", (8, 8), (255, 0, 0)).save(model / "tex.png")
    (model / "link.png").symlink_to(top / "secret.png")
    os.mkfifo(model / "fifo.png")
    os.mkfifo(model / "fifo.mtl")
    (model / "zero.png").symlink_to("/dev/zero")
    return model


HOSTILE_NAMES = ["../secret.png", "..\\secret.png", "..\\..\\..\\..\\..\\secret.png", "{top}/secret.png", "/etc/passwd",
                 "/etc/shadow", "/proc/self/environ", "/proc/kmsg", "/dev/zero", "/dev/urandom", "C:\\secret.png",
                 "C:\\..\\..\\secret.png", "link.png", "./link.png", "fifo.png", "zero.png", "model/../../secret.png",
                 "//etc/passwd", "\\\\server\\share\\secret.png", "~/secret.png", "tex.png/../../secret.png",
                 "....//secret.png", "%2e%2e/secret.png", "../model/../secret.png", "/" + "a/" * 200 + "secret.png",
                 "{top}/model/../secret.png", "/proc/self/fd/0", "/proc/self/cwd/secret.png", "fifo.mtl", "."]
