//! Vertex normals for OBJ faces that name none (`f a b c`, `f a/t b/t c/t`): area-weighted,
//! smooth across UV seams, split at smoothing-group boundaries or at a crease angle, like the
//! "auto smooth" of DCC tools. Without them engines shade the asset faceted (three.js) or mark
//! every face sharp (Blender, whose re-export then splits every corner).
//!
//! Works on plain slices: per-vertex positions and *position ids* (the OBJ `v` index, shared
//! by vertices split at a UV seam, so the seam does not become a crease), triangles, and
//! optionally a smoothing group per triangle. Knows nothing of glTF.

use rayon::prelude::*;

/// How a corner's normal is smoothed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Smoothing {
    /// OBJ `s` groups: faces of one non-zero group share normals; group 0 (`s off`) is flat.
    Groups,
    /// Faces whose normals differ by at most this angle (cosine given) share normals.
    Crease {
        /// Cosine of the crease angle: faces whose normals' cosine is at least this share normals.
        cos_angle: f64,
    },
}

/// Area-weighted (unnormalised) normal of a triangle: half the cross product, times 2.
fn face_normal(p: &[[f64; 3]], t: [u32; 3]) -> [f64; 3] {
    let [a, b, c] = t.map(|i| p[i as usize]);
    let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ]
}

fn unit(v: [f64; 3]) -> Option<[f64; 3]> {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (l.is_finite() && l > 1e-300).then(|| v.map(|x| x / l))
}

/// One unit normal per triangle corner (`3 * triangles.len()`, corner k of triangle t at
/// `3 t + k`).
///
/// A corner of triangle t at position id P gets the sum of the area-weighted normals of the
/// triangles around P that are smooth with t ([`Smoothing`]; t itself always), normalised.
/// Zero-area triangles add nothing; a corner whose sum is zero takes +Z. `groups` (one per
/// triangle) is read only for [`Smoothing::Groups`]. Ids must be < `id_count`.
///
/// Cost: O(T log T) time for smoothing groups; for a crease angle, O(T log T + sum over
/// positions of d * min(d, MAX_CLASSES)), d the number of distinct face normals around a
/// position (1 on a flat fan, the valence on a cone's apex): above `MAX_CLASSES` distinct
/// normals a corner compares against an even sample of them, weighted by the stride. Positions
/// are solved in parallel; the result does not depend on the thread count. O(T) memory.
pub fn corner_normals(
    positions: &[[f64; 3]],
    position_id: &[u32],
    id_count: usize,
    triangles: &[[u32; 3]],
    groups: &[u32],
    smoothing: Smoothing,
) -> Vec<[f32; 3]> {
    let mesh = (positions, position_id, id_count);
    let (slots, _) = corner_normals_counted(mesh, triangles, groups, smoothing);
    (0..3 * triangles.len()).map(|c| slots.get(c)).collect()
}

/// The result of [`corner_normals`] before it is gathered per corner: the normal of each
/// (position, triangle) slot and the slot of each corner. The OBJ import reads it in place,
/// which saves a pass and 12 B per corner.
pub(super) struct CornerSlots {
    slot_normal: Vec<[f32; 3]>,
    slot_of: Vec<u32>,
}

impl CornerSlots {
    /// The normal of corner `c` (corner k of triangle t at `3 t + k`).
    #[inline]
    pub(super) fn get(&self, c: usize) -> [f32; 3] {
        self.slot_normal[self.slot_of[c] as usize]
    }
}

/// [`corner_normals`] as [`CornerSlots`] (positions, position ids, id count), also returning
/// how many pairs of classes were compared (the crease test), which bounds its cost.
pub(super) fn corner_normals_counted(
    (positions, position_id, id_count): (&[[f64; 3]], &[u32], usize),
    triangles: &[[u32; 3]],
    groups: &[u32],
    smoothing: Smoothing,
) -> (CornerSlots, usize) {
    let normals: Vec<[f64; 3]> = triangles
        .par_iter()
        .map(|&t| face_normal(positions, t))
        .collect();
    let units: Vec<Option<[f64; 3]>> = normals.par_iter().map(|&n| unit(n)).collect();
    // CSR: distinct triangles around each position id (a triangle touching P twice, which is
    // degenerate, is listed once: its corners are pushed consecutively), and the slot of each
    // corner in it.
    let mut start = vec![0usize; id_count + 1];
    let mut last = vec![u32::MAX; id_count];
    for (ti, t) in triangles.iter().enumerate() {
        for &v in t {
            let id = position_id[v as usize] as usize;
            if last[id] != ti as u32 {
                last[id] = ti as u32;
                start[id + 1] += 1;
            }
        }
    }
    for i in 0..id_count {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut around = vec![0u32; start[id_count]];
    let mut slot_of = vec![0u32; triangles.len() * 3];
    last.iter_mut().for_each(|l| *l = u32::MAX);
    for (ti, t) in triangles.iter().enumerate() {
        for (k, &v) in t.iter().enumerate() {
            let id = position_id[v as usize] as usize;
            if last[id] != ti as u32 {
                last[id] = ti as u32;
                around[fill[id]] = ti as u32;
                fill[id] += 1;
            }
            slot_of[3 * ti + k] = (fill[id] - 1) as u32;
        }
    }
    drop(fill);
    // Blocks of ids with about BLOCK slots each, solved in parallel; each yields the normal of
    // its slots in order.
    let mut cuts = vec![0usize];
    for id in 0..id_count {
        if start[id + 1] - start[*cuts.last().unwrap()] >= BLOCK {
            cuts.push(id + 1);
        }
    }
    if *cuts.last().unwrap() != id_count {
        cuts.push(id_count);
    }
    let ctx = Around {
        normals: &normals,
        units: &units,
        groups,
        start: &start,
        around: &around,
        smoothing,
    };
    // Each block writes its own run of slots (every slot is written).
    let mut slot_normal = vec![[0.0f32; 3]; start[id_count]];
    let mut runs = Vec::with_capacity(cuts.len());
    let mut rest = &mut slot_normal[..];
    for w in cuts.windows(2) {
        let (run, tail) = rest.split_at_mut(start[w[1]] - start[w[0]]);
        runs.push((w[0]..w[1], run));
        rest = tail;
    }
    let comparisons = runs
        .into_par_iter()
        .map(|(ids, run)| ctx.solve(ids, run))
        .sum();
    let slots = CornerSlots {
        slot_normal,
        slot_of,
    };
    (slots, comparisons)
}

/// Slots per parallel block of [`corner_normals`].
const BLOCK: usize = 1 << 14;

/// What [`corner_normals`] knows about the triangles around each position id.
struct Around<'a> {
    normals: &'a [[f64; 3]],
    units: &'a [Option<[f64; 3]>],
    groups: &'a [u32],
    start: &'a [usize],
    around: &'a [u32],
    smoothing: Smoothing,
}

impl Around<'_> {
    /// Writes the corner normal of every slot of the ids in `ids` into `out` (their slots, in
    /// order); returns the number of class pairs compared.
    fn solve(&self, ids: std::ops::Range<usize>, out: &mut [[f32; 3]]) -> usize {
        let base = self.start[ids.start];
        let mut items: Vec<Item> = Vec::new();
        let mut classes: Vec<Class> = Vec::new();
        let mut masks: Vec<u64> = Vec::new();
        let mut comparisons = 0;
        for id in ids {
            let (s0, s1) = (self.start[id], self.start[id + 1]);
            items.clear();
            items.extend(
                self.around[s0..s1]
                    .iter()
                    .zip(s0 as u32..)
                    .map(|(&o, slot)| (self.class_key(o as usize), o, slot)),
            );
            // Triangles are distinct per id, so the slot never decides the order.
            items.sort_unstable();
            self.classes(&items, &mut classes);
            let d = classes.len();
            comparisons += match self.smoothing {
                Smoothing::Crease { cos_angle } if d <= 64 => {
                    self.crease_by_masks(&items, &classes, cos_angle, &mut masks, out, base)
                }
                _ => self.sampled(&items, &classes, out, base),
            };
        }
        comparisons
    }

    /// A triangle's class at a position: triangles of one class get the same corner normal.
    /// Groups: the group (0 = flat: the triangle alone); crease: the exact unit normal (a
    /// zero-area triangle alone). `None` = a class of its own.
    fn class_key(&self, t: usize) -> Option<[u64; 3]> {
        match self.smoothing {
            Smoothing::Groups => (self.groups[t] != 0).then(|| [self.groups[t] as u64, 0, 0]),
            Smoothing::Crease { .. } => self.units[t].map(|u| u.map(|x| (x + 0.0).to_bits())),
        }
    }

    /// The classes of a position's sorted items: runs of one key (a `None` item alone), each
    /// with the sum of its triangles' normals in item order.
    fn classes(&self, items: &[Item], classes: &mut Vec<Class>) {
        classes.clear();
        let mut i = 0;
        while i < items.len() {
            let mut j = i + 1;
            if items[i].0.is_some() {
                while j < items.len() && items[j].0 == items[i].0 {
                    j += 1;
                }
            }
            let mut sum = [0.0; 3];
            for it in &items[i..j] {
                let n = self.normals[it.1 as usize];
                for k in 0..3 {
                    sum[k] += n[k];
                }
            }
            classes.push((sum, self.units[items[i].1 as usize], i, j));
            i = j;
        }
    }

    /// Writes each item's normal: its class's sum (crease: the sum over the classes smooth
    /// with it, in class order), normalised; a zero sum takes the triangle's own unit normal,
    /// else +Z. Above `MAX_CLASSES` classes a crease class compares against an even sample
    /// of them, weighted by the stride. Returns the class pairs compared.
    fn sampled(
        &self,
        items: &[Item],
        classes: &[Class],
        out: &mut [[f32; 3]],
        base: usize,
    ) -> usize {
        let d = classes.len();
        let stride = d.div_ceil(MAX_CLASSES).max(1);
        let mut comparisons = 0;
        for c in 0..d {
            let (own, u, lo, hi) = classes[c];
            let mut sum = own;
            if let (Smoothing::Crease { cos_angle }, Some(x), true) =
                (self.smoothing, u, items[lo].0.is_some())
            {
                // Summed in class order (not own class first), so classes that are smooth
                // with the same set get bit-identical normals (seam twins, one-region fans).
                sum = [0.0; 3];
                if c % stride != 0 {
                    sum = own;
                }
                comparisons += d.div_ceil(stride);
                for (j, &(sj, uj, lj, _)) in classes.iter().enumerate().step_by(stride) {
                    let w = if j == c { 1.0 } else { stride as f64 };
                    let smooth = j == c
                        || items[lj].0.is_some() && {
                            let y = uj.expect("a keyed crease class has a unit normal");
                            dot(x, y) >= cos_angle
                        };
                    if smooth {
                        for k in 0..3 {
                            sum[k] += sj[k] * w;
                        }
                    }
                }
            }
            self.write(items, lo..hi, sum, out, base);
        }
        comparisons
    }

    /// [`Self::sampled`] for a crease angle and at most 64 classes, with the same result:
    /// the smooth pairs as one bit mask per class (each pair's dot product once: it is
    /// symmetric), and one sum and normalisation per distinct mask (on a smooth surface every
    /// class of a position has the same mask).
    fn crease_by_masks(
        &self,
        items: &[Item],
        classes: &[Class],
        cos_angle: f64,
        masks: &mut Vec<u64>,
        out: &mut [[f32; 3]],
        base: usize,
    ) -> usize {
        let d = classes.len();
        let keyed = |c: usize| items[classes[c].2].0.is_some();
        masks.clear();
        masks.resize(d, 0);
        let mut comparisons = 0;
        for c in 0..d {
            if !keyed(c) {
                continue;
            }
            comparisons += d;
            masks[c] |= 1 << c;
            let x = classes[c]
                .1
                .expect("a keyed crease class has a unit normal");
            for j in c + 1..d {
                if keyed(j) {
                    let y = classes[j]
                        .1
                        .expect("a keyed crease class has a unit normal");
                    if dot(x, y) >= cos_angle {
                        masks[c] |= 1 << j;
                        masks[j] |= 1 << c;
                    }
                }
            }
        }
        let mut last: Option<(u64, [f64; 3])> = None;
        for c in 0..d {
            let (own, _, lo, hi) = classes[c];
            let sum = if !keyed(c) {
                own
            } else if let Some((_, sum)) = last.filter(|l| l.0 == masks[c]) {
                sum
            } else {
                let mut sum = [0.0; 3];
                for (j, class) in classes.iter().enumerate() {
                    if masks[c] >> j & 1 == 1 {
                        for (s, x) in sum.iter_mut().zip(class.0) {
                            *s += x;
                        }
                    }
                }
                last = Some((masks[c], sum));
                sum
            };
            self.write(items, lo..hi, sum, out, base);
        }
        comparisons
    }

    /// Writes `sum` normalised (or the triangle's unit normal, or +Z) to the slots of
    /// `items[range]`.
    fn write(
        &self,
        items: &[Item],
        range: std::ops::Range<usize>,
        sum: [f64; 3],
        out: &mut [[f32; 3]],
        base: usize,
    ) {
        let n = unit(sum);
        for it in &items[range] {
            let n = n.or(self.units[it.1 as usize]).unwrap_or([0.0, 0.0, 1.0]);
            out[it.2 as usize - base] = n.map(|x| x as f32);
        }
    }
}

fn dot(x: [f64; 3], y: [f64; 3]) -> f64 {
    x[0] * y[0] + x[1] * y[1] + x[2] * y[2]
}

/// A triangle at a position: (class key, triangle, slot).
type Item = (Option<[u64; 3]>, u32, u32);

/// Triangles of one class around a position: (sum of their normals, representative unit
/// normal, first item, end item) in the position's sorted item list.
type Class = ([f64; 3], Option<[f64; 3]>, usize, usize);

/// Distinct face normals around one position compared pairwise before sampling (see
/// [`corner_normals`]): at most `3 T * MAX_CLASSES` comparisons for T triangles, whatever the
/// valences (a 300k-corner n-gon's triangulation has positions with thousands of faces).
const MAX_CLASSES: usize = 512;

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube, 8 shared positions, 12 triangles wound outward.
    fn cube() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let p: Vec<[f64; 3]> = (0..8)
            .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64])
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        (p, t)
    }

    #[test]
    fn cube_keeps_hard_edges_at_60_degrees_and_smooths_at_100() {
        let (p, t) = cube();
        let ids: Vec<u32> = (0..8).collect();
        let g = vec![0; t.len()];
        let hard = corner_normals(&p, &ids, 8, &t, &g, Smoothing::Crease { cos_angle: 0.5 });
        for (c, n) in hard.iter().enumerate() {
            let f = unit(face_normal(&p, t[c / 3])).unwrap();
            for k in 0..3 {
                assert!((n[k] as f64 - f[k]).abs() < 1e-6, "corner {c}: face normal");
            }
        }
        let soft = corner_normals(
            &p,
            &ids,
            8,
            &t,
            &g,
            Smoothing::Crease {
                cos_angle: (100f64).to_radians().cos(),
            },
        );
        // Vertex 7 = (1,1,1): area-weighted over 3 faces (two triangles each on two of them,
        // one on the third) -> points outward, all components positive.
        for (c, n) in soft.iter().enumerate() {
            if t[c / 3][c % 3] == 7 {
                assert!(n.iter().all(|&x| x > 0.3), "{n:?}");
            }
        }
        // Smoothing groups: all faces in group 1 -> smooth; group 0 -> flat.
        let g1 = vec![1; t.len()];
        assert_eq!(
            corner_normals(&p, &ids, 8, &t, &g1, Smoothing::Groups),
            corner_normals(&p, &ids, 8, &t, &g1, Smoothing::Crease { cos_angle: -1.0 })
        );
        assert_eq!(corner_normals(&p, &ids, 8, &t, &g, Smoothing::Groups), hard);
    }

    /// A cone: apex 0 and `n` rim positions at random heights, so every face normal differs.
    fn cone(n: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let mut s = 0x1234_5678u64;
        let mut p = vec![[0.0, 0.0, 1.0]];
        for k in 0..n {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let a = k as f64 / n as f64 * std::f64::consts::TAU;
            p.push([a.cos(), a.sin(), (s % 1000) as f64 * 1e-4]);
        }
        let t = (0..n as u32)
            .map(|k| [0, 1 + k, 1 + (k + 1) % n as u32])
            .collect();
        (p, t)
    }

    #[test]
    fn crease_comparisons_grow_linearly_with_the_apex_valence() {
        let count = |n: usize| {
            let (p, t) = cone(n);
            let ids: Vec<u32> = (0..p.len() as u32).collect();
            let g = vec![0; t.len()];
            let mesh = (&p[..], &ids[..], p.len());
            let (normals, c) =
                corner_normals_counted(mesh, &t, &g, Smoothing::Crease { cos_angle: 0.5 });
            let corners = (0..3 * t.len()).map(|c| normals.get(c));
            assert!(corners.flatten().all(|x| x.is_finite()));
            c
        };
        let (small, large) = (count(20_000), count(40_000));
        // Pairwise over the apex's n classes would be n^2 (4e8 and 1.6e9).
        assert!(large <= 3 * 40_000 * MAX_CLASSES, "{large}");
        assert!(
            (large as f64) < 2.2 * small as f64,
            "{small} -> {large}: not linear"
        );
        // Below the sampling threshold the apex compares every pair.
        assert_eq!(count(100), 100 * 100 + 100 * 2 * 2);
    }

    #[test]
    fn degenerate_triangles_and_isolated_corners_stay_finite() {
        let p = [[0.0; 3], [0.0; 3], [1.0, 0.0, 0.0]];
        let n = corner_normals(
            &p,
            &[0, 1, 2],
            3,
            &[[0, 1, 2]],
            &[0],
            Smoothing::Crease { cos_angle: 0.5 },
        );
        assert_eq!(n, vec![[0.0, 0.0, 1.0]; 3]);
    }
}
