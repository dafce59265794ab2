//! Morph targets: the curvature of each fully applied target minus the base, on the base's
//! welded topology and in the base's units, so engines that blend morphs blend curvature.

use super::group::{check_finite, GroupCtx, GroupGeometry};
use crate::curvature::auto::AutoChoice;
use crate::curvature::{self, Curvature, Inputs, Method, Normalize, ScaleLength, ScaleUsed};
use crate::gltf::{accessor, Document};
use crate::mesh::weld::Welded;
use crate::mesh::TriMesh;
use crate::{bail, Context, Result};
use std::collections::HashMap;
use std::sync::Arc;

/// Per target: the curvature delta per group vertex (None when the target cannot be baked).
pub(super) fn morph_deltas(
    doc: &Document,
    ctx: &GroupCtx,
    gg: &GroupGeometry,
    welded: &Welded,
    (base, auto, scale): (&Curvature, Option<&AutoChoice>, Option<&ScaleUsed>),
    notes: &mut Vec<String>,
    budget: &mut usize,
) -> Result<Vec<Option<Arc<Vec<f64>>>>> {
    let (opts, selected, members, g) = (ctx.opts, ctx.selected, ctx.members, ctx.index);
    let counts: Vec<usize> = members.iter().map(|&i| selected[i].targets.len()).collect();
    let nt = counts[0];
    if nt == 0 {
        return Ok(Vec::new());
    }
    if counts.iter().any(|&c| c != nt) {
        notes.push(format!(
            "group {g}: primitives have different morph target counts; no curvature deltas"
        ));
        return Ok(Vec::new());
    }
    // Same factor as the base so deltas are in the base's units.
    let mut topts = opts.curvature;
    if let (Method::Auto(a), Some(choice)) = (&mut topts.method, auto) {
        *a = choice.frozen();
    }
    // A chosen scale is kept too: a delta is the shape's change, not a changed choice.
    if let (Method::Scale(s), Some(used)) = (&mut topts.method, scale) {
        s.length = ScaleLength::Units(used.length);
    }
    if !matches!(topts.normalize, Normalize::None) {
        topts.normalize = Normalize::Length(base.normalization_factor);
    }
    let mut out: Vec<Option<Arc<Vec<f64>>>> = Vec::with_capacity(nt);
    // Targets naming the same accessors have the same delta: estimated once and shared (the
    // bake then writes one accessor for them). Each distinct target costs an estimate on the
    // whole group, counted against the decode budget (see `bake`), so aliased targets cannot
    // amplify the work past the bytes present.
    let mut known: HashMap<Vec<Option<usize>>, Arc<Vec<f64>>> = HashMap::new();
    let zero = Arc::new(vec![0.0; gg.positions.len()]);
    let cost = gg.positions.len() * 24 + welded.mesh.triangles.len() * 12;
    let total_budget = *budget;
    for t in 0..nt {
        // One target accessor per distinct base accessor; primitives sharing a base must agree.
        let mut tacc: Vec<Option<usize>> = vec![None; gg.accessors.len()];
        let mut consistent = true;
        for &i in members {
            let p = &selected[i];
            let (slot, _, _) = gg.span(p.position);
            match (tacc[slot], p.targets[t]) {
                (None, x) => tacc[slot] = x,
                (Some(a), Some(b)) if a == b => {}
                _ => consistent = false,
            }
        }
        if !consistent {
            notes.push(format!(
                "group {g}: target {t} differs between primitives sharing POSITION; no delta"
            ));
            out.push(None);
            continue;
        }
        if tacc.iter().all(Option::is_none) {
            out.push(Some(zero.clone())); // geometry unchanged -> delta 0
            continue;
        }
        if let Some(d) = known.get(&tacc) {
            out.push(Some(d.clone()));
            continue;
        }
        if cost > *budget {
            bail!(
                "target {t}: estimating it would exceed the {total_budget}-byte budget for this asset \
                 (its morph targets alias the same data implausibly often); refusing"
            );
        }
        *budget -= cost;
        let mut moved = gg.positions.clone();
        for (slot, a) in tacc.iter().enumerate() {
            let Some(a) = *a else { continue };
            let d = accessor::decode_vec3(doc, a, &format!("target {t} POSITION"))?;
            let (_, lo, hi) = gg.span(gg.accessors[slot]);
            if d.len() != hi - lo {
                bail!(
                    "accessor {a} (target {t} POSITION) has {} elements, its base has {}",
                    d.len(),
                    hi - lo
                );
            }
            for (v, dv) in moved[lo..hi].iter_mut().zip(&d) {
                for c in 0..3 {
                    v[c] += dv[c];
                }
                if !v.iter().all(|x| x.is_finite()) {
                    bail!("accessor {a} (target {t} POSITION): applied target is not finite");
                }
            }
        }
        // Welded topology of the base; each welded vertex takes its first split vertex's position.
        let mut wpos = vec![[0.0; 3]; welded.mesh.positions.len()];
        let mut seen = vec![false; wpos.len()];
        for (v, &w) in welded.remap.iter().enumerate() {
            if !seen[w as usize] {
                seen[w as usize] = true;
                wpos[w as usize] = moved[v].map(|x| x * gg.scale);
            }
        }
        let tm = TriMesh::new(wpos, welded.mesh.triangles.clone());
        let c = curvature::estimate(&tm, &topts, Inputs::default())
            .with_context(|| format!("target {t}"))?
            .curvature;
        check_finite(&c.mean, "target mean curvature")?;
        let delta: Arc<Vec<f64>> = Arc::new(
            welded
                .remap
                .iter()
                .map(|&w| c.mean[w as usize] - base.mean[w as usize])
                .collect(),
        );
        known.insert(tacc, delta.clone());
        out.push(Some(delta));
    }
    Ok(out)
}
