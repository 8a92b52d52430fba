//! Point location in a planar triangulation of the unit square: a uniform grid of buckets
//! (about two triangles per cell), O(1) expected per query; a cell the map crowds with
//! triangles (more than `CROWDED` of them: up to 1,372 on hand and sword, where the map
//! compresses a long part of the surface) holds a bounding-box hierarchy of them instead, so
//! a query there looks at a handful of candidates too. The candidates of a query are the
//! same triangles in the same order either way (those of its cell whose boxes can contain
//! it, increasing), so the result does not depend on the structure.

use glam::DVec2;
use smallvec::SmallVec;

use super::predicates::orient2d_fast;

/// A cell with more triangles than this gets a bounding-box hierarchy. Above it the
/// hierarchy's descent costs less than testing every triangle of the cell (bunny_4833: the
/// hierarchy everywhere made point location 2.6 times slower, its cells hold about 10).
const CROWDED: usize = 48;
/// A hierarchy leaf holds at most this many triangles.
const LEAF_ITEMS: usize = 4;

/// One node of a cell's hierarchy: the bounding box of its triangles; a leaf lists
/// `items[start..end]`, an inner node has its two children at `child` and `child + 1`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BoxNode {
    /// Lower corner of the box.
    pub lo: DVec2,
    /// Upper corner of the box.
    pub hi: DVec2,
    /// First child (0 for a leaf: the root is never a child).
    pub child: u32,
    /// First item of a leaf.
    pub start: u32,
    /// One past the last item of a leaf.
    pub end: u32,
}

/// The bounding-box hierarchy of one crowded cell's triangles (median splits of the
/// triangle centres along the longer side; deterministic).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BoxTree {
    /// Nodes; the root is node 0.
    pub nodes: Vec<BoxNode>,
    /// Triangle indices, grouped by leaf.
    pub items: Vec<u32>,
}

impl BoxTree {
    fn build(boxes: &[(DVec2, DVec2)], mut items: Vec<u32>) -> BoxTree {
        let empty = BoxNode {
            lo: DVec2::ZERO,
            hi: DVec2::ZERO,
            child: 0,
            start: 0,
            end: 0,
        };
        let mut nodes = vec![empty];
        // (node, items range)
        let mut stack = vec![(0usize, 0usize, items.len())];
        while let Some((node, a, b)) = stack.pop() {
            let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
            for &t in &items[a..b] {
                lo = lo.min(boxes[t as usize].0);
                hi = hi.max(boxes[t as usize].1);
            }
            nodes[node].lo = lo;
            nodes[node].hi = hi;
            if b - a <= LEAF_ITEMS {
                nodes[node].start = a as u32;
                nodes[node].end = b as u32;
                continue;
            }
            let axis = usize::from(hi.y - lo.y > hi.x - lo.x);
            let centre = |t: u32| {
                let (l, h) = boxes[t as usize];
                l[axis] + h[axis]
            };
            items[a..b].sort_unstable_by(|&s, &t| centre(s).total_cmp(&centre(t)).then(s.cmp(&t)));
            let m = a + (b - a) / 2;
            let first = nodes.len();
            nodes[node].child = first as u32;
            nodes.extend([empty; 2]);
            stack.push((first + 1, m, b));
            stack.push((first, a, m));
        }
        BoxTree { nodes, items }
    }

    /// The triangles of the leaves whose boxes contain `p`, increasing.
    fn candidates(&self, p: DVec2) -> SmallVec<[u32; 16]> {
        let inside = |n: &BoxNode| n.lo.x <= p.x && p.x <= n.hi.x && n.lo.y <= p.y && p.y <= n.hi.y;
        let mut out = SmallVec::new();
        let mut stack: SmallVec<[u32; 64]> = SmallVec::new();
        if self.nodes.first().is_some_and(inside) {
            stack.push(0);
        }
        while let Some(i) = stack.pop() {
            let n = &self.nodes[i as usize];
            if n.child == 0 {
                out.extend_from_slice(&self.items[n.start as usize..n.end as usize]);
            } else {
                for c in [n.child, n.child + 1] {
                    if inside(&self.nodes[c as usize]) {
                        stack.push(c);
                    }
                }
            }
        }
        out.sort_unstable();
        out
    }
}

/// The cell column (or row) of coordinate `x` in a grid of `resolution` cells per side,
/// clamped to the grid (the build and the queries must agree on it exactly).
fn cell_of(resolution: usize, x: f64) -> usize {
    ((x * resolution as f64).floor().max(0.0) as usize).min(resolution - 1)
}

/// A uniform grid over [0,1]² listing, per cell, the triangles whose bounding box meets it;
/// crowded cells also have a [`BoxTree`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TriangleGrid {
    /// Cells per side.
    pub resolution: usize,
    /// CSR offsets per cell (row-major, v then u).
    pub offsets: Vec<u32>,
    /// Triangle indices.
    pub items: Vec<u32>,
    /// Per cell, the index of its tree in `trees` (`u32::MAX`: not crowded).
    pub tree_of: Vec<u32>,
    /// The trees of the crowded cells, in cell order.
    pub trees: Vec<BoxTree>,
}

impl TriangleGrid {
    /// Buckets `triangles` (indices into `uv`).
    pub fn build(uv: &[DVec2], triangles: &[[u32; 3]]) -> TriangleGrid {
        let resolution = ((triangles.len() as f64 / 2.0).sqrt().ceil() as usize).clamp(1, 4096);
        let cell = |x: f64| cell_of(resolution, x);
        let boxes: Vec<(DVec2, DVec2)> = triangles
            .iter()
            .map(|t| {
                let p = t.map(|v| uv[v as usize]);
                (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]))
            })
            .collect();
        let ranges: Vec<[usize; 4]> = boxes
            .iter()
            .map(|&(lo, hi)| [cell(lo.x), cell(hi.x), cell(lo.y), cell(hi.y)])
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
        let mut tree_of = vec![u32::MAX; resolution * resolution];
        let mut trees = Vec::new();
        for (c, of) in tree_of.iter_mut().enumerate() {
            let list = &items[counts[c] as usize..counts[c + 1] as usize];
            if list.len() > CROWDED {
                *of = trees.len() as u32;
                trees.push(BoxTree::build(&boxes, list.to_vec()));
            }
        }
        TriangleGrid {
            resolution,
            offsets: counts,
            items,
            tree_of,
            trees,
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
        let mut best: Option<(f64, u32, [f64; 3])> = None;
        let cell = |x: f64| cell_of(self.resolution, x);
        let c = cell(p.y) * self.resolution + cell(p.x);
        let list = &self.items[self.offsets[c] as usize..self.offsets[c + 1] as usize];
        let found;
        let candidates = match self
            .tree_of
            .get(c)
            .and_then(|&i| self.trees.get(i as usize))
        {
            // The cell's triangles whose boxes can contain p (the others cannot: a
            // triangle strictly containing p or with p as a vertex has p in its box), or
            // all of them where p lies outside the square.
            Some(tree) => {
                found = tree.candidates(p);
                if found.is_empty() {
                    list
                } else {
                    &found[..]
                }
            }
            None => list,
        };
        for &t in candidates {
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

    /// The old rule over every triangle: first vertex hit or strictly containing triangle in
    /// index order, else the largest smallest barycentric coordinate (first among equals).
    fn brute(uv: &[DVec2], tris: &[[u32; 3]], p: DVec2) -> Option<(u32, [f64; 3])> {
        let grid = TriangleGrid {
            resolution: 1,
            offsets: vec![0, tris.len() as u32],
            items: (0..tris.len() as u32).collect(),
            tree_of: vec![u32::MAX],
            trees: Vec::new(),
        };
        grid.locate(uv, tris, p)
    }

    /// An n×n grid of the square split into triangles, its coordinates `x^power` so that
    /// most triangles crowd into the corner at the origin (as a compressing harmonic map
    /// crowds them).
    fn crowded(n: u32, power: i32) -> (Vec<DVec2>, Vec<[u32; 3]>) {
        let f = |i: u32| (f64::from(i) / f64::from(n)).powi(power);
        let mut uv = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                uv.push(DVec2::new(f(i), f(j)));
            }
        }
        let id = |i: u32, j: u32| j * (n + 1) + i;
        let mut tris = Vec::new();
        for j in 0..n {
            for i in 0..n {
                tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        (uv, tris)
    }

    #[test]
    fn the_box_trees_find_what_a_scan_of_every_triangle_finds() {
        for power in [1, 4, 8] {
            let (uv, tris) = crowded(40, power);
            let grid = TriangleGrid::build(&uv, &tris);
            let crowded = grid
                .offsets
                .windows(2)
                .filter(|w| w[1] - w[0] > CROWDED as u32);
            assert_eq!(crowded.count(), grid.trees.len(), "power {power}");
            if power == 8 {
                assert!(!grid.trees.is_empty(), "the crowded corner has a tree");
            }
            for tree in &grid.trees {
                assert!(tree.nodes.len() < 2 * tree.items.len(), "power {power}");
            }
            let mut points: Vec<DVec2> = uv.clone();
            for t in &tris {
                let [a, b, c] = t.map(|v| uv[v as usize]);
                points.extend([(a + b) / 2.0, (a + b + c) / 3.0, a * 0.7 + c * 0.3]);
            }
            // A deterministic scatter over the square (and its corners' neighbourhoods).
            let mut x = 0.123_456_789_f64;
            for _ in 0..2000 {
                x = (x * 3.987_654_321 + 0.314_159).fract();
                let y = (x * 7.654_321 + 0.271_828).fract();
                points.push(DVec2::new(x.powi(power), y.powi(power)));
            }
            for p in points {
                assert_eq!(
                    grid.locate(&uv, &tris, p),
                    brute(&uv, &tris, p),
                    "power {power}, point {p}"
                );
            }
        }
    }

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
