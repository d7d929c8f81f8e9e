"""raster: meshes, model loaders and a numba z-buffer rasterizer with perspective-correct texturing."""
from .mesh import Material, Mesh, ModelFormatError

__all__ = ["Material", "Mesh", "ModelFormatError"]
