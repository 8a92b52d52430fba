//! Stage identity, descriptors and the context a stage runs in.

use hecs::World;

use crate::access::Data;
use crate::config::Config;
use crate::error::StageError;
use crate::resources::Resources;

macro_rules! stage_ids {
    ($( $(#[$doc:meta])* $variant:ident => $name:literal ),* $(,)?) => {
        /// The closed set of pipeline stages, in paper order.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum StageId {
            $( $(#[$doc])* $variant, )*
        }

        impl StageId {
            /// Every stage, in pipeline order.
            pub const ALL: &'static [StageId] = &[$(StageId::$variant),*];

            /// The stage's name: the same word as its file in `systems/` and its profile label.
            pub fn name(self) -> &'static str {
                match self { $(StageId::$variant => $name,)* }
            }
        }
    };
}

stage_ids! {
    /// Surface statistics and the self-intersection screen of the input mesh.
    ScreenMesh => "screen_mesh",
    /// The 8 corner vertices of the cube (paper §3.1).
    SelectCorners => "select_corners",
    /// The 12 non-crossing shortest curves between the corners (§3.1).
    TraceCubeEdges => "trace_cube_edges",
    /// The 6 disk patches cut out by the curves (§3.1).
    PartitionPatches => "partition_patches",
    /// The harmonic map of each patch onto its cube face, and the inverse map (§3.1).
    MapPatches => "map_patches",
    /// Adaptive strongly balanced octree of the unit cube and the T-mesh entities (§3.2).
    SubdivideOctree => "subdivide_octree",
    /// Boundary nodes onto the surface through the inverse map (§3.2).
    ProjectBoundary => "project_boundary",
    /// Interior nodes by edge, face and body averages, coarse to fine (§3.2).
    RelocateInterior => "relocate_interior",
    /// Two-sided surface error of the boundary faces and the octree report (§3.2).
    MeasureError => "measure_error",
}

impl StageId {
    /// Position in [`StageId::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The stage with this name, if any.
    pub fn from_name(name: &str) -> Option<StageId> {
        StageId::ALL.iter().copied().find(|s| s.name() == name)
    }
}

impl std::fmt::Display for StageId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Whether a stage changes the entity structure or only component values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum StageKind {
    /// Changes component values in place; may run in parallel through `par`.
    Numeric,
    /// Spawns or despawns entities, or inserts or removes components.
    Structural,
}

/// The constant descriptor of a stage.
#[derive(Clone, Copy)]
pub struct StageDesc {
    /// Identity.
    pub id: StageId,
    /// Structural or numeric.
    pub kind: StageKind,
    /// Data the stage reads.
    pub reads: Data,
    /// Data the stage writes.
    pub writes: Data,
    /// One line for `tsolid stages` and the docs.
    pub summary: &'static str,
    /// Whether the stage's config section differs between two configs.
    pub config_changed: fn(&Config, &Config) -> bool,
    /// The stage body.
    pub run: fn(&mut Ctx<'_>) -> Result<StageReport, StageError>,
}

impl std::fmt::Debug for StageDesc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StageDesc")
            .field("id", &self.id)
            .field("kind", &self.kind)
            .field("reads", &self.reads)
            .field("writes", &self.writes)
            .finish()
    }
}

/// What a stage sees while it runs.
pub struct Ctx<'a> {
    /// The T-mesh entities.
    pub world: &'a mut World,
    /// The indexes and data beside the world.
    pub res: &'a mut Resources,
    /// The full configuration (a stage reads only its own section).
    pub config: &'a Config,
}

/// What a stage hands back: work done and non-fatal findings.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct StageReport {
    /// Number of items processed (triangles, nodes, elements: the stage says which).
    pub n_items: u64,
    /// Degraded but usable results.
    pub diagnostics: Vec<Diagnostic>,
}

/// A non-fatal finding of a stage or of input validation.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Diagnostic {
    /// Short machine-readable code, e.g. `"flipped_inward_mesh"`.
    pub code: &'static str,
    /// Human-readable sentence with the numbers.
    pub message: String,
}

impl Diagnostic {
    /// A diagnostic with a code and message.
    pub fn new(code: &'static str, message: impl Into<String>) -> Self {
        Diagnostic {
            code,
            message: message.into(),
        }
    }
}

impl std::fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.code, self.message)
    }
}
