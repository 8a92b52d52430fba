//! Components of the pillowed T-mesh (paper §3.3), written by `pillow`, `smooth` and
//! `optimize_quality`.
//!
//! The octree's own components stay untouched (its stages would otherwise go stale): the
//! pillow layer adds new entities and per-node position components, one per stage, so every
//! stage reads its predecessor's column and writes its own.

use glam::DVec3;
use hecs::Entity;

use super::NodeKind;
use crate::access::{Fingerprint, Fingerprinter};

/// On a pillow copy node: the octree boundary node it copies. The copy lies on the input
/// surface at the original's parametric point; the original moves inward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PillowCopy(pub Entity);

/// A pillow hex: its 8 corner nodes in VTK order (bottom = the octree boundary face, its
/// corners in the face's [`crate::math::cube::CubeFace::corners`] order seen from the
/// element, top = their copies) and the boundary face entity it was built on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PillowHex {
    /// Corner nodes (VTK order).
    pub nodes: [Entity; 8],
    /// The octree boundary face.
    pub face: Entity,
}

/// Node kind in the pillowed T-mesh (paper §3.3): the 8 old cube corners are extraordinary,
/// the old nodes inside the 12 cube edges partial extraordinary, the 8 corner copies A'..H'
/// boundary partial extraordinary; other nodes keep their octree kind (copies of T-junctions
/// are T-junctions of the pillow layer).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PillowedKind(pub NodeKind);

/// Node position after pillowing (copies on the surface, old boundary nodes moved inward).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PillowPos(pub DVec3);

/// Node position after smoothing.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SmoothPos(pub DVec3);

/// Node position after worst-Jacobian optimisation: the T-spline control point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControlPoint(pub DVec3);

impl Fingerprint for PillowCopy {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for PillowHex {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.nodes.fingerprint(h);
        self.face.fingerprint(h);
    }
}
impl Fingerprint for PillowedKind {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for PillowPos {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for SmoothPos {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for ControlPoint {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
