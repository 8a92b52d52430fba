//! Pure kernels of the adaptive strongly balanced octree (paper §3.2; tspline-theory.md A.1).
//!
//! No hecs here: [`key`] (dyadic cell keys and Morton codes), [`tree`] (the leaf set,
//! refinement and strong 2:1 balance over the 26-neighbourhood), [`topology`] (leaves →
//! nodes, faces, edges, hanging nodes and node kinds), [`surface_error`] (the two-sided
//! boundary-face distance), [`thickness`] (the solid's local thickness for the optional
//! thickness criterion) and [`relocate`] (physical coordinates of interior nodes).

pub mod key;
pub mod refine;
pub mod relocate;
pub mod surface_error;
pub mod thickness;
pub mod topology;
pub mod tree;

pub use key::{morton3, CellKey};
pub use topology::Topology;
pub use tree::Octree;

/// Why the octree stages failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OctreeError {
    /// Refinement would exceed the element budget.
    #[error(
        "eps {eps} too small for max level {max_level}: refining to level {level} needs at least {needed} elements, more than refine.max_elements = {max_elements}; raise refine.max_elements or refine.eps (--max-elements, --eps)"
    )]
    TooManyElements {
        /// The configured tolerance (relative to the bounding-box diagonal).
        eps: f64,
        /// The configured level cap.
        max_level: u8,
        /// The finest level the failed pass was refining to.
        level: u8,
        /// Elements the pass would have produced (a lower bound of what ε needs).
        needed: u64,
        /// The configured budget.
        max_elements: u64,
    },
    /// `Data::SURFACE_MAP` was marked written but holds no map.
    #[error("no surface map: the SURFACE_MAP resource is empty")]
    NoSurfaceMap,
    /// The surface map gives no samples, so the surface error cannot be measured.
    #[error("the surface map gives {n_samples} samples; at least 4 are needed to measure the surface error")]
    TooFewSamples {
        /// Number of samples given.
        n_samples: usize,
    },
    /// The surface map returned a non-finite point.
    #[error("surface map returned a non-finite point for cube point {cube:?}")]
    NonFiniteSurfacePoint {
        /// The cube point asked for.
        cube: [f64; 3],
    },
    /// A numeric stage ran on an index that does not match the world.
    #[error("octree index and world disagree: {n_index} indexed nodes, {n_world} node entities")]
    IndexMismatch {
        /// Nodes in the index.
        n_index: usize,
        /// Node entities in the world.
        n_world: usize,
    },
}
