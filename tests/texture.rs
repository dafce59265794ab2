//! `curvbake texture`: the map against the vertex values it rasterises (dense mesh, map at
//! matching resolution), both sides of UV seams, the glTF record and image, the errors.

mod common;

use common::*;
use curvbake::job::{self, BakeJob, BakeSettings, TextureJob, TextureSettings};
use curvbake::texture::{Channels, Depth, MapOptions, RangeChoice};
use serde_json::{json, Value};
use std::path::Path;

/// Torus grid steps around the major and minor circles.
const N: usize = 256;
const M: usize = 128;
/// Map size: about one texel per grid step along the major circle.
const SIZE: usize = 256;

/// A vertex's grid cell (i, j) and whether it lies on its chart's edge.
type GridVertex = (usize, usize, bool);

/// A torus (R = 1, r = 0.4) cut into 2 x 2 UV charts, each in its own quarter of the unit
/// square with a 0.06-wide gutter: every vertex on a chart edge is split by UV (same
/// position, one copy per chart). Returns the builder, the UV of each vertex and, per
/// vertex, its grid cell (i, j) and whether it lies on its chart's edge.
fn charted_torus() -> (Builder, Vec<[f64; 2]>, Vec<GridVertex>) {
    let mut pos = Vec::new();
    let mut uvs = Vec::new();
    let mut info = Vec::new();
    let mut tris = Vec::new();
    for (a, b) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
        let (i0, j0) = (a * N / 2, b * M / 2);
        let base = pos.len() as u32;
        let w = M / 2 + 1;
        for i in i0..=i0 + N / 2 {
            for j in j0..=j0 + M / 2 {
                // Angles from the wrapped indices, so copies of a position are bitwise equal.
                let t = (i % N) as f64 / N as f64 * std::f64::consts::TAU;
                let p = (j % M) as f64 / M as f64 * std::f64::consts::TAU;
                let rr = 1.0 + 0.4 * p.cos();
                pos.push([rr * t.cos(), rr * t.sin(), 0.4 * p.sin()]);
                let u = a as f64 * 0.5 + 0.03 + (i - i0) as f64 / (N / 2) as f64 * 0.44;
                let v = b as f64 * 0.5 + 0.03 + (j - j0) as f64 / (M / 2) as f64 * 0.44;
                uvs.push([u, v]);
                let edge = i == i0 || i == i0 + N / 2 || j == j0 || j == j0 + M / 2;
                info.push((i % N, j % M, edge));
            }
        }
        for di in 0..N / 2 {
            for dj in 0..M / 2 {
                let q = |x: usize, y: usize| base + (x * w + y) as u32;
                let (v00, v10, v01, v11) =
                    (q(di, dj), q(di + 1, dj), q(di, dj + 1), q(di + 1, dj + 1));
                tris.push([v00, v10, v11]);
                tris.push([v00, v11, v01]);
            }
        }
    }
    let mut b = Builder::new();
    let prim = b.tri_primitive(&pos, &tris);
    let uv = b.vec2(&uvs);
    let mut prim = prim;
    prim["attributes"]["TEXCOORD_0"] = json!(uv);
    b.mesh("torus", vec![prim]);
    (b, uvs, info)
}

/// The map as decoded values (row-major), from the PNG, with the record's rule.
fn decode_png(bytes: &[u8], record: &Value) -> (usize, Vec<f64>) {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes.to_vec()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    let size = info.width as usize;
    let bits = record["bits"].as_u64().unwrap();
    let range = record["range"].as_f64().unwrap();
    let channels = match info.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::Rgb => 3,
        c => panic!("colour type {c:?}"),
    };
    let max = ((1u32 << bits) - 1) as f64;
    let code = |k: usize| -> f64 {
        match bits {
            16 => u16::from_be_bytes([buf[2 * k], buf[2 * k + 1]]) as f64 / max,
            _ => buf[k] as f64 / max,
        }
    };
    let values = (0..size * size)
        .map(|t| match record["channels"].as_str().unwrap() {
            "signed" => {
                assert_eq!(channels, 1);
                (2.0 * code(t) - 1.0) * range
            }
            "concave-convex" => (code(3 * t + 1) - code(3 * t)) * range,
            c => panic!("channels {c}"),
        })
        .collect();
    (size, values)
}

/// Bilinear sample at UV (texel centres at (i + 0.5) / size), as a GPU's linear filter with
/// clamp-to-edge.
fn bilinear(map: &[f64], size: usize, uv: [f64; 2]) -> f64 {
    let x = (uv[0] * size as f64 - 0.5).clamp(0.0, (size - 1) as f64);
    let y = (uv[1] * size as f64 - 0.5).clamp(0.0, (size - 1) as f64);
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(size - 1), (y0 + 1).min(size - 1));
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let at = |x: usize, y: usize| map[y * size + x];
    (at(x0, y0) * (1.0 - fx) + at(x1, y0) * fx) * (1.0 - fy)
        + (at(x0, y1) * (1.0 - fx) + at(x1, y1) * fx) * fy
}

/// The map job's outputs: (record, decoded map), and the same asset's vertex bake values.
fn bake_both(dir: &Path, channels: Channels, depth: Depth) -> (Value, usize, Vec<f64>, Vec<f64>) {
    let (b, _, _) = charted_torus();
    let input = dir.join("torus.glb");
    std::fs::write(&input, b.glb()).unwrap();
    let out = dir.join("map.glb");
    let image = dir.join("map.png");
    let job = TextureJob {
        input: input.clone(),
        output: out.clone(),
        image: Some(image.clone()),
        settings: TextureSettings {
            map: MapOptions {
                size: SIZE,
                samples: 4,
                padding: None,
            },
            channels,
            depth,
            ..TextureSettings::default()
        },
    };
    let report = job::texture_file(&job).unwrap();
    assert_eq!(report.maps.len(), 1);
    let j = read_json_any(&out);
    let record = j["materials"][0]["extras"]["curvature_lighting"]["curvature_map"].clone();
    let png_bytes = std::fs::read(&image).unwrap();
    // The embedded image is the file's bytes, through texture -> image -> bufferView.
    let tex = &j["textures"][record["texture"].as_u64().unwrap() as usize];
    let img = &j["images"][tex["source"].as_u64().unwrap() as usize];
    assert_eq!(img["mimeType"], "image/png");
    let view = &j["bufferViews"][img["bufferView"].as_u64().unwrap() as usize];
    let bin = glb_bin(&out).unwrap();
    let off = view["byteOffset"].as_u64().unwrap() as usize;
    let len = view["byteLength"].as_u64().unwrap() as usize;
    assert_eq!(&bin[off..off + len], &png_bytes[..]);
    let (size, map) = decode_png(&png_bytes, &record);
    // The vertex values of the same settings, by the bake.
    let baked = dir.join("baked.glb");
    let bj = BakeJob {
        input,
        output: baked.clone(),
        report: None,
        settings: BakeSettings::default(),
    };
    job::bake_file(&bj, &mut |_, _| {}).unwrap();
    let bjson = read_json_any(&baked);
    let acc = bjson["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"]
        .as_u64()
        .unwrap();
    let values = read_f32_accessor(&bjson, &glb_bin(&baked).unwrap(), acc as usize)
        .into_iter()
        .map(f64::from)
        .collect();
    (record, size, map, values)
}

/// The largest error of the map sampled at the vertices' UVs, relative to max(|value|, the
/// encoding's step / 0.5 %), over vertices at least 2 texels from their chart's edge; and
/// the largest disagreement between the copies of each seam vertex, relative the same way.
fn errors(record: &Value, size: usize, map: &[f64], values: &[f64], step: f64) -> (f64, f64) {
    let (_, uvs, info) = charted_torus();
    let floor = step / 0.005;
    let mut interior = 0.0f64;
    let mut count = 0;
    let mut copies: std::collections::HashMap<(usize, usize), Vec<f64>> = Default::default();
    for (v, uv) in uvs.iter().enumerate() {
        let got = bilinear(map, size, *uv);
        let want = values[v];
        let (i, j, edge) = info[v];
        if edge {
            copies.entry((i, j)).or_default().push(got);
            continue;
        }
        // Chart edges lie on grid lines: 2 texels is 2 / (0.44 * SIZE) of a chart.
        let chart = |c: f64| (c % 0.5 - 0.03) / 0.44;
        let margin = 2.0 / (0.44 * size as f64);
        if [chart(uv[0]), chart(uv[1])]
            .iter()
            .any(|&c| c < margin || c > 1.0 - margin)
        {
            continue;
        }
        interior = interior.max((got - want).abs() / want.abs().max(floor));
        count += 1;
    }
    assert!(count > values.len() / 2, "{count} interior vertices");
    assert!(record["range"].as_f64().unwrap() > 0.0);
    let mut seam = 0.0f64;
    for side in copies.values().filter(|c| c.len() > 1) {
        let (lo, hi) = side
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        seam = seam.max((hi - lo) / hi.abs().max(floor));
    }
    (interior, seam)
}

#[test]
fn a_16_bit_map_equals_the_vertex_values_and_seams_agree() {
    let dir = temp_dir("texture-16");
    let (record, size, map, values) = bake_both(&dir, Channels::Signed, Depth::Sixteen);
    assert_eq!(size, SIZE);
    assert_eq!(
        (record["bits"].clone(), record["channels"].clone()),
        (json!(16), json!("signed"))
    );
    assert_eq!(record["range_from"], "robust");
    let step = record["range"].as_f64().unwrap() / 65535.0;
    let (interior, seam) = errors(&record, size, &map, &values, step);
    eprintln!("16-bit: interior {interior:.5}, seam {seam:.5} (relative)");
    assert!(interior <= 0.005, "interior error {interior}");
    assert!(seam <= 0.005, "seam disagreement {seam}");
}

#[test]
fn an_8_bit_concave_convex_map_is_within_its_step() {
    let dir = temp_dir("texture-8");
    let (record, size, map, values) = bake_both(&dir, Channels::Dual, Depth::Eight);
    assert_eq!(record["channels"], "concave-convex");
    let range = record["range"].as_f64().unwrap();
    // One 8-bit code (dual: half the signed step), plus the 16-bit bound for the filter.
    let step = 0.5 * range / 255.0;
    let (_, uvs, info) = charted_torus();
    let mut worst = 0.0f64;
    for (v, uv) in uvs.iter().enumerate() {
        if info[v].2 {
            continue;
        }
        let err = (bilinear(&map, size, *uv) - values[v]).abs();
        worst = worst.max(err - 0.005 * values[v].abs());
    }
    eprintln!("8-bit dual: worst excess {worst:.3e}, step {step:.3e}");
    assert!(worst <= step, "{worst} > step {step}");
}

#[test]
fn a_fixed_range_is_recorded_and_clips() {
    let dir = temp_dir("texture-range");
    let (b, _, _) = charted_torus();
    let input = dir.join("torus.glb");
    std::fs::write(&input, b.glb()).unwrap();
    let out = dir.join("map.gltf");
    let o = curvbake(
        &[
            "texture",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--size",
            "64",
            "--range",
            "1e-3",
            "--bits",
            "8",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("range 0.001 (fixed)"), "{stdout}");
    let j = read_json_any(&out);
    let r = &j["materials"][0]["extras"]["curvature_lighting"]["curvature_map"];
    assert_eq!(
        (r["range"].clone(), r["range_from"].clone()),
        (json!(0.001), json!("fixed"))
    );
    assert!(j["images"][0]["bufferView"].is_u64());
    assert_eq!(j["textures"][0]["sampler"], json!(0));
}

#[test]
fn an_asset_without_uvs_is_refused_in_one_line_and_nothing_is_written() {
    let dir = temp_dir("texture-no-uv");
    let mut b = Builder::new();
    let (p, t) = uv_sphere(1.0, 8, 16, false);
    let prim = b.tri_primitive(&p, &t);
    b.mesh("ball", vec![prim]);
    let input = dir.join("ball.glb");
    std::fs::write(&input, b.glb()).unwrap();
    let out = dir.join("out.glb");
    let o = curvbake(
        &[
            "texture",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert!(!o.status.success());
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("ball.glb") && err.contains("TEXCOORD_0") && err.contains("unwrap"),
        "{err}"
    );
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "only the input remains"
    );
}

#[test]
fn usage_errors_come_before_any_file_is_read() {
    for (flag, value, needle) in [
        ("--samples", "9", "--samples"),
        ("--size", "0", "--size"),
        ("--bits", "12", "--bits"),
        ("--range", "-2", "--range"),
    ] {
        let arg = format!("{flag}={value}");
        let o = curvbake(
            &[
                "texture",
                "/nonexistent/in.glb",
                "-o",
                "/nonexistent/out.glb",
                &arg,
            ],
            &[],
        );
        assert!(!o.status.success());
        let err = stderr(&o);
        assert!(
            err.contains(needle) && !err.contains("nonexistent"),
            "{flag}: {err}"
        );
    }
}

#[test]
fn overlapping_and_mirrored_uvs_are_counted() {
    // The torus with every chart's UVs mirrored onto chart (0, 0): three quarters overlap.
    let (mut b, mut uvs, _) = charted_torus();
    for uv in &mut uvs {
        let (fu, fv) = (uv[0] % 0.5, uv[1] % 0.5);
        let mirrored = uv[0] >= 0.5;
        *uv = [if mirrored { 0.5 - fu } else { fu }, fv];
    }
    let acc = b.vec2(&uvs);
    b.json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(acc);
    let dir = temp_dir("texture-overlap");
    let input = dir.join("t.glb");
    std::fs::write(&input, b.glb()).unwrap();
    let out = dir.join("o.glb");
    let job = TextureJob {
        input,
        output: out,
        image: None,
        settings: TextureSettings {
            map: MapOptions {
                size: 128,
                samples: 2,
                padding: Some(2),
            },
            range: RangeChoice::Robust,
            ..TextureSettings::default()
        },
    };
    let r = job::texture_file(&job).unwrap();
    let c = &r.maps[0].counts;
    assert_eq!(
        c.raster.mirrored_triangles,
        N * M,
        "half the triangles wind the other way"
    );
    // Chart (0, 0)'s interior is covered three more times: most of its texels overlap.
    let chart = (0.44f64 * 128.0).powi(2);
    assert!(c.raster.overlapping_texels as f64 > 0.9 * chart, "{c:?}");
    assert!(
        r.to_json()["maps"][0]["texels"]["overlapping"]
            .as_u64()
            .unwrap()
            > 0
    );
}
