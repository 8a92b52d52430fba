//! Resources of the pillowing and quality stages (paper §3.3).

use std::sync::Arc;

use hecs::Entity;
use serde::{Deserialize, Serialize};

use crate::access::{Fingerprint, Fingerprinter};
use crate::quality::surface::NodeChart;
use crate::quality::{
    ElementHanging, NodeMotion, OptimizeReport, QualityReport, QualityTopology, SmoothReport,
    UntangleReport,
};

/// The pillowed T-mesh on dense arrays, written by `pillow` ([`crate::Data::PILLOW`]).
///
/// Node `i` is entity `nodes[i]`: first the octree nodes in `OctreeIndex::node_entities`
/// order, then the copies in `copy_of` order. Element `e < first_pillow_hex` is octree leaf
/// `e` (`OctreeIndex::leaves` order), the rest are the pillow hexes, one per boundary face.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct QualityMesh {
    /// Dense node index → entity.
    pub nodes: Vec<Entity>,
    /// Number of octree nodes (the copies follow).
    pub n_octree_nodes: usize,
    /// Elements: 8 node indices in VTK order.
    pub hexes: Vec<[u32; 8]>,
    /// Hanging nodes per element (T-junctions on its edges and faces).
    pub hanging: Vec<ElementHanging>,
    /// Octree level per element (a pillow hex has the level of its face's element).
    pub levels: Vec<u8>,
    /// Index of the first pillow hex.
    pub first_pillow_hex: u32,
    /// `copy_of[i]`: dense index of the original of node `n_octree_nodes + i`.
    pub copy_of: Vec<u32>,
    /// Per node: how smoothing and optimisation may move it, and its home parameter.
    pub charts: Vec<NodeChart>,
    /// Knot interval of the edges along the pillowing direction (config `pillow.c`).
    pub c: f64,
    /// Pillowing statistics.
    pub summary: PillowSummary,
    /// Virtual hexes, node adjacency and colouring (derived from `hexes` and `hanging`; not
    /// stored in state files, rebuilt by [`QualityMesh::rebuild_topology`] on load).
    #[serde(skip)]
    pub topology: Arc<QualityTopology>,
}

/// Pillowing statistics (report section `quality.pillow`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PillowSummary {
    /// Nodes of the pillowed T-mesh (octree nodes + copies).
    pub nodes: usize,
    /// Elements of the pillowed T-mesh (octree leaves + pillow hexes).
    pub elements: usize,
    /// Pillow copies (= octree boundary nodes).
    pub copies: usize,
    /// Pillow hexes (= octree boundary faces).
    pub pillow_hexes: usize,
    /// Nodes by pillowed kind.
    pub kinds: crate::resources::NodesByKind,
    /// Constrained copies: within a cube face, along a seam, fixed (A'..H').
    pub surface_nodes: usize,
    /// Copies on the 12 seams.
    pub seam_nodes: usize,
    /// Fixed copies (the 8 corner copies).
    pub fixed_nodes: usize,
    /// Smallest fraction of the planned inward move a node kept (1 = none shrunk).
    pub min_offset_fraction: f64,
    /// Shrink rounds used.
    pub shrink_rounds: u32,
    /// Virtual hexes still inverted after pillowing.
    pub inverted: usize,
}

/// The quality results (report section `quality`), written by `optimize_quality`
/// ([`crate::Data::CONTROL_POINTS`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QualityStats {
    /// Pillowing.
    pub pillow: PillowSummary,
    /// Smoothing.
    pub smooth: SmoothReport,
    /// Global untangling (first phase of `optimize_quality`).
    pub untangle: UntangleReport,
    /// Optimisation (its `after` is the paper's Table 1 "T-mesh Jacobian").
    pub optimize: OptimizeReport,
    /// Where the kept untangling and optimisation started.
    pub start: QualityStart,
    /// Whether the kept attempt let the boundary copies slide in the surface while untangling
    /// (`untangle.boundary`, or its opposite on the third and fourth attempts).
    pub sliding_boundary: bool,
    /// Every attempt `optimize_quality` made, in order (one, or more when the first left
    /// inverted elements; config `optimize.retries`); `untangle` and `optimize` above are
    /// those of the kept one.
    pub attempts: Vec<QualityAttempt>,
}

/// The positions an untangling + optimisation attempt starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QualityStart {
    /// The output of `smooth` (the first attempt).
    Smoothed,
    /// The output of `pillow`, before smoothing (the retry).
    Pillowed,
}

/// Outcome of one attempt of `optimize_quality`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QualityAttempt {
    /// Start positions.
    pub start: QualityStart,
    /// Whether boundary copies slid in the surface while untangling.
    pub sliding_boundary: bool,
    /// The seam margin of the boundary copies ([`crate::quality::surface::SEAM_MARGIN`],
    /// or `optimize.retry_seam_margin` in the quality retry).
    pub seam_margin: f64,
    /// Inverted elements at the start.
    pub negative_before: u64,
    /// Untangling rounds.
    pub untangle_rounds: u32,
    /// Optimisation sweeps.
    pub sweeps: u32,
    /// Inverted elements at the end.
    pub negative: u64,
    /// Worst element quality at the end.
    pub worst: f64,
}

impl QualityMesh {
    /// Rebuilds the derived [`QualityMesh::topology`] from `hexes` and `hanging`.
    pub fn rebuild_topology(&mut self) -> Result<(), crate::quality::QualityError> {
        self.topology = Arc::new(QualityTopology::build(
            self.nodes.len(),
            &self.hexes,
            &self.hanging,
        )?);
        Ok(())
    }
}

impl QualityStats {
    /// The final T-mesh quality.
    pub fn after(&self) -> &QualityReport {
        &self.optimize.after
    }
}

impl Fingerprint for QualityMesh {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.nodes.fingerprint(h);
        h.u64(self.n_octree_nodes as u64);
        for hex in &self.hexes {
            for &n in hex {
                h.u64(u64::from(n));
            }
        }
        for hang in &self.hanging {
            for n in hang.nodes() {
                h.u64(u64::from(n));
            }
        }
        h.u64(u64::from(self.first_pillow_hex));
        for &c in &self.copy_of {
            h.u64(u64::from(c));
        }
        for c in &self.charts {
            h.u64(c.motion.dofs() as u64);
            c.u0.fingerprint(h);
        }
        self.c.fingerprint(h);
    }
}

impl Fingerprint for QualityStats {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        let a = &self.optimize.after;
        h.u64(a.elements as u64);
        a.worst.fingerprint(h);
        h.u64(u64::from(self.optimize.sweeps));
        h.u64(self.attempts.len() as u64);
    }
}

/// Whether a chart is constrained to the surface.
pub fn is_constrained(c: &NodeChart) -> bool {
    !matches!(c.motion, NodeMotion::Free)
}
