"""Benchmark: a Catmull-Rom track over a vertex array vs the memory-bound floor.

    python benchmarks/bench_interp.py [--vertices 100000] [--times 100] [--repeats 9]

The workload is the seed's: K = 3 keys of a (V, 3) vertex array, evaluated at
100 times.  The peer is written here: a plain numpy weighted sum of the four
neighbour arrays per time, ``out[k] = w0 P[i-1] + w1 P[i] + w2 P[i+1] + w3 P[i+2]``,
with the phantoms and weights precomputed (so it only streams memory).  It
prints each method's median evaluation time, vertices per second, and our
time / the floor's time (target: <= 1.5).  The machine is shared: medians over
repeats, ratios quoted.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import interp


def median_seconds(function, repeats: int) -> float:
    function()  # warm caches and allocator
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        samples.append(time.perf_counter() - start)
    return float(np.median(samples))


def floor_weighted_sum(stack: np.ndarray, first_tap: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The memory-bound floor: per time, four scaled neighbour arrays summed into the output.

    Each product goes into one reused scratch array: a fresh temporary per tap and time would time the
    allocator, not the memory traffic, and make the floor easy to beat.
    """
    out = np.empty((first_tap.shape[0],) + stack.shape[1:])
    scratch = np.empty(stack.shape[1:])
    for k, tap in enumerate(first_tap):
        row = out[k]
        np.multiply(stack[tap], weights[k, 0], out=row)
        for j in range(1, 4):
            row += np.multiply(stack[tap + j], weights[k, j], out=scratch)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vertices", type=int, default=100_000)
    parser.add_argument("--times", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args(argv)

    rng = np.random.default_rng(0)
    key_times = np.array([0.0, 1.0, 2.0])
    verts_keys = rng.normal(size=(3, args.vertices, 3))
    times = np.linspace(key_times[0], key_times[-1], args.times)

    # The floor's precomputation (not timed): phantom-extended keys, first taps, Catmull-Rom weights.
    stack = np.concatenate([(2 * verts_keys[0] - verts_keys[1])[None], verts_keys, (2 * verts_keys[-1] - verts_keys[-2])[None]])
    segment = np.clip(np.searchsorted(key_times, times, side="right") - 1, 0, len(key_times) - 2)
    weights = interp.kernel("catmull-rom").tap_weights(times - key_times[segment])

    track = interp.Track(key_times, verts_keys, "catmull-rom")
    np.testing.assert_allclose(track(times), floor_weighted_sum(stack, segment, weights), atol=1e-12)

    floor = median_seconds(lambda: floor_weighted_sum(stack, segment, weights), args.repeats)
    rows = [("numpy 4-neighbour weighted sum (floor)", floor)]
    rows.append(("Track catmull-rom: evaluate", median_seconds(lambda: track(times), args.repeats)))
    rows.append(
        ("Track catmull-rom: build + evaluate", median_seconds(lambda: interp.Track(key_times, verts_keys)(times), args.repeats))
    )
    for method in ("linear", "bspline", "bspline-interp", "natural", "kochanek-bartels"):
        other = interp.Track(key_times, verts_keys, method)
        rows.append((f"Track {method}: evaluate", median_seconds(lambda other=other: other(times), args.repeats)))
    uneven = interp.Track(np.array([0.0, 0.8, 2.0]), verts_keys, "catmull-rom")
    rows.append(("Track catmull-rom, non-uniform times: evaluate", median_seconds(lambda: uneven(times), args.repeats)))

    points = args.vertices * args.times
    print(f"Catmull-Rom track, K=3 keys, V={args.vertices} vertices x 3, {args.times} times; median of {args.repeats}")
    print(f"{'method':50s} {'median ms':>10s} {'Mvert/s':>9s} {'/ floor':>8s}")
    for name, seconds in rows:
        print(f"{name:50s} {seconds * 1e3:10.2f} {points / seconds / 1e6:9.1f} {seconds / floor:8.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
