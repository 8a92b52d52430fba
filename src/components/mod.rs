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
//! Integer parametric coordinates are in units of 2^-[`MAX_LEVEL`] of the unit cube, so they
//! are exact for every octree level.

pub mod edge;
pub mod element;
pub mod face;
pub mod node;

pub use edge::{EdgeCell, EdgeNodes, KnotInterval};
pub use element::{ElementHanging, ElementNodes, OctreeCell};
pub use face::{BoundaryFace, FaceCell, FaceElements, FaceHanging, FaceNodes};
pub use node::{BoundaryFlags, HangingOn, NodeKey, NodeKind, ParamCoord, PhysCoord};

/// The finest octree level tsolid supports: integer parametric coordinates are multiples of
/// 2^-MAX_LEVEL (they fit in `u32`, and three of them in a 63-bit Morton code).
pub const MAX_LEVEL: u8 = 20;

/// The unit cube's edge length in integer parametric units (2^[`MAX_LEVEL`]).
pub const UNIT: u32 = 1 << MAX_LEVEL;
