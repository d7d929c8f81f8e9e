"""How raster's numba functions are compiled: ``imaging.compiled``'s kinds of function (``inner``,
``inner_inlined``, ``inner_pass``, ``entry``, ``entry_allocating``, ``entry_driver``), with masked loop tails; the
entries but ``entry_allocating`` without numba's runtime (they allocate nothing).

The rasterizer's loops are short: a run of 8 pixels of one triangle, a row of a small triangle.
LLVM vectorises a loop 4 or 8 values at a time and does what is left over one value at a
time, so in such loops most pixels went through that scalar remainder.  With masked tails the
last, partial vector is done with masked vector instructions instead (see "Loop tails" in
``imaging/compiled.py``): the same numbers, the jeep's 784x364 frame 9-18 % faster, where masked stores
are fast (on AMD's cores before Zen 4 they are microcoded, and the tails stay scalar).  Every kernel
module of raster takes its decorators from here, except ``gltf_pose`` (loops over all vertices,
where a tail is nothing), which takes imaging's.
"""
from __future__ import annotations

from imaging.compiled import (entry_driver_masked, entry_in_place_masked, entry_masked, inner_inlined_masked,
                              inner_masked, inner_pass_masked)

inner = inner_masked
inner_inlined = inner_inlined_masked
#: A pass over a tile, called through its address (``imaging/pass_calls.py``): an edit to it recompiles it alone.
inner_pass = inner_pass_masked
#: A function called from Python: raster's write into the arrays they are given and allocate nothing, so they compile
#: without numba's runtime (``imaging.compiled.entry_in_place_masked``) ...
entry = entry_in_place_masked
#: ... but for the one that allocates (``rasterize.clip_triangles``: its polygons' scratch).
entry_allocating = entry_masked
#: An ``entry`` whose work is calls (the tile kernel): LLVM does not optimise the code it links (a tile's clear and
#: store) again.
entry_driver = entry_driver_masked
