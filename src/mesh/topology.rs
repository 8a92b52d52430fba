//! Edge and fan adjacency of a closed manifold triangle mesh.

use crate::access::{Fingerprint, Fingerprinter};

/// A half-edge `(min vertex, max vertex, triangle, corner, min→max?)`.
pub(crate) type HalfEdge = (u32, u32, u32, u8, bool);

/// Marker for "no triangle" in adjacency arrays.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// Adjacency of a closed 2-manifold triangle mesh, built once during validation.
///
/// Edge `e` joins `edges[e] = [a, b]` with `a < b`; `edge_triangles[e] = [t0, t1]` where `t0`
/// traverses the edge from `a` to `b` and `t1` from `b` to `a` (outward orientation). Edge `k`
/// of triangle `t` (`triangle_edges[t][k]`) joins its corners `k` and `(k + 1) % 3`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshTopology {
    /// Unique undirected edges, `a < b`, sorted.
    pub edges: Vec<[u32; 2]>,
    /// The two triangles of each edge (see the type docs for the order).
    pub edge_triangles: Vec<[u32; 2]>,
    /// Per triangle, its three edges.
    pub triangle_edges: Vec<[u32; 3]>,
    /// CSR offsets of `vertex_triangles` (length = vertices + 1).
    pub vertex_triangle_offsets: Vec<u32>,
    /// Triangles around each vertex, in increasing index order.
    pub vertex_triangles: Vec<u32>,
    /// CSR offsets of `vertex_neighbors` (length = vertices + 1).
    pub vertex_neighbor_offsets: Vec<u32>,
    /// Neighbouring vertices of each vertex, sorted; `vertex_neighbor_edges` gives the edge.
    pub vertex_neighbors: Vec<u32>,
    /// The edge to each entry of `vertex_neighbors`.
    pub vertex_neighbor_edges: Vec<u32>,
}

impl MeshTopology {
    /// Builds the adjacency of a mesh already known to be a closed, consistently oriented
    /// 2-manifold (every undirected edge in exactly two triangles, once in each direction).
    pub fn build(n_vertices: usize, triangles: &[[u32; 3]]) -> MeshTopology {
        let half = sorted_half_edges(n_vertices, triangles);
        Self::from_sorted_half_edges(n_vertices, triangles, half)
    }

    /// [`MeshTopology::build`] from the output of `sorted_half_edges` (validation has it
    /// already).
    pub(crate) fn from_sorted_half_edges(
        n_vertices: usize,
        triangles: &[[u32; 3]],
        half: Vec<HalfEdge>,
    ) -> MeshTopology {
        // Half-edges sorted by (min, max, …) give each undirected edge as two consecutive
        // entries.
        let half: Vec<(u32, u32, u32, u8)> = half
            .into_iter()
            .map(|(a, b, t, k, forward)| (a, b, t, k | if forward { 0 } else { 4 }))
            .collect();
        let mut edges = Vec::with_capacity(half.len() / 2);
        let mut edge_triangles = Vec::with_capacity(half.len() / 2);
        let mut triangle_edges = vec![[u32::MAX; 3]; triangles.len()];
        let mut i = 0;
        while i < half.len() {
            let (a, b) = (half[i].0, half[i].1);
            let mut j = i;
            let mut pair = [NO_TRIANGLE; 2];
            let e = edges.len() as u32;
            while j < half.len() && half[j].0 == a && half[j].1 == b {
                let (_, _, t, flags) = half[j];
                let slot = usize::from(flags & 4 != 0);
                pair[slot] = t;
                triangle_edges[t as usize][usize::from(flags & 3)] = e;
                j += 1;
            }
            edges.push([a, b]);
            edge_triangles.push(pair);
            i = j;
        }

        let mut vertex_triangle_offsets = vec![0u32; n_vertices + 1];
        for tri in triangles {
            for &v in tri {
                vertex_triangle_offsets[v as usize + 1] += 1;
            }
        }
        for v in 0..n_vertices {
            vertex_triangle_offsets[v + 1] += vertex_triangle_offsets[v];
        }
        let mut fill = vertex_triangle_offsets.clone();
        let mut vertex_triangles = vec![0u32; triangles.len() * 3];
        for (t, tri) in triangles.iter().enumerate() {
            for &v in tri {
                vertex_triangles[fill[v as usize] as usize] = t as u32;
                fill[v as usize] += 1;
            }
        }

        let mut vertex_neighbor_offsets = vec![0u32; n_vertices + 1];
        for &[a, b] in &edges {
            vertex_neighbor_offsets[a as usize + 1] += 1;
            vertex_neighbor_offsets[b as usize + 1] += 1;
        }
        for v in 0..n_vertices {
            vertex_neighbor_offsets[v + 1] += vertex_neighbor_offsets[v];
        }
        let mut fill = vertex_neighbor_offsets.clone();
        let mut vertex_neighbors = vec![0u32; edges.len() * 2];
        let mut vertex_neighbor_edges = vec![0u32; edges.len() * 2];
        // Edges are sorted by (a, b) with a < b, so vertex v first receives its neighbours
        // a < v (from edges (a, v), in increasing a), then its neighbours b > v (from edges
        // (v, b), in increasing b): every list comes out sorted.
        for (e, &[a, b]) in edges.iter().enumerate() {
            for (v, w) in [(a, b), (b, a)] {
                let slot = fill[v as usize] as usize;
                vertex_neighbors[slot] = w;
                vertex_neighbor_edges[slot] = e as u32;
                fill[v as usize] += 1;
            }
        }
        MeshTopology {
            edges,
            edge_triangles,
            triangle_edges,
            vertex_triangle_offsets,
            vertex_triangles,
            vertex_neighbor_offsets,
            vertex_neighbors,
            vertex_neighbor_edges,
        }
    }

    /// Triangles around vertex `v`.
    pub fn triangles_of(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.vertex_triangles
            [self.vertex_triangle_offsets[v] as usize..self.vertex_triangle_offsets[v + 1] as usize]
    }

    /// Neighbouring vertices of `v` (sorted) and the edges to them.
    pub fn neighbors_of(&self, v: u32) -> (&[u32], &[u32]) {
        let v = v as usize;
        let range =
            self.vertex_neighbor_offsets[v] as usize..self.vertex_neighbor_offsets[v + 1] as usize;
        (
            &self.vertex_neighbors[range.clone()],
            &self.vertex_neighbor_edges[range],
        )
    }

    /// The edge joining `a` and `b`, if any.
    pub fn edge_between(&self, a: u32, b: u32) -> Option<u32> {
        let (neighbors, edges) = self.neighbors_of(a);
        neighbors.binary_search(&b).ok().map(|k| edges[k])
    }

    /// Number of undirected edges.
    pub fn n_edges(&self) -> usize {
        self.edges.len()
    }
}

impl Fingerprint for MeshTopology {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.edges.fingerprint(h);
        self.edge_triangles.fingerprint(h);
    }
}

/// The half-edges `(min, max, triangle, corner, min→max?)` of `triangles` (edge `k` of a
/// triangle joins its corners `k` and `k + 1`), sorted by `(min, max, triangle, corner)`:
/// a counting sort by the smaller vertex, then an insertion sort of each (short) bucket.
pub(crate) fn sorted_half_edges(n_vertices: usize, triangles: &[[u32; 3]]) -> Vec<HalfEdge> {
    let mut offsets = vec![0u32; n_vertices + 1];
    for tri in triangles {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            offsets[a.min(b) as usize + 1] += 1;
        }
    }
    for v in 0..n_vertices {
        offsets[v + 1] += offsets[v];
    }
    let mut fill = offsets.clone();
    let mut half = vec![(0u32, 0u32, 0u32, 0u8, false) as HalfEdge; triangles.len() * 3];
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let slot = &mut fill[a.min(b) as usize];
            half[*slot as usize] = (a.min(b), a.max(b), t as u32, k as u8, a < b);
            *slot += 1;
        }
    }
    // Within a bucket the entries are in (triangle, corner) order; a stable sort by the larger
    // vertex gives the full order.
    for v in 0..n_vertices {
        let bucket = &mut half[offsets[v] as usize..offsets[v + 1] as usize];
        for i in 1..bucket.len() {
            let mut j = i;
            while j > 0 && bucket[j - 1].1 > bucket[j].1 {
                bucket.swap(j - 1, j);
                j -= 1;
            }
        }
    }
    half
}
