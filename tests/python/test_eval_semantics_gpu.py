"""The reference shader evaluator's GPU-semantics table on real driver compilers, on the CPU.

crates/shader-eval/tests/eval_semantics.json holds edge cases (pow of a negative base, clamp with lo > hi,
normalize of zero, min/max with NaN, sign of zero, integer division by zero, denormals, ...) as
WGSL/GLSL expressions with the evaluator's result; crates/shader-eval/tests/evaluator.rs checks the evaluator
against it. Here the same expressions run on Mesa's lavapipe (WGSL through wgpu, Vulkan) and
llvmpipe (GLSL 330 core through moderngl, EGL, transform feedback), and each result must equal
the table: the evaluator's value, or the driver's recorded value where the table says the
driver differs (with the reason). So the evaluator's claims about GPU behaviour are measured
facts, and a driver update that changes them fails here. Nothing skips: a missing package,
adapter or context is a failure.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent.parent
CASES = json.loads((REPO / "crates" / "shader-eval" / "tests" / "eval_semantics.json").read_text())["cases"]


def table_value(v) -> np.float32:
    """A table value: a number, or "nan", "inf", "-inf", "-0"."""
    if isinstance(v, str):
        return np.float32({"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "-0": -0.0}[v])
    return np.float32(v)


def expected(case: dict, driver: str):
    """The value `driver` must return for `case`, or None where the language leaves it undefined."""
    v = case.get(driver, case["expect"])
    return None if v == "any" else table_value(v)


def same(got: np.float32, want: np.float32) -> bool:
    if np.isnan(want):
        return bool(np.isnan(got))
    return np.float32(got).view(np.uint32) == np.float32(want).view(np.uint32)


def args_array(cases: list[dict]) -> np.ndarray:
    return np.array([[table_value(a) for a in c["args"]] for c in cases], dtype=np.float32)


def check(results: np.ndarray, cases: list[dict], driver: str, lang: str) -> int:
    failures, checked = [], 0
    for got, case in zip(results, cases):
        want = expected(case, driver)
        if want is None:
            continue
        checked += 1
        if not same(got, want):
            failures.append(f"{case['name']}: {case[lang]} at {case['args']} gave {got!r}, table says {want!r}")
    assert not failures, f"{driver}: {len(failures)} case(s) differ from crates/shader-eval/tests/eval_semantics.json:\n" + "\n".join(failures)
    return checked


# --- WGSL on lavapipe ---------------------------------------------------------------------------

def wgsl_kernel(cases: list[dict]) -> str:
    funcs = "\n".join(f"fn case{i}(a: f32, b: f32, c: f32) -> f32 {{ return {c['wgsl']}; }}" for i, c in enumerate(cases))
    arms = "\n".join(f"        case {i}u: {{ return case{i}(a, b, c); }}" for i in range(len(cases)))
    return f"""{funcs}

fn dispatch(i: u32, a: f32, b: f32, c: f32) -> f32 {{
    switch i {{
{arms}
        default: {{ return 0.0; }}
    }}
}}

@group(0) @binding(0) var<storage, read> inp: array<f32>;
@group(0) @binding(1) var<storage, read_write> outp: array<f32>;

@compute @workgroup_size(1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {{
    let i = id.x;
    outp[i] = dispatch(i, inp[3u * i], inp[3u * i + 1u], inp[3u * i + 2u]);
}}
"""


@pytest.fixture(scope="module")
def device():
    import wgpu

    adapter = wgpu.gpu.request_adapter_sync(power_preference="low-power")
    assert adapter is not None, "no wgpu adapter (install mesa-vulkan-drivers for lavapipe)"
    name = adapter.info.get("device", "")
    assert "llvmpipe" in name.lower() or "lavapipe" in str(adapter.info).lower(), f"expected lavapipe, got {dict(adapter.info)}"
    return adapter.request_device_sync()


def run_wgsl(device, cases: list[dict]) -> np.ndarray:
    import wgpu

    module = device.create_shader_module(code=wgsl_kernel(cases))
    pipeline = device.create_compute_pipeline(layout="auto", compute={"module": module, "entry_point": "main"})
    inp = device.create_buffer_with_data(data=args_array(cases).tobytes(), usage=wgpu.BufferUsage.STORAGE)
    out = device.create_buffer(size=4 * len(cases), usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    bind = device.create_bind_group(
        layout=pipeline.get_bind_group_layout(0),
        entries=[
            {"binding": 0, "resource": {"buffer": inp, "offset": 0, "size": inp.size}},
            {"binding": 1, "resource": {"buffer": out, "offset": 0, "size": out.size}},
        ],
    )
    encoder = device.create_command_encoder()
    cpass = encoder.begin_compute_pass()
    cpass.set_pipeline(pipeline)
    cpass.set_bind_group(0, bind)
    cpass.dispatch_workgroups(len(cases), 1, 1)
    cpass.end()
    device.queue.submit([encoder.finish()])
    return np.frombuffer(device.queue.read_buffer(out), dtype=np.float32).copy()


def test_table_on_lavapipe(device):
    cases = [c for c in CASES if c.get("wgsl")]
    checked = check(run_wgsl(device, cases), cases, "lavapipe", "wgsl")
    assert checked >= 45, checked


# --- GLSL 330 core on llvmpipe --------------------------------------------------------------------

def glsl_vertex(cases: list[dict]) -> str:
    funcs = "\n".join(f"float case{i}(float a, float b, float c) {{ return {c['glsl']}; }}" for i, c in enumerate(cases))
    arms = "\n".join(f"        case {i}: return case{i}(a, b, c);" for i in range(len(cases)))
    return f"""#version 330 core
{funcs}

float dispatch(int i, float a, float b, float c) {{
    switch (i) {{
{arms}
        default: return 0.0;
    }}
}}

in vec3 args;
out float o_result;
void main() {{
    o_result = dispatch(gl_VertexID, args.x, args.y, args.z);
}}
"""


@pytest.fixture(scope="module")
def gl():
    import moderngl

    ctx = moderngl.create_standalone_context(backend="egl", require=330)
    assert "llvmpipe" in ctx.info["GL_RENDERER"].lower(), ctx.info["GL_RENDERER"]
    # Transform feedback draws need a complete framebuffer bound, even with no fragments.
    fbo = ctx.simple_framebuffer((1, 1))
    fbo.use()
    yield ctx
    fbo.release()
    ctx.release()


def run_glsl(ctx, cases: list[dict]) -> np.ndarray:
    prog = ctx.program(vertex_shader=glsl_vertex(cases), varyings=["o_result"])
    vbo = ctx.buffer(args_array(cases).tobytes())
    vao = ctx.vertex_array(prog, [(vbo, "3f", "args")])
    out = ctx.buffer(reserve=4 * len(cases))
    vao.transform(out, vertices=len(cases))
    assert ctx.error == "GL_NO_ERROR", ctx.error
    return np.frombuffer(out.read(), dtype=np.float32).copy()


def test_table_on_llvmpipe(gl):
    cases = [c for c in CASES if c.get("glsl")]
    checked = check(run_glsl(gl, cases), cases, "llvmpipe", "glsl")
    assert checked >= 40, checked


def test_table_is_well_formed():
    # Every divergence from the evaluator is explained, and every value parses.
    names = [c["name"] for c in CASES]
    assert len(names) == len(set(names)), "duplicate case names"
    for c in CASES:
        assert c.get("wgsl") or c.get("glsl"), c["name"]
        assert len(c["args"]) == 3, c["name"]
        for driver in ("lavapipe", "llvmpipe"):
            if driver in c:
                assert c.get("why"), f"{c['name']}: a {driver} divergence needs a 'why'"
                if c[driver] != "any":
                    assert not same(table_value(c[driver]), table_value(c["expect"])), f"{c['name']}: {driver} equals expect"
        table_value(c["expect"])
