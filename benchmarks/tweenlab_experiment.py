"""Benchmark: the experiment end to end (target: under 10 s warm at the defaults) and the cost of in-betweening.

Run as ``python benchmarks/tweenlab_experiment.py [--repeats N]``.  Prints a table:

* the whole experiment (run + write every file) at the defaults, its median over repeats, and the
  target of 10 s (our time / target);
* per method, the time to in-between one frame of the jeep's vertices and of a 100,000-vertex array,
  beside the memory-bound floor measured in the same run: a plain numpy weighted sum of the four
  neighbour key arrays (two for linear), written here; our time / floor.

The machine is shared: medians over repeats, ratios quoted.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import interp  # noqa: E402
from tweenlab.experiment import ExperimentSettings, run_experiment  # noqa: E402
from tweenlab.experiment_outputs import write_outputs  # noqa: E402

TARGET_SECONDS = 10.0


def median_time(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def floor_sum(stack: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The floor: sum_j w_j * key_j over the neighbour keys, whole arrays at once."""
    result = weights[0] * stack[0]
    for weight, key in zip(weights[1:], stack[1:]):
        result += weight * key
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    settings = ExperimentSettings()
    run_experiment(settings, progress=False)  # warm: numba cache, imports, page cache
    phases = {"run": [], "write": []}

    def whole():
        with tempfile.TemporaryDirectory() as folder:
            start = time.perf_counter()
            result = run_experiment(settings, progress=False)
            middle = time.perf_counter()
            write_outputs(result, Path(folder), progress=False)
            phases["run"].append(middle - start)
            phases["write"].append(time.perf_counter() - middle)
        return result

    total = median_time(whole, args.repeats)
    result = run_experiment(settings, progress=False)
    print(f"experiment at the defaults ({result.vertex_count} vertices, {len(result.times)} frames, "
          f"{len(settings.methods)} methods), median of {args.repeats}:")
    print(f"| phase | median s |")
    print(f"|---|---|")
    print(f"| run (interpolate, render the reference and every differing frame, metrics) | "
          f"{statistics.median(phases['run']):.2f} |")
    print(f"| write (PNGs, GIFs, sheet, tables) | {statistics.median(phases['write']):.2f} |")
    print(f"| total | {total:.2f} (target {TARGET_SECONDS:.0f} s: ratio {total / TARGET_SECONDS:.2f}) |")
    print(f"| one render (median) | {result.render_seconds_median * 1e3:.2f} ms |")
    print()

    rng = np.random.default_rng(0)
    print("in-betweening one frame (Track evaluation at one time) against the numpy floor:")
    print("| method | vertices | ours ms | floor ms | ours / floor |")
    print("|---|---|---|---|---|")
    repeats = max(25, 5 * args.repeats)
    for vertex_count in (result.vertex_count, 100_000):
        keys = rng.standard_normal((4, vertex_count, 3))
        times = np.arange(4.0)
        for method, taps in (("linear", 2), ("catmull-rom", 4), ("bspline", 4), ("bspline-interp", 4), ("natural", 4)):
            track = interp.Track(times, keys, method=method)
            at = np.array([1.37])
            ours = median_time(lambda: track(at), repeats)
            weights = np.full(taps, 1.0 / taps)
            stack = keys[:taps]
            floor = median_time(lambda: floor_sum(stack, weights), repeats)
            print(f"| {method} | {vertex_count} | {ours * 1e3:.3f} | {floor * 1e3:.3f} | {ours / floor:.2f} |")


if __name__ == "__main__":
    main()
