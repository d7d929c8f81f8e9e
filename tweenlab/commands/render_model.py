"""``tweenlab render-model [MODEL]``: one frame of a model (default: the embedded jeep) to a PNG, timed."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np


class RenderModelError(ValueError):
    """A bad command-line value for render-model: the message names the option and the value."""


def _part_rotations(items: list[str]) -> dict[str, float]:
    rotations: dict[str, float] = {}
    for item in items or []:
        name, sep, degrees = item.rpartition(":")
        try:
            value = float(degrees)
        except ValueError:
            value = float("nan")
        if not sep or not name or not np.isfinite(value):
            raise RenderModelError(f"--part-rotate {item!r}: expected NAME:DEGREES, e.g. frw:30")
        rotations[name] = rotations.get(name, 0.0) + value
    return rotations


def _check_outputs(args) -> None:
    """--depth-out must not be --out (it would replace the colour image); an existing file needs --force.

    NB: an existing --out is refused rather than replaced, as the folder commands refuse a non-empty
    --out: a mistyped name should not destroy a picture.  With --force it is replaced atomically.
    """
    import os

    if args.depth_out is not None and os.path.abspath(args.depth_out) == os.path.abspath(args.out):
        raise RenderModelError(f"--depth-out {args.depth_out!r} is the same file as --out; give the depth image its own name")
    if args.depth_out is not None and os.path.exists(args.depth_out) and os.path.exists(args.out) \
            and os.path.samefile(args.depth_out, args.out):
        raise RenderModelError(f"--depth-out {args.depth_out!r} is the same file as --out {args.out!r}")
    for option, name in (("--out", args.out), ("--depth-out", args.depth_out)):
        if name is not None and os.path.lexists(name):
            if os.path.isdir(name):
                raise RenderModelError(f"{option} {name!r} is a folder; give a .png file name")
            if not getattr(args, "force", False):
                raise RenderModelError(f"{option} {name!r} exists; pass --force to replace it")


def _check_frame_budget(args) -> None:
    """Refuse a frame larger than imaging's pixel budget (the same ``ImageBudget`` textures and image
    files get; raise it with $TWEENLAB_MAX_IMAGE_PIXELS): a 16384^2 frame costs 3 GB of buffers."""
    from imaging import ImageError
    from imaging.io import ImageBudget

    if not (args.width >= 1 and args.height >= 1 and args.ssaa >= 1):
        return  # RenderSettings names the bad value
    try:
        # colour, depth and coverage buffers: about 4 bytes a pixel per buffer, like an RGBA image
        ImageBudget.default().check(args.width * args.ssaa, args.height * args.ssaa, "RGBA", "--width/--height/--ssaa")
    except ImageError as error:
        raise RenderModelError(str(error)) from None


#: ``--without NAME`` -> the keyword of ``raster.reference.reference_render`` it sets to False.
WITHOUT = {"perspective": "perspective_correct", "depth": "depth_test", "fill-rule": "fill_rule",
           "clip-near": "clip_near", "mipmaps": "mipmaps"}


def _texture_modes(args, scene) -> tuple[str, str]:
    """(filter, wrap): the options when given, else the glTF file's sampler (``GltfScene.sampler_modes``,
    the first textured material's) when it has one, else ``RenderSettings``' defaults, bilinear / repeat (MS3D,
    OBJ, the embedded jeep)."""
    from raster.render import RenderSettings

    from_file = getattr(scene, "sampler_modes", None) or (RenderSettings.texture_filter, RenderSettings.texture_wrap)
    return (args.texture_filter if args.texture_filter is not None else from_file[0],
            args.texture_wrap if args.texture_wrap is not None else from_file[1])


def register(subparsers) -> None:
    from ..lazy_names import ImportedNames
    from ..spec import SHADINGS

    parser = subparsers.add_parser(
        "render-model",
        help="render one frame of a model (default: the embedded jeep) to a PNG and time it",
        description=(
            "Render a .ms3d or .obj model with the project's CPU rasterizer (numba, both cores). "
            "Without MODEL it renders the embedded jeep; without --camera a camera that frames the model."
        ),
    )
    parser.add_argument("model", nargs="?", default=None, help="model file (.ms3d or .obj); default: the embedded jeep")
    parser.add_argument("--out", required=True, help="output PNG (an existing file is refused unless --force)")
    parser.add_argument("--width", type=int, default=784, help="image width in pixels (default 784)")
    parser.add_argument("--height", type=int, default=364, help="image height in pixels (default 364)")
    parser.add_argument("--camera", default=None,
                        help="'eye=X,Y,Z target=X,Y,Z up=0,1,0 fov=35 near=N far=F' (fields not given: the framing camera's), "
                             "or gltf:NAME|INDEX for a camera in a glTF file")
    # The rasterizer's vocabularies, read from raster.option_names when argparse first needs them (not at start-up).
    parser.add_argument("--shading", choices=SHADINGS, default="none", metavar="SHADING",
                        help="lighting: %(choices)s (default none: texture only)")
    parser.add_argument("--texture-filter", choices=ImportedNames("raster.option_names", "FILTERS"), default=None,
                        metavar="FILTER", help="texture sampling: %(choices)s (default: a glTF file's own sampler "
                                               "when it names one, else bilinear)")
    parser.add_argument("--texture-wrap", choices=ImportedNames("raster.option_names", "WRAPS"), default=None,
                        metavar="WRAP", help="texture wrap: %(choices)s (default: a glTF file's own sampler when it "
                                             "names one, else repeat)")
    parser.add_argument("--ssaa", type=int, default=1, help="supersampling factor k: render k x k larger, box-filter down")
    parser.add_argument("--part-rotate", action="append", default=[], metavar="NAME:DEGREES",
                        help="turn a part about the x axis through its pivot (repeatable)")
    parser.add_argument("--translate", default="0,0,0", metavar="X,Y,Z", help="move the whole model (world units)")
    parser.add_argument("--background", default="0,0,0", metavar="R,G,B", help="background colour 0..255 (default black)")
    parser.add_argument("--cull-backfaces", action="store_true", help="skip triangles facing away from the camera")
    parser.add_argument("--time", type=int, default=0, metavar="N",
                        help="render the frame N more times and print median_frame_ms (compilation excluded)")
    # glTF (issue 11): the file's own animation and cameras.
    parser.add_argument("--animation", default=None, metavar="NAME|INDEX", help="glTF: pose the model by this animation")
    parser.add_argument("--at", type=float, default=None, metavar="SECONDS", help="glTF: the animation time (default its start)")
    parser.add_argument("--depth-out", default=None, metavar="DEPTH.png",
                        help="also write the depth buffer as a 16-bit grey PNG (0 near, 65535 far/background)")
    parser.add_argument("--force", action="store_true", help="replace an existing --out / --depth-out file (atomically)")
    parser.add_argument("--asset-path", action="append", default=[], metavar="DIR",
                        help="a folder the model's textures may come from besides its own (repeatable)")
    parser.add_argument("--renderer", choices=("fast", "reference"), default="fast",
                        help="fast: the numba rasterizer; reference: raster/reference.py, plain numpy, slow (default fast)")
    parser.add_argument("--without", action="append", default=[], choices=sorted(WITHOUT),
                        help="reference renderer only: turn one idea off to see what it is for (repeatable)")
    parser.set_defaults(run=run, compiles=True)  # its start ends where it compiles: cli.start_collecting


def run(args) -> int:
    from imaging import save_image
    from raster.camera import default_camera, parse_camera, parse_triple
    from raster.option_names import NORMAL_SHADINGS
    from raster.render import Renderer, RenderSettings
    from raster.transforms import normal_matrices, part_matrices, pose_vertices

    if args.time < 0:
        raise RenderModelError(f"--time {args.time}: must be 0 or more")
    if Path(args.out).suffix.lower() != ".png":
        raise RenderModelError(f"--out {args.out!r}: the output must be a .png file")
    if args.depth_out is not None and Path(args.depth_out).suffix.lower() != ".png":
        raise RenderModelError(f"--depth-out {args.depth_out!r}: the depth output must be a .png file")
    _check_outputs(args)
    _check_frame_budget(args)
    translation = parse_triple(args.translate, "--translate", error=RenderModelError)
    background = parse_triple(args.background, "--background", kind=int, error=RenderModelError, names="R,G,B")
    if not all(0 <= c <= 255 for c in background):
        raise RenderModelError(f"--background {args.background!r}: each channel must be 0..255")
    rotations = _part_rotations(args.part_rotate)
    if args.without and args.renderer != "reference":
        raise RenderModelError(f"--without {args.without[0]}: only the reference renderer has switches "
                               "(add --renderer reference)")
    if args.renderer == "reference" and args.ssaa != 1:
        raise RenderModelError(f"--ssaa {args.ssaa}: the reference renderer draws at the output size only")

    if args.model is None:
        from raster.jeep import default_jeep_path, load_default_jeep

        mesh, model_name, scene = load_default_jeep(), f"embedded jeep ({default_jeep_path().name})", None
        if args.animation is not None or args.at is not None:
            raise RenderModelError("--animation/--at: the embedded jeep has no animation; give a glTF MODEL")
    else:
        from tweenlab.gltf_model import load_posed

        (mesh, scene), model_name = load_posed(args.model, args.animation, args.at, tuple(getattr(args, "asset_path", ()))), str(args.model)
        if args.animation is not None:
            model_name += f" (animation {args.animation!r} at " + (f"{args.at:g} s)" if args.at is not None else "its start)")
    texture_filter, texture_wrap = _texture_modes(args, scene)
    settings = RenderSettings(width=args.width, height=args.height, shading=args.shading,
                              texture_filter=texture_filter, texture_wrap=texture_wrap, ssaa=args.ssaa,
                              background=background, cull_backfaces=args.cull_backfaces)
    verts_world = pose_vertices(mesh, rotations, translation)
    camera = default_camera(verts_world, args.width / args.height, source=mesh.source or str(args.model))
    from tweenlab.gltf_model import file_camera

    if (from_file := file_camera(scene, args.camera, verts_world, args.animation, args.at)) is not None:  # gltf:NAME
        camera = from_file
    elif args.camera:
        camera = parse_camera(args.camera, base=camera)
    normals = normal_matrices(part_matrices(mesh, rotations, translation)) if args.shading in NORMAL_SHADINGS else None

    want_depth = args.depth_out is not None
    if args.renderer == "reference":
        from raster.reference import reference_render

        from ..cli import start_collecting

        start_collecting()  # (nothing compiles)
        switches = {WITHOUT[name]: False for name in args.without}

        class _Reference:  # the reference renderer behind the Renderer's interface, for the timing below
            def render(self, verts_world, camera, want_depth, part_normal_matrices):
                return reference_render(mesh, verts_world, camera, settings, part_normal_matrices, **switches)

        renderer = _Reference()
    else:
        renderer = Renderer(mesh, settings)
        from tweenlab.commands import compile_notice

        compile_notice()
    started = time.perf_counter()
    frame = renderer.render(verts_world, camera, want_depth=want_depth, part_normal_matrices=normals)
    first_ms = (time.perf_counter() - started) * 1e3
    times_ms = []
    for _ in range(args.time):
        started = time.perf_counter()
        renderer.render(verts_world, camera, want_depth=want_depth, part_normal_matrices=normals)
        times_ms.append((time.perf_counter() - started) * 1e3)

    save_image(frame.color, args.out)
    if want_depth:
        depth16 = np.clip(np.rint(frame.depth.astype(np.float64) * 65535.0), 0, 65535).astype(np.uint16)
        save_image(depth16, args.depth_out)
    poses = ", ".join(f"{name} {degrees:g} deg" for name, degrees in rotations.items()) or "rest pose"
    print(f"rendered {model_name}: {mesh.vertex_count} vertices, {mesh.triangle_count} triangles, "
          f"{len(mesh.part_names)} parts ({poses}); {args.width}x{args.height}, shading {args.shading}, "
          f"texture {texture_filter}/{texture_wrap}, ssaa {args.ssaa} -> {args.out}" + (f" (depth {args.depth_out})" if want_depth else ""))
    print(f"camera: {camera.describe()}")
    import numba

    if args.renderer == "reference":
        first_note = "reference renderer" + (f", without {', '.join(args.without)}" if args.without else "")
    elif numba.config.DISABLE_JIT:
        first_note = "NUMBA_DISABLE_JIT=1: the kernels ran as plain Python"
    else:
        first_note = "includes numba compilation or cache load"
    print(f"first frame {first_ms:.1f} ms ({first_note})")
    if times_ms:
        print(f"{len(times_ms)} more frames: min {min(times_ms):.2f} ms, max {max(times_ms):.2f} ms")
        print(f"median_frame_ms={float(np.median(times_ms)):.3f}")
    return 0
