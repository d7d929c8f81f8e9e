"""The names of the rasterizer's options, defined once: texture filters and wraps, shadings.

No numba and no other import here, so that the command line can list and check them; but NB:
``import raster.option_names`` runs ``raster/__init__.py``, which imports the numba kernels, so
``tweenlab`` reads these through ``tweenlab.lazy_names.ImportedNames`` (imported when first read).
``raster.texture`` imports ``FILTERS`` and ``WRAPS`` from here (their index is the kernels' code:
``FILTER_NEAREST = 0`` ...) and ``raster.render`` ``SHADINGS`` and ``NORMAL_SHADINGS``.
"""

#: ``RenderSettings.texture_filter``: nearest texel, bilinear on level 0, trilinear across mip levels.
FILTERS = ("nearest", "bilinear", "trilinear")
#: ``RenderSettings.texture_wrap``: fractional part of u, v (repeat) or texel index clamped to the edge.
WRAPS = ("repeat", "clamp")
#: ``RenderSettings.shading``: texture only, one Lambert factor per triangle, per corner, per pixel.
SHADINGS = ("none", "flat", "gouraud", "phong")
#: The shadings that read per-vertex normals (a posed part's normals need its normal matrix).
NORMAL_SHADINGS = ("gouraud", "phong")
