#!/usr/bin/env python3
"""Renders a baked model with the standard model and with curvbake's curvature lighting, side
by side, on the CPU (moderngl on Mesa llvmpipe through EGL; no GPU or window needed).

    curvbake bake fixtures/real-meshes/spot.obj -o /tmp/spot.glb --normalize bbox
    .venv/bin/python examples/render/render_comparison.py /tmp/spot.glb -o spot.png

Panels: standard shading | curvature lighting (the shipped GLSL snippet, curvbake's default
parameters or --alpha/--mu/--sigma/--lambda/--gamma) | |difference| x 4. The fragment shader
includes shader_snippets/curvature_lighting.glsl unchanged after `#version 330 core`; the
standard panel uses the same snippet with neutral parameters (alpha = 0, lambda = 0), which
shades exactly as the standard model.
"""

from __future__ import annotations

import argparse
import json
import struct
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent.parent
SNIPPET = REPO / "shader_snippets" / "curvature_lighting.glsl"
DEFAULTS = {"alpha": 0.5, "mu": -2.0, "sigma": 4.0, "lambda": 0.1, "gamma": 1.0}
NEUTRAL = {"alpha": 0.0, "mu": 0.0, "sigma": 1.0, "lambda": 0.0, "gamma": 1.0}

_DTYPE = {5121: np.uint8, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def read_glb_mesh(path: Path, attribute: str = "_CURVATURE"):
    """Positions (n,3), baked curvature (n,), triangles (m,3) of mesh 0 primitive 0 of a GLB."""
    data = Path(path).read_bytes()
    magic, version, _ = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or version != 2:
        raise ValueError(f"{path}: not a GLB version 2")
    jlen, _ = struct.unpack_from("<II", data, 12)
    doc = json.loads(data[20:20 + jlen])
    blen, _ = struct.unpack_from("<II", data, 20 + jlen)
    binary = data[28 + jlen:28 + jlen + blen]

    def accessor(i: int) -> np.ndarray:
        a = doc["accessors"][i]
        v = doc["bufferViews"][a["bufferView"]]
        width = _WIDTH[a["type"]]
        dtype = np.dtype(_DTYPE[a["componentType"]])
        stride = v.get("byteStride", width * dtype.itemsize)
        start = v.get("byteOffset", 0) + a.get("byteOffset", 0)
        rows = np.ndarray((a["count"], width), dtype=dtype, buffer=binary, offset=start, strides=(stride, dtype.itemsize))
        return rows.copy()

    prim = doc["meshes"][0]["primitives"][0]
    if attribute not in prim["attributes"]:
        raise ValueError(f"{path}: mesh 0 primitive 0 has no {attribute} attribute (bake it first)")
    positions = accessor(prim["attributes"]["POSITION"]).astype(np.float32)
    curvature = accessor(prim["attributes"][attribute])[:, 0].astype(np.float32)
    triangles = accessor(prim["indices"]).reshape(-1, 3).astype(np.uint32)
    return positions, curvature, triangles


def vertex_normals(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (outward for counter-clockwise triangles)."""
    face = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    n = np.zeros_like(p)
    for k in range(3):
        np.add.at(n, t[:, k], face)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return (n / np.where(length > 0, length, 1)).astype(np.float32)


VERTEX = """#version 330 core
in vec3 in_position;
in vec3 in_normal;
in float in_h;
uniform mat4 u_mvp;
uniform mat3 u_rotation;
out vec3 v_normal;
out float v_h;
void main() {
    gl_Position = u_mvp * vec4(in_position, 1.0);
    v_normal = u_rotation * in_normal;
    v_h = in_h;
}
"""

def fragment_shader(snippet: str) -> str:
    """`#version 330 core`, the snippet unchanged, and a main that shades with its curv_shade
    (the standard-model snippet's curv_shade takes no curvature and no parameters)."""
    standard = "CurvLightingParams" not in snippet
    call = (
        "curv_shade(normalize(v_normal), u_to_light, 0.45 * albedo, 0.75 * albedo, vec3(0.0))"
        if standard
        else "curv_shade(curv_from_baked(v_h, u_scale), normalize(v_normal), u_to_light,\n"
        "                          0.45 * albedo, 0.75 * albedo, vec3(0.0), u_params)"
    )
    uniforms = "" if standard else "uniform CurvLightingParams u_params;\nuniform float u_scale;\n"
    return f"""#version 330 core
{snippet}
in vec3 v_normal;
in float v_h;
{uniforms}uniform vec3 u_to_light;
out vec4 o_colour;
void main() {{
    vec3 albedo = vec3(0.92, 0.90, 0.86);
    vec3 rgb = {call};
    o_colour = vec4(rgb, 1.0);
}}
"""


def rotation(yaw_deg: float, pitch_deg: float) -> np.ndarray:
    y, x = np.radians(yaw_deg), np.radians(pitch_deg)
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    rx = np.array([[1, 0, 0], [0, np.cos(x), -np.sin(x)], [0, np.sin(x), np.cos(x)]])
    return (rx @ ry).astype(np.float32)


def render(glb: Path, params: dict[str, float] | None, size: int = 512, scale: float = 1.0,
           yaw: float = 35.0, pitch: float = 15.0, ctx=None, snippet: str | None = None) -> np.ndarray:
    """RGB float image (size, size, 3) of the model shaded with `snippet` (default: the shipped
    one) and `params` (None for a standard-model snippet, which takes none)."""
    import moderngl

    p, h, t = read_glb_mesh(glb)
    n = vertex_normals(p, t)
    own = ctx is None
    ctx = ctx or moderngl.create_standalone_context(backend="egl", require=330)
    try:
        prog = ctx.program(vertex_shader=VERTEX, fragment_shader=fragment_shader(snippet or SNIPPET.read_text()))
        centre = (p.min(0) + p.max(0)) / 2
        radius = float(np.linalg.norm(p - centre, axis=1).max())
        r = rotation(yaw, pitch)
        mvp = np.eye(4, dtype=np.float32)
        mvp[:3, :3] = r / radius * 0.95
        mvp[:3, 3] = -(r @ centre) / radius * 0.95
        mvp[2, :] *= -0.5  # depth: nearer (larger z after rotation) -> smaller depth
        prog["u_mvp"].write(mvp.T.copy().tobytes())
        prog["u_rotation"].write(r.T.copy().tobytes())
        if params is not None:
            for k, v in params.items():
                prog[f"u_params.{k}"].value = v
            prog["u_scale"].value = scale
        light = np.array([0.4, 0.6, 0.7], dtype=np.float32)
        prog["u_to_light"].value = tuple(light / np.linalg.norm(light))
        vbo = ctx.buffer(np.hstack([p, n, h[:, None]]).astype(np.float32).tobytes())
        ibo = ctx.buffer(t.astype(np.uint32).tobytes())
        # The standard-model shader never reads the curvature, so the linker drops in_h.
        layout = (vbo, "3f 3f 1f", "in_position", "in_normal", "in_h") if params is not None else (vbo, "3f 3f 4x", "in_position", "in_normal")
        vao = ctx.vertex_array(prog, [layout], index_buffer=ibo, index_element_size=4)
        colour = ctx.texture((size, size), 4, dtype="f4")
        depth = ctx.depth_texture((size, size))
        fbo = ctx.framebuffer([colour], depth)
        fbo.use()
        ctx.enable(moderngl.DEPTH_TEST)
        fbo.clear(0.13, 0.14, 0.16, 1.0, depth=1.0)
        vao.render()
        image = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype=np.float32).reshape(size, size, 4)
        return image[::-1, :, :3].copy()
    finally:
        if own:
            ctx.release()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("glb", type=Path, help="a GLB baked by curvbake (mesh 0 primitive 0 is drawn)")
    ap.add_argument("-o", "--out", type=Path, required=True, help="output PNG")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--yaw", type=float, default=-35.0, help="view rotation about y, degrees")
    ap.add_argument("--pitch", type=float, default=15.0)
    ap.add_argument("--scale", type=float, default=1.0, help="curv_from_baked scale (default 1)")
    for k, v in DEFAULTS.items():
        ap.add_argument(f"--{k}", type=float, default=v)
    args = ap.parse_args()
    import matplotlib.pyplot as plt

    params = {k: getattr(args, k) for k in DEFAULTS}
    standard = render(args.glb, NEUTRAL, args.size, args.scale, args.yaw, args.pitch)
    curved = render(args.glb, params, args.size, args.scale, args.yaw, args.pitch)
    diff = np.clip(np.abs(curved - standard) * 4.0, 0, 1)
    plt.imsave(args.out, np.clip(np.hstack([standard, curved, diff]), 0, 1))
    print(f"wrote {args.out}: standard | curvature lighting {params} | |difference| x 4")


if __name__ == "__main__":
    main()
