"""Frames per second of ``tweenlab render`` for a long sequence: local worker processes vs a 2-worker Dask LocalCluster.

    python benchmarks/bench_sequence.py [--frames 300] [--width 1280] [--height 720] [--repeats 3]

Both engines render the same jobs (``examples/jeep_drive.toml`` retimed to ``--frames`` frames)
into fresh folders, two single-threaded workers each, on this machine.  The cluster is started once
(its start-up is reported apart) and its workers warmed, so the comparison is the steady state.
Reported: median seconds per run, frames per second, and Dask's overhead per frame
``(t_dask - t_local) / frames``: a cluster pays off once a frame costs clearly more than that
overhead times the number of machines' worth of speed-up you need.  Timings on a shared machine
are noisy: quote the ratio dask / local from the same run.
"""
from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument("--height", type=int, default=720)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    import distributed

    from tweenlab.distributed import DaskSession
    from tweenlab.sequence import render_sequence
    from tweenlab.spec import load_spec

    source = REPO / "examples" / "jeep_drive.toml"
    text = source.read_text()
    text = text.replace("width = 640", f"width = {args.width}").replace("height = 300", f"height = {args.height}")
    scratch = Path(tempfile.mkdtemp(prefix="bench-sequence-"))
    try:
        spec_path = scratch / "drive.toml"
        spec_path.write_text(text)
        spec = load_spec(spec_path)
        fps = (args.frames - 1) / spec.duration  # frames at 0, 1/fps, ..., the last key
        started = time.perf_counter()
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        session = DaskSession(distributed.Client(cluster), cluster)
        startup = time.perf_counter() - started
        times = {"local": [], "dask": []}
        frames = 0
        try:
            for repeat in range(args.repeats):
                for engine in ("local", "dask"):
                    out = scratch / f"{engine}-{repeat}"
                    begin = time.perf_counter()
                    result = render_sequence(spec, out, method="catmull-rom", fps=fps, workers=2, progress=False,
                                             scheduler=cluster.scheduler_address if engine == "dask" else None)
                    times[engine].append(time.perf_counter() - begin)
                    frames = len(result.frame_paths)
                    shutil.rmtree(out)
        finally:
            session.close()
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    local, dask = statistics.median(times["local"]), statistics.median(times["dask"])
    print(f"{frames} frames at {args.width}x{args.height}, median of {args.repeats} (includes posing and the GIF)")
    print(f"  local processes (2): {local:7.2f} s  {frames / local:6.2f} frame/s")
    print(f"  dask LocalCluster (2 workers): {dask:7.2f} s  {frames / dask:6.2f} frame/s   (cluster start-up {startup:.1f} s)")
    print(f"  dask / local = {dask / local:.2f}; Dask overhead per frame = {(dask - local) / frames * 1000:+.1f} ms "
          f"(with the cluster's start-up, as --scheduler local pays it once per command: "
          f"{(dask + startup - local) / frames * 1000:+.1f} ms)")
    print("  NB: the local engine starts its two spawned processes (imports, numba cache load) on every run; "
          "the cluster's workers were started and warmed once")
    return 0


if __name__ == "__main__":
    sys.exit(main())
