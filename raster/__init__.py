"""raster: meshes, model loaders and a numba z-buffer rasterizer with perspective-correct texturing.

The pipeline, each stage in its own module and each value named for its space::

    verts_model --part_matrices--> verts_world --camera--> verts_clip --clip--> ndc --viewport--> xy_screen
    (mesh.py)    (transforms.py)               (camera.py)            (clip.py)       (rasterize.py, texture.py)

``render.Renderer`` ties them together; ``reference.reference_render`` is the slow,
obvious version (per-pixel barycentrics in numpy) that the tests hold it to.
"""
from .camera import Camera, CameraError, default_camera, parse_camera
from .jeep import build_jeep, default_jeep_path, load_default_jeep
from .loaders import MissingTextureWarning, ModelWarning, load_model, load_texture
from .mesh import Material, Mesh, ModelFormatError, mesh_differences
from .ms3d import load_ms3d
from .ms3d_writer import save_ms3d
from .obj import load_obj, save_obj
# NB: the one-call function ``raster.render.render`` is not re-exported: its name would hide the module.
from .render import FrameBuffer, Renderer, RenderError, RenderSettings
from .transforms import TransformError, look_at, orthographic, part_matrices, perspective, pose_vertices

__all__ = [
    "Camera", "CameraError", "default_camera", "parse_camera",
    "build_jeep", "default_jeep_path", "load_default_jeep",
    "MissingTextureWarning", "ModelWarning", "load_model", "load_texture",
    "Material", "Mesh", "ModelFormatError", "mesh_differences",
    "load_ms3d", "save_ms3d", "load_obj", "save_obj",
    "FrameBuffer", "Renderer", "RenderError", "RenderSettings",
    "TransformError", "look_at", "orthographic", "part_matrices", "perspective", "pose_vertices",
]
