"""``tweenlab info MODEL [--json]``: what a model file holds -- parts, counts, materials, animations, cameras."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "info",
        help="describe a model: parts, vertex/triangle counts, materials, animations, cameras",
        description=("Read a .gltf/.glb/.ms3d/.obj model and list its parts (with vertex and triangle counts and "
                     "pivots), materials and textures, and for glTF its animations (channels, sampler modes, key "
                     "counts, durations), skins and cameras."),
    )
    parser.add_argument("model", help="model file")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    parser.set_defaults(run=run)


def describe(path: str | Path) -> dict:
    """The facts ``info`` prints, as plain data."""
    from raster.loaders import load_model

    path = Path(path)
    scene = None
    if path.suffix.lower() in (".gltf", ".glb"):
        from raster.gltf_scene import load_gltf_scene

        scene = load_gltf_scene(path)
        mesh = scene.mesh
    else:
        mesh = load_model(path)
    triangles_per_part = np.bincount(mesh.triangle_parts, minlength=len(mesh.part_names))
    vertices_per_part = np.bincount(mesh.vertex_parts, minlength=len(mesh.part_names))
    facts = {
        "model": str(path),
        "vertices": mesh.vertex_count,
        "triangles": mesh.triangle_count,
        "parts": [{"name": name, "vertices": int(vertices_per_part[i]), "triangles": int(triangles_per_part[i]),
                   "pivot": [round(float(v), 6) for v in mesh.part_pivots[i]],
                   "material": mesh.materials[mesh.part_materials[i]].name if mesh.part_materials[i] >= 0 else None}
                  for i, name in enumerate(mesh.part_names)],
        "materials": [{"name": m.name, "diffuse": [round(float(v), 4) for v in m.diffuse],
                       "texture": m.texture_file or None,
                       "texture_size": None if m.texture is None else list(m.texture.shape[1::-1]),
                       "texture_missing": bool(m.texture_missing)} for m in mesh.materials],
        "animations": [],
        "skins": [],
        "cameras": [],
    }
    if scene is not None:
        names = [node.name for node in scene.nodes]
        for animation in scene.animations:
            facts["animations"].append({
                "index": animation.index, "name": animation.name, "start": animation.start, "end": animation.end,
                "duration": animation.duration,
                "channels": [{"node": names[c.node], "path": c.path, "mode": animation.samplers[c.sampler].mode,
                              "keys": int(len(animation.samplers[c.sampler].times)),
                              "start": float(animation.samplers[c.sampler].times[0]),
                              "end": float(animation.samplers[c.sampler].times[-1])} for c in animation.channels],
            })
        facts["skins"] = [{"name": s.name, "joints": [names[j] for j in s.joints]} for s in scene.skins]
        facts["cameras"] = [{"index": i, "name": c.name, "node": names[c.node], "type": c.kind,
                             "yfov_deg": round(float(np.degrees(c.yfov)), 4) if c.kind == "perspective" else None}
                            for i, c in enumerate(scene.cameras)]
        facts["sampler_modes"] = list(scene.sampler_modes) if scene.sampler_modes else None
    return facts


def _text(facts: dict) -> str:
    lines = [f"{facts['model']}: {facts['vertices']} vertices, {facts['triangles']} triangles, "
             f"{len(facts['parts'])} parts, {len(facts['materials'])} materials"]
    lines.append("parts:")
    for part in facts["parts"]:
        lines.append(f"  {part['name']}: {part['vertices']} vertices, {part['triangles']} triangles, "
                     f"pivot {tuple(part['pivot'])}, material {part['material']}")
    if facts["materials"]:
        lines.append("materials:")
        for material in facts["materials"]:
            texture = "no texture" if material["texture"] is None else (
                f"texture {material['texture']!r} {material['texture_size'][0]}x{material['texture_size'][1]}"
                + (" (missing: checker)" if material["texture_missing"] else ""))
            lines.append(f"  {material['name']}: diffuse {tuple(material['diffuse'])}, {texture}")
    if facts["animations"]:
        lines.append("animations:")
        for animation in facts["animations"]:
            lines.append(f"  {animation['index']}: {animation['name']!r}, {animation['start']:g} .. {animation['end']:g} s "
                         f"({animation['duration']:g} s), {len(animation['channels'])} channels")
            for channel in animation["channels"]:
                lines.append(f"    {channel['node']}.{channel['path']}: {channel['mode']}, {channel['keys']} keys, "
                             f"{channel['start']:g} .. {channel['end']:g} s")
    else:
        lines.append("animations: none")
    for skin in facts["skins"]:
        lines.append(f"skin {skin['name']}: {len(skin['joints'])} joints ({', '.join(skin['joints'][:8])}"
                     f"{', ...' if len(skin['joints']) > 8 else ''})")
    for camera in facts["cameras"]:
        lines.append(f"camera {camera['index']}: {camera['name']!r} on node {camera['node']}, {camera['type']}"
                     + (f", yfov {camera['yfov_deg']:g} deg" if camera["yfov_deg"] is not None else ""))
    return "\n".join(lines)


def run(args) -> int:
    facts = describe(args.model)
    print(json.dumps(facts, indent=1) if args.json else _text(facts))
    return 0
