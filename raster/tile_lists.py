"""How the tiles of a frame are handed to threads: ``run_tiles`` calls ``tiles.raster_tile_list`` over lists of
neighbouring tiles, taken one by one by the threads as each comes free (``imaging.compiled.run_chunks``)."""
from __future__ import annotations

import numpy as np
from numba import get_num_threads

from imaging.compiled import run_chunks

from . import tiles


#: ``run_tiles`` cuts its row lists into halves (side by side) when, by the binned primitives, the whole row lists would
#: leave the threads unbalanced by more than this (the longest thread's share over an even share, less one).
UNBALANCED = 0.08


def run_tiles(tile_count: int, passes: tuple, bundles: tuple) -> None:
    """``tiles.raster_tile_list`` over all tiles, calling the passes at ``passes`` (``tiles.pass_addresses``): on the
    calling thread when numba's thread count is 1, else in lists of tiles side by side in a row, taken one by one,
    as each comes free, by the calling thread and ``threads - 1`` pool threads (``run_chunks``: a thread the OS has
    put aside takes fewer lists, and one it has not run yet none).  Each thread has its own tile scratch.

    The lists: up to ``4 x threads`` row lists (row ``r`` in row list ``r mod lists``, so a model in the middle is
    shared), the lists with the most binned primitives first: what is left at the end is short, so a thread slowed
    by another process does not hold the frame up with a long list.  NB: runs of tiles, not single tiles, go to a
    list: two threads writing tiles side by side share the cache lines where the tiles meet on every pixel row (a
    colour row of 784 pixels is not a whole number of cache lines), and bouncing those lines between the cores made
    a 2-thread frame of the jeep barely faster than a 1-thread one.

    When whole rows would leave the threads unbalanced (``UNBALANCED``: ``list_makespan`` of the lists' binned
    primitives, which follow their time closely), each row list is cut into its left and right half.  A few rows
    holding most of the work, as a model that fills the middle rows of a 784x364 frame: with two threads the 20k-
    and 200k-triangle scenes took 0.92x the time of whole rows (eight alternating rounds, twice).  The jeep's rows
    share out within 4 %, and its halves took 1.01x the time: cut only where it pays."""
    workers = get_num_threads()
    tile_size, tiles_x = bundles[0][3], bundles[0][2]
    tile_rows = tile_count // tiles_x
    if workers == 1 or tile_rows < 2:
        tiles.raster_tile_list(np.arange(tile_count, dtype=np.int64), passes, *bundles, tiles.tile_scratch(tile_size))
        return
    row_lists = min(tile_rows, 4 * workers)
    every_tile = np.arange(tile_count, dtype=np.int64).reshape(tile_rows, tiles_x)
    tile_work = np.diff(bundles[0][0]).reshape(tile_rows, tiles_x)  # binned primitives per tile
    row_work = [int(tile_work[start::row_lists].sum()) for start in range(row_lists)]
    parts = 2 if tiles_x > 1 and list_makespan(row_work, workers) > (1 + UNBALANCED) * sum(row_work) / workers else 1
    cuts = [tiles_x * part // parts for part in range(parts + 1)]
    lists, work = [], []
    for start in range(row_lists):
        for part in range(parts):
            columns = slice(cuts[part], cuts[part + 1])
            lists.append(every_tile[start::row_lists, columns].ravel())
            work.append(int(tile_work[start::row_lists, columns].sum()))
    lists = [lists[item] for item in sorted(range(len(lists)), key=lambda item: -work[item])]
    run_chunks(lambda item, scratch: tiles.raster_tile_list(lists[item], passes, *bundles, scratch), len(lists),
               per_thread=lambda: tiles.tile_scratch(tile_size), workers=workers)


def list_makespan(work: list[int], workers: int) -> int:
    """The work of the busiest of ``workers`` threads taking lists of ``work`` one by one, the most first, each as
    it comes free (as ``run_chunks`` hands out ``run_tiles``'s lists)."""
    threads = [0] * workers
    for amount in sorted(work, reverse=True):
        threads[threads.index(min(threads))] += amount
    return max(threads)
