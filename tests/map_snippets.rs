//! The map variant of the snippets (`curvbake shader --map`, shader_snippets/
//! curvature_lighting_map.*): the shipped files are the emitter's output; every subset parses
//! and validates (naga), compiles with glslangValidator (GLSL ES 3.00 and 330 core, fragment
//! stage, through a real `sampler2D`) and, through naga, in a WGSL fragment entry point with a
//! bound texture; `curv_map_decode` run by the reference evaluator equals the f64 model on
//! every code of both layouts and stays finite on hostile inputs; and a value encoded into a
//! map decodes through the snippet and the record's coefficients within the encoding's step.

use curvbake::shading::effects::Effects;
use curvbake::shading::snippet::{self, CurvatureSource};
use curvbake::shading::{model, Language};
use curvbake::texture::encode::{self, Channels, Depth};
use shader_eval::{Program, Value};
use std::path::Path;
use std::process::Command;

const LANGS: [Language; 2] = [Language::Wgsl, Language::Glsl];

fn program(lang: Language, src: &str) -> Program {
    match lang {
        Language::Wgsl => Program::from_wgsl(src),
        Language::Glsl => Program::from_glsl(src),
    }
    .unwrap_or_else(|e| panic!("{} map snippet rejected: {e}\n{src}", lang.name()))
}

fn map_snippet(lang: Language, e: &Effects) -> String {
    snippet::emit_from(lang, e, CurvatureSource::Map, &[])
}

fn non_empty_subsets() -> Vec<Effects> {
    Effects::all_subsets()
        .into_iter()
        .filter(|e| !e.is_empty())
        .collect()
}

/// The code lines (comments and blank lines dropped).
fn code(src: &str) -> Vec<&str> {
    src.lines()
        .filter(|l| !l.trim_start().starts_with("//") && !l.trim().is_empty())
        .collect()
}

/// `curv_map_decode(texel, k)` by the evaluator.
fn decode(p: &Program, texel: [f32; 4], k: [f32; 3]) -> f32 {
    let v = p
        .call(
            "curv_map_decode",
            &[Value::vec_f32(&texel), Value::vec_f32(&k)],
        )
        .unwrap_or_else(|e| panic!("curv_map_decode({texel:?}, {k:?}): {e}"));
    v.as_f32().expect("a scalar")
}

#[test]
fn shipped_map_snippets_equal_the_emitter_output() {
    let both = Effects::from_list("diffuse-gain,ambient-attenuation").unwrap();
    for lang in LANGS {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("shader_snippets")
            .join(format!("curvature_lighting_map.{}", lang.extension()));
        let shipped = std::fs::read_to_string(&path).unwrap();
        assert!(
            shipped == map_snippet(lang, &both),
            "{} is stale: regenerate with `curvbake shader --lang {} --map`",
            path.display(),
            lang.name().to_lowercase()
        );
    }
}

#[test]
fn the_map_variant_is_the_attribute_variant_plus_the_map_functions() {
    for lang in LANGS {
        for e in non_empty_subsets() {
            let map = map_snippet(lang, &e);
            let attr = snippet::emit(lang, &e);
            let (m, a) = (code(&map), code(&attr));
            // Every line of the attribute variant, in order, then only the two map functions.
            let mut it = m.iter();
            for line in &a {
                assert!(it.any(|l| l == line), "{lang:?} {e:?}: missing {line}");
            }
            let extra: Vec<&&str> = m.iter().filter(|l| !a.contains(l)).collect();
            assert!(extra.iter().all(|l| !l.contains("curv_shade")), "{extra:?}");
            assert!(map.contains("curv_map_decode(") && map.contains("curv_sample_map("));
            program(lang, &map);
        }
        // The standard model reads no curvature: its map variant is itself.
        let none = Effects::default();
        assert_eq!(map_snippet(lang, &none), snippet::emit(lang, &none));
    }
}

#[test]
fn curv_map_decode_equals_the_model_on_every_code() {
    for lang in LANGS {
        let p = program(lang, &map_snippet(lang, &Effects::all_subsets()[3]));
        for channels in [Channels::Signed, Channels::Dual] {
            for range in [1e-3, 0.37, 2.5, 40.0, 1e6] {
                let k = channels.coefficients(range);
                let k32 = k.map(|x| x as f32);
                for depth in [Depth::Eight, Depth::Sixteen] {
                    let max = depth.max_code() as u32;
                    // Every 8-bit code; every 97th 16-bit code plus the ends.
                    let stride = if max == 255 { 1 } else { 97 };
                    let codes = (0..=max).step_by(stride).chain([max]);
                    for c in codes {
                        let t = c as f32 / max as f32;
                        // Signed: grey (r = g = b); dual: the code in red, its mirror in green.
                        let texel = match channels {
                            Channels::Signed => [t, t, t, 1.0],
                            Channels::Dual => [t, 1.0 - t, 0.0, 1.0],
                        };
                        let got = decode(&p, texel, k32) as f64;
                        let want = model::map_decode(
                            [texel[0] as f64, texel[1] as f64],
                            k32.map(|x| x as f64),
                        );
                        let tol = 4.0 * f32::EPSILON as f64 * range;
                        assert!(
                            (got - want).abs() <= tol,
                            "{lang:?} {channels} r {range} code {c}: {got} vs {want}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn curv_map_decode_is_finite_on_hostile_inputs() {
    let hostile = [
        -f32::MAX,
        -1e30,
        -1.5,
        -0.0,
        0.0,
        0.5,
        1.0,
        2.0,
        1e30,
        f32::MAX,
    ];
    for lang in LANGS {
        let p = program(lang, &map_snippet(lang, &Effects::all_subsets()[1]));
        for &a in &hostile {
            for &b in &hostile {
                for &w in &hostile {
                    let texel = [a, b, 0.25, 1.0];
                    let k = [w, -w, b];
                    let got = decode(&p, texel, k);
                    assert!(got.is_finite(), "{lang:?} {texel:?} {k:?}: {got}");
                    let want = model::map_decode([a as f64, b as f64], k.map(|x| x as f64));
                    assert!(
                        (got as f64 - want).abs() <= 1e-6 * want.abs().max(1.0),
                        "{lang:?} {texel:?} {k:?}: {got} vs {want}"
                    );
                }
            }
        }
    }
}

#[test]
fn an_encoded_value_decodes_through_the_snippet_within_its_step() {
    let p = program(
        Language::Glsl,
        &map_snippet(Language::Glsl, &Effects::all_subsets()[2]),
    );
    for channels in [Channels::Signed, Channels::Dual] {
        for depth in [Depth::Eight, Depth::Sixteen] {
            let range = 3.0;
            let values: Vec<f64> = (-60..=60).map(|i| i as f64 * 0.05).collect();
            let e = encode::encode(&values, channels, depth, range);
            let n = match channels {
                Channels::Signed => 1,
                Channels::Dual => 3,
            };
            let step = encode::step(channels, depth, range);
            let k = channels.coefficients(range).map(|x| x as f32);
            for (i, &v) in values.iter().enumerate() {
                let c = &e.codes[i * n..(i + 1) * n];
                let t = |c: u16| c as f32 / depth.max_code() as f32;
                // A grey image read as one channel (g = 0) or as grey RGBA decodes the same.
                let texels = match channels {
                    Channels::Signed => vec![[t(c[0]), 0.0, 0.0, 1.0], [t(c[0]); 4]],
                    Channels::Dual => vec![[t(c[0]), t(c[1]), t(c[2]), 1.0]],
                };
                for texel in texels {
                    let got = decode(&p, texel, k) as f64;
                    assert!(
                        (got - v).abs() <= step + 1e-5 * range,
                        "{channels} {depth:?} {v}: {got} (step {step})"
                    );
                }
            }
        }
    }
}

/// Runs glslangValidator on `source` (file extension = stage); Err(output) when rejected.
fn glslang(source: &str, name: &str) -> Result<(), String> {
    let dir = std::env::temp_dir().join(format!("curvbake-map-glslang-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(name);
    std::fs::write(&file, source).unwrap();
    let out = Command::new("glslangValidator")
        .arg(&file)
        .output()
        .unwrap_or_else(|e| {
            panic!("glslangValidator could not be run ({e}); install Debian's glslang-tools")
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

/// A fragment `main` that samples the map through the snippet and shades with it.
const GLSL_MAIN: &str = "\
in vec2 v_uv;
in vec3 v_n;
out vec4 o_colour;
uniform sampler2D u_curv_map;
uniform vec3 u_k;
uniform float u_scale;
uniform vec3 u_light, u_ambient, u_diffuse, u_specular;
uniform CurvLightingParams u_params;
void main() {
    float h = curv_sample_map(u_curv_map, v_uv, u_k);
    float c = curv_from_baked(h, u_scale);
    o_colour = vec4(curv_shade(c, normalize(v_n), u_light, u_ambient, u_diffuse, u_specular, u_params), 1.0);
}
";

#[test]
fn every_glsl_map_snippet_compiles_with_a_sampler_in_es300_and_330_core() {
    let mut compiled = 0;
    for (i, e) in non_empty_subsets().iter().enumerate() {
        let src = map_snippet(Language::Glsl, e);
        for (version, preamble) in [
            ("es300", "#version 300 es\nprecision highp float;\n"),
            ("core330", "#version 330 core\n"),
        ] {
            let full = format!("{preamble}{src}\n{GLSL_MAIN}");
            if let Err(msg) = glslang(&full, &format!("map{i}-{version}.frag")) {
                panic!("{version} rejects the map snippet for {e:?}:\n{msg}\n{full}");
            }
            compiled += 1;
        }
    }
    assert_eq!(compiled, 3 * 2);
    // The harness is not a pass-through: a wrong sampler type is an error.
    let src = map_snippet(Language::Glsl, &non_empty_subsets()[0]);
    let broken = format!(
        "#version 300 es\nprecision highp float;\n{src}\n{}",
        GLSL_MAIN.replace("uniform sampler2D", "uniform samplerCube")
    );
    assert!(glslang(&broken, "broken.frag").is_err());
}

#[test]
fn every_wgsl_map_snippet_validates_in_a_fragment_entry_point() {
    let entry = "\
@group(0) @binding(0) var curv_tex: texture_2d<f32>;
@group(0) @binding(1) var curv_samp: sampler;
@group(0) @binding(2) var<uniform> k: vec3<f32>;
@fragment
fn fs(@location(0) uv: vec2<f32>, @location(1) n: vec3<f32>) -> @location(0) vec4<f32> {
    let h = curv_sample_map(curv_tex, curv_samp, uv, k);
    let c = curv_from_baked(h, 1.0);
    return vec4<f32>(vec3<f32>(c) * n, 1.0);
}
";
    for e in non_empty_subsets() {
        let src = format!("{}\n{entry}", map_snippet(Language::Wgsl, &e));
        let module = naga::front::wgsl::parse_str(&src)
            .unwrap_or_else(|err| panic!("{e:?}: {}\n{src}", err.emit_to_string(&src)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|err| panic!("{e:?}: {err:?}"));
    }
}

#[test]
fn map_without_an_effect_is_a_usage_error_and_scene_notes_name_the_map() {
    use curvbake::job::{shader_text, ShaderJob};
    let err = shader_text(&ShaderJob::MapSnippet {
        lang: Language::Wgsl,
        effects: Effects::default(),
    })
    .unwrap_err();
    assert_eq!(err.kind(), curvbake::ErrorKind::Usage);
    let json = serde_json::json!({"materials": [
        {"name": "plain"},
        {"extras": {"curvature_lighting": {"diffuse_gain": {"alpha": 0.5, "mu": 0.0, "sigma": 1.0},
         "curvature_map": {"texture": 3, "name": "curvature_map_1", "texCoord": 0,
                           "channels": "signed", "bits": 16, "coefficients": [2.0, 0.0, -1.0]}}}}
    ]});
    let notes = curvbake::texture::embed::map_notes(&json);
    assert_eq!(notes.len(), 2, "{notes:?}");
    assert!(
        notes[1].starts_with("material 1: texture 3") && notes[1].contains("k = [2.0,0.0,-1.0]"),
        "{notes:?}"
    );
}
