//! The six patches: the regions the 12 curves cut the surface into, their cube faces, the
//! topology check, and the splits that keep the harmonic map free of collapsed triangles.

use super::{MappingError, WorkingMesh};
use crate::math::cube::CubeFace;
use crate::mesh::NO_TRIANGLE;

/// The surface cut into six disks, one per cube face.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PatchLayout {
    /// The working mesh (after the pre-solve splits).
    pub mesh: WorkingMesh,
    /// The 12 curves (unchanged by the splits).
    pub curves: [Vec<u32>; 12],
    /// Cube face index (`CubeFace::index`) of each working triangle.
    pub triangle_face: Vec<u8>,
    /// Per vertex, bit k set when the vertex lies on curve k.
    pub curve_mask: Vec<u16>,
    /// Interior edges joining two vertices of one curve that were split.
    pub split_edges: usize,
    /// Triangles with three boundary vertices that were split at their centroid.
    pub split_triangles: usize,
}

/// Bit k set for the 4 curves bounding `face`.
pub fn face_curve_mask(face: CubeFace) -> u16 {
    face.edges().iter().fold(0u16, |m, &(e, _)| m | (1 << e))
}

/// Per vertex of `n`, bit k set when the vertex lies on curve k.
pub(crate) fn curve_masks(n: usize, curves: &[Vec<u32>; 12]) -> Vec<u16> {
    let mut mask = vec![0u16; n];
    for (k, curve) in curves.iter().enumerate() {
        for &v in curve {
            mask[v as usize] |= 1 << k;
        }
    }
    mask
}

/// Labels the triangles of `mesh` by cube face, verifies that each of the 6 regions is a disk
/// bounded by exactly its 4 curves, then splits the triangles and edges that would collapse in
/// the square.
pub fn partition(
    input_triangles: &[[u32; 3]],
    mesh: WorkingMesh,
    curves: [Vec<u32>; 12],
) -> Result<PatchLayout, MappingError> {
    let topo = &mesh.topology;
    let n_t = mesh.n_triangles();
    // Curve edges and the face on each side.
    let mut edge_curve = vec![u8::MAX; topo.n_edges()];
    let mut seed = vec![u8::MAX; n_t];
    let mut bad_seed = false;
    for (k, curve) in curves.iter().enumerate() {
        let (mut fwd, mut bwd) = (u8::MAX, u8::MAX);
        for face in CubeFace::ALL {
            for (e, forward) in face.edges() {
                if e as usize == k {
                    if forward {
                        fwd = face.index() as u8;
                    } else {
                        bwd = face.index() as u8;
                    }
                }
            }
        }
        for w in curve.windows(2) {
            let e = topo
                .edge_between(w[0], w[1])
                .expect("invariant: consecutive curve vertices share an edge");
            edge_curve[e as usize] = k as u8;
            let [a, _] = topo.edges[e as usize];
            let [t0, t1] = topo.edge_triangles[e as usize];
            let (left, right) = if w[0] == a { (t0, t1) } else { (t1, t0) };
            for (t, f) in [(left, fwd), (right, bwd)] {
                if seed[t as usize] != u8::MAX && seed[t as usize] != f {
                    bad_seed = true;
                }
                seed[t as usize] = f;
            }
        }
    }
    // Flood fill across non-curve edges.
    let mut region = vec![u32::MAX; n_t];
    let mut n_regions = 0u32;
    let mut stack = Vec::new();
    for start in 0..n_t {
        if region[start] != u32::MAX {
            continue;
        }
        region[start] = n_regions;
        stack.push(start as u32);
        while let Some(t) = stack.pop() {
            for &e in &topo.triangle_edges[t as usize] {
                if edge_curve[e as usize] != u8::MAX {
                    continue;
                }
                let [t0, t1] = topo.edge_triangles[e as usize];
                let o = if t0 == t { t1 } else { t0 };
                if o != NO_TRIANGLE && region[o as usize] == u32::MAX {
                    region[o as usize] = n_regions;
                    stack.push(o);
                }
            }
        }
        n_regions += 1;
    }
    let fail = |region: usize, euler: i64, boundary: usize, foreign: usize, reason| {
        MappingError::BadPatchTopology {
            regions: n_regions as usize,
            region,
            euler,
            boundary_edges: boundary,
            foreign_edges: foreign,
            reason,
        }
    };
    if bad_seed {
        return Err(fail(
            0,
            0,
            0,
            0,
            "a triangle lies on the sides of two faces",
        ));
    }
    if n_regions != 6 {
        return Err(fail(
            0,
            0,
            0,
            0,
            "the curves do not cut the surface into 6 regions",
        ));
    }
    let mut region_face = [u8::MAX; 6];
    for t in 0..n_t {
        if seed[t] != u8::MAX {
            let r = region[t] as usize;
            if region_face[r] != u8::MAX && region_face[r] != seed[t] {
                return Err(fail(r, 0, 0, 0, "a region touches the inside of two faces"));
            }
            region_face[r] = seed[t];
        }
    }
    let mut sorted = region_face;
    sorted.sort_unstable();
    if sorted != [0, 1, 2, 3, 4, 5] {
        return Err(fail(
            0,
            0,
            0,
            0,
            "the regions do not match the six faces one to one",
        ));
    }
    let triangle_face: Vec<u8> = region.iter().map(|&r| region_face[r as usize]).collect();
    // Euler characteristic and boundary of each region.
    for (r, &f) in region_face.iter().enumerate() {
        let face = CubeFace::ALL[f as usize];
        let mask = face_curve_mask(face);
        let mut seen = vec![false; mesh.n_vertices()];
        let (mut v, mut faces, mut boundary, mut foreign) = (0i64, 0i64, 0usize, 0usize);
        for t in 0..n_t {
            if triangle_face[t] != f {
                continue;
            }
            faces += 1;
            for &x in &mesh.triangles[t] {
                if !seen[x as usize] {
                    seen[x as usize] = true;
                    v += 1;
                }
            }
            for &e in &topo.triangle_edges[t] {
                let [t0, t1] = topo.edge_triangles[e as usize];
                let inside = |x: u32| x != NO_TRIANGLE && triangle_face[x as usize] == f;
                let k = edge_curve[e as usize];
                if inside(t0) && inside(t1) {
                    if k != u8::MAX {
                        foreign += 1;
                    }
                } else {
                    boundary += 1;
                    if k == u8::MAX || mask & (1 << k) == 0 {
                        foreign += 1;
                    }
                }
            }
        }
        let edges = (3 * faces + boundary as i64) / 2;
        let euler = v - edges + faces;
        let want_boundary: usize = face
            .edges()
            .iter()
            .map(|&(e, _)| curves[e as usize].len() - 1)
            .sum();
        if euler != 1 || foreign != 0 || boundary != want_boundary {
            return Err(fail(
                r,
                euler,
                boundary,
                foreign,
                "a patch is not a disk bounded by exactly its 4 curves",
            ));
        }
    }
    // Pre-solve splits: interior edges joining two vertices of one curve, then triangles with
    // three boundary vertices.
    let mask = curve_masks(mesh.n_vertices(), &curves);
    let edges: Vec<u32> = (0..topo.n_edges() as u32)
        .filter(|&e| {
            let [a, b] = topo.edges[e as usize];
            edge_curve[e as usize] == u8::MAX && mask[a as usize] & mask[b as usize] != 0
        })
        .collect();
    let (mesh, triangle_face, split_edges) = if edges.is_empty() {
        (mesh, triangle_face, 0)
    } else {
        let (m, _, source) = mesh.split_edges(input_triangles, &edges);
        let tf = source.iter().map(|&s| triangle_face[s as usize]).collect();
        (m, tf, edges.len())
    };
    let mask = curve_masks(mesh.n_vertices(), &curves);
    let tris: Vec<u32> = (0..mesh.n_triangles() as u32)
        .filter(|&t| {
            mesh.triangles[t as usize]
                .iter()
                .all(|&v| mask[v as usize] != 0)
        })
        .collect();
    let (mesh, triangle_face, split_triangles) = if tris.is_empty() {
        (mesh, triangle_face, 0)
    } else {
        let (m, source) = mesh.split_triangles(input_triangles, &tris);
        let tf = source.iter().map(|&s| triangle_face[s as usize]).collect();
        (m, tf, tris.len())
    };
    let curve_mask = curve_masks(mesh.n_vertices(), &curves);
    Ok(PatchLayout {
        mesh,
        curves,
        triangle_face,
        curve_mask,
        split_edges,
        split_triangles,
    })
}
