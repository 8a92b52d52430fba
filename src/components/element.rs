//! Element components: an octree leaf (a T-mesh hexahedron).

use hecs::Entity;

use crate::access::{Fingerprint, Fingerprinter};

/// The octree cell of an element: `level` (edge length 2^-level) and the integer origin
/// (minimum corner) in units of 2^-[`super::MAX_LEVEL`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct OctreeCell {
    /// Octree level (0 = the unit cube).
    pub level: u8,
    /// Minimum corner in units of 2^-MAX_LEVEL.
    pub origin: [u32; 3],
}

/// The eight corner nodes in the VTK hexahedron order of `math::cube::CORNERS`:
/// corner `i` sits at `origin + CORNERS[i] · size`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ElementNodes(pub [Entity; 8]);

/// The hanging nodes (T-junctions) of an element: the node at the midpoint of each of its 12
/// edges (in `math::cube::EDGES` order) and at the centre of each of its 6 faces (in
/// `CubeFace::ALL` order), where a finer neighbour put one. Strong balance allows at most one
/// per edge and one per face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ElementHanging {
    /// Edge T-junction per element edge.
    pub edges: [Option<Entity>; 12],
    /// Face T-junction per element face.
    pub faces: [Option<Entity>; 6],
}

impl Fingerprint for OctreeCell {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(u64::from(self.level));
        self.origin.fingerprint(h);
    }
}
impl Fingerprint for ElementNodes {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for ElementHanging {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.edges.fingerprint(h);
        self.faces.fingerprint(h);
    }
}
