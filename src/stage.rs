//! Stage identity, descriptors and the context a stage runs in.

use hecs::World;

use crate::access::Data;
use crate::config::Config;
use crate::error::StageError;
use crate::progress::{NoProgress, Progress};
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
    /// One boundary layer: a copy of every boundary node and one hex per boundary face (§3.3).
    Pillow => "pillow",
    /// Mass-centre smoothing of the pillowed T-mesh, boundary nodes within the surface (§3.3).
    Smooth => "smooth",
    /// Worst-scaled-Jacobian optimisation of every node with virtual hexes (§3.3, Eq. 4).
    OptimizeQuality => "optimize_quality",
    /// The solid T-spline topology: node kinds, knot inference, IENs, Bézier boxes (§3.4, §4.1).
    BuildTspline => "build_tspline",
    /// Gap-free Bézier extraction: operators and rational Bézier elements (§4.2, Eq. 7–9).
    ExtractBezier => "extract_bezier",
    /// Gauss-point scaled Jacobians and the positivity certificate of every Bézier element.
    CertifyJacobians => "certify_jacobians",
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
    /// Where long loops report progress (a no-op unless the embedder installed one).
    pub progress: &'a dyn Progress,
}

impl<'a> Ctx<'a> {
    /// A context with no progress reporting.
    pub fn new(world: &'a mut World, res: &'a mut Resources, config: &'a Config) -> Ctx<'a> {
        Ctx {
            world,
            res,
            config,
            progress: &NoProgress,
        }
    }
}

/// What a stage hands back: work done and non-fatal findings.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct StageReport {
    /// Number of items processed (triangles, nodes, elements: the stage says which).
    pub n_items: u64,
    /// Degraded but usable results.
    pub diagnostics: Vec<Diagnostic>,
    /// Wall times of the stage's named parts ([`crate::profile::PhaseClock`]; empty for a
    /// stage that times none). The engine keeps them in its [`crate::Profile`].
    #[serde(skip)]
    pub phases: Vec<crate::profile::Phase>,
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

impl<'de> serde::Deserialize<'de> for Diagnostic {
    /// Reads a diagnostic back from a state file. The code must look like a code (1 to
    /// [`MAX_CODE_LEN`] bytes of `a-z`, `0-9`, `_`); the codes of this crate
    /// ([`KNOWN_CODES`]) map to their literals, any other code is interned: leaked once per
    /// process, at most [`MAX_INTERNED_CODES`] of them (so `code` stays `&'static str` and a
    /// stream of crafted state files cannot grow the process without bound).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(serde::Deserialize)]
        struct Owned {
            code: String,
            message: String,
        }
        let owned = Owned::deserialize(d)?;
        Ok(Diagnostic {
            code: intern(owned.code).map_err(serde::de::Error::custom)?,
            message: owned.message,
        })
    }
}

/// The diagnostic codes this crate emits (a test checks the sources against this list).
pub static KNOWN_CODES: &[&str] = &[
    "welded_vertices",
    "unreferenced_vertices",
    "flipped_inward_mesh",
    "self_intersections",
    "corners",
    "curves_refined",
    "corner_cones_relaxed",
    "corner_cones_dropped",
    "patch_splits",
    "mean_value_fallback",
    "refine_level_cap",
    "surface_error_above_eps",
    "pillow_inverted",
    "tmesh_inverted",
    "spline_disabled",
    "tspline_holonomy",
    "bezier_inverted",
    "certificate_repair",
    "boundary_advance",
    "boundary_chord",
];

/// The longest diagnostic code a state file may hold.
pub const MAX_CODE_LEN: usize = 64;

/// How many codes outside [`KNOWN_CODES`] one process interns (later ones are refused).
pub const MAX_INTERNED_CODES: usize = 256;

fn intern(code: String) -> Result<&'static str, String> {
    use std::collections::HashSet;
    use std::sync::{Mutex, OnceLock};
    let well_formed = !code.is_empty()
        && code.len() <= MAX_CODE_LEN
        && code
            .bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_');
    if !well_formed {
        let shown: String = code.chars().take(MAX_CODE_LEN).collect();
        return Err(format!(
            "diagnostic code {shown:?} ({} bytes) is not 1 to {MAX_CODE_LEN} bytes of a-z, 0-9, _",
            code.len()
        ));
    }
    if let Some(&known) = KNOWN_CODES.iter().find(|&&k| k == code) {
        return Ok(known);
    }
    static CODES: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut codes = CODES
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some(&seen) = codes.get(code.as_str()) {
        return Ok(seen);
    }
    if codes.len() >= MAX_INTERNED_CODES {
        return Err(format!(
            "diagnostic code {code:?} is unknown, and this process already holds {MAX_INTERNED_CODES} unknown codes"
        ));
    }
    let leaked: &'static str = Box::leak(code.into_boxed_str());
    codes.insert(leaked);
    Ok(leaked)
}

impl std::fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.code, self.message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every `Diagnostic::new` with a literal code in the sources (this file, which holds
    /// only the definition, excepted) uses a code of [`KNOWN_CODES`].
    #[test]
    fn every_emitted_code_is_known() {
        fn scan(dir: &std::path::Path, found: &mut Vec<String>) {
            for entry in std::fs::read_dir(dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    scan(&path, found);
                } else if path.extension().is_some_and(|e| e == "rs")
                    && !path.ends_with("src/stage.rs")
                {
                    let text = std::fs::read_to_string(&path).unwrap();
                    for (at, _) in text.match_indices("Diagnostic::new(") {
                        let rest = &text[at + "Diagnostic::new(".len()..];
                        let rest = rest.trim_start();
                        if let Some(lit) = rest.strip_prefix('"') {
                            found.push(lit[..lit.find('"').unwrap()].to_string());
                        }
                    }
                }
            }
        }
        let mut found = Vec::new();
        for dir in ["src", "systems"] {
            scan(
                &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(dir),
                &mut found,
            );
        }
        assert!(found.len() >= 17, "{found:?}");
        for code in &found {
            assert!(
                KNOWN_CODES.contains(&code.as_str()),
                "{code} not in KNOWN_CODES"
            );
        }
    }

    #[test]
    fn codes_must_look_like_codes() {
        assert_eq!(intern("welded_vertices".into()), Ok("welded_vertices"));
        for bad in ["", "Welded", "a b", "é", &"x".repeat(MAX_CODE_LEN + 1)] {
            let e = intern(bad.to_string()).unwrap_err();
            assert!(e.contains("is not 1 to 64 bytes"), "{bad:?}: {e}");
        }
    }
}
