//! The map from the boundary of the parametric cube onto the input surface (paper §3.1).

use glam::DVec3;

/// A bijection from ∂[0,1]³ onto the input surface.
///
/// `map_patches` writes one built from the harmonic map (`PatchMap`); embedders and tests may
/// provide their own (an analytic map, a CAD parameterisation) through `Engine::edit` with
/// `Data::SURFACE_MAP`. Points on the cube are given as 3-D points of [0,1]³ with at least one
/// coordinate equal to 0 or 1, so a point on a cube edge or corner has one representation
/// whichever face it is seen from.
pub trait CubeSurfaceMap: Send + Sync + std::fmt::Debug {
    /// The surface point of `cube_point` ∈ ∂[0,1]³.
    fn surface_point(&self, cube_point: DVec3) -> DVec3;

    /// Surface points with known cube positions, dense enough to measure approximation error:
    /// every vertex of the (working) mesh plus samples inside its mapped triangles.
    fn samples(&self) -> &[SurfaceSample];

    /// A bit-exact hash of the map for access checks and determinism tests.
    fn fingerprint(&self) -> u64;
}

/// One surface point together with its position on the cube boundary.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfaceSample {
    /// Position on ∂[0,1]³.
    pub cube: DVec3,
    /// Position on the input surface.
    pub surface: DVec3,
}
