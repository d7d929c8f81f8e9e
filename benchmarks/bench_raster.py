"""The numba rasterizer against Mesa's llvmpipe (moderngl, EGL): compile time, the edit loop, frame times.

    python benchmarks/bench_raster.py [--repeats N] [--quick] [--model PATH] [--threads 1,2] [--skip ...]

Sections, each in fresh processes so that one does not warm the next:

1. cold compile per stage: the first frame in a new process with an empty
   ``NUMBA_CACHE_DIR``, with numba's compile events summed per kernel module
   (exclusive times: a function's own compile, not its callees'), CPU seconds
   beside wall seconds (on a shared machine the wall clock also counts others' work), then the command line's
   way (``compile_ahead``), the median of ``COLD_RUNS`` runs, each with an empty cache; Python's bytecode of
   the packages is written first (``byte_compile``), so that the runs time numba's compile, not Python's;
2. the edit loop: in a copy of the package with a warm cache, one line of
   ``raster/stages.py`` changed, then changed back: the next frame in a new
   process each time (the fingerprinted cache recompiles what depends on the edit);
3. warm frame times against llvmpipe, one table per thread count
   (``NUMBA_NUM_THREADS = LP_NUM_THREADS``, set before either starts; the 1-thread table pinned to one
   core), medians over
   the repeats, taken in ``FRAME_ROUNDS`` turns (ours, then llvmpipe's, and again), so that a slow
   spell of the machine falls on both; llvmpipe's time including the read-back.  Scenes: the jeep at
   784x364 textured with the depth test; tiled to ~20k, 200k (and 2M) triangles;
   the jeep at 1920x1080 (and 3840x2160);
4. the 2-thread frames quiet and beside a busy process (one core spinning), in
   alternated spells in one process, ours and llvmpipe's in turns within each spell, as ratios:
   ours, llvmpipe's, and ours over llvmpipe's.

The machine is shared: quote ``ours / llvmpipe`` from the same run and the load
average the script prints.  Targets (issue 8): cold first frame <= 3 s, edit loop
<= 4 s, ours / llvmpipe <= 1.0 on every row, ours / llvmpipe beside the busy process
<= 1.2 x its quiet value.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

if "--threads-child" in sys.argv:  # one thread count per process: llvmpipe and numba read these at start
    _threads = sys.argv[sys.argv.index("--threads-child") + 1]
    os.environ["LP_NUM_THREADS"] = os.environ["NUMBA_NUM_THREADS"] = _threads
    # The 1-thread table on one core: ours draws on the calling thread, llvmpipe on a worker thread of its own, which
    # the OS may put on the other core.  A process's frames here are sometimes slow throughout (one fresh process of
    # eight drew the jeep's 1-thread frame in 7.9 ms instead of 4.8-5.5); where that is its core, two threads on two
    # cores would be timed on two machines.  llvmpipe's 1-thread frames took the same time pinned (5.34-7.30 ms at
    # 784x364, 28.5-29.8 ms at 1920x1080) as not (5.63 and 29.8 ms).
    if _threads == "1" and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
os.environ.setdefault("LP_NUM_THREADS", "2")  # llvmpipe reads it when its first context is created

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from raster.camera import default_camera  # noqa: E402
from raster.mesh import Mesh  # noqa: E402
from raster.render import Renderer, RenderSettings  # noqa: E402

PSIONIC = REPO.parent / "shared" / "assets" / "psionic-jeep" / "jeep1.ms3d"
FILTERS = {"bilinear": "LINEAR", "nearest": "NEAREST"}  # the same filter on both sides, no mipmaps


def load_jeep(path: str | None):
    from raster.ms3d import load_ms3d

    if path:
        return load_ms3d(path), Path(path).name
    if PSIONIC.is_file():
        return load_ms3d(PSIONIC), "Psionic jeep"
    from raster.jeep import load_default_jeep

    return load_default_jeep(), "embedded jeep"


def tiled(mesh: Mesh, target_triangles: int) -> Mesh:
    """Copies of ``mesh`` on a grid in the x-y plane, to at least ``target_triangles``."""
    copies = max(1, int(np.ceil(target_triangles / mesh.triangle_count)))
    columns = int(np.ceil(np.sqrt(copies * 2.2)))
    rows = int(np.ceil(copies / columns))
    low, high = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    step = (high - low) * 1.05
    offsets = np.array([[c * step[0], r * step[1], 0.0] for r in range(rows) for c in range(columns)][:copies])
    vertex_count = mesh.vertex_count
    positions = (mesh.positions[None] + offsets[:, None]).reshape(-1, 3)
    triangles = (mesh.triangles[None] + (np.arange(copies) * vertex_count)[:, None, None]).reshape(-1, 3)
    return Mesh(positions, triangles.astype(np.int32), np.tile(mesh.corner_uvs, (copies, 1, 1)),
                np.tile(mesh.corner_normals, (copies, 1, 1)), np.tile(mesh.triangle_parts, copies),
                np.tile(mesh.vertex_parts, copies), list(mesh.part_names), mesh.part_pivots,
                mesh.part_materials, mesh.materials, source=f"{copies} x {mesh.source}")


def frame_times_ms(function, repeats: int, warmup: int = 1) -> list[float]:
    for _ in range(warmup):
        function()
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        times.append((time.perf_counter() - started) * 1e3)
    return times


#: Turns of the frame tables: ours, then llvmpipe's, then ours again...  This machine runs 1.2-2x slower in some
#: spells than in others (seconds to minutes); one renderer's frames all taken before the other's made the 2-thread
#: jeep's ratio move from 0.89 to 1.23 between runs, a spell on one side only.
FRAME_ROUNDS = 3


def alternated_frame_times(functions, repeats: int, rounds: int = FRAME_ROUNDS) -> list[list[float]]:
    """Each of ``functions``' frame times (ms), at least ``repeats`` of each, taken in ``rounds`` turns, one function's
    frames after the other's (a warm-up frame at the start of each turn)."""
    per_round = max(1, -(-repeats // rounds))
    times = [[] for _ in functions]
    for _round in range(rounds):
        for function, taken in zip(functions, times):
            taken += frame_times_ms(function, per_round)
    return times


class Llvmpipe:
    """The same scene on Mesa's software rasterizer, through a standalone moderngl EGL context."""

    VERTEX = """
        #version 330
        uniform mat4 world_to_clip;
        in vec3 position;
        in vec2 uv;
        out vec2 v_uv;
        void main() { v_uv = uv; gl_Position = world_to_clip * vec4(position, 1.0); }
    """
    FRAGMENT = """
        #version 330
        uniform sampler2D image;
        in vec2 v_uv;
        out vec4 colour;
        void main() { colour = vec4(texture(image, v_uv).rgb, 1.0); }
    """

    def __init__(self):
        import moderngl

        self.moderngl = moderngl
        self.context = moderngl.create_standalone_context(backend="egl")
        self.renderer = self.context.info.get("GL_RENDERER", "?")
        self.program = self.context.program(vertex_shader=self.VERTEX, fragment_shader=self.FRAGMENT)

    def prepare(self, mesh: Mesh, camera, width: int, height: int, filter_name: str):
        ctx = self.context
        corners = mesh.positions[mesh.triangles].reshape(-1, 3).astype("f4")
        uvs = np.asarray(mesh.corner_uvs, dtype="f4").reshape(-1, 2)
        data = np.hstack([corners, uvs]).astype("f4")
        vbo = ctx.buffer(data.tobytes())
        vao = ctx.vertex_array(self.program, [(vbo, "3f 2f", "position", "uv")])
        texture_image = next((m.texture for m in mesh.materials if m.texture is not None), None)
        if texture_image is None:
            texture_image = np.full((1, 1, 3), 200, np.uint8)
        texture_image = np.ascontiguousarray(np.asarray(texture_image)[::-1, :, :3])  # GL row 0 is the bottom
        texture = ctx.texture((texture_image.shape[1], texture_image.shape[0]), 3, texture_image.tobytes())
        gl_filter = getattr(self.moderngl, FILTERS[filter_name])
        texture.filter = (gl_filter, gl_filter)
        fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer((width, height), 3)],
                              depth_attachment=ctx.depth_renderbuffer((width, height)))
        matrix = camera.view_projection(width / height).T.astype("f4")  # column-major for GLSL
        program = self.program

        def frame():
            fbo.use()
            ctx.enable(self.moderngl.DEPTH_TEST)
            ctx.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
            texture.use(0)
            program["world_to_clip"].write(matrix.tobytes())
            vao.render(self.moderngl.TRIANGLES)
            pixels = fbo.read(components=3)
            return np.frombuffer(pixels, np.uint8).reshape(height, width, 3)[::-1]

        def release():
            for resource in (vao, vbo, texture, fbo):
                resource.release()

        return frame, release


COLD_SCRIPT = textwrap.dedent("""
    import json, sys, time
    started, cpu_started = time.perf_counter(), time.process_time()
    sys.path.insert(0, {repo!r})
    if {ahead!r}:
        import gc
        import tweenlab.cli  # the command line's settings for numba, made before numba is imported
        gc.disable()  # as tweenlab.cli.run_program starts a command
    from numba.core import event
    exclusive, stack = {{}}, []

    class Listener(event.Listener):
        def on_start(self, ev):
            stack.append([ev.data["dispatcher"].py_func.__module__, time.process_time(), 0.0])

        def on_end(self, ev):
            module, start, children = stack.pop()
            spent = time.process_time() - start
            exclusive[module] = exclusive.get(module, 0.0) + spent - children
            if stack:
                stack[-1][2] += spent

    event.register("numba:compile", Listener())
    from raster.camera import default_camera
    from raster.render import Renderer, RenderSettings
    model = {model!r}
    if model:
        from raster.ms3d import load_ms3d
        mesh = load_ms3d(model)
    else:
        from raster.jeep import load_default_jeep
        mesh = load_default_jeep()
    renderer = Renderer(mesh, RenderSettings(texture_filter={filter!r}))
    if {ahead!r}:
        from tweenlab.compile_ahead import compile_ahead
        compile_ahead()
        tweenlab.cli.start_collecting()  # as tweenlab.commands.compile_notice ends the command's start
    before, cpu_before = time.perf_counter(), time.process_time()
    renderer.render(mesh.positions, default_camera(mesh.positions, 784 / 364))
    print(json.dumps(dict(frame_s=time.perf_counter() - before, frame_cpu_s=time.process_time() - cpu_before,
                          total_s=time.perf_counter() - started, total_cpu_s=time.process_time() - cpu_started,
                          modules=exclusive)))
""")


def cold_frame(repo: Path, model_path: str | None, filter_name: str, cache_dir: str | None,
               ahead: bool = False) -> dict:
    """The first frame in a new process: with ``cache_dir`` numba's cache goes there (empty: compiles),
    without it to the package's own __pycache__ (as a student's edits are).  ``ahead``: the command line's
    way, its settings for numba (``tweenlab.cli``), the collector off from the start and first
    ``tweenlab.compile_ahead`` (two processes compile at once), then ``cli.start_collecting``."""
    import json

    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("PYTHONPATH", None)
    if cache_dir:
        env["NUMBA_CACHE_DIR"] = cache_dir
    script = COLD_SCRIPT.format(repo=str(repo), model=model_path, filter=filter_name, ahead=ahead)
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True,
                            cwd=str(repo), timeout=900)
    return json.loads(result.stdout.strip().splitlines()[-1])


def cpu_note() -> str:
    """The CPU numba compiles for, and whether the rasterizer's loops get masked tails there (``imaging.compiled``)."""
    import llvmlite.binding as llvm

    from imaging.compiled import masked_tails_here

    tails = "masked" if masked_tails_here() else "scalar (masked stores are slow here)"
    return f"{llvm.get_host_cpu_name()}; the rasterizer's loop tails {tails}"


def load_note() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.1f} (1 min), {five:.1f} (5 min) on {os.cpu_count()} cores"


#: The packages a first frame imports, whose Python bytecode ``byte_compile`` writes before the cold runs.
PACKAGES = ("raster", "imaging", "interp", "tweenlab")
#: Cold first frames the command line's way, each with an empty cache: the table gives their median.
COLD_RUNS = 3


def byte_compile(repo: Path) -> None:
    """Write the Python bytecode of ``repo``'s packages (``__pycache__``, as pip does when it installs a package and
    as Python does on a first import), so that a cold first frame measures numba's compile, not Python's: where
    ``PYTHONDONTWRITEBYTECODE`` is set, as on the machine these figures were taken on, Python never writes it
    itself, and every new process would compile the source of the modules it imports (0.07-0.10 s of the jeep's
    first frame there)."""
    import compileall

    for package in PACKAGES:
        compileall.compile_dir(str(repo / package), quiet=1)


def compile_section(model_path, filter_name) -> None:
    byte_compile(REPO)
    with tempfile.TemporaryDirectory() as cache_dir:
        cold = cold_frame(REPO, model_path, filter_name, cache_dir)
        warm = cold_frame(REPO, model_path, filter_name, cache_dir)
    aheads = []
    for _run in range(COLD_RUNS):
        with tempfile.TemporaryDirectory() as cache_dir:
            aheads.append(cold_frame(REPO, model_path, filter_name, cache_dir, ahead=True))
    ahead = sorted(aheads, key=lambda run: run["total_s"])[len(aheads) // 2]
    print(f"\n## 1. cold compile per stage ({load_note()})\n")
    print("| kernel module | compile CPU s (exclusive) |")
    print("|---|---:|")
    for module, seconds in sorted(cold["modules"].items(), key=lambda item: -item[1]):
        if seconds >= 0.05:
            print(f"| {module} | {seconds:.2f} |")
    print()
    print("| first frame in a new process | render() wall s | render() CPU s | process start to frame wall s |")
    print("|---|---:|---:|---:|")
    print(f"| empty numba cache (compiles) | {cold['frame_s']:.2f} | {cold['frame_cpu_s']:.2f} | {cold['total_s']:.2f} |")
    print(f"| warm numba cache (loads) | {warm['frame_s']:.2f} | {warm['frame_cpu_s']:.2f} | {warm['total_s']:.2f} |")
    print(f"| empty cache, the command line's way (compile_ahead: two processes), the median of {COLD_RUNS} runs | "
          f"{ahead['frame_s']:.2f} | {ahead['frame_cpu_s']:.2f} | {ahead['total_s']:.2f} |")
    each_run = " / ".join(f"{run['total_s']:.2f}" for run in aheads)
    print(f"\nThe command line's way, process start to frame, each run: {each_run} s (Python's bytecode written "
          "first: ``byte_compile``)")


def edit_loop_section(model_path, filter_name) -> None:
    """Copy the packages, warm the copy's own cache, edit one stage, render, undo, render."""
    import shutil

    with tempfile.TemporaryDirectory() as folder:
        copy = Path(folder)
        for package in PACKAGES:
            shutil.copytree(REPO / package, copy / package, ignore=shutil.ignore_patterns("__pycache__"))
        byte_compile(copy)
        cold_frame(copy, model_path, filter_name, None)  # compiles into copy/raster/__pycache__
        stage_file = copy / "raster" / "stages.py"
        original = stage_file.read_text()
        line = "    return bary_clip[0] * values[0] + bary_clip[1] * values[1] + bary_clip[2] * values[2]"
        assert line in original, "the edited line of stages.interpolate moved: update the benchmark"
        stage_file.write_text(original.replace(line, line.replace("bary_clip[2] * values[2]", "values[2] * bary_clip[2]")))
        edited = cold_frame(copy, model_path, filter_name, None)
        stage_file.write_text(original)
        reverted = cold_frame(copy, model_path, filter_name, None)
        again = cold_frame(copy, model_path, filter_name, None)
        stage_file.write_text(original.replace(line, line.replace("bary_clip[0] * values[0]", "values[0] * bary_clip[0]")))
        edited_ahead = cold_frame(copy, model_path, filter_name, None, ahead=True)
        stage_file.write_text(original)
    print(f"\n## 2. the edit loop: one line of raster/stages.py:interpolate ({load_note()})\n")
    print("| step | process start to frame wall s | CPU s |")
    print("|---|---:|---:|")
    for name, run in (("edited", edited), ("reverted", reverted), ("unchanged (warm)", again),
                      ("edited, the command line's way (compile_ahead: two processes; CPU s of this one only, "
                       "not the helper's)", edited_ahead)):
        print(f"| {name} | {run['total_s']:.2f} | {run['total_cpu_s']:.2f} |")


def open_llvmpipe():
    try:
        return Llvmpipe()
    except Exception as error:  # moderngl missing, or no EGL: say why and go on with ours alone
        print(f"# llvmpipe skipped: {type(error).__name__}: {error}", file=sys.stderr)
        return None


def scenes(args):
    """``(name, mesh, width, height, camera, repeats)`` of the tables, in order."""
    jeep, _jeep_name = load_jeep(args.model)
    listed = [("jeep", jeep, 784, 364)]
    for target in (20_000, 200_000) + (() if args.quick else (2_000_000,)):
        listed.append((f"tiled {target // 1000}k", tiled(jeep, target), 784, 364))
    listed.append(("jeep", jeep, 1920, 1080))
    if not args.quick:
        listed.append(("jeep", jeep, 3840, 2160))
    for name, mesh, width, height in listed:
        camera = default_camera(mesh.positions, width / height,
                                direction=(-0.62, 0.42, -0.66) if name == "jeep" else (-0.2, 0.3, -1.0))
        repeats = args.repeats if mesh.triangle_count < 1_000_000 and width < 3000 else max(5, args.repeats // 3)
        yield name, mesh, width, height, camera, repeats


def frame_table(args) -> list[tuple]:
    """The warm table in this process (threads fixed by the environment before import)."""
    gl = open_llvmpipe()
    rows = []
    for name, mesh, width, height, camera, repeats in scenes(args):
        renderer = Renderer(mesh, RenderSettings(width=width, height=height, texture_filter=args.filter))
        frames = [lambda: renderer.render(mesh.positions, camera)]
        if gl is not None:
            frame, release = gl.prepare(mesh, camera, width, height, args.filter)
            frames.append(frame)
        times = alternated_frame_times(frames, repeats)
        ours, theirs, agreement = float(np.median(times[0])), None, ""
        if gl is not None:
            theirs = float(np.median(times[1]))
            ours_image, their_image = renderer.render(mesh.positions, camera).color, frame()
            release()
            mse = np.mean((ours_image.astype(np.float64) - their_image) ** 2)
            agreement = f"{10 * np.log10(255 ** 2 / mse):.1f} dB" if mse > 0 else "identical"
        rows.append((name, mesh.triangle_count, f"{width}x{height}", ours, theirs, agreement))
        del renderer
    return rows


#: Quiet and busy spells per scene in the busy table, alternated (the machine's own load falls on both).
BUSY_ROUNDS = 3

#: Turns of ours and llvmpipe's frames within each spell of the busy table.  Where the process spinning beside
#: them runs moves within a spell, and with it the frames' time (the same code's 200k-triangle frames took 45 ms in
#: one spell and 61 ms in the next): one renderer's frames all taken before the other's put the two in different
#: parts of the spell.
BUSY_TURNS = 4


def busy_table(args) -> list[tuple]:
    """Per scene, ``BUSY_ROUNDS`` rounds of: frames quiet, then frames beside a process spinning on one
    core, ours and llvmpipe's in each spell, in ``BUSY_TURNS`` turns.  Rows ``(name, size, ours quiet, ours busy,
    llvmpipe quiet, llvmpipe busy)``, medians in ms over every round's frames."""
    gl = open_llvmpipe()
    rows = []
    for name, mesh, width, height, camera, repeats in scenes(args):
        renderer = Renderer(mesh, RenderSettings(width=width, height=height, texture_filter=args.filter))
        ours_frame = lambda: renderer.render(mesh.positions, camera)  # noqa: E731
        gl_frame, release = gl.prepare(mesh, camera, width, height, args.filter) if gl else (None, None)
        times = {key: [] for key in ("ours quiet", "ours busy", "gl quiet", "gl busy")}
        per_spell = 2 * max(3, repeats // BUSY_ROUNDS)
        frames = [ours_frame] + ([gl_frame] if gl_frame is not None else [])
        for _round in range(BUSY_ROUNDS):
            for spell in ("quiet", "busy"):
                spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if spell == "busy" else None
                try:
                    if spinner is not None:
                        time.sleep(0.2)  # the spinner running before the first frame
                    spell_times = alternated_frame_times(frames, per_spell, rounds=BUSY_TURNS)
                    for side, taken in zip(("ours", "gl"), spell_times):
                        times[f"{side} {spell}"] += taken
                finally:
                    if spinner is not None:
                        spinner.kill()
                        spinner.wait()
        if release is not None:
            release()
        medians = [float(np.median(times[key])) if times[key] else None for key in times]
        rows.append((name, f"{width}x{height}", *medians))
        del renderer
    return rows


def run_table(args, threads: int, busy: bool = False) -> list:
    """``frame_table`` (with ``busy``: ``busy_table``) in a child process with ``threads`` threads on both sides."""
    import json

    command = [sys.executable, __file__, "--threads-child", str(threads), "--repeats", str(args.repeats),
               "--filter", args.filter] + (["--quick"] if args.quick else []) + (["--model", args.model] if args.model else [])
    result = subprocess.run(command + (["--busy-child"] if busy else []), capture_output=True, text=True, check=True,
                            timeout=3600)
    return json.loads(result.stdout.strip().splitlines()[-1])


def print_table(title: str, rows: list) -> None:
    print(f"\n## {title}\n")
    print("| scene | triangles | size | ours ms | ours fps | llvmpipe ms | llvmpipe fps | ours / llvmpipe | PSNR ours vs llvmpipe |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|")
    for name, triangles, size, ours, theirs, agreement in rows:
        their_text = f"{theirs:.2f} | {1e3 / theirs:.0f} | {ours / theirs:.2f}" if theirs else "- | - | -"
        print(f"| {name} | {triangles:,} | {size} | {ours:.2f} | {1e3 / ours:.0f} | {their_text} | {agreement or '-'} |")


def print_busy_table(rows: list) -> None:
    print(f"\n## 4. warm frames, 2 threads, quiet and beside a process spinning on one core, {BUSY_ROUNDS} rounds "
          f"alternated, ours and llvmpipe's in {BUSY_TURNS} turns in each ({load_note()})\n")
    print("The target is the last column: our ratio to llvmpipe beside the busy process over that ratio quiet, "
          "<= 1.2 (ours degrades no more than 1.2x llvmpipe's degradation).\n")
    print("| scene | size | ours quiet ms | ours busy ms | ours busy / quiet | llvmpipe busy / quiet "
          "| (ours / llvmpipe) busy / quiet |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for name, size, ours_q, ours_b, gl_q, gl_b in rows:
        gl_text = f"{gl_b / gl_q:.2f} | {(ours_b / ours_q) / (gl_b / gl_q):.2f}" if gl_q and gl_b else "- | -"
        print(f"| {name} | {size} | {ours_q:.2f} | {ours_b:.2f} | {ours_b / ours_q:.2f} | {gl_text} |")


def main(argv=None) -> int:
    import json

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--quick", action="store_true", help="skip the 2M-triangle and 4K scenes")
    parser.add_argument("--model", default=None, help="an .ms3d jeep (default: the Psionic jeep if present, else ours)")
    parser.add_argument("--filter", choices=sorted(FILTERS), default="bilinear", help="texture filter on both sides")
    parser.add_argument("--threads", default="1,2", help="thread counts of the frame tables (default 1,2)")
    parser.add_argument("--skip", action="append", default=[], choices=("compile", "edit", "frames", "busy"),
                        help="leave a section out (repeatable)")
    parser.add_argument("--threads-child", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--busy-child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.threads_child is not None:
        print(json.dumps(busy_table(args) if args.busy_child else frame_table(args)))
        return 0

    jeep, jeep_name = load_jeep(args.model)
    model_path = args.model or (str(PSIONIC) if PSIONIC.is_file() else None)
    import numba

    print(f"# {jeep_name}: {jeep.triangle_count} triangles; texture filter {args.filter}, depth test, no lighting")
    print(f"# numba {numba.__version__}; llvmpipe through moderngl EGL, LP_NUM_THREADS = NUMBA_NUM_THREADS per table")
    print(f"# CPU {cpu_note()}")
    print(f"# {load_note()} at the start")
    if "compile" not in args.skip:
        compile_section(model_path, args.filter)
    if "edit" not in args.skip:
        edit_loop_section(model_path, args.filter)
    if "frames" not in args.skip:
        for threads in (int(t) for t in args.threads.split(",")):
            print_table(f"3. warm frames, {threads} thread{'s' if threads > 1 else ''} each ({load_note()})",
                        run_table(args, threads))
    if "busy" not in args.skip:
        print_busy_table(run_table(args, 2, busy=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
