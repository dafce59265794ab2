//! Triangulation of one planar-ish polygon (an OBJ n-gon) by constrained Delaunay (spade) in its
//! best-fit plane, keeping only the triangles inside the polygon.
//!
//! Why not a fan: a fan from corner 0 is only correct for convex polygons; for an L-shape or a star
//! it emits triangles outside the outline (and overlapping ones), which is wrong geometry and
//! wrong curvature. The constrained Delaunay triangulation of the corners with every polygon edge
//! as a constraint contains the polygon's edges, so each of its faces is entirely inside or
//! entirely outside; inside is decided by crossing parity from the outer face.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use spade::handles::{FixedFaceHandle, PossiblyOuterTag};
use spade::{
    ConstrainedDelaunayTriangulation, HierarchyHintGenerator, HintGenerator, Point2, Triangulation,
};
use std::collections::HashMap;

/// How a polygon was triangulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PolygonOutcome {
    /// Already a triangle: passed through as given.
    Triangle,
    /// Constrained Delaunay in the best-fit plane; triangles cover exactly the polygon.
    Cdt,
    /// Triangulated as a fan from corner 0 because the polygon's projection onto its best-fit
    /// plane is self-intersecting (or otherwise not a simple outline); see [`FallbackReason`].
    Fan(FallbackReason),
    /// No triangles: fewer than three distinct corners, or all corners on one line (zero area).
    Degenerate,
}

/// Why a polygon could not be triangulated by CDT and fell back to a fan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FallbackReason {
    /// Two edges of the projected outline cross (self-intersecting or strongly non-planar).
    SelfIntersecting,
    /// The inside triangles' area differs from the outline's area (e.g. overlapping windings).
    AreaMismatch,
    /// spade refused a coordinate (cannot happen for finite input; kept so nothing panics).
    Numeric,
}

impl std::fmt::Display for FallbackReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FallbackReason::SelfIntersecting => "self-intersecting outline in its best-fit plane",
            FallbackReason::AreaMismatch => "triangulated area differs from outline area",
            FallbackReason::Numeric => "coordinates rejected by the triangulator",
        })
    }
}

/// Relative tolerance below which a polygon's extent (normal length, spread) counts as zero.
const DEGENERATE_REL: f64 = 1e-12;
/// Relative tolerance for "inside triangles cover the outline's area".
const AREA_REL: f64 = 1e-9;

/// Triangulates the polygon with the given corners (in order, any winding, any count).
///
/// Appends triangles as indices into `corners` to `out`, wound like the polygon (counter-clockwise
/// about its Newell normal, so an OBJ front face stays a front face). Requires finite coordinates.
/// Triangles (3 corners) are appended unchanged; for more corners see [`PolygonOutcome`]: a simple
/// polygon with m distinct corners gives m - 2 triangles whose area equals the outline's area.
/// Repeated corners (same position) and keyhole outlines (an edge walked twice) are handled.
/// Cost: O(n log n) expected for n corners, allocating one small triangulation per call.
pub fn triangulate_polygon(corners: &[[f64; 3]], out: &mut Vec<[u32; 3]>) -> PolygonOutcome {
    let n = corners.len();
    if n < 3 {
        return PolygonOutcome::Degenerate;
    }
    if n == 3 {
        out.push([0, 1, 2]);
        return PolygonOutcome::Triangle;
    }
    let Some(points) = project_to_best_fit_plane(corners) else {
        return PolygonOutcome::Degenerate;
    };
    match cdt_inside_triangles(&points) {
        Ok(tris) if tris.is_empty() => PolygonOutcome::Degenerate,
        Ok(tris) => {
            out.extend(tris);
            PolygonOutcome::Cdt
        }
        Err(reason) => {
            fan(n, out);
            PolygonOutcome::Fan(reason)
        }
    }
}

/// Fan from corner 0, skipping triangles that repeat a corner index (the conventional importer
/// behaviour, used only as a fallback).
fn fan(n: usize, out: &mut Vec<[u32; 3]>) {
    for i in 1..n - 1 {
        out.push([0, i as u32, (i + 1) as u32]);
    }
}

/// Projects the corners to 2D in the polygon's best-fit plane, centred and scaled to unit extent.
///
/// The plane normal is Newell's (robust for non-planar and concave polygons, and oriented by the
/// winding); when it vanishes (zero net area, e.g. a figure eight) the PCA plane is used instead.
/// Returns None when the corners span no plane (all on a line or a point).
/// The returned outline is counter-clockwise when the polygon winds counter-clockwise about the
/// normal; with the PCA normal the orientation is arbitrary (callers use signed area).
pub fn project_to_best_fit_plane(corners: &[[f64; 3]]) -> Option<Vec<[f64; 2]>> {
    let n = corners.len() as f64;
    let mut c = Vector3::zeros();
    for p in corners {
        c += Vector3::from(*p);
    }
    c /= n;
    let local: Vec<Vector3<f64>> = corners.iter().map(|p| Vector3::from(*p) - c).collect();
    let extent = local.iter().map(|p| p.amax()).fold(0.0, f64::max);
    if extent == 0.0 || !extent.is_finite() {
        return None;
    }
    let local: Vec<Vector3<f64>> = local.iter().map(|p| p / extent).collect();

    // Newell normal: twice the vector area of the (unit-extent) polygon.
    let mut newell = Vector3::zeros();
    for i in 0..local.len() {
        let a = local[i];
        let b = local[(i + 1) % local.len()];
        newell += a.cross(&b);
    }
    let normal = if newell.norm() > DEGENERATE_REL {
        newell.normalize()
    } else {
        let mut cov = Matrix3::zeros();
        for p in &local {
            cov += p * p.transpose();
        }
        let eig = SymmetricEigen::new(cov);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
        // Second-largest spread ~ 0: the corners lie on a line.
        if eig.eigenvalues[order[1]] <= DEGENERATE_REL * DEGENERATE_REL {
            return None;
        }
        eig.eigenvectors.column(order[0]).into_owned()
    };
    // Right-handed basis (u, v, normal): a polygon winding CCW about the normal is CCW in (u, v).
    let helper = if normal.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = helper.cross(&normal).normalize();
    let v = normal.cross(&u);
    Some(local.iter().map(|p| [p.dot(&u), p.dot(&v)]).collect())
}

/// Twice the signed area of a 2D outline (shoelace), positive when counter-clockwise.
fn signed_area2(points: &[[f64; 2]]) -> f64 {
    let mut s = 0.0;
    for i in 0..points.len() {
        let a = points[i];
        let b = points[(i + 1) % points.len()];
        s += a[0] * b[1] - a[1] * b[0];
    }
    s
}

/// Constrained Delaunay triangulation of a 2D outline; returns the faces inside it as corner
/// indices, wound like the outline. Err when the outline is not simple.
fn cdt_inside_triangles(points: &[[f64; 2]]) -> Result<Vec<[u32; 3]>, FallbackReason> {
    cdt_inside_triangles_with(points, points.len() > INCREMENTAL_MAX)
}

/// [`cdt_inside_triangles`] with the construction chosen by the caller (`randomized`).
fn cdt_inside_triangles_with(
    points: &[[f64; 2]],
    randomized: bool,
) -> Result<Vec<[u32; 3]>, FallbackReason> {
    if randomized {
        match constrain_randomized(points)? {
            Some((cdt, corner_of_vertex, walks)) => {
                inside_triangles(&cdt, &corner_of_vertex, &walks, points)
            }
            None => Ok(Vec::new()), // every corner on one line
        }
    } else {
        let (cdt, corner_of_vertex, walks) = constrain_incrementally(points)?;
        inside_triangles(&cdt, &corner_of_vertex, &walks, points)
    }
}

/// The faces of a constrained triangulation of the outline `points` that lie inside it, as
/// corner indices wound like the outline: parity of the walked edges crossed from the outer
/// face. Err when their area is not the outline's (overlapping windings).
fn inside_triangles<L: HintGenerator<f64>>(
    cdt: &ConstrainedDelaunayTriangulation<Point2<f64>, (), (), (), L>,
    corner_of_vertex: &[u32],
    walks: &Walks,
    points: &[[f64; 2]],
) -> Result<Vec<[u32; 3]>, FallbackReason> {
    if cdt.num_inner_faces() == 0 {
        return Ok(Vec::new()); // all corners on a line after projection
    }
    let flips = |from: usize, to: usize| walks.get(&ordered(from, to)).is_some_and(|c| c % 2 == 1);

    // Parity flood fill over faces, starting outside (parity 0) from the outer face.
    let mut inside: Vec<Option<bool>> = vec![None; cdt.num_all_faces()];
    let outer: FixedFaceHandle<PossiblyOuterTag> = cdt.outer_face().fix();
    inside[outer.index()] = Some(false);
    let mut stack = vec![outer];
    while let Some(f) = stack.pop() {
        let parity = inside[f.index()].unwrap_or(false);
        let face = cdt.face(f);
        let edges: Vec<_> = match face.as_inner() {
            Some(inner) => inner.adjacent_edges().to_vec(),
            // The outer face borders the convex hull edges.
            None => cdt
                .directed_edges()
                .filter(|e| e.face().is_outer())
                .collect(),
        };
        for e in edges {
            let across = e.rev().face();
            if inside[across.fix().index()].is_some() {
                continue;
            }
            let [a, b] = e.vertices();
            let p = parity ^ flips(a.fix().index(), b.fix().index());
            inside[across.fix().index()] = Some(p);
            stack.push(across.fix());
        }
    }

    let outline_area2 = signed_area2(points);
    let reverse = outline_area2 < 0.0;
    let mut tris = Vec::new();
    let mut inside_area2 = 0.0;
    for face in cdt.inner_faces() {
        if inside[face.fix().index()] != Some(true) {
            continue;
        }
        let [a, b, c] = face.vertices().map(|v| corner_of_vertex[v.fix().index()]);
        inside_area2 += 2.0 * face.area();
        // spade's faces are CCW; keep the outline's winding.
        tris.push(if reverse { [a, c, b] } else { [a, b, c] });
    }
    if (inside_area2 - outline_area2.abs()).abs() > AREA_REL * outline_area2.abs().max(1e-300)
        && !tris.is_empty()
    {
        return Err(FallbackReason::AreaMismatch);
    }
    if tris.is_empty() && outline_area2.abs() > DEGENERATE_REL {
        return Err(FallbackReason::AreaMismatch);
    }
    Ok(tris)
}

/// Polygons with up to this many corners insert corners and then edges one by one in outline
/// order (the triangulation every existing output was made with); larger ones in a shuffled
/// order ([`constrain_randomized`]). In outline order each corner is located by walking from
/// the previous one (O(sqrt(n)) per corner for scattered outlines: a 300k-corner
/// self-intersecting n-gon took 22-26 s), and collinear corners inserted before the first
/// triangle cost O(k log k) each.
const INCREMENTAL_MAX: usize = 256;

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;
/// How often the outline walks each CDT edge (vertex index pair, smaller first). An edge flips
/// inside/outside only if the outline walks it an odd number of times: a keyhole's bridge is
/// walked twice and separates nothing.
type Walks = HashMap<(usize, usize), u32>;
/// The constrained triangulation, the first corner of every CDT vertex (coincident corners
/// share one vertex) and the walks of its edges.
type Constrained = (Cdt, Vec<u32>, Walks);

/// Inserts the corners one by one in outline order (coincident corners merge), then each
/// outline edge as a constraint (split where it passes through a corner).
fn constrain_incrementally(points: &[[f64; 2]]) -> Result<Constrained, FallbackReason> {
    let mut cdt = Cdt::new();
    let mut handles = Vec::with_capacity(points.len());
    let mut corner_of_vertex: Vec<u32> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let h = cdt
            .insert(Point2::new(p[0], p[1]))
            .map_err(|_| FallbackReason::Numeric)?;
        if h.index() >= corner_of_vertex.len() {
            corner_of_vertex.resize(h.index() + 1, u32::MAX);
        }
        if corner_of_vertex[h.index()] == u32::MAX {
            corner_of_vertex[h.index()] = i as u32;
        }
        handles.push(h);
    }
    let mut walks = Walks::new();
    if cdt.num_inner_faces() == 0 {
        return Ok((cdt, corner_of_vertex, walks));
    }
    for i in 0..handles.len() {
        let (a, b) = (handles[i], handles[(i + 1) % handles.len()]);
        if a == b {
            continue; // repeated corner: zero-length edge
        }
        let edges = cdt.try_add_constraint(a, b);
        if edges.is_empty() {
            return Err(FallbackReason::SelfIntersecting);
        }
        for e in edges {
            let [from, to] = cdt.directed_edge(e).vertices();
            let key = ordered(from.fix().index(), to.fix().index());
            *walks.entry(key).or_insert(0) += 1;
        }
    }
    Ok((cdt, corner_of_vertex, walks))
}

/// The hierarchy-located triangulation of [`constrain_randomized`].
type RandomizedCdt =
    ConstrainedDelaunayTriangulation<Point2<f64>, (), (), (), HierarchyHintGenerator<f64>>;

/// The same triangulation problem in O(n log n) expected for any outline: randomized
/// incremental construction. The distinct corner positions (equal coordinates, -0 = +0, share
/// a vertex) are inserted three non-collinear ones first, then in a fixed pseudo-random order,
/// each located through spade's point hierarchy (O(log n) expected), with O(1) expected flips
/// per insertion (Clarkson and Shor) whatever the corners' arrangement; then every outline edge
/// walked an odd number of times is added as a constraint. spade's bulk loader is not used: it
/// sweeps around a centre, which is quadratic on corners along lines or rays through it
/// (n - 1 corners on a line and an apex: 31 s for 100k), and so is any insertion order that
/// starts with a long collinear run. None when every corner lies on one line. Err when a
/// constraint crosses another (the outline is not simple).
fn constrain_randomized(
    points: &[[f64; 2]],
) -> Result<Option<(RandomizedCdt, Vec<u32>, Walks)>, FallbackReason> {
    let key = |p: &[f64; 2]| [(p[0] + 0.0).to_bits(), (p[1] + 0.0).to_bits()];
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    order.sort_unstable_by_key(|&i| (key(&points[i as usize]), i));
    // unique_of[i]: corner i's distinct position; first_corner[u]: the first corner there.
    let mut unique_of = vec![0u32; points.len()];
    let mut first_corner: Vec<u32> = Vec::new();
    for run in order.chunk_by(|&a, &b| key(&points[a as usize]) == key(&points[b as usize])) {
        let u = first_corner.len() as u32;
        first_corner.push(*run.iter().min().expect("chunks are not empty"));
        for &i in run {
            unique_of[i as usize] = u;
        }
    }
    let at = |u: usize| points[first_corner[u] as usize];
    let Some(triple) = non_collinear_triple(first_corner.len(), at) else {
        return Ok(None);
    };
    let seed = hierarchy_first(triple, first_corner.len(), at);
    // Insertion order: the seed, then the rest shuffled (SplitMix64, fixed seed).
    let mut rest: Vec<u32> = (0..first_corner.len() as u32)
        .filter(|u| !seed.contains(&(*u as usize)))
        .collect();
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    for i in (1..rest.len()).rev() {
        let j = (split_mix(&mut state) % (i as u64 + 1)) as usize;
        rest.swap(i, j);
    }
    let mut cdt = RandomizedCdt::new();
    let mut vertex_of_unique = vec![u32::MAX; first_corner.len()];
    let mut corner_of_vertex: Vec<u32> = vec![u32::MAX; first_corner.len()];
    for u in seed.into_iter().chain(rest.iter().map(|&u| u as usize)) {
        let p = at(u);
        let h = cdt
            .insert(Point2::new(p[0], p[1]))
            .map_err(|_| FallbackReason::Numeric)?;
        // Distinct positions give distinct vertices, numbered in insertion order.
        if h.index() >= corner_of_vertex.len() || corner_of_vertex[h.index()] != u32::MAX {
            return Err(FallbackReason::Numeric);
        }
        corner_of_vertex[h.index()] = first_corner[u];
        vertex_of_unique[u] = h.index() as u32;
    }
    let mut outline = Walks::new();
    for i in 0..points.len() {
        let [a, b] =
            [i, (i + 1) % points.len()].map(|c| vertex_of_unique[unique_of[c] as usize] as usize);
        if a != b {
            *outline.entry(ordered(a, b)).or_insert(0) += 1;
        }
    }
    let mut edges: Vec<(usize, usize)> = outline
        .iter()
        .filter(|(_, &c)| c % 2 == 1)
        .map(|(&e, _)| e)
        .collect();
    edges.sort_unstable(); // HashMap order is not deterministic
    let fix = spade::handles::FixedVertexHandle::from_index;
    for (a, b) in edges {
        if cdt.try_add_constraint(fix(a), fix(b)).is_empty() {
            return Err(FallbackReason::SelfIntersecting);
        }
    }
    // Constraints split where they pass through a corner: every constraint piece flips.
    let walks = cdt
        .undirected_edges()
        .filter(|e| cdt.is_constraint_edge(e.fix()))
        .map(|e| {
            let [a, b] = e.vertices();
            (ordered(a.fix().index(), b.fix().index()), 1)
        })
        .collect();
    Ok(Some((cdt, corner_of_vertex, walks)))
}

/// Three of the `n` points `at(0..n)` that are not collinear (exactly, as spade's predicates
/// decide), or None when all are on one line: point 0, the point farthest from it, and the
/// point farthest from the line through both, if its distance is beyond the f64 rounding of
/// the determinant. Cost: O(n).
fn non_collinear_triple(n: usize, at: impl Fn(usize) -> [f64; 2]) -> Option<[usize; 3]> {
    let a = at(0);
    let d2 = |p: [f64; 2]| (p[0] - a[0]).powi(2) + (p[1] - a[1]).powi(2);
    let b = (1..n).max_by(|&i, &j| d2(at(i)).total_cmp(&d2(at(j))))?;
    let e = [at(b)[0] - a[0], at(b)[1] - a[1]];
    let (mut best, mut c) = (0.0, None);
    for i in 1..n {
        let q = [at(i)[0] - a[0], at(i)[1] - a[1]];
        let det = (e[0] * q[1] - e[1] * q[0]).abs();
        // The determinant's rounding error is below 1e-15 of its terms' magnitude.
        if det > 1e-12 * ((e[0] * q[1]).abs() + (e[1] * q[0]).abs()) && det > best {
            (best, c) = (det, Some(i));
        }
    }
    Some([0, b, c?])
}

/// The seed `triple` reordered so that its first point has no line through it holding more
/// than half of the `n` points `at(0..n)` (one of three non-collinear points always qualifies:
/// two lines through different points share at most one point).
///
/// Why: every level of spade's point hierarchy starts with vertex 0 and then takes every
/// 16^l-th vertex inserted; while a level's vertices are all on one line, each insertion into
/// it sorts them all (O(k log k)). With vertex 0 off every majority line, a level stays
/// collinear for k random insertions with probability at most 2^-(k - 1), whatever the outline
/// (n - 1 corners on a line and an apex: 3 s for 100k corners with vertex 0 on the line).
/// Cost: O(n) per candidate (Boyer-Moore majority vote over directions).
fn hierarchy_first(triple: [usize; 3], n: usize, at: impl Fn(usize) -> [f64; 2]) -> [usize; 3] {
    let collinear = |o: [f64; 2], p: [f64; 2], q: [f64; 2]| {
        let (d, e) = ([p[0] - o[0], p[1] - o[1]], [q[0] - o[0], q[1] - o[1]]);
        let cross = d[0] * e[1] - d[1] * e[0];
        cross.abs() <= 1e-12 * ((d[0] * e[1]).abs() + (d[1] * e[0]).abs())
    };
    let has_majority_line = |v: usize| {
        let o = at(v);
        let (mut candidate, mut votes) = (o, 0usize);
        for i in (0..n).filter(|&i| i != v) {
            if votes == 0 {
                (candidate, votes) = (at(i), 1);
            } else if collinear(o, candidate, at(i)) {
                votes += 1;
            } else {
                votes -= 1;
            }
        }
        let on = (0..n)
            .filter(|&i| i != v && (at(i) == candidate || collinear(o, candidate, at(i))))
            .count();
        votes > 0 && 2 * on > n
    };
    let first = (0..3).find(|&k| !has_majority_line(triple[k])).unwrap_or(0);
    [
        triple[first],
        triple[(first + 1) % 3],
        triple[(first + 2) % 3],
    ]
}

/// SplitMix64: a small, fixed pseudo-random sequence.
fn split_mix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn ordered(a: usize, b: usize) -> (usize, usize) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lift(points: &[[f64; 2]]) -> Vec<[f64; 3]> {
        points.iter().map(|p| [p[0], p[1], 0.0]).collect()
    }

    fn area2(c: &[[f64; 3]], t: [u32; 3]) -> f64 {
        let (a, b, d) = (c[t[0] as usize], c[t[1] as usize], c[t[2] as usize]);
        (b[0] - a[0]) * (d[1] - a[1]) - (b[1] - a[1]) * (d[0] - a[0])
    }

    #[test]
    fn keyhole_outline_with_repeated_corners_covers_ring_only() {
        // Square 4x4 with a 2x2 hole, joined by a bridge walked twice (corners repeat).
        let pts = [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 4.0],
            [0.0, 4.0],
            [0.0, 0.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [3.0, 3.0],
            [3.0, 1.0],
            [1.0, 1.0],
        ];
        let c = lift(&pts);
        let mut out = Vec::new();
        assert_eq!(triangulate_polygon(&c, &mut out), PolygonOutcome::Cdt);
        let total: f64 = out.iter().map(|&t| area2(&c, t) / 2.0).sum();
        assert!((total - 12.0).abs() < 1e-12, "area {total}");
        assert!(
            out.iter().all(|&t| area2(&c, t) > 0.0),
            "all CCW like the outline"
        );
    }

    #[test]
    fn clockwise_outline_keeps_its_winding() {
        let pts = [
            [0.0, 0.0],
            [0.0, 2.0],
            [1.0, 2.0],
            [1.0, 1.0],
            [2.0, 1.0],
            [2.0, 0.0],
        ];
        let c = lift(&pts);
        let mut out = Vec::new();
        assert_eq!(triangulate_polygon(&c, &mut out), PolygonOutcome::Cdt);
        assert_eq!(out.len(), 4);
        // The outline winds clockwise in xy, i.e. counter-clockwise about -z: so must each triangle.
        assert!(out.iter().all(|&t| area2(&c, t) < 0.0));
        let total: f64 = out.iter().map(|&t| -area2(&c, t) / 2.0).sum();
        assert!((total - 3.0).abs() < 1e-12);
    }

    #[test]
    fn bow_tie_falls_back_to_fan() {
        let c = lift(&[[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]]);
        let mut out = Vec::new();
        let o = triangulate_polygon(&c, &mut out);
        assert!(matches!(o, PolygonOutcome::Fan(_)), "{o:?}");
        assert_eq!(out, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn collinear_and_coincident_polygons_are_degenerate() {
        let mut out = Vec::new();
        let line = [
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 1.0],
            [2.0, 2.0, 2.0],
            [3.0, 3.0, 3.0],
        ];
        assert_eq!(
            triangulate_polygon(&line, &mut out),
            PolygonOutcome::Degenerate
        );
        let point = [[1.0, 2.0, 3.0]; 5];
        assert_eq!(
            triangulate_polygon(&point, &mut out),
            PolygonOutcome::Degenerate
        );
        assert!(out.is_empty());
    }

    /// xorshift64: deterministic randomness without a dependency.
    fn rng(state: &mut u64) -> f64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn random_angle_sorted_polygons_are_covered_exactly() {
        // Random angles (sorted) and radii around the origin: mostly concave polygons.
        let mut s = 0x1234_5678_9abc_def1u64;
        let mut fans = 0;
        for case in 0..2000 {
            let n = 4 + (rng(&mut s) * 40.0) as usize;
            let mut angles: Vec<f64> = (0..n)
                .map(|_| rng(&mut s) * std::f64::consts::TAU)
                .collect();
            angles.sort_by(f64::total_cmp);
            angles.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
            let c: Vec<[f64; 3]> = angles
                .iter()
                .map(|a| {
                    let r = 0.2 + rng(&mut s);
                    [r * a.cos(), r * a.sin(), 0.0]
                })
                .collect();
            let mut out = Vec::new();
            let outcome = triangulate_polygon(&c, &mut out);
            let pts: Vec<[f64; 2]> = c.iter().map(|p| [p[0], p[1]]).collect();
            let area = signed_area2(&pts) / 2.0;
            // With the origin inside, the outline is star-shaped (simple); with it outside (an
            // angular gap over pi) it may cross itself. No panic either way, and a CDT result
            // must cover the outline exactly.
            match outcome {
                PolygonOutcome::Cdt => {
                    assert_eq!(out.len(), c.len() - 2, "case {case}");
                    let sum: f64 = out.iter().map(|&t| area2(&c, t) / 2.0).sum();
                    // Wound like the outline (clockwise when the origin is outside it).
                    assert!(
                        out.iter().all(|&t| area2(&c, t) * area > 0.0),
                        "case {case}: winding"
                    );
                    assert!(
                        (sum - area).abs() <= 1e-9 * area.abs(),
                        "case {case}: {sum} vs {area}"
                    );
                }
                PolygonOutcome::Fan(_) => {
                    fans += 1;
                    assert_eq!(out.len(), c.len() - 2);
                }
                other => panic!("case {case}: {other:?}"),
            }
        }
        assert!(
            fans < 200,
            "{fans} of 2000 fell back: most outlines are simple"
        );
    }

    #[test]
    fn random_garbage_polygons_never_panic() {
        // Self-intersecting, repeated, collinear and tiny-scale corners in 3D.
        let mut s = 0xdead_beef_cafe_f00du64;
        for _ in 0..3000 {
            let n = 3 + (rng(&mut s) * 12.0) as usize;
            let scale = 10f64.powi((rng(&mut s) * 60.0) as i32 - 30);
            let mut c: Vec<[f64; 3]> = Vec::with_capacity(n);
            for k in 0..n {
                let p = match (rng(&mut s) * 4.0) as u32 {
                    0 if k > 0 => c[(rng(&mut s) * k as f64) as usize], // repeat a corner
                    1 => {
                        let t = rng(&mut s);
                        [t, 2.0 * t, 3.0 * t] // on a line
                    }
                    _ => [rng(&mut s), rng(&mut s), rng(&mut s) * 0.1],
                };
                c.push(p.map(|x| x * scale));
            }
            let mut out = Vec::new();
            let o = triangulate_polygon(&c, &mut out);
            assert!(out.iter().flatten().all(|&i| (i as usize) < n));
            if o == PolygonOutcome::Degenerate {
                assert!(out.is_empty());
            }
        }
    }

    /// Inside triangles as sorted corner triples, for comparing triangulations.
    fn triangle_set(
        points: &[[f64; 2]],
        randomized: bool,
    ) -> Result<Vec<[u32; 3]>, FallbackReason> {
        let mut out = cdt_inside_triangles_with(points, randomized)?;
        for t in out.iter_mut() {
            t.sort_unstable();
        }
        out.sort_unstable();
        Ok(out)
    }

    #[test]
    fn randomized_insertion_gives_the_incremental_triangulation() {
        // Star-shaped outlines with random radii (points in general position, so the
        // constrained Delaunay triangulation is unique): both paths give the same triangles.
        let mut s = 0x0bad_cafe_1234_5678u64;
        for case in 0..20 {
            let n = 300 + (rng(&mut s) * 700.0) as usize;
            let pts: Vec<[f64; 2]> = (0..n)
                .map(|i| {
                    let a = i as f64 / n as f64 * std::f64::consts::TAU;
                    let r = 0.3 + rng(&mut s);
                    [r * a.cos(), r * a.sin()]
                })
                .collect();
            let inc = triangle_set(&pts, false).unwrap();
            assert_eq!(inc.len(), n - 2, "case {case}");
            assert_eq!(inc, triangle_set(&pts, true).unwrap(), "case {case}");
        }
    }

    /// n - 1 corners on the segment y = 0, x in [0, 1], and an apex above its middle.
    fn run_and_apex(n: usize) -> Vec<[f64; 2]> {
        let mut pts: Vec<[f64; 2]> = (0..n - 1)
            .map(|i| [i as f64 / (n - 2) as f64, 0.0])
            .collect();
        pts.push([0.5, 1.0]);
        pts
    }

    #[test]
    fn collinear_runs_give_the_incremental_triangulation() {
        // n - 1 corners on a line and an apex: the only triangulation is the apex's fan.
        let n = 3000;
        let pts = run_and_apex(n);
        let randomized = triangle_set(&pts, true).unwrap();
        let apex = (n - 1) as u32;
        let fan: Vec<[u32; 3]> = (0..n as u32 - 2).map(|i| [i, i + 1, apex]).collect();
        assert_eq!(randomized, fan);
        assert_eq!(randomized, triangle_set(&pts, false).unwrap());
        // A subdivided edge through the middle of an outline symmetric about it (so spade's
        // centre lies on the run): exact area, the incremental construction's triangles.
        let mut sym: Vec<[f64; 2]> = (0..=2000).map(|i| [i as f64 / 1000.0 - 1.0, 0.0]).collect();
        sym.extend([[2.0, -1.0], [2.0, 1.0], [-2.0, 1.0], [-2.0, -1.0]]);
        let tris = triangle_set(&sym, true).unwrap();
        assert_eq!(tris.len(), sym.len() - 2);
        let c = lift(&sym);
        let total: f64 = tris.iter().map(|&t| area2(&c, t).abs() / 2.0).sum();
        let expect = signed_area2(&sym).abs() / 2.0;
        assert!(
            (total - expect).abs() < 1e-9 * expect,
            "{total} vs {expect}"
        );
        assert_eq!(tris, triangle_set(&sym, false).unwrap());
        // Repeated corners (a keyhole) and every corner on one line.
        let mut key: Vec<[f64; 2]> = (0..=400).map(|i| [i as f64 / 100.0, 0.0]).collect();
        key.extend([
            [4.0, 4.0],
            [0.0, 4.0],
            [0.0, 0.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [3.0, 3.0],
            [3.0, 1.0],
            [1.0, 1.0],
        ]);
        let tris = triangle_set(&key, true).unwrap();
        let total: f64 = tris
            .iter()
            .map(|&t| area2(&lift(&key), t).abs() / 2.0)
            .sum();
        assert!((total - 12.0).abs() < 1e-9, "{total}");
        // Its square hole's corners are co-circular: the diagonals may differ, not the count
        // (distinct corners + 2 x holes - 2).
        assert_eq!(tris.len(), 407);
        let line: Vec<[f64; 2]> = (0..1000).map(|i| [i as f64, 2.0 * i as f64]).collect();
        assert_eq!(triangle_set(&line, true), Ok(Vec::new()));
    }

    #[test]
    fn the_hierarchy_starts_off_every_majority_line() {
        // Corners on a line and one apex, the apex given last in the triple: it goes first,
        // the only point with no line through it holding most corners.
        let pts = run_and_apex(1000);
        let at = |i: usize| pts[i];
        assert_eq!(hierarchy_first([0, 998, 999], 1000, at), [999, 0, 998]);
        // A scattered outline (no majority line anywhere): the triple as found.
        let circle: Vec<[f64; 2]> = (0..1000)
            .map(|i| {
                let a = (i * 37 % 1000) as f64 / 1000.0 * std::f64::consts::TAU;
                [a.cos(), a.sin()]
            })
            .collect();
        let t = non_collinear_triple(1000, |i| circle[i]).unwrap();
        assert_eq!(hierarchy_first(t, 1000, |i| circle[i]), t);
        // Two lines crossing at the first point: that point is on both, another one goes first.
        let mut cross: Vec<[f64; 2]> = vec![[0.0, 0.0]];
        for i in 1..600 {
            cross.push([i as f64, 0.0]);
        }
        for i in 1..400 {
            cross.push([0.0, i as f64]);
        }
        let t = non_collinear_triple(cross.len(), |i| cross[i]).unwrap();
        assert_eq!(t[0], 0);
        let first = hierarchy_first(t, cross.len(), |i| cross[i])[0];
        assert_ne!(first, 0);
        assert!(
            cross[first][0] == 0.0,
            "off the x axis, which holds most corners"
        );
    }

    #[test]
    fn large_polygons_are_covered_exactly_or_fall_back() {
        // A 20k-corner comb (concave, many collinear corners): CDT, exact area.
        let teeth = 5000;
        let mut pts = Vec::new();
        for i in 0..teeth {
            let x = i as f64;
            pts.extend([[x, 0.0], [x, 10.0], [x + 0.5, 10.0], [x + 0.5, 1.0]]);
        }
        pts.pop();
        pts.extend([[teeth as f64, 1.0], [teeth as f64, -1.0], [0.0, -1.0]]);
        let c = lift(&pts);
        let mut out = Vec::new();
        assert_eq!(triangulate_polygon(&c, &mut out), PolygonOutcome::Cdt);
        assert_eq!(out.len(), c.len() - 2);
        let total: f64 = out.iter().map(|&t| area2(&c, t) / 2.0).sum();
        let expect = signed_area2(&pts) / 2.0;
        assert!(
            (total - expect).abs() < 1e-9 * expect.abs(),
            "{total} vs {expect}"
        );
        // Corners of a circle in scattered order: self-intersecting, a fan, every corner used.
        let n = 20_000;
        let mut order: Vec<usize> = (0..n).collect();
        let mut st = 0x5eed_u64;
        for i in (1..n).rev() {
            order.swap(i, (rng(&mut st) * (i + 1) as f64) as usize % (i + 1));
        }
        let c: Vec<[f64; 3]> = order
            .iter()
            .map(|&k| {
                let a = k as f64 / n as f64 * std::f64::consts::TAU;
                [a.cos(), a.sin(), 0.0]
            })
            .collect();
        out.clear();
        let o = triangulate_polygon(&c, &mut out);
        assert!(matches!(o, PolygonOutcome::Fan(_)), "{o:?}");
        assert_eq!(out.len(), n - 2);
    }

    #[test]
    fn tilted_planar_hexagon_is_triangulated_in_its_plane() {
        // Regular hexagon in the plane x + y + z = 1 (not axis-aligned).
        let n = Vector3::new(1.0, 1.0, 1.0).normalize();
        let u = Vector3::new(1.0, -1.0, 0.0).normalize();
        let v = n.cross(&u);
        let c: Vec<[f64; 3]> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::PI / 3.0;
                let p = n / 3f64.sqrt() + u * a.cos() + v * a.sin();
                [p.x, p.y, p.z]
            })
            .collect();
        let mut out = Vec::new();
        assert_eq!(triangulate_polygon(&c, &mut out), PolygonOutcome::Cdt);
        assert_eq!(out.len(), 4);
        let area: f64 = out
            .iter()
            .map(|t| {
                let [a, b, d] = t.map(|i| Vector3::from(c[i as usize]));
                let cr = (b - a).cross(&(d - a));
                assert!(cr.dot(&n) > 0.0, "winding follows the polygon");
                cr.norm() / 2.0
            })
            .sum();
        assert!((area - 1.5 * 3f64.sqrt()).abs() < 1e-12, "{area}");
    }
}
