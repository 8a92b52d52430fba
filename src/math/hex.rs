//! Canonical hexahedron tables shared by every T-mesh element and kernel.
//!
//! Corner order is the VTK hexahedron order of [`super::cube::CORNERS`]; edges are
//! [`super::cube::EDGES`] (VTK edge order); faces are [`FACES`] (VTK face order XMin, XMax,
//! YMin, YMax, ZMin, ZMax, each counter-clockwise seen from outside); [`CORNER_NEIGHBOURS`]
//! lists, for every corner, the three corners joined to it by an edge, ordered so that the
//! three edge vectors form a right-handed frame on the unit cube (the Verdict
//! `HexScaledJacobian` convention).

pub use super::cube::{CORNERS, EDGES};

/// The 6 faces as local corner indices, counter-clockwise seen from outside the hex, in the
/// order of [`super::cube::CubeFace::ALL`] (equal to `CubeFace::corners`).
pub const FACES: [[u8; 4]; 6] = [
    [0, 4, 7, 3],
    [1, 2, 6, 5],
    [0, 1, 5, 4],
    [3, 7, 6, 2],
    [0, 3, 2, 1],
    [4, 5, 6, 7],
];

/// For corner `c`, the three edge-neighbours `[n1, n2, n3]` such that
/// `det[p(n1) − p(c), p(n2) − p(c), p(n3) − p(c)] > 0` on the unit cube.
pub const CORNER_NEIGHBOURS: [[u8; 3]; 8] = [
    [1, 3, 4],
    [2, 0, 5],
    [3, 1, 6],
    [0, 2, 7],
    [7, 5, 0],
    [4, 6, 1],
    [5, 7, 2],
    [6, 4, 3],
];

/// The axis (0 = x, 1 = y, 2 = z) each edge of [`EDGES`] runs along.
pub const EDGE_AXIS: [usize; 12] = [0, 1, 0, 1, 0, 1, 0, 1, 2, 2, 2, 2];

/// The normal axis of each face of [`FACES`].
pub const FACE_AXIS: [usize; 6] = [0, 0, 1, 1, 2, 2];

/// Index in [`EDGES`] of the edge joining local corners `a` and `b` (either order), if any.
pub fn edge_index(a: u8, b: u8) -> Option<usize> {
    EDGES
        .iter()
        .position(|&[p, q]| (p, q) == (a, b) || (p, q) == (b, a))
}

/// Local corner index of the corner with unit-cube coordinates `ijk` ∈ {0,1}³.
pub fn corner_index(ijk: [u8; 3]) -> u8 {
    CORNERS
        .iter()
        .position(|&c| c == ijk)
        .expect("invariant: ijk is a unit-cube corner") as u8
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::cube::{corner_position, CubeFace};

    #[test]
    fn faces_match_cube_faces() {
        for f in CubeFace::ALL {
            assert_eq!(FACES[f.index()], f.corners());
            assert_eq!(FACE_AXIS[f.index()], f.axis());
        }
    }

    #[test]
    fn neighbours_are_edges_and_right_handed() {
        for c in 0..8u8 {
            let [a, b, d] = CORNER_NEIGHBOURS[c as usize];
            for n in [a, b, d] {
                assert!(edge_index(c, n).is_some(), "{c} {n}");
            }
            let p = corner_position(c);
            let det = (corner_position(a) - p)
                .dot((corner_position(b) - p).cross(corner_position(d) - p));
            assert_eq!(det, 1.0, "corner {c}");
        }
    }

    #[test]
    fn edge_axes_and_corner_index() {
        for (e, &[a, b]) in EDGES.iter().enumerate() {
            let d = corner_position(b) - corner_position(a);
            assert_eq!(d[EDGE_AXIS[e]], 1.0);
            assert_eq!(edge_index(b, a), Some(e));
        }
        for c in 0..8u8 {
            assert_eq!(corner_index(CORNERS[c as usize]), c);
        }
        assert_eq!(edge_index(0, 6), None);
    }
}
