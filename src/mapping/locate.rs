//! Point location in a planar triangulation of the unit square: a uniform grid of buckets
//! (about two triangles per cell), O(1) expected per query.

use glam::DVec2;

use super::predicates::orient2d_fast;

/// A uniform grid over [0,1]² listing, per cell, the triangles whose bounding box meets it.
#[derive(Debug, Clone, PartialEq)]
pub struct TriangleGrid {
    /// Cells per side.
    pub resolution: usize,
    /// CSR offsets per cell (row-major, v then u).
    pub offsets: Vec<u32>,
    /// Triangle indices.
    pub items: Vec<u32>,
}

impl TriangleGrid {
    /// Buckets `triangles` (indices into `uv`).
    pub fn build(uv: &[DVec2], triangles: &[[u32; 3]]) -> TriangleGrid {
        let resolution = ((triangles.len() as f64 / 2.0).sqrt().ceil() as usize).clamp(1, 4096);
        let r = resolution as f64;
        let cell = |x: f64| ((x * r).floor().max(0.0) as usize).min(resolution - 1);
        let ranges: Vec<[usize; 4]> = triangles
            .iter()
            .map(|t| {
                let p = t.map(|v| uv[v as usize]);
                let lo = p[0].min(p[1]).min(p[2]);
                let hi = p[0].max(p[1]).max(p[2]);
                [cell(lo.x), cell(hi.x), cell(lo.y), cell(hi.y)]
            })
            .collect();
        let mut counts = vec![0u32; resolution * resolution + 1];
        for &[u0, u1, v0, v1] in &ranges {
            for v in v0..=v1 {
                for u in u0..=u1 {
                    counts[v * resolution + u + 1] += 1;
                }
            }
        }
        for i in 0..resolution * resolution {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; counts[resolution * resolution] as usize];
        for (t, &[u0, u1, v0, v1]) in ranges.iter().enumerate() {
            for v in v0..=v1 {
                for u in u0..=u1 {
                    let c = v * resolution + u;
                    items[fill[c] as usize] = t as u32;
                    fill[c] += 1;
                }
            }
        }
        TriangleGrid {
            resolution,
            offsets: counts,
            items,
        }
    }

    /// The triangle containing `p` and its barycentric coordinates. A point equal to a vertex
    /// gets exactly (1, 0, 0) up to order; otherwise the candidate with the largest smallest
    /// barycentric coordinate wins (≥ 0 up to rounding inside the triangulated square).
    /// `None` only for an empty triangulation.
    pub fn locate(
        &self,
        uv: &[DVec2],
        triangles: &[[u32; 3]],
        p: DVec2,
    ) -> Option<(u32, [f64; 3])> {
        let r = self.resolution as f64;
        let cell = |x: f64| ((x * r).floor().max(0.0) as usize).min(self.resolution - 1);
        let c = cell(p.y) * self.resolution + cell(p.x);
        let mut best: Option<(f64, u32, [f64; 3])> = None;
        for &t in &self.items[self.offsets[c] as usize..self.offsets[c + 1] as usize] {
            let tri = triangles[t as usize];
            let [a, b, cc] = tri.map(|v| uv[v as usize]);
            for (k, q) in [a, b, cc].into_iter().enumerate() {
                if q == p {
                    let mut bary = [0.0; 3];
                    bary[k] = 1.0;
                    return Some((t, bary));
                }
            }
            let d = orient2d_fast(a, b, cc);
            let bary = [
                orient2d_fast(p, b, cc) / d,
                orient2d_fast(a, p, cc) / d,
                orient2d_fast(a, b, p) / d,
            ];
            let m = bary[0].min(bary[1]).min(bary[2]);
            if m > 0.0 {
                // Strictly inside: no other triangle can contain p, and p is no vertex.
                return Some((t, bary));
            }
            if best.is_none_or(|(bm, _, _)| m > bm) {
                best = Some((m, t, bary));
            }
        }
        best.map(|(_, t, b)| (t, b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_points_in_a_split_square() {
        let uv = vec![
            DVec2::ZERO,
            DVec2::X,
            DVec2::ONE,
            DVec2::Y,
            DVec2::splat(0.5),
        ];
        let tris = vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        let grid = TriangleGrid::build(&uv, &tris);
        let (t, b) = grid.locate(&uv, &tris, DVec2::new(0.5, 0.1)).unwrap();
        assert_eq!(t, 0);
        assert!((b[0] + b[1] + b[2] - 1.0).abs() < 1e-15 && b.iter().all(|&x| x > 0.0));
        let (t, b) = grid.locate(&uv, &tris, DVec2::new(0.9, 0.5)).unwrap();
        assert_eq!(t, 1);
        assert!(b.iter().all(|&x| x > 0.0));
        let (_, b) = grid.locate(&uv, &tris, DVec2::splat(0.5)).unwrap();
        assert_eq!(b.iter().filter(|&&x| x == 1.0).count(), 1);
    }
}
