//! Exact self-intersection screen of a triangle mesh.
//!
//! Broad phase: a uniform grid over the bounding box (about one cell per triangle, the cell
//! no smaller than the mean triangle extent); each triangle is entered in every cell its
//! bounding box touches, and a pair is examined only in the lowest cell common to both boxes,
//! so no pair is examined twice. Narrow phase, with Shewchuk's adaptive-precision `orient3d` /
//! `orient2d` (the `robust` crate), so every decision is exact for the f64 input:
//!
//! * **Pairs sharing no vertex** intersect when their closed triangles share a point: some edge
//!   of one meets the other triangle (non-coplanar case), or, for coplanar pairs, some edges
//!   cross or a corner of one lies in the other (2-D tests in the dominant projection plane).
//!   Touching counts as intersecting.
//! * **Pairs sharing one vertex** intersect when they meet anywhere *besides* that vertex: the
//!   edge opposite the shared vertex of either triangle meets the other triangle
//!   (non-coplanar; this is complete), or, coplanar, the two corner sectors at the shared
//!   vertex overlap.
//! * **Pairs sharing an edge** (neighbours) intersect only when they are coplanar and folded
//!   onto each other (the two opposite corners on the same side of the edge).
//!
//! Parallel over grid cells through [`crate::par`]; the pairs are sorted, so the result does not
//! depend on the thread count.

use glam::DVec3;
use robust::{orient2d, orient3d, Coord, Coord3D};

use super::InputMesh;
use crate::par;

/// The result of [`self_intersections`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SelfIntersections {
    /// Number of intersecting triangle pairs.
    pub count: usize,
    /// How many of them share a vertex (and meet beyond it). Screens that skip vertex-sharing
    /// pairs (like `check_mesh.py --self-intersect`) find `count - sharing_vertex`.
    pub sharing_vertex: usize,
    /// The first `max_listed` pairs `(i, j)`, `i < j`, in increasing order.
    pub first: Vec<(usize, usize)>,
}

/// Finds every pair of triangles of `mesh` that intersect (see the module docs for what counts)
/// and lists the first `max_listed` of them in increasing order.
pub fn self_intersections(mesh: &InputMesh, max_listed: usize) -> SelfIntersections {
    let pairs = intersecting_pairs(&mesh.positions, &mesh.triangles);
    let sharing_vertex = pairs
        .iter()
        .filter(|&&(i, j)| {
            let (a, b) = (mesh.triangles[i], mesh.triangles[j]);
            a.iter().any(|v| b.contains(v))
        })
        .count();
    SelfIntersections {
        count: pairs.len(),
        sharing_vertex,
        first: pairs.into_iter().take(max_listed).collect(),
    }
}

/// Every intersecting pair `(i, j)`, `i < j`, sorted.
pub fn intersecting_pairs(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<(usize, usize)> {
    let n = triangles.len();
    if n < 2 {
        return Vec::new();
    }
    let boxes: Vec<[DVec3; 2]> = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| positions[v as usize]);
            [a.min(b).min(c), a.max(b).max(c)]
        })
        .collect();
    let grid = Grid::new(&boxes);
    let cells = grid.fill(&boxes);

    // Work in fixed blocks of cells so that tasks are not too small.
    const BLOCK: usize = 256;
    let n_blocks = grid.n_cells.div_ceil(BLOCK);
    let per_block = par::map_range(n_blocks, |block| {
        let mut found = Vec::new();
        let end = ((block + 1) * BLOCK).min(grid.n_cells);
        for cell in block * BLOCK..end {
            let members =
                &cells.members[cells.offsets[cell] as usize..cells.offsets[cell + 1] as usize];
            for (k, &i) in members.iter().enumerate() {
                let bi = &boxes[i as usize];
                for &j in &members[k + 1..] {
                    let bj = &boxes[j as usize];
                    if !overlap(bi, bj) {
                        continue;
                    }
                    // Examine the pair only in the lowest cell shared by both boxes.
                    let low = grid.cell_of(bi[0].max(bj[0]));
                    if low != cell {
                        continue;
                    }
                    let (i, j) = (i.min(j) as usize, i.max(j) as usize);
                    if triangles_intersect(positions, triangles[i], triangles[j]) {
                        found.push((i, j));
                    }
                }
            }
        }
        found
    });
    let mut pairs: Vec<(usize, usize)> = per_block.into_iter().flatten().collect();
    pairs.sort_unstable();
    pairs
}

fn overlap(a: &[DVec3; 2], b: &[DVec3; 2]) -> bool {
    a[0].cmple(b[1]).all() && b[0].cmple(a[1]).all()
}

struct Grid {
    origin: DVec3,
    inv_cell: f64,
    dims: [usize; 3],
    n_cells: usize,
}

struct Cells {
    offsets: Vec<u32>,
    members: Vec<u32>,
}

impl Grid {
    fn new(boxes: &[[DVec3; 2]]) -> Grid {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut extent_sum = 0.0;
        for b in boxes {
            lo = lo.min(b[0]);
            hi = hi.max(b[1]);
            extent_sum += (b[1] - b[0]).max_element();
        }
        let size = (hi - lo).max(DVec3::ZERO);
        let n = boxes.len() as f64;
        let mean_extent = extent_sum / n;
        let largest = size.max_element();
        // About one cell per triangle over the occupied box, but never smaller than a triangle.
        let volume =
            size.x.max(largest * 1e-6) * size.y.max(largest * 1e-6) * size.z.max(largest * 1e-6);
        let mut cell = (volume / n).cbrt().max(mean_extent);
        if !(cell.is_finite() && cell > 0.0) {
            cell = if largest > 0.0 && largest.is_finite() {
                largest
            } else {
                1.0
            };
        }
        let mut dims = [0usize; 3];
        loop {
            for (axis, dim) in dims.iter_mut().enumerate() {
                *dim = ((size[axis] / cell).floor() as usize + 1).max(1);
            }
            let total = dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]);
            if total <= 4 * boxes.len() + 64 {
                break;
            }
            cell *= 1.5;
        }
        Grid {
            origin: lo,
            inv_cell: 1.0 / cell,
            dims,
            n_cells: dims[0] * dims[1] * dims[2],
        }
    }

    fn coords(&self, p: DVec3) -> [usize; 3] {
        let q = (p - self.origin) * self.inv_cell;
        [0, 1, 2].map(|a| (q[a].max(0.0) as usize).min(self.dims[a] - 1))
    }

    fn cell_of(&self, p: DVec3) -> usize {
        let [x, y, z] = self.coords(p);
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    /// CSR lists of the triangles whose box touches each cell, in increasing triangle order.
    fn fill(&self, boxes: &[[DVec3; 2]]) -> Cells {
        let ranges: Vec<[[usize; 3]; 2]> = boxes
            .iter()
            .map(|b| [self.coords(b[0]), self.coords(b[1])])
            .collect();
        let mut offsets = vec![0u32; self.n_cells + 1];
        let each = |r: &[[usize; 3]; 2], f: &mut dyn FnMut(usize)| {
            for z in r[0][2]..=r[1][2] {
                for y in r[0][1]..=r[1][1] {
                    let row = (z * self.dims[1] + y) * self.dims[0];
                    for x in r[0][0]..=r[1][0] {
                        f(row + x);
                    }
                }
            }
        };
        for r in &ranges {
            each(r, &mut |c| offsets[c + 1] += 1);
        }
        for c in 0..self.n_cells {
            offsets[c + 1] += offsets[c];
        }
        let mut fill = offsets.clone();
        let mut members = vec![0u32; offsets[self.n_cells] as usize];
        for (t, r) in ranges.iter().enumerate() {
            each(r, &mut |c| {
                members[fill[c] as usize] = t as u32;
                fill[c] += 1;
            });
        }
        Cells { offsets, members }
    }
}

fn c3(p: DVec3) -> Coord3D<f64> {
    Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// Sign of the orientation of `d` against the plane through `a`, `b`, `c`.
fn o3(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> i8 {
    let v = orient3d(c3(a), c3(b), c3(c), c3(d));
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

/// Projection to the plane of the two axes other than `drop`.
#[derive(Clone, Copy)]
struct Plane2 {
    u: usize,
    v: usize,
}

impl Plane2 {
    /// The projection along the dominant axis of the normal of the triangle `a, b, c`
    /// (non-degenerate for any non-degenerate triangle; the projection itself is exact).
    fn for_triangle(a: DVec3, b: DVec3, c: DVec3) -> Plane2 {
        let n = (b - a).cross(c - a).abs();
        let drop = if n.x >= n.y && n.x >= n.z {
            0
        } else if n.y >= n.z {
            1
        } else {
            2
        };
        let (u, v) = match drop {
            0 => (1, 2),
            1 => (2, 0),
            _ => (0, 1),
        };
        Plane2 { u, v }
    }

    fn o2(self, a: DVec3, b: DVec3, c: DVec3) -> i8 {
        let p = |q: DVec3| Coord {
            x: q[self.u],
            y: q[self.v],
        };
        let v = orient2d(p(a), p(b), p(c));
        if v > 0.0 {
            1
        } else if v < 0.0 {
            -1
        } else {
            0
        }
    }

    /// Closed segments `ab` and `cd` share a point (all four points in the plane).
    fn segments_meet(self, a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> bool {
        let (d1, d2) = (self.o2(a, b, c), self.o2(a, b, d));
        let (d3, d4) = (self.o2(c, d, a), self.o2(c, d, b));
        if d1 * d2 < 0 && d3 * d4 < 0 {
            return true;
        }
        let on = |p: DVec3, q: DVec3, r: DVec3| {
            // r on the closed segment pq, given collinear
            (0..2).all(|k| {
                let axis = if k == 0 { self.u } else { self.v };
                r[axis] >= p[axis].min(q[axis]) && r[axis] <= p[axis].max(q[axis])
            })
        };
        (d1 == 0 && on(a, b, c))
            || (d2 == 0 && on(a, b, d))
            || (d3 == 0 && on(c, d, a))
            || (d4 == 0 && on(c, d, b))
    }

    /// `p` in the closed triangle `t`.
    fn point_in_triangle(self, p: DVec3, t: [DVec3; 3]) -> bool {
        let s = [
            self.o2(t[0], t[1], p),
            self.o2(t[1], t[2], p),
            self.o2(t[2], t[0], p),
        ];
        !(s.contains(&1) && s.contains(&-1))
    }

    /// Closed coplanar triangles share a point.
    fn triangles_meet(self, t1: [DVec3; 3], t2: [DVec3; 3]) -> bool {
        for i in 0..3 {
            for j in 0..3 {
                if self.segments_meet(t1[i], t1[(i + 1) % 3], t2[j], t2[(j + 1) % 3]) {
                    return true;
                }
            }
        }
        self.point_in_triangle(t1[0], t2) || self.point_in_triangle(t2[0], t1)
    }

    /// Direction `w` (from apex `o`) lies in the closed sector spanned by `o→a`, `o→b`
    /// (a sector of a non-degenerate triangle, so narrower than a half-plane).
    fn in_sector(self, o: DVec3, a: DVec3, b: DVec3, w: DVec3) -> bool {
        let orientation = self.o2(o, a, b);
        self.o2(o, a, w) * orientation >= 0 && self.o2(o, w, b) * orientation >= 0
    }
}

/// Closed segment `st` meets closed triangle `t`, assuming the segment is not in the plane of
/// `t` (returns false for a segment in the plane; callers cover that case by other edges).
fn segment_crosses_triangle(s: DVec3, e: DVec3, t: [DVec3; 3]) -> bool {
    let (os, oe) = (o3(t[0], t[1], t[2], s), o3(t[0], t[1], t[2], e));
    if os * oe > 0 || (os == 0 && oe == 0) {
        return false;
    }
    let sides = [
        o3(s, e, t[0], t[1]),
        o3(s, e, t[1], t[2]),
        o3(s, e, t[2], t[0]),
    ];
    !(sides.contains(&1) && sides.contains(&-1))
}

fn triangles_intersect(positions: &[DVec3], t1: [u32; 3], t2: [u32; 3]) -> bool {
    let shared: Vec<(usize, usize)> = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .filter(|&(i, j)| t1[i] == t2[j])
        .collect();
    let p1 = t1.map(|v| positions[v as usize]);
    let p2 = t2.map(|v| positions[v as usize]);
    let coplanar = || (0..3).all(|k| o3(p1[0], p1[1], p1[2], p2[k]) == 0);
    match shared.len() {
        0 => {
            if coplanar() {
                return Plane2::for_triangle(p1[0], p1[1], p1[2]).triangles_meet(p1, p2);
            }
            (0..3).any(|k| segment_crosses_triangle(p1[k], p1[(k + 1) % 3], p2))
                || (0..3).any(|k| segment_crosses_triangle(p2[k], p2[(k + 1) % 3], p1))
        }
        1 => {
            let (i, j) = shared[0];
            let (o, a, b) = (p1[i], p1[(i + 1) % 3], p1[(i + 2) % 3]);
            let (q, r) = (p2[(j + 1) % 3], p2[(j + 2) % 3]);
            if coplanar() {
                let plane = Plane2::for_triangle(p1[0], p1[1], p1[2]);
                return plane.in_sector(o, a, b, q)
                    || plane.in_sector(o, a, b, r)
                    || plane.in_sector(o, q, r, a)
                    || plane.in_sector(o, q, r, b);
            }
            segment_crosses_triangle(a, b, p2) || segment_crosses_triangle(q, r, p1)
        }
        2 => {
            // Neighbours: overlap only when coplanar and folded onto each other.
            let i_free = (0..3)
                .find(|&i| !t2.contains(&t1[i]))
                .expect("invariant: two shared corners leave one free corner");
            let j_free = (0..3)
                .find(|&j| !t1.contains(&t2[j]))
                .expect("invariant: two shared corners leave one free corner");
            let (c, d) = (p1[i_free], p2[j_free]);
            let (a, b) = (p1[(i_free + 1) % 3], p1[(i_free + 2) % 3]);
            if o3(a, b, c, d) != 0 {
                return false;
            }
            let plane = Plane2::for_triangle(a, b, c);
            plane.o2(a, b, c) * plane.o2(a, b, d) > 0
        }
        // Identical vertex sets (duplicate triangles) are rejected by validation; count them.
        _ => true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::fixtures;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    #[test]
    fn closed_fixtures_have_no_intersections() {
        for mesh in [fixtures::octahedron(), fixtures::icosphere(3)] {
            assert_eq!(self_intersections(&mesh, 8), SelfIntersections::default());
        }
    }

    #[test]
    fn crossing_and_touching_pairs() {
        let positions = vec![
            v(0.0, 0.0, 0.0),
            v(2.0, 0.0, 0.0),
            v(0.0, 2.0, 0.0),
            // A triangle piercing the first one.
            v(0.5, 0.5, -1.0),
            v(0.5, 0.5, 1.0),
            v(3.0, 3.0, 0.5),
            // A triangle touching the first one's edge at a single point, from above.
            v(1.0, 1.0, 0.0),
            v(1.5, 1.5, 1.0),
            v(1.0, 2.0, 1.0),
            // Far away.
            v(10.0, 10.0, 10.0),
            v(11.0, 10.0, 10.0),
            v(10.0, 11.0, 10.0),
        ];
        let triangles = vec![[0, 1, 2], [3, 4, 5], [6, 7, 8], [9, 10, 11]];
        let pairs = intersecting_pairs(&positions, &triangles);
        // 0-1 pierce, 0-2 touch at a point of 0's hypotenuse, 1-2 share a segment.
        assert_eq!(pairs, vec![(0, 1), (0, 2), (1, 2)]);
    }

    #[test]
    fn coplanar_cases() {
        let positions = vec![
            v(0.0, 0.0, 0.0),
            v(2.0, 0.0, 0.0),
            v(0.0, 2.0, 0.0),
            // Coplanar, overlapping, no shared vertex.
            v(0.5, 0.5, 0.0),
            v(3.0, 0.5, 0.0),
            v(0.5, 3.0, 0.0),
            // Coplanar, disjoint.
            v(5.0, 5.0, 0.0),
            v(6.0, 5.0, 0.0),
            v(5.0, 6.0, 0.0),
        ];
        let pairs = intersecting_pairs(&positions, &[[0, 1, 2], [3, 4, 5], [6, 7, 8]]);
        assert_eq!(pairs, vec![(0, 1)]);
    }

    #[test]
    fn shared_vertex_and_edge_pairs() {
        let positions = vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(0.0, 0.0, 1.0),
            // Folded over edge 0-1 in the same plane (same side as vertex 2).
            v(0.5, 0.5, 0.0),
            // Shares vertex 0 and pierces triangle 0 beyond it.
            v(0.5, 0.2, 1.0),
            v(0.2, 0.5, -1.0),
        ];
        // [0,1,2] and [1,0,3] are neighbours at a right angle: no overlap.
        assert!(intersecting_pairs(&positions, &[[0, 1, 2], [1, 0, 3]]).is_empty());
        // [0,1,2] and [1,0,4] are folded onto each other.
        assert_eq!(
            intersecting_pairs(&positions, &[[0, 1, 2], [1, 0, 4]]),
            vec![(0, 1)]
        );
        // Sharing vertex 0, the second one crosses the first beyond the shared vertex.
        assert_eq!(
            intersecting_pairs(&positions, &[[0, 1, 2], [0, 5, 6]]),
            vec![(0, 1)]
        );
        // Sharing vertex 0 and meeting only there.
        assert!(intersecting_pairs(&positions, &[[0, 1, 2], [0, 3, 5]]).is_empty());
    }
}
