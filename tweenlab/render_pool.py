"""Rendering a list of frames to PNG files in worker processes, each with its own Renderer.

Worker *processes*, not threads: the rasterizer's numba kernels hold the GIL unless compiled with
``nogil=True``, and a process pool needs nothing from them.  Each worker runs numba
single-threaded, so two workers use the two cores without oversubscribing them.  The jobs go out
in small chunks (one ``Renderer`` per chunk, its texture preparation amortised over a few frames);
every file is written under a temporary name and renamed (``imaging.save_image``), so an
interrupted run leaves whole frames or none.  ``tweenlab.distributed`` sends the same chunks
(``_render_chunk``) to a Dask cluster instead.
"""
from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import sys
from pathlib import Path

import numpy as np

from .workers import exit_with_parent


def _render_chunk(mesh, settings, chunk: list[tuple[int, np.ndarray, object, str]], threads: int | None) -> list[int]:
    """Render a few frames with one Renderer (built here: no state lives in the worker between tasks)."""
    from imaging import save_image
    from raster.render import Renderer

    if threads is not None:
        # Frames are parallel across processes: keep each process's numba to its share of the cores.
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    renderer = Renderer(mesh, settings)
    for index, verts_world, camera, path in chunk:
        normals = None
        if hasattr(camera, "light_direction"):  # a tweenlab.pose.FrameView: this frame's light and normals
            renderer.settings, normals, camera = camera.settings(settings), camera.part_normal_matrices, camera.camera
        save_image(renderer.render(verts_world, camera, part_normal_matrices=normals).color, path)
    return [index for index, *_ in chunk]


def render_frames(mesh, settings, jobs: list[tuple[int, np.ndarray, object, Path]], workers: int = 2,
                  progress: bool = True, description: str = "frames") -> None:
    """Render ``(index, verts_world, camera, path)`` jobs to PNG files, in ``workers`` processes.

    The jobs go out in small chunks (one ``Renderer`` per chunk, so its texture
    preparation is amortised over a few frames) to a pool of ``workers``
    spawned processes; ``workers <= 1`` (or a single chunk) renders in this
    process.  Files appear atomically; on an interruption the pending chunks are
    cancelled and no partial file stays.
    """
    from tqdm import tqdm

    jobs = [(index, verts, camera, str(path)) for index, verts, camera, path in jobs]
    chunk_size = max(1, min(8, -(-len(jobs) // (max(workers, 1) * 4))))
    chunks = [jobs[start:start + chunk_size] for start in range(0, len(jobs), chunk_size)]
    bar = tqdm(total=len(jobs), desc=description, unit="frame", file=sys.stderr, disable=not progress)
    try:
        if workers <= 1 or len(chunks) <= 1:
            for chunk in chunks:
                _render_chunk(mesh, settings, chunk, None)
                bar.update(len(chunk))
            return
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                                    initializer=exit_with_parent, initargs=(os.getpid(),)) as pool:
            futures = [pool.submit(_render_chunk, mesh, settings, chunk, 1) for chunk in chunks]
            try:
                for future in concurrent.futures.as_completed(futures):
                    bar.update(len(future.result()))
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    finally:
        bar.close()


def default_workers() -> int:
    """Two workers on this 2-core machine; never more than the cores there are."""
    return max(1, min(2, os.cpu_count() or 1))
