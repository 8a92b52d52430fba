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
mod radial_map;

pub use octree_index::{NodesByKind, OctreeIndex, OctreeReport, RefinementSummary};
pub use radial_map::{RadialMap, RadialShape};
pub use surface_map::{CubeSurfaceMap, SurfaceSample};
pub use surface_stats::SurfaceStats;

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
        }
    }
}
