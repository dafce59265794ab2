//! How much memory a bake will need, and how much it may use: checked before the big
//! allocations, so a file too large for the machine is refused with a clear message instead of
//! the process being killed by the kernel or aborting on a failed allocation.
//!
//! The limit is `--max-memory SIZE` if given, else the `CURVBAKE_MAX_MEMORY` environment
//! variable, else what the machine reports free: `MemAvailable` from `/proc/meminfo`, lowered
//! to the cgroup limit (`/sys/fs/cgroup/memory.max` minus `memory.current`) when a container
//! sets one. Where none of these is known (not Linux), nothing is checked.

use crate::gltf::{accessor, array, Document};
use crate::Result;
use serde_json::Value;

/// Bytes per welded-mesh vertex a bake allocates at its peak (f64 positions of the group and
/// of the welded mesh, the weld's hash grid and remap, topology CSR arrays, neighbourhood
/// scratch, per-vertex quality records, curvature and smoothing buffers, the written f32
/// accessor). Measured with `/usr/bin/time -v` on a 2M-vertex, 4M-triangle sphere (default
/// preset): 410 MB above the input's own bytes; 128 B/vertex + 48 B/triangle gives 448 MB.
pub const BYTES_PER_VERTEX: u64 = 128;
/// Bytes per triangle at the peak (split and welded triangle lists, topology incidence).
pub const BYTES_PER_TRIANGLE: u64 = 48;
/// Extra bytes per vertex kept for each morph target delta, and for principal curvatures.
pub const BYTES_PER_VERTEX_PER_TARGET: u64 = 16;

/// A memory limit and where it came from (for the error message).
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    /// The bytes a bake may use.
    pub bytes: u64,
    /// Where the limit came from, as the refusal message names it (`--max-memory`).
    pub source: String,
}

/// Parses a size: an integer or decimal number with an optional `K`, `M`, `G` or `T` suffix
/// (powers of 1024; a trailing `B` or `iB` is accepted), e.g. `512M`, `1.5G`, `2000000`.
pub fn parse_size(s: &str) -> Result<u64> {
    let upper = s.trim().to_ascii_uppercase();
    let t = upper
        .strip_suffix("IB")
        .or_else(|| upper.strip_suffix('B'))
        .unwrap_or(&upper);
    let (num, mul) = match t.chars().last().map(|c| c.to_ascii_uppercase()) {
        Some('K') => (&t[..t.len() - 1], 1u64 << 10),
        Some('M') => (&t[..t.len() - 1], 1 << 20),
        Some('G') => (&t[..t.len() - 1], 1 << 30),
        Some('T') => (&t[..t.len() - 1], 1 << 40),
        _ => (t, 1),
    };
    if num.is_empty() || !num.trim().chars().all(|c| c.is_ascii_digit() || c == '.') {
        crate::bail_usage!("'{s}' is not a memory size (e.g. 512M, 8G)");
    }
    match num.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 && x * (mul as f64) < 1.8e19 => {
            Ok((x * mul as f64) as u64)
        }
        _ => crate::bail_usage!("'{s}' is not a memory size (e.g. 512M, 8G)"),
    }
}

/// The limit in force: `flag` (`--max-memory`), else `CURVBAKE_MAX_MEMORY`, else the
/// machine's available memory; `None` when none is known.
pub fn limit(flag: Option<&str>) -> Result<Option<Limit>> {
    if let Some(f) = flag {
        let bytes = parse_size(f).map_err(|e| e.context("--max-memory"))?;
        return Ok(Some(Limit {
            bytes,
            source: "--max-memory".into(),
        }));
    }
    if let Ok(v) = std::env::var("CURVBAKE_MAX_MEMORY") {
        let bytes = parse_size(&v).map_err(|e| e.context("CURVBAKE_MAX_MEMORY"))?;
        return Ok(Some(Limit {
            bytes,
            source: "CURVBAKE_MAX_MEMORY".into(),
        }));
    }
    Ok(available().map(|bytes| Limit {
        bytes,
        source:
            "available memory; raise or lower the limit with --max-memory or CURVBAKE_MAX_MEMORY"
                .into(),
    }))
}

/// Free memory as the kernel sees it (MemAvailable), capped by a cgroup v2 limit if any.
pub fn available() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb: u64 = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    let mut avail = kb * 1024;
    let read = |p: &str| {
        std::fs::read_to_string(p)
            .ok()
            .and_then(|s| s.trim().parse::<u64>().ok())
    };
    if let (Some(max), Some(cur)) = (
        read("/sys/fs/cgroup/memory.max"),
        read("/sys/fs/cgroup/memory.current"),
    ) {
        avail = avail.min(max.saturating_sub(cur));
    }
    Some(avail)
}

/// Bytes loading a file of `file_bytes` needs: a glTF/GLB is held once (buffer 0 reuses the
/// file's allocation); an OBJ's text, tobj's arrays and the converted buffer together about
/// four times the text.
pub fn load_need(file_bytes: u64, obj: bool) -> u64 {
    if obj {
        file_bytes.saturating_mul(4)
    } else {
        file_bytes.saturating_add(file_bytes / 8)
    }
}

/// Bytes the bake of `doc` will allocate beyond the document itself, from the accessor
/// counts (nothing is decoded): the largest mesh's peak (meshes are baked one at a time;
/// see [`BYTES_PER_VERTEX`]) plus what every mesh adds to the output buffer.
///
/// An estimate, deliberately on the high side; cost O(primitives).
pub fn bake_need(doc: &Document, principal: bool, morph_targets: bool) -> u64 {
    let mut peak = 0u64;
    let mut growth = 0u64;
    for (v, t, targets) in mesh_counts(doc, morph_targets) {
        let extra = targets + u64::from(principal);
        let mesh_peak =
            v * (BYTES_PER_VERTEX + extra * BYTES_PER_VERTEX_PER_TARGET) + t * BYTES_PER_TRIANGLE;
        peak = peak.max(mesh_peak);
        growth += v * 4 * (1 + 2 * u64::from(principal) + targets);
    }
    peak.saturating_add(growth)
}

/// Bytes per triangle the ray tracer holds: the BVH's triangle copy, nodes and index.
pub const RAY_BYTES_PER_TRIANGLE: u64 = 160;
/// Bytes per vertex the ray tracer and the fit hold (sample points, AO, inscattering,
/// weights), besides one f64 curvature per candidate radius.
pub const RAY_BYTES_PER_VERTEX: u64 = 128;

/// Bytes a calibration of `doc` at `radii` candidate curvature radii allocates beyond the
/// document: every mesh at once (one BVH over the scene, per-vertex ray results and one
/// curvature per radius), plus the curvature estimate's peak. Deliberately on the high side.
pub fn calibrate_need(doc: &Document, radii: usize) -> u64 {
    let (mut v, mut t) = (0u64, 0u64);
    for (mv, mt, _) in mesh_counts(doc, false) {
        v += mv;
        t += mt;
    }
    let per_vertex = BYTES_PER_VERTEX + RAY_BYTES_PER_VERTEX + 8 * radii as u64;
    let per_triangle = BYTES_PER_TRIANGLE + RAY_BYTES_PER_TRIANGLE;
    v.saturating_mul(per_vertex)
        .saturating_add(t.saturating_mul(per_triangle))
}

/// Bytes a preview of `doc` with `views` views of `size` x `size` pixels allocates beyond
/// the document: a calibration's needs (it traces the same references at one radius) plus
/// the image and its per-pixel buffers (f64 colour and reference, depth, normal).
pub fn preview_need(doc: &Document, size: usize, views: usize) -> u64 {
    let pixels = (size as u64)
        .saturating_mul(size as u64)
        .saturating_mul(views as u64);
    calibrate_need(doc, 1).saturating_add(pixels.saturating_mul(128))
}

/// Per mesh (vertices, triangles, morph targets) as the accessors' counts claim them, as far
/// as data backs them and within the decode budget; primitives sharing their triangles count
/// once. Cost O(primitives).
fn mesh_counts(doc: &Document, morph_targets: bool) -> Vec<(u64, u64, u64)> {
    let held: usize = doc.buffers.iter().map(Vec::len).sum();
    let mut out = Vec::new();
    for mesh in doc.array("meshes") {
        let (mut v, mut t, mut targets) = (0u64, 0u64, 0u64);
        let mut seen = Vec::new();
        for p in array(mesh, "primitives") {
            let count = |key: Option<&Value>| {
                key.and_then(Value::as_u64)
                    .map_or(0, |a| backed_count(doc, a as usize))
            };
            let pos = p.get("attributes").and_then(|a| a.get("POSITION"));
            let n = count(pos);
            let key = (pos.cloned(), p.get("indices").cloned());
            if seen.contains(&key) {
                continue; // the same triangles again: decoded once
            }
            seen.push(key);
            v += n;
            t += match p.get("indices") {
                Some(i) => count(Some(i)) / 3,
                None => n / 3,
            };
            if morph_targets {
                targets = targets.max(array(p, "targets").len() as u64);
            }
        }
        // The decode budget bounds what the bake will decode, whatever the counts claim.
        let cap = crate::gltf::safety::decode_budget(held) as u64;
        out.push((v.min(cap / 24), t.min(cap / 12), targets));
    }
    out
}

/// An accessor's count as far as data backs it (a larger claim is an error at decode time,
/// not a reason to refuse for memory): at most its bufferView's bytes over the element size,
/// or the unbacked cap without a bufferView; 0 for an invalid accessor.
fn backed_count(doc: &Document, index: usize) -> u64 {
    let Ok(l) = accessor::layout(doc, index) else {
        return 0;
    };
    let acc = &doc.array("accessors")[index];
    let max = match acc.get("bufferView").and_then(Value::as_u64) {
        None => crate::gltf::safety::MAX_UNBACKED_ELEMENTS,
        Some(bv) => accessor::view_bytes(doc, bv as usize).map_or(0, |(b, _)| b.len()),
    };
    (l.count as u64).min(max as u64)
}

/// Refuses a bake needing `need` bytes beyond what `limit` allows; the message gives both
/// numbers, the limit's source and what to do.
pub fn check(need: u64, limit: &Option<Limit>, what: &str) -> Result<()> {
    let Some(l) = limit else { return Ok(()) };
    if need > l.bytes {
        let (mut a, mut b) = (size_text(need), size_text(l.bytes));
        if a == b {
            // Rounded alike: the exact counts show the difference.
            (a, b) = (
                format!("{a} ({need} bytes)"),
                format!("{b} ({} bytes)", l.bytes),
            );
        }
        crate::bail_limit!(
            "{what} needs about {a} of memory, more than the {b} allowed ({}); \
             free memory, bake the meshes separately, or set --max-memory if the estimate is too cautious",
            l.source
        );
    }
    Ok(())
}

/// A byte count in the largest binary unit it reaches, with three significant digits
/// ("512 bytes", "3.40 KiB", "264 MiB"), so small limits do not print as 0 MiB.
pub fn size_text(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["KiB", "MiB", "GiB", "TiB", "PiB"];
    if bytes < 1024 {
        return format!("{bytes} bytes");
    }
    let mut v = bytes as f64 / 1024.0;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    let digits = if v >= 100.0 {
        0
    } else if v >= 10.0 {
        1
    } else {
        2
    };
    format!("{v:.digits$} {}", UNITS[unit])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_binary_suffixes() {
        assert_eq!(parse_size("512").unwrap(), 512);
        assert_eq!(parse_size("1K").unwrap(), 1024);
        assert_eq!(parse_size("1.5G").unwrap(), 3 << 29);
        assert_eq!(parse_size("8GiB").unwrap(), 8 << 30);
        assert_eq!(parse_size("2mb").unwrap(), 2 << 20);
        for bad in ["", "lots", "-1G", "1e30G", "NaN"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_check_names_both_sizes_and_the_source() {
        let l = Some(Limit {
            bytes: 1 << 20,
            source: "--max-memory".into(),
        });
        let e = check(3 << 20, &l, "the bake").unwrap_err().to_string();
        assert!(
            e.contains("3.00 MiB") && e.contains("1.00 MiB") && e.contains("--max-memory"),
            "{e}"
        );
        // Small sizes show their numbers (once "needs about 0 MiB, more than 0 MiB allowed").
        let tiny = Some(Limit {
            bytes: 1000,
            source: "--max-memory".into(),
        });
        let e = check(300_000, &tiny, "the bake").unwrap_err().to_string();
        assert!(e.contains("293 KiB") && e.contains("1000 bytes"), "{e}");
        let e = check((1 << 20) + 1, &l, "the bake")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("1048577 bytes") && e.contains("1048576 bytes"),
            "{e}"
        );
        assert_eq!(size_text(264 << 20), "264 MiB");
        assert_eq!(size_text(3 << 29), "1.50 GiB");
        assert!(check(1 << 20, &l, "the bake").is_ok());
        assert!(check(u64::MAX, &None, "the bake").is_ok());
    }
}
