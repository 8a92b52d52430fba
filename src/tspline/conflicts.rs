//! Gap detection (theory §3.2–3.3, step B at the knot level): interior faces whose two sides
//! see different active functions, or different knot vectors for the same function once mapped
//! through the face's frame map. These are the entities the reconcile step acts on.

use super::ien::{IenEntry, InteriorFace};

/// How one function disagrees across a face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ConflictKind {
    /// The function's trace on the face is non-zero from side `side` (0 or 1, index into
    /// [`FaceConflict::elements`]) only.
    OneSided {
        /// The side whose IEN has it.
        side: u8,
    },
    /// Both sides have it, but the knot vectors differ after mapping (bit k set: axis k of
    /// `elements[0]`'s frame differs).
    KnotMismatch {
        /// Bit mask of the differing axes.
        axes: u8,
    },
}

/// One function in conflict on a face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FunctionConflict {
    /// Node id of the function.
    pub node: u32,
    /// What differs.
    pub kind: ConflictKind,
}

/// An interior face piece whose two sides disagree (a "conflicting" entity).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FaceConflict {
    /// The face (elements, map, normal axis, rectangle in `elements[0]`'s frame).
    pub face: InteriorFace,
    /// The disagreeing functions, by node id.
    pub functions: Vec<FunctionConflict>,
    /// L∞ distance in units from the face piece to the nearest of the 12 closed cube edges,
    /// measured in `elements[0]`'s own chart (0 at the extraordinary edges, the corners A..H
    /// and within c of A'..H').
    pub feature_distance: i64,
}

/// L∞ distance of the box `[lo, hi]` (own-chart coordinates) to the 12 closed cube edges.
pub fn cube_edge_distance(lo: [i64; 3], hi: [i64; 3], n: i64) -> i64 {
    let gap = |a: i64, b: i64, x0: i64, x1: i64| (x0 - b).max(a - x1).max(0);
    let mut best = i64::MAX;
    for along in 0..3 {
        let (u, v) = ((along + 1) % 3, (along + 2) % 3);
        for pu in [0, n] {
            for pv in [0, n] {
                let d = gap(lo[along], hi[along], 0, n)
                    .max(gap(lo[u], hi[u], pu, pu))
                    .max(gap(lo[v], hi[v], pv, pv));
                best = best.min(d);
            }
        }
    }
    best
}

/// Functions whose trace on the face piece (element frame) is non-zero.
fn trace_set(
    ien: &[IenEntry],
    face: &InteriorFace,
    xf: Option<&super::xform::Xform>,
) -> Vec<(u32, [[i64; 5]; 3])> {
    let a = face.axis as usize;
    let p = face.lo[a];
    let mut out: Vec<(u32, [[i64; 5]; 3])> = ien
        .iter()
        .map(|f| (f.node, xf.map_or(f.knots, |x| x.map_knots(f.knots))))
        .filter(|(_, kn)| {
            kn[a][0] < p
                && p < kn[a][4]
                && (0..3)
                    .filter(|&k| k != a)
                    .all(|k| kn[k][0] < face.hi[k] && face.lo[k] < kn[k][4])
        })
        .collect();
    out.sort_unstable_by_key(|&(n, _)| n);
    out
}

/// Compares the two sides of every interior face; returns the conflicting ones in face order.
///
/// `ien[e]` is element `e`'s list of (node, local knot vectors in e's frame; element frames are
/// their charts' global coordinates); `n` is the cube side in units.
pub fn find_face_conflicts(
    faces: &[InteriorFace],
    ien: &[Vec<IenEntry>],
    n: i64,
) -> Vec<FaceConflict> {
    let per_face = crate::par::map(faces, |face| {
        let [e0, e1] = face.elements.map(|e| e as usize);
        let s0 = trace_set(&ien[e0], face, None);
        let s1 = trace_set(&ien[e1], face, Some(&face.xform));
        let mut functions = Vec::new();
        let (mut i, mut j) = (0, 0);
        while i < s0.len() || j < s1.len() {
            let n0 = s0.get(i).map_or(u32::MAX, |x| x.0);
            let n1 = s1.get(j).map_or(u32::MAX, |x| x.0);
            if n0 < n1 {
                functions.push(FunctionConflict {
                    node: n0,
                    kind: ConflictKind::OneSided { side: 0 },
                });
                i += 1;
            } else if n1 < n0 {
                functions.push(FunctionConflict {
                    node: n1,
                    kind: ConflictKind::OneSided { side: 1 },
                });
                j += 1;
            } else {
                let axes = (0..3)
                    .filter(|&k| s0[i].1[k] != s1[j].1[k])
                    .fold(0u8, |m, k| m | (1 << k));
                if axes != 0 {
                    functions.push(FunctionConflict {
                        node: n0,
                        kind: ConflictKind::KnotMismatch { axes },
                    });
                }
                i += 1;
                j += 1;
            }
        }
        if functions.is_empty() {
            None
        } else {
            Some(FaceConflict {
                face: *face,
                functions,
                feature_distance: cube_edge_distance(face.lo, face.hi, n),
            })
        }
    });
    per_face.into_iter().flatten().collect()
}
