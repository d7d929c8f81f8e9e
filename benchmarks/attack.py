"""Rerun the attack of issue 9 and print its counts table (what went wrong, by family).

    python benchmarks/attack.py [--mutations N] [--seed S] [--quick]

Families (each case is one load, one command line or one interruption):

  mutated MS3D      byte edits of the embedded jeep (and the seed's Psionic jeep when present), parsed in
                    this process inside a sandbox folder with a real image one folder above it
  mutated OBJ+MTL   a cube OBJ and its MTL with edited characters and injected mtllib/map_Kd statements
  hostile paths     texture, mtllib and map_Kd names: absolute, ``..``, drive letters, procfs, devices,
                    FIFOs, symlinks out of the folder (each through MS3D and through OBJ+MTL)
  mutated GLB       byte edits of the driving jeep as .glb (mesh, embedded PNG, animation), most in its
                    JSON chunk, some truncated; loaded with its scene and posed along its animation
  mutated glTF JSON the same jeep as .gltf + .bin with 1-3 JSON fields replaced by hostile values (negative,
                    huge, 1e308, NaN, wrong types, hostile uris) or deleted
  hostile glTF uris every hostile name above (raw and percent-encoded) and URI schemes as ``buffers[0].uri``
                    and as ``images[0].uri``; a symlink out, a FIFO and /dev/zero as the .bin
  not files         a FIFO and a /dev/zero symlink as model (MS3D, .glb, .gltf), spec, MTL and texture
                    (command lines)
  resources         a 16-bit 9000x9000 PNG bomb as a texture (MS3D; glTF bufferView, data URI and file; a
                    20000^2 RGBA header in a data URI), a one-face 1M-corner OBJ, a 2048^2
                    texture, huge --inbetweens / --fps / spec fps, interp.inbetween_times(.., 10**9)
  command lines     malformed and extreme options of every command
  interruptions     SIGKILL of ``tweenlab render`` (main process, then process group) and --resume
  concurrency       two experiments racing on one folder; two threads on one Renderer

Columns: cases; tracebacks (an exception that is not the project's ValueError, "Traceback" on
stderr, or a subprocess killed by a signal other than SIGKILL); hangs (a case past its time limit, or
a worker alive 5 s after its parent died); memory spikes (peak RSS grown by more than --spike MiB,
default 512, in a subprocess or over one in-process glTF case; or a subprocess SIGKILLed, as the
kernel's OOM killer does);
half-written (temporary or truncated files left after the run that should clean them, or outputs of
two runs mixed); outside opens (files opened outside the model's folder and the interpreter's own
files, seen by an audit hook); multi-line (a command's error over more than one stderr line).
A fixed system has a row of zeros after "cases".

The families' shared parts (the tally, the watch on opens, the sandbox, the hostile names) are in
``attack_common.py``; the glTF families in ``attack_gltf.py``.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from PIL import Image

# attack_common puts the repository on sys.path, for the project's packages imported in the families below
from attack_common import ENV, HOSTILE_NAMES, PSIONIC, OpenWatch, Tally, make_sandbox
from attack_gltf import attack_gltf, gltf_bombs


def hostile_ms3d(folder: Path, texture: str) -> Path:
    from raster.jeep import build_jeep
    from raster.ms3d_writer import save_ms3d

    mesh = build_jeep()
    mesh.materials[0].texture_file = texture[:127]
    mesh.materials[0].texture = None
    return save_ms3d(mesh, folder / "hostile.ms3d", write_textures=False)


CUBE = "mtllib cube.mtl\nusemtl paint\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3 4/1\n"


def attack_loaders(tally: Tally, watch: OpenWatch, mutations: int, seed: int, top: Path) -> None:
    from raster.jeep import default_jeep_path
    from raster.ms3d import parse_ms3d
    from raster.obj import load_obj

    model = make_sandbox(top)
    allowed = [model]
    rng = random.Random(seed)
    sources = [default_jeep_path().read_bytes()] + ([PSIONIC.read_bytes()] if PSIONIC.is_file() else [])
    for case in range(mutations):
        data = bytearray(sources[case % len(sources)])
        for _ in range(rng.randint(1, 6)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        cut = len(data) if rng.random() < 0.7 else rng.randrange(len(data))
        error, outside, hang = watch.run(lambda: parse_ms3d(bytes(data[:cut]), "mutated.ms3d", model / "m.ms3d"), allowed)
        tally.add("mutated MS3D", tracebacks=int(error is not None), hangs=int(hang), outside_opens=outside)
    alphabet = "0123456789-/ .\nfvtn#e\\x"
    for case in range(mutations // 2):
        text = list(CUBE)
        for _ in range(rng.randint(1, 4)):
            text[rng.randrange(len(text))] = rng.choice(alphabet)
        injected = "".join(text)
        if rng.random() < 0.5:
            injected = f"mtllib {rng.choice(HOSTILE_NAMES).format(top=top)}\n" + injected
        (model / "cube.obj").write_text(injected)
        (model / "cube.mtl").write_text(f"newmtl paint\nmap_Kd {rng.choice(HOSTILE_NAMES).format(top=top)}\n")
        error, outside, hang = watch.run(lambda: load_obj(model / "cube.obj"), allowed)
        tally.add("mutated OBJ+MTL", tracebacks=int(error is not None), hangs=int(hang), outside_opens=outside)
    for name in HOSTILE_NAMES:
        name = name.format(top=top)
        path = hostile_ms3d(model, name)
        error, outside, hang = watch.run(lambda: __import__("raster.loaders").loaders.load_model(path), allowed)
        tally.add("hostile paths", tracebacks=int(error is not None), hangs=int(hang), outside_opens=outside)
        (model / "p.obj").write_text(f"mtllib {name}\nmtllib p.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        (model / "p.mtl").write_text(f"newmtl m\nmap_Kd {name}\nmap_d {name}\n")
        error, outside, hang = watch.run(lambda: load_obj(model / "p.obj"), allowed)
        tally.add("hostile paths", tracebacks=int(error is not None), hangs=int(hang), outside_opens=outside)


# ------------------------------------------------------------------ subprocesses


PEAK = ("import resource, runpy, sys; sys.argv = sys.argv[1:]; code = 0\n"
        "try:\n    runpy.run_module(sys.argv[0], run_name='__main__')\n"
        "except SystemExit as exit_:\n    code = exit_.code if isinstance(exit_.code, int) else 1\n"
        "sys.stderr.write(f'\\n@peak {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}\\n'); sys.exit(code)\n")
PEAK_CODE = ("import resource, sys\ncode = 0\n"
             "try:\n    exec(compile(sys.argv[1], 'case', 'exec'))\n"
             "except ValueError as error:\n    print(error, file=sys.stderr); code = 2\n"
             "sys.stderr.write(f'\\n@peak {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}\\n'); sys.exit(code)\n")


#: Address space each command-line case may take (bytes): a runaway case fails (and counts as a spike,
#: its peak RSS being far over --spike) instead of bringing the kernel's OOM killer onto a shared machine.
CASE_ADDRESS_SPACE = 6 * 2**30


def _cap_address_space() -> None:
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (CASE_ADDRESS_SPACE, CASE_ADDRESS_SPACE))


def run_case(argv: list[str], cwd: Path, limit: float, spike_mib: float, baseline_kib: int, code: str | None = None):
    """(tracebacks, hangs, memory spikes, multi-line) of one command line (``python -m tweenlab ARGV``) or snippet."""
    command = [sys.executable, "-c", PEAK_CODE, code] if code is not None else [sys.executable, "-c", PEAK, "tweenlab", *argv]
    try:
        result = subprocess.run(command, cwd=cwd, env=ENV, capture_output=True, text=True, timeout=limit,
                                preexec_fn=_cap_address_space)
    except subprocess.TimeoutExpired:
        return 0, 1, 0, 0
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    peak = next((int(line.split()[1]) for line in lines if line.startswith("@peak")), 0)
    messages = [line for line in lines if not line.startswith("@peak") and not line.startswith("render ")
                and "it/s]" not in line and "frame/s]" not in line and "file/s]" not in line]
    # A process killed by a signal wrote no traceback and no peak: SIGKILL is what the kernel's OOM killer
    # sends (a memory spike); any other signal is a crash (counted with the tracebacks).
    killed = result.returncode < 0
    traceback = int(any("Traceback" in line for line in lines) or (killed and result.returncode != -signal.SIGKILL))
    spike = int((peak - baseline_kib) / 1024 > spike_mib or result.returncode == -signal.SIGKILL)
    multi = int(result.returncode != 0 and len(messages) > 1 and not traceback)
    return traceback, 0, spike, multi


def attack_commands(tally: Tally, top: Path, spike_mib: float, quick: bool) -> None:
    folder = top / "cli"
    folder.mkdir()
    model = make_sandbox(folder)
    spec = folder / "drive.toml"
    spec.write_text("width = 64\nheight = 48\n[[keys]]\ntime = 0.0\ntranslation = [0.0, 0.0, 0.0]\n"
                    "[[keys]]\ntime = 1.0\ntranslation = [0.0, 0.0, -2.0]\n")
    (folder / "big.toml").write_text(spec.read_text().replace("width = 64", "fps = 1e9\nwidth = 64"))
    (folder / "huge.toml").write_text(spec.read_text().replace("-2.0]", "1e308]"))
    os.mkfifo(folder / "fifo.toml")
    os.mkfifo(folder / "fifo.ms3d")
    (folder / "zero.ms3d").symlink_to("/dev/zero")
    os.mkfifo(folder / "fifo.glb")
    (folder / "zero.glb").symlink_to("/dev/zero")
    (folder / "zero.gltf").symlink_to("/dev/zero")
    subprocess.run([sys.executable, "-c", f"from PIL import Image; Image.new('I;16', (9000, 9000)).save({str(model / 'bomb.png')!r})"],
                   check=True, env=ENV)
    hostile_ms3d(model, "bomb.png").rename(model / "bomb.ms3d")
    bombs_gltf = gltf_bombs(model, model / "bomb.png")
    faces = "f " + " ".join(["1", "2", "3"] * (100_000 if quick else 333_334))
    (model / "fan.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n" + faces + "\n")
    Image.fromarray(np.random.default_rng(0).integers(0, 256, (2048, 2048, 3), dtype=np.uint8)).save(model / "big.png")
    hostile_ms3d(model, "big.png").rename(model / "big.ms3d")
    baseline = subprocess.run([sys.executable, "-c", PEAK_CODE, "import raster.render, tweenlab.cli"], env=ENV,
                              capture_output=True, text=True).stderr
    baseline_kib = int(baseline.split("@peak")[1].split()[0])
    small = ["--width", "64", "--height", "48"]
    out = str(folder / "x.png")
    cases = {
        "not files": [["render-model", str(folder / "fifo.ms3d"), "--out", out], ["render-model", str(folder / "zero.ms3d"), "--out", out],
                      ["render", str(folder / "fifo.toml"), "--out", str(folder / "o1")],
                      ["render-model", str(folder / "fifo.glb"), "--out", out], ["render-model", str(folder / "zero.glb"), "--out", out],
                      ["render-model", str(folder / "zero.gltf"), "--out", out]],
        "resources": [["render-model", str(model / "bomb.ms3d"), "--out", str(folder / "bomb.png"), *small],
                      ["render-model", str(model / "fan.obj"), "--out", str(folder / "fan.png"), *small],
                      ["render-model", str(model / "big.ms3d"), "--out", str(folder / "big.png"), *small],
                      ["render", str(spec), "--out", str(folder / "o2"), "--inbetweens", "1000000000"],
                      ["render", str(spec), "--out", str(folder / "o3"), "--fps", "1e12"],
                      ["render", str(folder / "big.toml"), "--out", str(folder / "o4")],
                      ["render-model", "--out", str(folder / "wide.png"), "--width", "16384", "--height", "16384"],
                      *[["render-model", str(path), "--out", str(folder / f"{path.stem}.png"), *small] for path in bombs_gltf]],
        "command lines": [["render-model", "--width", "abc", "--out", out], ["render-model", "--translate", "1e308,0,0", "--out", out],
                          ["render-model", "--camera", "eye=1e308,0,0", "--out", out], ["render-model", "--camera", "fov=nan", "--out", out],
                          ["render-model", str(folder / "two\nlines.ms3d"), "--out", out],
                          ["render-model", "--out", out, "--depth-out", out], ["render-model", "--ssaa", "0", "--out", out],
                          ["render-model", "--part-rotate", "frw:inf", "--out", out], ["render-model", "--background", "1,2", "--out", out],
                          ["render", str(folder / "huge.toml"), "--out", str(folder / "o5")], ["render", str(spec), "--out", str(folder / "o6"), "--jobs", "0"],
                          ["render", str(spec), "--out", str(folder / "o7"), "--method", "nope"], ["render", "missing.toml", "--out", "o"],
                          ["resize"], ["resize", "a.png", "b.png", "--scale", "-1"], ["experiment", "--keys", "1", "--out", str(folder / "e")],
                          ["experiment", "--width", "1e9", "--out", str(folder / "e")], ["experiment", "--methods", ",", "--out", str(folder / "e")],
                          ["plot", "--nope"], ["--nope"]],
    }
    snippets = {"resources": ["import interp; interp.inbetween_times([0, 1, 2], 10**9)",
                              "import imaging, numpy as np; a = np.zeros((16, 16)); imaging.ssim(a, a, data_range=1e308)",
                              "import imaging, numpy as np; a = np.zeros((16, 16)); imaging.ssim(a, a, data_range=[1, 2])",
                              "import interp; interp.Track([0, 1, 2], [0, 1e308, 0])",
                              "import interp; interp.Track([0, 1e-320, 2e-320], [0, 1, 2])"]}
    for family, argvs in cases.items():
        for argv in argvs:
            counts = run_case(argv, folder, 180, spike_mib, baseline_kib)
            _report(family, argv, counts)
            tally.add(family, tracebacks=counts[0], hangs=counts[1], memory_spikes=counts[2], multi_line=counts[3])
    for family, codes in snippets.items():
        for code in codes:
            counts = run_case([], folder, 120, spike_mib, baseline_kib, code=code)
            _report(family, code, counts)
            tally.add(family, tracebacks=counts[0], hangs=counts[1], memory_spikes=counts[2], multi_line=counts[3])


def _report(family, case, counts) -> None:
    """Name a failing case on stderr, so a non-zero count can be traced to its command line."""
    if any(counts):
        names = ("traceback", "hang", "memory spike", "multi-line")
        print(f"{family}: {case!r}: " + ", ".join(name for name, count in zip(names, counts) if count), file=sys.stderr)


# ------------------------------------------------------------------ interruptions and concurrency


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    found.append(int(entry.name))
            except (OSError, ValueError, IndexError):
                pass
    return found


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def attack_interruptions(tally: Tally, top: Path) -> None:
    from tweenlab.outputs import TEMPORARY_NAME, verify_image

    spec = top / "kill.toml"
    spec.write_text("width = 64\nheight = 48\n[[keys]]\ntime = 0.0\ntranslation = [0.0, 0.0, 0.0]\n"
                    "[[keys]]\ntime = 1.0\ntranslation = [0.0, 0.0, -2.0]\n")
    for kill_group in (False, True):
        out = top / f"killed_{kill_group}"
        command = [sys.executable, "-m", "tweenlab", "render", str(spec), "--out", str(out), "--inbetweens", "149",
                   "--jobs", "2", "--quiet"]
        process = subprocess.Popen(command, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                   start_new_session=True)
        deadline = time.monotonic() + 120
        while not list(out.glob("frame_*.png")) and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.05)
        workers = _children(process.pid)
        if kill_group:
            os.killpg(process.pid, signal.SIGKILL)
        else:
            process.send_signal(signal.SIGKILL)
        process.wait()
        time.sleep(5)
        hangs = sum(_alive(pid) for pid in workers)
        for pid in workers:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
        frames = sorted(out.glob("frame_*.png"))
        if frames:  # a truncated frame, as a kill in the middle of a non-atomic write would leave
            frames[0].write_bytes(frames[0].read_bytes()[:40])
        (out / ".frame_0120.png.abcd1234.tmp.png").write_bytes(b"")
        resumed = subprocess.run(command + ["--resume"], env=ENV, capture_output=True, text=True, timeout=300)
        left = [path for path in out.rglob("*") if TEMPORARY_NAME.match(path.name)]
        broken = [path for path in out.glob("frame_*.png") if not verify_image(path, (64, 48))]
        changed = subprocess.run(command + ["--resume", "--method", "linear"], env=ENV, capture_output=True, text=True,
                                 timeout=120)
        silently_kept = int(changed.returncode == 0)  # a different method must not keep the old frames
        tally.add("interruptions", tracebacks=int("Traceback" in resumed.stderr + changed.stderr), hangs=hangs,
                  half_written=len(left) + len(broken) + int(resumed.returncode != 0) + silently_kept)


def attack_concurrency(tally: Tally, top: Path) -> None:
    from raster.camera import default_camera
    from raster.jeep import build_jeep
    from raster.render import Renderer, RendererBusyError, RenderSettings

    out = top / "race"
    base = [sys.executable, "-m", "tweenlab", "experiment", "--width", "64", "--height", "48", "--keys", "2",
            "--inbetweens", "1", "--quiet", "--out", str(out)]
    runs = [subprocess.Popen(base + ["--methods", methods], env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             text=True) for methods in ("linear", "catmull-rom,bspline")]
    statuses = [run.wait(timeout=300) for run in runs]
    mixed = 1
    if (out / "results.json").exists():
        listed = sorted(json.loads((out / "results.json").read_text())["methods"])
        mixed = int(sorted(path.name for path in (out / "frames").iterdir()) != listed or sorted(statuses) != [0, 2])
    tally.add("concurrency", tracebacks=int(any("Traceback" in run.stderr.read() for run in runs)), half_written=mixed)

    mesh = build_jeep()
    verts = np.asarray(mesh.positions, np.float64)
    camera = default_camera(verts, 64 / 48)
    renderer = Renderer(mesh, RenderSettings(width=64, height=48))
    moved = verts + np.array([0.5, 0.0, 0.0])
    expected = [renderer.render(verts, camera).color.copy(), renderer.render(moved, camera).color.copy()]
    wrong = []

    def loop(which):
        for _ in range(300):
            try:
                frame = renderer.render(verts if which == 0 else moved, camera).color
            except RendererBusyError:
                continue
            wrong.append(not np.array_equal(frame, expected[which]))

    threads = [threading.Thread(target=loop, args=(which,)) for which in (0, 1)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    tally.add("concurrency", half_written=sum(wrong))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mutations", type=int, default=600, help="mutated MS3D files (half as many OBJ); default 600")
    parser.add_argument("--seed", type=int, default=9)
    parser.add_argument("--spike", type=float, default=512.0, help="MiB of peak RSS growth that counts as a spike")
    parser.add_argument("--quick", action="store_true", help="100 mutations and a smaller OBJ fan")
    args = parser.parse_args()
    if not hasattr(os, "mkfifo") or not Path("/proc").is_dir():
        print("the attack needs POSIX FIFOs and /proc (Linux)")
        return 1
    tally = Tally()
    watch = OpenWatch()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="tweenlab-attack-") as folder:
        top = Path(folder)
        attack_loaders(tally, watch, 100 if args.quick else args.mutations, args.seed, top / "loaders")
        attack_gltf(tally, watch, 100 if args.quick else args.mutations, args.seed, top / "gltf", args.spike)
        attack_commands(tally, top, args.spike, args.quick)
        attack_interruptions(tally, top)
        attack_concurrency(tally, top)
    print(tally.table())
    print(f"\n{sum(row['cases'] for row in tally.rows.values())} cases in {time.perf_counter() - started:.0f} s "
          f"(seed {args.seed}; spikes: peak RSS growth over {args.spike:g} MiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
