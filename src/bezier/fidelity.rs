//! Boundary fidelity of the extracted solid: the boundary surface sampled from the Bézier
//! elements, and sampled two-sided distances between it and a triangle mesh.
//!
//! Under the B0 boundary convention (docs/tspline-theory.md §2.4) every basis function
//! vanishes on ∂Ω, so the boundary faces of the solid are exactly the element faces on which
//! all homogeneous Bernstein coefficients vanish: [`RationalBezier::cancelled_homogeneous`]
//! flags them, and the cancelled element (finite there) is evaluated on an n×n grid of each.
//!
//! The distances are sampled, not exact: solid → mesh measures every boundary sample against
//! the mesh triangles (a lower bound of the one-sided Hausdorff distance, tight as n grows);
//! mesh → solid measures every mesh vertex against the triangulated sample grids (an upper
//! bound of the vertex's distance to the sampled patches, up to the chord error of the grid).

use glam::DVec3;

use super::element::{BezierError, RationalBezier};
use crate::octree::surface_error::closest_point_on_triangle;

/// The sampled boundary surface: points and the triangles of each face's grid.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BoundarySamples {
    /// Sample points, `n²` per boundary face, in element order.
    pub points: Vec<DVec3>,
    /// Two triangles per grid cell (indices into `points`).
    pub triangles: Vec<[u32; 3]>,
    /// Boundary faces found.
    pub faces: usize,
    /// Per boundary face, the element (index into the sampled slice) it belongs to; face `k`
    /// holds points `k n² .. (k + 1) n²`.
    pub face_element: Vec<u32>,
}

/// Samples the boundary faces (all-zero homogeneous faces) of `elements` on an `n × n` grid
/// (`n ≥ 2`, corners included). Errors if a cancelled element is not finite on its face.
pub fn boundary_samples(
    elements: &[RationalBezier],
    n: usize,
) -> Result<BoundarySamples, BezierError> {
    let n = n.max(2);
    let per = crate::par::map(elements, |b| -> Result<Vec<Vec<DVec3>>, BezierError> {
        let (_, faces) = b.cancelled_homogeneous();
        if !faces.iter().flatten().any(|&f| f) {
            return Ok(Vec::new());
        }
        let (cancelled, faces) = b.cancel_zero_faces()?;
        let mut out = Vec::new();
        for (dir, sides) in faces.iter().enumerate() {
            for (side, &on) in sides.iter().enumerate() {
                if !on {
                    continue;
                }
                let (u, v) = ((dir + 1) % 3, (dir + 2) % 3);
                let mut grid = Vec::with_capacity(n * n);
                for j in 0..n {
                    for i in 0..n {
                        let mut s = DVec3::ZERO;
                        s[dir] = side as f64;
                        s[u] = i as f64 / (n - 1) as f64;
                        s[v] = j as f64 / (n - 1) as f64;
                        let p = cancelled.eval(s);
                        if !p.is_finite() {
                            return Err(BezierError::NonFinite { row: i + n * j });
                        }
                        grid.push(p);
                    }
                }
                out.push(grid);
            }
        }
        Ok(out)
    });
    let mut samples = BoundarySamples::default();
    for (e, grids) in per.into_iter().enumerate() {
        for grid in grids? {
            samples.face_element.push(e as u32);
            let base = samples.points.len() as u32;
            let at = |i: usize, j: usize| base + (i + n * j) as u32;
            for j in 0..n - 1 {
                for i in 0..n - 1 {
                    samples
                        .triangles
                        .push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                    samples
                        .triangles
                        .push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
                }
            }
            samples.points.extend(grid);
            samples.faces += 1;
        }
    }
    Ok(samples)
}

/// Sampled two-sided distance between two surfaces (model units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfaceDistance {
    /// Largest distance from a sample of A to surface B.
    pub a_to_b_max: f64,
    /// Mean of those distances.
    pub a_to_b_mean: f64,
    /// The sample of A at the largest distance (the first among equals; 0 when empty).
    pub a_to_b_at: usize,
    /// Largest distance from a vertex of B to the sampled surface A.
    pub b_to_a_max: f64,
    /// Mean of those distances.
    pub b_to_a_mean: f64,
    /// The vertex of B at the largest distance (the first among equals; 0 when empty).
    pub b_to_a_at: usize,
}

impl SurfaceDistance {
    /// The (sampled) Hausdorff distance: the larger of the two maxima.
    pub fn hausdorff(&self) -> f64 {
        self.a_to_b_max.max(self.b_to_a_max)
    }
}

/// A uniform grid of triangles for nearest-triangle distance queries.
pub(crate) struct TriangleGrid<'a> {
    positions: &'a [DVec3],
    triangles: &'a [[u32; 3]],
    lo: DVec3,
    h: f64,
    dims: [usize; 3],
    /// Per cell (x fastest), the triangles whose bounding box meets it.
    cells: Vec<Vec<u32>>,
    /// Per triangle, its bounding box (the query skips a triangle whose box is farther than
    /// the best distance so far).
    boxes: Vec<[DVec3; 2]>,
}

/// Squared distance from `p` to the box `[lo, hi]` (0 inside).
fn box_distance_squared(p: DVec3, lo: DVec3, hi: DVec3) -> f64 {
    let d = (lo - p).max(p - hi).max(DVec3::ZERO);
    d.length_squared()
}

/// A box or cell is skipped only when its squared distance exceeds the best squared distance
/// by this relative margin, far above the rounding of either, so a skipped triangle can
/// never have been the (first) nearest: the query returns exactly what the full scan does.
const PRUNE_MARGIN: f64 = 1e-9;

impl<'a> TriangleGrid<'a> {
    /// A grid over `bounds` (which must contain every query point and triangle) with about
    /// one cell per triangle (at most 128 per axis).
    pub(crate) fn new(
        positions: &'a [DVec3],
        triangles: &'a [[u32; 3]],
        bounds: [DVec3; 2],
    ) -> Self {
        let extent = (bounds[1] - bounds[0]).max(DVec3::splat(1e-300));
        let volume = extent.x * extent.y * extent.z;
        let target = triangles.len().max(1) as f64;
        let mut h = (volume / target).cbrt();
        if !(h.is_finite() && h > 0.0) {
            h = extent.max_element();
        }
        h = h.max(extent.max_element() / 128.0);
        let dims = [0, 1, 2].map(|k| ((extent[k] / h).ceil() as usize).clamp(1, 128));
        let mut cells: Vec<Vec<u32>> = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
        let mut grid = TriangleGrid {
            positions,
            triangles,
            lo: bounds[0],
            h,
            dims,
            cells: Vec::new(),
            boxes: Vec::with_capacity(triangles.len()),
        };
        for (t, tri) in triangles.iter().enumerate() {
            let p = tri.map(|v| positions[v as usize]);
            let (plo, phi) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
            grid.boxes.push([plo, phi]);
            let a = grid.cell_of(plo);
            let b = grid.cell_of(phi);
            for z in a[2]..=b[2] {
                for y in a[1]..=b[1] {
                    for x in a[0]..=b[0] {
                        cells[x + dims[0] * (y + dims[1] * z)].push(t as u32);
                    }
                }
            }
        }
        grid.cells = cells;
        grid
    }

    fn cell_of(&self, p: DVec3) -> [usize; 3] {
        [0, 1, 2].map(|k| {
            let c = ((p[k] - self.lo[k]) / self.h).floor();
            if c.is_nan() || c < 0.0 {
                0
            } else {
                (c as usize).min(self.dims[k] - 1)
            }
        })
    }

    /// Distance along the unit direction `d` from `o` to the first triangle met beyond
    /// `t_min`; infinite when the ray leaves the grid first. The ray walks the cells in order
    /// (Amanatides & Woo 1987) and stops at the first cell whose far side lies beyond the
    /// nearest hit found, so the result is that of a scan of every triangle.
    pub(crate) fn first_hit(&self, o: DVec3, d: DVec3, t_min: f64) -> f64 {
        let (lo, h, dims) = (self.lo, self.h, self.dims);
        let mut cell = self.cell_of(o);
        let step = [0, 1, 2].map(|k| if d[k] > 0.0 { 1i64 } else { -1 });
        // Ray parameter of the next cell boundary per axis and its increment.
        let mut t_next = [0.0f64; 3];
        let mut t_delta = [f64::INFINITY; 3];
        for k in 0..3 {
            if d[k] == 0.0 {
                t_next[k] = f64::INFINITY;
                continue;
            }
            let boundary = lo[k] + (cell[k] as f64 + if d[k] > 0.0 { 1.0 } else { 0.0 }) * h;
            t_next[k] = ((boundary - o[k]) / d[k]).max(0.0);
            t_delta[k] = h / d[k].abs();
        }
        let mut best = f64::INFINITY;
        loop {
            for &t in &self.cells[cell[0] + dims[0] * (cell[1] + dims[1] * cell[2])] {
                let [a, b, c] = self.triangles[t as usize].map(|v| self.positions[v as usize]);
                if let Some(s) = ray_triangle(o, d, a, b, c) {
                    if s > t_min && s < best {
                        best = s;
                    }
                }
            }
            let k = if t_next[0] <= t_next[1] && t_next[0] <= t_next[2] {
                0
            } else if t_next[1] <= t_next[2] {
                1
            } else {
                2
            };
            // Every triangle not seen yet lies in cells the ray enters after t_next[k].
            if best <= t_next[k] {
                return best;
            }
            let next = cell[k] as i64 + step[k];
            if next < 0 || next >= dims[k] as i64 {
                return best;
            }
            cell[k] = next as usize;
            t_next[k] += t_delta[k];
        }
    }

    /// Distance from `p` to the nearest triangle.
    fn distance(&self, p: DVec3) -> f64 {
        self.nearest(p).0
    }

    /// Distance from `p` to the nearest triangle and the nearest point on it.
    pub(crate) fn nearest(&self, p: DVec3) -> (f64, DVec3) {
        let (d, q, _) = self.nearest_triangle(p);
        (d, q)
    }

    /// Distance from `p` to the nearest triangle, the nearest point on it and the triangle's
    /// index (rings of cells around p's cell until no unvisited cell can hold a closer one;
    /// ties keep the first triangle met, so the result is deterministic). `p` itself and
    /// `u32::MAX` for an empty mesh.
    pub(crate) fn nearest_triangle(&self, p: DVec3) -> (f64, DVec3, u32) {
        let c = self.cell_of(p);
        let max_ring = self.dims.iter().copied().max().unwrap_or(1);
        let mut best = f64::INFINITY;
        let mut point = p;
        let mut triangle = u32::MAX;
        // Cells and triangles farther than the best so far are skipped; the scan order (and
        // so the first of equal minima) is the plain ring scan's.
        let far = |d2: f64, best: f64| d2 > best * best * (1.0 + PRUNE_MARGIN);
        for r in 0..=max_ring {
            let lo = c.map(|v| v.saturating_sub(r));
            let hi = [0, 1, 2].map(|k| (c[k] + r).min(self.dims[k] - 1));
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    // Only the cells of ring r: every x on its two z or y faces, else the two
                    // x ends (distinct: off those faces r ≥ 1).
                    let shell = z.abs_diff(c[2]) == r || y.abs_diff(c[1]) == r;
                    let mut visit = |x: usize| {
                        let cell_lo = self.lo + DVec3::new(x as f64, y as f64, z as f64) * self.h;
                        if far(
                            box_distance_squared(p, cell_lo, cell_lo + DVec3::splat(self.h)),
                            best,
                        ) {
                            return;
                        }
                        for &t in &self.cells[x + self.dims[0] * (y + self.dims[1] * z)] {
                            let [blo, bhi] = self.boxes[t as usize];
                            if far(box_distance_squared(p, blo, bhi), best) {
                                continue;
                            }
                            let [a, b, cc] =
                                self.triangles[t as usize].map(|v| self.positions[v as usize]);
                            let q = closest_point_on_triangle(p, a, b, cc);
                            let d = (p - q).length();
                            if d < best {
                                best = d;
                                point = q;
                                triangle = t;
                            }
                        }
                    };
                    if shell {
                        (lo[0]..=hi[0]).for_each(&mut visit);
                    } else {
                        if let Some(x) = c[0].checked_sub(r) {
                            visit(x);
                        }
                        if c[0] + r < self.dims[0] {
                            visit(c[0] + r);
                        }
                    }
                }
            }
            // Every triangle not yet seen lies in cells beyond ring r: at least r·h away.
            if best <= r as f64 * self.h {
                break;
            }
        }
        (best, point, triangle)
    }
}

/// The ray parameter s ≥ 0 at which `o + s d` meets the triangle `abc` (Möller & Trumbore
/// 1997; both sides count), or `None`.
pub(crate) fn ray_triangle(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    let scale = e1.length() * e2.length();
    if det.abs() <= 1e-14 * scale {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t >= 0.0).then_some(t)
}

pub(crate) fn bounds_of(points: &[DVec3]) -> [DVec3; 2] {
    points.iter().fold(
        [DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)],
        |[lo, hi], &p| [lo.min(p), hi.max(p)],
    )
}

/// Sampled two-sided distance between surface A (`a` samples with their triangles) and the
/// triangle mesh B (`b_positions`, `b_triangles`): A's points against B's triangles and B's
/// vertices against A's triangles. Parallel per query point; maxima and fixed-chunk means,
/// so the result does not depend on the thread count. Empty inputs give 0.
pub fn surface_distance(
    a_points: &[DVec3],
    a_triangles: &[[u32; 3]],
    b_positions: &[DVec3],
    b_triangles: &[[u32; 3]],
) -> SurfaceDistance {
    let zero = SurfaceDistance {
        a_to_b_max: 0.0,
        a_to_b_mean: 0.0,
        a_to_b_at: 0,
        b_to_a_max: 0.0,
        b_to_a_mean: 0.0,
        b_to_a_at: 0,
    };
    if a_points.is_empty() || a_triangles.is_empty() || b_triangles.is_empty() {
        return zero;
    }
    let [alo, ahi] = bounds_of(a_points);
    let [blo, bhi] = bounds_of(b_positions);
    let bounds = [alo.min(blo), ahi.max(bhi)];
    // Largest distance (and the first query at it), mean.
    let one_side = |queries: &[DVec3], grid: &TriangleGrid<'_>| -> (f64, usize, f64) {
        let d = crate::par::map(queries, |&p| grid.distance(p));
        let (at, max) = d.iter().enumerate().fold(
            (0, 0.0),
            |(i, m), (j, &v)| if v > m { (j, v) } else { (i, m) },
        );
        let mean = crate::par::chunked_sum(d.len(), |i| d[i]) / d.len() as f64;
        (max, at, mean)
    };
    let b_grid = TriangleGrid::new(b_positions, b_triangles, bounds);
    let (a_to_b_max, a_to_b_at, a_to_b_mean) = one_side(a_points, &b_grid);
    let a_grid = TriangleGrid::new(a_points, a_triangles, bounds);
    let (b_to_a_max, b_to_a_at, b_to_a_mean) = one_side(b_positions, &a_grid);
    SurfaceDistance {
        a_to_b_max,
        a_to_b_mean,
        a_to_b_at,
        b_to_a_max,
        b_to_a_mean,
        b_to_a_at,
    }
}

/// Boundary fidelity of a solid (report section `bezier.fidelity`, README "Table 1"):
/// sampled two-sided distances between its boundary ([`boundary_samples`],
/// [`FIDELITY_SAMPLES`]² points per boundary face) and the input mesh, relative to the mesh's
/// bounding-box diagonal, and its volume against the mesh's enclosed volume.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Fidelity {
    /// The sampled Hausdorff distance (the larger of the two maxima).
    pub hausdorff: f64,
    /// Largest distance from a boundary sample to the mesh.
    pub solid_to_mesh_max: f64,
    /// Mean of those distances.
    pub solid_to_mesh_mean: f64,
    /// Where the solid is farthest from the mesh: the boundary sample at
    /// `solid_to_mesh_max` (model coordinates).
    pub solid_to_mesh_point: [f64; 3],
    /// The Bézier element of that sample (extraction order: the cell of `bezier.vtu`, the
    /// element of `tspline.iga`).
    pub solid_to_mesh_element: usize,
    /// Largest distance from a mesh vertex to the sampled boundary.
    pub mesh_to_solid_max: f64,
    /// Mean of those distances.
    pub mesh_to_solid_mean: f64,
    /// Where the mesh is farthest from the solid: the mesh vertex at `mesh_to_solid_max`
    /// (0-based, the numbering of `tsolid check` and `--corners`).
    pub mesh_to_solid_vertex: usize,
    /// Σ ∫ det J over the elements (4³ Gauss points each).
    pub volume: f64,
    /// The mesh's enclosed volume.
    pub mesh_volume: f64,
    /// `volume / mesh_volume − 1`.
    pub volume_error: f64,
}

/// Grid points per side on every boundary face for [`Fidelity`].
pub const FIDELITY_SAMPLES: usize = 5;

/// The [`Fidelity`] of `elements` against the mesh (`positions`, `triangles`) with bounding-box
/// `diagonal` and enclosed `mesh_volume`. Deterministic for any thread count.
pub fn fidelity(
    elements: &[RationalBezier],
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    diagonal: f64,
    mesh_volume: f64,
) -> Result<Fidelity, BezierError> {
    let volume: f64 = crate::par::map(elements, super::jacobian::volume)
        .iter()
        .sum();
    let samples = boundary_samples(elements, FIDELITY_SAMPLES)?;
    let d = surface_distance(&samples.points, &samples.triangles, positions, triangles);
    let rel = |x: f64| if diagonal > 0.0 { x / diagonal } else { x };
    let per_face = FIDELITY_SAMPLES * FIDELITY_SAMPLES;
    Ok(Fidelity {
        hausdorff: rel(d.hausdorff()),
        solid_to_mesh_max: rel(d.a_to_b_max),
        solid_to_mesh_mean: rel(d.a_to_b_mean),
        solid_to_mesh_point: samples
            .points
            .get(d.a_to_b_at)
            .map_or([0.0; 3], |p| p.to_array()),
        solid_to_mesh_element: samples
            .face_element
            .get(d.a_to_b_at / per_face)
            .map_or(0, |&e| e as usize),
        mesh_to_solid_max: rel(d.b_to_a_max),
        mesh_to_solid_mean: rel(d.b_to_a_mean),
        mesh_to_solid_vertex: d.b_to_a_at,
        volume,
        mesh_volume,
        volume_error: volume / mesh_volume - 1.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::octree::surface_error::point_triangle_distance;

    fn octahedron() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let m = crate::mesh::fixtures::octahedron();
        (m.positions, m.triangles)
    }

    #[test]
    fn grid_distance_equals_brute_force() {
        let (p, t) = octahedron();
        let grid = TriangleGrid::new(&p, &t, [DVec3::splat(-3.0), DVec3::splat(3.0)]);
        for k in 0..200 {
            let f = k as f64;
            let q = DVec3::new(
                2.9 * (0.37 * f).sin(),
                2.9 * (0.91 * f + 1.0).sin(),
                2.9 * (1.73 * f + 2.0).sin(),
            );
            let brute = t
                .iter()
                .map(|tri| {
                    let [a, b, c] = tri.map(|v| p[v as usize]);
                    point_triangle_distance(q, a, b, c)
                })
                .fold(f64::INFINITY, f64::min);
            assert_eq!(grid.distance(q), brute, "{q}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(64))]
        /// The pruned ring scan finds the exact minimum distance (bitwise equal to the
        /// brute-force one) and the nearest point of a triangle at that distance, for random
        /// soups of small and large triangles, with ties at a shared edge and vertex.
        #[test]
        fn pruned_query_finds_the_brute_force_minimum(
            coords in proptest::collection::vec(-1.0f64..1.0, 9 * 40),
            scales in proptest::collection::vec(0.01f64..1.0, 40),
            queries in proptest::collection::vec(-1.5f64..1.5, 3 * 30),
        ) {
            let mut pos = Vec::new();
            let mut tris = Vec::new();
            for (k, c) in coords.chunks(9).enumerate() {
                let a = DVec3::new(c[0], c[1], c[2]);
                let b = a + scales[k] * DVec3::new(c[3], c[4], c[5]);
                let cc = a + scales[k] * DVec3::new(c[6], c[7], c[8]);
                let i = pos.len() as u32;
                pos.extend([a, b, cc]);
                tris.push([i, i + 1, i + 2]);
            }
            // Two triangles sharing a vertex and an edge: ties at the shared points.
            let i = pos.len() as u32;
            pos.extend([DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)]);
            tris.push([i, i + 1, i + 2]);
            tris.push([i + 1, i + 3, i + 2]);
            let grid = TriangleGrid::new(&pos, &tris, [DVec3::splat(-2.0), DVec3::splat(2.0)]);
            let mut points: Vec<DVec3> = queries
                .chunks(3)
                .map(|q| DVec3::new(q[0], q[1], q[2]))
                .collect();
            points.extend([DVec3::new(0.5, 0.5, 0.3), DVec3::new(1.0, 0.0, -0.2)]);
            for q in points {
                let mut brute = (f64::INFINITY, q, u32::MAX);
                for (t, tri) in tris.iter().enumerate() {
                    let [a, b, c] = tri.map(|v| pos[v as usize]);
                    let f = closest_point_on_triangle(q, a, b, c);
                    let d = (q - f).length();
                    if d < brute.0 {
                        brute = (d, f, t as u32);
                    }
                }
                let (d, f, t) = grid.nearest_triangle(q);
                proptest::prop_assert_eq!(d, brute.0, "query {}", q);
                // Of equal minima the scan keeps the first it meets (cell order), so the
                // triangle may differ from the index-order first; its distance may not.
                let [a, b, c] = tris[t as usize].map(|v| pos[v as usize]);
                proptest::prop_assert_eq!(f, closest_point_on_triangle(q, a, b, c));
                proptest::prop_assert_eq!((q - f).length(), brute.0);
            }
        }
    }

    #[test]
    fn a_surface_has_distance_zero_to_itself_and_a_shifted_copy_its_shift() {
        let (p, t) = octahedron();
        let d = surface_distance(&p, &t, &p, &t);
        assert_eq!(d.hausdorff(), 0.0);
        let shifted: Vec<DVec3> = p.iter().map(|&x| x * 1.1).collect();
        let d = surface_distance(&shifted, &t, &p, &t);
        // Vertex (1.1, 0, 0) is 0.1 from the octahedron's vertex (1, 0, 0); the face
        // distance of a scaled octahedron is 0.1/√3 at face centres.
        assert!((d.a_to_b_max - 0.1).abs() < 1e-12, "{d:?}");
        assert!(d.b_to_a_max > 0.1 / 3f64.sqrt() - 1e-12, "{d:?}");
        assert!(d.b_to_a_max <= 0.1 + 1e-12, "{d:?}");
        // One vertex pushed out: it is where A is farthest from B, and, with the roles
        // swapped, the vertex of B farthest from A.
        let mut bumped = p.clone();
        bumped[3] *= 1.3;
        let d = surface_distance(&bumped, &t, &p, &t);
        assert_eq!(d.a_to_b_at, 3, "{d:?}");
        assert!((d.a_to_b_max - 0.3).abs() < 1e-12, "{d:?}");
        let d = surface_distance(&p, &t, &bumped, &t);
        assert_eq!(d.b_to_a_at, 3, "{d:?}");
    }

    #[test]
    fn boundary_faces_of_a_zero_weight_face_element() {
        // The unit cube x(s) = s with homogeneous components multiplied by (1 − s_2): the
        // weights and weighted points vanish on the face s_2 = 1 (a removable factor).
        // Bernstein coefficients (degree 3) of 1 − s: 1, 2/3, 1/3, 0; of (1 − s)·s: 0, 1/3,
        // 1/3, 0; of s: k/3.
        let w = [1.0, 2.0 / 3.0, 1.0 / 3.0, 0.0];
        let wz = [0.0, 1.0 / 3.0, 1.0 / 3.0, 0.0];
        let mut weights = Vec::new();
        let mut weighted_points = Vec::new();
        for k in 0..4 {
            for j in 0..4 {
                for i in 0..4 {
                    weights.push(w[k]);
                    weighted_points.push(DVec3::new(
                        w[k] * i as f64 / 3.0,
                        w[k] * j as f64 / 3.0,
                        wz[k],
                    ));
                }
            }
        }
        let b = RationalBezier {
            degrees: [3, 3, 3],
            weights,
            weighted_points,
        };
        let samples = boundary_samples(&[b], 3).expect("finite face");
        assert_eq!(samples.faces, 1);
        assert_eq!(samples.points.len(), 9);
        assert_eq!(samples.triangles.len(), 8);
        for (idx, p) in samples.points.iter().enumerate() {
            let expected = DVec3::new((idx % 3) as f64 / 2.0, (idx / 3) as f64 / 2.0, 1.0);
            assert!((*p - expected).length() < 1e-12, "{p} vs {expected}");
        }
    }
}
