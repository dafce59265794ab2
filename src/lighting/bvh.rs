//! A bounding-volume hierarchy over a triangle mesh, for the ray-traced references (ambient
//! occlusion, one-bounce inscattering, the preview's camera and shadow rays).
//!
//! Why hand-written and not a crate: the well-kept candidate, `bvh` 0.13 (svenstaro, on
//! nalgebra 0.35), builds a good SAH tree but its queries test the *infinite* ray against
//! boxes (no `t_max`, so a short AO ray visits every box along the whole line), return
//! candidate shapes (`traverse` allocates a `Vec` per ray) and leave the triangle test and
//! the any-hit early exit to the caller; AO, shadow and closest-hit queries are what this
//! code does 10^7 times per calibration. The tree here is ~250 lines: binned SAH build,
//! flat 32-byte nodes, ordered stack traversal with `t_max` culling and an any-hit exit.
//! Geometry is stored in f32 *relative to the bounding-box centre* (so a mesh far from the
//! origin keeps its precision; callers offset rays by 1e-4 x the diagonal, far above f32's
//! 6e-8 relative rounding).
//!
//! Guarantees: the build is sequential and depends on the input alone, so every query result
//! is identical across runs and thread counts; degenerate (zero-area) and non-finite
//! triangles are left out. Cost: build O(T log T); a query O(log T) expected.

/// One flat node: bounds, and either two children (`count == 0`, children at `first` and
/// `first + 1`) or a leaf of `count` triangles from `first` in the reordered arrays.
#[derive(Debug, Clone, Copy)]
struct Node {
    lo: [f32; 3],
    hi: [f32; 3],
    first: u32,
    count: u32,
}

/// A ray hit: distance along the (unit) direction, the triangle (input index) and the
/// barycentric coordinates `(u, v)` of corners 1 and 2 (corner 0 has `1 - u - v`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub triangle: u32,
    pub u: f32,
    pub v: f32,
}

/// One stored triangle: corner 0 and the two edges from it, together (36 bytes: one cache
/// line holds what the intersection test reads).
#[derive(Debug, Clone, Copy)]
struct Tri {
    v0: [f32; 3],
    e1: [f32; 3],
    e2: [f32; 3],
}

/// The hierarchy and its triangles (in leaf order).
#[derive(Debug, Clone)]
pub struct Bvh {
    nodes: Vec<Node>,
    tris: Vec<Tri>,
    /// Input triangle index of each stored triangle.
    index: Vec<u32>,
    /// Subtracted from every position before storing (bounding-box centre, f64).
    origin: [f64; 3],
    /// Triangle tests one query may make ([`test_budget`]).
    budget: u32,
}

/// Triangle tests one query may make over `t` stored triangles: far above what any ray on a
/// mesh whose triangles do not overlap needs (a ray meets O(sqrt T) leaves even when it grazes
/// a flat, dense surface), so results there are exact; it bounds what overlapping triangles
/// (a self-overlapping polygon's fan, which no box can separate) cost: without it every
/// ray tests every one of them.
fn test_budget(t: usize) -> u32 {
    (1024.0 + 16.0 * (t as f64).sqrt()).min(u32::MAX as f64) as u32
}

const LEAF_MAX: usize = 4;
const BINS: usize = 32;
const STACK: usize = 64;

fn sub3(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross3(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot3(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[derive(Clone, Copy)]
struct Bounds {
    lo: [f32; 3],
    hi: [f32; 3],
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        lo: [f32::INFINITY; 3],
        hi: [f32::NEG_INFINITY; 3],
    };
    fn grow(&mut self, p: [f32; 3]) {
        self.join(&Bounds { lo: p, hi: p });
    }
    /// Union (joining an empty bounds changes nothing).
    fn join(&mut self, b: &Bounds) {
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(b.lo[k]);
            self.hi[k] = self.hi[k].max(b.hi[k]);
        }
    }
    fn area(&self) -> f32 {
        let d = sub3(self.hi, self.lo);
        if d[0] < 0.0 {
            return 0.0;
        }
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }
}

impl Bvh {
    /// Builds the hierarchy over `triangles` of `positions` (indices must be in range; a
    /// triangle with a repeated index, zero area or a non-finite corner is skipped).
    pub fn build(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Bvh {
        let origin = centre(positions);
        let p32: Vec<[f32; 3]> = positions
            .iter()
            .map(|p| std::array::from_fn(|k| (p[k] - origin[k]) as f32))
            .collect();
        let mut items: Vec<(u32, Bounds, [f32; 3])> = Vec::with_capacity(triangles.len());
        // Coincident triangles (the same three corners, in any order) are one surface to a
        // ray: only the lowest-numbered is kept, so a soup of copies costs what one costs.
        let mut seen = std::collections::HashSet::new();
        for (i, t) in triangles.iter().enumerate() {
            let [a, b, c] = t.map(|v| p32[v as usize]);
            let n = cross3(sub3(b, a), sub3(c, a));
            if !(dot3(n, n) > 0.0 && dot3(n, n).is_finite()) {
                continue;
            }
            let mut corners = [a, b, c].map(|p| p.map(f32::to_bits));
            corners.sort_unstable();
            if !seen.insert(corners) {
                continue;
            }
            let mut bb = Bounds::EMPTY;
            [a, b, c].iter().for_each(|&p| bb.grow(p));
            let cen = std::array::from_fn(|k| (bb.lo[k] + bb.hi[k]) * 0.5);
            items.push((i as u32, bb, cen));
        }
        let mut nodes = Vec::with_capacity(2 * items.len() / LEAF_MAX + 1);
        nodes.push(Node {
            lo: [0.0; 3],
            hi: [0.0; 3],
            first: 0,
            count: 0,
        });
        if !items.is_empty() {
            let n = items.len();
            split(&mut nodes, 0, &mut items, 0, n);
        }
        let mut bvh = Bvh {
            nodes,
            tris: Vec::with_capacity(items.len()),
            index: Vec::with_capacity(items.len()),
            origin,
            budget: test_budget(items.len()),
        };
        for (i, _, _) in &items {
            let [a, b, c] = triangles[*i as usize].map(|v| p32[v as usize]);
            bvh.tris.push(Tri {
                v0: a,
                e1: sub3(b, a),
                e2: sub3(c, a),
            });
            bvh.index.push(*i);
        }
        bvh
    }

    /// Number of triangles stored (input triangles less the skipped ones).
    pub fn triangle_count(&self) -> usize {
        self.index.len()
    }

    /// A ray origin in the hierarchy's frame (f32, relative to the bounding-box centre).
    pub fn local(&self, p: [f64; 3]) -> [f32; 3] {
        std::array::from_fn(|k| (p[k] - self.origin[k]) as f32)
    }

    /// The nearest hit of the ray `o + t d` with `t_min < t < t_max` (`o` from [`Bvh::local`],
    /// `d` unit length), either side of a triangle; `None` if there is none. A ray whose
    /// candidates exceed the test budget (overlapping triangles only) gets the nearest hit
    /// among those it tested (`None` if none of them is hit).
    pub fn closest(&self, o: [f32; 3], d: [f32; 3], t_min: f32, t_max: f32) -> Option<Hit> {
        self.traverse(o, d, t_min, t_max, false).hit
    }

    /// Whether any triangle is hit with `t_min < t < t_max` (shadow / occlusion query; stops
    /// at the first hit found). A ray whose candidates exceed the test budget (overlapping
    /// triangles only) counts as occluded, as by clutter that dense.
    pub fn occluded(&self, o: [f32; 3], d: [f32; 3], t_min: f32, t_max: f32) -> bool {
        let q = self.traverse(o, d, t_min, t_max, true);
        q.hit.is_some() || q.exhausted
    }

    fn traverse(&self, o: [f32; 3], d: [f32; 3], t_min: f32, t_max: f32, any: bool) -> Query {
        let mut q = Query {
            hit: None,
            tests: 0,
            exhausted: false,
        };
        if self.index.is_empty() {
            return q;
        }
        // A zero component becomes 1e-30 so the inverse is finite: a ray lying in a box face
        // then gives 0 * 1e30 = 0, never 0 * inf = NaN.
        let inv: [f32; 3] = std::array::from_fn(|k| 1.0 / if d[k] == 0.0 { 1e-30 } else { d[k] });
        let mut best: Option<Hit> = None;
        let mut t_far = t_max;
        // Far children still to visit, with the distance at which the ray enters their box:
        // a popped child is skipped once a hit nearer than that entry is known (the same
        // test as re-intersecting its box with the shortened interval).
        let mut stack = [(0u32, 0f32); STACK];
        let mut sp = 0usize;
        let mut node = 0usize;
        if slab(&self.nodes[0], o, inv, t_min, t_far).is_none() {
            return q;
        }
        loop {
            let n = &self.nodes[node];
            if n.count > 0 {
                if q.tests + n.count > self.budget {
                    q.exhausted = true;
                    q.hit = best;
                    return q;
                }
                q.tests += n.count;
                for i in n.first as usize..(n.first + n.count) as usize {
                    if let Some((t, u, v)) = self.intersect(i, o, d, t_min, t_far) {
                        t_far = t;
                        best = Some(Hit {
                            t,
                            triangle: self.index[i],
                            u,
                            v,
                        });
                        if any {
                            q.hit = best;
                            return q;
                        }
                    }
                }
            } else {
                let (a, b) = (n.first as usize, n.first as usize + 1);
                let ta = slab(&self.nodes[a], o, inv, t_min, t_far);
                let tb = slab(&self.nodes[b], o, inv, t_min, t_far);
                match (ta, tb) {
                    (Some(x), Some(y)) => {
                        let (near, far, t_far_child) = if x <= y { (a, b, y) } else { (b, a, x) };
                        if sp < STACK {
                            stack[sp] = (far as u32, t_far_child);
                            sp += 1;
                        }
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next node still in front of the nearest hit.
            loop {
                if sp == 0 {
                    q.hit = best;
                    return q;
                }
                sp -= 1;
                let (c, t_enter) = stack[sp];
                if t_enter <= t_far {
                    node = c as usize;
                    break;
                }
            }
        }
    }

    /// Möller-Trumbore; hits on either side; `(t, u, v)` with `t_min < t < t_max`.
    #[inline]
    fn intersect(
        &self,
        i: usize,
        o: [f32; 3],
        d: [f32; 3],
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, f32, f32)> {
        let Tri { v0, e1, e2 } = self.tris[i];
        let p = cross3(d, e2);
        let det = dot3(e1, p);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv = 1.0 / det;
        let s = sub3(o, v0);
        let u = dot3(s, p) * inv;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let q = cross3(s, e1);
        let v = dot3(d, q) * inv;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let t = dot3(e2, q) * inv;
        (t > t_min && t < t_max).then_some((t, u, v))
    }
}

/// One query's answer and what it cost.
struct Query {
    hit: Option<Hit>,
    /// Triangle tests made.
    tests: u32,
    /// Stopped at the test budget before the answer was certain.
    exhausted: bool,
}

/// Entry distance of the ray into a node's box, if it meets the box within (t_min, t_max).
/// Plain comparisons instead of `f32::min`/`max`: those also order NaN, which costs three
/// extra instructions each in this, the hottest loop; no operand here is NaN (finite boxes,
/// finite origins, an inverse direction made finite by the caller), so the results are the
/// same.
#[inline]
fn slab(n: &Node, o: [f32; 3], inv: [f32; 3], t_min: f32, t_max: f32) -> Option<f32> {
    #[inline(always)]
    fn lesser(a: f32, b: f32) -> f32 {
        if a < b {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn greater(a: f32, b: f32) -> f32 {
        if a > b {
            a
        } else {
            b
        }
    }
    let mut t0 = t_min;
    let mut t1 = t_max;
    for k in 0..3 {
        let a = (n.lo[k] - o[k]) * inv[k];
        let b = (n.hi[k] - o[k]) * inv[k];
        t0 = greater(t0, lesser(a, b));
        t1 = lesser(t1, greater(a, b));
    }
    (t0 <= t1).then_some(t0)
}

fn centre(positions: &[[f64; 3]]) -> [f64; 3] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in positions.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if lo[0] > hi[0] {
        return [0.0; 3];
    }
    std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]))
}

/// Fills node `at` with items `lo..hi` (reordering them) and recurses: binned SAH over the
/// centroid bounds' longest axis; a leaf when small or when no split beats the leaf cost.
fn split(
    nodes: &mut Vec<Node>,
    at: usize,
    items: &mut [(u32, Bounds, [f32; 3])],
    lo: usize,
    hi: usize,
) {
    let mut bb = Bounds::EMPTY;
    let mut cb = Bounds::EMPTY;
    for it in &items[lo..hi] {
        bb.join(&it.1);
        cb.grow(it.2);
    }
    nodes[at].lo = bb.lo;
    nodes[at].hi = bb.hi;
    let n = hi - lo;
    let leaf = |nodes: &mut Vec<Node>| {
        nodes[at].first = lo as u32;
        nodes[at].count = n as u32;
    };
    if n <= LEAF_MAX {
        return leaf(nodes);
    }
    let ext = sub3(cb.hi, cb.lo);
    let axis = if ext[0] >= ext[1] && ext[0] >= ext[2] {
        0
    } else if ext[1] >= ext[2] {
        1
    } else {
        2
    };
    if ext[axis] <= 0.0 {
        // All centroids coincide: split in the middle of the list.
        return children(nodes, at, items, lo, lo + n / 2, hi);
    }
    let scale = BINS as f32 / ext[axis];
    let bin_of = |c: [f32; 3]| (((c[axis] - cb.lo[axis]) * scale) as usize).min(BINS - 1);
    let mut bins = [(Bounds::EMPTY, 0usize); BINS];
    for it in &items[lo..hi] {
        let b = bin_of(it.2);
        bins[b].0.join(&it.1);
        bins[b].1 += 1;
    }
    // Sweep: cost of splitting after bin i = A_left * N_left + A_right * N_right.
    let mut right_area = [0.0f32; BINS];
    let mut acc = Bounds::EMPTY;
    for i in (1..BINS).rev() {
        acc.join(&bins[i].0);
        right_area[i] = acc.area();
    }
    let (mut best, mut best_cost) = (usize::MAX, f32::INFINITY);
    let mut left = Bounds::EMPTY;
    let mut nl = 0usize;
    for i in 0..BINS - 1 {
        left.join(&bins[i].0);
        nl += bins[i].1;
        let nr = n - nl;
        if nl == 0 || nr == 0 {
            continue;
        }
        let cost = left.area() * nl as f32 + right_area[i + 1] * nr as f32;
        if cost < best_cost {
            best_cost = cost;
            best = i;
        }
    }
    // Leaf when no split is cheaper than testing every triangle (traversal cost ~1 test).
    if best == usize::MAX {
        return children(nodes, at, items, lo, lo + n / 2, hi);
    }
    // Stable partition keeps the order (and so the tree) a function of the input alone.
    let (mut l, mut r): (Vec<_>, Vec<_>) =
        items[lo..hi].iter().partition(|it| bin_of(it.2) <= best);
    let mid = lo + l.len();
    l.append(&mut r);
    items[lo..hi].copy_from_slice(&l);
    children(nodes, at, items, lo, mid, hi)
}

fn children(
    nodes: &mut Vec<Node>,
    at: usize,
    items: &mut [(u32, Bounds, [f32; 3])],
    lo: usize,
    mid: usize,
    hi: usize,
) {
    let first = nodes.len();
    let blank = Node {
        lo: [0.0; 3],
        hi: [0.0; 3],
        first: 0,
        count: 0,
    };
    nodes.push(blank);
    nodes.push(blank);
    nodes[at].first = first as u32;
    nodes[at].count = 0;
    split(nodes, first, items, lo, mid);
    split(nodes, first + 1, items, mid, hi);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{icosphere, Rng};

    /// Brute force over all triangles, for comparison.
    fn brute(b: &Bvh, o: [f32; 3], d: [f32; 3]) -> Option<f32> {
        (0..b.index.len())
            .filter_map(|i| b.intersect(i, o, d, 0.0, f32::INFINITY).map(|h| h.0))
            .fold(None, |m: Option<f32>, t| Some(m.map_or(t, |m| m.min(t))))
    }

    #[test]
    fn closest_hit_matches_brute_force() {
        let s = icosphere(3, 1.0);
        let b = Bvh::build(&s.mesh.positions, &s.mesh.triangles);
        assert_eq!(b.triangle_count(), s.mesh.triangles.len());
        let mut rng = Rng::new(7);
        for _ in 0..2000 {
            let o: [f32; 3] = std::array::from_fn(|_| (rng.uniform() * 4.0 - 2.0) as f32);
            let mut d: [f32; 3] = std::array::from_fn(|_| rng.normal() as f32);
            let l = dot3(d, d).sqrt();
            d.iter_mut().for_each(|x| *x /= l);
            let h = b.closest(o, d, 0.0, f32::INFINITY).map(|h| h.t);
            assert_eq!(h, brute(&b, o, d));
            assert_eq!(b.occluded(o, d, 0.0, f32::INFINITY), h.is_some());
        }
        // From the centre, every direction hits the unit sphere at t ~ 1 (chordal error).
        let h = b.closest([0.0; 3], [0.0, 0.0, 1.0], 0.0, 10.0).unwrap();
        assert!((h.t - 1.0).abs() < 0.01, "{}", h.t);
        assert!(!b.occluded([0.0; 3], [0.0, 0.0, 1.0], 0.0, 0.9));
    }

    fn unit(mut d: [f32; 3]) -> [f32; 3] {
        let l = dot3(d, d).sqrt();
        d.iter_mut().for_each(|x| *x /= l);
        d
    }

    #[test]
    fn coincident_copies_cost_what_one_triangle_costs() {
        let p = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let orders = [[0, 1, 2], [1, 2, 0], [2, 1, 0], [0, 2, 1]];
        let soup: Vec<[u32; 3]> = (0..20_000).map(|i| orders[i % 4]).collect();
        let b = Bvh::build(&p, &soup);
        assert_eq!(b.triangle_count(), 1);
        let o = b.local([0.25, 0.25, 1.0]);
        let h = b.closest(o, [0.0, 0.0, -1.0], 0.0, 10.0).unwrap();
        assert_eq!((h.triangle, h.t), (0, 1.0));
        assert_eq!(b.traverse(o, [0.0, 0.0, -1.0], 0.0, 10.0, false).tests, 1);
    }

    /// A polygon winding `turns` times around the unit circle, fanned from its first corner:
    /// `n - 2` triangles that overlap everywhere (no box separates them).
    fn self_overlapping_fan(n: usize, turns: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let p = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * turns * i as f64 / n as f64;
                [a.cos(), a.sin(), 0.0]
            })
            .collect();
        let t = (1..n as u32 - 1).map(|i| [0, i, i + 1]).collect();
        (p, t)
    }

    #[test]
    fn overlapping_triangles_cost_a_bounded_number_of_tests_per_ray() {
        let (p, t) = self_overlapping_fan(40_000, 997.0);
        let mut b = Bvh::build(&p, &t);
        let n = b.triangle_count();
        let mut rng = Rng::new(5);
        let rays: Vec<([f32; 3], [f32; 3])> = (0..200)
            .map(|_| {
                let o = [
                    (rng.uniform() - 0.5) as f32,
                    (rng.uniform() - 0.5) as f32,
                    2.0,
                ];
                let d = unit([(rng.uniform() - 0.5) as f32 * 0.2, 0.1, -1.0]);
                (o, d)
            })
            .collect();
        let worst = |b: &Bvh, any: bool| {
            rays.iter()
                .map(|&(o, d)| b.traverse(o, d, 0.0, 10.0, any).tests)
                .max()
                .unwrap()
        };
        let bound = test_budget(n);
        assert!(worst(&b, false) <= bound && worst(&b, true) <= bound);
        assert!(
            (bound as usize) < n / 4,
            "the budget bounds the cost: {bound} for {n}"
        );
        // What a ray reports is still a hit of the plane (the nearest among those tested),
        // and a ray that meets that many candidates counts as occluded.
        for &(o, d) in &rays {
            if let Some(h) = b.closest(o, d, 0.0, 10.0) {
                assert!((o[2] + h.t * d[2]).abs() < 1e-5);
            }
            assert!(b.occluded(o, d, 0.0, 10.0));
        }
        // Without the budget a closest-hit query tests most triangles of the fan.
        b.budget = u32::MAX;
        let unbounded = worst(&b, false);
        assert!(unbounded as usize > n / 8, "{unbounded} tests of {n}");
    }

    #[test]
    fn no_ray_on_a_mesh_without_overlaps_reaches_the_budget() {
        // A fine sphere and a dense flat grid seen at grazing angles: every answer is exact
        // (brute force) and the worst ray stays far below the budget.
        let s = icosphere(5, 1.0);
        let k = 300usize;
        let grid_p: Vec<[f64; 3]> = (0..k * k)
            .map(|i| [(i % k) as f64 / k as f64, (i / k) as f64 / k as f64, 0.0])
            .collect();
        let mut grid_t = Vec::new();
        for y in 0..k as u32 - 1 {
            for x in 0..k as u32 - 1 {
                let v = y * k as u32 + x;
                grid_t.push([v, v + 1, v + k as u32]);
                grid_t.push([v + 1, v + k as u32 + 1, v + k as u32]);
            }
        }
        let mut rng = Rng::new(9);
        for (p, t, grazing) in [
            (&s.mesh.positions, &s.mesh.triangles, false),
            (&grid_p, &grid_t, true),
        ] {
            let b = Bvh::build(p, t);
            let mut worst = 0;
            for _ in 0..2000 {
                let (o, d) = if grazing {
                    // Half of them in the plane itself: they cross every leaf on their way.
                    let h = if rng.uniform() < 0.5 { 0.0 } else { 1e-3 };
                    let o = [rng.uniform() as f32, -0.1, h * rng.uniform() as f32];
                    (o, unit([(rng.uniform() - 0.5) as f32, 1.0, -h]))
                } else {
                    let o: [f32; 3] = std::array::from_fn(|_| (rng.uniform() * 4.0 - 2.0) as f32);
                    (o, unit(std::array::from_fn(|_| rng.normal() as f32)))
                };
                let q = b.traverse(o, d, 0.0, f32::INFINITY, false);
                assert!(!q.exhausted);
                assert_eq!(q.hit.map(|h| h.t), brute(&b, o, d));
                worst = worst.max(q.tests);
            }
            assert!(worst * 4 < b.budget, "{worst} tests of {}", b.budget);
        }
    }

    #[test]
    fn degenerate_and_empty_inputs() {
        let p = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let b = Bvh::build(&p, &[[0, 1, 2], [0, 0, 1]]);
        assert_eq!(b.triangle_count(), 0);
        assert!(b.closest([0.0; 3], [0.0, 0.0, 1.0], 0.0, 1.0).is_none());
        let e = Bvh::build(&[], &[]);
        assert!(!e.occluded([0.0; 3], [1.0, 0.0, 0.0], 0.0, 1.0));
    }
}
