//! Errors of the mapping stages.

/// Why the parametric mapping (§3.1) failed. Variants carry the offending numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MappingError {
    /// A corner override names a vertex that does not exist.
    #[error("corner override C{corner} = vertex {vertex} is out of range: the mesh has {n_vertices} vertices")]
    CornerOutOfRange {
        /// Cube corner (0..8).
        corner: usize,
        /// The vertex index given.
        vertex: u32,
        /// Number of input vertices.
        n_vertices: usize,
    },
    /// Two cube corners were given the same vertex.
    #[error("corner override gives vertex {vertex} to both C{first} and C{second}")]
    RepeatedCorner {
        /// The vertex index.
        vertex: u32,
        /// First corner using it.
        first: usize,
        /// Second corner using it.
        second: usize,
    },
    /// The mesh has fewer than 8 vertices, or automatic selection found fewer than 8 distinct.
    #[error("cannot select 8 distinct corner vertices from {n_vertices} vertices")]
    TooFewVertices {
        /// Number of input vertices.
        n_vertices: usize,
    },
    /// No non-crossing route for a cube edge even after local refinement: the corners are not
    /// realisable as a cube net on this surface within the refinement budget.
    #[error("no non-crossing curve for cube edge {edge} (C{from}-C{to}) after {rounds} refinement rounds ({vertices} working vertices): corners not realisable as a cube net")]
    CurveBlocked {
        /// Cube edge (0..12, `math::cube::EDGES` order).
        edge: usize,
        /// Start corner.
        from: usize,
        /// End corner.
        to: usize,
        /// Refinement rounds spent.
        rounds: u32,
        /// Working-mesh vertices at the end.
        vertices: usize,
    },
    /// The curves do not cut the surface into six disks bounded in cube-face order.
    #[error("patch topology is wrong: {regions} regions; region {region}: Euler characteristic {euler} (want 1), {boundary_edges} boundary edges of which {foreign_edges} not on its 4 curves ({reason})")]
    BadPatchTopology {
        /// Number of regions the curves cut the surface into.
        regions: usize,
        /// The first offending region.
        region: usize,
        /// Its V - E + F.
        euler: i64,
        /// Its boundary edges.
        boundary_edges: usize,
        /// Boundary edges not on its 4 curves.
        foreign_edges: usize,
        /// What is wrong in words.
        reason: &'static str,
    },
    /// A sparse factorisation failed (matrix not SPD or singular).
    #[error(
        "sparse {solver} factorisation of patch {face} ({unknowns} unknowns) failed: {reason}"
    )]
    SolveFailed {
        /// Patch (cube face index).
        face: usize,
        /// `cholesky` or `lu`.
        solver: &'static str,
        /// Number of unknowns.
        unknowns: usize,
        /// faer's message.
        reason: String,
    },
    /// Flipped or degenerate triangles remain after the mean-value fallback. Mean-value
    /// weights are positive and the square is convex, so in exact arithmetic the map does
    /// not fold (Floater 2003); it does where it compresses the patch to the 2⁻⁵² grid of
    /// the stored cube coordinates, around a long thin part of the surface between the
    /// patch's corners (sword with the four tips of its cross as corners: 1018 triangles,
    /// 172 of zero area, shortest mapped edge 2.2e-16).
    #[error(
        "patch {face}: {flipped} triangles are flipped or degenerate in its map onto the \
         square ({with_cot} with cotangent weights); {}",
        compression_advice(*shortest_edge)
    )]
    FlippedTriangles {
        /// Patch (cube face index).
        face: usize,
        /// Flipped after the fallback.
        flipped: usize,
        /// Flipped with cotangent weights.
        with_cot: usize,
        /// The shortest non-zero mapped edge of the patch (square units).
        shortest_edge: f64,
    },
    /// The mapped triangles of a patch do not tile its square (total area not 1).
    #[error("patch {face}: mapped area {area} differs from 1 by more than 1e-12")]
    AreaMismatch {
        /// Patch (cube face index).
        face: usize,
        /// Total mapped area.
        area: f64,
    },
    /// A solve produced non-finite coordinates.
    #[error("patch {face}: {count} non-finite mapped coordinates")]
    NonFinite {
        /// Patch (cube face index).
        face: usize,
        /// How many.
        count: usize,
    },
}

/// What [`MappingError::FlippedTriangles`] says about its patch's compression.
fn compression_advice(shortest_edge: f64) -> String {
    let cause = if shortest_edge < 1e-12 {
        ", so the map compresses part of the patch to the resolution of the cube coordinates \
         (2^-52; a long thin part of the surface between its corners)"
    } else {
        ""
    };
    format!(
        "its shortest mapped edge is {shortest_edge:.1e}{cause}. Other cube corners (--corners) \
         give another map"
    )
}
