//! `curvbake texture`: the map against the vertex values it rasterises (dense mesh, map at
//! matching resolution), both sides of UV seams, the glTF record and image, the errors.

mod common;

use common::*;
use curvbake::job::{self, BakeJob, BakeSettings, TextureJob, TextureSettings};
use curvbake::mesh::shapes::pearson;
use curvbake::texture::{Channels, Depth, MapOptions, RangeChoice};
use serde_json::{json, Value};
use std::path::Path;

/// Torus grid steps around the major and minor circles.
const N: usize = 256;
const M: usize = 128;
/// Map size: about one texel per grid step along the major circle.
const SIZE: usize = 256;

/// Bumps around the major and minor circles of [`charted`]: finer than a 16x decimation
/// of the 256 x 128 grid resolves (about 5 of its vertices per wave).
const WAVES: (f64, f64) = (12.0, 6.0);

/// A vertex's grid cell (i, j) and whether it lies on its chart's edge.
type GridVertex = (usize, usize, bool);

/// A torus grid cut into UV charts: positions, UVs, per vertex its [`GridVertex`], triangles.
struct Charted {
    pos: Vec<[f64; 3]>,
    uvs: Vec<[f64; 2]>,
    info: Vec<GridVertex>,
    tris: Vec<[u32; 3]>,
}

/// A torus (R = 1, minor radius 0.4 plus `bump * sin(a theta) cos(b phi)`, (a, b) = [`WAVES`]) on an `n` x `m`
/// grid cut into 2 x 2 UV charts, each in its own quarter of the unit square with a
/// 0.06-wide gutter: every vertex on a chart edge is split by UV (same position, one copy
/// per chart).
fn charted(n: usize, m: usize, bump: f64) -> Charted {
    let mut c = Charted {
        pos: Vec::new(),
        uvs: Vec::new(),
        info: Vec::new(),
        tris: Vec::new(),
    };
    for (a, b) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
        let (i0, j0) = (a * n / 2, b * m / 2);
        let base = c.pos.len() as u32;
        let w = m / 2 + 1;
        for i in i0..=i0 + n / 2 {
            for j in j0..=j0 + m / 2 {
                // Angles from the wrapped indices, so copies of a position are bitwise equal.
                let t = (i % n) as f64 / n as f64 * std::f64::consts::TAU;
                let p = (j % m) as f64 / m as f64 * std::f64::consts::TAU;
                let r = 0.4 + bump * (WAVES.0 * t).sin() * (WAVES.1 * p).cos();
                let rr = 1.0 + r * p.cos();
                c.pos.push([rr * t.cos(), rr * t.sin(), r * p.sin()]);
                let u = a as f64 * 0.5 + 0.03 + (i - i0) as f64 / (n / 2) as f64 * 0.44;
                let v = b as f64 * 0.5 + 0.03 + (j - j0) as f64 / (m / 2) as f64 * 0.44;
                c.uvs.push([u, v]);
                let edge = i == i0 || i == i0 + n / 2 || j == j0 || j == j0 + m / 2;
                c.info.push((i % n, j % m, edge));
            }
        }
        for di in 0..n / 2 {
            for dj in 0..m / 2 {
                let q = |x: usize, y: usize| base + (x * w + y) as u32;
                let (v00, v10, v01, v11) =
                    (q(di, dj), q(di + 1, dj), q(di, dj + 1), q(di + 1, dj + 1));
                c.tris.push([v00, v10, v11]);
                c.tris.push([v00, v11, v01]);
            }
        }
    }
    c
}

/// One mesh of one primitive with POSITION, TEXCOORD_0 and indices.
fn uv_asset(pos: &[[f64; 3]], uvs: &[[f64; 2]], tris: &[[u32; 3]]) -> Builder {
    let mut b = Builder::new();
    let mut prim = b.tri_primitive(pos, tris);
    let uv = b.vec2(uvs);
    prim["attributes"]["TEXCOORD_0"] = json!(uv);
    b.mesh("torus", vec![prim]);
    b
}

/// The smooth torus at N x M as an asset, the UV of each vertex and its [`GridVertex`].
fn charted_torus() -> (Builder, Vec<[f64; 2]>, Vec<GridVertex>) {
    let c = charted(N, M, 0.0);
    (uv_asset(&c.pos, &c.uvs, &c.tris), c.uvs, c.info)
}

/// The map as decoded values (row-major), from the PNG, with the record's rule.
fn decode_png(bytes: &[u8], record: &Value) -> (usize, Vec<f64>) {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes.to_vec()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    let size = info.width as usize;
    let bits = record["bits"].as_u64().unwrap();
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
    // The recorded rule, H = r * k[0] + g * k[1] + k[2] (a grey image has no green: 0).
    assert_eq!(record["decode"], "H = r * k[0] + g * k[1] + k[2]");
    let k: Vec<f64> = record["coefficients"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let want_channels = match record["channels"].as_str().unwrap() {
        "signed" => 1,
        "concave-convex" => 3,
        c => panic!("channels {c}"),
    };
    assert_eq!(channels, want_channels);
    let values = (0..size * size)
        .map(|t| {
            let (r, g) = match channels {
                1 => (code(t), 0.0),
                _ => (code(3 * t), code(3 * t + 1)),
            };
            r * k[0] + g * k[1] + k[2]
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
        from: None,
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
    // The carrier: the material's occlusion slot names the same texture, at strength 0 (no
    // occlusion), so glTF tools keep the map; the record says so.
    assert_eq!(record["slot"], "occlusionTexture");
    assert_eq!(
        j["materials"][0]["occlusionTexture"],
        serde_json::json!({"index": record["texture"], "texCoord": 0, "strength": 0.0})
    );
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
        from: None,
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

/// `c` decimated by meshoptimizer to about `1 / factor` of its triangles (vertices are a
/// subset of `c`'s, so the UVs carry over; chart seams are kept as seams), compacted;
/// without grid cells.
fn decimate(c: &Charted, factor: usize) -> Charted {
    let flat: Vec<u32> = c.tris.iter().flatten().copied().collect();
    let p32: Vec<[f32; 3]> = c.pos.iter().map(|p| p.map(|x| x as f32)).collect();
    let kept = meshopt::simplify_decoder(
        &flat,
        &p32,
        flat.len() / factor,
        1.0,
        meshopt::SimplifyOptions::None,
        None,
    );
    let mut remap = vec![u32::MAX; c.pos.len()];
    let (mut pos, mut uvs) = (Vec::new(), Vec::new());
    let idx: Vec<u32> = kept
        .iter()
        .map(|&v| {
            if remap[v as usize] == u32::MAX {
                remap[v as usize] = pos.len() as u32;
                pos.push(c.pos[v as usize]);
                uvs.push(c.uvs[v as usize]);
            }
            remap[v as usize]
        })
        .collect();
    let tris = idx.chunks(3).map(|t| [t[0], t[1], t[2]]).collect();
    Charted {
        pos,
        uvs,
        info: Vec::new(),
        tris,
    }
}

#[test]
fn a_16x_decimated_mesh_carries_its_source_curvature() {
    let dir = temp_dir("texture-from");
    let high = charted(256, 128, 0.04);
    let high_path = dir.join("high.glb");
    std::fs::write(&high_path, uv_asset(&high.pos, &high.uvs, &high.tris).glb()).unwrap();
    let Charted {
        pos: lpos,
        uvs: luvs,
        tris: ltris,
        ..
    } = decimate(&high, 16);
    let ratio = high.tris.len() as f64 / ltris.len() as f64;
    assert!((14.0..=18.0).contains(&ratio), "decimated {ratio}x");
    let low_path = dir.join("low.glb");
    std::fs::write(&low_path, uv_asset(&lpos, &luvs, &ltris).glb()).unwrap();
    // The source's own values, by the bake with the same settings.
    let baked = dir.join("high.baked.glb");
    let bj = BakeJob {
        input: high_path.clone(),
        output: baked.clone(),
        report: None,
        settings: BakeSettings::default(),
    };
    job::bake_file(&bj, &mut |_, _| {}).unwrap();
    let bjson = read_json_any(&baked);
    let acc = bjson["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"]
        .as_u64()
        .unwrap();
    let want: Vec<f64> = read_f32_accessor(&bjson, &glb_bin(&baked).unwrap(), acc as usize)
        .into_iter()
        .map(f64::from)
        .collect();
    // Where each source vertex lies on the low-poly, in its UVs.
    let tree = curvbake::lighting::bvh::NearestBvh::build(&lpos, &ltris);
    let at: Vec<[f64; 2]> = high
        .pos
        .iter()
        .map(|&p| {
            let n = tree.nearest(p).unwrap();
            let t = ltris[n.triangle as usize];
            std::array::from_fn(|k| (0..3).map(|c| n.weights[c] * luvs[t[c] as usize][k]).sum())
        })
        .collect();
    for (cage, name) in [
        (
            curvbake::curvature::ScaleLength::Units(-1.0),
            "own curvature (control)",
        ),
        (curvbake::job::DEFAULT_CAGE, "along the normal"),
        (
            curvbake::curvature::ScaleLength::Units(1e-12),
            "closest point",
        ),
    ] {
        let out = dir.join("low.curv.glb");
        let image = dir.join("low.png");
        let job = TextureJob {
            input: low_path.clone(),
            output: out.clone(),
            image: Some(image.clone()),
            from: cage
                .resolve(1.0)
                .is_some_and(|c| c > 0.0)
                .then(|| high_path.clone()),
            settings: TextureSettings {
                map: MapOptions {
                    size: 512,
                    samples: 4,
                    padding: None,
                },
                cage,
                ..TextureSettings::default()
            },
        };
        let r = job::texture_file(&job).unwrap();
        let j = read_json_any(&out);
        let record = &j["materials"][0]["extras"]["curvature_lighting"]["curvature_map"];
        let (size, map) = decode_png(&std::fs::read(&image).unwrap(), record);
        let got: Vec<f64> = at.iter().map(|&uv| bilinear(&map, size, uv)).collect();
        let rho = pearson(&got, &want);
        eprintln!(
            "{name}: Pearson {rho:.5} over {} source vertices ({} low triangles); {:?}",
            want.len(),
            ltris.len(),
            r.maps[0].projection
        );
        let Some(p) = r.maps[0].projection else {
            // The low-poly's own curvature misses the waves: the test tells the two apart.
            assert_eq!(record["source"], "self");
            assert!(rho < 0.5, "{name}: Pearson {rho}");
            continue;
        };
        assert_eq!(record["source"], "high-poly");
        assert!(rho >= 0.98, "{name}: Pearson {rho}");
        assert_eq!(p.missed, 0);
        let samples = p.ray_hits + p.closest_point;
        if cage == curvbake::job::DEFAULT_CAGE {
            assert!(p.ray_hits as f64 > 0.99 * samples as f64, "{p:?}");
        } else {
            assert!(p.closest_point as f64 > 0.9 * samples as f64, "{p:?}");
        }
    }
}
