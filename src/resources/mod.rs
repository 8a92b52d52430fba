//! Data beside the world: the input mesh and the indexes and results stages own.
//!
//! One plain struct with typed fields (not a type map); each field names the stage that writes
//! it and its [`crate::Data`] bit.

mod patch_map;
mod surface_map;
mod surface_stats;

pub use patch_map::{
    Corners, CubeEdgePaths, CurveParams, FacePatch, MappingReport, PatchMap, PatchReport, Patches,
};
mod octree_index;
mod quality_mesh;
mod radial_map;
mod tspline_model;

pub use octree_index::{NodesByKind, OctreeIndex, OctreeReport, RefinementSummary};
pub use quality_mesh::{
    is_constrained, PillowSummary, QualityAttempt, QualityMesh, QualityStart, QualityStats,
};
pub use radial_map::{RadialMap, RadialShape};
pub use surface_map::{CubeSurfaceMap, SurfaceSample};
pub use surface_stats::SurfaceStats;
pub use tspline_model::{BezierReport, SplineFit, TSplineModel};

use std::sync::Arc;

use crate::mesh::InputMesh;

/// Everything stages share besides the entities.
#[derive(Debug)]
pub struct Resources {
    /// [`crate::Data::INPUT_MESH`]: the validated input (written by the caller only).
    pub input_mesh: InputMesh,
    /// [`crate::Data::SURFACE_STATS`]: written by `screen_mesh`.
    pub surface_stats: Option<SurfaceStats>,
    /// [`crate::Data::SURFACE_MAP`]: written by `map_patches` (or by an embedder).
    pub surface_map: Option<Arc<dyn CubeSurfaceMap>>,
    /// [`crate::Data::CORNERS`]: written by `select_corners`.
    pub corners: Option<Corners>,
    /// [`crate::Data::CUBE_EDGE_PATHS`]: written by `trace_cube_edges`.
    pub cube_edge_paths: Option<CubeEdgePaths>,
    /// [`crate::Data::PATCHES`]: written by `partition_patches`.
    pub patches: Option<Patches>,
    /// [`crate::Data::PATCH_MAP`]: written by `map_patches` (the same map as `surface_map`).
    pub patch_map: Option<Arc<PatchMap>>,
    /// [`crate::Data::TMESH`]: key → entity lookups, written by `subdivide_octree`.
    pub octree_index: Option<OctreeIndex>,
    /// [`crate::Data::APPROX_ERROR`]: the octree report, written by `measure_error`.
    pub octree_report: Option<OctreeReport>,
    /// [`crate::Data::PILLOW`]: the pillowed T-mesh on dense arrays, written by `pillow`.
    pub quality_mesh: Option<QualityMesh>,
    /// [`crate::Data::SMOOTH_POS`]: the smoothing report, written by `smooth`.
    pub smooth_report: Option<crate::quality::SmoothReport>,
    /// [`crate::Data::CONTROL_POINTS`]: pillow, smoothing and optimisation statistics,
    /// written by `optimize_quality`.
    pub quality_report: Option<QualityStats>,
    /// [`crate::Data::TSPLINE`]: the T-spline topology, written by `build_tspline`.
    pub tspline: Option<TSplineModel>,
    /// [`crate::Data::BEZIER`]: extraction figures, written by `extract_bezier`.
    pub extraction_stats: Option<crate::tspline::ExtractionStats>,
    /// [`crate::Data::BEZIER`]: the spline's control points after the optimisation of
    /// `extract_bezier` and what it did, written by `extract_bezier`.
    pub spline_fit: Option<SplineFit>,
    /// [`crate::Data::JACOBIANS`]: Bézier Jacobian statistics, written by `certify_jacobians`.
    pub bezier_report: Option<BezierReport>,
}

impl Resources {
    /// Resources holding only the input mesh.
    pub fn new(input_mesh: InputMesh) -> Self {
        Resources {
            input_mesh,
            surface_stats: None,
            surface_map: None,
            corners: None,
            cube_edge_paths: None,
            patches: None,
            patch_map: None,
            octree_index: None,
            octree_report: None,
            quality_mesh: None,
            smooth_report: None,
            quality_report: None,
            tspline: None,
            extraction_stats: None,
            spline_fit: None,
            bezier_report: None,
        }
    }
}
