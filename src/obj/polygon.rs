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
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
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

/// [`cdt_inside_triangles`] with the construction chosen by the caller (`bulk`).
fn cdt_inside_triangles_with(
    points: &[[f64; 2]],
    bulk: bool,
) -> Result<Vec<[u32; 3]>, FallbackReason> {
    let (cdt, corner_of_vertex, walks) = if !bulk {
        constrain_incrementally(points)?
    } else {
        bulk_load_constrained(points)?
    };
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
/// order (the triangulation every existing output was made with); larger ones bulk-load both.
/// Incremental insertion locates each corner by walking from the previous one (O(sqrt(n)) per
/// corner for scattered outlines, more for clusters of nearly coincident corners: a
/// 300k-corner self-intersecting n-gon took 22-26 s), and each constraint costs the edges it
/// crosses; spade's bulk CDT loader is O(n log n).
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

/// The same triangulation problem in O(n log n): the distinct corner positions (equal
/// coordinates, -0 = +0, share a vertex; spade keeps their order, so vertex k is the k-th
/// distinct position) and the outline edges walked an odd number of times are bulk-loaded
/// together. Any conflict between constraints (crossing or overlapping edges) means the
/// outline is not simple.
fn bulk_load_constrained(points: &[[f64; 2]]) -> Result<Constrained, FallbackReason> {
    let key = |p: &[f64; 2]| [(p[0] + 0.0).to_bits(), (p[1] + 0.0).to_bits()];
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    order.sort_unstable_by_key(|&i| (key(&points[i as usize]), i));
    // first[i]: the first corner at corner i's position.
    let mut first = vec![u32::MAX; points.len()];
    for run in order.chunk_by(|&a, &b| key(&points[a as usize]) == key(&points[b as usize])) {
        for &i in run {
            first[i as usize] = run[0];
        }
    }
    let mut vertex_of = vec![u32::MAX; points.len()];
    let mut corner_of_vertex: Vec<u32> = Vec::new();
    let mut unique: Vec<Point2<f64>> = Vec::new();
    for i in 0..points.len() {
        let f = first[i] as usize;
        if f == i {
            vertex_of[i] = unique.len() as u32;
            corner_of_vertex.push(i as u32);
            unique.push(Point2::new(points[i][0], points[i][1]));
        } else {
            vertex_of[i] = vertex_of[f];
        }
    }
    let mut outline = Walks::new();
    for i in 0..points.len() {
        let (a, b) = (vertex_of[i], vertex_of[(i + 1) % points.len()]);
        if a != b {
            *outline.entry(ordered(a as usize, b as usize)).or_insert(0) += 1;
        }
    }
    let mut edges: Vec<[usize; 2]> = outline
        .iter()
        .filter(|(_, &c)| c % 2 == 1)
        .map(|(&(a, b), _)| [a, b])
        .collect();
    edges.sort_unstable(); // HashMap order is not deterministic
    let mut conflict = false;
    let cdt = Cdt::try_bulk_load_cdt(unique.clone(), edges, |_| conflict = true)
        .map_err(|_| FallbackReason::Numeric)?;
    if conflict {
        return Err(FallbackReason::SelfIntersecting);
    }
    // Vertex order is documented as preserved; check it rather than trust it.
    if cdt.num_vertices() != unique.len()
        || cdt.vertices().zip(&unique).any(|(v, p)| v.position() != *p)
    {
        return Err(FallbackReason::Numeric);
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
    Ok((cdt, corner_of_vertex, walks))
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
    fn triangle_set(points: &[[f64; 2]], bulk: bool) -> Result<Vec<[u32; 3]>, FallbackReason> {
        let mut out = cdt_inside_triangles_with(points, bulk)?;
        for t in out.iter_mut() {
            t.sort_unstable();
        }
        out.sort_unstable();
        Ok(out)
    }

    #[test]
    fn bulk_loading_gives_the_incremental_triangulation() {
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
