//! The validated input triangulation (`InputMesh`) and its defects.
//!
//! [`InputMesh::from_raw`] welds exactly coincident vertices, drops unreferenced ones, and
//! rejects anything that is not a closed, connected, consistently oriented genus-zero
//! 2-manifold, naming the defect with counts and the first few offending indices. A
//! consistently inward-oriented mesh is flipped (with a diagnostic).

pub mod fixtures;
pub mod self_intersect;
mod topology;
mod validate;

pub use self_intersect::{self_intersections, SelfIntersections};
pub use topology::{MeshTopology, NO_TRIANGLE};

use glam::DVec3;

use crate::access::{Fingerprint, Fingerprinter};
use crate::io::RawMesh;
use crate::stage::Diagnostic;

/// How many offending indices a defect lists at most.
pub const MAX_LISTED: usize = 8;

/// A closed, connected, outward-oriented genus-zero triangle mesh (the paper's 𝒯).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InputMesh {
    /// Vertex positions (a *vertex* is a point of this mesh, never a T-mesh node).
    pub positions: Vec<DVec3>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Edges, adjacency and per-vertex fans.
    pub topology: MeshTopology,
    /// Axis-aligned bounding box (min, max).
    pub bbox: [DVec3; 2],
}

impl InputMesh {
    /// Validates a raw mesh (see the module docs).
    pub fn from_raw(raw: RawMesh) -> Result<(InputMesh, MeshReport), InputDefect> {
        validate::validate(raw, ReadHints::default())
    }

    /// [`InputMesh::from_raw`] with what the reader knows about the file (see [`ReadHints`]).
    pub fn from_raw_with(
        raw: RawMesh,
        hints: ReadHints,
    ) -> Result<(InputMesh, MeshReport), InputDefect> {
        validate::validate(raw, hints)
    }

    /// Length of the bounding-box diagonal: the unit of every tolerance in tsolid.
    pub fn diagonal(&self) -> f64 {
        (self.bbox[1] - self.bbox[0]).length()
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of triangle `t`.
    pub fn triangle_positions(&self, t: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Enclosed volume (divergence theorem; positive for outward orientation).
    pub fn volume(&self) -> f64 {
        signed_volume(&self.positions, &self.triangles)
    }
}

/// Sum of the signed tetrahedron volumes against the origin, in fixed order.
pub fn signed_volume(positions: &[DVec3], triangles: &[[u32; 3]]) -> f64 {
    // Centre on the first vertex so that large translations do not cancel digits.
    let origin = positions.first().copied().unwrap_or(DVec3::ZERO);
    triangles
        .iter()
        .map(|&[a, b, c]| {
            let (pa, pb, pc) = (
                positions[a as usize] - origin,
                positions[b as usize] - origin,
                positions[c as usize] - origin,
            );
            pa.dot(pb.cross(pc)) / 6.0
        })
        .sum()
}

impl Fingerprint for InputMesh {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.positions.fingerprint(h);
        self.triangles.fingerprint(h);
    }
}

/// What a reader knows about a file that the raw mesh does not show.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadHints {
    /// Unreferenced vertices the reader already dropped (counted into
    /// [`MeshReport::unreferenced_vertices`] and [`MeshReport::raw_vertices`]).
    pub dropped_unreferenced: usize,
    /// Whether the format stores shared vertices. When it does not (STL), welding is the normal
    /// way to recover the connectivity and gets no diagnostic; the count is still reported.
    pub shares_vertices: bool,
}

impl Default for ReadHints {
    fn default() -> Self {
        ReadHints {
            dropped_unreferenced: 0,
            shares_vertices: true,
        }
    }
}

/// What validation did to the raw mesh, beside accepting it.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeshReport {
    /// Vertices in the file.
    pub raw_vertices: usize,
    /// Triangles after fan triangulation.
    pub raw_triangles: usize,
    /// Vertices merged into an identical earlier one.
    pub welded_vertices: usize,
    /// Vertices no triangle referenced (dropped).
    pub unreferenced_vertices: usize,
    /// Whether the triangles were flipped because the mesh was oriented inward.
    pub flipped: bool,
    /// Findings worth telling the user.
    pub diagnostics: Vec<Diagnostic>,
}

/// Largest coordinate magnitude accepted: cubes of coordinate differences (volumes) stay
/// far from f64 overflow (1.8e308).
pub const MAX_COORDINATE: f64 = 1e100;

/// Smallest bounding-box diagonal accepted: cubes of lengths (volumes) stay far from f64
/// underflow (2.2e-308).
pub const MIN_DIAGONAL: f64 = 1e-100;

/// Why an input mesh is rejected. Each variant carries counts and the first few offending
/// indices (0-based, into the mesh as read, after welding where the variant says so).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputDefect {
    /// Fewer than 4 vertices or 4 triangles: no closed surface.
    #[error("too small to be a closed surface: {vertices} vertices, {triangles} triangles (need at least 4 of each)")]
    TooSmall {
        /// Vertices read.
        vertices: usize,
        /// Triangles read.
        triangles: usize,
    },
    /// Coordinates that are NaN or infinite.
    #[error("{count} vertices have non-finite coordinates (first: {first:?})")]
    NonFiniteCoordinates {
        /// How many vertices.
        count: usize,
        /// The first few vertex indices.
        first: Vec<usize>,
    },
    /// Coordinates so large or a bounding box so small that lengths, areas and volumes
    /// (up to third powers of coordinate differences) would overflow or underflow f64.
    #[error("coordinates out of range: largest magnitude {max_abs:e}, bounding-box diagonal {diagonal:e}; tsolid needs |coordinate| ≤ {MAX_COORDINATE:e} and a diagonal in [{MIN_DIAGONAL:e}, {MAX_COORDINATE:e}] (rescale the mesh)")]
    CoordinateRange {
        /// The largest coordinate magnitude of a used vertex.
        max_abs: f64,
        /// The bounding-box diagonal of the used vertices (may be infinite).
        diagonal: f64,
    },
    /// Triangle corners that name no vertex.
    #[error("{count} triangle corners index past the {vertices} vertices (first: triangle, index {first:?})")]
    IndexOutOfRange {
        /// How many corners.
        count: usize,
        /// Number of vertices.
        vertices: usize,
        /// The first few (triangle, vertex index) pairs.
        first: Vec<(usize, u64)>,
    },
    /// Triangles with a repeated vertex or zero area (after welding).
    #[error("{count} degenerate (zero-area or repeated-vertex) triangles (first: {first:?})")]
    DegenerateTriangles {
        /// How many.
        count: usize,
        /// The first few triangle indices.
        first: Vec<usize>,
    },
    /// The same three vertices used by more than one triangle.
    #[error("{count} duplicate triangles (first pairs: {first:?})")]
    DuplicateTriangles {
        /// How many triangles repeat an earlier one.
        count: usize,
        /// The first few (earlier, later) triangle index pairs.
        first: Vec<(usize, usize)>,
    },
    /// Edges with more than two triangles.
    #[error("{count} non-manifold edges shared by more than two triangles (first vertex pairs: {first:?})")]
    NonManifoldEdges {
        /// How many edges.
        count: usize,
        /// The first few edges as vertex pairs (after welding).
        first: Vec<[u32; 2]>,
    },
    /// Edges with one triangle: the surface has holes.
    #[error("the surface is open: {count} boundary edges in {loops} holes (first vertex pairs: {first:?})")]
    OpenSurface {
        /// How many boundary edges.
        count: usize,
        /// How many boundary loops.
        loops: usize,
        /// The first few edges as vertex pairs (after welding).
        first: Vec<[u32; 2]>,
    },
    /// Two triangles traverse a shared edge in the same direction.
    #[error("inconsistent orientation: {count} edges are traversed twice in the same direction (first vertex pairs: {first:?}); orientable: {orientable}")]
    InconsistentOrientation {
        /// How many edges.
        count: usize,
        /// Whether flipping some triangles would fix it.
        orientable: bool,
        /// The first few edges as vertex pairs (after welding).
        first: Vec<[u32; 2]>,
    },
    /// Vertices whose triangles form more than one fan (pinch points).
    #[error("{count} non-manifold vertices whose triangles form several fans (first: {first:?})")]
    NonManifoldVertices {
        /// How many vertices.
        count: usize,
        /// The first few vertex indices (after welding).
        first: Vec<u32>,
    },
    /// More than one connected component.
    #[error("{count} connected components (triangles per component, largest first: {sizes:?}); tsolid needs exactly one")]
    MultipleComponents {
        /// Number of components.
        count: usize,
        /// Triangles per component, the first few, largest first.
        sizes: Vec<usize>,
    },
    /// A closed manifold that is not a sphere.
    #[error("Euler characteristic V - E + F = {euler} means genus {genus}; tsolid needs genus 0 (Euler characteristic 2)")]
    WrongGenus {
        /// V - E + F.
        euler: i64,
        /// (2 - χ) / 2.
        genus: i64,
    },
    /// The enclosed volume is zero or not finite (a flat or collapsed surface).
    #[error("the enclosed volume is {volume:e}: the surface bounds no solid")]
    ZeroVolume {
        /// The signed volume.
        volume: f64,
    },
    /// Pairs of non-adjacent triangles that intersect.
    #[error("{count} pairs of triangles intersect (first pairs: {first:?}); a self-intersecting surface bounds no well-defined solid (set mesh.self_intersections = \"warn\" to continue anyway)")]
    SelfIntersections {
        /// How many pairs found.
        count: usize,
        /// The first few triangle index pairs.
        first: Vec<(usize, usize)>,
    },
}
