//! Ray-traced references, calibration and the preview: AO against closed forms,
//! calibration targets on bundled meshes, the baked values agreeing with the parameters,
//! only the called-for effects computed, neutral parameters giving the standard image, and
//! byte-identical outputs across runs and thread counts.

mod common;

use common::*;
use curvbake::lighting::ao::ambient_occlusion;
use curvbake::lighting::calibrate::{self, CalibrateOptions};
use curvbake::lighting::inscatter::{direct_light, gain, inscattering};
use curvbake::lighting::rig::{LightSet, Rig};
use curvbake::lighting::{curvature_options, model_curvature, RayOptions, Surface};
use curvbake::mesh::shapes::{icosphere, uv_sphere};
use curvbake::mesh::TriMesh;
use curvbake::preview::{self, EffectsSource, PreviewOptions};
use curvbake::shading::effects::{Effect, EffectSet, Effects};
use serde_json::{json, Value};

fn rays(n: usize, ao_distance: f64) -> RayOptions {
    RayOptions {
        rays: n,
        ao_distance,
        ..RayOptions::default()
    }
}

/// The lower half of a unit UV sphere, wound so that its normals point to the centre: a
/// bowl seen from inside. Bounding box [-1, 1]^2 x [-1, 0], diagonal 3. Vertex 0 is the
/// bottom (0, 0, -1) with normal +z.
fn bowl(n: u32) -> TriMesh {
    let s = uv_sphere(n, n, 1.0);
    let p = &s.mesh.positions;
    let bottom = p.iter().position(|q| q[2] <= -1.0 + 1e-12).unwrap();
    let mut keep: Vec<usize> = vec![bottom];
    keep.extend((0..p.len()).filter(|&i| i != bottom && p[i][2] <= 1e-9));
    let mut map = vec![u32::MAX; p.len()];
    for (k, &i) in keep.iter().enumerate() {
        map[i] = k as u32;
    }
    let tris = s
        .mesh
        .triangles
        .iter()
        .filter(|t| t.iter().all(|&v| map[v as usize] != u32::MAX))
        .map(|t| [map[t[0] as usize], map[t[2] as usize], map[t[1] as usize]])
        .collect();
    TriMesh::new(keep.iter().map(|&i| p[i]).collect(), tris)
}

#[test]
fn ao_matches_closed_forms_sphere_bowl_and_distance() {
    // Convex: no ray leaving the outside can come back. Exactly 1 everywhere.
    let s = Surface::new(icosphere(3, 1.0).mesh).unwrap();
    let ao = ambient_occlusion(&s, &rays(64, 0.05), &[]);
    assert!(ao.iter().all(|&a| a == 1.0));

    // Bowl bottom: the rim is seen 45 degrees off the normal; rays inside that cone escape,
    // every other ray hits the bowl within a chord 2 cos(theta) <= sqrt 2. Cosine-weighted
    // open fraction: sin^2(45) = 0.5 (AO distance 3, beyond every chord) and, with an AO
    // distance of 1 (a third of the diagonal), hits beyond 1 also count as open:
    // 2 cos(theta) > 1 for theta < 60 degrees, open = sin^2(60) = 0.75.
    // Monte-Carlo tolerance: 1024 stratified rays, one standard deviation < 0.5 / 32 =
    // 0.016 unstratified; bound 0.03 (the 96-gon rim adds < 0.002).
    let b = Surface::new(bowl(96)).unwrap();
    assert_eq!(b.orientation, 1.0, "an open bowl keeps its winding");
    assert!((b.normals[0][2] - 1.0).abs() < 1e-9, "{:?}", b.normals[0]);
    let mask: Vec<bool> = (0..b.vertex_count()).map(|v| v == 0).collect();
    let far = ambient_occlusion(&b, &rays(1024, 1.0), &mask);
    assert!((far[0] - 0.5).abs() < 0.03, "{}", far[0]);
    let near = ambient_occlusion(&b, &rays(1024, 1.0 / 3.0), &mask);
    assert!((near[0] - 0.75).abs() < 0.03, "{}", near[0]);
    // Vertices outside the mask are left open.
    assert_eq!(far[1], 1.0);

    // The inscattering pass gives the same AO from the same rays, and a gain > 1 in the bowl
    // (the bottom sees the lit walls) and exactly 1 on the convex sphere.
    let lights = LightSet::unit(curvbake::lighting::sampling::light_directions());
    let d = direct_light(&b, &lights);
    let ins = inscattering(&b, &rays(1024, 1.0), &mask, &d, true, true);
    assert_eq!(ins.ao[0], far[0]);
    let (g, w) = gain(&ins.moments);
    assert!(g[0] > 1.05 && w[0] > 0.0, "{}", g[0]);
    let ds = direct_light(&s, &lights);
    let si = inscattering(&s, &rays(32, 0.05), &[], &ds, false, true);
    assert!(si.indirect.iter().all(|&e| e == 0.0));
}

#[test]
fn inside_out_meshes_are_traced_from_outside_and_get_scale_minus_one() {
    let mut m = icosphere(2, 1.0).mesh;
    m.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    let s = Surface::new(m).unwrap();
    assert_eq!(s.orientation, -1.0);
    let ao = ambient_occlusion(&s, &rays(32, 0.05), &[]);
    assert!(ao.iter().all(|&a| a == 1.0), "rays must leave the outside");
}

fn calibrate_file(path: &str, effects: &str, o: &CalibrateOptions) -> calibrate::Outcome {
    let doc = curvbake::load::load_input(&root(path), false).unwrap();
    let req = calibrate::requests(&doc.json, &[], Effects::from_list(effects).unwrap()).unwrap();
    calibrate::calibrate(&doc, &req, o).unwrap()
}

#[test]
fn calibrated_ambient_beats_the_best_constant_on_bundled_meshes() {
    // 128 rays per vertex, the default. Measured: spot 0.68x, fandisk 0.63x, cow 0.96x.
    for (mesh, bound) in [("spot", 0.8), ("fandisk", 0.8), ("cow", 1.0)] {
        let out = calibrate_file(
            &format!("fixtures/real-meshes/{mesh}.obj"),
            "ambient-attenuation",
            &CalibrateOptions::default(),
        );
        let m = &out.materials[0];
        let a = m.ambient.unwrap();
        assert!(a.rms <= a.constant_rms, "{mesh}: {a:?}");
        assert!(
            a.rms <= bound * a.constant_rms,
            "{mesh}: {:.3}x",
            a.rms / a.constant_rms
        );
        // Only the effect called for: no inscattering, no shadow rays, no diffuse_gain key.
        assert_eq!(out.shadow_rays, 0);
        assert!(m.gain.is_none() && m.effects.diffuse_gain.is_none());
        let j = m.to_json();
        assert!(j.get("diffuse_gain").is_none() && j["calibration"].get("diffuse_gain").is_none());
        assert_eq!(j["calibration"]["rays_per_vertex"], json!(128));
        assert!(j["calibration"]["ambient_scale"].as_f64().unwrap() > 0.5);
        assert_eq!(j["scale"], json!(1.0));
        // The record is accepted as a material's effects (scale and calibration beside them).
        assert_eq!(Effects::from_json(&j).unwrap(), m.effects);
    }
}

#[test]
fn bake_auto_writes_the_curvature_the_parameters_were_fitted_on() {
    let dir = temp_dir("lighting-auto");
    let out = dir.join("spot.glb");
    let prof = dir.join("spot.json");
    let spot = root("fixtures/real-meshes/spot.obj");
    let run = |args: &[&str]| {
        let o = curvbake(args, &[]);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    };
    run(&[
        "bake",
        spot.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--effects",
        "auto",
        "-q",
    ]);
    run(&[
        "calibrate",
        spot.to_str().unwrap(),
        "-o",
        prof.to_str().unwrap(),
        "-q",
    ]);
    let profile: Value = serde_json::from_slice(&std::fs::read(&prof).unwrap()).unwrap();
    let lighting = &profile["materials"]["default"];
    let r = lighting["calibration"]["curvature_radius"]
        .as_f64()
        .unwrap();

    let doc = curvbake::load::load_input(&out, false).unwrap();
    assert_eq!(
        doc.json["materials"][0]["extras"]["curvature_lighting"], *lighting,
        "auto = calibrate"
    );
    let acc = doc.json["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"]
        .as_u64()
        .unwrap();
    let baked = curvbake::gltf::accessor::decode(&doc, acc as usize)
        .unwrap()
        .values;
    // The same welded surface and options: C = -H * scale (scale 1) to f32 rounding.
    let src = curvbake::lighting::source::mesh_sources(
        &curvbake::load::load_input(&spot, false).unwrap(),
        0.0,
    )
    .unwrap();
    let c = model_curvature(&src[0].welded.mesh, &curvature_options(r)).unwrap();
    assert_eq!(lighting["scale"], json!(1.0));
    for (i, &w) in src[0].welded.remap.iter().enumerate() {
        let expect = c[w as usize];
        assert!(
            (-baked[i] - expect).abs() <= 1e-6 * expect.abs().max(1.0),
            "vertex {i}"
        );
    }
    // A flag that would change the curvature is refused with the reason.
    let o = curvbake(
        &[
            "bake",
            spot.to_str().unwrap(),
            "-o",
            dir.join("x.glb").to_str().unwrap(),
            "--profile",
            prof.to_str().unwrap(),
            "--rings",
            "3",
        ],
        &[],
    );
    assert!(
        !o.status.success() && stderr(&o).contains("--rings conflicts with calibrated lighting")
    );
    assert!(!dir.join("x.glb").exists());
}

fn preview_options(effects: EffectsSource) -> PreviewOptions {
    PreviewOptions {
        mesh: 0,
        size: 48,
        azimuth: 30.0,
        elevation: 20.0,
        light: None,
        effects,
        rays: rays(16, 0.05),
        weld_tolerance: 0.0,
        rig: Rig::default(),
        views: 1,
    }
}

#[test]
fn neutral_parameters_give_the_standard_panel_pixel_for_pixel() {
    let mut doc =
        curvbake::load::load_input(&root("fixtures/real-meshes/spot.obj"), false).unwrap();
    let neutral = json!({"diffuse_gain": {"alpha": 0.0, "mu": -2.0, "sigma": 4.0},
                         "ambient_attenuation": {"lambda": 0.0, "gamma": 1.0}});
    let (fig, _) =
        preview::preview(&mut doc, &preview_options(EffectsSource::Profile(neutral))).unwrap();
    let panel = |p: usize| fig.panel_image(p);
    assert_eq!(panel(1), panel(2));
    assert!(fig.lit_pixels > 200);
    assert_eq!(fig.rms_standard, fig.rms_modulated);
    // With the defaults the panels differ.
    let mut doc =
        curvbake::load::load_input(&root("fixtures/real-meshes/spot.obj"), false).unwrap();
    let e = Effects::from_list("diffuse-gain,ambient-attenuation").unwrap();
    let (fig2, _) = preview::preview(&mut doc, &preview_options(EffectsSource::List(e))).unwrap();
    assert_ne!(fig2.panel_image(2), fig.panel_image(2));
}

#[test]
fn outputs_are_byte_identical_across_runs_and_thread_counts() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let o = CalibrateOptions {
                rays: rays(32, 0.05),
                ..CalibrateOptions::default()
            };
            let doc = curvbake::load::load_input(&root("fixtures/real-meshes/suzanne.obj"), false)
                .unwrap();
            let req = calibrate::requests(
                &doc.json,
                &[],
                Effects::from_list("diffuse-gain,ambient-attenuation").unwrap(),
            )
            .unwrap();
            let out = calibrate::calibrate(&doc, &req, &o).unwrap();
            let profile = serde_json::to_vec(&calibrate::profile_json(&out, &doc.json)).unwrap();
            let mut doc =
                curvbake::load::load_input(&root("fixtures/real-meshes/suzanne.obj"), false)
                    .unwrap();
            let (fig, _) =
                preview::preview(&mut doc, &preview_options(EffectsSource::Auto)).unwrap();
            (profile, fig.image.png().unwrap())
        })
    };
    let a = run(1);
    assert_eq!(a, run(2));
    assert_eq!(a, run(2));
    assert_eq!(&a.1[1..4], b"PNG");
}

#[test]
fn calibration_turns_on_only_the_effects_that_bring_the_image_closer() {
    // Both effects requested; the shading check (image error under ambient + one light at a
    // time, lit pairs) decides which are written. Measured: spot, fandisk and suzanne keep
    // only the diffuse gain (ambient attenuation alone makes their lit pixels worse: the
    // bounce fills the concavities AO darkens).
    for mesh in ["spot", "fandisk", "suzanne"] {
        let out = calibrate_file(
            &format!("fixtures/real-meshes/{mesh}.obj"),
            "diffuse-gain,ambient-attenuation",
            &CalibrateOptions::default(),
        );
        let m = &out.materials[0];
        let c = m.check.expect("the gain was requested: a shading check");
        let on = m.effects.set();
        assert_eq!(on, c.choose(EffectSet::ALL), "{mesh}: {c:?}");
        let chosen = c.rms(on);
        assert!(chosen <= c.standard, "{mesh}: {c:?}");
        assert!(
            [c.ambient, c.gain, c.both].iter().all(|&x| chosen <= x),
            "{mesh}: {c:?}"
        );
        // Both fits are reported whatever is turned on; the effects written are the ones on,
        // and a dropped one says so with its fitted parameters.
        assert!(m.fitted.ambient_attenuation.is_some() && m.fitted.diffuse_gain.is_some());
        let j = m.to_json();
        let check = &j["calibration"]["shading_check"];
        for effect in [Effect::AmbientAttenuation, Effect::DiffuseGain] {
            let (key, is_on) = (effect.key(), on.contains(effect));
            assert_eq!(j.get(key).is_some(), is_on, "{mesh} {key}");
            assert!(j["calibration"][key]["rms"].as_f64().is_some());
            let off = &check[format!("{key}_off")];
            assert_eq!(off.is_object(), !is_on, "{mesh} {key}: {check}");
            if !is_on {
                assert!(off["reason"].as_str().unwrap().contains("not turned on"));
                assert!(off["parameters"].is_object());
                if key == "ambient_attenuation" {
                    assert!(off["parameters"]["ambient_scale"].as_f64().unwrap() > 0.5);
                }
            }
        }
        let ambient_on = on.contains(Effect::AmbientAttenuation);
        assert_eq!(j["calibration"].get("ambient_scale").is_some(), ambient_on);
        // What is written keeps the ambient fit's guarantee against AO (k is the AO fit's).
        let a = &j["calibration"]["ambient_attenuation"];
        if let Some(w) = a["rms_as_written"].as_f64() {
            assert!(w <= a["constant_rms"].as_f64().unwrap(), "{mesh}: {a}");
        }
        assert_eq!(Effects::from_json(&j).unwrap(), m.effects);
    }
}

#[test]
fn a_calibration_with_every_effect_off_previews_as_the_standard_against_the_full_reference() {
    // A record the shading check left without effects: only `scale` and `calibration`.
    let out = calibrate_file(
        "fixtures/real-meshes/spot.obj",
        "diffuse-gain,ambient-attenuation",
        &CalibrateOptions {
            rays: rays(16, 0.05),
            ..CalibrateOptions::default()
        },
    );
    let mut lighting = out.materials[0].to_json();
    lighting.as_object_mut().unwrap().remove("diffuse_gain");
    lighting
        .as_object_mut()
        .unwrap()
        .remove("ambient_attenuation");
    assert!(Effects::from_json(&lighting).unwrap().is_empty());
    let mut doc =
        curvbake::load::load_input(&root("fixtures/real-meshes/spot.obj"), false).unwrap();
    curvbake::gltf::materials::set_lighting(&mut doc.json, 0, lighting.clone()).unwrap();
    // From the file: not re-calibrated (the material is left as it is).
    let (fig, _) = preview::preview(&mut doc, &preview_options(EffectsSource::File)).unwrap();
    assert_eq!(
        doc.json["materials"][0]["extras"]["curvature_lighting"],
        lighting
    );
    let panel = |fig: &preview::Figure, p: usize| fig.panel_image(p);
    // Modulated = standard; the reference still has the AO and the bounce the calibration
    // measured: without those measurements in the record it would be direct light only.
    assert!(panel(&fig, 1) == panel(&fig, 2));
    assert_eq!(fig.rms_standard, fig.rms_modulated);
    let mut unmeasured = lighting.clone();
    for key in ["ambient_attenuation", "diffuse_gain"] {
        unmeasured["calibration"]
            .as_object_mut()
            .unwrap()
            .remove(key);
    }
    curvbake::gltf::materials::set_lighting(&mut doc.json, 0, unmeasured).unwrap();
    let (direct_only, _) =
        preview::preview(&mut doc, &preview_options(EffectsSource::File)).unwrap();
    assert!(panel(&direct_only, 3) != panel(&fig, 3));
    // Lit pixels of a direct-only reference are the standard image exactly.
    assert_eq!(direct_only.rms_standard, 0.0);
    assert!(fig.rms_standard > 0.0);
}

#[test]
fn preview_traces_only_the_vertices_in_view_and_renders_the_same_pixels() {
    use curvbake::preview::camera::Camera;
    use curvbake::preview::render::{self, Inputs, MaterialShading};
    let doc = curvbake::load::load_input(&root("fixtures/real-meshes/spot.obj"), false).unwrap();
    let src = curvbake::lighting::source::mesh_sources(&doc, 0.0).unwrap();
    let s = Surface::new(src[0].welded.mesh.clone()).unwrap();
    let cam = Camera::frame(&s.positions, 30.0, 20.0);
    let size = 64;
    let seen = render::visible_vertices(&s, &cam, size);
    let n_seen = seen.iter().filter(|&&x| x).count();
    // A closed mesh: the far side is not in view.
    assert!(
        n_seen > 100 && n_seen < s.vertex_count() * 3 / 4,
        "{n_seen}"
    );
    let o = rays(16, 0.05);
    let light = cam.view_to_world(curvbake::preview::DEFAULT_LIGHT_VIEW);
    let lights = LightSet::unit(vec![light]);
    let d = direct_light(&s, &lights);
    let all = inscattering(&s, &o, &[], &d, true, false);
    let part = inscattering(&s, &o, &seen, &d, true, false);
    let inputs = curvbake::curvature::Inputs::default();
    let h = curvbake::curvature::estimate(&s.mesh, &curvature_options(0.02), inputs)
        .unwrap()
        .curvature
        .mean;
    let e = Effects::from_list("diffuse-gain,ambient-attenuation").unwrap();
    let m = [MaterialShading {
        base: [0.8, 0.8, 0.8],
        effects: e,
        reference: EffectSet::ALL,
        k: 1.0,
        field: 0,
        scale: 1.0,
    }];
    let tri = vec![0usize; s.triangles.len()];
    let fields = [h];
    let fig = |ins: &curvbake::lighting::inscatter::Inscattering| {
        render::render(
            &Inputs {
                surface: &s,
                triangle_material: &tri,
                materials: &m,
                fields: &fields,
                ao: &ins.ao,
                indirect: &ins.indirect,
                rig: Rig::SunSky,
                lights: &lights,
            },
            &cam,
            size,
        )
    };
    let (a, b) = (fig(&all), fig(&part));
    let sc = render::scales(std::slice::from_ref(&a), &m);
    assert!(a.paint(&sc) == b.paint(&sc) && a.rms() == b.rms());
    // The masked pass really skipped the rest: AO 1 and no bounce outside the view.
    assert!((0..s.vertex_count())
        .filter(|&v| !seen[v])
        .all(|v| part.ao[v] == 1.0 && part.indirect[v] == 0.0));
}

#[test]
fn the_sky_reference_is_visibility_plus_its_bounce() {
    use curvbake::lighting::inscatter::sky_with_bounce;
    // Albedo 0: exactly the AO (the same directions; a hit within the AO distance blocks).
    let b = Surface::new(bowl(48)).unwrap();
    let o = rays(256, 1.0 / 3.0);
    let ao = ambient_occlusion(&b, &o, &[]);
    let black = RayOptions { albedo: 0.0, ..o };
    assert_eq!(sky_with_bounce(&b, &black, &[], &ao), ao);
    // The bowl's walls are lit by the sky and light its bottom: more than AO, never above 1.
    // Bottom: AO 0.75 (closed form above); the walls it sees within the distance have AO of
    // at least 0.5, so the bounce adds at least 0.8 * 0.5 * 0.25 = 0.1 (0.03 MC tolerance).
    let sky = sky_with_bounce(&b, &o, &[], &ao);
    assert!(sky.iter().zip(&ao).all(|(s, a)| s >= a && *s <= 1.0));
    assert!(sky[0] - ao[0] > 0.1 - 0.03, "{} {}", sky[0], ao[0]);
    // Convex: nothing to bounce off.
    let s = Surface::new(icosphere(2, 1.0).mesh).unwrap();
    let ao = ambient_occlusion(&s, &o, &[]);
    assert!(sky_with_bounce(&s, &o, &[], &ao).iter().all(|&x| x == 1.0));
}

#[test]
fn every_rig_calibrates_without_making_the_image_worse_and_says_so() {
    let doc = curvbake::load::load_input(&root("fixtures/real-meshes/suzanne.obj"), false).unwrap();
    for rig in Rig::ALL {
        let o = CalibrateOptions {
            rays: rays(32, 0.05),
            rig,
            ..CalibrateOptions::default()
        };
        let req = calibrate::requests(&doc.json, &[], calibrate::auto_effects(rig)).unwrap();
        let out = calibrate::calibrate(&doc, &req, &o).unwrap();
        let m = &out.materials[0];
        let c = m.check.expect("auto is always checked");
        assert!(c.rms(m.effects.set()) <= c.standard, "{rig}: {c:?}");
        // The diffuse gain needs a light; the ambient reference differs by rig.
        assert_eq!(m.fitted.diffuse_gain.is_some(), rig.has_lights(), "{rig}");
        let j = m.to_json();
        let cal = &j["calibration"];
        assert_eq!(cal.get("rig").is_some(), rig != Rig::SunSky, "{rig}");
        if rig != Rig::SunSky {
            assert_eq!(cal["rig"]["name"], json!(rig.to_string()));
        }
        let p = calibrate::profile_json(&out, &doc.json);
        assert_eq!(p.get("rig").is_some(), rig != Rig::SunSky, "{rig}");
        assert!(cal["shading_check"]["rig"]
            .as_str()
            .unwrap()
            .contains(&rig.ambient().to_string()));
    }
    // The gain under a rig without light is refused with the reason.
    let req =
        calibrate::requests(&doc.json, &[], Effects::from_list("diffuse-gain").unwrap()).unwrap();
    let o = CalibrateOptions {
        rig: Rig::Overcast,
        ..CalibrateOptions::default()
    };
    let e = calibrate::calibrate(&doc, &req, &o)
        .unwrap_err()
        .to_string();
    assert!(e.contains("overcast rig has no directional light"), "{e}");
}

#[test]
fn effects_on_an_asset_without_materials_go_on_an_added_material_that_validates() {
    let dir = temp_dir("lighting-no-material");
    let input = root("fixtures/generated/welded_sphere.glb");
    let before = std::fs::read(&input).unwrap();
    let out = dir.join("sphere.glb");
    let prof = dir.join("sphere.json");
    let run = |args: &[&str]| {
        let o = curvbake(args, &[]);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    };
    let (i, o, p) = (
        input.to_str().unwrap(),
        out.to_str().unwrap(),
        prof.to_str().unwrap(),
    );
    run(&["bake", i, "-o", o, "--effects", "auto", "-q"]);
    run(&["calibrate", i, "-o", p, "-q"]);
    assert_eq!(
        std::fs::read(&input).unwrap(),
        before,
        "the input is unchanged"
    );
    let doc = curvbake::load::load_input(&out, false).unwrap();
    let mats = doc.json["materials"].as_array().unwrap();
    assert_eq!(mats.len(), 1);
    assert_eq!(mats[0]["name"], json!("curvbake default material"));
    assert!(mats[0]["extras"]["curvbake_added"].is_string());
    assert_eq!(doc.json["meshes"][0]["primitives"][0]["material"], json!(0));
    // The same material and parameters through the profile (keyed by the added name).
    let profile: Value = serde_json::from_slice(&std::fs::read(&prof).unwrap()).unwrap();
    assert_eq!(
        profile["materials"]["curvbake default material"],
        mats[0]["extras"]["curvature_lighting"]
    );
    let out2 = dir.join("sphere2.glb");
    run(&[
        "bake",
        i,
        "-o",
        out2.to_str().unwrap(),
        "--profile",
        p,
        "-q",
    ]);
    assert_eq!(std::fs::read(&out2).unwrap(), std::fs::read(&out).unwrap());
    // Default parameters too, and the preview renders it.
    let out3 = dir.join("sphere3.glb");
    run(&[
        "bake",
        i,
        "-o",
        out3.to_str().unwrap(),
        "--effects",
        "diffuse-gain",
        "-q",
    ]);
    run(&[
        "preview",
        i,
        "-o",
        dir.join("s.png").to_str().unwrap(),
        "--size",
        "32",
        "--rays",
        "8",
        "-q",
    ]);
    // Khronos glTF-Validator finds no error in the outputs that the input does not have.
    let node_dir = root("tests/node");
    if !node_dir.join("node_modules/gltf-validator").exists() {
        assert!(
            std::env::var("CURVBAKE_REQUIRE_ALL").as_deref() != Ok("1"),
            "tests/node/node_modules/gltf-validator is missing (CURVBAKE_REQUIRE_ALL=1)"
        );
        return;
    }
    let pairs: Vec<Value> = [&out, &out3]
        .iter()
        .map(|f| json!({"input": i, "output": f.to_str().unwrap()}))
        .collect();
    let list = dir.join("pairs.json");
    std::fs::write(&list, serde_json::to_vec(&pairs).unwrap()).unwrap();
    let v = std::process::Command::new("node")
        .arg(node_dir.join("validate-pairs.mjs"))
        .arg(&list)
        .current_dir(&node_dir)
        .output()
        .unwrap();
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stderr));
    let lines = String::from_utf8_lossy(&v.stdout).to_string();
    assert_eq!(lines.lines().count(), 2, "{lines}");
    for line in lines.lines() {
        let r: Value = serde_json::from_str(line).unwrap();
        assert_eq!(r["fresh"], json!([]), "{line}");
    }
}
