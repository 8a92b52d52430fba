//! Bézier extraction of the solid T-spline with the gap-free "measure, then reconcile" scheme
//! (T2 of docs/tspline-theory.md §3.3), and the node → octree source map for the integrator.
//!
//! * **Step A** (seed-literal): for every T-mesh element and every Bézier box, one extraction
//!   row per active function from its local knot vectors in the element frame (1-D rows of
//!   [`crate::math::bspline::extraction_row`], Kronecker product by [`function_row`], 64
//!   columns, ξ fastest).
//! * **Step B** (measure): the conflicting interior faces of [`TSplineTopology::conflicts`]
//!   (different active sets or knot vectors on the two sides). The *reconciled zone* starts
//!   as the two elements of every conflicting face and grows only where a frozen slot (below)
//!   would be inconsistent: the non-zone elements at such a slot join it (`zone_elements`).
//! * **Step C** (reconcile): the Bézier boxes of the zone are split (exactly: a sub-box row
//!   is the extraction on the sub-box, which equals de Casteljau subdivision). With
//!   [`ZoneSplit::Conforming`] until every face piece shared by two zone boxes is a whole
//!   face of a box on both sides; with [`ZoneSplit::Nested`] (the default) only until every
//!   such piece is a whole face of at least one side (one face inside the other: a hanging
//!   face). Then every Bézier slot that is not a body slot, lies only on zone boxes and is not
//!   constrained (below) gets, in every box that has it, the average of the candidate columns
//!   (over the union of functions; with per-function weights this is exactly the average of
//!   the homogeneous columns w_A·M[A,j]). Nested: a slot whose cell lies strictly inside a
//!   cell of another zone box (the fine side of a hanging face) then gets that box's
//!   polynomial restricted to it ([`super::nested`], "coarse side wins"). Slots on the
//!   closure of a non-zone element are frozen: the zone grows until all zone candidates agree
//!   there (to 1e-12; the extraction reports the largest disagreement it saw,
//!   [`ExtractionStats::max_frozen_jump`], round-off).
//!
//! Result: every shared slot has one column and every fine face the coarse face's trace, so
//! every function and the geometry are C0 across every face of the zone (nested: measured
//! exactly on every face piece, [`ExtractionStats::max_zone_jump`]); boxes outside the zone are
//! Step-A boxes, untouched (C2 where the knot vectors are). Rational partition of unity holds
//! exactly (w^b is the column sum).

use glam::DVec3;

use crate::bezier::element::{function_row, tricubic_basis, RationalBezier, N_TRICUBIC};
use crate::progress::Progress;

use super::error::TSplineError;
use super::index::Views;
use super::placement::{canonical, Chart};
use super::xform::Xform;
use super::TSplineTopology;

/// How the reconciled zone's Bézier boxes are made C0 (Step C).
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum ZoneSplit {
    /// Split the zone's boxes until every face piece shared by two zone boxes is a whole
    /// face of both, then average shared slots (the split cascades along knot planes).
    Conforming,
    /// The default. Split only where two faces overlap without one containing the other; at
    /// a hanging face the fine side's slots take the coarse side's trace (de Casteljau
    /// restriction of its coefficients, "coarse side wins", [`super::nested`]), the rest is
    /// averaged.
    #[default]
    Nested,
}

/// One Bézier element of the extraction.
#[derive(Debug, Clone, PartialEq)]
pub struct BezierElement {
    /// Parent T-mesh element (index into the placement's elements).
    pub element: u32,
    /// Chart (frame) of the parent element.
    pub chart: Chart,
    /// Lower corner of the parametric box, units of 2^-lmax, element frame.
    pub lo: [i64; 3],
    /// Upper corner.
    pub hi: [i64; 3],
    /// Global function ids (topology node ids) of the operator rows, ascending.
    pub functions: Vec<u32>,
    /// Extraction operator, `functions.len() × 64`, row-major, columns ξ fastest:
    /// N_A(s) = Σ_j operator[A·64 + j] B_j(s) on this box (s ∈ [0,1]³).
    pub operator: Vec<f64>,
    /// Whether the element lies in the reconciled zone (its columns may be averages).
    pub reconciled: bool,
    /// The rational Bézier form: w^b_j = Σ_A w_A M[A,j], w^b_j P^b_j = Σ_A w_A M[A,j] C_A.
    pub bezier: RationalBezier,
}

impl BezierElement {
    /// Bézier reference coordinates s ∈ [0,1]³ of a parametric point u (element frame, units).
    pub fn local(&self, u: [f64; 3]) -> DVec3 {
        DVec3::from_array(std::array::from_fn(|k| {
            (u[k] - self.lo[k] as f64) / (self.hi[k] - self.lo[k]) as f64
        }))
    }

    /// Extents of the box per axis, in units.
    pub fn extent(&self) -> [f64; 3] {
        std::array::from_fn(|k| (self.hi[k] - self.lo[k]) as f64)
    }

    /// The polynomial functions N_A(s) = Σ_j M[A,j] B_j(s), one per row.
    pub fn basis(&self, s: DVec3) -> Vec<f64> {
        crate::bezier::element::extracted_basis(&self.operator, s)
    }

    /// The rational basis R_A(s) = w_A N_A(s) / W(s), one per row; `weights` indexed like the
    /// topology nodes (the ones passed to [`extract`]).
    pub fn rational_basis(&self, s: DVec3, weights: &[f64]) -> Vec<f64> {
        let n = self.basis(s);
        let w = self.bezier.weight(s);
        n.iter()
            .zip(&self.functions)
            .map(|(v, &a)| weights[a as usize] * v / w)
            .collect()
    }
}

/// Figures of one extraction.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExtractionStats {
    /// Bézier elements after Step C.
    pub n_bezier: usize,
    /// Bézier boxes of Step A (theory §5.1; Table 1's "Bézier elements").
    pub n_step_a_boxes: usize,
    /// T-mesh elements in the reconciled zone.
    pub n_zone_elements: usize,
    /// Bézier elements in the reconciled zone (after the conforming split).
    pub n_reconciled: usize,
    /// Shared slot locations (≥ 2 boxes) whose candidate columns differed and were averaged
    /// (agreeing ones, to 1e-14, keep their columns).
    pub n_averaged_slots: usize,
    /// Largest |candidate − average| over averaged slot columns (operator units, entries ≤ 1):
    /// the size of the gaps Step C closed.
    pub max_slot_jump: f64,
    /// Shared slot locations that were frozen (on a non-zone element).
    pub n_frozen_slots: usize,
    /// Largest |candidate − candidate| over frozen shared slots (round-off: the zone grows
    /// until the candidates agree there).
    pub max_frozen_jump: f64,
    /// The zone's split ([`ZoneSplit`]).
    pub zone_split: ZoneSplit,
    /// Nested split: slots whose cell lies strictly inside a cell of another zone box (their
    /// columns are the restriction of that box's polynomial).
    pub n_constrained_slots: usize,
    /// Nested split: rounds until the constrained columns settled.
    pub constraint_rounds: usize,
    /// Nested split: largest disagreement of any function's face coefficients between the
    /// two sides of any face piece touching the zone, after Step C (round-off).
    pub max_zone_jump: f64,
}

/// The extracted T-spline: Bézier elements grouped by T-mesh element.
#[derive(Debug, Clone, PartialEq)]
pub struct Extraction {
    /// Bézier elements, T-mesh element by T-mesh element.
    pub elements: Vec<BezierElement>,
    /// `first[e]..first[e + 1]` are the Bézier elements of T-mesh element e.
    pub first: Vec<usize>,
    /// Per T-mesh element: in the reconciled zone.
    pub zone: Vec<bool>,
    /// Figures.
    pub stats: ExtractionStats,
}

/// A face piece of positive area shared by two Bézier elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BezierFace {
    /// The two Bézier elements (indices into [`Extraction::elements`]).
    pub elements: [u32; 2],
    /// Map from `elements[1]`'s frame to `elements[0]`'s frame.
    pub xform: Xform,
    /// Normal axis in `elements[0]`'s frame.
    pub axis: u8,
    /// Lower corner of the shared piece (element 0's frame, `lo[axis] == hi[axis]`).
    pub lo: [i64; 3],
    /// Upper corner.
    pub hi: [i64; 3],
}

/// Where a topology node comes from in the pillowed octree, for assigning control points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum NodeSource {
    /// A cube-chart node: the octree node at this integer key.
    Octree([u32; 3]),
    /// A slab node on the outer boundary: the pillow copy of the octree boundary node at
    /// this key (the node's position projected back onto its cube face).
    PillowCopy([u32; 3]),
}

/// For every topology node (same order as [`TSplineTopology::nodes`]) its source in the
/// pillowed octree. Keys are in units of 2^-lmax of the placement; the integrator's octree
/// uses units of 2^-20 (`MAX_LEVEL` = 20) whatever the tree depth, so build the placement with
/// `lmax = 20` (and `c_units = c·2^20`) to get the octree's keys directly, or multiply the keys
/// by 2^(20 − lmax). Every slab node lies on the outer boundary (there is one pillow layer),
/// including the crease copies of cube-edge nodes and the corner copies A'..H'.
pub fn node_sources(topo: &TSplineTopology) -> Vec<NodeSource> {
    let n = topo.placement.side();
    topo.nodes
        .iter()
        .map(|nd| {
            let key = nd.position.map(|v| v.clamp(0, n) as u32);
            match nd.chart {
                Chart::Cube => NodeSource::Octree(key),
                Chart::Slab(_) => NodeSource::PillowCopy(key),
            }
        })
        .collect()
}

/// Value, gradient and Hessian (with respect to s) of the tricubic Bernstein polynomial with
/// coefficients `row` (64, ξ fastest) at s: the continuity diagnostics of theory §6.4.
pub fn polynomial_jet(row: &[f64], s: DVec3) -> (f64, [f64; 3], [[f64; 3]; 3]) {
    let jets: [[[f64; 4]; 3]; 3] = std::array::from_fn(|k| cubic_jet(s[k]));
    let mut v = 0.0;
    let mut g = [0.0; 3];
    let mut h = [[0.0; 3]; 3];
    for kz in 0..4 {
        for ky in 0..4 {
            for kx in 0..4 {
                let c = row[kx + 4 * ky + 16 * kz];
                if c == 0.0 {
                    continue;
                }
                let idx = [kx, ky, kz];
                // d[order][axis]
                let d = |axis: usize, order: usize| jets[axis][order][idx[axis]];
                v += c * d(0, 0) * d(1, 0) * d(2, 0);
                for a in 0..3 {
                    let mut t = c;
                    for b in 0..3 {
                        t *= d(b, usize::from(a == b));
                    }
                    g[a] += t;
                    for (b2, hab) in h[a].iter_mut().enumerate() {
                        let mut t = c;
                        for q in 0..3 {
                            t *= d(q, usize::from(q == a) + usize::from(q == b2));
                        }
                        *hab += t;
                    }
                }
            }
        }
    }
    (v, g, h)
}

/// Cubic Bernstein values, first and second derivatives at s.
fn cubic_jet(s: f64) -> [[f64; 4]; 3] {
    let t = 1.0 - s;
    [
        [t * t * t, 3.0 * s * t * t, 3.0 * s * s * t, s * s * s],
        [
            -3.0 * t * t,
            3.0 * t * t - 6.0 * s * t,
            6.0 * s * t - 3.0 * s * s,
            3.0 * s * s,
        ],
        [6.0 * t, 18.0 * s - 12.0, 6.0 - 18.0 * s, 6.0 * s],
    ]
}

/// Rows of one Bézier box: functions of `e`'s IEN whose open support meets the open box.
fn box_rows(
    topo: &TSplineTopology,
    e: usize,
    lo: [i64; 3],
    hi: [i64; 3],
) -> Result<Vec<(u32, [f64; N_TRICUBIC])>, TSplineError> {
    let (lof, hif) = (
        DVec3::from_array(lo.map(|v| v as f64)),
        DVec3::from_array(hi.map(|v| v as f64)),
    );
    let mut out = Vec::new();
    for a in &topo.ien[e] {
        if !(0..3).all(|k| a.knots[k][0] < hi[k] && lo[k] < a.knots[k][4]) {
            continue;
        }
        let knots = a.knots.map(|r| r.map(|v| v as f64));
        let row = function_row(&knots, lof, hif)
            .map_err(|source| TSplineError::Row { element: e, source })?;
        out.push((a.node, row));
    }
    Ok(out)
}

/// The seed of the reconciled zone: the two elements of every conflicting face.
fn zone_seed(topo: &TSplineTopology) -> Vec<bool> {
    let mut zone = vec![false; topo.placement.elements().len()];
    for c in &topo.conflicts {
        for &e in &c.face.elements {
            zone[e as usize] = true;
        }
    }
    zone
}

/// Largest |candidate − candidate| disagreement (operator units) that still counts as
/// agreement at a frozen slot: the columns of one polynomial computed from different boxes
/// and knot vectors agree to round-off (≈ 1e-16).
const FROZEN_TOL: f64 = 1e-12;

/// The reconciled zone: the elements of the conflicting faces, grown only where needed.
///
/// A slot of a zone box that lies on the closed box of a non-zone element is frozen (keeps its
/// Step-A column, which the non-zone element shares). That is consistent exactly when all zone
/// candidates of the slot agree; around an edge or a corner of a conflicting face they need
/// not (two conflicting faces can separate the candidates), and then the non-zone elements at
/// that slot join the zone and the test repeats. Elements touching a conflicting face only
/// along its boundary, where every way around agrees, stay outside: the zone follows the
/// disagreement, not the closure of the conflicting faces.
///
/// Returns the zone; per T-mesh element, its zone boxes with their Step-A rows (empty for
/// elements outside the zone); and, for the nested split, the constrained slots of the last
/// round, with box indices into those lists concatenated in element order.
#[allow(clippy::type_complexity)]
fn zone_elements(
    topo: &TSplineTopology,
    views: &Views,
    max_bezier: usize,
    split: ZoneSplit,
    progress: &dyn Progress,
) -> Result<(Vec<bool>, Vec<Vec<WorkBox>>, Vec<super::nested::Constraint>), TSplineError> {
    let n = topo.placement.side();
    let mut zone = zone_seed(topo);
    loop {
        let zboxes = zone_boxes(topo, &zone, max_bezier, split, progress)?;
        let ids: Vec<usize> = (0..zone.len()).filter(|&e| zone[e]).collect();
        progress.start("zone rows: zone elements", ids.len() as u64);
        let per = crate::par::map(&ids, |&e| -> Result<Vec<WorkBox>, TSplineError> {
            progress.inc(1);
            zboxes[e]
                .iter()
                .map(|&(lo, hi)| {
                    Ok(WorkBox {
                        element: e as u32,
                        lo,
                        hi,
                        rows: box_rows(topo, e, lo, hi)?,
                    })
                })
                .collect()
        });
        progress.finish();
        let mut boxes = Vec::new();
        for list in per {
            boxes.extend(list?);
        }
        let (mut all, owners) = slot_refs(topo, views, &zone, n, &boxes);
        let mut cons = Vec::new();
        if split == ZoneSplit::Nested {
            // Constrained slots take their master's trace: they are not candidates of the
            // slot groups (a fine corner may sit where a coarse edge has an inner slot).
            cons = super::nested::constraints(topo, views, &zone, &boxes);
            let is_con = super::nested::constrained_mask(&cons, boxes.len());
            all.retain(|x| !is_con[x.1 as usize * N_TRICUBIC + x.2 as usize]);
        }
        let mut grow: Vec<u32> = Vec::new();
        let mut scratch = SlotScratch::new(topo.nodes.len());
        for g in slot_groups(&all) {
            let group = &all[g.0..g.1];
            if !group.iter().any(|x| x.3) {
                continue;
            }
            if scratch.disagreement(group, &boxes) > FROZEN_TOL {
                for x in group {
                    grow.extend_from_slice(&owners[x.4 as usize]);
                }
            }
        }
        grow.sort_unstable();
        grow.dedup();
        if std::env::var_os("TSOLID_ZONE_DEBUG").is_some() {
            eprintln!(
                "zone round: {} elements, {} boxes, {} rows, grow {}",
                ids.len(),
                boxes.len(),
                boxes.iter().map(|b| b.rows.len()).sum::<usize>(),
                grow.len()
            );
        }
        if grow.is_empty() {
            let mut per_elem: Vec<Vec<WorkBox>> = (0..zone.len()).map(|_| Vec::new()).collect();
            for b in boxes {
                per_elem[b.element as usize].push(b);
            }
            return Ok((zone, per_elem, cons));
        }
        for e in grow {
            zone[e as usize] = true;
        }
    }
}

/// A box in placement units: (lo, hi).
type IntBox = ([i64; 3], [i64; 3]);

/// Bézier boxes of the zone elements, split (box by box, exactly) until every face piece
/// shared by two zone boxes — inside one element or across a T-mesh face between zone
/// elements — is a whole face of both. A box is cut only where the boundary of a neighbour's
/// face crosses the interior of its own face, so refinement stays local (it cascades only
/// along the cut plane until it meets an aligned box boundary).
///
/// Fails with [`TSplineError::TooManyBezier`] as soon as the boxes outside the zone plus the
/// zone's so far exceed `max_bezier` (checked before the split and after every round of it).
fn zone_boxes(
    topo: &TSplineTopology,
    zone: &[bool],
    max_bezier: usize,
    split: ZoneSplit,
    progress: &dyn Progress,
) -> Result<Vec<Vec<IntBox>>, TSplineError> {
    let nested = split == ZoneSplit::Nested;
    let mut boxes: Vec<Vec<IntBox>> = (0..zone.len())
        .map(|e| {
            if zone[e] {
                topo.bezier[e].iter().map(|b| (b.lo, b.hi)).collect()
            } else {
                Vec::new()
            }
        })
        .collect();
    let faces: Vec<_> = topo
        .faces
        .iter()
        .filter(|f| zone[f.elements[0] as usize] && zone[f.elements[1] as usize])
        .collect();
    // Only elements whose boxes changed in the last round can produce new cuts (the cuts of
    // an unchanged pair were applied already), so each round looks at those and at the faces
    // touching them: the same fixpoint in the same rounds, without rescanning the whole zone.
    let mut dirty: Vec<bool> = zone.to_vec();
    let step_a: usize = topo.bezier.iter().map(Vec::len).sum();
    let outside: usize = (0..zone.len())
        .filter(|&e| !zone[e])
        .map(|e| topo.bezier[e].len())
        .sum();
    let check = |boxes: &[Vec<IntBox>]| {
        let zone_boxes: usize = boxes.iter().map(Vec::len).sum();
        if outside + zone_boxes > max_bezier {
            Err(TSplineError::TooManyBezier {
                at_least: outside + zone_boxes,
                step_a,
                zone_elements: zone.iter().filter(|&&z| z).count(),
                elements: zone.len(),
                zone_boxes,
                max: max_bezier,
            })
        } else {
            Ok(())
        }
    };
    check(&boxes)?;
    loop {
        let zone_ids: Vec<usize> = (0..zone.len()).filter(|&e| dirty[e]).collect();
        let faces_now: Vec<_> = faces
            .iter()
            .filter(|f| dirty[f.elements[0] as usize] || dirty[f.elements[1] as usize])
            .collect();
        // Cuts (element, box, axis, coordinate).
        let mut cuts: Vec<(usize, usize, usize, i64)> = Vec::new();
        progress.start("zone split: changed elements", zone_ids.len() as u64);
        let inner = crate::par::map(&zone_ids, |&e| {
            progress.inc(1);
            let list = &boxes[e];
            let mut out = Vec::new();
            for i in 0..list.len() {
                for j in 0..list.len() {
                    if i == j {
                        continue;
                    }
                    let (p, q) = (list[i], list[j]);
                    for a in 0..3 {
                        if !(p.1[a] == q.0[a] || q.1[a] == p.0[a]) {
                            continue;
                        }
                        let tang = (0..3).filter(|&k| k != a);
                        if !tang.clone().all(|k| p.0[k] < q.1[k] && q.0[k] < p.1[k]) {
                            continue;
                        }
                        // Nested: q's face inside p's is the fine side of a hanging face
                        // (its slots take p's trace), p is not cut.
                        if nested && tang.clone().all(|k| p.0[k] <= q.0[k] && q.1[k] <= p.1[k]) {
                            continue;
                        }
                        for k in tang {
                            for v in [q.0[k], q.1[k]] {
                                if p.0[k] < v && v < p.1[k] {
                                    out.push((e, i, k, v));
                                }
                            }
                        }
                    }
                }
            }
            out
        });
        cuts.extend(inner.into_iter().flatten());
        let across = crate::par::map(&faces_now, |f| {
            let [a, b] = f.elements.map(|e| e as usize);
            let pairs_b = face_pairs_mixed(f, &boxes[a], &boxes[b]);
            let mut out = Vec::new();
            for (i, j) in pairs_b {
                let (pa, pb) = (boxes[a][i], boxes[b][j]);
                let (blo, bhi) = f.xform.apply_box(pb.0, pb.1);
                if nested {
                    let tang = || (0..3).filter(|&k| k != f.axis as usize);
                    // One face inside the other: a hanging face, no cut on either side.
                    if tang().all(|k| pa.0[k] <= blo[k] && bhi[k] <= pa.1[k])
                        || tang().all(|k| blo[k] <= pa.0[k] && pa.1[k] <= bhi[k])
                    {
                        continue;
                    }
                }
                for k in (0..3).filter(|&k| k != f.axis as usize) {
                    for v in [blo[k], bhi[k]] {
                        if pa.0[k] < v && v < pa.1[k] {
                            out.push((a, i, k, v));
                        }
                    }
                    let jb = f.xform.perm[k] as usize;
                    let (s, t) = (i64::from(f.xform.sign[k]), f.xform.t[k]);
                    for v in [pa.0[k], pa.1[k]] {
                        let vb = s * (v - t);
                        if pb.0[jb] < vb && vb < pb.1[jb] {
                            out.push((b, j, jb, vb));
                        }
                    }
                }
            }
            out
        });
        cuts.extend(across.into_iter().flatten());
        progress.finish();
        if cuts.is_empty() {
            break;
        }
        cuts.sort_unstable();
        cuts.dedup();
        dirty.iter_mut().for_each(|d| *d = false);
        for c in &cuts {
            dirty[c.0] = true;
        }
        // Apply: every cut box becomes the grid of its cuts.
        let mut c = 0;
        while c < cuts.len() {
            let (e, i) = (cuts[c].0, cuts[c].1);
            let mut planes: [Vec<i64>; 3] =
                std::array::from_fn(|k| vec![boxes[e][i].0[k], boxes[e][i].1[k]]);
            while c < cuts.len() && (cuts[c].0, cuts[c].1) == (e, i) {
                planes[cuts[c].2].push(cuts[c].3);
                c += 1;
            }
            for p in &mut planes {
                p.sort_unstable();
                p.dedup();
            }
            let mut pieces = Vec::new();
            for z in planes[2].windows(2) {
                for y in planes[1].windows(2) {
                    for x in planes[0].windows(2) {
                        pieces.push(([x[0], y[0], z[0]], [x[1], y[1], z[1]]));
                    }
                }
            }
            // Mark the original for replacement: first piece in place, the rest appended.
            boxes[e][i] = pieces[0];
            boxes[e].extend_from_slice(&pieces[1..]);
        }
        check(&boxes)?;
    }
    for list in &mut boxes {
        list.sort_unstable_by_key(|b| (b.0[2], b.0[1], b.0[0]));
    }
    Ok(boxes)
}

/// Pairs (box of element a, box of element b) sharing a piece of T-mesh face `f`.
fn face_pairs_mixed(
    f: &super::ien::InteriorFace,
    side0: &[([i64; 3], [i64; 3])],
    side1: &[([i64; 3], [i64; 3])],
) -> Vec<(usize, usize)> {
    // [`face_pairs`] over one index space: side0 first, then side1.
    let n0 = side0.len();
    let i0: Vec<usize> = (0..n0).collect();
    let i1: Vec<usize> = (n0..n0 + side1.len()).collect();
    face_pairs(
        f,
        &i0,
        &i1,
        |i| if i < n0 { side0[i] } else { side1[i - n0] },
    )
    .into_iter()
    .map(|(i, j, _, _)| (i, j - n0))
    .collect()
}

/// A Bézier box under construction: element, box, sparse rows.
pub(crate) struct WorkBox {
    pub element: u32,
    pub lo: [i64; 3],
    pub hi: [i64; 3],
    pub rows: Vec<(u32, [f64; N_TRICUBIC])>,
}

/// One candidate slot: (canonical chart index, location ×3 units), Bézier box, slot index,
/// frozen.
/// The last field indexes the list of non-zone elements at the slot ([`slot_refs`]).
type SlotRef = ((u8, [i64; 3]), u32, u8, bool, u32);

/// Every non-body slot of every zone box: location (×3 units, canonical chart), box, slot
/// index, frozen flag (the slot lies on the closed box of a non-zone element), sorted by
/// location; and per entry the non-zone elements whose closed box holds it.
fn slot_refs(
    topo: &TSplineTopology,
    views: &Views,
    zone: &[bool],
    n: i64,
    boxes: &[WorkBox],
) -> (Vec<SlotRef>, Vec<Vec<u32>>) {
    let els = topo.placement.elements();
    let zone_boxes: Vec<usize> = (0..boxes.len())
        .filter(|&i| zone[boxes[i].element as usize])
        .collect();
    let slots = crate::par::map(&zone_boxes, |&bi| {
        let b = &boxes[bi];
        let el = &els[b.element as usize];
        let chart = el.chart;
        let view = views.of(chart);
        let mut cand = Vec::new();
        let mut out = Vec::new();
        for j in (0..N_TRICUBIC).filter(|&j| !is_body(j)) {
            let idx = [j % 4, (j / 4) % 4, j / 16];
            let p: [i64; 3] =
                std::array::from_fn(|k| 3 * b.lo[k] + idx[k] as i64 * (b.hi[k] - b.lo[k]));
            let (ch, q, _) = canonical(chart, p, 3 * n);
            // A slot strictly inside its element lies on no other element.
            if (0..3).all(|k| 3 * el.lo[k] < p[k] && p[k] < 3 * el.hi[k]) {
                out.push(((ch.index() as u8, q), bi as u32, j as u8, Vec::new()));
                continue;
            }
            let lo = p.map(|v| v.div_euclid(3));
            let hi = p.map(|v| (v + 2).div_euclid(3));
            view.index.box_candidates(lo, hi, &mut cand);
            let mut outside: Vec<u32> = cand
                .iter()
                .filter_map(|&c| {
                    let bb = view.index.get(c);
                    let el = view.images[c as usize].elem;
                    (!zone[el as usize]
                        && (0..3).all(|k| 3 * bb.lo[k] <= p[k] && p[k] <= 3 * bb.hi[k]))
                    .then_some(el)
                })
                .collect();
            outside.sort_unstable();
            outside.dedup();
            out.push(((ch.index() as u8, q), bi as u32, j as u8, outside));
        }
        out
    });
    let mut owners = Vec::new();
    let mut all: Vec<SlotRef> = Vec::new();
    for (loc, bi, j, outside) in slots.into_iter().flatten() {
        all.push((loc, bi, j, !outside.is_empty(), owners.len() as u32));
        owners.push(outside);
    }
    all.sort_unstable_by_key(|s| (s.0, s.1, s.2));
    (all, owners)
}

/// Groups (ranges of `all`) of at least two candidates at one slot location.
fn slot_groups(all: &[SlotRef]) -> Vec<(usize, usize)> {
    let mut groups: Vec<(usize, usize)> = Vec::new();
    let mut start = 0;
    while start < all.len() {
        let mut end = start + 1;
        while end < all.len() && all[end].0 == all[start].0 {
            end += 1;
        }
        if end - start >= 2 {
            groups.push((start, end));
        }
        start = end;
    }
    groups
}

/// Dense per-function scratch for comparing the candidate columns of one slot group.
struct SlotScratch {
    lo: Vec<f64>,
    hi: Vec<f64>,
    count: Vec<usize>,
    seen: Vec<usize>,
    epoch: usize,
    touched: Vec<u32>,
}

impl SlotScratch {
    fn new(n_fun: usize) -> SlotScratch {
        SlotScratch {
            lo: vec![0.0; n_fun],
            hi: vec![0.0; n_fun],
            count: vec![0; n_fun],
            seen: vec![0; n_fun],
            epoch: 0,
            touched: Vec::new(),
        }
    }

    /// Largest spread (max − min) of any function's coefficient over the candidates of the
    /// group (a function missing from a box counts as 0 there).
    fn disagreement(&mut self, group: &[SlotRef], boxes: &[WorkBox]) -> f64 {
        self.epoch += 1;
        self.touched.clear();
        for x in group {
            for (a, row) in &boxes[x.1 as usize].rows {
                let (a, v) = (*a as usize, row[x.2 as usize]);
                if self.seen[a] != self.epoch {
                    self.seen[a] = self.epoch;
                    self.lo[a] = v;
                    self.hi[a] = v;
                    self.count[a] = 0;
                    self.touched.push(a as u32);
                }
                self.lo[a] = self.lo[a].min(v);
                self.hi[a] = self.hi[a].max(v);
                self.count[a] += 1;
            }
        }
        let mut d = 0.0f64;
        for &a in &self.touched {
            let a = a as usize;
            let (mut lo, mut hi) = (self.lo[a], self.hi[a]);
            if self.count[a] < group.len() {
                lo = lo.min(0.0);
                hi = hi.max(0.0);
            }
            d = d.max(hi - lo);
        }
        d
    }
}

/// Whether slot index `i` (0..64) is a body slot (all three indices in {1, 2}).
pub(crate) fn is_body(i: usize) -> bool {
    [i % 4, (i / 4) % 4, i / 16]
        .iter()
        .all(|&c| c == 1 || c == 2)
}

/// Extracts the T-spline: Step A rows per Bézier box, Step B zone, Step C reconciliation
/// (module docs), then the rational Bézier form of every element.
///
/// `control[i]` and `weights[i]` belong to topology node i (see [`node_sources`]).
/// Deterministic for any thread count (parallel maps only; the reconciliation is a
/// sequential pass in a fixed order).
///
/// Errors: wrong counts, non-positive weights or non-finite points
/// ([`TSplineError::Bezier`]), and internal invariants ([`TSplineError::Row`],
/// [`TSplineError::NonConformingZone`]).
pub fn extract(
    topo: &TSplineTopology,
    control: &[DVec3],
    weights: &[f64],
) -> Result<Extraction, TSplineError> {
    extract_with_progress(
        topo,
        control,
        weights,
        usize::MAX,
        &crate::progress::NoProgress,
    )
}

/// [`extract`], ticking `progress` per zone element in every round of the zone's fixpoint and
/// of its conforming split, per T-mesh element in Step A and per Bézier element in the
/// rational Bézier form (one [`Progress::start`] per loop; the reconciliation pass does not
/// tick). Progress never changes the result. More than `max_bezier` Bézier elements is
/// [`TSplineError::TooManyBezier`], found before the operators are built.
pub fn extract_with_progress(
    topo: &TSplineTopology,
    control: &[DVec3],
    weights: &[f64],
    max_bezier: usize,
    progress: &dyn Progress,
) -> Result<Extraction, TSplineError> {
    extract_with(
        topo,
        control,
        weights,
        max_bezier,
        ZoneSplit::default(),
        progress,
    )
}

/// [`extract_with_progress`] with the zone's split chosen ([`ZoneSplit`]; the others use
/// the default, [`ZoneSplit::Nested`]).
pub fn extract_with(
    topo: &TSplineTopology,
    control: &[DVec3],
    weights: &[f64],
    max_bezier: usize,
    split: ZoneSplit,
    progress: &dyn Progress,
) -> Result<Extraction, TSplineError> {
    if control.len() != topo.nodes.len() || weights.len() != topo.nodes.len() {
        return Err(TSplineError::ControlCount {
            nodes: topo.nodes.len(),
            control: control.len(),
            weights: weights.len(),
        });
    }
    let els = topo.placement.elements();
    let n = topo.placement.side();
    let views = Views::new(&topo.placement);
    let (zone, mut zone_work, mut cons) = zone_elements(topo, &views, max_bezier, split, progress)?;
    let n_step_a_boxes: usize = topo.bezier.iter().map(Vec::len).sum();
    // Step A outside the zone, parallel over T-mesh elements (the zone's conformingly split
    // boxes and their rows come from `zone_elements`).
    progress.start("Step A rows: elements", els.len() as u64);
    let per_elem = crate::par::map_range(els.len(), |e| -> Result<Vec<WorkBox>, TSplineError> {
        progress.inc(1);
        if zone[e] {
            return Ok(Vec::new());
        }
        topo.bezier[e]
            .iter()
            .map(|b| {
                Ok(WorkBox {
                    element: e as u32,
                    lo: b.lo,
                    hi: b.hi,
                    rows: box_rows(topo, e, b.lo, b.hi)?,
                })
            })
            .collect()
    });
    progress.finish();
    let mut boxes: Vec<WorkBox> = Vec::new();
    let mut first = Vec::with_capacity(els.len() + 1);
    // Where each zone box of `zone_elements` (zone elements in order) lands here.
    let mut zone_index: Vec<u32> = Vec::new();
    for (e, list) in per_elem.into_iter().enumerate() {
        first.push(boxes.len());
        if zone[e] {
            zone_index.extend((0..zone_work[e].len()).map(|k| (boxes.len() + k) as u32));
            boxes.append(&mut zone_work[e]);
        } else {
            boxes.extend(list?);
        }
    }
    first.push(boxes.len());
    let mut stats = ExtractionStats {
        n_bezier: boxes.len(),
        n_step_a_boxes,
        n_zone_elements: zone.iter().filter(|&&z| z).count(),
        n_reconciled: boxes.iter().filter(|b| zone[b.element as usize]).count(),
        zone_split: split,
        ..ExtractionStats::default()
    };
    for c in &mut cons {
        c.bx = zone_index[c.bx as usize];
        c.master = zone_index[c.master as usize];
    }
    reconcile(topo, &views, &zone, n, &mut boxes, cons, &mut stats)?;
    // Rational Bézier form, parallel over Bézier elements.
    progress.start("rational Bézier form: Bézier elements", boxes.len() as u64);
    // Each box's rows become its operator and are dropped at once (the rows and the
    // operators of all boxes are never held together).
    let built = crate::par::map_owned(boxes, |i, b| {
        progress.inc(1);
        let mut op = Vec::with_capacity(b.rows.len() * N_TRICUBIC);
        let mut functions = Vec::with_capacity(b.rows.len());
        let mut w = Vec::with_capacity(b.rows.len());
        let mut c = Vec::with_capacity(b.rows.len());
        for (a, row) in &b.rows {
            op.extend_from_slice(row);
            functions.push(*a);
            w.push(weights[*a as usize]);
            c.push(control[*a as usize]);
        }
        drop(b.rows);
        let bezier = RationalBezier::from_extraction(&op, &w, &c).map_err(|source| {
            TSplineError::Bezier {
                bezier: i,
                element: b.element as usize,
                source,
            }
        })?;
        Ok(BezierElement {
            element: b.element,
            chart: els[b.element as usize].chart,
            lo: b.lo,
            hi: b.hi,
            functions,
            operator: op,
            reconciled: zone[b.element as usize],
            bezier,
        })
    });
    progress.finish();
    let elements = built
        .into_iter()
        .collect::<Result<Vec<_>, TSplineError>>()?;
    Ok(Extraction {
        elements,
        first,
        zone,
        stats,
    })
}

/// Step C: averages the columns of shared non-body slots of the zone boxes; freezes slots on
/// the closure of non-zone elements.
fn reconcile(
    topo: &TSplineTopology,
    views: &Views,
    zone: &[bool],
    n: i64,
    boxes: &mut [WorkBox],
    cons: Vec<super::nested::Constraint>,
    stats: &mut ExtractionStats,
) -> Result<(), TSplineError> {
    let (mut all, _) = slot_refs(topo, views, zone, n, boxes);
    let nested = stats.zone_split == ZoneSplit::Nested;
    // Nested split: the constrained slots (found by `zone_elements` on these boxes), and
    // which of them are frozen (on a non-zone element: they keep their Step-A column).
    let mut cons_frozen = Vec::new();
    if nested {
        let is_con = super::nested::constrained_mask(&cons, boxes.len());
        let mut frozen_at = vec![false; boxes.len() * N_TRICUBIC];
        for x in &all {
            frozen_at[x.1 as usize * N_TRICUBIC + x.2 as usize] = x.3;
        }
        cons_frozen = cons
            .iter()
            .map(|c| frozen_at[c.bx as usize * N_TRICUBIC + c.slot as usize])
            .collect();
        all.retain(|x| !is_con[x.1 as usize * N_TRICUBIC + x.2 as usize]);
        stats.n_constrained_slots = cons.len();
    }
    let groups: Vec<(usize, usize)> = slot_groups(&all);
    let frozen = |g: &(usize, usize)| all[g.0..g.1].iter().any(|x| x.3);
    // Groups whose candidates already agree are left alone (averaging them is the identity up
    // to round-off): only the disagreeing ones are merged and averaged. Read-only, parallel.
    let spread = crate::par::map(&groups, |g| column_spread(&all[g.0..g.1], boxes));
    for (g, &d) in groups.iter().zip(&spread) {
        if frozen(g) {
            stats.n_frozen_slots += 1;
            stats.max_frozen_jump = stats.max_frozen_jump.max(d);
        }
    }
    let groups: Vec<(usize, usize)> = groups
        .iter()
        .zip(&spread)
        .filter(|&(g, &d)| !frozen(g) && d > AGREE_TOL)
        .map(|(g, _)| *g)
        .collect();
    // Dense scratch indexed by function id: running sums, and the epoch (group number + 1) in
    // which each function was last touched.
    let n_fun = topo.nodes.len();
    let mut sum = vec![0.0f64; n_fun];
    let mut seen = vec![0usize; n_fun];
    let mut count = vec![0usize; n_fun];
    let mut touched: Vec<u32> = Vec::new();
    // Every box of an averaged group gets a (zero) row for every function of the group first,
    // in one merge per box, so that the averaging pass only overwrites entries.
    let mut needed: Vec<Vec<u32>> = vec![Vec::new(); boxes.len()];
    for (gi, g) in groups.iter().enumerate() {
        touched.clear();
        for &(_, bi, _, _, _) in &all[g.0..g.1] {
            for r in &boxes[bi as usize].rows {
                if seen[r.0 as usize] != gi + 1 {
                    seen[r.0 as usize] = gi + 1;
                    touched.push(r.0);
                }
            }
        }
        for &(_, bi, _, _, _) in &all[g.0..g.1] {
            if boxes[bi as usize].rows.len() < touched.len() {
                needed[bi as usize].extend_from_slice(&touched);
            }
        }
    }
    for (bi, mut need) in needed.into_iter().enumerate() {
        if need.is_empty() {
            continue;
        }
        let rows = &mut boxes[bi].rows;
        need.extend(rows.iter().map(|r| r.0));
        need.sort_unstable();
        need.dedup();
        if need.len() == rows.len() {
            continue;
        }
        let old = std::mem::take(rows);
        rows.reserve(need.len());
        let mut it = old.into_iter().peekable();
        for a in need {
            match it.peek() {
                Some(r) if r.0 == a => rows.push(it.next().expect("invariant: peeked")),
                _ => rows.push((a, [0.0; N_TRICUBIC])),
            }
        }
    }
    seen.iter_mut().for_each(|x| *x = 0);
    for (gi, g) in groups.iter().enumerate() {
        let group = &all[g.0..g.1];
        touched.clear();
        for &(_, bi, j, _, _) in group {
            for (a, row) in &boxes[bi as usize].rows {
                let a = *a as usize;
                if seen[a] != gi + 1 {
                    seen[a] = gi + 1;
                    sum[a] = 0.0;
                    count[a] = 0;
                    touched.push(a as u32);
                }
                sum[a] += row[j as usize];
                count[a] += 1;
            }
        }
        let k = group.len() as f64;
        for &a in &touched {
            sum[a as usize] /= k;
        }
        // Largest |candidate − average|; a function missing from a box counts as 0 there.
        let mut jump = 0.0f64;
        for &(_, bi, j, _, _) in group {
            let rows = &boxes[bi as usize].rows;
            for (a, row) in rows {
                jump = jump.max((row[j as usize] - sum[*a as usize]).abs());
            }
        }
        for &a in &touched {
            if count[a as usize] < group.len() {
                jump = jump.max(sum[a as usize].abs());
            }
        }
        stats.n_averaged_slots += 1;
        stats.max_slot_jump = stats.max_slot_jump.max(jump);
        for &(_, bi, j, _, _) in group {
            // Every function of the group is a row of every member (merged above); rows merged
            // in for other groups are zero here in every box (average 0).
            for (a, row) in &mut boxes[bi as usize].rows {
                row[j as usize] = if seen[*a as usize] == gi + 1 {
                    sum[*a as usize]
                } else {
                    0.0
                };
            }
        }
    }
    if !nested {
        return check_zone_conforming(topo, boxes, zone);
    }
    stats.constraint_rounds = super::nested::resolve(boxes, &cons, &cons_frozen)?;
    let (jump, a, b) = super::nested::zone_gap(topo, boxes, zone);
    stats.max_zone_jump = jump;
    if jump > ZONE_GAP_TOL {
        return Err(TSplineError::ZoneGap { a, b, jump });
    }
    Ok(())
}

/// Largest face-coefficient disagreement (operator units) the nested reconciliation accepts
/// on a face piece: round-off of the restrictions.
const ZONE_GAP_TOL: f64 = 1e-12;

/// Candidate columns of one slot group that differ by at most this much (operator units,
/// entries ≤ 1) already agree: the same polynomial computed from different boxes and knot
/// vectors (round-off ≈ 1e-16).
const AGREE_TOL: f64 = 1e-14;

/// Largest |c_m(A) − c_0(A)| over the members m of a slot group and the functions A (a
/// function missing from a box counts as 0 there); rows are sorted by function id.
fn column_spread(group: &[SlotRef], boxes: &[WorkBox]) -> f64 {
    let (first, rest) = group
        .split_first()
        .expect("invariant: groups have ≥ 2 members");
    let (r0, j0) = (&boxes[first.1 as usize].rows, first.2 as usize);
    rest.iter().fold(0.0f64, |d, x| {
        let (r1, j1) = (&boxes[x.1 as usize].rows, x.2 as usize);
        d.max(max_row_difference(r0, r1, |r| r[j0], |r| r[j1]))
    })
}

/// Largest |v0(row of A on side 0) − v1(row of A on side 1)| over the functions A of two
/// row lists sorted by function id (a function missing from one side counts as 0 there).
pub(crate) fn max_row_difference(
    r0: &[(u32, [f64; N_TRICUBIC])],
    r1: &[(u32, [f64; N_TRICUBIC])],
    v0: impl Fn(&[f64; N_TRICUBIC]) -> f64,
    v1: impl Fn(&[f64; N_TRICUBIC]) -> f64,
) -> f64 {
    let (mut i, mut k) = (0, 0);
    let mut d = 0.0f64;
    while i < r0.len() || k < r1.len() {
        let a0 = r0.get(i).map_or(u32::MAX, |r| r.0);
        let a1 = r1.get(k).map_or(u32::MAX, |r| r.0);
        let diff = if a0 < a1 {
            i += 1;
            v0(&r0[i - 1].1)
        } else if a1 < a0 {
            k += 1;
            v1(&r1[k - 1].1)
        } else {
            i += 1;
            k += 1;
            v0(&r0[i - 1].1) - v1(&r1[k - 1].1)
        };
        d = d.max(diff.abs());
    }
    d
}

/// Every face piece shared by two zone boxes of different T-mesh elements is a whole face of
/// both boxes.
fn check_zone_conforming(
    topo: &TSplineTopology,
    boxes: &[WorkBox],
    zone: &[bool],
) -> Result<(), TSplineError> {
    let mut by_elem: Vec<Vec<usize>> = vec![Vec::new(); zone.len()];
    for (i, b) in boxes.iter().enumerate() {
        by_elem[b.element as usize].push(i);
    }
    for f in &topo.faces {
        let [a, b] = f.elements.map(|e| e as usize);
        if !(zone[a] && zone[b]) {
            continue;
        }
        for p in face_pairs(f, &by_elem[a], &by_elem[b], |i| (boxes[i].lo, boxes[i].hi)) {
            let (ba, bb) = (&boxes[p.0], &boxes[p.1]);
            let (blo, bhi) = f.xform.apply_box(bb.lo, bb.hi);
            let whole = (0..3)
                .filter(|&k| k != f.axis as usize)
                .all(|k| ba.lo[k] == blo[k] && ba.hi[k] == bhi[k]);
            if !whole {
                return Err(TSplineError::NonConformingZone { a: p.0, b: p.1 });
            }
        }
    }
    Ok(())
}

/// Pairs of boxes (of the two elements of T-mesh face `f`) sharing a piece of it, with the
/// piece in `f.elements[0]`'s frame.
pub(crate) fn face_pairs(
    f: &super::ien::InteriorFace,
    side0: &[usize],
    side1: &[usize],
    bx: impl Fn(usize) -> ([i64; 3], [i64; 3]),
) -> Vec<(usize, usize, [i64; 3], [i64; 3])> {
    let a = f.axis as usize;
    let plane = f.lo[a];
    let touching = |lo: [i64; 3], hi: [i64; 3]| {
        (lo[a] == plane || hi[a] == plane)
            && (0..3)
                .filter(|&k| k != a)
                .all(|k| lo[k] < f.hi[k] && f.lo[k] < hi[k])
    };
    let s0: Vec<(usize, [i64; 3], [i64; 3])> = side0
        .iter()
        .map(|&i| {
            let (lo, hi) = bx(i);
            (i, lo, hi)
        })
        .filter(|&(_, lo, hi)| touching(lo, hi))
        .collect();
    let s1: Vec<(usize, [i64; 3], [i64; 3])> = side1
        .iter()
        .map(|&i| {
            let (lo, hi) = bx(i);
            let (lo, hi) = f.xform.apply_box(lo, hi);
            (i, lo, hi)
        })
        .filter(|&(_, lo, hi)| touching(lo, hi))
        .collect();
    let mut out = Vec::new();
    for &(i, lo0, hi0) in &s0 {
        for &(j, lo1, hi1) in &s1 {
            let mut lo = [plane; 3];
            let mut hi = [plane; 3];
            let mut ok = true;
            for k in (0..3).filter(|&k| k != a) {
                lo[k] = lo0[k].max(lo1[k]).max(f.lo[k]);
                hi[k] = hi0[k].min(hi1[k]).min(f.hi[k]);
                ok &= lo[k] < hi[k];
            }
            if ok {
                out.push((i, j, lo, hi));
            }
        }
    }
    out
}

/// The face piece of positive area two boxes of one frame share, if any: (normal axis, lo,
/// hi; `lo[axis] == hi[axis]`).
pub(crate) fn shared_piece(p: IntBox, q: IntBox) -> Option<(usize, [i64; 3], [i64; 3])> {
    for a in 0..3 {
        let plane = if p.1[a] == q.0[a] {
            p.1[a]
        } else if q.1[a] == p.0[a] {
            p.0[a]
        } else {
            continue;
        };
        let (mut lo, mut hi) = ([plane; 3], [plane; 3]);
        let mut ok = true;
        for k in (0..3).filter(|&k| k != a) {
            lo[k] = p.0[k].max(q.0[k]);
            hi[k] = p.1[k].min(q.1[k]);
            ok &= lo[k] < hi[k];
        }
        if ok {
            return Some((a, lo, hi));
        }
    }
    None
}

/// Every face piece of positive area shared by two Bézier elements: inside one T-mesh element
/// and across every interior T-mesh face (through its frame map). In parallel, deterministic
/// order (T-mesh elements, then T-mesh faces).
pub fn bezier_faces(topo: &TSplineTopology, ext: &Extraction) -> Vec<BezierFace> {
    let inner = crate::par::map_range(ext.first.len() - 1, |e| {
        let range = ext.first[e]..ext.first[e + 1];
        let mut out = Vec::new();
        for i in range.clone() {
            for j in (i + 1)..range.end {
                let (p, q) = (&ext.elements[i], &ext.elements[j]);
                if let Some((a, lo, hi)) = shared_piece((p.lo, p.hi), (q.lo, q.hi)) {
                    out.push(BezierFace {
                        elements: [i as u32, j as u32],
                        xform: Xform::IDENTITY,
                        axis: a as u8,
                        lo,
                        hi,
                    });
                }
            }
        }
        out
    });
    let across = crate::par::map(&topo.faces, |f| {
        let [a, b] = f.elements.map(|e| e as usize);
        let s0: Vec<usize> = (ext.first[a]..ext.first[a + 1]).collect();
        let s1: Vec<usize> = (ext.first[b]..ext.first[b + 1]).collect();
        face_pairs(f, &s0, &s1, |i| (ext.elements[i].lo, ext.elements[i].hi))
            .into_iter()
            .map(|(i, j, lo, hi)| BezierFace {
                elements: [i as u32, j as u32],
                xform: f.xform,
                axis: f.axis,
                lo,
                hi,
            })
            .collect::<Vec<_>>()
    });
    inner.into_iter().chain(across).flatten().collect()
}

/// Maps a floating-point parametric point through an exact frame map.
pub fn apply_xform(xf: &Xform, p: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|k| f64::from(xf.sign[k]) * p[xf.perm[k] as usize] + xf.t[k] as f64)
}

/// The 64 tricubic Bernstein values at s (re-exported convenience for diagnostics).
pub fn bernstein64(s: DVec3) -> [f64; N_TRICUBIC] {
    tricubic_basis(s)
}
