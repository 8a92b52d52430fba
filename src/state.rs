//! Resumable engine state: save after a run, load later and re-run from any stage.
//!
//! A state file is a fixed 40-byte header followed by the payload (all integers
//! little-endian):
//!
//! | bytes  | field                                                        |
//! |--------|--------------------------------------------------------------|
//! | 0..8   | magic `TSOLIDST`                                             |
//! | 8..12  | format version `u32` ([`FORMAT_VERSION`])                    |
//! | 12..24 | crate version that wrote it: major, minor, patch (`u32` each) |
//! | 24..32 | payload length in bytes (`u64`)                               |
//! | 32..40 | FNV-1a 64 checksum of bytes 0..32 and the payload (`u64`)     |
//! | 40..   | payload                                                      |
//!
//! The payload is, in the compact binary serde encoding of [`codec`]: the config, the
//! revision counters (so [`Engine::run_stale`] after a load re-runs exactly what it would
//! have re-run before the save), the per-stage diagnostics, the embedder's input info, the
//! resources, and the hecs world (hecs `column-serialize`, entity ids preserved, one column
//! per component type of the registry `components::for_each_component!`). The profile,
//! thread pool and progress receiver are not saved: a loaded engine starts with a fresh
//! profile, so the profile of a re-run shows exactly the stages that re-ran.
//!
//! Loading checks, in order: magic, format version, header and payload length, checksum,
//! then decodes; every failure is a named [`StateError`], never a panic. No number read from
//! the file is trusted with an allocation: [`codec`] checks every length against the bytes
//! that remain, and [`world`] reads the hecs world itself (hecs's own reader reserves memory
//! for the stored entity count and entity indices before checking them). A config that
//! decodes but fails [`Config::validate`] is [`StateError::Malformed`] in part `config`.
//! Last, [`validate`] checks the decoded resources and the world against each other (a
//! payload edited and resealed with a recomputed checksum decodes, but may name entities that
//! do not exist or indices past an array): every inconsistency a later stage would trust is
//! [`StateError::Inconsistent`], naming the resource, field, element and numbers.

pub mod codec;
pub mod validate;
pub mod world;

use std::any::TypeId;
use std::io::{Read, Write};
use std::sync::Arc;

use hecs::serialize::column::{self, try_serialize, try_serialize_id, SerializeContext};
use hecs::{Archetype, ColumnBatchType, World};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Serialize};

use crate::access::{Data, Fingerprinter, Revisions};
use crate::config::Config;
use crate::engine::Engine;
use crate::error::Error;
use crate::mesh::InputMesh;
use crate::profile::Profile;
use crate::progress::NoProgress;
use crate::quality::SmoothReport;
use crate::report::InputInfo;
use crate::resources::{BezierReport, QualityMesh, QualityStats, SplineFit, TSplineModel};
use crate::resources::{
    Corners, CubeEdgePaths, CubeSurfaceMap, OctreeIndex, OctreeReport, PatchMap, Patches,
    Resources, SurfaceStats,
};
use crate::stage::{Diagnostic, StageId};
use crate::tspline::ExtractionStats;
use codec::CodecError;

/// The first 8 bytes of every state file.
pub const MAGIC: [u8; 8] = *b"TSOLIDST";
/// The payload layout version this build reads and writes.
pub const FORMAT_VERSION: u32 = 18;
/// Header size in bytes.
pub const HEADER_LEN: usize = 40;

/// Why a state file cannot be written or read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    /// The file does not start with `TSOLIDST`.
    #[error("not a tsolid state file: magic bytes {found:02x?}, expected \"TSOLIDST\"")]
    BadMagic {
        /// The first (up to 8) bytes found.
        found: Vec<u8>,
    },
    /// The file was written in another format version.
    #[error("state file format version {found} is not supported (this tsolid {crate_version} reads version {supported}; the file was written by tsolid {writer})")]
    UnsupportedVersion {
        /// The version in the file.
        found: u32,
        /// The version this build reads.
        supported: u32,
        /// The crate version that wrote the file.
        writer: String,
        /// This crate's version.
        crate_version: &'static str,
    },
    /// Fewer bytes than the header and payload length announce.
    #[error("state file truncated: expected {expected} bytes, found {actual}")]
    Truncated {
        /// Bytes the header announces (or the header length).
        expected: u64,
        /// Bytes present.
        actual: u64,
    },
    /// More bytes than the payload length announces.
    #[error("state file has trailing data: expected {expected} bytes, found {actual}")]
    TrailingBytes {
        /// Bytes the header announces.
        expected: u64,
        /// Bytes present.
        actual: u64,
    },
    /// The payload does not match the checksum in the header.
    #[error("state file corrupted: payload checksum {actual:#018x}, header says {expected:#018x}")]
    ChecksumMismatch {
        /// The checksum in the header.
        expected: u64,
        /// The checksum of the payload read.
        actual: u64,
    },
    /// The payload passed the checksum but does not decode.
    #[error("state file payload malformed in {part} at byte {offset}: {message}")]
    Malformed {
        /// Which part of the payload (`config`, `world`, …).
        part: &'static str,
        /// Byte offset into the payload.
        offset: u64,
        /// What the decoder said.
        message: String,
    },
    /// The payload decoded, but a resource contradicts itself, another resource or the world
    /// (an index out of range, an entity that does not exist, a non-finite number, a derived
    /// array that is not the one of the data it is derived from): a crafted file.
    #[error("state file resource {resource} is inconsistent at {field}[{index}]: {message}")]
    Inconsistent {
        /// The resource (`input_mesh`, `octree_index`, …, or `world`).
        resource: &'static str,
        /// The field (or component type, for the world).
        field: &'static str,
        /// The element of the field (for the world: the entity index).
        index: u64,
        /// The offending numbers.
        message: String,
    },
    /// The world holds a component type missing from the component registry.
    #[error("cannot save: an archetype of {entities} entities has {components} component types but only {registered} are in the registry (add the new component to components::for_each_component!)")]
    UnregisteredComponent {
        /// Entities of the archetype.
        entities: u32,
        /// Component types of the archetype.
        components: usize,
        /// Of which registered.
        registered: usize,
    },
    /// The surface map is an embedder's own map, not the `PatchMap` of `map_patches`.
    #[error("cannot save: the surface map {map} is not the PatchMap written by map_patches (embedder-supplied maps cannot be serialized)")]
    UnsavableSurfaceMap {
        /// The map's `Debug` type name (first word).
        map: String,
    },
    /// Writing or reading the file failed.
    #[error("state file I/O failed: {0}")]
    Io(String),
}

impl StateError {
    /// Whether the file is at fault (CLI exit code 1) rather than the engine (exit code 3).
    pub fn is_bad_file(&self) -> bool {
        !matches!(
            self,
            StateError::UnregisteredComponent { .. } | StateError::UnsavableSurfaceMap { .. }
        )
    }
}

impl From<StateError> for Error {
    fn from(e: StateError) -> Self {
        Error::State(e)
    }
}

macro_rules! define_registry {
    ($($name:ident),* $(,)?) => {
        /// On-disk id of a component type: its position in the registry.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
        enum ComponentId {
            $($name),*
        }

        /// Names of every registered component type, in registry order.
        pub const REGISTERED_COMPONENTS: &[&str] = &[$(stringify!($name)),*];

        fn registered_type_ids() -> Vec<TypeId> {
            vec![$(TypeId::of::<crate::components::$name>()),*]
        }

        impl SerializeContext for Registry {
            fn component_count(&self, archetype: &Archetype) -> usize {
                let mut n = 0;
                $(n += usize::from(archetype.has::<crate::components::$name>());)*
                n
            }

            fn serialize_component_ids<S: SerializeTuple>(
                &mut self,
                archetype: &Archetype,
                mut out: S,
            ) -> Result<S::Ok, S::Error> {
                $(try_serialize_id::<crate::components::$name, _, _>(
                    archetype,
                    &ComponentId::$name,
                    &mut out,
                )?;)*
                out.end()
            }

            fn serialize_components<S: SerializeTuple>(
                &mut self,
                archetype: &Archetype,
                mut out: S,
            ) -> Result<S::Ok, S::Error> {
                $(try_serialize::<crate::components::$name, _>(archetype, &mut out)?;)*
                out.end()
            }
        }

        /// Adds component `id`'s type to an archetype being read.
        fn add_component(id: ComponentId, ty: &mut ColumnBatchType) {
            match id {
                $(ComponentId::$name => {
                    ty.add::<crate::components::$name>();
                })*
            }
        }

        /// Reads the column of `n` components `id`.
        fn decode_column(
            id: ComponentId,
            d: &mut codec::Decoder<'_>,
            n: u32,
        ) -> Result<world::Fill, CodecError> {
            match id {
                $(ComponentId::$name => world::decode_column::<crate::components::$name>(d, n),)*
            }
        }
    };
}

/// The hecs serialization context over the component registry (reading is [`world`]'s).
struct Registry;

crate::components::for_each_component!(define_registry);

/// Checks that every component type of every non-empty archetype is registered.
pub fn check_registered(world: &World) -> Result<(), StateError> {
    let registered = registered_type_ids();
    for archetype in world.archetypes().filter(|a| !a.is_empty()) {
        let components = archetype.component_types().len();
        let known = archetype
            .component_types()
            .filter(|t| registered.contains(t))
            .count();
        if known != components {
            return Err(StateError::UnregisteredComponent {
                entities: archetype.len(),
                components,
                registered: known,
            });
        }
    }
    Ok(())
}

struct WorldRef<'a>(&'a World);

impl Serialize for WorldRef<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        column::serialize(self.0, &mut Registry, s)
    }
}

/// Which surface map the resources hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
enum SurfaceMapKind {
    /// None yet.
    Absent,
    /// The same `Arc` as `patch_map`.
    PatchMap,
}

/// The resources as written (borrowed). The field list mirrors [`Resources`]; `save` and
/// `load` destructure `Resources` exhaustively, so a new resource field fails to compile until
/// it is added here and in [`ResourcesOwned`].
#[derive(Serialize)]
struct ResourcesRef<'a> {
    input_mesh: &'a InputMesh,
    surface_stats: &'a Option<SurfaceStats>,
    surface_map: SurfaceMapKind,
    corners: &'a Option<Corners>,
    cube_edge_paths: &'a Option<CubeEdgePaths>,
    patches: &'a Option<Patches>,
    patch_map: Option<&'a PatchMap>,
    octree_index: &'a Option<OctreeIndex>,
    octree_report: &'a Option<OctreeReport>,
    quality_mesh: &'a Option<QualityMesh>,
    smooth_report: &'a Option<SmoothReport>,
    quality_report: &'a Option<QualityStats>,
    tspline: &'a Option<TSplineModel>,
    extraction_stats: &'a Option<ExtractionStats>,
    spline_fit: &'a Option<SplineFit>,
    bezier_report: &'a Option<BezierReport>,
}

/// The resources as read.
#[derive(Deserialize)]
struct ResourcesOwned {
    input_mesh: InputMesh,
    surface_stats: Option<SurfaceStats>,
    surface_map: SurfaceMapKind,
    corners: Option<Corners>,
    cube_edge_paths: Option<CubeEdgePaths>,
    patches: Option<Patches>,
    patch_map: Option<PatchMap>,
    octree_index: Option<OctreeIndex>,
    octree_report: Option<OctreeReport>,
    quality_mesh: Option<QualityMesh>,
    smooth_report: Option<SmoothReport>,
    quality_report: Option<QualityStats>,
    tspline: Option<TSplineModel>,
    extraction_stats: Option<ExtractionStats>,
    spline_fit: Option<SplineFit>,
    bezier_report: Option<BezierReport>,
}

fn resources_ref(res: &Resources) -> Result<ResourcesRef<'_>, StateError> {
    let Resources {
        input_mesh,
        surface_stats,
        surface_map,
        corners,
        cube_edge_paths,
        patches,
        patch_map,
        octree_index,
        octree_report,
        quality_mesh,
        smooth_report,
        quality_report,
        tspline,
        extraction_stats,
        spline_fit,
        bezier_report,
    } = res;
    let surface_map = match (surface_map, patch_map) {
        (None, _) => SurfaceMapKind::Absent,
        (Some(map), Some(patch)) if same_map(map, patch) => SurfaceMapKind::PatchMap,
        (Some(map), _) => {
            let name = format!("{map:?}");
            let name = name
                .split(|c: char| !c.is_alphanumeric() && c != '_')
                .next()
                .unwrap_or("")
                .to_string();
            return Err(StateError::UnsavableSurfaceMap { map: name });
        }
    };
    Ok(ResourcesRef {
        input_mesh,
        surface_stats,
        surface_map,
        corners,
        cube_edge_paths,
        patches,
        patch_map: patch_map.as_deref(),
        octree_index,
        octree_report,
        quality_mesh,
        smooth_report,
        quality_report,
        tspline,
        extraction_stats,
        spline_fit,
        bezier_report,
    })
}

fn same_map(map: &Arc<dyn CubeSurfaceMap>, patch: &Arc<PatchMap>) -> bool {
    std::ptr::eq(
        Arc::as_ptr(map) as *const u8,
        Arc::as_ptr(patch) as *const u8,
    )
}

fn resources_from(owned: ResourcesOwned) -> Result<Resources, StateError> {
    let ResourcesOwned {
        input_mesh,
        surface_stats,
        surface_map,
        corners,
        cube_edge_paths,
        patches,
        patch_map,
        octree_index,
        octree_report,
        mut quality_mesh,
        smooth_report,
        quality_report,
        tspline,
        extraction_stats,
        spline_fit,
        bezier_report,
    } = owned;
    if let Some(qm) = quality_mesh.as_mut() {
        qm.rebuild_topology().map_err(|e| StateError::Malformed {
            part: "resources",
            offset: 0,
            message: format!("quality mesh: {e}"),
        })?;
    }
    let patch_map = patch_map.map(Arc::new);
    let surface_map: Option<Arc<dyn CubeSurfaceMap>> = match (surface_map, &patch_map) {
        (SurfaceMapKind::Absent, _) => None,
        (SurfaceMapKind::PatchMap, Some(map)) => Some(Arc::clone(map) as Arc<dyn CubeSurfaceMap>),
        (SurfaceMapKind::PatchMap, None) => {
            return Err(StateError::Malformed {
                part: "resources",
                offset: 0,
                message: "the surface map is the patch map, but no patch map is stored".into(),
            })
        }
    };
    Ok(Resources {
        input_mesh,
        surface_stats,
        surface_map,
        corners,
        cube_edge_paths,
        patches,
        patch_map,
        octree_index,
        octree_report,
        quality_mesh,
        smooth_report,
        quality_report,
        tspline,
        extraction_stats,
        spline_fit,
        bezier_report,
    })
}

/// The payload's parts in order, each decoded on its own so that errors name the part
/// ([`StateError::Malformed`]'s `part`).
pub const PARTS: [&str; 6] = [
    "config",
    "revisions",
    "diagnostics",
    "input_info",
    "resources",
    "world",
];

fn encode<T: Serialize + ?Sized>(out: &mut Vec<u8>, value: &T) -> Result<(), StateError> {
    codec::encode_with(out, |enc| value.serialize(enc))
        .map_err(|e| StateError::Io(format!("cannot encode the state: {}", e.message)))
}

/// The payload of `engine` (everything after the header).
pub fn payload(engine: &Engine) -> Result<Vec<u8>, StateError> {
    check_registered(&engine.world)?;
    let resources = resources_ref(&engine.res)?;
    let mut out = Vec::new();
    encode(&mut out, &engine.config)?;
    encode(&mut out, &engine.revisions)?;
    encode(&mut out, &engine.diagnostics)?;
    encode(&mut out, &engine.input_info)?;
    encode(&mut out, &resources)?;
    encode(&mut out, &WorldRef(&engine.world))?;
    Ok(out)
}

/// The payload of `engine` (the bytes of [`payload`]) and every number in it: offset into
/// the payload, kind, and the path of struct and field names from the part (one of
/// [`PARTS`]), e.g. `resources.ResourcesRef.octree_index.OctreeIndex.node_keys`. For
/// structural mutation of state files (the crafted-state tests) and for locating a byte.
pub fn payload_scalars(engine: &Engine) -> Result<(Vec<u8>, Vec<codec::Scalar>), StateError> {
    check_registered(&engine.world)?;
    let resources = resources_ref(&engine.res)?;
    let mut out = Vec::new();
    let err = |e: CodecError| StateError::Io(format!("cannot encode the state: {}", e.message));
    let mut scalars = codec::encode_traced(&mut out, PARTS[0], &engine.config).map_err(err)?;
    scalars.extend(codec::encode_traced(&mut out, PARTS[1], &engine.revisions).map_err(err)?);
    scalars.extend(codec::encode_traced(&mut out, PARTS[2], &engine.diagnostics).map_err(err)?);
    scalars.extend(codec::encode_traced(&mut out, PARTS[3], &engine.input_info).map_err(err)?);
    scalars.extend(codec::encode_traced(&mut out, PARTS[4], &resources).map_err(err)?);
    scalars
        .extend(codec::encode_traced(&mut out, PARTS[5], &WorldRef(&engine.world)).map_err(err)?);
    Ok((out, scalars))
}

/// FNV-1a 64 of the first 32 header bytes followed by the payload (so a flipped crate
/// version is caught too).
pub fn checksum(header: &[u8], payload: &[u8]) -> u64 {
    let mut h = Fingerprinter::new();
    h.bytes(&header[..header.len().min(32)]);
    h.bytes(payload);
    h.finish()
}

fn crate_version() -> [u32; 3] {
    [
        env!("CARGO_PKG_VERSION_MAJOR"),
        env!("CARGO_PKG_VERSION_MINOR"),
        env!("CARGO_PKG_VERSION_PATCH"),
    ]
    .map(|v| v.parse().unwrap_or(0))
}

/// The complete state file of `engine`: header and payload.
pub fn to_bytes(engine: &Engine) -> Result<Vec<u8>, StateError> {
    let payload = payload(engine)?;
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    for v in crate_version() {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    let sum = checksum(&out, &payload);
    out.extend_from_slice(&sum.to_le_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&bytes[at..at + 4]);
    u32::from_le_bytes(b)
}

fn u64_at(bytes: &[u8], at: usize) -> u64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&bytes[at..at + 8]);
    u64::from_le_bytes(b)
}

/// Checks the header of a complete state file and returns its payload.
pub fn check_header(bytes: &[u8]) -> Result<&[u8], StateError> {
    let n = bytes.len() as u64;
    let magic_len = bytes.len().min(MAGIC.len());
    if bytes[..magic_len] != MAGIC[..magic_len] {
        return Err(StateError::BadMagic {
            found: bytes[..magic_len].to_vec(),
        });
    }
    if bytes.len() < 12 {
        return Err(StateError::Truncated {
            expected: HEADER_LEN as u64,
            actual: n,
        });
    }
    let found = u32_at(bytes, 8);
    if found != FORMAT_VERSION {
        let writer = if bytes.len() >= 24 {
            let [a, b, c] = [12, 16, 20].map(|at| u32_at(bytes, at));
            format!("{a}.{b}.{c}")
        } else {
            "unknown".to_string()
        };
        return Err(StateError::UnsupportedVersion {
            found,
            supported: FORMAT_VERSION,
            writer,
            crate_version: env!("CARGO_PKG_VERSION"),
        });
    }
    if bytes.len() < HEADER_LEN {
        return Err(StateError::Truncated {
            expected: HEADER_LEN as u64,
            actual: n,
        });
    }
    let payload_len = u64_at(bytes, 24);
    let expected = (HEADER_LEN as u64).saturating_add(payload_len);
    if n < expected {
        return Err(StateError::Truncated {
            expected,
            actual: n,
        });
    }
    if n > expected {
        return Err(StateError::TrailingBytes {
            expected,
            actual: n,
        });
    }
    let payload = &bytes[HEADER_LEN..];
    let expected_sum = u64_at(bytes, 32);
    let actual_sum = checksum(&bytes[..32], payload);
    if expected_sum != actual_sum {
        return Err(StateError::ChecksumMismatch {
            expected: expected_sum,
            actual: actual_sum,
        });
    }
    Ok(payload)
}

fn malformed(part: &'static str, e: CodecError) -> StateError {
    StateError::Malformed {
        part,
        offset: e.offset as u64,
        message: e.message,
    }
}

fn decode<'de, T: Deserialize<'de>>(
    payload: &'de [u8],
    pos: &mut usize,
    part: &'static str,
) -> Result<T, StateError> {
    codec::decode_seed(payload, pos, std::marker::PhantomData::<T>).map_err(|e| malformed(part, e))
}

/// An engine from a complete state file (header and payload).
pub fn from_bytes(bytes: &[u8]) -> Result<Engine, Error> {
    let payload = check_header(bytes)?;
    let mut pos = 0;
    let config: Config = decode(payload, &mut pos, PARTS[0])?;
    let revisions: Revisions = decode(payload, &mut pos, PARTS[1])?;
    let diagnostics: Vec<(StageId, Diagnostic)> = decode(payload, &mut pos, PARTS[2])?;
    let input_info: Option<InputInfo> = decode(payload, &mut pos, PARTS[3])?;
    let resources: ResourcesOwned = decode(payload, &mut pos, PARTS[4])?;
    let world = codec::decode_with(payload, &mut pos, |d| world::decode(d, payload.len()))
        .map_err(|e| malformed(PARTS[5], e))?;
    if pos != payload.len() {
        return Err(StateError::Malformed {
            part: "world",
            offset: pos as u64,
            message: format!("{} bytes after the world", payload.len() - pos),
        }
        .into());
    }
    let shape_ok = revisions.written_at.len() == Data::COUNT
        && revisions.ran_at.len() == StageId::ALL.len()
        && revisions.config_dirty.len() == StageId::ALL.len();
    if !shape_ok {
        return Err(StateError::Malformed {
            part: "revisions",
            offset: 0,
            message: format!(
                "counters for {} data bits and {} stages, expected {} and {}",
                revisions.written_at.len(),
                revisions.ran_at.len(),
                Data::COUNT,
                StageId::ALL.len()
            ),
        }
        .into());
    }
    config.validate().map_err(|e| StateError::Malformed {
        part: "config",
        offset: 0,
        message: e.to_string(),
    })?;
    let res = resources_from(resources)?;
    validate::check(&res, &world)?;
    Ok(Engine {
        world,
        res,
        config,
        revisions,
        profile: Profile::default(),
        pool: None,
        diagnostics,
        progress: Arc::new(NoProgress),
        input_info,
    })
}

impl Engine {
    /// Writes the engine's state (see [`crate::state`] for the format) to `w`.
    ///
    /// Fails with [`StateError::UnsavableSurfaceMap`] when the surface map is an embedder's
    /// own map, and [`StateError::UnregisteredComponent`] when the world holds a component
    /// type missing from the component registry.
    pub fn save_state(&self, mut w: impl Write) -> Result<(), Error> {
        let bytes = to_bytes(self)?;
        w.write_all(&bytes)
            .and_then(|()| w.flush())
            .map_err(|e| StateError::Io(e.to_string()).into())
    }

    /// An engine from a state written by [`Engine::save_state`]: same world (entity ids
    /// included), resources, config, revisions and diagnostics; a fresh profile, no thread
    /// pool and no progress receiver. Any byte string that is not such a state gives a
    /// [`StateError`] (inside [`Error::State`]), never a panic.
    ///
    /// ```
    /// # use tsolid::{Config, Engine, StageId};
    /// # let mesh = tsolid::mesh::fixtures::icosphere(2);
    /// let mut engine = Engine::new(mesh, Config::paper_defaults())?;
    /// engine.run_until(StageId::SelectCorners)?;
    /// let mut bytes = Vec::new();
    /// engine.save_state(&mut bytes)?;
    /// let mut loaded = Engine::load_state(bytes.as_slice())?;
    /// loaded.run_stale()?;
    /// // The loaded engine resumes: the two saved stages do not run again.
    /// assert_eq!(loaded.profile().stats(StageId::ScreenMesh).runs, 0);
    /// assert_eq!(loaded.profile().stats(StageId::TraceCubeEdges).runs, 1);
    /// # Ok::<(), tsolid::Error>(())
    /// ```
    pub fn load_state(mut r: impl Read) -> Result<Engine, Error> {
        let mut bytes = Vec::new();
        r.read_to_end(&mut bytes)
            .map_err(|e| StateError::Io(e.to_string()))?;
        from_bytes(&bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Types in `src/components/` that are not components (helpers, keys); empty today.
    const NOT_COMPONENTS: &[&str] = &[];

    /// Every type defined in `src/components/` must be in the registry (or a world holding
    /// it could not be saved).
    #[test]
    fn every_component_type_is_registered() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/components");
        let mut missing = Vec::new();
        let mut seen = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let text = std::fs::read_to_string(entry.unwrap().path()).unwrap();
            for line in text.lines() {
                let line = line.trim_start();
                let rest = line
                    .strip_prefix("pub struct ")
                    .or_else(|| line.strip_prefix("pub enum "));
                if let Some(rest) = rest {
                    let name: String = rest
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    seen += 1;
                    let listed = REGISTERED_COMPONENTS.contains(&name.as_str())
                        || NOT_COMPONENTS.contains(&name.as_str());
                    if !listed {
                        missing.push(name);
                    }
                }
            }
        }
        assert!(seen >= REGISTERED_COMPONENTS.len(), "scanned {seen} types");
        assert!(
            missing.is_empty(),
            "not in for_each_component!: {missing:?}"
        );
    }

    #[test]
    fn header_errors_name_the_numbers() {
        assert!(matches!(
            check_header(b"TSOLIDSX"),
            Err(StateError::BadMagic { .. })
        ));
        assert_eq!(
            check_header(b"TSOL"),
            Err(StateError::Truncated {
                expected: HEADER_LEN as u64,
                actual: 4
            })
        );
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&99u32.to_le_bytes());
        match check_header(&bytes) {
            Err(StateError::UnsupportedVersion {
                found, supported, ..
            }) => assert_eq!((found, supported), (99, FORMAT_VERSION)),
            other => panic!("{other:?}"),
        }
    }
}
