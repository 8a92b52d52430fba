//! The working mesh: the input triangulation refined locally without moving the surface.
//!
//! Vertices `0..n_input_vertices` are the input vertices (same indices). Every later vertex is
//! an edge midpoint or a triangle centroid of an earlier working triangle, and every working
//! triangle lies inside one input triangle (`parent`), so each vertex is recorded as a point on
//! an input triangle ([`SurfacePoint`]) and everything computed on the working mesh maps back.

use glam::DVec3;

use crate::access::{Fingerprint, Fingerprinter};
use crate::mesh::{InputMesh, MeshTopology};

/// A point on the input surface: an input triangle and barycentric coordinates in it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfacePoint {
    /// Input triangle index.
    pub triangle: u32,
    /// Barycentric coordinates with respect to its corners (sum 1, all ≥ 0).
    pub bary: [f64; 3],
}

/// A refinement of the input mesh (see the module docs).
///
/// Positions are stored relative to [`WorkingMesh::offset`] (the first input vertex), so that
/// the points the refinement inserts are rounded at the scale of the mesh, not at the scale of
/// its placement: a mesh translated by 1e6 gives the same working mesh, not one whose midpoints
/// are rounded to ulp(1e6). [`WorkingMesh::make_absolute`] returns to model coordinates.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WorkingMesh {
    /// Vertex positions minus `offset` (input vertices first).
    pub positions: Vec<DVec3>,
    /// The origin of `positions` in model coordinates (zero after `make_absolute`).
    pub offset: DVec3,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// The input triangle containing each working triangle.
    pub parent: Vec<u32>,
    /// Each vertex as a point on an input triangle.
    pub origin: Vec<SurfacePoint>,
    /// Number of leading vertices that are input vertices.
    pub n_input_vertices: usize,
    /// Edges and fans of `triangles`.
    pub topology: MeshTopology,
}

impl WorkingMesh {
    /// The unrefined input mesh.
    pub fn from_input(input: &InputMesh) -> WorkingMesh {
        let n = input.n_vertices();
        let origin = (0..n as u32)
            .map(|v| {
                let t = input.topology.triangles_of(v)[0];
                let k = input.triangles[t as usize]
                    .iter()
                    .position(|&x| x == v)
                    .expect("invariant: a vertex is a corner of its fan triangles");
                let mut bary = [0.0; 3];
                bary[k] = 1.0;
                SurfacePoint { triangle: t, bary }
            })
            .collect();
        let offset = input.positions.first().copied().unwrap_or(DVec3::ZERO);
        WorkingMesh {
            positions: input.positions.iter().map(|&p| p - offset).collect(),
            offset,
            triangles: input.triangles.clone(),
            parent: (0..input.n_triangles() as u32).collect(),
            origin,
            n_input_vertices: n,
            topology: input.topology.clone(),
        }
    }

    /// Converts the positions to model coordinates: the input vertices get their positions in
    /// `input_positions` back exactly, the inserted ones `position + offset`.
    pub fn make_absolute(&mut self, input_positions: &[DVec3]) {
        let n = self.n_input_vertices;
        self.positions[..n].copy_from_slice(&input_positions[..n]);
        for p in &mut self.positions[n..] {
            *p += self.offset;
        }
        self.offset = DVec3::ZERO;
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// Barycentric coordinates of vertex `v` with respect to input triangle `t`, which must
    /// contain it (its recorded triangle or one sharing the corners it depends on).
    pub fn bary_in(&self, input_triangles: &[[u32; 3]], v: u32, t: u32) -> [f64; 3] {
        let o = self.origin[v as usize];
        if o.triangle == t {
            return o.bary;
        }
        let (src, dst) = (
            input_triangles[o.triangle as usize],
            input_triangles[t as usize],
        );
        let mut out = [0.0; 3];
        for (k, &corner) in src.iter().enumerate() {
            if o.bary[k] != 0.0 {
                let j = dst.iter().position(|&x| x == corner).expect(
                    "invariant: a working vertex lies in the closure of its triangles' parent",
                );
                out[j] += o.bary[k];
            }
        }
        out
    }

    /// Splits the given edges at their midpoints and closes the refinement (a triangle with
    /// one split edge becomes 2 triangles, with two 3, with three 4). Returns the refined mesh,
    /// the midpoint vertex of each old edge (`u32::MAX` where not split) and, per new triangle,
    /// the old triangle it came from.
    pub fn split_edges(
        &self,
        input_triangles: &[[u32; 3]],
        edges: &[u32],
    ) -> (WorkingMesh, Vec<u32>, Vec<u32>) {
        let topo = &self.topology;
        let mut mid = vec![u32::MAX; topo.n_edges()];
        let mut out = WorkingMesh {
            positions: self.positions.clone(),
            offset: self.offset,
            triangles: Vec::with_capacity(self.triangles.len() + 3 * edges.len()),
            parent: Vec::with_capacity(self.triangles.len() + 3 * edges.len()),
            origin: self.origin.clone(),
            n_input_vertices: self.n_input_vertices,
            topology: MeshTopology::default(),
        };
        for &e in edges {
            if mid[e as usize] != u32::MAX {
                continue;
            }
            let [a, b] = topo.edges[e as usize];
            let t = topo.edge_triangles[e as usize][0];
            let parent = self.parent[t as usize];
            let (ba, bb) = (
                self.bary_in(input_triangles, a, parent),
                self.bary_in(input_triangles, b, parent),
            );
            let bary = [
                0.5 * (ba[0] + bb[0]),
                0.5 * (ba[1] + bb[1]),
                0.5 * (ba[2] + bb[2]),
            ];
            mid[e as usize] = out.positions.len() as u32;
            out.positions
                .push(0.5 * (self.positions[a as usize] + self.positions[b as usize]));
            out.origin.push(SurfacePoint {
                triangle: parent,
                bary,
            });
        }
        let mut source = Vec::with_capacity(out.triangles.capacity());
        for (t, &c) in self.triangles.iter().enumerate() {
            let m = topo.triangle_edges[t].map(|e| mid[e as usize]);
            let split = m.map(|x| x != u32::MAX);
            let n_split = split.iter().filter(|&&s| s).count();
            let mut push = |tri: [u32; 3]| {
                out.triangles.push(tri);
                out.parent.push(self.parent[t]);
                source.push(t as u32);
            };
            match n_split {
                0 => push(c),
                1 => {
                    let k = split.iter().position(|&s| s).unwrap_or(0);
                    let (c0, c1, c2) = (c[k], c[(k + 1) % 3], c[(k + 2) % 3]);
                    push([c0, m[k], c2]);
                    push([m[k], c1, c2]);
                }
                2 => {
                    // Edges k and k+1 split, edge k+2 (c2 → c0) not.
                    let k = (0..3)
                        .find(|&k| split[k] && split[(k + 1) % 3])
                        .unwrap_or(0);
                    let (c0, c1, c2) = (c[k], c[(k + 1) % 3], c[(k + 2) % 3]);
                    let (m0, m1) = (m[k], m[(k + 1) % 3]);
                    push([m0, c1, m1]);
                    push([c0, m0, m1]);
                    push([c0, m1, c2]);
                }
                _ => {
                    push([c[0], m[0], m[2]]);
                    push([m[0], c[1], m[1]]);
                    push([m[2], m[1], c[2]]);
                    push([m[0], m[1], m[2]]);
                }
            }
        }
        out.topology = MeshTopology::build(out.positions.len(), &out.triangles);
        (out, mid, source)
    }

    /// Splits the given triangles at their centroids (1 → 3). Returns the refined mesh and,
    /// per new triangle, the old triangle it came from.
    pub fn split_triangles(
        &self,
        input_triangles: &[[u32; 3]],
        triangles: &[u32],
    ) -> (WorkingMesh, Vec<u32>) {
        let mut split = vec![u32::MAX; self.triangles.len()];
        let mut out = WorkingMesh {
            positions: self.positions.clone(),
            offset: self.offset,
            triangles: Vec::with_capacity(self.triangles.len() + 2 * triangles.len()),
            parent: Vec::with_capacity(self.triangles.len() + 2 * triangles.len()),
            origin: self.origin.clone(),
            n_input_vertices: self.n_input_vertices,
            topology: MeshTopology::default(),
        };
        for &t in triangles {
            if split[t as usize] != u32::MAX {
                continue;
            }
            let c = self.triangles[t as usize];
            let parent = self.parent[t as usize];
            let b = c.map(|v| self.bary_in(input_triangles, v, parent));
            let third = 1.0 / 3.0;
            let bary = [0, 1, 2].map(|k| third * (b[0][k] + b[1][k] + b[2][k]));
            split[t as usize] = out.positions.len() as u32;
            let p = c.map(|v| self.positions[v as usize]);
            out.positions.push((p[0] + p[1] + p[2]) * third);
            out.origin.push(SurfacePoint {
                triangle: parent,
                bary,
            });
        }
        let mut source = Vec::with_capacity(out.triangles.capacity());
        for (t, &c) in self.triangles.iter().enumerate() {
            let m = split[t];
            if m == u32::MAX {
                out.triangles.push(c);
                out.parent.push(self.parent[t]);
                source.push(t as u32);
            } else {
                for k in 0..3 {
                    out.triangles.push([c[k], c[(k + 1) % 3], m]);
                    out.parent.push(self.parent[t]);
                    source.push(t as u32);
                }
            }
        }
        out.topology = MeshTopology::build(out.positions.len(), &out.triangles);
        (out, source)
    }

    /// The neighbours of `v` in counter-clockwise order seen from outside (starting at the
    /// smallest-index neighbour, so the order is deterministic).
    pub fn ring(&self, v: u32) -> Vec<u32> {
        let fan = self.topology.triangles_of(v);
        let mut next: Vec<(u32, u32)> = fan
            .iter()
            .map(|&t| {
                let c = self.triangles[t as usize];
                let k = c
                    .iter()
                    .position(|&x| x == v)
                    .expect("invariant: a fan triangle contains its vertex");
                (c[(k + 1) % 3], c[(k + 2) % 3])
            })
            .collect();
        next.sort_unstable();
        let mut ring = Vec::with_capacity(next.len());
        let Some(&(start, _)) = next.first() else {
            return ring;
        };
        let mut cur = start;
        for _ in 0..next.len() {
            ring.push(cur);
            let k = next
                .binary_search_by_key(&cur, |&(a, _)| a)
                .expect("invariant: the fan of a manifold vertex is a closed cycle");
            cur = next[k].1;
            if cur == start {
                break;
            }
        }
        ring
    }
}

impl Fingerprint for WorkingMesh {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.positions.fingerprint(h);
        self.offset.fingerprint(h);
        self.triangles.fingerprint(h);
        self.parent.fingerprint(h);
        for o in &self.origin {
            o.triangle.fingerprint(h);
            o.bary.fingerprint(h);
        }
    }
}
