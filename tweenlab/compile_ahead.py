"""The first run on a machine: compile the kernels on two cores at once.

numba compiles each kernel the first time it is called and keeps the machine code in
its on-disk cache; compiling is numba's own Python code, under a lock, so one process
compiles one function at a time.  With an empty cache a command would compile, one
after the other: the front end's kernels (projection, triangle setup, binning), the
tile kernel (the most code: the stages of ``raster/stages.py`` and the samplers) and,
for the experiment, SSIM.  ``compile_ahead`` splits that work between two processes:

- a helper process compiles, into the same cache, what the shading pass's chain of calls needs first
  (``"shading-stages"``: the primitive's corners, and ``bilinear_span`` and its samplers), then the
  stages the visibility pass calls (``"visibility-stages"``: the triangle setup, the span coverage and the
  depth test), saying each job's name when it is done;
- meanwhile this process compiles a tile's clear and store and the rest of the shading pass
  (``HERE_FIRST``, ``Renderer.compile_tile_pass``: with the argument types the tile kernel gives them,
  from an empty frame's bundles), which by the time it comes to those stages finds them in the cache;
- then each process, as it comes free, takes the next of the other jobs (``EITHER_PROCESS``, the longest
  first): SSIM for the experiment, the front end's three kernels (``JOB_GROUPS``), the tile kernel
  alone (``compile_tile_driver``: it calls the two passes through their addresses, ``imaging/pass_calls.py``,
  so it needs only the clear and the store it links) and the visibility pass (here once the helper has said
  "visibility-stages");
- this process then waits for the helper to finish its jobs (a kernel the helper is still compiling when the
  work first calls it would be compiled twice).

The helper is a fork of this process where that is safe (``_can_fork``: Linux, one thread), made once
numba has loaded its registries, so it starts compiling at once; else a new interpreter
(``python -m tweenlab.compile_ahead PARENT_PID CLAIMS JOB ...``), which first spends 1.5-2 s of CPU
importing and setting up numba.  The shading pass's chain of calls (its primitive setup, then the span
stages, then itself) is the part that cannot be split: each needs what the one before it returns.

Each job is done by one process: the one that first creates its file in a folder of claims (``claim``), as it
begins the job; the other skips it.  Both go through the shared jobs in the same order, so they share them out as
a queue: whoever is free takes the longest left.  Before, the helper had the front end as one job (0.97 s of CPU)
after its stages, and this process the visibility pass and the tile kernel after the shading pass: in the jeep's
cold first frame the helper ended 0.22-0.25 s before this process (two timelines).  With the front end in three
jobs and the four shared, the two ended within 0.02-0.09 s of each other (two timelines); the frame the command
line's way took 0.96 and 0.99x the time (medians of the ratios of 12 and 8 alternating pairs, in a slow hour: the
machine's noise is larger than the change), the README's first command cold 0.94x (8 alternating pairs, 6.9 s
against 7.3 s, medians).

Only the jobs with something to compile are given to the helper (``pending_jobs``: after an edit to
one stage most kernels load from the cache), and no helper starts when one process has all the
work.  numba writes each cache file whole (a temporary file, renamed), so neither process reads
half a file; a kernel the helper did not manage to compile is compiled here when first
called, as it would have been.  Nothing happens with ``NUMBA_DISABLE_JIT=1``, with one
usable core (``NUMBA_NUM_THREADS=1`` included: ``usable_cores``), when the cache already holds
the tile kernel, off POSIX (``select`` waits on pipes only there) or when no helper can be
started (``_interpreter``).  A helper that dies
is a helper that said nothing more; one silent for ``HELPER_TIMEOUT_SECONDS`` is stopped, and
this process compiles what is missing, so the helper never holds up the command for longer.
Measured on the 2-core machine (15 Dec 2026): the README's first command with an empty cache
took 9.5-9.7 s wall compiling in one process, 7.8-7.9 s wall (11.2 s CPU) with the helper; later that
day, quiet and with the garbage collector out of the compiles, 6.6-7.0 s with the helper.  On a slower
machine (21 Dec 2026, about 2.2x the time for the same work), the jeep's first frame the command line's way
took 0.73-0.85x the time once the helper was forked and compiled the texture stages (six alternating pairs):
this process compiles a tile's clear and store (0.3 s), the rest of the shading pass (2.0-3.4 s) and the tile
kernel (0.8-1.3 s); the helper the texture stages (1.3-2.1 s), the visibility pass (1.1-1.8 s) and the front
end (1.3-2.3 s), and the two end within 0.1-0.6 s of each other.  Once the tile kernel called the passes by
address, the visibility pass's machine code was made in the helper, which then ended 0.8-0.9 s after this
process; with the pass itself compiled here (its stages in the helper), the jeep's first frame took 0.87-0.97x
the time (four alternating pairs, medians 5.76 / 6.08 s).
"""
from __future__ import annotations

import gc
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time

#: Seconds to wait for the helper before going on without it (it normally needs a few).
HELPER_TIMEOUT_SECONDS = 300


def _tiny_renderer():
    """A Renderer of one textured triangle: its kernels' types are those of any mesh's."""
    import numpy as np

    from raster.mesh import flat_mesh
    from raster.render import Renderer, RenderSettings

    texture = np.zeros((4, 4, 3), np.uint8)
    mesh = flat_mesh([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)], [[0, 1, 2]],
                     uvs=[(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], texture=texture)
    return Renderer(mesh, RenderSettings(width=8, height=8))


def compile_visibility_stages() -> None:
    """The stages that the tile kernel's visibility pass calls (coverage and depth test:
    ``Renderer.compile_visibility_stages``), for the process compiling the shading pass, then the pass itself."""
    _tiny_renderer().compile_visibility_stages()


def compile_shading_stages() -> None:
    """What the shading pass's chain of calls needs first, the primitive's corners and the bilinear texel fetch
    (``Renderer.compile_shading_stages``), for the process compiling the rest of the shading pass meanwhile.
    Compiling the corners here too moved 0.14 s from that process, which ended 0.1-0.5 s after the helper: the
    jeep's cold first frame the command line's way 3.10-3.41 s against 3.12-3.88 s (five alternating pairs,
    medians 3.33 / 3.53 s)."""
    _tiny_renderer().compile_shading_stages()


def compile_tile_driver() -> None:
    """The tile kernel alone (``Renderer.compile_tile_driver``): it calls the two passes by address, so either process
    may compile it while the other compiles a pass."""
    _tiny_renderer().compile_tile_driver()


def compile_visibility_pass() -> None:
    """The visibility pass (``Renderer.compile_tile_pass``), once its stages are in the cache."""
    _tiny_renderer().compile_tile_pass("visibility_pass")


def compile_projection() -> None:
    """The front end's projection of the vertices (``clip.project_vertex_range``)."""
    _tiny_renderer().compile_front_end_kernel("project_vertex_range")


def compile_triangle_setup() -> None:
    """The front end's triangle setup (``rasterize.setup_triangle_range``)."""
    _tiny_renderer().compile_front_end_kernel("setup_triangle_range")


def compile_binning() -> None:
    """The front end's binning into tiles (``rasterize.bin_chunk``)."""
    _tiny_renderer().compile_front_end_kernel("bin_chunk")


def compile_ssim() -> None:
    """SSIM's kernels for 8-bit images, as the experiment scores its frames."""
    import numpy as np

    from imaging import ssim

    image = np.zeros((24, 24, 3), np.uint8)
    ssim(image, image)


#: What the helper process can compile, by name.
HELPER_JOBS = {"shading-stages": compile_shading_stages, "visibility-stages": compile_visibility_stages,
               "ssim": compile_ssim, "binning": compile_binning, "projection": compile_projection,
               "tile-kernel": compile_tile_driver, "visibility-pass": compile_visibility_pass,
               "triangle-setup": compile_triangle_setup}
#: Names for several jobs, as callers ask for them.
JOB_GROUPS = {"front-end": ("projection", "triangle-setup", "binning")}
#: The helper's first jobs, whatever it is asked for: what the tile kernel's passes call.
TILE_KERNEL_JOBS = ("shading-stages", "visibility-stages")
#: What this process compiles first (``Renderer.compile_tile_pass``), in this order: a tile's clear and store, which
#: give the helper time to finish the shading stages, then the rest of the shading pass.
HERE_FIRST = ("clear_tile", "store_depth", "shading_pass")
#: The rest of the tile kernel, given whatever is asked for: either process takes these.
TILE_KERNEL_REST = ("tile-kernel", "visibility-pass")
#: The jobs taken by whichever process is free first, each process going through them in this order: the longest
#: first (compile CPU on the 2-core machine, one process: SSIM 1.5 s, the binning 0.48 s, the projection 0.32 s, the
#: tile kernel 0.28 s, the visibility pass 0.26 s, the triangle setup 0.17 s), so that what is left at the end is
#: short.  The helper comes to them after its first jobs, this process after its own.
EITHER_PROCESS = ("ssim", "binning", "projection", "tile-kernel", "visibility-pass", "triangle-setup")


def job_kernels(job: str) -> list:
    """The numba functions that the helper job ``job`` (or the tile kernel's shading pass, ``"shading"``) calls:
    ``kernel_cache.kernels_to_compile`` of them is what the job compiles."""
    from raster import clip, rasterize, stages, texture, tiles

    kernels = {"visibility-stages": [tiles.primitive_corners, rasterize.pixel_bbox, stages.triangle_setup,
                                     stages.span_coverage, stages.depth_test_span],
               "shading-stages": [tiles.primitive_corners, texture.level_geometry, texture.bilinear_span],
               "shading": [tiles.shading_pass], "visibility-pass": [tiles.visibility_pass],
               "tile-kernel": [tiles.raster_tile_list], "projection": [clip.project_vertex_range],
               "triangle-setup": [rasterize.setup_triangle_range], "binning": [rasterize.bin_chunk]}
    if job == "ssim":
        from imaging.metrics import _ssim_valid

        return [_ssim_valid]
    if job in JOB_GROUPS:
        return [kernel for part in JOB_GROUPS[job] for kernel in kernels[part]]
    if job not in kernels:
        raise ValueError(f"compile_ahead: unknown job {job!r}; known: {', '.join([*HELPER_JOBS, *JOB_GROUPS])}")
    return kernels[job]


def pending_jobs(jobs: tuple[str, ...]) -> list[str]:
    """Those of ``jobs`` with something to compile (``kernel_cache.kernels_to_compile``: an edit to one stage leaves
    most kernels cached)."""
    from imaging.kernel_cache import kernels_to_compile

    return [job for job in jobs if kernels_to_compile(job_kernels(job))]


def usable_cores() -> int:
    """The cores this process may use: those it may run on, at most ``NUMBA_NUM_THREADS`` (the user's
    limit on numba's threads, read by numba at import; ``NUMBA_NUM_THREADS=1`` asks for one core, so
    everything compiles in this process)."""
    import numba

    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return max(1, min(cores, numba.config.NUMBA_NUM_THREADS))


def compile_ahead(jobs: tuple[str, ...] = ("front-end",)) -> bool:
    """Compile the tile kernel and ``jobs`` (names of ``HELPER_JOBS`` or ``JOB_GROUPS``) in two processes at once: a
    helper the shading pass's texture stages and the visibility pass's stages, this process the shading pass, then
    each the rest, whichever is free first (see the module docstring); True when it did (two cores were usable and
    there was work for both: after an edit to one stage most kernels load from the cache, and a helper would only
    cost its start)."""
    import numba

    from raster import tiles
    from imaging.kernel_cache import is_cached

    unknown = [job for job in jobs if job not in HELPER_JOBS and job not in JOB_GROUPS]
    if unknown:
        raise ValueError(f"compile_ahead: unknown job {unknown[0]!r}; known: {', '.join([*HELPER_JOBS, *JOB_GROUPS])}")
    if numba.config.DISABLE_JIT or os.name != "posix" or all(map(is_cached, tiles.TILE_KERNEL)) or usable_cores() < 2:
        return False
    asked = {part for job in jobs for part in JOB_GROUPS.get(job, (job,))} | set(TILE_KERNEL_REST)
    first = pending_jobs(TILE_KERNEL_JOBS)
    either = pending_jobs(tuple(job for job in EITHER_PROCESS if job in asked))
    # the visibility pass waits for its stages: with them, one process's work in a row
    chains = bool(first or "visibility-pass" in either) + len(pending_jobs(("shading",)))
    if chains + len([job for job in either if job != "visibility-pass"]) < 2:
        return False  # one process's work at most: numba compiles it here when the frame needs it
    try:
        claims = tempfile.mkdtemp(prefix="tweenlab-compile-")
    except OSError:  # no temporary folder to be had: numba compiles here, as without the helper
        return False
    collecting = gc.isenabled()
    gc.disable()  # no collections in either process until the compiles are done: _keep_what_was_compiled
    try:
        helper = _start_helper(first + either, claims)
        if helper is None:
            return False
        try:
            renderer = _tiny_renderer()
            for name in HERE_FIRST:
                renderer.compile_tile_pass(name)
            for job in either:
                if job == "visibility-pass" and "visibility-stages" in first:
                    _wait_for_line(helper, "visibility-stages")  # else the pass would compile its stages again here
                if claim(claims, job):  # else the other process has begun it
                    HELPER_JOBS[job]()
        except BaseException:  # Ctrl-C, or a failure here: stop the helper at once
            _finish(helper, timeout=0.0)
            raise
        _finish(helper)  # all its jobs: a kernel it is still compiling would be compiled again here
        _keep_what_was_compiled()
    finally:
        shutil.rmtree(claims, ignore_errors=True)
        if collecting:
            gc.enable()
    return True


def _keep_what_was_compiled() -> None:
    """The end of ``compile_ahead``'s stretch without collections (the collector is on again after it, if it was
    before): every object the process holds (its modules, numba's registries and the kernels just compiled, which
    live as long as the process) moves to the collector's permanent generation (``gc.freeze``), where no collection
    walks it.

    Measured on the 2-core machine (Zen 5), the jeep's cold first frame the command line's way, Python's collections
    timed (``gc.callbacks``), three runs of each: collections on between the compiles (each compile ends with one
    walking what it made; everything frozen before the fork, given back after), 10 in this process and 15 in the
    helper, 0.040-0.049 s and 0.045-0.060 s; off to the end and given back after, none during the compiles and two in
    the frame, 0.052-0.063 s; off, then frozen, none in either.  The price: the cycles of the compiles' garbage are
    never collected, the process's peak memory 200 MB against 189 MB."""
    gc.freeze()


def claim(claims: str, job: str) -> bool:
    """Take ``job`` (True), unless the other process has (False): each job is done by the process that first
    creates its file in the folder ``claims`` (``O_EXCL``: one of two at once succeeds)."""
    try:
        os.close(os.open(os.path.join(claims, job), os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


def run_helper_jobs(jobs: list[str], claims: str, say) -> None:
    """The helper's part, forked or a new interpreter: in order, each job it can ``claim`` (the others this process
    has taken), then ``say(job)`` (its line to this process); the tile kernel only once what it links is in the
    cache (``_tile_driver_ready``: else this process, which compiles that, takes it)."""
    for job in jobs:
        if job == "tile-kernel" and not _tile_driver_ready():
            continue
        if claim(claims, job):
            HELPER_JOBS[job]()
            say(job)


def _tile_driver_ready() -> bool:
    """Whether a tile's clear and store, which the tile kernel links and this process compiles first
    (``HERE_FIRST``), are in the cache: the helper would compile them again otherwise."""
    from imaging.kernel_cache import kernels_to_compile
    from raster import tiles

    return not kernels_to_compile([tiles.clear_tile, tiles.store_depth])


def _start_helper(jobs: list[str], claims: str):
    """The helper process doing ``jobs`` (those it can ``claim`` in the folder ``claims``), None when none can be
    started: forked from this process where that is safe (``_can_fork``: it then starts with numba imported and
    set up, ~1.5-2 s of a new interpreter's CPU on the 2-core machine), else a new interpreter
    (``python -m tweenlab.compile_ahead PARENT_PID CLAIMS JOB ...``).  Either way it has ``stdout`` (its lines),
    ``wait(timeout)`` and ``kill()``, as a ``subprocess.Popen``."""
    if _can_fork():
        try:
            return ForkedHelper(jobs, claims)
        except OSError:  # no process to spare now: a new interpreter would not start either
            return None
    executable = _interpreter()
    if not executable:
        return None
    try:
        return subprocess.Popen([executable, "-m", "tweenlab.compile_ahead", str(os.getpid()), claims, *jobs],
                                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                bufsize=0)
    except OSError:  # no such interpreter, or no process to spare: numba compiles here, as without the helper
        return None


def _can_fork() -> bool:
    """Whether the helper may be a fork of this process: on Linux, with no thread but this one (a fork copies
    only the calling thread, and a lock another thread held would stay locked in the child).  Elsewhere a
    fork of a process that has loaded system frameworks is not safe (macOS), or there is none (Windows)."""
    import threading

    return sys.platform.startswith("linux") and hasattr(os, "fork") and threading.active_count() == 1


class ForkedHelper:
    """The helper as a child of this process, forked once numba has loaded its registries (``_set_up_numba``), so
    that neither process does that twice.  The child runs the jobs and writes each job's name on a pipe when it
    is done, as the spawned helper prints it; it ends with ``os._exit``, running none of this process's exit
    handlers, its standard streams are the null device (this process's unwritten output stays here), and it
    closes the other files it was born with."""

    def __init__(self, jobs: list[str], claims: str):
        _set_up_numba()
        read_end, write_end = os.pipe()
        parent = os.getpid()
        try:
            pid = os.fork()
        except OSError:
            os.close(read_end)
            os.close(write_end)
            raise
        if pid == 0:  # the child
            os.close(read_end)
            _run_forked_helper(parent, jobs, claims, write_end)
        os.close(write_end)
        self.pid, self.returncode = pid, None
        self.stdout = os.fdopen(read_end, "rb", buffering=0)

    def wait(self, timeout: float | None = None) -> int:
        """The child's exit status, once it has ended; ``subprocess.TimeoutExpired`` after ``timeout`` seconds."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.returncode is None:
            pid, status = os.waitpid(self.pid, 0 if deadline is None else os.WNOHANG)
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
            elif time.monotonic() >= deadline:
                raise subprocess.TimeoutExpired(f"compile_ahead helper {self.pid}", timeout)
            else:
                time.sleep(0.01)
        return self.returncode

    def kill(self) -> None:
        if self.returncode is None:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def _set_up_numba() -> None:
    """Load numba's typing and lowering registries, which its first compile in a process would (0.4-0.6 s on the
    2-core machine), so that a forked helper starts with them.  (The collector is off by then, in both processes
    to their compiles' end: ``compile_ahead``, ``_keep_what_was_compiled``.)"""
    try:
        from numba.core.registry import cpu_target

        cpu_target.typing_context.refresh()
        cpu_target.target_context.refresh()
    except (ImportError, AttributeError):  # another numba's internals: its first compile loads them
        pass


def _run_forked_helper(parent_pid: int, jobs: list[str], claims: str, write_end: int):
    """The forked child: the jobs it can claim, a line on ``write_end`` after each, then ``os._exit`` (never
    returns)."""
    status = 1
    try:
        null = os.open(os.devnull, os.O_RDWR)
        for stream in (0, 1, 2):
            os.dup2(null, stream)
        # None of the parent's other files (as a new interpreter would have none): an output folder's lock
        # (flock), say, is then the parent's alone, and goes with it.
        os.closerange(3, write_end)
        os.closerange(write_end + 1, os.sysconf("SC_OPEN_MAX"))
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C reaches this process group: the parent stops us
        from .workers import exit_with_parent

        exit_with_parent(parent_pid)
        run_helper_jobs(jobs, claims, lambda job: os.write(write_end, f"{job}\n".encode()))
        status = 0
    except BaseException:  # the parent compiles what is missing
        pass
    finally:
        os._exit(status)


def _interpreter() -> str:
    """The Python to start the helper with, "" when there is none: the one ``multiprocessing`` starts, which is
    ``sys.executable`` unless an application embedding Python named another (``multiprocessing.set_executable``),
    the same as ``tweenlab.render_pool``'s spawned workers."""
    from multiprocessing import spawn

    executable = spawn.get_executable()
    return os.fsdecode(executable) if executable else ""


def _finish(helper: subprocess.Popen, timeout: float | None = None) -> None:
    """Wait for the helper (at most ``timeout`` seconds, by default ``HELPER_TIMEOUT_SECONDS``), then stop it; a
    Ctrl-C meanwhile stops it at once."""
    try:
        helper.wait(timeout=HELPER_TIMEOUT_SECONDS if timeout is None else timeout)
    except (subprocess.TimeoutExpired, KeyboardInterrupt):
        helper.kill()
        helper.wait()
    if helper.stdout is not None:
        helper.stdout.close()


def _wait_for_line(helper: subprocess.Popen, wanted: str) -> None:
    """Read the helper's lines until ``wanted``, its end (it failed: we compile what is missing ourselves)
    or ``HELPER_TIMEOUT_SECONDS``, when the helper is stopped (so that neither the next wait nor ``_finish``
    waits for it again).  NB: the pipe is unbuffered (``bufsize=0``), so ``readline`` takes no more than one
    line and ``select`` sees the next one."""
    deadline = time.monotonic() + HELPER_TIMEOUT_SECONDS
    while time.monotonic() < deadline:
        ready, _, _ = select.select([helper.stdout], [], [], max(0.0, deadline - time.monotonic()))
        if not ready:
            break
        line = helper.stdout.readline()
        if not line or line.decode(errors="replace").strip() == wanted:
            return
    helper.kill()
    helper.wait()


def main(argv: list[str]) -> int:
    """The helper: ``PARENT_PID CLAIMS JOB ...``, the jobs it can ``claim``; exits when its parent does.  Its parent
    waits for it to end, so it skips the garbage collection of the objects its compiles made
    (``cli.skip_final_collection``)."""
    from .cli import skip_final_collection
    from .workers import exit_with_parent

    gc.disable()  # as the forked helper: its objects live until it exits (compile_ahead._keep_what_was_compiled)
    exit_with_parent(int(argv[0]))
    run_helper_jobs(argv[2:], argv[1], lambda job: print(job, flush=True))
    skip_final_collection()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
