//! Error types of the library.

use std::path::PathBuf;

use crate::access::Data;
use crate::config::ConfigError;
use crate::io::ReadError;
use crate::mesh::InputDefect;
use crate::octree::OctreeError;
use crate::stage::StageId;

/// Everything that can go wrong in the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or parsed.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The input mesh is not a closed genus-zero 2-manifold (or is otherwise unusable).
    #[error("invalid input mesh")]
    InvalidInput(#[from] InputDefect),
    /// A configuration value was rejected.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A stage failed.
    #[error("stage {stage} failed")]
    Stage {
        /// The stage that failed.
        stage: StageId,
        /// Why.
        source: StageError,
    },
    /// A stage was asked to run before the data it reads exists.
    #[error(
        "stage {stage} cannot run yet: it reads {missing:?}, which no earlier stage has computed"
    )]
    NotComputed {
        /// The stage asked for.
        stage: StageId,
        /// The data that is missing.
        missing: Data,
    },
    /// A state file could not be written or read (bad magic, version, length, checksum,
    /// payload; an unsavable surface map or unregistered component).
    #[error(transparent)]
    State(crate::state::StateError),
    /// An output could not be assembled from the results.
    #[error("cannot build {what}: {message}")]
    Output {
        /// The output file.
        what: &'static str,
        /// Why.
        message: String,
    },
    /// An output file could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

impl Error {
    /// Process exit code for the CLI: 1 for bad input (mesh or file, or a resource limit the
    /// input exceeds, see [`StageError::is_input_defect`]), 2 for usage and config errors, 3
    /// for internal failures.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Read(_) | Error::InvalidInput(_) => 1,
            Error::State(e) if e.is_bad_file() => 1,
            Error::Stage { source, .. } if source.is_input_defect() => 1,
            // A stage asked to run before (or without) the stage that computes its input:
            // a usage error (e.g. `rerun --from` past a stage the config change made stale).
            Error::Config(_)
            | Error::NotComputed { .. }
            | Error::Stage {
                source: StageError::Missing { .. },
                ..
            } => 2,
            Error::Stage { .. } | Error::Output { .. } | Error::Write { .. } | Error::State(_) => 3,
        }
    }
}

/// Why a stage failed. Variants carry the offending numbers.
#[derive(Debug, thiserror::Error)]
pub enum StageError {
    /// The stage found a defect of the input (e.g. self-intersections under the `reject` policy).
    #[error(transparent)]
    Input(#[from] InputDefect),
    /// The adaptive octree stages failed (guards, missing map).
    #[error(transparent)]
    Octree(#[from] OctreeError),
    /// A stage produced non-finite values.
    #[error("{n_entities} non-finite values in {data:?}")]
    NonFinite {
        /// Where.
        data: Data,
        /// How many.
        n_entities: u64,
    },
    /// The parametric mapping (§3.1) failed.
    #[error(transparent)]
    Mapping(#[from] crate::mapping::MappingError),
    /// Pillowing, smoothing or optimisation (§3.3) failed.
    #[error(transparent)]
    Quality(#[from] crate::quality::QualityError),
    /// The T-spline construction or extraction (§3.4, §4) failed.
    #[error(transparent)]
    Tspline(#[from] crate::tspline::TSplineError),
    /// A stage ran before the data it reads was computed (resource missing).
    #[error(
        "stage input {what} is missing: the stage that computes it has not run with this \
         config (re-run from that stage)"
    )]
    Missing {
        /// What is missing.
        what: &'static str,
    },
}

impl StageError {
    /// [`StageError::Missing`] for `what`.
    pub fn missing(what: &'static str) -> StageError {
        StageError::Missing { what }
    }

    /// Whether the failure is the input's fault, or a resource limit this input exceeds
    /// under a valid configuration (CLI exit code 1): input defects, a mesh too coarse for
    /// eight corners, a corner override the mesh cannot honour, the element and Bézier
    /// budgets, and a T-mesh or spline the optimisation leaves inverted. Everything else is
    /// an internal failure (exit code 3).
    pub fn is_input_defect(&self) -> bool {
        use crate::mapping::MappingError;
        matches!(
            self,
            StageError::Input(_)
                | StageError::Octree(OctreeError::TooManyElements { .. })
                | StageError::Mapping(
                    MappingError::TooFewVertices { .. }
                        | MappingError::CornerOutOfRange { .. }
                        | MappingError::RepeatedCorner { .. }
                        // This shape's patch between these corners is beyond the
                        // resolution of the map (a long thin part between corners).
                        | MappingError::FlippedTriangles { .. }
                )
                // The surface folds back within one boundary element at this ε (thin or
                // spiky parts): a property of the input at the chosen tolerance.
                | StageError::Quality(crate::quality::QualityError::DegenerateNormal { .. })
                // The optimiser cannot untangle the T-mesh of this shape's cube map (sword,
                // armadillo): the input is beyond what the method resolves at this config.
                | StageError::Quality(crate::quality::QualityError::TmeshInverted { .. })
                // The irregular zone's split of this T-mesh is beyond the
                // configured budget (like the octree's element budget).
                | StageError::Tspline(crate::tspline::TSplineError::TooManyBezier { .. })
                // The control-point optimisation cannot unfold this spline (as with the
                // T-mesh above): not analysis-suitable at this config.
                | StageError::Tspline(crate::tspline::TSplineError::BezierInverted { .. })
        )
    }
}
