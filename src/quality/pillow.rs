//! Pillowing (paper §3.3, Fig. 8–9; theory note A.2): one hex layer on the boundary.
//!
//! Rule:
//! 1. Every boundary node (a corner of a boundary face, or a hanging node on a boundary
//!    face's edge or face) gets a copy; copies are numbered `n, n+1, …` in increasing order
//!    of the original node and keep the original (surface) position.
//! 2. Each boundary face `(a, b, c, d)` of element `e` (local face `f`, corners in the
//!    outward counter-clockwise order of [`FACES`]) gives one pillow hex
//!    `[a, b, c, d, a', b', c', d']`: its bottom face is the old face seen from outside, so
//!    the hex has the orientation of `e` (positive Jacobian on a valid mesh). Pillow hexes
//!    are appended after the old elements in boundary-list order; hanging nodes on the old
//!    face's edges reappear on the pillow hex's bottom edges (original) and top edges (copy).
//! 3. Each original boundary node moves inward by `δ = κ · ℓ_min` along the averaged inward
//!    normal (mean of the unit outward normals of its incident boundary faces, negated and
//!    normalised; where those normals cancel, towards the mean centre of the node's
//!    elements), `ℓ_min` the shortest boundary edge segment at the node (segments between
//!    consecutive nodes, hanging nodes included).
//! 4. Local shrink: while some virtual hex is *inverted by the move* — a pillow hex whose
//!    worst corner scaled Jacobian is ≤ 0, or an old one that was positive and now is ≤ 0 or
//!    that was already ≤ 0 and got worse — the displacement of every moved node of that
//!    virtual hex is halved (at most [`PillowConfig::max_shrink_rounds`] rounds).
//!
//! Knot intervals ([`PillowEdge`]): the 4 edges along the pillowing direction of every pillow
//! hex (local edges 8–11, `a→a'` …) get the global constant [`PillowConfig::c`] (theory note
//! §2.4: one constant for the whole mesh); the bottom edges (0–3) are the old face's edges and
//! keep their intervals, the top edges (4–7) copy the interval of the bottom edge below them.

use glam::DVec3;

use super::virtual_hex::VirtualHexes;
use super::{check, hex_centre, ElementHanging, HexMesh, QualityError};
use crate::math::hex::{edge_index, FACES};
use crate::par;

/// One boundary face: element `hex`, local face `face` (index into [`FACES`]; outward).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct BoundaryFace {
    /// Element index.
    pub hex: u32,
    /// Local face index (0..6, [`FACES`] order).
    pub face: u8,
}

/// Pillowing parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PillowConfig {
    /// Inward offset of the old boundary nodes as a fraction of the shortest incident boundary
    /// edge. Default 0.4 (theory note A.2: 0.3–0.5; half-way keeps both layers well shaped
    /// on a uniform grid). Range (0, 1).
    pub kappa: f64,
    /// Knot interval of every edge along the pillowing direction (theory note §2.4: it must be
    /// one constant for the whole mesh so that the boundary surface is the boundary T-spline
    /// surface; the paper gives no value). Default 1/16, the order of the finest octree
    /// intervals of the paper's meshes (levels 4–6), so pillow Bézier elements have a
    /// parametric aspect close to their neighbours'. Range c > 0.
    pub c: f64,
    /// Maximum halvings of the inward move in the local shrink. Default 30.
    pub max_shrink_rounds: u32,
}

impl PillowConfig {
    /// The defaults (see the field docs).
    pub fn paper_defaults() -> Self {
        PillowConfig {
            kappa: 0.4,
            c: 0.0625,
            max_shrink_rounds: 30,
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), QualityError> {
        check(
            "pillow.kappa",
            self.kappa,
            self.kappa > 0.0 && self.kappa < 1.0,
            "0 < kappa < 1",
        )?;
        check(
            "pillow.c",
            self.c,
            self.c > 0.0 && self.c <= 1.0,
            "0 < c <= 1 (cube parameter units)",
        )?;
        check(
            "pillow.max_shrink_rounds",
            f64::from(self.max_shrink_rounds),
            self.max_shrink_rounds <= 60,
            "at most 60",
        )
    }
}

/// Role of a local edge of a pillow hex for knot-interval bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PillowEdge {
    /// Local edges 0–3: the old boundary face's edge (keeps its knot interval).
    Inner,
    /// Local edges 4–7: the copy of inner edge `e − 4` (same knot interval).
    Outer,
    /// Local edges 8–11: along the pillowing direction (knot interval [`PillowConfig::c`]).
    Normal,
}

impl PillowEdge {
    /// Role of local edge `e` (0..12, VTK edge order) of a pillow hex.
    pub fn of_local_edge(e: usize) -> PillowEdge {
        match e {
            0..=3 => PillowEdge::Inner,
            4..=7 => PillowEdge::Outer,
            _ => PillowEdge::Normal,
        }
    }
}

/// The pillowed mesh and its bookkeeping.
#[derive(Debug, Clone, PartialEq)]
pub struct PillowResult {
    /// Old nodes (indices unchanged, boundary ones moved inward) then the copies; old
    /// elements (unchanged indices) then one pillow hex per boundary face.
    pub mesh: HexMesh,
    /// `copy_of[i]` = the original of node `n_old + i`.
    pub copy_of: Vec<u32>,
    /// Index of the first pillow hex (= number of old elements).
    pub first_pillow_hex: u32,
    /// For pillow hex `first_pillow_hex + i`, the boundary face it was built on.
    pub source_faces: Vec<BoundaryFace>,
    /// The new boundary: the top face (local face 5, ZMax) of every pillow hex.
    pub boundary: Vec<BoundaryFace>,
    /// `(original, copy)` for every boundary node: the edges along the pillowing direction
    /// (knot interval [`PillowResult::c`]).
    pub normal_edges: Vec<[u32; 2]>,
    /// The knot interval of the normal edges ([`PillowConfig::c`]).
    pub c: f64,
    /// Smallest fraction of `κ·ℓ_min` a node kept after the local shrink (1 = no shrink).
    pub min_offset_fraction: f64,
    /// Shrink rounds used.
    pub shrink_rounds: u32,
    /// Virtual hexes still inverted by the move after the last round (0 on success).
    pub inverted: usize,
}

/// The boundary faces of a conforming mesh (faces used by exactly one element), sorted by
/// `(hex, face)`. Not for meshes with hanging nodes: there a coarse face and its finer
/// neighbours do not match (the octree supplies its boundary list itself).
pub fn conforming_boundary_faces(hexes: &[[u32; 8]]) -> Vec<BoundaryFace> {
    let mut keys: Vec<([u32; 4], BoundaryFace)> = Vec::with_capacity(hexes.len() * 6);
    for (h, nodes) in hexes.iter().enumerate() {
        for (f, face) in FACES.iter().enumerate() {
            let mut k = face.map(|c| nodes[c as usize]);
            k.sort_unstable();
            keys.push((
                k,
                BoundaryFace {
                    hex: h as u32,
                    face: f as u8,
                },
            ));
        }
    }
    keys.sort_unstable();
    let mut out = Vec::new();
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j].0 == keys[i].0 {
            j += 1;
        }
        if j == i + 1 {
            out.push(keys[i].1);
        }
        i = j;
    }
    out.sort_unstable();
    out
}

/// The outward corner nodes of a boundary face and, per side, its hanging midpoint.
fn face_nodes(mesh: &HexMesh, bf: BoundaryFace) -> ([u32; 4], [Option<u32>; 4], Option<u32>) {
    let hex = mesh.hexes[bf.hex as usize];
    let local = FACES[bf.face as usize];
    let hanging = mesh.hanging_of(bf.hex as usize);
    let sides = std::array::from_fn(|s| {
        let e = edge_index(local[s], local[(s + 1) % 4]).expect("invariant: face sides are edges");
        hanging.edges[e]
    });
    (
        local.map(|c| hex[c as usize]),
        sides,
        hanging.faces[bf.face as usize],
    )
}

/// Pillows `mesh` on the boundary faces `boundary` (see the module docs).
pub fn pillow(
    mesh: &HexMesh,
    boundary: &[BoundaryFace],
    cfg: &PillowConfig,
) -> Result<PillowResult, QualityError> {
    cfg.validate()?;
    let n = mesh.positions.len();
    let n_hex = mesh.hexes.len();
    if !mesh.hanging.is_empty() && mesh.hanging.len() != n_hex {
        return Err(QualityError::HangingLength {
            hanging: mesh.hanging.len(),
            elements: n_hex,
        });
    }
    let mut seen = boundary.to_vec();
    seen.sort_unstable();
    if let Some(w) = seen.windows(2).find(|w| w[0] == w[1]) {
        let bf = w[0];
        let index = boundary
            .iter()
            .rposition(|&b| b == bf)
            .expect("invariant: the duplicate comes from the list");
        return Err(QualityError::DuplicateBoundaryFace {
            index,
            hex: bf.hex,
            face: bf.face,
        });
    }
    for (index, bf) in boundary.iter().enumerate() {
        if bf.hex as usize >= n_hex || bf.face >= 6 {
            return Err(QualityError::BadBoundaryFace {
                index,
                hex: bf.hex,
                face: bf.face,
                n_hexes: n_hex,
            });
        }
    }
    for (e, h) in mesh.hexes.iter().enumerate() {
        let hn = mesh.hanging_of(e);
        for node in h.iter().copied().chain(hn.nodes()) {
            if node as usize >= n {
                return Err(QualityError::NodeOutOfRange {
                    element: e,
                    node,
                    n_nodes: n,
                });
            }
        }
    }

    // 1. Boundary nodes, normals, shortest incident segments.
    let faces: Vec<_> = boundary.iter().map(|&bf| face_nodes(mesh, bf)).collect();
    let mut on_boundary = vec![false; n];
    let mut normal_sum = vec![DVec3::ZERO; n];
    let mut min_len = vec![f64::INFINITY; n];
    let p = &mesh.positions;
    for (corners, sides, centre) in &faces {
        let q = corners.map(|c| p[c as usize]);
        let normal = (q[2] - q[0]).cross(q[3] - q[1]).normalize_or_zero();
        let mut ring: Vec<u32> = Vec::with_capacity(8);
        for s in 0..4 {
            ring.push(corners[s]);
            if let Some(m) = sides[s] {
                ring.push(m);
            }
        }
        for (k, &a) in ring.iter().enumerate() {
            let b = ring[(k + 1) % ring.len()];
            let len = (p[a as usize] - p[b as usize]).length();
            for x in [a, b] {
                min_len[x as usize] = min_len[x as usize].min(len);
            }
        }
        for &a in ring.iter().chain(centre.iter()) {
            on_boundary[a as usize] = true;
            normal_sum[a as usize] += normal;
        }
        if let Some(cn) = centre {
            for &a in corners {
                let len = (p[a as usize] - p[*cn as usize]).length();
                min_len[*cn as usize] = min_len[*cn as usize].min(len);
            }
        }
    }
    let mut copy = vec![u32::MAX; n];
    let mut copy_of = Vec::new();
    for i in 0..n {
        if on_boundary[i] {
            copy[i] = (n + copy_of.len()) as u32;
            copy_of.push(i as u32);
        }
    }
    let mut offset = vec![DVec3::ZERO; n];
    for &i in &copy_of {
        let s = normal_sum[i as usize];
        let norm = s.length();
        let inward = if norm.is_nan() || norm <= 1e-9 {
            // The boundary faces at the node cancel (the surface folds back within one
            // element): move towards the mean centre of the node's elements instead.
            let pi = p[i as usize];
            let (sum, count) = mesh
                .hexes
                .iter()
                .filter(|h| h.contains(&i))
                .fold((DVec3::ZERO, 0usize), |(acc, c), h| {
                    (acc + hex_centre(h, p), c + 1)
                });
            let towards = if count > 0 {
                sum / count as f64 - pi
            } else {
                DVec3::ZERO
            };
            towards
                .try_normalize()
                .ok_or(QualityError::DegenerateNormal { node: i, norm })?
        } else {
            -s / norm
        };
        offset[i as usize] = inward * (cfg.kappa * min_len[i as usize]);
    }

    // 2. The new mesh.
    let mut hexes = mesh.hexes.clone();
    let any_hanging = faces
        .iter()
        .any(|(_, s, c)| s.iter().any(Option::is_some) || c.is_some())
        || !mesh.hanging.is_empty();
    let mut hanging: Vec<ElementHanging> = if any_hanging {
        (0..n_hex).map(|e| mesh.hanging_of(e)).collect()
    } else {
        Vec::new()
    };
    for (corners, sides, centre) in &faces {
        let mut h = [0u32; 8];
        for s in 0..4 {
            h[s] = corners[s];
            h[s + 4] = copy[corners[s] as usize];
        }
        hexes.push(h);
        if any_hanging {
            let mut eh = ElementHanging::default();
            for (s, side) in sides.iter().enumerate() {
                if let Some(m) = *side {
                    let (a, b) = (s as u8, ((s + 1) % 4) as u8);
                    let lo = edge_index(a, b).expect("invariant: bottom side is an edge");
                    let hi = edge_index(a + 4, b + 4).expect("invariant: top side is an edge");
                    eh.edges[lo] = Some(m);
                    eh.edges[hi] = Some(copy[m as usize]);
                }
            }
            if let Some(cn) = centre {
                eh.faces[4] = Some(*cn);
                eh.faces[5] = Some(copy[*cn as usize]);
            }
            hanging.push(eh);
        }
    }
    let mut positions: Vec<DVec3> = mesh.positions.clone();
    positions.extend(copy_of.iter().map(|&i| p[i as usize]));
    let vh = VirtualHexes::build(positions.len(), &hexes, &hanging)?;
    let before = par::map_range(vh.len(), |v| {
        if vh.element(v) < n_hex {
            vh.min_scaled_jacobian(v, &positions)
        } else {
            f64::INFINITY
        }
    });

    // 3–4. Move inward, shrink locally.
    let original = positions.clone();
    let mut fraction = vec![1.0f64; n];
    let place = |fraction: &[f64], out: &mut Vec<DVec3>| {
        for &i in &copy_of {
            out[i as usize] = original[i as usize] + fraction[i as usize] * offset[i as usize];
        }
    };
    place(&fraction, &mut positions);
    let mut rounds = 0;
    let inverted = loop {
        let now = par::map_range(vh.len(), |v| vh.min_scaled_jacobian(v, &positions));
        let bad: Vec<usize> = (0..vh.len())
            .filter(|&v| {
                let (b, q) = (before[v], now[v]);
                if b == f64::INFINITY {
                    q <= 0.0
                } else {
                    (b > 0.0 && q <= 0.0) || (b <= 0.0 && q < b)
                }
            })
            .collect();
        if bad.is_empty() || rounds >= cfg.max_shrink_rounds {
            break bad.len();
        }
        let mut hit = vec![false; n];
        for &v in &bad {
            for node in vh.nodes(v) {
                if (node as usize) < n && on_boundary[node as usize] {
                    hit[node as usize] = true;
                }
            }
        }
        for i in 0..n {
            if hit[i] {
                fraction[i] *= 0.5;
            }
        }
        place(&fraction, &mut positions);
        rounds += 1;
    };
    let min_offset_fraction = copy_of
        .iter()
        .map(|&i| fraction[i as usize])
        .fold(1.0, f64::min);
    let source_faces = boundary.to_vec();
    let boundary_out = (0..boundary.len())
        .map(|i| BoundaryFace {
            hex: (n_hex + i) as u32,
            face: 5,
        })
        .collect();
    let normal_edges = copy_of.iter().map(|&i| [i, copy[i as usize]]).collect();
    Ok(PillowResult {
        mesh: HexMesh {
            positions,
            hexes,
            hanging,
        },
        copy_of,
        first_pillow_hex: n_hex as u32,
        source_faces,
        boundary: boundary_out,
        normal_edges,
        c: cfg.c,
        min_offset_fraction,
        shrink_rounds: rounds,
        inverted,
    })
}
