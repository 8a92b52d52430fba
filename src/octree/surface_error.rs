//! The two-sided local distance between a boundary face and the input surface (§3.2).
//!
//! For a boundary face (a square S of a cube face, corners projected onto the surface):
//!
//! * **surface → face**: every map sample whose cube position lies in the closed square S
//!   (input vertices and samples inside mapped triangles) is measured against the bilinear
//!   face through the four projected corners, tessellated into 2·4² triangles;
//! * **face → surface**: the bilinear face at a 5×5 grid of (s,t) is measured against the
//!   surface near the same parameters: the map evaluated on a 9×9 grid of S, triangulated,
//!   within ±2 grid cells of the point.
//!
//! Both sides measure distances to triangles (so a flat surface has error 0, not the sample
//! spacing) and both are upper bounds of the true point-to-surface distances (the triangles
//! searched are a subset), so the measure never under-reports. The face error is the larger
//! side's maximum, in model units.

use glam::DVec3;

use super::topology::plane_axes;
use super::OctreeError;
use crate::math::cube::CubeFace;
use crate::resources::{CubeSurfaceMap, SurfaceSample};

/// Tessellation of the bilinear face (cells per side).
const BILINEAR_CELLS: usize = 4;
/// Map grid of the face → surface side (cells per side).
const MAP_CELLS: usize = 8;
/// Search window of the face → surface side (map grid cells each way).
const WINDOW: usize = 2;
/// Tolerance for "lies on a cube face" and "lies in a square", in cube units.
const ON_FACE: f64 = 1e-12;

/// The map samples bucketed by cube face, each bucket sorted by the first in-plane
/// coordinate, so that the samples of a square are found by binary search.
#[derive(Debug, Clone, Default)]
pub struct SampleIndex {
    buckets: [Vec<([f64; 2], DVec3)>; 6],
}

impl SampleIndex {
    /// Buckets `samples`; a sample on a cube edge or corner goes to every face it lies on.
    pub fn new(samples: &[SurfaceSample]) -> SampleIndex {
        let mut buckets: [Vec<([f64; 2], DVec3)>; 6] = Default::default();
        for s in samples {
            for f in CubeFace::ALL {
                let (axis, side) = (f.axis(), f64::from(f.side()));
                if (s.cube[axis] - side).abs() <= ON_FACE {
                    let [u, v] = plane_axes(axis);
                    buckets[f.index()].push(([s.cube[u], s.cube[v]], s.surface));
                }
            }
        }
        for b in &mut buckets {
            b.sort_by(|x, y| x.0[0].total_cmp(&y.0[0]).then(x.0[1].total_cmp(&y.0[1])));
        }
        SampleIndex { buckets }
    }

    /// Surface points of the samples in the closed square `lo + [0,size]²` of `face`.
    pub fn in_square(
        &self,
        face: CubeFace,
        lo: [f64; 2],
        size: f64,
    ) -> impl Iterator<Item = ([f64; 2], DVec3)> + '_ {
        let bucket = &self.buckets[face.index()];
        let (u0, u1) = (lo[0] - ON_FACE, lo[0] + size + ON_FACE);
        let (v0, v1) = (lo[1] - ON_FACE, lo[1] + size + ON_FACE);
        let start = bucket.partition_point(|s| s.0[0] < u0);
        bucket[start..]
            .iter()
            .take_while(move |s| s.0[0] <= u1)
            .filter(move |s| s.0[1] >= v0 && s.0[1] <= v1)
            .copied()
    }
}

/// A boundary square in cube coordinates: cube face, minimum in-plane coordinates
/// (axes `plane_axes(face.axis())`) and edge length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundarySquare {
    /// The cube face.
    pub face: CubeFace,
    /// Minimum in-plane coordinates.
    pub lo: [f64; 2],
    /// Edge length.
    pub size: f64,
}

impl BoundarySquare {
    /// The cube point at in-plane parameters (s,t) ∈ \[0,1\]² of the square.
    pub fn cube_point(&self, s: f64, t: f64) -> DVec3 {
        let axis = self.face.axis();
        let [u, v] = plane_axes(axis);
        let mut p = DVec3::ZERO;
        p[axis] = f64::from(self.face.side());
        p[u] = self.lo[0] + s * self.size;
        p[v] = self.lo[1] + t * self.size;
        p
    }
}

/// The bilinear face through corners (s,t) = (0,0), (1,0), (1,1), (0,1).
pub fn bilinear(c: &[DVec3; 4], s: f64, t: f64) -> DVec3 {
    (1.0 - s) * (1.0 - t) * c[0] + s * (1.0 - t) * c[1] + s * t * c[2] + (1.0 - s) * t * c[3]
}

/// Distance from `p` to the triangle `abc` (Ericson, Real-Time Collision Detection 5.1.5).
pub fn point_triangle_distance(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    (p - closest_point_on_triangle(p, a, b, c)).length()
}

/// The point of the triangle `abc` nearest to `p` (Ericson, Real-Time Collision Detection
/// 5.1.5: Voronoi regions of the vertices, edges and face).
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + v * ab;
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + w * ac;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + w * (c - b);
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    a + ab * v + ac * w
}

/// Distance from `p` to the triangulated grid `g` (row-major, `n+1` points per row) over the
/// cells `i0..i1 × j0..j1`.
fn grid_distance(p: DVec3, g: &[DVec3], n: usize, i: [usize; 2], j: [usize; 2]) -> f64 {
    let mut best = f64::INFINITY;
    for jj in j[0]..j[1] {
        for ii in i[0]..i[1] {
            let at = |a: usize, b: usize| g[b * (n + 1) + a];
            let (q00, q10, q11, q01) = (
                at(ii, jj),
                at(ii + 1, jj),
                at(ii + 1, jj + 1),
                at(ii, jj + 1),
            );
            best = best
                .min(point_triangle_distance(p, q00, q10, q11))
                .min(point_triangle_distance(p, q00, q11, q01));
        }
    }
    best
}

/// The surface error of one boundary face (see the module docs), in model units.
/// `corners` are the projected corner nodes in `FaceNodes` order.
pub fn face_error(
    map: &dyn CubeSurfaceMap,
    samples: &SampleIndex,
    square: BoundarySquare,
    corners: &[DVec3; 4],
) -> Result<f64, OctreeError> {
    // Surface → face.
    let nb = BILINEAR_CELLS;
    let patch: Vec<DVec3> = (0..=nb)
        .flat_map(|j| (0..=nb).map(move |i| (i, j)))
        .map(|(i, j)| bilinear(corners, i as f64 / nb as f64, j as f64 / nb as f64))
        .collect();
    let mut error: f64 = 0.0;
    for (_, surface) in samples.in_square(square.face, square.lo, square.size) {
        error = error.max(grid_distance(surface, &patch, nb, [0, nb], [0, nb]));
    }
    // Face → surface.
    let nm = MAP_CELLS;
    let mut grid = Vec::with_capacity((nm + 1) * (nm + 1));
    for j in 0..=nm {
        for i in 0..=nm {
            let cube = square.cube_point(i as f64 / nm as f64, j as f64 / nm as f64);
            let q = map.surface_point(cube);
            if !q.is_finite() {
                return Err(OctreeError::NonFiniteSurfacePoint {
                    cube: cube.to_array(),
                });
            }
            grid.push(q);
        }
    }
    let step = nm / nb;
    for j in 0..=nb {
        for i in 0..=nb {
            let p = bilinear(corners, i as f64 / nb as f64, j as f64 / nb as f64);
            let window = |k: usize| {
                [
                    (k * step).saturating_sub(WINDOW),
                    (k * step + WINDOW).min(nm),
                ]
            };
            error = error.max(grid_distance(p, &grid, nm, window(i), window(j)));
        }
    }
    Ok(error)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_triangle_distance_regions() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        assert_eq!(
            point_triangle_distance(DVec3::new(0.2, 0.2, 1.0), a, b, c),
            1.0
        );
        assert_eq!(
            point_triangle_distance(DVec3::new(-1.0, 0.0, 0.0), a, b, c),
            1.0
        );
        assert_eq!(
            point_triangle_distance(DVec3::new(2.0, 0.0, 0.0), a, b, c),
            1.0
        );
        assert_eq!(
            point_triangle_distance(DVec3::new(0.5, -2.0, 0.0), a, b, c),
            2.0
        );
        let d = point_triangle_distance(DVec3::new(1.0, 1.0, 0.0), a, b, c);
        assert!((d - 0.5f64.sqrt()).abs() < 1e-15);
    }

    /// The cube boundary itself, scaled: every face is flat.
    #[derive(Debug)]
    struct Scaled(Vec<SurfaceSample>);

    impl CubeSurfaceMap for Scaled {
        fn surface_point(&self, p: DVec3) -> DVec3 {
            2.0 * p
        }
        fn samples(&self) -> &[SurfaceSample] {
            &self.0
        }
        fn fingerprint(&self) -> u64 {
            0
        }
    }

    fn corners(map: &dyn CubeSurfaceMap, sq: BoundarySquare) -> [DVec3; 4] {
        [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
            .map(|(s, t)| map.surface_point(sq.cube_point(s, t)))
    }

    #[test]
    fn a_flat_surface_has_no_error_and_a_sphere_its_sagitta() {
        let cube: Vec<DVec3> = (0..=10)
            .flat_map(|i| (0..=10).map(move |j| DVec3::new(i as f64 / 10.0, j as f64 / 10.0, 1.0)))
            .collect();
        let flat = Scaled(
            cube.iter()
                .map(|&c| SurfaceSample {
                    cube: c,
                    surface: 2.0 * c,
                })
                .collect(),
        );
        let sq = BoundarySquare {
            face: CubeFace::ZMax,
            lo: [0.25, 0.5],
            size: 0.5,
        };
        let index = SampleIndex::new(flat.samples());
        let e = face_error(&flat, &index, sq, &corners(&flat, sq)).unwrap_or(f64::NAN);
        assert!(e < 1e-15, "{e}");
        // The whole ZMax face on the unit sphere: the bilinear face through the corners
        // (±1,±1,1)/√3 is the plane z = 1/√3, the farthest surface point (0,0,1).
        let sphere = crate::resources::RadialMap::new(
            DVec3::ZERO,
            crate::resources::RadialShape::Ellipsoid { radii: DVec3::ONE },
            16,
        );
        let index = SampleIndex::new(sphere.samples());
        let sq = BoundarySquare {
            face: CubeFace::ZMax,
            lo: [0.0, 0.0],
            size: 1.0,
        };
        let e = face_error(&sphere, &index, sq, &corners(&sphere, sq)).unwrap_or(f64::NAN);
        let sagitta = 1.0 - 1.0 / 3f64.sqrt();
        assert!((e - sagitta).abs() < 1e-12, "{e} vs {sagitta}");
    }

    #[test]
    fn samples_on_edges_go_to_both_faces() {
        let s = SurfaceSample {
            cube: DVec3::new(0.0, 0.5, 0.0),
            surface: DVec3::ONE,
        };
        let index = SampleIndex::new(&[s]);
        assert_eq!(index.in_square(CubeFace::XMin, [0.0, 0.0], 1.0).count(), 1);
        assert_eq!(index.in_square(CubeFace::ZMin, [0.0, 0.0], 1.0).count(), 1);
        assert_eq!(index.in_square(CubeFace::XMax, [0.0, 0.0], 1.0).count(), 0);
        // XMin's in-plane axes are (y, z): the sample is at (0.5, 0).
        assert_eq!(index.in_square(CubeFace::XMin, [0.5, 0.0], 0.25).count(), 1);
        assert_eq!(index.in_square(CubeFace::XMin, [0.0, 0.25], 0.5).count(), 0);
    }
}
