//! Parametric mapping of the input surface onto the boundary of the unit cube (paper §3.1).
//!
//! Pure kernels, no hecs: shortest paths ([`dijkstra`]), the working mesh with local
//! refinement that never moves the surface ([`working`]), corner selection ([`corners`]), the
//! twelve non-crossing cube-edge curves ([`curves`]), the six disk patches ([`patches`]),
//! cotangent and mean-value weights ([`weights`]), sparse solves ([`solve`]), the exact
//! orientation predicate ([`predicates`]), point location ([`locate`]), the harmonic map
//! ([`harmonic`]) and the files for a look ([`output`]).

pub mod corners;
pub mod curves;
pub mod dijkstra;
pub mod error;
pub mod harmonic;
pub mod locate;
pub mod output;
pub mod patches;
pub mod predicates;
pub mod solve;
pub mod weights;
pub mod working;

pub use error::MappingError;
pub use working::{SurfacePoint, WorkingMesh};

/// Rounds `x` ∈ [0,1] to the nearest multiple of 2⁻⁵², clamped to [0,1].
///
/// Every cube-face coordinate tsolid stores is quantised this way: then `1 - x` is exact, so
/// [`crate::math::cube::CubeFace::embed`] and [`crate::math::cube::CubeFace::project`]
/// round-trip bit-exactly and a point has one representation from every face containing it.
pub fn quantize(x: f64) -> f64 {
    const SCALE: f64 = (1u64 << 52) as f64;
    ((x.clamp(0.0, 1.0) * SCALE).round() / SCALE).clamp(0.0, 1.0)
}
