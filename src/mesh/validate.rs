//! Welding and validation of a raw mesh (see `InputMesh::from_raw`).

use std::collections::HashMap;

use glam::DVec3;

use super::topology::HalfEdge;
use super::{
    signed_volume, InputDefect, InputMesh, MeshReport, MeshTopology, ReadHints, MAX_COORDINATE,
    MAX_LISTED, MIN_DIAGONAL,
};
use crate::io::RawMesh;
use crate::stage::Diagnostic;

/// A triangle whose doubled area is at most this fraction of its longest edge squared counts as
/// zero-area: a few ulps, so only numerically flat triangles are rejected (the worst accepted
/// mesh in the test set, nefertiti, has quality 1.6e-3).
const ZERO_AREA_RELATIVE: f64 = 8.0 * f64::EPSILON;

pub(super) fn validate(
    raw: RawMesh,
    hints: ReadHints,
) -> Result<(InputMesh, MeshReport), InputDefect> {
    let RawMesh {
        positions,
        triangles: raw_triangles,
    } = raw;
    let mut report = MeshReport {
        raw_vertices: positions.len(),
        raw_triangles: raw_triangles.len(),
        ..MeshReport::default()
    };
    if positions.len() < 4 || raw_triangles.len() < 4 {
        return Err(InputDefect::TooSmall {
            vertices: positions.len(),
            triangles: raw_triangles.len(),
        });
    }

    let non_finite: Vec<usize> = positions
        .iter()
        .enumerate()
        .filter(|(_, p)| !p.is_finite())
        .map(|(i, _)| i)
        .collect();
    if !non_finite.is_empty() {
        return Err(InputDefect::NonFiniteCoordinates {
            count: non_finite.len(),
            first: non_finite.into_iter().take(MAX_LISTED).collect(),
        });
    }

    let n_raw = positions.len() as u64;
    let mut out_of_range = Vec::new();
    let mut n_out_of_range = 0;
    for (t, tri) in raw_triangles.iter().enumerate() {
        for &v in tri {
            if v >= n_raw {
                n_out_of_range += 1;
                if out_of_range.len() < MAX_LISTED {
                    out_of_range.push((t, v));
                }
            }
        }
    }
    if n_out_of_range > 0 {
        return Err(InputDefect::IndexOutOfRange {
            count: n_out_of_range,
            vertices: positions.len(),
            first: out_of_range,
        });
    }

    // Weld exactly coincident vertices (bit patterns, with -0.0 read as 0.0).
    let mut canonical = vec![0u32; positions.len()];
    let mut first_at: HashMap<[u64; 3], u32, FastHash> =
        HashMap::with_capacity_and_hasher(positions.len(), FastHash::default());
    for (i, p) in positions.iter().enumerate() {
        let key = (*p + DVec3::ZERO).to_array().map(f64::to_bits);
        let slot = *first_at.entry(key).or_insert(i as u32);
        canonical[i] = slot;
        if slot != i as u32 {
            report.welded_vertices += 1;
        }
    }
    drop(first_at);

    // Drop unreferenced vertices and renumber in order of first appearance in the file.
    let mut new_index = vec![u32::MAX; positions.len()];
    for tri in &raw_triangles {
        for &v in tri {
            new_index[canonical[v as usize] as usize] = 0;
        }
    }
    let mut kept = Vec::new();
    for (i, slot) in new_index.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = kept.len() as u32;
            kept.push(positions[i]);
        }
    }
    report.unreferenced_vertices = positions.len() - report.welded_vertices - kept.len();
    report.unreferenced_vertices += hints.dropped_unreferenced;
    report.raw_vertices += hints.dropped_unreferenced;
    let positions = kept;
    let mut triangles: Vec<[u32; 3]> = raw_triangles
        .iter()
        .map(|tri| tri.map(|v| new_index[canonical[v as usize] as usize]))
        .collect();
    if report.welded_vertices > 0 && hints.shares_vertices {
        report.diagnostics.push(Diagnostic::new(
            "welded_vertices",
            format!(
                "{} vertices had the exact coordinates of an earlier vertex and were merged",
                report.welded_vertices
            ),
        ));
    }
    if report.unreferenced_vertices > 0 {
        report.diagnostics.push(Diagnostic::new(
            "unreferenced_vertices",
            format!(
                "{} vertices were not used by any triangle and were dropped",
                report.unreferenced_vertices
            ),
        ));
    }
    if positions.len() < 4 {
        return Err(InputDefect::TooSmall {
            vertices: positions.len(),
            triangles: triangles.len(),
        });
    }

    let (lo, hi, max_abs) = positions.iter().fold(
        (DVec3::INFINITY, DVec3::NEG_INFINITY, 0.0f64),
        |(lo, hi, m), p| (lo.min(*p), hi.max(*p), m.max(p.abs().max_element())),
    );
    // Scaled, so that the length itself neither overflows nor underflows.
    let span = hi - lo;
    let largest = span.max_element();
    let diagonal = if largest > 0.0 && largest.is_finite() {
        largest * (span / largest).length()
    } else {
        largest
    };
    let in_range = |x: f64| (MIN_DIAGONAL..=MAX_COORDINATE).contains(&x);
    if max_abs > MAX_COORDINATE || !in_range(diagonal) {
        return Err(InputDefect::CoordinateRange { max_abs, diagonal });
    }

    let degenerate: Vec<usize> = triangles
        .iter()
        .enumerate()
        .filter(|(_, &[a, b, c])| {
            if a == b || b == c || a == c {
                return true;
            }
            let (pa, pb, pc) = (
                positions[a as usize],
                positions[b as usize],
                positions[c as usize],
            );
            let longest = (pb - pa)
                .length_squared()
                .max((pc - pb).length_squared())
                .max((pa - pc).length_squared());
            (pb - pa).cross(pc - pa).length() <= ZERO_AREA_RELATIVE * longest
        })
        .map(|(t, _)| t)
        .collect();
    if !degenerate.is_empty() {
        return Err(InputDefect::DegenerateTriangles {
            count: degenerate.len(),
            first: degenerate.into_iter().take(MAX_LISTED).collect(),
        });
    }

    let by_vertex_set = sorted_vertex_sets(positions.len(), &triangles);
    let duplicates: Vec<(usize, usize)> = by_vertex_set
        .windows(2)
        .filter(|w| w[0].0 == w[1].0)
        .map(|w| (w[0].1, w[1].1))
        .collect();
    if !duplicates.is_empty() {
        return Err(InputDefect::DuplicateTriangles {
            count: duplicates.len(),
            first: duplicates.into_iter().take(MAX_LISTED).collect(),
        });
    }
    drop(by_vertex_set);

    let half = check_edges(positions.len(), &triangles)?;

    let topology = MeshTopology::from_sorted_half_edges(positions.len(), &triangles, half);
    let components = triangle_components(&triangles, &topology);
    if components.len() > 1 {
        return Err(InputDefect::MultipleComponents {
            count: components.len(),
            sizes: components.into_iter().take(MAX_LISTED).collect(),
        });
    }
    let euler = positions.len() as i64 - topology.n_edges() as i64 + triangles.len() as i64;
    if euler != 2 {
        return Err(InputDefect::WrongGenus {
            euler,
            genus: (2 - euler) / 2,
        });
    }

    let volume = signed_volume(&positions, &triangles);
    if !volume.is_finite() || volume == 0.0 {
        return Err(InputDefect::ZeroVolume { volume });
    }
    let topology = if volume < 0.0 {
        for tri in &mut triangles {
            tri.swap(1, 2);
        }
        report.flipped = true;
        report.diagnostics.push(Diagnostic::new(
            "flipped_inward_mesh",
            format!(
                "the triangles were oriented inward (signed volume {volume:e}); all were flipped"
            ),
        ));
        MeshTopology::build(positions.len(), &triangles)
    } else {
        topology
    };

    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for &p in &positions {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    Ok((
        InputMesh {
            positions,
            triangles,
            topology,
            bbox: [lo, hi],
        },
        report,
    ))
}

/// Each triangle's sorted vertex triple with its index, sorted by (triple, index): a counting
/// sort by the smallest vertex, then an insertion sort of each short bucket.
fn sorted_vertex_sets(n_vertices: usize, triangles: &[[u32; 3]]) -> Vec<([u32; 3], usize)> {
    let keys: Vec<[u32; 3]> = triangles
        .iter()
        .map(|tri| {
            let mut key = *tri;
            key.sort_unstable();
            key
        })
        .collect();
    let mut offsets = vec![0u32; n_vertices + 1];
    for key in &keys {
        offsets[key[0] as usize + 1] += 1;
    }
    for v in 0..n_vertices {
        offsets[v + 1] += offsets[v];
    }
    let mut fill = offsets.clone();
    let mut sorted = vec![([0u32; 3], 0usize); keys.len()];
    for (t, key) in keys.into_iter().enumerate() {
        let slot = &mut fill[key[0] as usize];
        sorted[*slot as usize] = (key, t);
        *slot += 1;
    }
    for v in 0..n_vertices {
        let bucket = &mut sorted[offsets[v] as usize..offsets[v + 1] as usize];
        for i in 1..bucket.len() {
            let mut j = i;
            while j > 0 && bucket[j - 1].0 > bucket[j].0 {
                bucket.swap(j - 1, j);
                j -= 1;
            }
        }
    }
    sorted
}

/// Edge-based checks in priority order: non-manifold edges, holes, pinch vertices, orientation.
/// Returns the sorted half-edges for [`MeshTopology::from_sorted_half_edges`].
fn check_edges(n_vertices: usize, triangles: &[[u32; 3]]) -> Result<Vec<HalfEdge>, InputDefect> {
    // (min, max, triangle, corner index of the edge start, forward?)
    let half = super::topology::sorted_half_edges(n_vertices, triangles);
    let groups: Vec<&[HalfEdge]> = half.chunk_by(|x, y| x.0 == y.0 && x.1 == y.1).collect();

    let non_manifold: Vec<[u32; 2]> = groups
        .iter()
        .filter(|g| g.len() > 2)
        .map(|g| [g[0].0, g[0].1])
        .collect();
    if !non_manifold.is_empty() {
        return Err(InputDefect::NonManifoldEdges {
            count: non_manifold.len(),
            first: non_manifold.into_iter().take(MAX_LISTED).collect(),
        });
    }

    let boundary: Vec<[u32; 2]> = groups
        .iter()
        .filter(|g| g.len() == 1)
        .map(|g| [g[0].0, g[0].1])
        .collect();
    if !boundary.is_empty() {
        let mut sets = UnionFind::new(n_vertices);
        for &[a, b] in &boundary {
            sets.union(a as usize, b as usize);
        }
        let mut roots: Vec<usize> = boundary
            .iter()
            .map(|&[a, _]| sets.find(a as usize))
            .collect();
        roots.sort_unstable();
        roots.dedup();
        return Err(InputDefect::OpenSurface {
            count: boundary.len(),
            loops: roots.len(),
            first: boundary.into_iter().take(MAX_LISTED).collect(),
        });
    }

    // Fans: corners (t, k) around a vertex joined across the edges that contain the vertex.
    let mut corners = UnionFind::new(triangles.len() * 3);
    // Half-edge k of triangle t runs from corner k to corner k + 1; `forward` says whether
    // that is from the smaller vertex to the larger.
    let corners_of = |h: &HalfEdge| -> (usize, usize) {
        let (t, k) = (h.2 as usize, usize::from(h.3));
        let (from, to) = (t * 3 + k, t * 3 + (k + 1) % 3);
        if h.4 {
            (from, to)
        } else {
            (to, from)
        }
    };
    for g in &groups {
        let ((a0, b0), (a1, b1)) = (corners_of(&g[0]), corners_of(&g[1]));
        corners.union(a0, a1);
        corners.union(b0, b1);
    }
    let mut fans_per_vertex = vec![0u32; n_vertices];
    let mut seen_root = vec![false; triangles.len() * 3];
    for (t, tri) in triangles.iter().enumerate() {
        for (k, &v) in tri.iter().enumerate() {
            let root = corners.find(t * 3 + k);
            if !seen_root[root] {
                seen_root[root] = true;
                fans_per_vertex[v as usize] += 1;
            }
        }
    }
    let pinched: Vec<u32> = (0..n_vertices as u32)
        .filter(|&v| fans_per_vertex[v as usize] > 1)
        .collect();
    if !pinched.is_empty() {
        return Err(InputDefect::NonManifoldVertices {
            count: pinched.len(),
            first: pinched.into_iter().take(MAX_LISTED).collect(),
        });
    }

    let same_direction: Vec<[u32; 2]> = groups
        .iter()
        .filter(|g| g[0].4 == g[1].4)
        .map(|g| [g[0].0, g[0].1])
        .collect();
    if !same_direction.is_empty() {
        return Err(InputDefect::InconsistentOrientation {
            count: same_direction.len(),
            orientable: is_orientable(triangles.len(), &groups),
            first: same_direction.into_iter().take(MAX_LISTED).collect(),
        });
    }
    drop(groups);
    Ok(half)
}

/// Whether flips of some triangles can make every edge opposite-directed (2-colouring of the
/// "must flip relative to each other" graph, per connected component).
fn is_orientable(n_triangles: usize, groups: &[&[HalfEdge]]) -> bool {
    let mut adjacency: Vec<Vec<(u32, bool)>> = vec![Vec::new(); n_triangles];
    for g in groups {
        let (t0, t1) = (g[0].2, g[1].2);
        let must_differ = g[0].4 == g[1].4;
        adjacency[t0 as usize].push((t1, must_differ));
        adjacency[t1 as usize].push((t0, must_differ));
    }
    let mut flip: Vec<Option<bool>> = vec![None; n_triangles];
    for start in 0..n_triangles {
        if flip[start].is_some() {
            continue;
        }
        flip[start] = Some(false);
        let mut stack = vec![start];
        while let Some(t) = stack.pop() {
            let ft = flip[t].unwrap_or(false);
            for &(u, differ) in &adjacency[t] {
                let want = ft ^ differ;
                match flip[u as usize] {
                    None => {
                        flip[u as usize] = Some(want);
                        stack.push(u as usize);
                    }
                    Some(f) if f != want => return false,
                    Some(_) => {}
                }
            }
        }
    }
    true
}

/// Triangle counts of the connected components, largest first.
fn triangle_components(triangles: &[[u32; 3]], topology: &MeshTopology) -> Vec<usize> {
    let mut sets = UnionFind::new(triangles.len());
    for pair in &topology.edge_triangles {
        sets.union(pair[0] as usize, pair[1] as usize);
    }
    let mut counts = vec![0usize; triangles.len()];
    for t in 0..triangles.len() {
        counts[sets.find(t)] += 1;
    }
    let mut sizes: Vec<usize> = counts.into_iter().filter(|&c| c > 0).collect();
    sizes.sort_unstable_by(|a, b| b.cmp(a));
    sizes
}

/// A multiply-rotate hasher for the weld map (keys are f64 bit patterns; no DoS concern, and
/// SipHash costs more than the rest of the weld).
#[derive(Default, Clone, Copy)]
struct FastHasher(u64);

impl std::hash::Hasher for FastHasher {
    fn finish(&self) -> u64 {
        // The multiply only mixes low bits upwards; fold the high bits back down.
        let x = self.0 ^ (self.0 >> 32);
        x.wrapping_mul(0x94_d0_49_bb_13_31_11_eb) ^ (x >> 29)
    }
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

type FastHash = std::hash::BuildHasherDefault<FastHasher>;

/// Disjoint sets with path halving and union by size.
pub(crate) struct UnionFind {
    parent: Vec<usize>,
    size: Vec<usize>,
}

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n).collect(),
            size: vec![1; n],
        }
    }
    pub(crate) fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }
    pub(crate) fn union(&mut self, a: usize, b: usize) {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return;
        }
        if self.size[a] < self.size[b] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b] = a;
        self.size[a] += self.size[b];
    }
}
