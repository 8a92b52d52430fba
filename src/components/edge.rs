//! Edge components: an elementary segment between two consecutive nodes of the T-mesh.

use hecs::Entity;

use crate::access::{Fingerprint, Fingerprinter};

/// Geometry of an edge: direction `axis`, integer minimum end and integer length, both in
/// units of 2^-[`super::MAX_LEVEL`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EdgeCell {
    /// Direction (0 = x).
    pub axis: u8,
    /// Lower end in units of 2^-MAX_LEVEL.
    pub origin: [u32; 3],
    /// Length in units of 2^-MAX_LEVEL.
    pub length: u32,
}

/// The two end nodes, lower end first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EdgeNodes(pub [Entity; 2]);

/// Knot interval: the parametric length of an edge, or the parametric edge length of a face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnotInterval(pub f64);

impl Fingerprint for EdgeCell {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(u64::from(self.axis));
        self.origin.fingerprint(h);
        h.u64(u64::from(self.length));
    }
}
impl Fingerprint for EdgeNodes {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for KnotInterval {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
