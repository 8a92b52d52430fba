//! The parametric unit cube C = [0,1]³: corners, edges and faces in one fixed order.
//!
//! Corner order is the VTK hexahedron order (also used for every T-mesh element):
//! C0 (0,0,0), C1 (1,0,0), C2 (1,1,0), C3 (0,1,0), C4 (0,0,1), C5 (1,0,1), C6 (1,1,1),
//! C7 (0,1,1). The user's `--corners i0,..,i7` names input vertices in this order.

use glam::{DVec2, DVec3};

/// Position of cube corner `i` (VTK hexahedron order).
pub const CORNERS: [[u8; 3]; 8] = [
    [0, 0, 0],
    [1, 0, 0],
    [1, 1, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 0, 1],
    [1, 1, 1],
    [0, 1, 1],
];

/// The 12 cube edges as corner pairs, in VTK hexahedron edge order; each runs from the lower
/// corner to the higher along one axis.
pub const EDGES: [[u8; 2]; 12] = [
    [0, 1],
    [1, 2],
    [3, 2],
    [0, 3],
    [4, 5],
    [5, 6],
    [7, 6],
    [4, 7],
    [0, 4],
    [1, 5],
    [2, 6],
    [3, 7],
];

/// A face of the unit cube, named by its outward normal.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub enum CubeFace {
    /// x = 0.
    XMin,
    /// x = 1.
    XMax,
    /// y = 0.
    YMin,
    /// y = 1.
    YMax,
    /// z = 0.
    ZMin,
    /// z = 1.
    ZMax,
}

impl CubeFace {
    /// All six, in the order XMin, XMax, YMin, YMax, ZMin, ZMax (VTK hexahedron face order).
    pub const ALL: [CubeFace; 6] = [
        CubeFace::XMin,
        CubeFace::XMax,
        CubeFace::YMin,
        CubeFace::YMax,
        CubeFace::ZMin,
        CubeFace::ZMax,
    ];

    /// Index in [`CubeFace::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The axis of the normal (0 = x, 1 = y, 2 = z).
    pub fn axis(self) -> usize {
        self.index() / 2
    }

    /// The coordinate value of the face along its axis (0 or 1).
    pub fn side(self) -> u8 {
        (self.index() % 2) as u8
    }

    /// The face with this normal axis and side.
    pub fn from_axis_side(axis: usize, side: u8) -> CubeFace {
        CubeFace::ALL[axis * 2 + usize::from(side != 0)]
    }

    /// Outward unit normal.
    pub fn normal(self) -> DVec3 {
        let mut n = DVec3::ZERO;
        n[self.axis()] = if self.side() == 1 { 1.0 } else { -1.0 };
        n
    }

    /// The four corners of the face, counter-clockwise seen from outside; the face's square
    /// coordinates put them at (0,0), (1,0), (1,1), (0,1).
    pub fn corners(self) -> [u8; 4] {
        match self {
            CubeFace::XMin => [0, 4, 7, 3],
            CubeFace::XMax => [1, 2, 6, 5],
            CubeFace::YMin => [0, 1, 5, 4],
            CubeFace::YMax => [3, 7, 6, 2],
            CubeFace::ZMin => [0, 3, 2, 1],
            CubeFace::ZMax => [4, 5, 6, 7],
        }
    }

    /// The four cube edges bounding the face, in the order of its sides
    /// (corner 0→1, 1→2, 2→3, 3→0), each with `true` when the side runs along the edge's
    /// own direction.
    pub fn edges(self) -> [(u8, bool); 4] {
        let c = self.corners();
        let mut out = [(0u8, true); 4];
        for side in 0..4 {
            let (a, b) = (c[side], c[(side + 1) % 4]);
            out[side] = EDGES
                .iter()
                .enumerate()
                .find_map(|(e, &[p, q])| {
                    if (p, q) == (a, b) {
                        Some((e as u8, true))
                    } else if (p, q) == (b, a) {
                        Some((e as u8, false))
                    } else {
                        None
                    }
                })
                .unwrap_or((0, true));
        }
        out
    }

    /// The point of the cube surface at square coordinates `uv` ∈ [0,1]² of this face.
    pub fn embed(self, uv: DVec2) -> DVec3 {
        let c = self.corners().map(corner_position);
        c[0] + uv.x * (c[1] - c[0]) + uv.y * (c[3] - c[0])
    }

    /// Square coordinates of a point of the cube (inverse of [`CubeFace::embed`] on the face;
    /// the normal component is ignored).
    pub fn project(self, p: DVec3) -> DVec2 {
        let c = self.corners().map(corner_position);
        let (du, dv) = (c[1] - c[0], c[3] - c[0]);
        DVec2::new((p - c[0]).dot(du), (p - c[0]).dot(dv))
    }
}

/// Position of corner `i` as a point of [0,1]³.
pub fn corner_position(i: u8) -> DVec3 {
    let c = CORNERS[i as usize];
    DVec3::new(f64::from(c[0]), f64::from(c[1]), f64::from(c[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_are_outward_and_embed_inverts_project() {
        for face in CubeFace::ALL {
            let c = face.corners().map(corner_position);
            let n = (c[1] - c[0]).cross(c[3] - c[0]);
            assert_eq!(n, face.normal(), "{face:?}");
            for (k, uv) in [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
                .into_iter()
                .enumerate()
            {
                assert_eq!(face.embed(DVec2::from_array(uv)), c[k]);
                assert_eq!(face.project(c[k]), DVec2::from_array(uv));
            }
            for (e, _) in face.edges() {
                let [a, b] = EDGES[e as usize];
                assert!(face.corners().contains(&a) && face.corners().contains(&b));
            }
        }
    }

    #[test]
    fn each_edge_bounds_two_faces() {
        for e in 0..12u8 {
            let n = CubeFace::ALL
                .iter()
                .filter(|f| f.edges().iter().any(|&(x, _)| x == e))
                .count();
            assert_eq!(n, 2);
        }
    }
}
