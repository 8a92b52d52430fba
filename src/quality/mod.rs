//! T-mesh quality kernels of paper §3.3 on dense arrays: virtual hexes (Fig. 10), pillowing,
//! smoothing and worst-Jacobian optimisation.
//!
//! These are pure functions on a [`HexMesh`] (positions, hexes in VTK corner order, hanging
//! nodes per element). The ECS stages gather the T-mesh into these arrays once per stage, run
//! the kernel and scatter the positions back (architecture.md §"dense arrays").
//!
//! * [`virtual_hex`]: every element as 2^k virtual hexes whose corners are fixed linear
//!   combinations of real nodes; [`QualityTopology`] bundles them with the node adjacency and
//!   a deterministic colouring.
//! * [`mod@pillow`]: one boundary layer ([`pillow::pillow`]).
//! * [`mod@smooth`]: Jacobi mass-centre smoothing with a quality guard ([`smooth::smooth`]).
//! * [`mod@optimize`]: per-node exact LP maximising the worst corner scaled Jacobian, Gauss–Seidel
//!   over colour classes ([`optimize::optimize`]).
//! * [`QualityReport`]: the Table 1 "T-mesh Jacobian" statistics.
//!
//! ```
//! use tsolid::quality::{self, pillow::conforming_boundary_faces, FixedNodes, HexMesh};
//! // Gather: positions, hexes (VTK order), hanging nodes, boundary faces.
//! let mesh = HexMesh::grid(3, 1.0);
//! let boundary = conforming_boundary_faces(&mesh.hexes);
//! let pillowed = quality::pillow(&mesh, &boundary, &quality::PillowConfig::paper_defaults())?;
//! let topo = quality::QualityTopology::from_mesh(&pillowed.mesh)?;
//! let mut pos = pillowed.mesh.positions.clone();
//! // Here the copies (the new boundary) are fixed; the stages pass a surface constraint.
//! let n_old = mesh.positions.len();
//! let fixed = FixedNodes((0..pos.len()).map(|i| i >= n_old).collect());
//! quality::smooth(&topo, &mut pos, &fixed, &quality::SmoothConfig::paper_defaults())?;
//! let report = quality::optimize(&topo, &mut pos, &fixed, &quality::OptimizeConfig::paper_defaults())?;
//! assert_eq!(report.after.negative, 0);
//! assert!(report.after.worst > 0.5);
//! // Scatter `pos` back; `topo.vhex.element_qualities(&pos)` is `scaled_jacobian_min`.
//! # Ok::<(), tsolid::quality::QualityError>(())
//! ```

pub mod columns;
pub mod optimize;
pub mod pillow;
pub mod smooth;
pub mod surface;
pub mod untangle;
pub mod virtual_hex;

use glam::{DMat3, DVec3};

pub use optimize::{optimize, optimize_with_progress, LpModel, OptimizeConfig, OptimizeReport};
pub use pillow::{pillow, BoundaryFace, PillowConfig, PillowEdge, PillowResult};
pub use smooth::{smooth, SmoothConfig, SmoothReport};
pub use untangle::{untangle, untangle_with_progress, UntangleConfig, UntangleReport};
pub use virtual_hex::{ElementHanging, QualityTopology, VirtualHexes};

/// A hexahedral T-mesh on dense arrays.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HexMesh {
    /// Node positions (physical coordinates).
    pub positions: Vec<DVec3>,
    /// Elements: 8 node indices in VTK hexahedron order ([`crate::math::hex`]).
    pub hexes: Vec<[u32; 8]>,
    /// Hanging nodes per element (T-junctions on its edges and faces); either empty (no
    /// element has any) or one entry per element.
    pub hanging: Vec<ElementHanging>,
}

impl HexMesh {
    /// The uniform `n × n × n` grid of cubes of edge `h` with corner at the origin; node
    /// `(i, j, k)` has index `i + (n+1)(j + (n+1)k)`. A fixture for tests and benchmarks.
    pub fn grid(n: usize, h: f64) -> HexMesh {
        let m = n + 1;
        let id = |i: usize, j: usize, k: usize| (i + m * (j + m * k)) as u32;
        let mut positions = Vec::with_capacity(m * m * m);
        for k in 0..m {
            for j in 0..m {
                for i in 0..m {
                    positions.push(DVec3::new(i as f64, j as f64, k as f64) * h);
                }
            }
        }
        let mut hexes = Vec::with_capacity(n * n * n);
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    hexes.push(crate::math::hex::CORNERS.map(|[a, b, c]| {
                        id(i + usize::from(a), j + usize::from(b), k + usize::from(c))
                    }));
                }
            }
        }
        HexMesh {
            positions,
            hexes,
            hanging: Vec::new(),
        }
    }

    /// Hanging nodes of element `e` (none when [`HexMesh::hanging`] is empty).
    pub fn hanging_of(&self, e: usize) -> ElementHanging {
        self.hanging.get(e).copied().unwrap_or_default()
    }
}

/// How a node may move in smoothing and optimisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum NodeMotion {
    /// Anywhere (interior node).
    Free,
    /// Within a surface (boundary node): its first two frame axes span the tangent plane.
    Surface,
    /// Along a curve (seam node): its first frame axis is the tangent.
    Curve,
    /// Not at all (e.g. the 8 pillowed cube corners A'..H').
    Fixed,
}

impl NodeMotion {
    /// Number of free directions (3, 2, 1, 0).
    pub fn dofs(self) -> usize {
        match self {
            NodeMotion::Free => 3,
            NodeMotion::Surface => 2,
            NodeMotion::Curve => 1,
            NodeMotion::Fixed => 0,
        }
    }
}

/// Caller-supplied motion constraints of smoothing and optimisation.
///
/// The real implementation (the lead's stages) moves boundary nodes in the patch parameters
/// and maps back through the §3.1 inverse map; seam nodes move along their seam. Kernels call
/// it only for nodes whose [`NodeMotion`] is `Surface` or `Curve`.
pub trait NodeConstraint: Sync {
    /// How node `node` may move.
    fn motion(&self, node: u32) -> NodeMotion;
    /// Orthonormal frame at `pos` whose first axis is the curve tangent (`Curve`) or whose
    /// first two axes span the tangent plane (`Surface`). Default: the identity.
    fn frame(&self, node: u32, pos: DVec3) -> DMat3 {
        let _ = (node, pos);
        DMat3::IDENTITY
    }
    /// Maps a tangential move `from → to` back onto the surface (or seam); `None` rejects the
    /// move. Default: `to` unchanged.
    fn project(&self, node: u32, from: DVec3, to: DVec3) -> Option<DVec3> {
        let _ = (node, from);
        Some(to)
    }
    /// The surface parameters (`dofs()` of them, the rest 0) of a `Surface`/`Curve` node at
    /// `pos` on the surface, if the constraint has a parametrisation. Default: none (the
    /// untangler then moves the node in its tangent frame and projects).
    fn param(&self, node: u32, pos: DVec3) -> Option<[f64; 2]> {
        let _ = (node, pos);
        None
    }
    /// The surface point of node `node` at parameters `t` (from [`NodeConstraint::param`])
    /// and its derivatives with respect to them.
    fn eval_param(&self, node: u32, t: [f64; 2]) -> Option<(DVec3, [DVec3; 2])> {
        let _ = (node, t);
        None
    }
}

/// Every node free.
#[derive(Debug, Clone, Copy, Default)]
pub struct AllFree;

impl NodeConstraint for AllFree {
    fn motion(&self, _node: u32) -> NodeMotion {
        NodeMotion::Free
    }
}

/// Nodes flagged `true` are fixed, the others free.
#[derive(Debug, Clone, Default)]
pub struct FixedNodes(pub Vec<bool>);

impl NodeConstraint for FixedNodes {
    fn motion(&self, node: u32) -> NodeMotion {
        if self.0.get(node as usize).copied().unwrap_or(false) {
            NodeMotion::Fixed
        } else {
            NodeMotion::Free
        }
    }
}

/// Errors of the quality kernels.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QualityError {
    /// An element or hanging node names a node that does not exist.
    #[error("element {element} names node {node}, but there are only {n_nodes} nodes")]
    NodeOutOfRange {
        /// Element index.
        element: usize,
        /// The bad node index.
        node: u32,
        /// Number of nodes.
        n_nodes: usize,
    },
    /// `hanging` is neither empty nor one entry per element.
    #[error("{hanging} hanging-node entries for {elements} elements")]
    HangingLength {
        /// Entries given.
        hanging: usize,
        /// Elements.
        elements: usize,
    },
    /// The positions array does not match the topology.
    #[error("{positions} positions for a topology of {nodes} nodes")]
    PositionsLength {
        /// Positions given.
        positions: usize,
        /// Nodes expected.
        nodes: usize,
    },
    /// A boundary face names a missing element or a face index ≥ 6.
    #[error("boundary face {index} names element {hex} face {face} ({n_hexes} elements)")]
    BadBoundaryFace {
        /// Position in the boundary list.
        index: usize,
        /// Element.
        hex: u32,
        /// Local face.
        face: u8,
        /// Number of elements.
        n_hexes: usize,
    },
    /// The same face is listed twice as boundary.
    #[error("boundary face {index} (element {hex} face {face}) is listed twice")]
    DuplicateBoundaryFace {
        /// Position in the boundary list.
        index: usize,
        /// Element.
        hex: u32,
        /// Local face.
        face: u8,
    },
    /// The incident boundary face normals of a node cancel (no inward direction).
    #[error(
        "boundary node {node} has no inward direction (|Σ n| = {norm:e}): the surface folds \
         back within one boundary element; try a smaller --eps or other --corners"
    )]
    DegenerateNormal {
        /// Node.
        node: u32,
        /// Length of the summed unit normals.
        norm: f64,
    },
    /// `optimize_quality` ended with inverted elements and the config does not allow it
    /// (`optimize.allow_inverted`): the T-mesh is not analysis-suitable, so nothing is written.
    #[error(
        "{negative} of {elements} T-mesh elements keep a negative scaled Jacobian after {attempts} \
         untangling and optimisation attempt(s) (worst {worst:.3} in the element centred at \
         ({x:.4e}, {y:.4e}, {z:.4e})): the cube map of this shape folds the octree there more than \
         the optimiser undoes. Other cube corners (--corners) give another map; \
         --set optimize.allow_inverted=true writes the inverted T-mesh for inspection",
        x = at[0], y = at[1], z = at[2]
    )]
    TmeshInverted {
        /// Elements with a negative corner scaled Jacobian (over their virtual hexes).
        negative: u64,
        /// All elements.
        elements: usize,
        /// The worst element's quality.
        worst: f64,
        /// Attempts made.
        attempts: usize,
        /// Centre (mean of its 8 nodes) of the worst element, in input coordinates.
        at: [f64; 3],
    },
    /// A configuration value is out of range.
    #[error("{name} = {value} is out of range ({expected})")]
    BadConfig {
        /// Field name.
        name: &'static str,
        /// Value.
        value: f64,
        /// The allowed range in words.
        expected: &'static str,
    },
}

/// Mass centre of a hexahedron: the mean of its 8 nodes' positions (summed in corner order).
pub fn hex_centre(hex: &[u32; 8], pos: &[DVec3]) -> DVec3 {
    hex.iter().map(|&n| pos[n as usize]).sum::<DVec3>() / 8.0
}

pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), QualityError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(QualityError::BadConfig {
            name,
            value,
            expected,
        })
    }
}

/// Thresholds of [`QualityReport::below`].
pub const REPORT_THRESHOLDS: [f64; 4] = [0.0, 0.1, 0.2, 0.3];

/// T-mesh Jacobian statistics (paper Table 1 "T-mesh Jacobian"): the quality of an element is
/// the worst corner scaled Jacobian over its virtual hexes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct QualityReport {
    /// Number of elements.
    pub elements: usize,
    /// Worst element quality (Table 1 "worst").
    pub worst: f64,
    /// Best element quality (Table 1 "best").
    pub best: f64,
    /// Elements with quality in `[k/10, (k+1)/10)` (the last bin includes 1).
    pub deciles: [u64; 10],
    /// Elements with negative quality (not in `deciles`).
    pub negative: u64,
    /// Elements with quality below 0, 0.1, 0.2, 0.3 ([`REPORT_THRESHOLDS`]).
    pub below: [u64; 4],
}

impl QualityReport {
    /// Statistics of per-element qualities.
    pub fn from_qualities(q: &[f64]) -> QualityReport {
        let mut r = QualityReport {
            elements: q.len(),
            worst: f64::INFINITY,
            best: f64::NEG_INFINITY,
            deciles: [0; 10],
            negative: 0,
            below: [0; 4],
        };
        for &v in q {
            r.worst = r.worst.min(v);
            r.best = r.best.max(v);
            if v < 0.0 {
                r.negative += 1;
            } else {
                r.deciles[((v * 10.0).floor() as usize).min(9)] += 1;
            }
            for (slot, &t) in r.below.iter_mut().zip(REPORT_THRESHOLDS.iter()) {
                if v < t {
                    *slot += 1;
                }
            }
        }
        r
    }
}
