//! A bounding-volume hierarchy over a triangle mesh, for the ray-traced references (ambient
//! occlusion, one-bounce inscattering, the preview's camera and shadow rays), and its sibling
//! [`NearestBvh`], the closest point on a triangle soup (values carried between meshes).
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
    /// Distance along the unit ray direction, in the units of the positions.
    pub t: f32,
    /// The hit triangle's index in the input.
    pub triangle: u32,
    /// Barycentric weight of corner 1.
    pub u: f32,
    /// Barycentric weight of corner 2.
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

/// The closest point of a triangle soup to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// The triangle's index in the input.
    pub triangle: u32,
    /// Barycentric weights of the triangle's corners 0, 1, 2 (in the input's order; each in
    /// `[0, 1]`, summing to 1 within rounding).
    pub weights: [f64; 3],
    /// The closest point, in the input's frame.
    pub point: [f64; 3],
    /// Distance from the query point to `point`.
    pub distance: f64,
}

/// Closest-point queries over a triangle soup: the [`Bvh`]'s SAH tree over f64 corners
/// (relative to the bounding-box centre) with f32 boxes rounded outwards, so a box's distance
/// is a true lower bound and every answer is the exact minimum of [`closest_on_triangle`]
/// over the stored triangles; ties go to the lowest triangle index, so the answer does not
/// depend on the tree. Unlike [`Bvh`] it keeps zero-area triangles (a segment or a point is
/// still surface a query can be nearest to); a triangle with a non-finite corner is left out,
/// and a coincident copy (the same corners in any order) is left out for its lowest-numbered
/// original. Cost: build O(T log T); a query O(log T) expected for a point near the surface.
#[derive(Debug, Clone)]
pub struct NearestBvh {
    nodes: Vec<Node>,
    /// Corners of each stored triangle, relative to `origin`, in leaf order.
    tris: Vec<[[f64; 3]; 3]>,
    /// Input triangle index of each stored triangle.
    index: Vec<u32>,
    origin: [f64; 3],
}

/// The largest f32 at or below `x` (an outward-rounded box bound): `x as f32` rounds to the
/// nearest, so stepping one relative epsilon (plus the smallest normal, for zero) below it
/// lands at or below `x`.
fn f32_below(x: f64) -> f32 {
    let f = x as f32;
    f - (f.abs() * f32::EPSILON + f32::MIN_POSITIVE)
}

fn f32_above(x: f64) -> f32 {
    -f32_below(-x)
}

fn sub64(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot64(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross64(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl NearestBvh {
    /// Builds the tree over `triangles` of `positions` (indices must be in range).
    pub fn build(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> NearestBvh {
        let origin = centre(positions);
        let mut items: Vec<(u32, Bounds, [f32; 3])> = Vec::with_capacity(triangles.len());
        let mut seen = std::collections::HashSet::new();
        for (i, t) in triangles.iter().enumerate() {
            let c = t.map(|v| positions[v as usize]);
            if !c.iter().flatten().all(|x| x.is_finite()) {
                continue;
            }
            let mut key = c.map(|p| p.map(f64::to_bits));
            key.sort_unstable();
            if !seen.insert(key) {
                continue;
            }
            let local = c.map(|p| sub64(p, origin));
            let mut bb = Bounds::EMPTY;
            for p in &local {
                bb.join(&Bounds {
                    lo: p.map(f32_below),
                    hi: p.map(f32_above),
                });
            }
            let cen = std::array::from_fn(|k| (bb.lo[k] + bb.hi[k]) * 0.5);
            items.push((i as u32, bb, cen));
        }
        let mut nodes = vec![Node {
            lo: [0.0; 3],
            hi: [0.0; 3],
            first: 0,
            count: 0,
        }];
        if !items.is_empty() {
            let n = items.len();
            split(&mut nodes, 0, &mut items, 0, n);
        }
        let tris = items
            .iter()
            .map(|(i, _, _)| triangles[*i as usize].map(|v| sub64(positions[v as usize], origin)))
            .collect();
        let index = items.iter().map(|(i, _, _)| *i).collect();
        NearestBvh {
            nodes,
            tris,
            index,
            origin,
        }
    }

    /// Number of triangles stored (input triangles less the skipped ones).
    pub fn triangle_count(&self) -> usize {
        self.index.len()
    }

    /// The closest point on the stored triangles to `p`; `None` when nothing is stored or `p`
    /// is not finite.
    pub fn nearest(&self, p: [f64; 3]) -> Option<Nearest> {
        if self.index.is_empty() || !p.iter().all(|x| x.is_finite()) {
            return None;
        }
        let q = sub64(p, self.origin);
        // (squared distance, stored position, weights): the least (distance, input index).
        let mut best: Option<(f64, usize, [f64; 3])> = None;
        let mut best_d2 = f64::INFINITY;
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        stack.push((0, box_distance2(&self.nodes[0], q)));
        while let Some((node, bound)) = stack.pop() {
            // Strictly farther only: a box at the best distance may hold a lower index.
            if bound > best_d2 {
                continue;
            }
            let n = &self.nodes[node as usize];
            if n.count > 0 {
                for i in n.first as usize..(n.first + n.count) as usize {
                    let (d2, w) = closest_on_triangle(q, self.tris[i]);
                    let better = match best {
                        None => true,
                        Some((b, j, _)) => d2 < b || (d2 == b && self.index[i] < self.index[j]),
                    };
                    if better {
                        best = Some((d2, i, w));
                        best_d2 = d2;
                    }
                }
            } else {
                let (a, b) = (n.first, n.first + 1);
                let da = box_distance2(&self.nodes[a as usize], q);
                let db = box_distance2(&self.nodes[b as usize], q);
                // The nearer child is visited first (pushed last).
                if da <= db {
                    stack.extend([(b, db), (a, da)]);
                } else {
                    stack.extend([(a, da), (b, db)]);
                }
            }
        }
        best.map(|(d2, i, w)| {
            let [a, b, c] = self.tris[i];
            let point =
                std::array::from_fn(|k| self.origin[k] + (w[0] * a[k] + w[1] * b[k] + w[2] * c[k]));
            Nearest {
                triangle: self.index[i],
                weights: w,
                point,
                distance: d2.sqrt(),
            }
        })
    }
}

/// Squared distance from `q` to a node's box (0 inside), in f64 (the f32 bounds are exact
/// in f64).
fn box_distance2(n: &Node, q: [f64; 3]) -> f64 {
    let d: [f64; 3] =
        std::array::from_fn(|k| (n.lo[k] as f64 - q[k]).max(q[k] - n.hi[k] as f64).max(0.0));
    dot64(d, d)
}

/// Squared distance from `p` to the segment `a b` and the parameter of its closest point
/// (0 for a zero-length segment).
fn closest_on_segment(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> (f64, f64) {
    let ab = sub64(b, a);
    let ap = sub64(p, a);
    let len2 = dot64(ab, ab);
    let t = if len2 > 0.0 {
        (dot64(ap, ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = std::array::from_fn(|k| ap[k] - t * ab[k]);
    (dot64(d, d), t)
}

/// Squared distance from `p` to the triangle `[a, b, c]` and the barycentric weights of its
/// closest point. The projection onto the plane when it falls inside, else the nearest of
/// the three edges (the minimum over a triangle lies inside or on its boundary); a
/// zero-area or needle triangle (its plane not defined to 1e-12 of its edges) is its edges
/// alone, so every answer is finite.
pub fn closest_on_triangle(p: [f64; 3], [a, b, c]: [[f64; 3]; 3]) -> (f64, [f64; 3]) {
    let ab = sub64(b, a);
    let ac = sub64(c, a);
    let ap = sub64(p, a);
    let n = cross64(ab, ac);
    let nn = dot64(n, n);
    if nn > 1e-12 * dot64(ab, ab) * dot64(ac, ac) && nn.is_finite() {
        let v = dot64(cross64(ap, ac), n) / nn;
        let w = dot64(cross64(ab, ap), n) / nn;
        if v >= 0.0 && w >= 0.0 && v + w <= 1.0 {
            let d = std::array::from_fn(|k| ap[k] - v * ab[k] - w * ac[k]);
            return (dot64(d, d), [1.0 - v - w, v, w]);
        }
    }
    let (dab, t_ab) = closest_on_segment(p, a, b);
    let (dbc, t_bc) = closest_on_segment(p, b, c);
    let (dca, t_ca) = closest_on_segment(p, c, a);
    let mut best = (dab, [1.0 - t_ab, t_ab, 0.0]);
    if dbc < best.0 {
        best = (dbc, [0.0, 1.0 - t_bc, t_bc]);
    }
    if dca < best.0 {
        best = (dca, [t_ca, 0.0, 1.0 - t_ca]);
    }
    best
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
    /// Brute force: the least (squared distance, input index) over every triangle with
    /// finite corners.
    fn nearest_brute(p: &[[f64; 3]], t: &[[u32; 3]], q: [f64; 3]) -> (u32, f64, [f64; 3]) {
        let o = centre(p);
        let ql = sub64(q, o);
        let mut best = (u32::MAX, f64::INFINITY, [0.0; 3]);
        for (i, tri) in t.iter().enumerate() {
            let (d2, w) = closest_on_triangle(ql, tri.map(|v| sub64(p[v as usize], o)));
            if d2 < best.1 {
                best = (i as u32, d2, w);
            }
        }
        best
    }

    fn random_point(rng: &mut Rng, half: f64, at: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|k| at[k] + (rng.uniform() * 2.0 - 1.0) * half)
    }

    #[test]
    fn nearest_matches_brute_force_exactly() {
        // A sphere, a random noisy one and an offset copy 1e4 from the origin: the tree's
        // answer is the brute-force minimum bit for bit (triangle, weights, distance).
        let mut noisy = icosphere(3, 1.0);
        crate::mesh::shapes::add_normal_noise(&mut noisy, 0.3, 3);
        let mut far = icosphere(2, 1.0).mesh;
        far.positions.iter_mut().for_each(|p| p[0] += 1e4);
        let mut rng = Rng::new(11);
        for (mesh, at) in [
            (icosphere(3, 1.0).mesh, [0.0; 3]),
            (noisy.mesh, [0.0; 3]),
            (far, [1e4, 0.0, 0.0]),
        ] {
            let b = NearestBvh::build(&mesh.positions, &mesh.triangles);
            assert_eq!(b.triangle_count(), mesh.triangles.len());
            for i in 0..1500 {
                // Near the surface, inside, and far outside.
                let half = [1.2, 0.5, 6.0][i % 3];
                let q = random_point(&mut rng, half, at);
                let n = b.nearest(q).unwrap();
                let (t, d2, w) = nearest_brute(&mesh.positions, &mesh.triangles, q);
                assert_eq!((n.triangle, n.weights, n.distance), (t, w, d2.sqrt()));
                let x: [f64; 3] = std::array::from_fn(|k| q[k] - n.point[k]);
                assert!((dot64(x, x).sqrt() - n.distance).abs() <= 1e-9 * (1.0 + n.distance));
            }
        }
    }

    #[test]
    fn closest_on_triangle_is_the_minimum_over_the_triangle() {
        // Against a dense barycentric sampling of random triangles, from random points: never
        // farther than the best sample, never nearer than the sampling's resolution allows.
        let mut rng = Rng::new(4);
        let k = 200;
        for _ in 0..200 {
            let c: [[f64; 3]; 3] = std::array::from_fn(|_| random_point(&mut rng, 1.0, [0.0; 3]));
            let p = random_point(&mut rng, 2.0, [0.0; 3]);
            let (d2, w) = closest_on_triangle(p, c);
            assert!(w.iter().all(|x| (0.0..=1.0).contains(x)));
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            let at = |w: [f64; 3]| -> f64 {
                let x: [f64; 3] = std::array::from_fn(|j| {
                    p[j] - (w[0] * c[0][j] + w[1] * c[1][j] + w[2] * c[2][j])
                });
                dot64(x, x)
            };
            assert!((at(w) - d2).abs() < 1e-12 * (1.0 + d2));
            let mut sampled = f64::INFINITY;
            for i in 0..=k {
                for j in 0..=k - i {
                    let (u, v) = (i as f64 / k as f64, j as f64 / k as f64);
                    sampled = sampled.min(at([1.0 - u - v, u, v]));
                }
            }
            let edge = (0..3)
                .map(|e| dot64(sub64(c[e], c[(e + 1) % 3]), sub64(c[e], c[(e + 1) % 3])).sqrt())
                .fold(0.0, f64::max);
            assert!(d2 <= sampled + 1e-12, "{d2} > {sampled}");
            assert!(
                sampled.sqrt() - d2.sqrt() <= edge / k as f64,
                "{d2} vs {sampled}"
            );
        }
    }

    #[test]
    fn nearest_on_degenerate_triangles_is_finite_and_exact() {
        // Segments (collinear corners, a repeated index), a point and a needle: each is the
        // set of points it spans, and the weights reproduce the closest point.
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [5.0, 5.0, 5.0],
            [0.0, 3.0, 0.0],
            [1.0, 3.0, 1e-9],
            [2.0, 3.0, 0.0],
        ];
        let t = [[0, 1, 2], [0, 0, 1], [3, 3, 3], [4, 5, 6]];
        let b = NearestBvh::build(&p, &t);
        assert_eq!(b.triangle_count(), 4);
        let mut rng = Rng::new(2);
        for _ in 0..3000 {
            let q = random_point(&mut rng, 6.0, [1.0, 1.0, 1.0]);
            let n = b.nearest(q).unwrap();
            let (tri, d2, w) = nearest_brute(&p, &t, q);
            assert_eq!((n.triangle, n.weights, n.distance), (tri, w, d2.sqrt()));
            assert!(n.weights.iter().chain(&n.point).all(|x| x.is_finite()));
            // The exact distance to the union of the three segments and the point.
            let seg = |a: [f64; 3], c: [f64; 3]| closest_on_segment(q, a, c).0.sqrt();
            let exact = [
                seg(p[0], p[2]),
                seg(p[3], p[3]),
                seg(p[4], p[5]),
                seg(p[5], p[6]),
                seg(p[4], p[6]),
            ]
            .into_iter()
            .fold(f64::INFINITY, f64::min);
            assert!(
                (n.distance - exact).abs() < 1e-9,
                "{} vs {exact}",
                n.distance
            );
        }
        // Non-finite corners are left out; nothing stored, or a non-finite query, is `None`.
        let bad = NearestBvh::build(&[[f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0]], &[[0, 1, 1]]);
        assert_eq!(bad.triangle_count(), 0);
        assert!(bad.nearest([0.0; 3]).is_none());
        assert!(b.nearest([f64::NAN, 0.0, 0.0]).is_none());
        assert!(NearestBvh::build(&[], &[]).nearest([0.0; 3]).is_none());
    }

    #[test]
    fn nearest_ties_go_to_the_lowest_index() {
        // A flat grid queried exactly above its vertices (up to six triangles tie) and a
        // soup of coincident copies: the lowest-numbered triangle, as the brute force finds.
        let k = 20usize;
        let p: Vec<[f64; 3]> = (0..k * k)
            .map(|i| [(i % k) as f64, (i / k) as f64, 0.0])
            .collect();
        let mut t = Vec::new();
        for y in 0..k as u32 - 1 {
            for x in 0..k as u32 - 1 {
                let v = y * k as u32 + x;
                t.push([v, v + 1, v + k as u32]);
                t.push([v + 1, v + k as u32 + 1, v + k as u32]);
            }
        }
        let b = NearestBvh::build(&p, &t);
        for v in &p {
            let q = [v[0], v[1], 0.5];
            let n = b.nearest(q).unwrap();
            assert_eq!(n.triangle, nearest_brute(&p, &t, q).0);
            assert_eq!(n.distance, 0.5);
        }
        let tri = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let soup: Vec<[u32; 3]> = (0..5000).map(|i| [[1, 2, 0], [0, 1, 2]][i % 2]).collect();
        let b = NearestBvh::build(&tri, &soup);
        assert_eq!(b.triangle_count(), 1);
        assert_eq!(b.nearest([0.25, 0.25, 1.0]).unwrap().triangle, 0);
    }
}
