//! The GLSL snippets (shipped file and every effect subset) compile with Khronos'
//! glslangValidator as GLSL ES 3.00 (WebGL2, three.js) and as GLSL 330 core, in vertex and
//! fragment shaders that call every function. glslangValidator missing is a failure, not a skip
//! (install Debian's glslang-tools; scripts/setup.sh does).

use curvbake::shading::effects::Effects;
use curvbake::shading::{snippet, Language};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A `main` that calls every function the snippet for `e` holds, reading inputs the compiler
/// cannot fold away and writing the result.
fn main_for(e: &Effects, stage: &str) -> String {
    let (input, output, write) = match stage {
        "frag" => ("in", "out vec4 o_colour;", "o_colour = vec4(col, 1.0);"),
        _ => (
            "in",
            "out vec3 v_colour;",
            "v_colour = col; gl_Position = vec4(i_h);",
        ),
    };
    let mut m = format!(
        "{input} float i_h;\n{input} vec3 i_n;\n{output}\n\
         uniform vec3 u_light, u_ambient, u_diffuse, u_specular;\n"
    );
    if e.is_empty() {
        m.push_str(&format!(
            "void main() {{\n    vec3 col = curv_shade(normalize(i_n), u_light, u_ambient, u_diffuse, u_specular);\n    {write}\n}}\n"
        ));
        return m;
    }
    m.push_str("uniform CurvLightingParams u_params;\nuniform float u_scale;\n");
    m.push_str("void main() {\n    float c = curv_from_baked(i_h, u_scale);\n");
    m.push_str("    vec3 col = curv_shade(c, normalize(i_n), u_light, u_ambient, u_diffuse, u_specular, u_params);\n");
    if e.diffuse_gain.is_some() {
        m.push_str(
            "    col *= curv_diffuse_gain(c, u_params.alpha, u_params.mu, u_params.sigma);\n",
        );
    }
    if e.ambient_attenuation.is_some() {
        m.push_str("    col *= curv_ambient_attenuation(c, u_params.lambda, u_params.gamma);\n");
    }
    m.push_str(&format!("    {write}\n}}\n"));
    m
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("curvbake-glslang-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs glslangValidator on `source` as `stage`; Err(output) when it rejects it.
fn validate(source: &str, file: &Path) -> Result<(), String> {
    std::fs::write(file, source).unwrap();
    let out = Command::new("glslangValidator")
        .arg(file)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "glslangValidator could not be run ({e}); install Debian's glslang-tools \
             (scripts/setup.sh does) — this test does not skip"
            )
        });
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

/// Every (version, stage) combination the snippet must compile in, with its preamble.
const TARGETS: [(&str, &str, &str); 4] = [
    ("es300", "frag", "#version 300 es\nprecision highp float;\n"),
    ("es300", "vert", "#version 300 es\n"),
    ("core330", "frag", "#version 330 core\n"),
    ("core330", "vert", "#version 330 core\n"),
];

#[test]
fn every_glsl_snippet_compiles_as_es300_and_330_core() {
    let shipped = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("shader_snippets/curvature_lighting.glsl"),
    )
    .unwrap();
    let mut cases: Vec<(String, Effects)> = Effects::all_subsets()
        .iter()
        .map(|e| (snippet::emit(Language::Glsl, e), *e))
        .collect();
    cases.push((shipped, Effects::all_subsets()[3]));
    let mut compiled = 0;
    for (i, (src, e)) in cases.iter().enumerate() {
        for (version, stage, preamble) in TARGETS {
            let full = format!("{preamble}{src}\n{}", main_for(e, stage));
            let file = scratch(&format!("case{i}-{version}.{stage}"));
            if let Err(msg) = validate(&full, &file) {
                panic!("{version} {stage} rejects the snippet for {e:?}:\n{msg}\n{full}");
            }
            compiled += 1;
        }
    }
    assert_eq!(compiled, 5 * 4);
}

#[test]
fn the_harness_rejects_broken_glsl() {
    // Guards against a harness that passes everything: a type error must be reported.
    let src = snippet::emit(Language::Glsl, &Effects::all_subsets()[3]);
    let broken = src.replace("return 1.0 + alpha", "return vec2(1.0) + alpha");
    assert_ne!(broken, src);
    let full = format!(
        "#version 300 es\nprecision highp float;\n{broken}\n{}",
        main_for(&Effects::all_subsets()[3], "frag")
    );
    let err = validate(&full, &scratch("broken.frag")).expect_err("glslang accepted a type error");
    assert!(err.contains("ERROR"), "{err}");
    // ES fragment shaders have no default float precision: the snippet needs the includer's
    // `precision highp float;`, as its header says.
    let no_precision = format!(
        "#version 300 es\n{src}\n{}",
        main_for(&Effects::all_subsets()[3], "frag")
    );
    assert!(validate(&no_precision, &scratch("noprecision.frag")).is_err());
}
