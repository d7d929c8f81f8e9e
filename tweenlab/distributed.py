"""Frames on a Dask cluster (the ``[distributed]`` extra: ``pip install "dask[distributed]"``).

``tweenlab render SPEC --scheduler tcp://HOST:8786`` sends the frames to an existing cluster;
``--scheduler local`` starts a ``LocalCluster`` of two single-threaded worker processes here.
Without ``--scheduler`` the local process pool of ``tweenlab.render_pool.render_frames`` stays the
default.  The work is the same as in that pool, so are the files:

* the jobs go out in the same small chunks; each task is ``render_pool._render_chunk`` (one
  ``Renderer`` per chunk, numba single-threaded in the worker), which writes every PNG under a
  temporary name and renames it, so a file at its final name is always whole;
* a worker killed mid-chunk leaves at most a temporary file; the scheduler sees the worker gone and
  runs the chunk again elsewhere (``distributed.scheduler.allowed-failures``, 3 by default), and
  since a frame's pixels depend only on its inputs, the rerun writes the same bytes;
* ``--resume`` works unchanged: the caller leaves out the frames already on disk;
* the progress bar advances from ``distributed.as_completed``.

Workers must see the output folder at the same path (one machine, or a shared file system).
Before taking frames, every worker renders one small frame of the mesh (``client.run``): numba
loads (or compiles once) its cached kernels there, not inside the first timed chunk.
Cost per frame beyond the rendering: pickling its vertices and camera to the scheduler and a
worker, and the scheduler's bookkeeping (see ``benchmarks/bench_sequence.py``).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass

EXTRA_MESSAGE = 'rendering on a Dask cluster needs the [distributed] extra: pip install "dask[distributed]"'
LOCAL = "local"
LOCAL_WORKERS = 2


class DistributedError(ValueError):
    """A scheduler that cannot be used: missing extra, an address that is neither local nor tcp://HOST:PORT."""


def require_distributed():
    """Import ``distributed``, or raise ``DistributedError`` with the one line naming the extra."""
    try:
        import distributed
    except ImportError:
        raise DistributedError(EXTRA_MESSAGE) from None
    return distributed


def check_scheduler(address: str) -> str:
    """``local`` or ``tcp://HOST:PORT`` (``tls://`` too); raises ``DistributedError`` naming the value."""
    if address == LOCAL:
        return address
    scheme, _, rest = address.partition("://")
    host, _, port = rest.rpartition(":")
    if scheme not in ("tcp", "tls") or not host or not port.isdigit():
        raise DistributedError(f"--scheduler {address!r}: expected 'local' or tcp://HOST:PORT (e.g. tcp://10.0.0.5:8786)")
    return address


@dataclass
class DaskSession:
    """A client and, for ``local``, the cluster it started (closed with the session)."""

    client: object
    cluster: object | None = None

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self) -> "DaskSession":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def connect(address: str, workers: int = LOCAL_WORKERS, timeout: float = 60.0) -> DaskSession:
    """A ``DaskSession`` on ``address`` (``local``: a LocalCluster of ``workers`` single-threaded processes)."""
    distributed = require_distributed()
    check_scheduler(address)
    if address == LOCAL:
        cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
        return DaskSession(distributed.Client(cluster, timeout=timeout), cluster)
    try:
        client = distributed.Client(address, timeout=timeout)
    except OSError as error:
        raise DistributedError(f"--scheduler {address}: cannot reach the scheduler ({error})") from None
    return DaskSession(client)


def warm_worker(mesh, settings) -> int:
    """Render one 16x16 frame of ``mesh`` with numba single-threaded: loads (or compiles) the kernels once."""
    import dataclasses
    import os

    import numba
    import numpy as np

    from raster.camera import default_camera
    from raster.render import Renderer

    numba.set_num_threads(1)
    small = dataclasses.replace(settings, width=16, height=16, ssaa=1)
    verts = np.asarray(mesh.positions, dtype=np.float64)
    Renderer(mesh, small).render(verts, default_camera(verts, 1.0))
    return os.getpid()


def render_frames_dask(mesh, settings, jobs, scheduler: str, progress: bool = True, description: str = "frames",
                       session: DaskSession | None = None, workers: int = LOCAL_WORKERS) -> None:
    """Render ``(index, verts_world, camera, path)`` jobs on the cluster at ``scheduler`` (module docstring);
    ``workers`` sizes a ``local`` cluster (an existing cluster has the workers it has)."""
    from tqdm import tqdm

    from .render_pool import _render_chunk

    distributed = require_distributed()
    jobs = [(index, verts, camera, str(path)) for index, verts, camera, path in jobs]
    own = session is None
    session = session or connect(scheduler, workers=workers)
    bar = tqdm(total=len(jobs), desc=f"{description} (dask)", unit="frame", file=sys.stderr, disable=not progress)
    try:
        client = session.client
        if not jobs:
            return
        client.run(warm_worker, mesh, settings)
        worker_count = max(1, len(client.scheduler_info().get("workers", {})))
        chunk_size = max(1, min(8, -(-len(jobs) // (worker_count * 4))))
        chunks = [jobs[start:start + chunk_size] for start in range(0, len(jobs), chunk_size)]
        [mesh_future] = client.scatter([mesh], broadcast=True)
        futures = [client.submit(_render_chunk, mesh_future, settings, chunk, 1, pure=False) for chunk in chunks]
        try:
            for future in distributed.as_completed(futures):
                bar.update(len(future.result()))
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        bar.close()
        if own:
            session.close()
