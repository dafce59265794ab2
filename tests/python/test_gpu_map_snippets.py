"""The map variant of the shipped snippets (shader_snippets/curvature_lighting_map.*) on real driver
compilers, on the CPU, as test_gpu_snippets.py checks the attribute variant: WGSL through wgpu on
Mesa's lavapipe (Vulkan) and GLSL 330 core through moderngl on llvmpipe (EGL).

1. `curv_map_decode` over a dense grid of texels and coefficients, edges and hostile values
   included, against the f64 reference model (`curvbake shader --eval-grid`, key map_decode):
   1e-5 relative or 1e-6 absolute, every output finite.
2. `curv_sample_map` in a fragment shader on a real map: `curvbake texture` bakes a mesh into
   a PNG (16-bit signed, 16-bit and 8-bit concave-convex); the PNG is uploaded as the
   unsigned-normalised texture a glTF loader makes of it (grey -> r16unorm / GL_R16, RGB ->
   rgba16unorm / GL_RGB16, 8-bit -> rgba8unorm / GL_RGB8), sampled at every texel centre through
   a linear sampler, and decoded with the record's coefficients; the result must equal the
   record's decode rule evaluated in f64 on the PNG's codes to 1e-5 of the range.

Nothing skips: a missing package, adapter, context or binary is a failure.
"""

from __future__ import annotations

import json
import struct
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest

from test_gpu_snippets import F32_MAX, curvbake_bin, glsl_vertex, product, wgsl_kernel

REPO = Path(__file__).resolve().parent.parent.parent
SNIPPETS = REPO / "shader_snippets"
WGSL_MAP = (SNIPPETS / "curvature_lighting_map.wgsl").read_text()
GLSL_MAP = (SNIPPETS / "curvature_lighting_map.glsl").read_text()
# The decode of texel (a0, a1, 0.25, 1) with k = (a2, a3, a4), as test_gpu_snippets' kernels call it.
DECODE_CALL = "curv_map_decode(vec4(a[0], a[1], 0.25, 1.0), vec3(a[2], a[3], a[4]))"


def run_wgsl_decode(device, inputs: np.ndarray) -> np.ndarray:
    """curv_map_decode per row in a compute kernel (storage buffers in and out)."""
    import wgpu

    src = wgsl_kernel(5, 1, DECODE_CALL.replace("vec4(", "vec4<f32>("), WGSL_MAP)
    module = device.create_shader_module(code=src)
    pipeline = device.create_compute_pipeline(layout="auto", compute={"module": module, "entry_point": "main"})
    n = len(inputs)
    inp = device.create_buffer_with_data(data=np.ascontiguousarray(inputs, dtype=np.float32).tobytes(), usage=wgpu.BufferUsage.STORAGE)
    out = device.create_buffer(size=4 * n, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    cnt = device.create_buffer_with_data(data=np.array([n, 0, 0, 0], dtype=np.uint32).tobytes(), usage=wgpu.BufferUsage.UNIFORM)
    bind = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0),
        entries=[{"binding": b, "resource": {"buffer": x, "offset": 0, "size": x.size}} for b, x in enumerate([inp, out, cnt])],
    )
    enc = device.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipeline)
    cp.set_bind_group(0, bind)
    cp.dispatch_workgroups((n + 63) // 64, 1, 1)
    cp.end()
    device.queue.submit([enc.finish()])
    return np.frombuffer(device.queue.read_buffer(out), dtype=np.float32).copy()


def run_glsl_decode(ctx, inputs: np.ndarray) -> np.ndarray:
    """curv_map_decode per row in a vertex shader, read back by transform feedback."""
    prog = ctx.program(vertex_shader=glsl_vertex(5, 1, DECODE_CALL, GLSL_MAP), varyings=["o_result"])
    padded = np.zeros((len(inputs), 8), dtype=np.float32)
    padded[:, :5] = inputs
    vbo = ctx.buffer(padded.tobytes())
    vao = ctx.vertex_array(prog, [(vbo, "4f 4f", "i0", "i1")])
    out = ctx.buffer(reserve=4 * len(inputs))
    vao.transform(out, vertices=len(inputs))
    assert ctx.error == "GL_NO_ERROR", ctx.error
    return np.frombuffer(out.read(), dtype=np.float32).copy()


# --- curv_map_decode over the grid ----------------------------------------------------------------

def decode_rows() -> np.ndarray:
    """[r, g, k0, k1, k2] rows: every 8-bit level and out-of-range channels against the signed and
    concave-convex coefficients of several ranges, and hostile coefficients."""
    levels = np.concatenate([np.arange(256) / 255.0, [-1.0, -1e-30, 1.0 + 1e-6, 2.0, 1e30, -F32_MAX, F32_MAX]])
    rows = []
    for rng in [1e-3, 0.37, 2.5, 40.0, 1e6]:
        for k in ([2 * rng, 0.0, -rng], [-rng, rng, 0.0]):
            rows.append(product(levels, [0.0, 0.5, 1.0], *[[x] for x in k]))
    hostile = [-F32_MAX, -1e37, -1e30, -1.0, 0.0, 1.0, 1e30, 1e37, F32_MAX]
    rows.append(product([0.0, 0.3, 1.0, 5.0], [0.0, 0.7, 1.0], hostile, hostile, hostile))
    return np.concatenate(rows).astype(np.float32)


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    inputs = decode_rows()
    path = tmp_path_factory.mktemp("grid") / "grid.json"
    path.write_text(json.dumps({"map_decode": [[float(x) for x in row] for row in inputs]}))
    proc = subprocess.run([curvbake_bin(), "shader", "--eval-grid", str(path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return inputs, np.asarray(json.loads(proc.stdout)["map_decode"], dtype=np.float64)


@pytest.fixture(scope="module")
def device():
    import wgpu

    adapter = wgpu.gpu.request_adapter_sync(power_preference="low-power")
    assert adapter is not None, "no wgpu adapter (install mesa-vulkan-drivers for lavapipe)"
    assert "llvmpipe" in str(adapter.info).lower() or "lavapipe" in str(adapter.info).lower(), dict(adapter.info)
    # 16-bit maps are uploaded as unorm16 textures (a native feature lavapipe has).
    return adapter.request_device_sync(required_features=["texture-format16bit-norm"])


@pytest.fixture(scope="module")
def gl():
    import moderngl

    ctx = moderngl.create_standalone_context(backend="egl", require=330)
    assert "llvmpipe" in ctx.info["GL_RENDERER"].lower(), ctx.info["GL_RENDERER"]
    fbo = ctx.simple_framebuffer((1, 1))
    fbo.use()
    yield ctx
    fbo.release()
    ctx.release()


def assert_decodes(got: np.ndarray, want: np.ndarray, inputs: np.ndarray, backend: str) -> None:
    """As test_gpu_snippets.assert_matches (1e-5 relative, 1e-6 absolute), and where the terms
    r k0, g k1, k2 cancel, 1e-6 of their magnitudes (a few f32 roundings of each term)."""
    x = inputs.astype(np.float64)
    t = np.clip(x[:, :2], 0.0, 1.0)
    w = np.clip(x[:, 2:], -1e37, 1e37)
    terms = np.abs(t[:, 0] * w[:, 0]) + np.abs(t[:, 1] * w[:, 1]) + np.abs(w[:, 2])
    got = np.asarray(got, dtype=np.float64)
    assert np.all(np.isfinite(got)), f"{backend}: non-finite at rows {np.nonzero(~np.isfinite(got))[0][:10]}"
    bad = np.nonzero(np.abs(got - want) > np.maximum.reduce([1e-5 * np.abs(want), np.full_like(want, 1e-6), 1e-6 * terms]))[0]
    assert bad.size == 0, f"{backend}: {bad.size} of {len(want)} rows off, e.g. {inputs[bad[0]].tolist()} gave {got[bad[0]]} vs model {want[bad[0]]}"


def test_curv_map_decode_on_lavapipe_matches_the_model(device, grid):
    inputs, want = grid
    assert_decodes(run_wgsl_decode(device, inputs), want, inputs, "WGSL map/lavapipe")


def test_curv_map_decode_on_llvmpipe_matches_the_model(gl, grid):
    inputs, want = grid
    assert_decodes(run_glsl_decode(gl, inputs), want, inputs, "GLSL map/llvmpipe")


def test_the_grid_covers_the_edges(grid):
    inputs, want = grid
    assert np.any(inputs[:, 0] < 0) and np.any(inputs[:, 0] > 1) and np.any(np.abs(inputs[:, 2]) == np.float32(F32_MAX))
    assert np.any(want == 0.0) and np.any(np.abs(want) > 1e37)


# --- curv_sample_map on a real map ---------------------------------------------------------------

def read_png(data: bytes) -> np.ndarray:
    """A non-interlaced grey or RGB PNG, 8 or 16 bits, as integer codes (height, width, channels)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    at, idat, head = 8, b"", None
    while at < len(data):
        (n,) = struct.unpack(">I", data[at:at + 4])
        kind, body = data[at + 4:at + 8], data[at + 8:at + 8 + n]
        if kind == b"IHDR":
            head = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        at += 12 + n
    w, h, bits, colour, _, _, interlace = head
    assert interlace == 0 and colour in (0, 2) and bits in (8, 16), head
    ch = 1 if colour == 0 else 3
    bpp = ch * bits // 8
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + w * bpp)
    out = np.zeros((h, w * bpp), dtype=np.int32)
    prev = np.zeros(w * bpp, dtype=np.int32)
    for y in range(h):
        f, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        cur = np.zeros_like(line)
        for x in range(w * bpp):
            a = cur[x - bpp] if x >= bpp else 0
            c = prev[x - bpp] if x >= bpp else 0
            b = prev[x]
            if f == 0:
                p = 0
            elif f == 1:
                p = a
            elif f == 2:
                p = b
            elif f == 3:
                p = (a + b) // 2
            else:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            cur[x] = (line[x] + p) & 0xFF
        out[y] = cur
        prev = cur
    if bits == 16:
        out = out.reshape(h, w * ch, 2)
        out = out[:, :, 0] * 256 + out[:, :, 1]
    return out.reshape(h, w, ch)


def bumpy_sphere_obj(path: Path) -> None:
    """A UV sphere (longitude-latitude UVs, one seam) with bumps, so the map holds both signs."""
    n, m = 48, 24
    lines = []
    for j in range(m + 1):
        for i in range(n + 1):
            th, ph = 2 * np.pi * i / n, np.pi * j / m
            r = 1.0 + 0.08 * np.sin(5 * th) * np.sin(4 * ph)
            lines.append(f"v {r * np.sin(ph) * np.cos(th):.7f} {r * np.cos(ph):.7f} {r * np.sin(ph) * np.sin(th):.7f}")
            lines.append(f"vt {0.02 + 0.96 * i / n:.7f} {0.02 + 0.96 * j / m:.7f}")
    for j in range(m):
        for i in range(n):
            a, b = j * (n + 1) + i + 1, j * (n + 1) + i + 2
            c, d = a + n + 1, b + n + 1
            lines.append(f"f {a}/{a} {c}/{c} {b}/{b}")
            lines.append(f"f {b}/{b} {c}/{c} {d}/{d}")
    path.write_text("\n".join(lines) + "\n")


MAP_CASES = [("signed", 16), ("concave-convex", 16), ("concave-convex", 8)]
SIZE = 64


@pytest.fixture(scope="module")
def maps(tmp_path_factory):
    d = tmp_path_factory.mktemp("maps")
    obj = d / "sphere.obj"
    bumpy_sphere_obj(obj)
    out = {}
    for channels, bits in MAP_CASES:
        stem = d / f"{channels}{bits}"
        proc = subprocess.run(
            [curvbake_bin(), "texture", str(obj), "-o", f"{stem}.glb", "--image", f"{stem}.png", "--size", str(SIZE),
             "--channels", channels, "--bits", str(bits), "--normalize", "bbox"],
            capture_output=True, text=True, timeout=120,
        )
        assert proc.returncode == 0, proc.stderr
        glb = Path(f"{stem}.glb").read_bytes()
        (jlen,) = struct.unpack("<I", glb[12:16])
        doc = json.loads(glb[20:20 + jlen])
        records = [m["extras"]["curvature_lighting"]["curvature_map"] for m in doc["materials"] if "curvature_lighting" in m.get("extras", {})]
        assert len(records) == 1, records
        out[(channels, bits)] = (read_png(Path(f"{stem}.png").read_bytes()), records[0])
    return out


def reference(codes: np.ndarray, record: dict) -> np.ndarray:
    """The record's rule H = r k0 + g k1 + k2 in f64 on the PNG's codes (grey: g = 0)."""
    assert record["decode"] == "H = r * k[0] + g * k[1] + k[2]"
    k = record["coefficients"]
    t = codes.astype(np.float64) / (2 ** record["bits"] - 1)
    g = t[:, :, 1] if t.shape[2] > 1 else 0.0
    return t[:, :, 0] * k[0] + g * k[1] + k[2]


def check(got: np.ndarray, codes: np.ndarray, record: dict, backend: str) -> None:
    want = reference(codes, record)
    got = np.asarray(got, dtype=np.float64).reshape(want.shape)
    assert np.all(np.isfinite(got)), backend
    err = np.abs(got - want).max()
    print(f"{backend}: worst {err / record['range']:.2e} of the range")
    assert err <= 1e-5 * record["range"], f"{backend}: worst texel {err} of range {record['range']}"
    # The map is not trivial: both signs and most of the range are in it.
    assert want.min() < -0.3 * record["range"] and want.max() > 0.3 * record["range"], (want.min(), want.max())


WGSL_SAMPLE = """
@group(0) @binding(0) var curv_tex: texture_2d<f32>;
@group(0) @binding(1) var curv_samp: sampler;
@group(0) @binding(2) var<uniform> k: vec4<f32>;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let uv = frag.xy / vec2<f32>(textureDimensions(curv_tex));
    return vec4<f32>(curv_sample_map(curv_tex, curv_samp, uv, k.xyz), 0.0, 0.0, 1.0);
}
"""


def sample_wgsl(device, codes: np.ndarray, record: dict) -> np.ndarray:
    import wgpu

    h, w, ch = codes.shape
    bits = record["bits"]
    if ch == 1:
        fmt, px = ("r16unorm", codes[:, :, 0].astype(np.uint16)) if bits == 16 else ("r8unorm", codes[:, :, 0].astype(np.uint8))
    else:
        rgba = np.concatenate([codes, np.full((h, w, 1), 2 ** bits - 1, dtype=codes.dtype)], axis=2)
        fmt, px = ("rgba16unorm", rgba.astype(np.uint16)) if bits == 16 else ("rgba8unorm", rgba.astype(np.uint8))
    tex = device.create_texture(size=(w, h, 1), format=fmt, usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST)
    row = px.itemsize * px.shape[1] * (px.shape[2] if px.ndim == 3 else 1)
    device.queue.write_texture({"texture": tex}, np.ascontiguousarray(px).tobytes(), {"bytes_per_row": row, "rows_per_image": h}, (w, h, 1))
    samp = device.create_sampler(mag_filter="linear", min_filter="linear", mipmap_filter="linear")
    k = np.array([*record["coefficients"], 0.0], dtype=np.float32)
    kbuf = device.create_buffer_with_data(data=k.tobytes(), usage=wgpu.BufferUsage.UNIFORM)
    target = device.create_texture(size=(w, h, 1), format="r32float", usage=wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC)
    module = device.create_shader_module(code=WGSL_MAP + WGSL_SAMPLE)
    pipeline = device.create_render_pipeline(
        layout="auto",
        vertex={"module": module, "entry_point": "vs"},
        fragment={"module": module, "entry_point": "fs", "targets": [{"format": "r32float"}]},
        primitive={"topology": "triangle-list"},
    )
    bind = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0),
        entries=[
            {"binding": 0, "resource": tex.create_view()},
            {"binding": 1, "resource": samp},
            {"binding": 2, "resource": {"buffer": kbuf, "offset": 0, "size": kbuf.size}},
        ],
    )
    enc = device.create_command_encoder()
    rp = enc.begin_render_pass(color_attachments=[{"view": target.create_view(), "load_op": "clear", "store_op": "store", "clear_value": (0, 0, 0, 0)}])
    rp.set_pipeline(pipeline)
    rp.set_bind_group(0, bind)
    rp.draw(3)
    rp.end()
    device.queue.submit([enc.finish()])
    data = device.queue.read_texture({"texture": target}, {"bytes_per_row": 4 * w, "rows_per_image": h}, (w, h, 1))
    return np.frombuffer(data, dtype=np.float32).reshape(h, w)


GLSL_SAMPLE_VS = """#version 330 core
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""

GLSL_SAMPLE_FS = """
uniform sampler2D u_map;
uniform vec3 u_k;
out vec4 o_h;
void main() {
    vec2 uv = gl_FragCoord.xy / vec2(textureSize(u_map, 0));
    o_h = vec4(curv_sample_map(u_map, uv, u_k), 0.0, 0.0, 1.0);
}
"""


def sample_glsl(ctx, codes: np.ndarray, record: dict) -> np.ndarray:
    h, w, ch = codes.shape
    bits = record["bits"]
    dtype, px = ("nu2", codes.astype(np.uint16)) if bits == 16 else ("f1", codes.astype(np.uint8))
    tex = ctx.texture((w, h), ch, np.ascontiguousarray(px).tobytes(), dtype=dtype, alignment=1)
    tex.filter = (ctx.LINEAR_MIPMAP_LINEAR, ctx.LINEAR)
    tex.build_mipmaps()
    target = ctx.texture((w, h), 1, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[target])
    prog = ctx.program(vertex_shader=GLSL_SAMPLE_VS, fragment_shader="#version 330 core\n" + GLSL_MAP + GLSL_SAMPLE_FS)
    prog["u_k"].value = tuple(record["coefficients"])
    prog["u_map"].value = 0
    tex.use(0)
    vao = ctx.vertex_array(prog, [])
    fbo.use()
    fbo.viewport = (0, 0, w, h)
    vao.render(vertices=3)
    assert ctx.error == "GL_NO_ERROR", ctx.error
    # Rows bottom-up in GL: row y of the read-back is gl_FragCoord.y = y + 0.5, texture row y.
    return np.frombuffer(fbo.read(components=1, dtype="f4"), dtype=np.float32).reshape(h, w)


@pytest.mark.parametrize("channels,bits", MAP_CASES)
def test_curv_sample_map_on_lavapipe_decodes_the_baked_png(device, maps, channels, bits):
    codes, record = maps[(channels, bits)]
    assert (record["channels"], record["bits"], record["size"]) == (channels, bits, SIZE)
    check(sample_wgsl(device, codes, record), codes, record, f"WGSL {channels} {bits}-bit/lavapipe")


@pytest.mark.parametrize("channels,bits", MAP_CASES)
def test_curv_sample_map_on_llvmpipe_decodes_the_baked_png(gl, maps, channels, bits):
    codes, record = maps[(channels, bits)]
    check(sample_glsl(gl, codes, record), codes, record, f"GLSL {channels} {bits}-bit/llvmpipe")


def test_the_sampling_check_can_fail(device, maps):
    # The same signed map with the concave-convex coefficients is far off: the harness reads
    # what the shader computed, not the reference.
    codes, record = maps[("signed", 16)]
    wrong = dict(record, coefficients=[-record["range"], record["range"], 0.0])
    with pytest.raises(AssertionError):
        check(sample_wgsl(device, codes, wrong), codes, record, "WGSL wrong k")
