"""Frames per second of the numba rasterizer against Mesa's llvmpipe (moderngl, EGL), same scenes, same run.

    python benchmarks/bench_raster.py [--repeats N] [--quick] [--model PATH]

Scenes: the jeep at 784x364 textured with the depth test; the jeep tiled over the
screen to about 20k, 200k and 2M triangles; the jeep at 1920x1080 and 3840x2160.
Also the first frame in a fresh process with an empty numba cache (compilation)
and with a warm one (cache load).  llvmpipe runs with ``LP_NUM_THREADS=2`` (set
before its context is made), and its time includes reading the frame back.
Times are medians over the repeats; the machine is shared and noisy, so quote the
ratio ``ours / llvmpipe``.  Targets (issue 3): <= 3 on the 784x364 jeep and on 2M triangles.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

os.environ.setdefault("LP_NUM_THREADS", "2")  # llvmpipe reads it when its first context is created

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from raster.camera import default_camera  # noqa: E402
from raster.mesh import Mesh  # noqa: E402
from raster.render import Renderer, RenderSettings  # noqa: E402

PSIONIC = REPO.parent / "shared" / "assets" / "psionic-jeep" / "jeep1.ms3d"
FILTERS = {"bilinear": "LINEAR", "nearest": "NEAREST"}  # the same filter on both sides, no mipmaps


def load_jeep(path: str | None):
    from raster.ms3d import load_ms3d

    if path:
        return load_ms3d(path), Path(path).name
    if PSIONIC.is_file():
        return load_ms3d(PSIONIC), "Psionic jeep"
    from raster.jeep import load_default_jeep

    return load_default_jeep(), "embedded jeep"


def tiled(mesh: Mesh, target_triangles: int) -> Mesh:
    """Copies of ``mesh`` on a grid in the x-y plane, to at least ``target_triangles``."""
    copies = max(1, int(np.ceil(target_triangles / mesh.triangle_count)))
    columns = int(np.ceil(np.sqrt(copies * 2.2)))
    rows = int(np.ceil(copies / columns))
    low, high = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    step = (high - low) * 1.05
    offsets = np.array([[c * step[0], r * step[1], 0.0] for r in range(rows) for c in range(columns)][:copies])
    vertex_count = mesh.vertex_count
    positions = (mesh.positions[None] + offsets[:, None]).reshape(-1, 3)
    triangles = (mesh.triangles[None] + (np.arange(copies) * vertex_count)[:, None, None]).reshape(-1, 3)
    return Mesh(positions, triangles.astype(np.int32), np.tile(mesh.corner_uvs, (copies, 1, 1)),
                np.tile(mesh.corner_normals, (copies, 1, 1)), np.tile(mesh.triangle_parts, copies),
                np.tile(mesh.vertex_parts, copies), list(mesh.part_names), mesh.part_pivots,
                mesh.part_materials, mesh.materials, source=f"{copies} x {mesh.source}")


def median_ms(function, repeats: int, warmup: int = 1) -> float:
    for _ in range(warmup):
        function()
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return float(np.median(times)) * 1e3


class Llvmpipe:
    """The same scene on Mesa's software rasterizer, through a standalone moderngl EGL context."""

    VERTEX = """
        #version 330
        uniform mat4 world_to_clip;
        in vec3 position;
        in vec2 uv;
        out vec2 v_uv;
        void main() { v_uv = uv; gl_Position = world_to_clip * vec4(position, 1.0); }
    """
    FRAGMENT = """
        #version 330
        uniform sampler2D image;
        in vec2 v_uv;
        out vec4 colour;
        void main() { colour = vec4(texture(image, v_uv).rgb, 1.0); }
    """

    def __init__(self):
        import moderngl

        self.moderngl = moderngl
        self.context = moderngl.create_standalone_context(backend="egl")
        self.renderer = self.context.info.get("GL_RENDERER", "?")
        self.program = self.context.program(vertex_shader=self.VERTEX, fragment_shader=self.FRAGMENT)

    def prepare(self, mesh: Mesh, camera, width: int, height: int, filter_name: str):
        ctx = self.context
        corners = mesh.positions[mesh.triangles].reshape(-1, 3).astype("f4")
        uvs = np.asarray(mesh.corner_uvs, dtype="f4").reshape(-1, 2)
        data = np.hstack([corners, uvs]).astype("f4")
        vbo = ctx.buffer(data.tobytes())
        vao = ctx.vertex_array(self.program, [(vbo, "3f 2f", "position", "uv")])
        texture_image = next((m.texture for m in mesh.materials if m.texture is not None), None)
        if texture_image is None:
            texture_image = np.full((1, 1, 3), 200, np.uint8)
        texture_image = np.ascontiguousarray(np.asarray(texture_image)[::-1, :, :3])  # GL row 0 is the bottom
        texture = ctx.texture((texture_image.shape[1], texture_image.shape[0]), 3, texture_image.tobytes())
        gl_filter = getattr(self.moderngl, FILTERS[filter_name])
        texture.filter = (gl_filter, gl_filter)
        fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer((width, height), 3)],
                              depth_attachment=ctx.depth_renderbuffer((width, height)))
        matrix = camera.view_projection(width / height).T.astype("f4")  # column-major for GLSL
        program = self.program

        def frame():
            fbo.use()
            ctx.enable(self.moderngl.DEPTH_TEST)
            ctx.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
            texture.use(0)
            program["world_to_clip"].write(matrix.tobytes())
            vao.render(self.moderngl.TRIANGLES)
            pixels = fbo.read(components=3)
            return np.frombuffer(pixels, np.uint8).reshape(height, width, 3)[::-1]

        def release():
            for resource in (vao, vbo, texture, fbo):
                resource.release()

        return frame, release


FIRST_FRAME_SCRIPT = textwrap.dedent("""
    import sys, time
    started = time.perf_counter()
    sys.path.insert(0, {repo!r})
    from raster.camera import default_camera
    from raster.ms3d import load_ms3d
    from raster.render import Renderer, RenderSettings
    mesh = load_ms3d({model!r})
    imported = time.perf_counter()
    renderer = Renderer(mesh, RenderSettings(texture_filter={filter!r}))
    camera = default_camera(mesh.positions, 784 / 364)
    before = time.perf_counter()
    renderer.render(mesh.positions, camera)
    after = time.perf_counter()
    print((after - before) * 1e3, (after - started) * 1e3)
""")


def first_frame_ms(model_path: str, cache_dir: str, filter_name: str) -> tuple[float, float]:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    script = FIRST_FRAME_SCRIPT.format(repo=str(REPO), model=model_path, filter=filter_name)
    result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
    frame, total = (float(v) for v in result.stdout.split())
    return frame, total


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--quick", action="store_true", help="skip the 2M-triangle and 4K scenes")
    parser.add_argument("--model", default=None, help="an .ms3d jeep (default: the Psionic jeep if present, else ours)")
    parser.add_argument("--filter", choices=sorted(FILTERS), default="bilinear", help="texture filter on both sides")
    args = parser.parse_args(argv)

    jeep, jeep_name = load_jeep(args.model)
    model_path = args.model or (str(PSIONIC) if PSIONIC.is_file() else None)
    try:
        gl = Llvmpipe()
        gl_note = f"llvmpipe: {gl.renderer}, LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS')}"
    except Exception as error:  # moderngl missing, or no EGL: say why and go on with ours alone
        gl = None
        gl_note = f"llvmpipe skipped: {type(error).__name__}: {error}"
    import numba

    print(f"# {jeep_name}: {jeep.triangle_count} triangles; texture filter {args.filter}, depth test, no lighting")
    print(f"# numba {numba.__version__}, {numba.get_num_threads()} threads, layer {numba.config.THREADING_LAYER}; {gl_note}")

    scenes = [("jeep", jeep, 784, 364)]
    for target in (20_000, 200_000) + (() if args.quick else (2_000_000,)):
        scenes.append((f"tiled {target // 1000}k", tiled(jeep, target), 784, 364))
    scenes.append(("jeep", jeep, 1920, 1080))
    if not args.quick:
        scenes.append(("jeep", jeep, 3840, 2160))

    rows = []
    for name, mesh, width, height in scenes:
        camera = default_camera(mesh.positions, width / height,
                                direction=(-0.62, 0.42, -0.66) if name == "jeep" else (-0.2, 0.3, -1.0))
        renderer = Renderer(mesh, RenderSettings(width=width, height=height, texture_filter=args.filter))
        repeats = args.repeats if mesh.triangle_count < 1_000_000 and width < 3000 else max(5, args.repeats // 3)
        ours = median_ms(lambda: renderer.render(mesh.positions, camera), repeats)
        ours_image = renderer.render(mesh.positions, camera).color
        theirs, agreement = None, ""
        if gl is not None:
            frame, release = gl.prepare(mesh, camera, width, height, args.filter)
            theirs = median_ms(frame, repeats)
            their_image = frame()
            release()
            mse = np.mean((ours_image.astype(np.float64) - their_image) ** 2)
            agreement = f"{10 * np.log10(255 ** 2 / mse):.1f} dB" if mse > 0 else "identical"
        rows.append((name, mesh.triangle_count, f"{width}x{height}", ours, theirs, agreement))
        del renderer

    print()
    print("| scene | triangles | size | ours ms | ours fps | llvmpipe ms | llvmpipe fps | ours / llvmpipe | PSNR ours vs llvmpipe |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|")
    for name, triangles, size, ours, theirs, agreement in rows:
        their_text = f"{theirs:.2f} | {1e3 / theirs:.0f} | {ours / theirs:.2f}" if theirs else "- | - | -"
        print(f"| {name} | {triangles:,} | {size} | {ours:.2f} | {1e3 / ours:.0f} | {their_text} | {agreement or '-'} |")

    if model_path:
        with tempfile.TemporaryDirectory() as cache_dir:
            cold_frame, cold_total = first_frame_ms(model_path, cache_dir, args.filter)
            warm_frame, warm_total = first_frame_ms(model_path, cache_dir, args.filter)
        print()
        print("| first frame in a new process | first render() ms | process start to frame ms |")
        print("|---|---:|---:|")
        print(f"| empty numba cache (compiles) | {cold_frame:.0f} | {cold_total:.0f} |")
        print(f"| warm numba cache | {warm_frame:.0f} | {warm_total:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
