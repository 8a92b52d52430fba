//! Face components: an elementary quadrilateral of the T-mesh.
//!
//! A face is the common square of two face-adjacent elements (the smaller of their two faces)
//! or a leaf face on ∂\[0,1\]³; a coarse element face next to four finer elements is therefore
//! four faces. Faces never overlap.

use hecs::Entity;

use crate::access::{Fingerprint, Fingerprinter};
use crate::math::cube::CubeFace;

/// Geometry of a face: normal `axis` (0 = x), `level` (edge length 2^-level) and the integer
/// minimum corner in units of 2^-[`super::MAX_LEVEL`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FaceCell {
    /// Normal axis.
    pub axis: u8,
    /// Octree level of the square.
    pub level: u8,
    /// Minimum corner in units of 2^-MAX_LEVEL.
    pub origin: [u32; 3],
}

/// The four corner nodes, counter-clockwise seen from the +axis side: with in-plane axes
/// `u = (axis+1) % 3`, `v = (axis+2) % 3` the corners are (u,v) = (0,0), (1,0), (1,1), (0,1).
/// On `XMin`/`YMin`/`ZMin` boundary faces this is clockwise seen from outside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaceNodes(pub [Entity; 4]);

/// The element on the low side (smaller coordinate along the axis) and on the high side;
/// `None` outside the cube.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaceElements(pub [Option<Entity>; 2]);

/// The edge T-junction at the midpoint of each side (side k runs from corner k to k+1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaceHanging(pub [Option<Entity>; 4]);

/// The cube face a boundary face lies on (only boundary faces have this component).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BoundaryFace(pub CubeFace);

impl Fingerprint for FaceCell {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(u64::from(self.axis));
        h.u64(u64::from(self.level));
        self.origin.fingerprint(h);
    }
}
impl Fingerprint for FaceNodes {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for FaceElements {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for FaceHanging {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for BoundaryFace {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(self.0.index() as u64);
    }
}
