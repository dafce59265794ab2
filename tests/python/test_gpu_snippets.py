"""The shipped snippets on real driver compilers, on the CPU: WGSL through wgpu on Mesa's lavapipe
(Vulkan) and GLSL 330 core through moderngl on llvmpipe (EGL, transform feedback), evaluated
over a dense grid of inputs and edges and compared with the f64 reference model, which comes
from `curvbake shader --eval-grid` (the Rust model itself, not a Python copy).

Tolerance, as for the CPU evaluator: 1e-5 relative, or 1e-6 absolute near 0; every output
finite. Nothing skips: a missing package, adapter or context is a failure.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent.parent
SNIPPETS = REPO / "shader_snippets"
F32_MAX = float(np.finfo(np.float32).max)


def curvbake_bin() -> str:
    path = os.environ.get("CURVBAKE_BIN") or str(REPO / "target" / "release" / "curvbake")
    assert Path(path).is_file(), f"curvbake binary not found at {path}; run `cargo build --release`"
    return path


# --- the grid -----------------------------------------------------------------------------------

def c_values() -> np.ndarray:
    dense = np.arange(-400, 401, dtype=np.float64) * 0.05
    edges = [-F32_MAX, -1e30, -1e10, -1e5, -123.456, 1e5, 1e10, 1e30, F32_MAX, 1e-30, -1e-30, 0.0, 2.5e-3]
    return np.concatenate([dense, edges]).astype(np.float32)


def product(*axes) -> np.ndarray:
    """Rows of the Cartesian product of the axes, as float32."""
    mesh = np.meshgrid(*[np.asarray(a, dtype=np.float32) for a in axes], indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1).astype(np.float32)


def shade_rows(rng: np.random.Generator) -> np.ndarray:
    """[c, n, l, ambient, diffuse, specular, alpha, mu, sigma, lambda, gamma] rows."""
    c = c_values()[::5]
    params = np.array(
        [[0.5, -2.0, 4.0, 0.1, 1.0], [1.5, 0.5, 0.25, 0.3, 0.35], [-0.5, 3.0, 1e-7, 2.0, 2.5], [0.0, 0.0, 1.0, 0.0, 1.0]],
        dtype=np.float32,
    )
    rows = []
    for p in params:
        for cv in c:
            n = rng.normal(size=3)
            n /= np.linalg.norm(n)
            lv = rng.normal(size=3)
            lv /= np.linalg.norm(lv)
            colours = rng.uniform(0.0, 1.0, size=9)
            rows.append(np.concatenate([[cv], n, lv, colours, p]))
    return np.asarray(rows, dtype=np.float32)


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    rng = np.random.default_rng(7)
    inputs = {
        "diffuse_gain": product(
            c_values(), [0.0, 0.5, 1.0, -0.9, 3.0], [-2.0, 0.0, 1.5, -1e30, F32_MAX],
            [4.0, 0.5, 1e-3, 1e-6, 1e-9, 0.0, -1.0, 1e6, F32_MAX],
        ),
        "ambient_attenuation": product(
            c_values(), [0.0, 0.1, 0.25, 1.0, 2.5, -0.3, 1e-20, 1e20, F32_MAX],
            [1e-4, 1e-3, 0.25, 0.5, 1.0, 1.7, 3.0, 0.0, -1.0],
        ),
        "from_baked": product(
            [0.0, 1.0, -2.5, 0.37, 1e-20, -1e10, 1e30, F32_MAX, -F32_MAX],
            [1.0, 0.5, 3.4641016, 1e-10, 1e20, F32_MAX, 0.0, -1.0],
        ),
        "shade": shade_rows(rng),
    }
    path = tmp_path_factory.mktemp("grid") / "grid.json"
    # float(np.float32) is exact in a double, and JSON round-trips doubles exactly.
    path.write_text(json.dumps({k: [[float(x) for x in row] for row in v] for k, v in inputs.items()}))
    proc = subprocess.run([curvbake_bin(), "shader", "--eval-grid", str(path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    ref = json.loads(proc.stdout)
    return {k: (inputs[k], np.asarray(ref[k], dtype=np.float64)) for k in inputs}


def assert_matches(name: str, got: np.ndarray, want: np.ndarray, inputs: np.ndarray, backend: str) -> None:
    got = np.asarray(got, dtype=np.float64).reshape(want.shape)
    assert np.all(np.isfinite(got)), f"{backend} {name}: non-finite output at rows {np.nonzero(~np.isfinite(got))[0][:10]}"
    bad = np.abs(got - want) > np.maximum(1e-5 * np.abs(want), 1e-6)
    if bad.ndim > 1:
        bad = bad.any(axis=1)
    idx = np.nonzero(bad)[0]
    assert idx.size == 0, (
        f"{backend} {name}: {idx.size} of {len(want)} rows off, e.g. inputs {inputs[idx[0]].tolist()} "
        f"gave {got[idx[0]]} vs model {want[idx[0]]}"
    )


# Per function: (arity, outputs, WGSL call on `a` (array of inputs), GLSL call on `a`).
FUNCTIONS = {
    "diffuse_gain": (4, 1, "curv_diffuse_gain(a[0], a[1], a[2], a[3])"),
    "ambient_attenuation": (3, 1, "curv_ambient_attenuation(a[0], a[1], a[2])"),
    "from_baked": (2, 1, "curv_from_baked(a[0], a[1])"),
    "shade": (
        21,
        3,
        "curv_shade(a[0], vec3(a[1], a[2], a[3]), vec3(a[4], a[5], a[6]), vec3(a[7], a[8], a[9]), "
        "vec3(a[10], a[11], a[12]), vec3(a[13], a[14], a[15]), "
        "CurvLightingParams(a[16], a[17], a[18], a[19], a[20]))",
    ),
}


# --- WGSL on lavapipe ---------------------------------------------------------------------------

def wgsl_kernel(arity: int, outputs: int, call: str, snippet: str | None = None) -> str:
    snippet = snippet or (SNIPPETS / "curvature_lighting.wgsl").read_text()
    call = call.replace("vec3(", "vec3<f32>(")
    loads = "\n".join(f"    a[{j}] = inp[i * {arity}u + {j}u];" for j in range(arity))
    store = (
        "    outp[i] = r;"
        if outputs == 1
        else "\n".join(f"    outp[i * 3u + {j}u] = r[{j}];" for j in range(3))
    )
    return f"""{snippet}
@group(0) @binding(0) var<storage, read> inp: array<f32>;
@group(0) @binding(1) var<storage, read_write> outp: array<f32>;
@group(0) @binding(2) var<uniform> count: vec4<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {{
    let i = id.x;
    if (i >= count.x) {{ return; }}
    var a: array<f32, {arity}>;
{loads}
    let r = {call};
{store}
}}
"""


@pytest.fixture(scope="module")
def device():
    import wgpu

    adapter = wgpu.gpu.request_adapter_sync(power_preference="low-power")
    assert adapter is not None, "no wgpu adapter (install mesa-vulkan-drivers for lavapipe)"
    info = adapter.info
    print("wgpu adapter:", dict(info))
    return adapter.request_device_sync()


def run_wgsl(device, name: str, inputs: np.ndarray, snippet: str | None = None) -> np.ndarray:
    import wgpu

    arity, outputs, call = FUNCTIONS[name]
    module = device.create_shader_module(code=wgsl_kernel(arity, outputs, call, snippet))
    pipeline = device.create_compute_pipeline(layout="auto", compute={"module": module, "entry_point": "main"})
    n = len(inputs)
    inp = device.create_buffer_with_data(data=np.ascontiguousarray(inputs, dtype=np.float32).tobytes(), usage=wgpu.BufferUsage.STORAGE)
    out = device.create_buffer(size=4 * n * outputs, usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    cnt = device.create_buffer_with_data(data=np.array([n, 0, 0, 0], dtype=np.uint32).tobytes(), usage=wgpu.BufferUsage.UNIFORM)
    bind = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0),
        entries=[
            {"binding": 0, "resource": {"buffer": inp, "offset": 0, "size": inp.size}},
            {"binding": 1, "resource": {"buffer": out, "offset": 0, "size": out.size}},
            {"binding": 2, "resource": {"buffer": cnt, "offset": 0, "size": cnt.size}},
        ],
    )
    encoder = device.create_command_encoder()
    cpass = encoder.begin_compute_pass()
    cpass.set_pipeline(pipeline)
    cpass.set_bind_group(0, bind)
    cpass.dispatch_workgroups((n + 63) // 64, 1, 1)
    cpass.end()
    device.queue.submit([encoder.finish()])
    return np.frombuffer(device.queue.read_buffer(out), dtype=np.float32).copy()


def test_adapter_is_lavapipe(device):
    assert "llvmpipe" in device.adapter.info.get("device", "").lower() or "lavapipe" in str(device.adapter.info).lower(), (
        f"expected Mesa lavapipe, got {dict(device.adapter.info)}"
    )


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_wgsl_on_lavapipe_matches_the_model(device, grid, name):
    inputs, want = grid[name]
    got = run_wgsl(device, name, inputs)
    assert_matches(name, got, want, inputs, "WGSL/lavapipe")


def test_the_paper_form_is_not_finite_on_lavapipe(device):
    # Why the snippet clamps pow's base: the paper's A_A = 1 - (lambda C)^(2 gamma) straight
    # into WGSL gives NaN on this driver for lambda * C < 0 with a fractional exponent, where
    # Rust's powf would give a number. Also proves the harness sees non-finite output.
    naive = """
fn curv_ambient_attenuation(c: f32, lambda: f32, gamma: f32) -> f32 {
    return 1.0 - pow(lambda * c, 2.0 * gamma);
}
"""
    inputs = np.array([[-2.0, 0.1, 0.75], [-0.5, 1.0, 1.25], [2.0, 0.1, 0.75]], dtype=np.float32)
    got = run_wgsl(device, "ambient_attenuation", inputs, snippet=naive)
    assert np.all(np.isnan(got[:2])), got
    assert abs(got[2] - (1.0 - 0.2**1.5)) < 1e-6, got


# --- GLSL 330 core on llvmpipe --------------------------------------------------------------------

def glsl_vertex(arity: int, outputs: int, call: str, snippet: str | None = None) -> str:
    snippet = snippet or (SNIPPETS / "curvature_lighting.glsl").read_text()
    vecs = (arity + 3) // 4
    decl = "\n".join(f"in vec4 i{k};" for k in range(vecs))
    loads = "\n".join(f"    a[{j}] = i{j // 4}[{j % 4}];" for j in range(arity))
    out_type = "float" if outputs == 1 else "vec3"
    return f"""#version 330 core
{snippet}
{decl}
out {out_type} o_result;
void main() {{
    float a[{vecs * 4}];
{loads}
    o_result = {call};
}}
"""


@pytest.fixture(scope="module")
def gl():
    import moderngl

    ctx = moderngl.create_standalone_context(backend="egl", require=330)
    print("GL renderer:", ctx.info["GL_RENDERER"], ctx.info["GL_VERSION"])
    # A surfaceless EGL context has no default framebuffer; transform feedback draws still
    # need a complete one bound (else GL_INVALID_FRAMEBUFFER_OPERATION and no output).
    fbo = ctx.simple_framebuffer((1, 1))
    fbo.use()
    yield ctx
    fbo.release()
    ctx.release()


def run_glsl(ctx, name: str, inputs: np.ndarray, snippet: str | None = None) -> np.ndarray:
    arity, outputs, call = FUNCTIONS[name]
    vecs = (arity + 3) // 4
    prog = ctx.program(vertex_shader=glsl_vertex(arity, outputs, call, snippet), varyings=["o_result"])
    padded = np.zeros((len(inputs), vecs * 4), dtype=np.float32)
    padded[:, :arity] = inputs
    vbo = ctx.buffer(padded.tobytes())
    attrs = [f"i{k}" for k in range(vecs)]
    vao = ctx.vertex_array(prog, [(vbo, " ".join(["4f"] * vecs), *attrs)])
    out = ctx.buffer(reserve=4 * outputs * len(inputs))
    vao.transform(out, vertices=len(inputs))
    assert ctx.error == "GL_NO_ERROR", ctx.error
    return np.frombuffer(out.read(), dtype=np.float32).copy()


def test_context_is_llvmpipe(gl):
    assert "llvmpipe" in gl.info["GL_RENDERER"].lower(), gl.info["GL_RENDERER"]


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_glsl_on_llvmpipe_matches_the_model(gl, grid, name):
    inputs, want = grid[name]
    got = run_glsl(gl, name, inputs)
    assert_matches(name, got, want, inputs, "GLSL/llvmpipe")


def emitted(lang: str, effects: str) -> str:
    proc = subprocess.run([curvbake_bin(), "shader", "--lang", lang, "--effects", effects], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


# The effect-subset snippets (`curvbake shader --effects X`) on the same drivers: the functions
# each one holds match the model too.
SUBSET_CASES = [
    ("diffuse-gain", "diffuse_gain"),
    ("diffuse-gain", "from_baked"),
    ("ambient-attenuation", "ambient_attenuation"),
    ("ambient-attenuation", "from_baked"),
]


@pytest.mark.parametrize("effects,name", SUBSET_CASES)
def test_subset_snippets_on_lavapipe_and_llvmpipe(device, gl, grid, effects, name):
    inputs, want = grid[name]
    wgsl, glsl = emitted("wgsl", effects), emitted("glsl", effects)
    other = "ambient_attenuation" if effects == "diffuse-gain" else "diffuse_gain"
    assert f"curv_{other}" not in wgsl and f"curv_{other}" not in glsl
    assert_matches(name, run_wgsl(device, name, inputs, snippet=wgsl), want, inputs, f"WGSL[{effects}]/lavapipe")
    assert_matches(name, run_glsl(gl, name, inputs, snippet=glsl), want, inputs, f"GLSL[{effects}]/llvmpipe")


def test_grid_covers_the_edges(grid):
    # The comparison above is only as strong as its inputs: make sure the edges are in it.
    g, _ = grid["diffuse_gain"]
    assert np.any(g[:, 3] <= 0) and np.any(g[:, 3] == np.float32(1e-9)) and np.any(g[:, 1] == 0)
    assert np.any(np.abs(g[:, 0]) == np.float32(F32_MAX))
    a, want = grid["ambient_attenuation"]
    x = a[:, 0].astype(np.float64) * a[:, 1]
    assert np.any(x == 1.0) and np.any(x > 1.0) and np.any(x == 0.0) and np.any(x < 0.0)
    assert np.any((x > 0) & (x < 1) & (np.modf(2 * a[:, 2])[0] != 0))  # fractional exponents
    assert np.any(want == 1.0) and np.any(want == 0.0) and np.any((want > 0) & (want < 1))
