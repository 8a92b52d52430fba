//! Components of the T-mesh entities (data only, no logic; architecture.md §2.2).
//!
//! Four kinds of entities, each spawned with all of its components in one batch by
//! `subdivide_octree`, in Morton order of their integer parametric keys:
//!
//! * **node** ([`node`]): [`NodeKey`], [`ParamCoord`], [`PhysCoord`], [`NodeKind`],
//!   [`BoundaryFlags`], [`HangingOn`];
//! * **element** ([`element`]): [`OctreeCell`], [`ElementNodes`], [`ElementHanging`];
//! * **face** ([`face`]): [`FaceCell`], [`FaceNodes`], [`FaceElements`], [`FaceHanging`],
//!   [`KnotInterval`], plus [`BoundaryFace`] on faces that lie on ∂\[0,1\]³;
//! * **edge** ([`edge`]): [`EdgeCell`], [`EdgeNodes`], [`KnotInterval`].
//!
//! The pillowing stages ([`pillow`]) add pillow copy nodes ([`PillowCopy`]), pillow hexes
//! ([`PillowHex`]) and, on every node, [`PillowedKind`] and one position column per stage:
//! [`PillowPos`], [`SmoothPos`], [`ControlPoint`].
//!
//! Bézier elements ([`bezier`]): [`BezierCell`], [`BezierOperator`], [`BezierGeometry`]
//! (`extract_bezier`), [`BezierQuality`] (`certify_jacobians`).
//!
//! Integer parametric coordinates are in units of 2^-[`MAX_LEVEL`] of the unit cube, so they
//! are exact for every octree level.

pub mod bezier;
pub mod edge;
pub mod element;
pub mod face;
pub mod node;
pub mod pillow;

pub use bezier::{BezierCell, BezierGeometry, BezierOperator, BezierQuality};
pub use edge::{EdgeCell, EdgeNodes, KnotInterval};
pub use element::{ElementHanging, ElementNodes, OctreeCell};
pub use face::{BoundaryFace, FaceCell, FaceElements, FaceHanging, FaceNodes};
pub use node::{BoundaryFlags, HangingOn, NodeKey, NodeKind, ParamCoord, PhysCoord};
pub use pillow::{ControlPoint, PillowCopy, PillowHex, PillowPos, PillowedKind, SmoothPos};

/// The component registry: every component type of the world, exactly once, by its name in
/// this module. State files (`crate::state`) serialize the world through this list, so adding
/// a component is one more line here; a world holding a component missing from the list
/// cannot be saved (`StateError::UnregisteredComponent`), and a test checks that every type
/// defined in `src/components/` is listed. Append only: the position is the on-disk id.
macro_rules! for_each_component {
    ($m:ident) => {
        $m! {
            NodeKey,
            ParamCoord,
            PhysCoord,
            NodeKind,
            BoundaryFlags,
            HangingOn,
            OctreeCell,
            ElementNodes,
            ElementHanging,
            FaceCell,
            FaceNodes,
            FaceElements,
            FaceHanging,
            BoundaryFace,
            EdgeCell,
            EdgeNodes,
            KnotInterval,
            PillowCopy,
            PillowHex,
            PillowedKind,
            PillowPos,
            SmoothPos,
            ControlPoint,
            BezierCell,
            BezierOperator,
            BezierGeometry,
            BezierQuality,
        }
    };
}
pub(crate) use for_each_component;

/// The finest octree level tsolid supports: integer parametric coordinates are multiples of
/// 2^-MAX_LEVEL (they fit in `u32`, and three of them in a 63-bit Morton code).
pub const MAX_LEVEL: u8 = 20;

/// The unit cube's edge length in integer parametric units (2^[`MAX_LEVEL`]).
pub const UNIT: u32 = 1 << MAX_LEVEL;
