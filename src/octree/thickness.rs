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

use crate::bezier::fidelity::{bounds_of, TriangleGrid};

/// Hits nearer than this fraction of the bounding-box diagonal are the ray's own triangle
/// or its neighbours at the start point and do not count.
const SELF_HIT: f64 = 1e-9;

/// The input surface prepared for thickness queries.
pub struct Thickness<'a> {
    grid: TriangleGrid<'a>,
    positions: &'a [DVec3],
    triangles: &'a [[u32; 3]],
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
            positions,
            triangles,
            normals,
            diagonal,
        }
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
        self.first_hit(q, -n, SELF_HIT * self.diagonal)
    }

    /// Distance along the unit direction `d` from `o` to the first triangle met beyond
    /// `t_min`; infinite when the ray leaves the grid first.
    fn first_hit(&self, o: DVec3, d: DVec3, t_min: f64) -> f64 {
        let g = &self.grid;
        let (lo, h, dims) = (g.lo(), g.cell_size(), g.dims());
        let mut cell = g.cell_index(o);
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
            for &t in g.cell_triangles(cell) {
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
}

/// The ray parameter s ≥ 0 at which `o + s d` meets the triangle `abc` (Möller & Trumbore
/// 1997; both sides count), or `None`.
fn ray_triangle(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<f64> {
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
                th.first_hit(q, -n, SELF_HIT * th.diagonal),
                scan,
                "triangle {i}"
            );
        }
    }
}
