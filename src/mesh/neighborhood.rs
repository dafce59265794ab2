//! Neighbourhoods for local fits: k-rings and metric balls grown over mesh edges.
//!
//! Both write into a caller-owned `Vec<u32>` (centre first) using a reusable
//! [`Scratch`] set, so a parallel loop allocates once per work chunk, never per vertex.
//! Both top up to a requested minimum number of points by adding further rings, because a
//! fit with fewer points than unknowns is not a fit.

use super::topology::Topology;
use super::{dot, sub};

/// Largest neighbourhood gathered: growth stops once this many points are collected (the
/// rest of the ring is dropped, in neighbour order). Bounds the cost of absurd radii or
/// ring counts (a ball covering the whole mesh would make the estimate quadratic) while
/// leaving real fits intact (a 10-ring on a regular mesh is ~330 points).
pub const MAX_POINTS: usize = 1024;

/// Most neighbours of one vertex a neighbourhood expands through. A vertex of higher valence
/// (the centre of a CAD fan, the pole of a UV sphere, a cone's apex, an OBJ n-gon triangulated
/// as a fan) contributes an even, deterministic sample of this many of its (index-sorted)
/// neighbours: those at positions `j * valence / MAX_EXPAND` for `j < MAX_EXPAND`. Without the cap every vertex next to such a
/// hub would expand all of its neighbours, making the estimate quadratic in the valence (a
/// 100k-triangle fan took 6.9 s, 1M triangles over 120 s); with it a neighbourhood costs
/// O(points * MAX_EXPAND) whatever the valence. Vertices of valence <= 64 (every ordinary
/// mesh: the Utah teapot's poles have valence 40; UV spheres and cylinder caps up to 64
/// segments) are expanded completely, exactly as before the cap, so their results are
/// unchanged to the bit; 64 evenly spread ring points keep a hub's fit well-posed and balanced
/// (tests/valence.rs: a 512-valence UV-sphere pole within 1e-3 of 1/r).
pub const MAX_EXPAND: usize = 64;

/// Calls `f` on the neighbours of `u` that a neighbourhood expands through (all of them, or the
/// [`MAX_EXPAND`] sample of a high-valence vertex, in neighbour order); stops when `f` returns
/// false. Returns false if it was stopped.
#[inline(always)]
fn for_each_expanded(topo: &Topology, u: usize, mut f: impl FnMut(u32) -> bool) -> bool {
    let nb = topo.neighbors(u);
    if nb.len() <= MAX_EXPAND {
        for &w in nb {
            if !f(w) {
                return false;
            }
        }
    } else {
        for j in 0..MAX_EXPAND {
            if !f(nb[j * nb.len() / MAX_EXPAND]) {
                return false;
            }
        }
    }
    true
}

/// How many neighbours [`for_each_expanded`] visits for `u`.
#[inline]
fn expanded_len(topo: &Topology, u: usize) -> usize {
    topo.neighbors(u).len().min(MAX_EXPAND)
}

/// Reusable visited-set for neighbourhood growth: an open-addressing hash set of vertex
/// indices cleared in O(1) by bumping a generation stamp. Each slot is one u64
/// (stamp << 32 | vertex), so a probe is one load. Memory grows with the largest
/// neighbourhood seen (8 B per slot, load <= 1/2), not with the mesh.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    slots: Vec<u64>,
    stamp: u32,
    len: usize,
}

impl Scratch {
    /// An empty scratch; it grows to the largest neighbourhood gathered, then allocates no more.
    pub fn new() -> Self {
        Scratch::default()
    }

    fn clear(&mut self) {
        self.len = 0;
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.slots.iter_mut().for_each(|s| *s = 0);
            self.stamp = 1;
        }
        if self.slots.is_empty() {
            self.slots = vec![0; 64];
        }
    }

    /// Makes room for `extra` more inserts without rehashing mid-ring. `members` is
    /// everything inserted since the last clear.
    #[inline]
    fn reserve(&mut self, extra: usize, members: &[u32]) {
        if 2 * (self.len + extra) > self.slots.len() {
            let mut cap = self.slots.len().max(64);
            while 2 * (self.len + extra) > cap {
                cap *= 2;
            }
            self.slots = vec![0; cap];
            self.stamp = 1;
            self.len = 0;
            for &m in members {
                self.insert(m);
            }
        }
    }

    /// Inserts `v`; returns true if it was not present. Requires a prior [`Scratch::reserve`]
    /// covering this insert.
    #[inline]
    fn insert(&mut self, v: u32) -> bool {
        let mut set = self.view();
        let new = set.insert(v);
        self.len += set.added;
        new
    }

    /// The table with its stamp and mask in locals, for a run of inserts (a ring): stores into
    /// the slots cannot then force the compiler to reload them. Add `added` to `len` after.
    #[inline]
    fn view(&mut self) -> SetView<'_> {
        SetView {
            mask: self.slots.len() - 1,
            tag: u64::from(self.stamp) << 32,
            slots: &mut self.slots,
            added: 0,
        }
    }
}

/// A borrowed [`Scratch`] table (see [`Scratch::view`]).
struct SetView<'a> {
    slots: &'a mut [u64],
    mask: usize,
    tag: u64,
    added: usize,
}

impl SetView<'_> {
    /// [`Scratch::insert`]: the same probe sequence, so the same table contents.
    #[inline]
    fn insert(&mut self, v: u32) -> bool {
        // Fibonacci hashing; the table size is a power of two.
        let mut s = (v.wrapping_mul(0x9E37_79B9) ^ (v >> 15)) as usize & self.mask;
        let want = self.tag | u64::from(v);
        loop {
            let e = self.slots[s];
            if e & !0xFFFF_FFFF != self.tag {
                self.slots[s] = want;
                self.added += 1;
                return true;
            }
            if e == want {
                return false;
            }
            s = (s + 1) & self.mask;
        }
    }
}

/// Appends one ring: every not-yet-seen neighbour of `out[from..]`. Returns how many were added.
fn grow_ring(topo: &Topology, from: usize, out: &mut Vec<u32>, scratch: &mut Scratch) -> usize {
    let before = out.len();
    let candidates: usize = out[from..before]
        .iter()
        .map(|&u| expanded_len(topo, u as usize))
        .sum();
    scratch.reserve(candidates, out);
    let mut set = scratch.view();
    for i in from..before {
        let u = out[i] as usize;
        let go_on = for_each_expanded(topo, u, |w| {
            if set.insert(w) {
                out.push(w);
                if out.len() >= MAX_POINTS {
                    return false;
                }
            }
            true
        });
        if !go_on {
            break;
        }
    }
    scratch.len += set.added;
    out.len() - before
}

/// Adds rings beyond the current set until it holds at least `min_points` or stops growing.
fn top_up(
    topo: &Topology,
    mut ring_start: usize,
    min_points: usize,
    out: &mut Vec<u32>,
    scratch: &mut Scratch,
) {
    while out.len() < min_points && out.len() < MAX_POINTS {
        let start = out.len();
        if grow_ring(topo, ring_start, out, scratch) == 0 {
            break;
        }
        ring_start = start;
    }
}

/// Resets `out` and `scratch` to hold just `center`: the start of every neighbourhood.
fn start_at(center: usize, scratch: &mut Scratch, out: &mut Vec<u32>) {
    out.clear();
    scratch.clear();
    out.push(center as u32);
    scratch.reserve(1, &[]);
    scratch.insert(center as u32);
}

/// The vertices within `k` edge hops of `center` (centre first, then ring by ring, each ring
/// in neighbour-list order), topped up with further rings to at least `min_points` points if
/// the component allows.
///
/// Requires `k >= 1` (0 is treated as 1) and `center < topo.vertex_count()`. Writes at most
/// [`MAX_POINTS`] into `out` (cleared first). Cost: O(points * min(valence, [`MAX_EXPAND`]));
/// no allocation once `out`/`scratch` are warm.
pub fn k_ring(
    topo: &Topology,
    center: usize,
    k: u32,
    min_points: usize,
    scratch: &mut Scratch,
    out: &mut Vec<u32>,
) {
    start_at(center, scratch, out);
    let mut ring_start = 0;
    for _ in 0..k.max(1) {
        if out.len() >= MAX_POINTS {
            return;
        }
        let start = out.len();
        if grow_ring(topo, ring_start, out, scratch) == 0 {
            return;
        }
        ring_start = start;
    }
    top_up(topo, ring_start, min_points, out, scratch);
}

/// The vertices reachable from `center` over edges without leaving the ball of Euclidean
/// `radius` around it (centre first, breadth-first order), topped up with further rings to at
/// least `min_points` points if the component allows.
///
/// Requires `center < topo.vertex_count()`; a non-positive or NaN radius gives just the
/// centre before the top-up. Writes at most [`MAX_POINTS`] into `out` (cleared first).
/// Cost: O(points * min(valence, [`MAX_EXPAND`])).
pub fn metric_ball(
    topo: &Topology,
    positions: &[[f64; 3]],
    center: usize,
    radius: f64,
    min_points: usize,
    scratch: &mut Scratch,
    out: &mut Vec<u32>,
) {
    start_at(center, scratch, out);
    let c = positions[center];
    let r2 = radius * radius;
    let mut i = 0;
    // Rejected vertices stay in `scratch` so each is tested once; the top-up below re-reaches
    // them through `grow_ring`, which only sees what is not in the set, so clear and refill.
    // Rejected vertices are not in `out`, so reserve with slack: a rehash (which only
    // re-inserts `out`) may forget them, which just means testing them again.
    let mut rejected_any = false;
    while i < out.len() && out.len() < MAX_POINTS {
        let u = out[i] as usize;
        scratch.reserve(expanded_len(topo, u), out);
        for_each_expanded(topo, u, |w| {
            if scratch.insert(w) {
                let d = sub(positions[w as usize], c);
                if dot(d, d) <= r2 && out.len() < MAX_POINTS {
                    out.push(w);
                } else {
                    rejected_any = true;
                }
            }
            true
        });
        i += 1;
    }
    if out.len() < min_points && rejected_any {
        scratch.clear();
        scratch.reserve(out.len(), &[]);
        for &v in out.iter() {
            scratch.insert(v);
        }
        top_up(topo, 0, min_points, out, scratch);
    }
}

/// Most in-ball vertices [`metric_ball_sampled`] walks: bounds the cost of a ball that covers
/// most of a large mesh (the walk would make the estimate quadratic in the vertex count).
pub const MAX_WALK: usize = 64 * MAX_POINTS;

/// The vertices of [`metric_ball`]'s ball (reached over edges without leaving the Euclidean
/// ball of `radius`) for which `keep(vertex)` holds, centre first and always included: the
/// whole ball is walked breadth-first (at most [`MAX_WALK`] vertices), only kept vertices are
/// written to `out` (at most [`MAX_POINTS`]). With a keep rule that depends on the vertex
/// alone (a hash), neighbouring centres see the same subsample of a ball too large to fit
/// whole. `walked` is scratch (the in-ball vertices, cleared first). No top-up: callers use
/// it for balls known to hold many points. Cost: O(walked * min(valence, [`MAX_EXPAND`])).
#[allow(clippy::too_many_arguments)]
pub fn metric_ball_sampled(
    topo: &Topology,
    positions: &[[f64; 3]],
    center: usize,
    radius: f64,
    keep: impl Fn(u32) -> bool,
    scratch: &mut Scratch,
    walked: &mut Vec<u32>,
    out: &mut Vec<u32>,
) {
    start_at(center, scratch, walked);
    out.clear();
    out.push(center as u32);
    let c = positions[center];
    let r2 = radius * radius;
    let mut i = 0;
    while i < walked.len() && walked.len() < MAX_WALK && out.len() < MAX_POINTS {
        let u = walked[i] as usize;
        scratch.reserve(expanded_len(topo, u), walked);
        for_each_expanded(topo, u, |w| {
            if scratch.insert(w) {
                let d = sub(positions[w as usize], c);
                if dot(d, d) <= r2 && walked.len() < MAX_WALK {
                    walked.push(w);
                    if keep(w) && out.len() < MAX_POINTS {
                        out.push(w);
                    }
                }
            }
            true
        });
        i += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::TriMesh;

    /// A strip of n quads (2n triangles) along x: vertices (i, 0) and (i, 1).
    fn strip(n: u32) -> TriMesh {
        let mut p = Vec::new();
        for i in 0..=n {
            p.push([i as f64, 0.0, 0.0]);
            p.push([i as f64, 1.0, 0.0]);
        }
        let mut t = Vec::new();
        for i in 0..n {
            let (a, b, c, d) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
            t.push([a, c, b]);
            t.push([b, c, d]);
        }
        TriMesh::new(p, t)
    }

    #[test]
    fn rings_grow_by_hops_and_top_up() {
        let m = strip(10);
        let t = Topology::build(&m).unwrap();
        let (mut s, mut out) = (Scratch::new(), Vec::new());
        k_ring(&t, 0, 1, 0, &mut s, &mut out);
        assert_eq!(out, vec![0, 1, 2]);
        k_ring(&t, 0, 2, 0, &mut s, &mut out);
        let mut sorted = out.clone();
        sorted.sort();
        assert_eq!(sorted, vec![0, 1, 2, 3, 4]);
        k_ring(&t, 0, 1, 9, &mut s, &mut out);
        assert!(out.len() >= 9 && out[0] == 0);
        let mut d = out.clone();
        d.sort();
        d.dedup();
        assert_eq!(d.len(), out.len(), "no duplicates");
        // Whole component smaller than the request: stops, no infinite loop.
        k_ring(&t, 0, 1, 1000, &mut s, &mut out);
        assert_eq!(out.len(), 22);
    }

    #[test]
    fn ball_respects_radius_then_tops_up() {
        let m = strip(10);
        let t = Topology::build(&m).unwrap();
        let (mut s, mut out) = (Scratch::new(), Vec::new());
        metric_ball(&t, &m.positions, 0, 2.05, 0, &mut s, &mut out);
        for &v in &out {
            let p = m.positions[v as usize];
            assert!(p[0] * p[0] + p[1] * p[1] <= 2.05 * 2.05);
        }
        assert_eq!(out.len(), 5); // (0,0) (0,1) (1,0) (1,1) (2,0)
        metric_ball(&t, &m.positions, 0, 2.05, 8, &mut s, &mut out);
        assert!(out.len() >= 8);
        let mut d = out.clone();
        d.sort();
        d.dedup();
        assert_eq!(d.len(), out.len());
    }

    #[test]
    fn absurd_sizes_are_capped() {
        let m = strip(2000);
        let t = Topology::build(&m).unwrap();
        let (mut s, mut out) = (Scratch::new(), Vec::new());
        k_ring(&t, 0, u32::MAX, 0, &mut s, &mut out);
        assert_eq!(out.len(), MAX_POINTS);
        metric_ball(&t, &m.positions, 0, f64::INFINITY, 0, &mut s, &mut out);
        assert_eq!(out.len(), MAX_POINTS);
        k_ring(&t, 0, 1, usize::MAX, &mut s, &mut out);
        assert_eq!(out.len(), MAX_POINTS);
    }

    /// The k-ring by its definition, over a std hash set: rings in neighbour order, then the
    /// top-up, capped at MAX_POINTS.
    fn reference_k_ring(topo: &Topology, center: usize, k: u32, min: usize) -> Vec<u32> {
        let mut out = vec![center as u32];
        let mut seen = std::collections::HashSet::from([center as u32]);
        let (mut start, mut ring) = (0, 0);
        while out.len() < MAX_POINTS && (ring < k.max(1) || out.len() < min) {
            let before = out.len();
            'ring: for i in start..before {
                let mut stop = false;
                for_each_expanded(topo, out[i] as usize, |w| {
                    if seen.insert(w) {
                        out.push(w);
                        stop = out.len() >= MAX_POINTS;
                    }
                    !stop
                });
                if stop {
                    break 'ring;
                }
            }
            if out.len() == before {
                break;
            }
            (start, ring) = (before, ring + 1);
        }
        out
    }

    #[test]
    fn k_rings_are_the_definition_whatever_the_scratch_held() {
        // Regular, high-valence (fan hub > MAX_EXPAND) and boundary vertices; k-rings of every
        // size with balls in between on the same scratch (a ball leaves the set in its own state).
        let mut p = vec![[0.0, 0.0, 0.0]];
        let mut t = Vec::new();
        let n = 100u32;
        for i in 0..n {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            p.push([a.cos(), a.sin(), 0.0]);
            p.push([2.0 * a.cos(), 2.0 * a.sin(), 0.3]);
            let (r0, r1, o0, o1) = (
                1 + 2 * i,
                1 + 2 * ((i + 1) % n),
                2 + 2 * i,
                2 + 2 * ((i + 1) % n),
            );
            t.push([0, r0, r1]);
            t.push([r0, o0, r1]);
            if i % 7 != 0 {
                t.push([r1, o0, o1]);
            }
        }
        let fan = TriMesh::new(p, t);
        for m in [strip(40), fan] {
            let topo = Topology::build(&m).unwrap();
            let (mut s, mut out) = (Scratch::new(), Vec::new());
            for v in 0..m.positions.len() {
                for (k, min) in [(1, 0), (2, 0), (2, 9), (3, 0), (1, 70), (5, 12), (9, 0)] {
                    k_ring(&topo, v, k, min, &mut s, &mut out);
                    assert_eq!(
                        out,
                        reference_k_ring(&topo, v, k, min),
                        "v {v} k {k} min {min}"
                    );
                    metric_ball(&topo, &m.positions, v, 0.7, 20, &mut s, &mut out);
                }
            }
        }
    }

    #[test]
    fn scratch_survives_growth_over_many_queries() {
        let m = strip(300);
        let t = Topology::build(&m).unwrap();
        let (mut s, mut out) = (Scratch::new(), Vec::new());
        for v in 0..m.positions.len() {
            k_ring(&t, v, 40, 0, &mut s, &mut out);
            let mut d = out.clone();
            d.sort();
            d.dedup();
            assert_eq!(d.len(), out.len());
        }
    }
}
