//! Local thickness of the solid, for the refinement's optional thickness criterion
//! (`refine.thickness_ratio`).
//!
//! The thickness at a surface point p is the distance from p along the inward normal of the
//! triangle nearest p to the first other triangle the ray meets: across a thin part (an ear,
//! a fin) the opposite wall. Unlike a medial-ball radius it does not go to zero at a sharp
//! convex edge (the inward ray leaves the edge into the body), so the criterion refines thin
//! parts only. The ray walks the cells of a uniform triangle grid in order (Amanatides & Woo
//! 1987) and stops at the first cell whose far side lies beyond the nearest hit found, so the
//! result is the exact first hit of a scan of every triangle (Möller & Trumbore 1997 per
//! triangle); a ray that leaves the grid without a hit (only on an open or degenerate
//! surface) has infinite thickness.

use glam::DVec3;

#[cfg(test)]
use crate::bezier::fidelity::ray_triangle;
use crate::bezier::fidelity::{bounds_of, TriangleGrid};

/// Hits nearer than this fraction of the bounding-box diagonal are the ray's own triangle
/// or its neighbours at the start point and do not count.
const SELF_HIT: f64 = 1e-9;

/// The input surface prepared for thickness queries.
pub struct Thickness<'a> {
    grid: TriangleGrid<'a>,
    /// Outward unit normal per triangle (zero for a degenerate triangle).
    normals: Vec<DVec3>,
    /// Bounding-box diagonal of the surface.
    diagonal: f64,
}

impl<'a> Thickness<'a> {
    /// Prepares the outward-oriented closed surface (`positions`, `triangles`).
    pub fn new(positions: &'a [DVec3], triangles: &'a [[u32; 3]]) -> Self {
        let [lo, hi] = bounds_of(positions);
        let diagonal = (hi - lo).length();
        let pad = DVec3::splat(1e-6 * diagonal.max(1e-300));
        let grid = TriangleGrid::new(positions, triangles, [lo - pad, hi + pad]);
        let normals = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| positions[v as usize]);
                (b - a).cross(c - a).normalize_or_zero()
            })
            .collect();
        Thickness {
            grid,
            normals,
            diagonal,
        }
    }

    /// The distance from `p` to the surface, in model units.
    pub fn distance(&self, p: DVec3) -> f64 {
        self.grid.nearest_triangle(p).0
    }

    /// The thickness at `p` (a point on or next to the surface; module docs), in model units.
    pub fn at(&self, p: DVec3) -> f64 {
        let (_, q, t) = self.grid.nearest_triangle(p);
        let Some(&n) = self.normals.get(t as usize) else {
            return f64::INFINITY;
        };
        if n == DVec3::ZERO {
            return f64::INFINITY;
        }
        self.grid.first_hit(q, -n, SELF_HIT * self.diagonal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box [0,a]×[0,b]×[0,c], outward oriented, each face split into 2·k² triangles.
    fn slab(ext: DVec3, k: usize) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for axis in 0..3 {
            for side in 0..2 {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let base = positions.len() as u32;
                for j in 0..=k {
                    for i in 0..=k {
                        let mut p = DVec3::ZERO;
                        p[axis] = side as f64 * ext[axis];
                        p[u] = i as f64 / k as f64 * ext[u];
                        p[v] = j as f64 / k as f64 * ext[v];
                        positions.push(p);
                    }
                }
                let id = |i: usize, j: usize| base + (i + (k + 1) * j) as u32;
                for j in 0..k {
                    for i in 0..k {
                        let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                        // (u, v, axis) is right-handed: counter-clockwise in (u, v) faces
                        // +axis, so the side-0 face is reversed.
                        if side == 1 {
                            triangles.push([a, b, c]);
                            triangles.push([a, c, d]);
                        } else {
                            triangles.push([a, c, b]);
                            triangles.push([a, d, c]);
                        }
                    }
                }
            }
        }
        (positions, triangles)
    }

    #[test]
    fn a_slab_is_as_thick_as_its_thin_side_and_edges_do_not_shrink_it() {
        let (p, t) = slab(DVec3::new(1.0, 1.0, 0.05), 8);
        let th = Thickness::new(&p, &t);
        // On the big faces, including next to the edges and at a vertex of the tessellation.
        for q in [
            DVec3::new(0.31, 0.47, 0.05),
            DVec3::new(0.5, 0.5, 0.0),
            DVec3::new(0.999, 0.001, 0.05),
            DVec3::new(0.375, 0.625, 0.0),
        ] {
            assert!((th.at(q) - 0.05).abs() < 1e-12, "{q}: {}", th.at(q));
        }
        // On a thin side face the ray crosses the whole slab.
        assert!((th.at(DVec3::new(0.0, 0.4, 0.02)) - 1.0).abs() < 1e-12);
        assert!((th.at(DVec3::new(0.7, 1.0, 0.03)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_walk_finds_what_a_full_scan_finds() {
        // A tilted, finely tessellated box: every query's grid walk against every triangle.
        let (mut p, t) = slab(DVec3::new(0.8, 0.3, 0.11), 12);
        let r = glam::DMat3::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        for q in &mut p {
            *q = r * *q + DVec3::new(0.2, -0.1, 0.4);
        }
        let th = Thickness::new(&p, &t);
        for (i, tri) in t.iter().enumerate().step_by(7) {
            let [a, b, c] = tri.map(|v| p[v as usize]);
            let q = (a + 2.0 * b + 3.0 * c) / 6.0;
            let n = (b - a).cross(c - a).normalize();
            let scan = t
                .iter()
                .filter_map(|u| {
                    let [x, y, z] = u.map(|v| p[v as usize]);
                    ray_triangle(q, -n, x, y, z)
                })
                .filter(|&s| s > SELF_HIT * th.diagonal)
                .fold(f64::INFINITY, f64::min);
            assert!(scan.is_finite(), "triangle {i}");
            assert_eq!(
                th.grid.first_hit(q, -n, SELF_HIT * th.diagonal),
                scan,
                "triangle {i}"
            );
        }
    }
}
