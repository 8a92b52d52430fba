//! Pure T-spline topology kernels on a placed, pillowed octree T-mesh (paper §2, §3.3–§4.1;
//! theory note §1–§5).
//!
//! Input: a [`Placement`] — octree leaves in cube coordinates plus the pillow layer, all in
//! integer units of 2^-lmax, built by [`Placement::from_octree_leaves`]. Output: a
//! [`TSplineTopology`] with
//! * node kinds (regular, edge / face T-junction, partial extraordinary, extraordinary) and
//!   boundary flags (§1.1, §1.3);
//! * exact knot intervals `[2nd−, 1st−, 1st+, 2nd+]` per axis for every node, by the
//!   closed-rectangle ray rule with the B0 boundary convention and the mirror rule at
//!   extraordinary edges (§2.1–2.5);
//! * per element its active functions (IEN) with local knot vectors in the element frame,
//!   found by a Dijkstra search over face adjacency carrying exact frame maps with a geometric
//!   stop, plus holonomy flags (§2.6);
//! * per element its Bézier boxes (§5.1);
//! * the interior faces and the conflicting ones (gap detection, §3.2–3.3 step B);
//!
//! and, from a topology plus control points and weights, the gap-free Bézier extraction
//! [`extract`] (§3.3 steps A and C, §5: extraction operators, reconciled zone, rational Bézier
//! elements), the Bézier face adjacency [`bezier_faces`] for watertightness and continuity
//! checks, and [`node_sources`] (topology node → octree node or its pillow copy).
//!
//! Frames: every element's frame is its chart's global integer frame (the cube chart and the
//! six slabs all use cube coordinates, slabs placed outside their faces). Frame maps between
//! face neighbours are the identity except across the 12 crease seams (slab ↔ slab), where they
//! are the 90° rotations of [`crease_xform`]. Knots, intervals and Bézier boxes are exact
//! integers in units of 2^-lmax: every interval is an element extent, a copy of one (mirror
//! rule) or zero (boundary), so no knot plane falls between units.

mod bezier_cells;
mod conflicts;
mod error;
mod extract;
mod ien;
mod index;
mod knots;
mod nested;
mod nodes;
mod placement;
mod xform;

pub use bezier_cells::BezierBox;
pub use conflicts::{
    cube_edge_distance, find_face_conflicts, ConflictKind, FaceConflict, FunctionConflict,
};
pub use error::TSplineError;
pub use extract::{
    apply_xform, bernstein64, bezier_faces, extract, extract_with, extract_with_progress,
    node_sources, polynomial_jet, BezierElement, BezierFace, Extraction, ExtractionStats,
    NodeSource, ZoneSplit,
};
pub use ien::{HolonomyFlag, IenEntry, InteriorFace, STOP_HOPS};
pub use knots::KnotIntervals;
pub use nodes::{Node, NodeKind};
pub use placement::{crease_xform, Chart, PlacedElement, Placement, MAX_LMAX};
pub use xform::{knots_from_intervals, Xform};

use crate::access::{Fingerprint, Fingerprinter};

use index::{IntMap, Views};
use knots::RayScratch;

/// The T-spline topology of a placement: node kinds, knot intervals, IENs, Bézier boxes,
/// interior faces, holonomy flags and conflicting faces.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TSplineTopology {
    /// The placement it was built from.
    pub placement: Placement,
    /// Nodes, sorted by (chart, position).
    pub nodes: Vec<Node>,
    /// Knot intervals per node in its canonical chart frame. For regular nodes and T-junctions
    /// these are the node's intervals in every element (mapped by the IEN entry's
    /// [`IenEntry::xform`]); for EN / PEN they are the ones seen from the lowest-index element
    /// having the node as a corner (informational: the IEN carries the per-element ones).
    pub intervals: Vec<KnotIntervals>,
    /// Per element: its active functions, sorted by node id.
    pub ien: Vec<Vec<IenEntry>>,
    /// Per element: its Bézier boxes (element frame), in order of their lowest fine cell.
    pub bezier: Vec<Vec<BezierBox>>,
    /// Interior faces (element pairs sharing a face piece of positive area), each once.
    pub faces: Vec<InteriorFace>,
    /// Nodes reached through two frame paths with different maps, both active.
    pub holonomy: Vec<HolonomyFlag>,
    /// Interior faces whose sides disagree.
    pub conflicts: Vec<FaceConflict>,
}

/// Node counts by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct KindCounts {
    /// Regular nodes.
    pub regular: usize,
    /// Edge T-junctions.
    pub edge_t_junction: usize,
    /// Face T-junctions.
    pub face_t_junction: usize,
    /// Interior partial extraordinary nodes (octree nodes on the 12 cube edges).
    pub partial_extraordinary_interior: usize,
    /// Boundary partial extraordinary nodes (A'..H').
    pub partial_extraordinary_boundary: usize,
    /// Extraordinary nodes (A..H).
    pub extraordinary: usize,
    /// Nodes on the boundary of the solid.
    pub boundary: usize,
}

/// Serializable summary of a [`TSplineTopology`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TopologySummary {
    /// Number of nodes.
    pub n_nodes: usize,
    /// Number of elements (octree + pillow).
    pub n_elements: usize,
    /// Number of pillow elements.
    pub n_pillow_elements: usize,
    /// Counts by kind.
    pub kinds: KindCounts,
    /// Smallest IEN.
    pub ien_min: usize,
    /// Mean IEN size.
    pub ien_mean: f64,
    /// Largest IEN.
    pub ien_max: usize,
    /// Number of Bézier boxes.
    pub n_bezier_boxes: usize,
    /// Number of interior faces.
    pub n_interior_faces: usize,
    /// Number of conflicting interior faces.
    pub n_conflicting_faces: usize,
    /// Total (face, function) conflicts.
    pub n_function_conflicts: usize,
    /// Largest distance (units) of a conflicting face from the 12 cube edges.
    pub max_conflict_feature_distance: i64,
    /// Number of holonomy flags.
    pub n_holonomy_flags: usize,
}

impl TSplineTopology {
    /// Builds the topology: views, nodes and kinds, knot intervals, adjacency, IEN per element
    /// (parallel over elements), Bézier boxes, and conflicting faces. Deterministic.
    ///
    /// Does not fail at present: a non-box class of Bézier cells (a knot plane ending inside
    /// an element) is split into boxes. The `Result` is kept so that callers need not change
    /// when a check is added.
    pub fn build(placement: &Placement) -> Result<TSplineTopology, TSplineError> {
        TSplineTopology::build_with_progress(placement, &crate::progress::NoProgress)
    }

    /// [`TSplineTopology::build`], ticking `progress` once per node (knot intervals) and once
    /// per element (IEN and Bézier boxes). Progress never changes the result.
    pub fn build_with_progress(
        placement: &Placement,
        progress: &dyn crate::progress::Progress,
    ) -> Result<TSplineTopology, TSplineError> {
        let n = placement.side();
        let els = placement.elements();
        let views = Views::new(placement);
        let table = nodes::build_nodes(placement, &views);
        // First (lowest-index) element having each node as a corner.
        let mut first_elem = vec![u32::MAX; table.nodes.len()];
        for (e, corners) in table.corners.iter().enumerate() {
            for &(node, _) in corners {
                let f = &mut first_elem[node as usize];
                *f = (*f).min(e as u32);
            }
        }
        // EN / PEN intervals per (node, corner element), in that element's frame.
        let mut irregular_pairs: Vec<(u32, u32, [i64; 3])> = Vec::new();
        for (e, corners) in table.corners.iter().enumerate() {
            for &(node, xf) in corners {
                let nd = &table.nodes[node as usize];
                if nd.kind.is_irregular() {
                    irregular_pairs.push((node, e as u32, xf.apply(nd.position)));
                }
            }
        }
        let irregular_iv = crate::par::map(&irregular_pairs, |&(_, e, p)| {
            let el = &els[e as usize];
            let regular_axis = nodes::irregular_point(p, n).flatten();
            let mut scratch = RayScratch::default();
            knots::irregular_intervals(
                views.of(el.chart),
                p,
                el.lo,
                el.hi,
                regular_axis,
                placement,
                &mut scratch,
            )
        });
        let irregular: IntMap<(u32, u32), KnotIntervals> = irregular_pairs
            .iter()
            .zip(&irregular_iv)
            .map(|(&(node, e, _), &iv)| ((node, e), iv))
            .collect();
        progress.start("knot intervals: nodes", table.nodes.len() as u64);
        let intervals = crate::par::map_range(table.nodes.len(), |i| {
            progress.inc(1);
            let nd = &table.nodes[i];
            if nd.kind.is_irregular() {
                irregular[&(i as u32, first_elem[i])]
            } else {
                let mut scratch = RayScratch::default();
                knots::node_intervals(views.of(nd.chart), nd.position, placement, &mut scratch)
            }
        });
        progress.finish();
        let adjacency = ien::build_adjacency(placement, &views);
        let reach = ien::element_reach(&table.corners, &table.nodes, &intervals, &irregular);
        let ctx = ien::IenCtx {
            reach: &reach,
            elements: els,
            adjacency: &adjacency,
            nodes: &table,
            intervals: &intervals,
            irregular: &irregular,
            views: &views,
            side: n,
            c: placement.c_units(),
        };
        progress.start("IEN and Bézier boxes: elements", els.len() as u64);
        let per_elem = crate::par::map_range(els.len(), |e| {
            progress.inc(1);
            let (list, flags) = ien::element_ien(e, &ctx);
            let boxes = bezier_cells::bezier_cells(&els[e], &list);
            (list, flags, boxes)
        });
        progress.finish();
        let mut ien_all = Vec::with_capacity(els.len());
        let mut bezier = Vec::with_capacity(els.len());
        let mut holonomy = Vec::new();
        for (list, flags, boxes) in per_elem {
            ien_all.push(list);
            bezier.push(boxes);
            holonomy.extend(flags);
        }
        let faces: Vec<InteriorFace> = adjacency
            .iter()
            .enumerate()
            .flat_map(|(e, list)| {
                list.iter()
                    .filter(move |nb| (e as u32) < nb.elem)
                    .map(move |nb| InteriorFace {
                        elements: [e as u32, nb.elem],
                        xform: nb.xf,
                        axis: nb.axis,
                        lo: nb.lo,
                        hi: nb.hi,
                    })
            })
            .collect();
        let conflicts = find_face_conflicts(&faces, &ien_all, n);
        Ok(TSplineTopology {
            placement: placement.clone(),
            nodes: table.nodes,
            intervals,
            ien: ien_all,
            bezier,
            faces,
            holonomy,
            conflicts,
        })
    }

    /// Counts by kind, IEN sizes, Bézier boxes and conflicts.
    pub fn summary(&self) -> TopologySummary {
        let mut kinds = KindCounts::default();
        for nd in &self.nodes {
            match nd.kind {
                NodeKind::Regular => kinds.regular += 1,
                NodeKind::EdgeTJunction => kinds.edge_t_junction += 1,
                NodeKind::FaceTJunction => kinds.face_t_junction += 1,
                NodeKind::PartialExtraordinary if nd.on_boundary => {
                    kinds.partial_extraordinary_boundary += 1
                }
                NodeKind::PartialExtraordinary => kinds.partial_extraordinary_interior += 1,
                NodeKind::Extraordinary => kinds.extraordinary += 1,
            }
            kinds.boundary += usize::from(nd.on_boundary);
        }
        let sizes: Vec<usize> = self.ien.iter().map(Vec::len).collect();
        let n_el = sizes.len().max(1);
        TopologySummary {
            n_nodes: self.nodes.len(),
            n_elements: self.ien.len(),
            n_pillow_elements: self.placement.elements().len() - self.placement.n_octree(),
            kinds,
            ien_min: sizes.iter().copied().min().unwrap_or(0),
            ien_mean: sizes.iter().sum::<usize>() as f64 / n_el as f64,
            ien_max: sizes.iter().copied().max().unwrap_or(0),
            n_bezier_boxes: self.bezier.iter().map(Vec::len).sum(),
            n_interior_faces: self.faces.len(),
            n_conflicting_faces: self.conflicts.len(),
            n_function_conflicts: self.conflicts.iter().map(|c| c.functions.len()).sum(),
            max_conflict_feature_distance: self
                .conflicts
                .iter()
                .map(|c| c.feature_distance)
                .max()
                .unwrap_or(0),
            n_holonomy_flags: self.holonomy.len(),
        }
    }
}

impl Fingerprint for TSplineTopology {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(self.nodes.len() as u64);
        for (nd, iv) in self.nodes.iter().zip(&self.intervals) {
            h.u64(nd.chart.index() as u64);
            nd.position.fingerprint(h);
            h.u64(nd.kind as u64);
            nd.on_boundary.fingerprint(h);
            for row in iv {
                row.fingerprint(h);
            }
        }
        for list in &self.ien {
            h.u64(list.len() as u64);
            for a in list {
                h.u64(u64::from(a.node));
                for row in &a.knots {
                    row.fingerprint(h);
                }
                a.xform.fingerprint(h);
            }
        }
        for boxes in &self.bezier {
            h.u64(boxes.len() as u64);
            for b in boxes {
                b.lo.fingerprint(h);
                b.hi.fingerprint(h);
            }
        }
        h.u64(self.holonomy.len() as u64);
        h.u64(self.conflicts.len() as u64);
        for c in &self.conflicts {
            c.face.elements.map(u64::from).fingerprint(h);
            h.u64(c.functions.len() as u64);
        }
    }
}
