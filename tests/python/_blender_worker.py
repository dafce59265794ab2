"""Blender (the `bpy` module) side of test_blender_import.py; runs in the separate bpy venv
(.venv-bpy: bpy 5.0 needs numpy < 2, the main venv has numpy 2).

usage: python _blender_worker.py OUT.json IN.glb [IN.glb ...] [--export DIR]

For each input, in a fresh empty scene: the glTF importer's defaults; then per mesh object
its vertex positions in glTF axes (world matrix applied, Blender's Z-up turned back into glTF's
Y-up: (x, y, z) = (bx, bz, -by)) and every attribute Blender made (name, domain, data type,
values; CORNER-domain attributes also give each corner's vertex). With --export, every input is
re-exported to DIR as .glb twice: the exporter's defaults, and with export_attributes=True.
Writes one JSON document with everything; prints nothing else of interest.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import bpy  # noqa: E402  (only available in the bpy venv)

WIDTH = {"FLOAT": 1, "INT": 1, "FLOAT2": 2, "FLOAT_VECTOR": 3, "FLOAT_COLOR": 4, "BYTE_COLOR": 4, "BOOLEAN": 1, "INT8": 1, "INT32_2D": 2, "QUATERNION": 4}
FIELD = {"FLOAT": "value", "INT": "value", "FLOAT2": "vector", "FLOAT_VECTOR": "vector", "FLOAT_COLOR": "color", "BYTE_COLOR": "color", "BOOLEAN": "value", "INT8": "value", "INT32_2D": "value", "QUATERNION": "value"}


def mesh_objects():
    return [o for o in bpy.context.scene.objects if o.type == "MESH"]


def describe(obj) -> dict:
    mesh = obj.data
    m = obj.matrix_world
    positions = []
    for v in mesh.vertices:
        w = m @ v.co
        positions += [w.x, w.z, -w.y]
    loop_vertex = [0] * len(mesh.loops)
    mesh.loops.foreach_get("vertex_index", loop_vertex)
    attrs = {}
    for a in mesh.attributes:
        if a.name.startswith(".") or a.data_type not in WIDTH:
            continue
        n = len(a.data) * WIDTH[a.data_type]
        values = [0.0] * n
        # BYTE_COLOR's `color` is the linear float view; `color_srgb` the stored sRGB bytes / 255.
        a.data.foreach_get(FIELD[a.data_type], values)
        entry = {"domain": a.domain, "type": a.data_type, "values": values}
        if a.data_type == "BYTE_COLOR":
            srgb = [0.0] * n
            a.data.foreach_get("color_srgb", srgb)
            entry["values_srgb"] = srgb
        attrs[a.name] = entry
    return {
        "name": obj.name,
        "positions": positions,
        "loop_vertex": loop_vertex,
        "attributes": attrs,
        "uv_maps": [u.name for u in mesh.uv_layers],
        "color_attributes": [c.name for c in mesh.color_attributes],
        "faces": len(mesh.polygons),
        "sharp_faces": sum(1 for p in mesh.polygons if not p.use_smooth),
        "custom_properties": sorted(set(obj.keys()) | set(mesh.keys())),
    }


def main(argv: list[str]) -> None:
    export_dir = None
    if "--export" in argv:
        i = argv.index("--export")
        export_dir = Path(argv[i + 1])
        argv = argv[:i] + argv[i + 2 :]
    out, inputs = Path(argv[0]), [Path(a) for a in argv[1:]]
    result = {"blender": bpy.app.version_string, "files": {}}
    for src in inputs:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        bpy.ops.import_scene.gltf(filepath=str(src))
        entry = {"objects": [describe(o) for o in mesh_objects()], "exports": {}}
        if export_dir is not None:
            for label, extra in (("default", {}), ("export_attributes", {"export_attributes": True})):
                dst = export_dir / f"{src.stem}.{label}.glb"
                bpy.ops.export_scene.gltf(filepath=str(dst), export_format="GLB", **extra)
                entry["exports"][label] = str(dst)
        result["files"][str(src)] = entry
    out.write_text(json.dumps(result))


if __name__ == "__main__":
    main(sys.argv[1:])
