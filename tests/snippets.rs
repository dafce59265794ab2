//! The shipped WGSL/GLSL snippets and the emitter's subsets, run through the naga-IR reference
//! evaluator (their actual source, in f32 with GPU semantics) and compared with the f64 model.

use curvbake::shading::effects::{AmbientAttenuation, DiffuseGain, Effects};
use curvbake::shading::{model, scene, snippet, Language};
use shader_eval::{Program, Value};
use std::path::Path;

const LANGS: [Language; 2] = [Language::Wgsl, Language::Glsl];

/// 1e-5 relative, or 1e-6 absolute near 0 (the brief's tolerance).
fn close(got: f32, want: f64) -> bool {
    (got as f64 - want).abs() <= (1e-5 * want.abs()).max(1e-6)
}

fn both() -> Effects {
    Effects::from_list("diffuse-gain,ambient-attenuation").unwrap()
}

fn program(lang: Language, src: &str) -> Program {
    match lang {
        Language::Wgsl => Program::from_wgsl(src),
        Language::Glsl => Program::from_glsl(src),
    }
    .unwrap_or_else(|e| {
        panic!(
            "{} snippet does not parse/validate: {e}\n{src}",
            lang.name()
        )
    })
}

fn shipped(lang: Language) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("shader_snippets")
        .join(format!("curvature_lighting.{}", lang.extension()));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn f(x: f32) -> Value {
    Value::F32(x)
}

fn scalar(p: &Program, name: &str, args: &[f32]) -> f32 {
    let v = p
        .call(name, &args.iter().map(|&x| f(x)).collect::<Vec<_>>())
        .unwrap_or_else(|e| panic!("{name}{args:?}: {e}"));
    v.as_f32()
        .unwrap_or_else(|| panic!("{name} returned {v:?}"))
}

fn params(p: &Program, e: &Effects) -> Value {
    let mut fields = Vec::new();
    if let Some(g) = e.diffuse_gain {
        fields.push(("alpha", f(g.alpha as f32)));
        fields.push(("mu", f(g.mu as f32)));
        fields.push(("sigma", f(g.sigma as f32)));
    }
    if let Some(a) = e.ambient_attenuation {
        fields.push(("lambda", f(a.lambda as f32)));
        fields.push(("gamma", f(a.gamma as f32)));
    }
    p.make_struct("CurvLightingParams", &fields).unwrap()
}

fn v3(x: [f32; 3]) -> Value {
    Value::vec_f32(&x)
}

fn up(x: [f32; 3]) -> [f64; 3] {
    x.map(|c| c as f64)
}

/// Curvatures: a dense sweep of the useful range plus the extremes of f32.
fn c_values() -> Vec<f32> {
    let mut c: Vec<f32> = (-400..=400).map(|i| i as f32 * 0.05).collect();
    c.extend([
        -f32::MAX,
        -1e30,
        -1e10,
        -1e5,
        -123.456,
        1e5,
        1e10,
        1e30,
        f32::MAX,
        1e-30,
        -1e-30,
        1e-40,
        -0.0,
        2.5e-3,
    ]);
    c
}

#[test]
fn shipped_snippets_equal_the_emitter_output_with_both_effects() {
    for lang in LANGS {
        assert!(
            shipped(lang) == snippet::emit(lang, &both()),
            "shader_snippets/curvature_lighting.{ext} is out of date: regenerate it with \
             `curvbake shader --lang {ext} > shader_snippets/curvature_lighting.{ext}`",
            ext = lang.extension()
        );
    }
}

#[test]
fn each_subset_holds_exactly_its_functions_and_fields() {
    for lang in LANGS {
        for e in Effects::all_subsets() {
            let src = snippet::emit(lang, &e);
            let p = program(lang, &src);
            let g = e.diffuse_gain.is_some();
            let a = e.ambient_attenuation.is_some();
            let mut want = Vec::new();
            if g || a {
                want.push("curv_from_baked");
            }
            if g {
                want.push("curv_diffuse_gain");
            }
            if a {
                want.push("curv_ambient_attenuation");
            }
            want.push("curv_shade");
            // The evaluator appends an empty `main` to GLSL (naga's glsl-in needs an entry
            // point); it is not part of the snippet.
            let mut got: Vec<String> = p
                .function_names()
                .into_iter()
                .filter(|n| n != "main")
                .collect();
            got.sort();
            want.sort();
            assert_eq!(got, want, "{} {e:?}", lang.name());
            if g || a {
                // make_struct requires every field exactly once and refuses unknown ones, so
                // this succeeding means the struct holds exactly these fields.
                params(&p, &e);
                if !g {
                    assert!(p
                        .make_struct("CurvLightingParams", &[("alpha", f(0.0))])
                        .is_err());
                }
            }
            assert_every_parameter_is_used(&src, lang);
        }
    }
}

/// No unused parameter: every parameter name of every function appears in its body, and every
/// struct field is read as `p.<field>`.
fn assert_every_parameter_is_used(src: &str, lang: Language) {
    let code: String = src
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n");
    let is_word = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let words = |s: &str| -> Vec<String> {
        s.split(|c: char| !is_word(c))
            .filter(|w| !w.is_empty())
            .map(str::to_string)
            .collect()
    };
    let mut rest = code.as_str();
    let mut functions = 0;
    while let Some(open) = rest.find('(') {
        let line_start = rest[..open].rfind('\n').map_or(0, |i| i + 1);
        let head = &rest[line_start..open];
        let is_decl =
            head.starts_with("fn ") || head.starts_with("float ") || head.starts_with("vec3 ");
        let close = open + rest[open..].find(')').unwrap();
        if !is_decl
            || !rest[close..]
                .trim_start_matches([')', ' '])
                .starts_with(['{', '-'])
        {
            rest = &rest[close + 1..];
            continue;
        }
        let body_start = close + rest[close..].find('{').unwrap();
        let body_end = body_start + rest[body_start..].find("\n}").unwrap();
        let body = words(&rest[body_start..body_end]);
        for param in rest[open + 1..close].split(',') {
            let name = match lang {
                Language::Wgsl => param.split(':').next().unwrap().trim().to_string(),
                Language::Glsl => words(param).last().unwrap().clone(),
            };
            assert!(
                body.contains(&name),
                "parameter '{name}' unused in `{head}`\n{src}"
            );
        }
        functions += 1;
        rest = &rest[body_end..];
    }
    assert!(functions >= 1);
    if let Some(at) = code.find("struct CurvLightingParams") {
        let block = &code[at..at + code[at..].find('}').unwrap()];
        for line in block.lines().skip(1) {
            let field = match lang {
                Language::Wgsl => line.split(':').next().unwrap().trim(),
                Language::Glsl => line
                    .trim()
                    .trim_end_matches(';')
                    .rsplit(' ')
                    .next()
                    .unwrap(),
            };
            if !field.is_empty() {
                assert!(
                    code.contains(&format!("p.{field}")),
                    "field '{field}' unused\n{src}"
                );
            }
        }
    }
}

#[test]
fn diffuse_gain_matches_the_model_on_a_dense_grid_and_edges() {
    let alphas = [0.0f32, 0.5, 1.0, -0.9, 3.0];
    let mus = [-2.0f32, 0.0, 1.5, -1e30, f32::MAX];
    let sigmas = [4.0f32, 0.5, 1e-3, 1e-6, 1e-9, 0.0, -1.0, 1e6, f32::MAX];
    let mut checked = 0usize;
    for lang in LANGS {
        let p = program(lang, &shipped(lang));
        for &c in &c_values() {
            for &alpha in &alphas {
                for &mu in &mus {
                    for &sigma in &sigmas {
                        let got = scalar(&p, "curv_diffuse_gain", &[c, alpha, mu, sigma]);
                        let want =
                            model::diffuse_gain(c as f64, alpha as f64, mu as f64, sigma as f64);
                        assert!(
                            got.is_finite() && close(got, want),
                            "{}: G_D({c}, {alpha}, {mu}, {sigma}) = {got}, model {want}",
                            lang.name()
                        );
                        if alpha == 0.0 {
                            assert_eq!(got, 1.0);
                        }
                        checked += 1;
                    }
                }
            }
        }
    }
    assert_eq!(checked, 2 * c_values().len() * 5 * 5 * 9);
}

#[test]
fn ambient_attenuation_matches_the_model_on_a_dense_grid_and_edges() {
    let lambdas = [0.0f32, 0.1, 0.25, 1.0, 2.5, -0.3, 1e-20, 1e20, f32::MAX];
    let gammas = [1e-4f32, 1e-3, 0.25, 0.5, 1.0, 1.7, 3.0, 0.0, -1.0];
    for lang in LANGS {
        let p = program(lang, &shipped(lang));
        for &c in &c_values() {
            for &lambda in &lambdas {
                for &gamma in &gammas {
                    let got = scalar(&p, "curv_ambient_attenuation", &[c, lambda, gamma]);
                    let want = model::ambient_attenuation(c as f64, lambda as f64, gamma as f64);
                    assert!(
                        got.is_finite() && (0.0..=1.0).contains(&got) && close(got, want),
                        "{}: A_A({c}, {lambda}, {gamma}) = {got}, model {want}",
                        lang.name()
                    );
                }
            }
        }
        // The edges exactly: lambda*C <= 0 -> 1, lambda*C >= 1 -> 0 (pow of a negative base
        // would be NaN on a GPU), fractional gamma in between.
        assert_eq!(
            scalar(&p, "curv_ambient_attenuation", &[-4.0, 0.25, 0.5]),
            1.0
        );
        assert_eq!(
            scalar(&p, "curv_ambient_attenuation", &[0.0, 0.25, 0.5]),
            1.0
        );
        assert_eq!(
            scalar(&p, "curv_ambient_attenuation", &[4.0, 0.25, 0.5]),
            0.0
        );
        assert_eq!(
            scalar(&p, "curv_ambient_attenuation", &[40.0, 0.25, 0.7]),
            0.0
        );
        let mid = scalar(&p, "curv_ambient_attenuation", &[2.0, 0.25, 0.75]);
        assert!(close(mid, 1.0 - 0.5f64.powf(1.5)), "{mid}");
    }
}

#[test]
fn curv_from_baked_matches_the_model() {
    let hs = [
        0.0f32,
        1.0,
        -2.5,
        0.37,
        1e-20,
        -1e10,
        1e30,
        f32::MAX,
        -f32::MAX,
    ];
    let scales = [1.0f32, 0.5, 3.4641016, 1e-10, 1e20, f32::MAX, 0.0, -1.0];
    for lang in LANGS {
        let p = program(lang, &shipped(lang));
        for &h in &hs {
            for &s in &scales {
                let got = scalar(&p, "curv_from_baked", &[h, s]);
                let want = model::curv_from_baked(h as f64, s as f64);
                assert!(
                    got.is_finite() && close(got, want),
                    "{}: from_baked({h}, {s}) = {got}, model {want}",
                    lang.name()
                );
            }
        }
        // Convex (H > 0) becomes C < 0: a unit sphere baked with scale 1 gives C = -1.
        assert_eq!(scalar(&p, "curv_from_baked", &[1.0, 1.0]), -1.0);
    }
}

/// (n, l, ambient, diffuse, specular).
type Light = ([f32; 3], [f32; 3], [f32; 3], [f32; 3], [f32; 3]);

/// A few lighting configurations: unit normals and lights, positive colour terms.
fn lights() -> Vec<Light> {
    let n = [0.0f32, 0.6, 0.8];
    vec![
        (
            n,
            [0.0, 0.6, 0.8],
            [0.1, 0.2, 0.3],
            [0.8, 0.7, 0.6],
            [0.05, 0.05, 0.05],
        ),
        (
            n,
            [0.48, 0.6, 0.64],
            [0.25, 0.25, 0.25],
            [1.0, 0.5, 0.25],
            [0.0, 0.1, 0.0],
        ),
        (
            n,
            [0.0, -0.6, -0.8],
            [0.3, 0.2, 0.1],
            [0.9, 0.9, 0.9],
            [0.2, 0.0, 0.0],
        ),
        (
            [1.0, 0.0, 0.0],
            [0.6, 0.8, 0.0],
            [0.0, 0.0, 0.0],
            [2.0, 3.0, 4.0],
            [0.5, 0.5, 0.5],
        ),
    ]
}

#[test]
fn shade_matches_the_model_for_every_subset() {
    let param_sets = [
        (0.5f32, -2.0f32, 4.0f32, 0.1f32, 1.0f32),
        (1.5, 0.5, 0.25, 0.3, 0.35),
        (-0.5, 3.0, 1e-7, 2.0, 2.5),
    ];
    for lang in LANGS {
        for subset in Effects::all_subsets() {
            let p = program(lang, &snippet::emit(lang, &subset));
            for &(alpha, mu, sigma, lambda, gamma) in &param_sets {
                let e = Effects {
                    diffuse_gain: subset.diffuse_gain.map(|_| DiffuseGain {
                        alpha: alpha as f64,
                        mu: mu as f64,
                        sigma: sigma as f64,
                    }),
                    ambient_attenuation: subset.ambient_attenuation.map(|_| AmbientAttenuation {
                        lambda: lambda as f64,
                        gamma: gamma as f64,
                    }),
                };
                for c in c_values().into_iter().step_by(7) {
                    for &(n, l, a, d, s) in &lights() {
                        let mut args = vec![v3(n), v3(l), v3(a), v3(d), v3(s)];
                        if !subset.is_empty() {
                            args.insert(0, f(c));
                            args.push(params(&p, &e));
                        }
                        let got = p.call("curv_shade", &args).unwrap().to_f32s().unwrap();
                        let want = model::shade(c as f64, up(n), up(l), up(a), up(d), up(s), &e);
                        for i in 0..3 {
                            assert!(
                                got[i].is_finite() && close(got[i], want[i]),
                                "{} {subset:?}: shade(c={c}) [{i}] = {}, model {}",
                                lang.name(),
                                got[i],
                                want[i]
                            );
                        }
                    }
                }
            }
        }
    }
}

/// f32 standard model in the snippets' operation order (dot summed x, y, z; no fusing).
fn standard_f32(n: [f32; 3], l: [f32; 3], a: [f32; 3], d: [f32; 3], s: [f32; 3]) -> [f32; 3] {
    let ndl = (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]).max(0.0);
    std::array::from_fn(|i| a[i] + d[i] * ndl + s[i])
}

#[test]
fn a_material_calling_for_no_effect_shades_exactly_as_the_standard_model() {
    for lang in LANGS {
        let none = program(lang, &snippet::emit(lang, &Effects::default()));
        let full = program(lang, &shipped(lang));
        let neutral = scene::params_for(&Effects::default(), &both());
        let neutral_struct = params(&full, &neutral);
        for c in c_values() {
            for &(n, l, a, d, s) in &lights() {
                let want = Value::vec_f32(&standard_f32(n, l, a, d, s));
                let std_args = [v3(n), v3(l), v3(a), v3(d), v3(s)];
                let got = none.call("curv_shade", &std_args).unwrap();
                assert!(got.bits_eq(&want), "{}: {got:?} vs {want:?}", lang.name());
                // The union snippet with neutral parameters (what `--scene` tells such a
                // material to use) is the standard model bit for bit too.
                let args = [
                    f(c),
                    v3(n),
                    v3(l),
                    v3(a),
                    v3(d),
                    v3(s),
                    neutral_struct.clone(),
                ];
                let got = full.call("curv_shade", &args).unwrap();
                assert!(
                    got.bits_eq(&want),
                    "{} c={c}: {got:?} vs {want:?}",
                    lang.name()
                );
                // And the f64 model: no effects is `standard`, bit for bit.
                let m = model::shade(
                    c as f64,
                    up(n),
                    up(l),
                    up(a),
                    up(d),
                    up(s),
                    &Effects::default(),
                );
                assert_eq!(m, model::standard(up(n), up(l), up(a), up(d), up(s)));
            }
        }
    }
}

#[test]
fn a_material_calling_for_a_subset_shades_as_that_subset_in_the_union_snippet() {
    // Union snippet + neutral values for the effects the material does not call for gives the
    // same bits as the snippet holding only the material's effects.
    for lang in LANGS {
        let full = program(lang, &shipped(lang));
        for subset in &Effects::all_subsets()[1..3] {
            let own = program(lang, &snippet::emit(lang, subset));
            let own_params = params(&own, subset);
            let union_params = params(&full, &scene::params_for(subset, &both()));
            for c in c_values().into_iter().step_by(3) {
                for &(n, l, a, d, s) in &lights() {
                    let mid = [v3(n), v3(l), v3(a), v3(d), v3(s)];
                    let mut x = vec![f(c)];
                    x.extend(mid.iter().cloned());
                    let mut y = x.clone();
                    x.push(own_params.clone());
                    y.push(union_params.clone());
                    let got_own = own.call("curv_shade", &x).unwrap();
                    let got_union = full.call("curv_shade", &y).unwrap();
                    assert!(
                        got_own.bits_eq(&got_union),
                        "{} {subset:?} c={c}",
                        lang.name()
                    );
                }
            }
        }
    }
}

#[test]
fn the_bevy_example_shader_is_valid_wgsl_against_the_snippet() {
    // examples/bevy/curvature_material.wgsl with Bevy's imports replaced: the shipped snippet for
    // `curvbake::lighting`, and stubs with Bevy 0.16's signatures for `bevy_pbr::mesh_functions`.
    // naga (the WGSL front end Bevy uses) must parse and validate the result, so the example
    // uses the snippet's real names, struct layout and argument types.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let material =
        std::fs::read_to_string(root.join("examples/bevy/curvature_material.wgsl")).unwrap();
    assert!(material.contains("#import curvbake::lighting::{"));
    let body: String = material
        .lines()
        .filter(|l| !l.starts_with("#import"))
        .map(|l| l.replace("#{MATERIAL_BIND_GROUP}", "2") + "\n")
        .collect();
    let stubs = "\
fn get_world_from_local(instance_index: u32) -> mat4x4<f32> { return mat4x4<f32>(); }
fn mesh_position_local_to_clip(world_from_local: mat4x4<f32>, vertex_position: vec4<f32>) -> vec4<f32> { return world_from_local * vertex_position; }
fn mesh_normal_local_to_world(vertex_normal: vec3<f32>, instance_index: u32) -> vec3<f32> { return vertex_normal; }
";
    let src = format!("{}\n{stubs}\n{body}", shipped(Language::Wgsl));
    let module =
        naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    assert_eq!(module.entry_points.len(), 2);
}
