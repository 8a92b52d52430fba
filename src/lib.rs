//! # tsolid
//!
//! Solid rational tricubic T-splines with Bézier extraction from closed genus-zero triangle
//! meshes, after Zhang, Wang and Hughes, "Solid T-spline Construction from Boundary
//! Representations for Genus-Zero Geometry" (ICES 11-40, 2011).
//!
//! The crate is a small data-oriented engine: T-mesh nodes, elements, faces and edges are
//! [`hecs`] entities, every algorithm step of the paper is a *stage* (a plain function plus a
//! constant [`StageDesc`]) in `systems/`, and the [`Engine`] runs them in paper order, keeps
//! revision counters so that [`Engine::run_stale`] re-runs exactly what a change invalidated,
//! and times every stage in a [`Profile`].
//!
//! ```
//! use tsolid::{Config, Engine, InputMesh, StageId};
//! // An octahedron: the smallest closed genus-zero mesh with a positive volume.
//! let positions = vec![
//!     [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
//!     [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0],
//! ];
//! let triangles = vec![
//!     [0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
//!     [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5],
//! ];
//! let (mesh, _report) = InputMesh::from_raw(tsolid::io::RawMesh::new(positions, triangles))?;
//! let mut engine = Engine::new(mesh, Config::paper_defaults())?;
//! engine.run_until(StageId::ScreenMesh)?;
//! assert_eq!(engine.profile().stats(StageId::ScreenMesh).runs, 1);
//! # Ok::<(), tsolid::Error>(())
//! ```
#![warn(missing_docs)]

#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

pub mod access;
pub mod bezier;
pub mod components;
pub mod config;
pub mod engine;
pub mod error;
pub mod io;
pub mod mapping;
pub mod math;
pub mod mesh;
pub mod octree;
pub mod par;
pub mod profile;
pub mod progress;
pub mod quality;
pub mod report;
pub mod resources;
pub mod stage;
pub mod state;
pub mod table1;
pub mod tspline;

/// The pipeline stages, one file each (pulled in from the top-level `systems/` folder, the way
/// rapier includes its pipeline modules).
#[path = "../systems/mod.rs"]
pub mod systems;

pub use access::{Data, Revisions};
pub use config::{Config, ConfigError};
pub use engine::Engine;
pub use error::{Error, StageError};
pub use hecs;
pub use mesh::{InputDefect, InputMesh, MeshReport};
pub use profile::{Phase, PhaseClock, Profile, StageStats};
pub use progress::{NoProgress, Progress};
pub use resources::Resources;
pub use stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};
pub use state::StateError;
