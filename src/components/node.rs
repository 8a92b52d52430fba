//! Node components: a T-mesh control point (paper §3.2; architecture.md §2.2).

use bitflags::bitflags;
use glam::DVec3;
use hecs::Entity;
use smallvec::SmallVec;

use crate::access::{Fingerprint, Fingerprinter};
use crate::math::cube::CubeFace;

/// Exact parametric coordinates in units of 2^-[`super::MAX_LEVEL`] (each in `0..=UNIT`).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct NodeKey(pub [u32; 3]);

/// Parametric coordinates in the unit cube C = \[0,1\]³ (the global parameterisation of
/// §3.2); always equal to [`NodeKey`] · 2^-MAX_LEVEL for octree nodes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ParamCoord(pub DVec3);

/// Physical coordinates (the control point's position in model space).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhysCoord(pub DVec3);

/// The kind of a node (paper §2, Definitions 3.1–3.2). An enum component, so that later
/// stages (pillowing, `classify_nodes`) change it in place without moving the entity.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum NodeKind {
    /// Every adjacent edge has a reflection edge.
    Regular,
    /// Lies in the interior of an edge of some element (Definition 3.1).
    EdgeTJunction,
    /// Lies in the interior of a face of some element (Definition 3.2).
    FaceTJunction,
    /// Some but not all adjacent edges have reflection edges.
    PartialExtraordinary,
    /// No adjacent edge has a reflection edge.
    Extraordinary,
}

impl NodeKind {
    /// All kinds, in the order of their `tmesh.vtu` codes.
    pub const ALL: [NodeKind; 5] = [
        NodeKind::Regular,
        NodeKind::EdgeTJunction,
        NodeKind::FaceTJunction,
        NodeKind::PartialExtraordinary,
        NodeKind::Extraordinary,
    ];

    /// The `node_kind` code of `tmesh.vtu` (formats.md §5): 0 regular, 1 edge T-junction,
    /// 2 face T-junction, 3 partial extraordinary, 4 extraordinary.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// Whether the node is an EN or a PEN (its knot intervals depend on the element: the
    /// octree nodes on the 12 cube edges and the pillowed corner copies A'..H' are PENs, the
    /// 8 cube corners ENs).
    pub fn is_irregular(self) -> bool {
        matches!(
            self,
            NodeKind::PartialExtraordinary | NodeKind::Extraordinary
        )
    }
}

bitflags! {
    /// The cube faces a node lies on: none (interior), one (face), two (cube edge) or three
    /// (cube corner). Bit `i` is `CubeFace::ALL[i]`.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
    pub struct BoundaryFlags: u8 {
        /// On x = 0. // => project_boundary, pillow
        const X_MIN = 1 << 0;
        /// On x = 1. // => project_boundary, pillow
        const X_MAX = 1 << 1;
        /// On y = 0. // => project_boundary, pillow
        const Y_MIN = 1 << 2;
        /// On y = 1. // => project_boundary, pillow
        const Y_MAX = 1 << 3;
        /// On z = 0. // => project_boundary, pillow
        const Z_MIN = 1 << 4;
        /// On z = 1. // => project_boundary, pillow
        const Z_MAX = 1 << 5;
    }
}

impl BoundaryFlags {
    /// The flag of one cube face.
    pub fn of(face: CubeFace) -> BoundaryFlags {
        BoundaryFlags::from_bits_truncate(1 << face.index())
    }

    /// The flags of the integer parametric point `key`.
    pub fn of_key(key: [u32; 3]) -> BoundaryFlags {
        let mut flags = BoundaryFlags::empty();
        for (axis, &k) in key.iter().enumerate() {
            if k == 0 {
                flags |= BoundaryFlags::of(CubeFace::from_axis_side(axis, 0));
            } else if k == super::UNIT {
                flags |= BoundaryFlags::of(CubeFace::from_axis_side(axis, 1));
            }
        }
        flags
    }

    /// The cube faces named, in `CubeFace::ALL` order.
    pub fn faces(self) -> impl Iterator<Item = CubeFace> {
        CubeFace::ALL
            .into_iter()
            .filter(move |f| self.contains(BoundaryFlags::of(*f)))
    }

    /// True on a cube edge or corner (two or more faces).
    pub fn is_on_cube_edge(self) -> bool {
        self.bits().count_ones() >= 2
    }
}

/// The elements in whose edge or face interior this node lies: empty for regular nodes, the
/// one coarser element for a face T-junction, the (up to three) coarser elements around the
/// edge for an edge T-junction. Sorted by the elements' [`super::OctreeCell`] keys.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct HangingOn(pub SmallVec<[Entity; 3]>);

impl Fingerprint for NodeKey {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for ParamCoord {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for PhysCoord {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
    }
}
impl Fingerprint for NodeKind {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(u64::from(self.code()));
    }
}
impl Fingerprint for BoundaryFlags {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(u64::from(self.bits()));
    }
}
impl Fingerprint for Entity {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(self.to_bits().get());
    }
}
impl Fingerprint for HangingOn {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.as_slice().fingerprint(h);
    }
}
