//! Configuration: one section per stage, with documented defaults.
//!
//! [`Config::paper_defaults`] gives the values used by `tsolid build`; every field says where
//! its default comes from. [`Config::validate`] rejects absurd values before anything runs, and
//! [`Config::set`] changes one `section.key` from text (the CLI's `--set`).

use serde::{Deserialize, Serialize};

pub use crate::quality::{OptimizeConfig, PillowConfig, SmoothConfig, UntangleConfig};

/// The quality kernels validate their own configs; their range errors become
/// [`ConfigError::OutOfRange`] naming the same `section.key`.
fn quality_config(e: crate::quality::QualityError) -> ConfigError {
    match e {
        crate::quality::QualityError::BadConfig {
            name,
            value,
            expected,
        } => ConfigError::OutOfRange {
            parameter: name,
            value,
            expected,
        },
        // The validators return nothing else.
        _ => ConfigError::OutOfRange {
            parameter: "quality",
            value: f64::NAN,
            expected: "a valid quality configuration",
        },
    }
}

/// Every parameter of the pipeline, one section per stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Input screening (`screen_mesh`).
    #[serde(default = "MeshConfig::paper_defaults")]
    pub mesh: MeshConfig,
    /// Corner selection (`select_corners`).
    #[serde(default = "CornersConfig::paper_defaults")]
    pub corners: CornersConfig,
    /// Curve tracing (`trace_cube_edges`).
    #[serde(default = "CurvesConfig::paper_defaults")]
    pub curves: CurvesConfig,
    /// Adaptive octree (`subdivide_octree` … `measure_error`).
    #[serde(default = "RefineConfig::paper_defaults")]
    pub refine: RefineConfig,
    /// Pillowing (`pillow`, §3.3).
    #[serde(default = "PillowConfig::paper_defaults")]
    pub pillow: PillowConfig,
    /// Smoothing (`smooth`, §3.3).
    #[serde(default = "SmoothConfig::paper_defaults")]
    pub smooth: SmoothConfig,
    /// Global untangling before the per-node optimisation (`optimize_quality`).
    #[serde(default = "UntangleConfig::paper_defaults")]
    pub untangle: UntangleConfig,
    /// Worst-Jacobian optimisation (`optimize_quality`, §3.3 Eq. 4).
    #[serde(default = "OptimizeConfig::paper_defaults")]
    pub optimize: OptimizeConfig,
    /// The T-spline stages (`build_tspline`, `extract_bezier`, `certify_jacobians`).
    #[serde(default = "SplineConfig::paper_defaults")]
    pub spline: SplineConfig,
    /// Bézier Jacobians and their certificate (`certify_jacobians`).
    #[serde(default = "JacobiansConfig::paper_defaults")]
    pub jacobians: JacobiansConfig,
}

/// Section `spline`: whether the T-spline stages run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplineConfig {
    /// Run the T-spline construction and Bézier extraction (`--set spline.enabled=true`).
    /// Default `false` while they are experimental: on the bundled bunny they take about
    /// 8 minutes on 2 threads, produce 24,785 Bézier elements and a 0.9 GB `tspline.iga`,
    /// and its spline still has inverted elements (see README "Status"). When
    /// `false` the three stages run, record a `spline_disabled` diagnostic and clear their
    /// data.
    pub enabled: bool,
    /// Sweeps of the control-point optimisation after extraction
    /// ([`crate::bezier::optimize`]): interior control points move, each by an exact per-node
    /// LP, to raise the worst Gauss-point scaled Jacobian of the Bézier elements in their
    /// support, without lowering the control net's own worst below the T-mesh's. Default 50;
    /// 0 = no LP sweeps (with `untangle_rounds` = 0 too, the control points are the T-mesh
    /// nodes as they are: the paper). Range 0–10,000.
    pub optimize_sweeps: u32,
    /// Bézier elements whose worst sample scaled Jacobian is below this are worked on.
    /// Default 0.2 (the goal of issue #7). Range [0, 1].
    pub optimize_target: f64,
    /// Initial trust-box half-width of a move, as a fraction of the node's shortest
    /// control-net edge. Default 0.25. Range (0, 1].
    pub optimize_trust_box: f64,
    /// A move may lower a virtual-hex corner scaled Jacobian of the control net (the T-mesh
    /// with the moved control points) only down to the smaller of its value before and this.
    /// Default 0.1: the control net stays untangled and away from degenerate corners
    /// (measured on duck_319: 30 Bézier elements negative at a Gauss point with 0.1, 25
    /// with 0 but the net's worst corner then fell to 1e-6, 38 with the T-mesh's worst,
    /// 0.506, which blocked 90 % of the moves). Range [0, 1].
    pub optimize_net_floor: f64,
    /// Continuation rounds of the global untangling that runs before the LP sweeps
    /// ([`crate::bezier::untangle`]): the regularised shape energy of the T-mesh untangler at
    /// the Bézier samples and the control net's corners, minimised over the interior control
    /// points of the elements below `optimize_target` at once. Default 50; 0 disables it.
    /// Range 0–10,000.
    pub untangle_rounds: u32,
    /// L-BFGS iterations per untangling round. Default 10. Range 1–100,000.
    pub untangle_iterations: u32,
    /// Weight of the control net's virtual-hex corners in the untangling energy, relative
    /// to one Bézier sample. Default 0: the net may tangle where the spline needs it (the
    /// geometry, not the net, is what the analysis sees); measured on duck_319 with 1: the
    /// net stays untangled (worst 0.01) but the untangling needs 24 rounds instead of 3 and
    /// leaves 8 instead of 2 Bézier elements proven inverted between the samples. Range
    /// [0, 100].
    pub untangle_net_weight: f64,
    /// Iterations of the boundary fitting that runs before the control-point optimisation
    /// ([`crate::bezier::fit_boundary`]): the boundary control points move so that the
    /// spline's boundary surface lies on the input mesh (least squares against the nearest
    /// mesh points of samples on every boundary face). Default 30; 0 = the paper's boundary
    /// (control points on the surface, the spline smooths it). Range 0–10,000.
    pub fit_iterations: u32,
    /// Samples per side of every boundary face of a Bézier element for the fitting.
    /// Default 4. Range 1–16.
    pub fit_samples: u32,
    /// The fitting stops once every sample is within this × the bounding-box diagonal of the
    /// mesh. Default 1e-4. Range [0, 1].
    pub fit_tolerance: f64,
    /// Weight of the mesh → spline side of the fitting: every input vertex pulls the sampled
    /// boundary surface at its foot point on it (along the vertex normal), with this weight
    /// relative to one sample's pull towards the mesh; the pulls of samples and vertices
    /// farther than ¾ ε (`refine.eps`) grow ([`crate::bezier::fit_boundary`]). Default 4
    /// (measured on egea_4500 when a vertex pulled its nearest sample and no pull grew:
    /// Hausdorff 6.2e-3 × diagonal with 1, 5.2e-3 with 4, 5.0e-3 with 8; 6.8e-3 one-sided;
    /// now 3.9e-3 with 4). Range [0, 100].
    pub fit_vertex_weight: f64,
    /// Budget of Bézier elements (`extract_bezier`): the extraction stops with a named error
    /// ([`crate::tspline::TSplineError::TooManyBezier`]) as soon as the Step-A boxes and the
    /// split of the irregular zone reach more, before their operators are built.
    /// Each Bézier element costs about 60 operator rows of 64 coefficients in memory and in
    /// `tspline.iga`, and every later step of the spline (fitting, optimisation, certificate)
    /// is linear in the count. Default 120,000. With the nested split (default) the largest
    /// models measured need 38,394 (cheburashka) and 34,777 (nefertiti) and the bundled bunny
    /// 24,785; with `zone_split = conforming` the bunny needs 102,678 (peak RSS 15.6 GB) and
    /// cheburashka (≥ 152,000) and nefertiti (≥ 125,000) stop with this error at the start of
    /// the extraction instead of running for more than 25 minutes. Range 1–10⁹.
    #[serde(default = "default_max_bezier_elements")]
    pub max_bezier_elements: u64,
    /// How the irregular zone is made C0 (`extract_bezier`): `nested` (default) splits the
    /// zone's Bézier boxes only where two faces overlap without one containing the other and
    /// gives the fine side of every hanging face the coarse side's trace; `conforming` (the
    /// scheme before stop 30) splits them until every face they share is a whole face of
    /// both, which cascades along knot planes (duck_319 at the defaults: 32,415 Bézier
    /// elements against 11,566), and averages the shared slots
    /// ([`crate::tspline::ZoneSplit`]).
    #[serde(default)]
    pub zone_split: crate::tspline::ZoneSplit,
}

fn default_max_bezier_elements() -> u64 {
    120_000
}

impl SplineConfig {
    /// Defaults (see the field docs).
    pub fn paper_defaults() -> Self {
        SplineConfig {
            enabled: false,
            optimize_sweeps: 50,
            optimize_target: 0.2,
            optimize_trust_box: 0.25,
            optimize_net_floor: 0.1,
            untangle_rounds: 50,
            untangle_iterations: 10,
            untangle_net_weight: 0.0,
            fit_iterations: 30,
            fit_samples: 4,
            fit_tolerance: 1e-4,
            fit_vertex_weight: 4.0,
            max_bezier_elements: default_max_bezier_elements(),
            zone_split: crate::tspline::ZoneSplit::Nested,
        }
    }

    /// The boundary fitting's parameters; it aims to bring the boundary within `eps`
    /// (× the diagonal; `refine.eps`).
    pub fn boundary_fit(&self, eps: f64) -> crate::bezier::fit_boundary::BoundaryFit {
        crate::bezier::fit_boundary::BoundaryFit {
            iterations: self.fit_iterations,
            samples: self.fit_samples as usize,
            tolerance: self.fit_tolerance,
            vertex_weight: self.fit_vertex_weight,
            target: eps,
        }
    }

    /// The optimiser's parameters.
    pub fn fit(&self) -> crate::bezier::optimize::FitConfig {
        crate::bezier::optimize::FitConfig {
            max_sweeps: self.optimize_sweeps,
            target: self.optimize_target,
            trust_box: self.optimize_trust_box,
            max_shrinks: 4,
            min_gain: 1e-9,
            untangle: crate::bezier::untangle::SplineUntangle {
                max_rounds: self.untangle_rounds,
                iterations: self.untangle_iterations,
                theta: 0.1,
                target: self.optimize_target,
                patience: 10,
                net_weight: self.untangle_net_weight,
            },
        }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        check_range(
            "spline.optimize_sweeps",
            f64::from(self.optimize_sweeps),
            0.0,
            10_000.0,
            "an integer in [0, 10000]",
        )?;
        check_range(
            "spline.optimize_target",
            self.optimize_target,
            0.0,
            1.0,
            "a scaled Jacobian in [0, 1]",
        )?;
        check_range(
            "spline.optimize_net_floor",
            self.optimize_net_floor,
            0.0,
            1.0,
            "a scaled Jacobian in [0, 1]",
        )?;
        check_range(
            "spline.untangle_rounds",
            f64::from(self.untangle_rounds),
            0.0,
            10_000.0,
            "an integer in [0, 10000]",
        )?;
        check_range(
            "spline.untangle_iterations",
            f64::from(self.untangle_iterations),
            1.0,
            100_000.0,
            "an integer in [1, 100000]",
        )?;
        check_range(
            "spline.untangle_net_weight",
            self.untangle_net_weight,
            0.0,
            100.0,
            "a weight in [0, 100]",
        )?;
        check_range(
            "spline.fit_iterations",
            f64::from(self.fit_iterations),
            0.0,
            10_000.0,
            "an integer in [0, 10000]",
        )?;
        check_range(
            "spline.fit_samples",
            f64::from(self.fit_samples),
            1.0,
            16.0,
            "an integer in [1, 16]",
        )?;
        check_range(
            "spline.fit_tolerance",
            self.fit_tolerance,
            0.0,
            1.0,
            "a distance in [0, 1] (relative to the bbox diagonal)",
        )?;
        check_range(
            "spline.fit_vertex_weight",
            self.fit_vertex_weight,
            0.0,
            100.0,
            "a weight in [0, 100]",
        )?;
        check_range(
            "spline.max_bezier_elements",
            self.max_bezier_elements as f64,
            1.0,
            1e9,
            "an integer in [1, 10^9]",
        )?;
        if !(self.optimize_trust_box > 0.0 && self.optimize_trust_box <= 1.0) {
            return Err(ConfigError::OutOfRange {
                parameter: "spline.optimize_trust_box",
                value: self.optimize_trust_box,
                expected: "a fraction in (0, 1]",
            });
        }
        Ok(())
    }
}

/// Section `jacobians`: the det J > 0 certificate of every Bézier element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JacobiansConfig {
    /// De Casteljau subdivision levels (halving all three directions) tried when the
    /// Bernstein coefficients of an element's det J numerator are inconclusive. Default 2
    /// (up to 1 + 8 + 64 boxes per element; each level costs 8× the previous one). Range 0–6.
    pub certificate_depth: u32,
}

impl JacobiansConfig {
    /// Defaults (see the field docs).
    pub fn paper_defaults() -> Self {
        JacobiansConfig {
            certificate_depth: 2,
        }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        check_range(
            "jacobians.certificate_depth",
            f64::from(self.certificate_depth),
            0.0,
            6.0,
            "an integer in [0, 6]",
        )
    }
}

impl Config {
    /// The defaults used by `tsolid build`.
    pub fn paper_defaults() -> Self {
        Config {
            mesh: MeshConfig::paper_defaults(),
            corners: CornersConfig::paper_defaults(),
            curves: CurvesConfig::paper_defaults(),
            refine: RefineConfig::paper_defaults(),
            pillow: PillowConfig::paper_defaults(),
            smooth: SmoothConfig::paper_defaults(),
            untangle: UntangleConfig::paper_defaults(),
            optimize: OptimizeConfig::paper_defaults(),
            spline: SplineConfig::paper_defaults(),
            jacobians: JacobiansConfig::paper_defaults(),
        }
    }

    /// Checks every parameter; the error names the first offending one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.mesh.validate()?;
        self.corners.validate()?;
        self.curves.validate()?;
        self.refine.validate()?;
        self.pillow.validate().map_err(quality_config)?;
        self.smooth.validate().map_err(quality_config)?;
        self.untangle.validate().map_err(quality_config)?;
        self.optimize.validate().map_err(quality_config)?;
        self.spline.validate()?;
        self.jacobians.validate()
    }

    /// Sets `section.key` to `value` (parsed as JSON, or taken as a string when it does not
    /// parse), then validates the result.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), ConfigError> {
        let unknown = || ConfigError::UnknownKey {
            key: key.to_string(),
        };
        let (section, field) = key.split_once('.').ok_or_else(unknown)?;
        let mut tree = serde_json::to_value(&*self).map_err(|_| unknown())?;
        let slot = tree
            .get_mut(section)
            .and_then(|s| s.get_mut(field))
            .ok_or_else(unknown)?;
        *slot = serde_json::from_str(value)
            .unwrap_or_else(|_| serde_json::Value::String(value.to_string()));
        let updated: Config = serde_json::from_value(tree).map_err(|e| ConfigError::BadValue {
            key: key.to_string(),
            value: value.to_string(),
            reason: e.to_string(),
        })?;
        updated.validate()?;
        *self = updated;
        Ok(())
    }
}

/// What to do with input triangles that intersect each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SelfIntersectionPolicy {
    /// Reject the mesh with `InputDefect::SelfIntersections` (a self-intersecting surface
    /// bounds no well-defined solid).
    Reject,
    /// Report the pairs as a diagnostic and continue.
    Warn,
}

/// Section `mesh`: input screening.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshConfig {
    /// Default `reject`: the solid of a self-intersecting surface is undefined.
    pub self_intersections: SelfIntersectionPolicy,
}

impl MeshConfig {
    /// Defaults (see the field docs).
    pub fn paper_defaults() -> Self {
        MeshConfig {
            self_intersections: SelfIntersectionPolicy::Reject,
        }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        Ok(())
    }
}

/// Section `corners`: the cube-corner vertices (`select_corners`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CornersConfig {
    /// Input-vertex indices of C0..C7 (`math::cube::CORNERS` order, the CLI's
    /// `--corners i0,..,i7`); default `None`: automatic selection (see `mapping::corners`).
    /// Range is checked against the mesh when the stage runs.
    pub corners: Option<[u32; 8]>,
}

impl CornersConfig {
    /// Defaults (see the field docs).
    pub fn paper_defaults() -> Self {
        CornersConfig { corners: None }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        if let Some(c) = self.corners {
            for j in 0..8 {
                for i in 0..j {
                    if c[i] == c[j] {
                        return Err(ConfigError::BadCorners {
                            reason: format!("vertex {} is given to both C{i} and C{j}", c[i]),
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

/// Section `curves`: tracing the 12 cube-edge curves (`trace_cube_edges`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurvesConfig {
    /// Rounds of local refinement (midpoint splits of the edges touching traced curves) before
    /// giving up on a blocked curve. Default 8: each round at least halves the spacing next to
    /// the curves; no test mesh needs more than 2.
    pub max_refinement_rounds: u32,
    /// Half-angle (degrees) of the departure cone at the corners: near a corner, its second and
    /// third curves must leave within this angle of the balanced directions (120° from the
    /// first curve, then the bisector of the remaining sector), so the corner copies A'..H'
    /// of the pillow layer get well-shaped hexes. The cone doubles, then is dropped, when no
    /// route exists inside it. Default 25; 0 = plain shortest paths (the paper). Range [0, 90].
    pub corner_cone_degrees: f64,
    /// Radius of the departure cone as a fraction of the distance from the corner to its
    /// nearest cube-neighbour corner. Default 0.15 (the corner elements of levels 3–6).
    /// Range [0, 0.5].
    pub corner_cone_radius: f64,
}

impl CurvesConfig {
    /// Defaults (see the field docs).
    pub fn paper_defaults() -> Self {
        CurvesConfig {
            max_refinement_rounds: 8,
            corner_cone_degrees: 25.0,
            corner_cone_radius: 0.15,
        }
    }

    /// The departure cones of the tracer.
    pub fn cones(&self) -> crate::mapping::curves::CornerCones {
        crate::mapping::curves::CornerCones {
            degrees: self.corner_cone_degrees,
            radius: self.corner_cone_radius,
        }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        check_range(
            "curves.max_refinement_rounds",
            f64::from(self.max_refinement_rounds),
            0.0,
            32.0,
            "an integer in [0, 32]",
        )?;
        check_range(
            "curves.corner_cone_degrees",
            self.corner_cone_degrees,
            0.0,
            90.0,
            "degrees in [0, 90]",
        )?;
        check_range(
            "curves.corner_cone_radius",
            self.corner_cone_radius,
            0.0,
            0.5,
            "a fraction in [0, 0.5]",
        )
    }
}

/// Section `refine`: the adaptive strongly balanced octree of §3.2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RefineConfig {
    /// ε of §3.2, relative to the bounding-box diagonal: a boundary element is split while
    /// the two-sided distance between one of its boundary faces and the surface exceeds
    /// ε · diagonal (`--eps`). Default 5e-3; the paper does not state its ε. Calibration on
    /// the five paper-sized models (`cargo test --release --test octree real_meshes`): octree
    /// nodes before pillowing duck_319 4,204, fish_2674 7,711, egea_4500 3,835, bunny_4833
    /// 7,704, cow_3661 5,696 — with the pillow layer's boundary copies this is the range of
    /// the paper's Table 1 (4,794–16,568 T-mesh nodes). 2.5e-3 roughly doubles the counts.
    pub eps: f64,
    /// Level of the uniform octree refinement starts from. Default 0: the paper starts from
    /// the unit cube.
    pub min_level: u8,
    /// No element is split beyond this level (`--max-level`, paper: "a multi-resolution
    /// solid T-spline by choosing different octree levels"); faces still above ε at the cap
    /// are reported as a diagnostic (`refine_level_cap`). Default 20, the most the integer
    /// coordinates hold: the cap is a memory guard, `max_elements` the real budget. Only
    /// meshes whose harmonic map compresses a region far below ε (the thin `sword` blade:
    /// patch-area ratio down to 1e-15) reach it.
    pub max_level: u8,
    /// Refinement stops with an error instead of producing more elements. Default 10⁶
    /// (≈ 1 GB of T-mesh entities).
    pub max_elements: u64,
    /// Thickness criterion (beyond the paper; default 0 = off): a boundary element is also
    /// split while the physical size of one of its boundary faces (the longer diagonal of
    /// its projected corners) exceeds `thickness_ratio` × the solid's local thickness under
    /// it (the least, over the face's corners and centre, of the distance along the inward
    /// normal to the opposite wall: `octree::thickness`) and 2 ε · diagonal. Thin parts (the
    /// bunny's ears) get elements small against their thickness; parts thinner than
    /// ε · diagonal (the sword's blade) are below the tolerance and left to the ε criterion.
    /// Range [0, 100].
    #[serde(default)]
    pub thickness_ratio: f64,
    /// Placement criterion (beyond the paper; default 0 = off): a boundary element is also
    /// split while, at a corner of one of its boundary faces, the boundary surface that the
    /// paper's placement gives (the boundary control points on the surface, so a bicubic
    /// B-spline point is the (1,4,1)²/36 average of the 3 × 3 surface points around the
    /// corner at the face's spacing, `octree::refine::placement_error`) is farther from the
    /// input mesh than `placement_ratio` × ε · diagonal, and the face is larger than
    /// 2 ε · diagonal. The ε criterion bounds the bilinear faces; where the surface turns
    /// within a few faces (an ear's rim) the spline cuts the turn by several ε, the boundary
    /// fit has to pull the control points out by that much and the pillow layer folds
    /// (bunny_4833: 1.1e-2 before the fit). Range [0, 100].
    #[serde(default)]
    pub placement_ratio: f64,
}

impl RefineConfig {
    /// Defaults (see the field docs).
    pub fn paper_defaults() -> Self {
        RefineConfig {
            eps: 5e-3,
            min_level: 0,
            max_level: 20,
            max_elements: 1_000_000,
            thickness_ratio: 0.0,
            placement_ratio: 0.0,
        }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        check_range(
            "refine.eps",
            self.eps,
            1e-9,
            1.0,
            "0 < eps ≤ 1 (relative to the bbox diagonal)",
        )?;
        check_range(
            "refine.thickness_ratio",
            self.thickness_ratio,
            0.0,
            100.0,
            "0 ≤ thickness_ratio ≤ 100 (0: off)",
        )?;
        check_range(
            "refine.placement_ratio",
            self.placement_ratio,
            0.0,
            100.0,
            "0 ≤ placement_ratio ≤ 100 (0: off)",
        )?;
        check_range(
            "refine.max_level",
            f64::from(self.max_level),
            0.0,
            f64::from(crate::components::MAX_LEVEL),
            "max_level ≤ 20",
        )?;
        check_range(
            "refine.min_level",
            f64::from(self.min_level),
            0.0,
            f64::from(self.max_level),
            "min_level ≤ max_level",
        )?;
        check_range(
            "refine.max_elements",
            self.max_elements as f64,
            8f64.powi(i32::from(self.min_level)),
            f64::MAX,
            "max_elements ≥ 8^min_level (the uniform start)",
        )
    }
}

/// A rejected configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A numeric parameter outside its valid range (or not finite).
    #[error("config parameter {parameter} = {value} is invalid: expected {expected}")]
    OutOfRange {
        /// `section.key` of the parameter.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// The valid range in words.
        expected: &'static str,
    },
    /// `--set` named a key that does not exist.
    #[error("unknown config key {key:?} (expected section.key, see `tsolid build --help`)")]
    UnknownKey {
        /// The key given.
        key: String,
    },
    /// `--set` gave a value of the wrong type.
    #[error("config value {value:?} for {key} is not valid: {reason}")]
    BadValue {
        /// The key given.
        key: String,
        /// The value given.
        value: String,
        /// What the parser said.
        reason: String,
    },
    /// A corner override that cannot work.
    #[error("corner override is invalid: {reason}")]
    BadCorners {
        /// What is wrong, with the indices.
        reason: String,
    },
}

/// Checks that `value` is finite and within `[lo, hi]`.
pub fn check_range(
    parameter: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<(), ConfigError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            parameter,
            value,
            expected,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refine_rejects_bad_values() {
        let bad = |f: fn(&mut RefineConfig)| {
            let mut config = Config::paper_defaults();
            f(&mut config.refine);
            match config.validate() {
                Err(ConfigError::OutOfRange { parameter, .. }) => parameter,
                other => panic!("expected OutOfRange, got {other:?}"),
            }
        };
        assert_eq!(bad(|r| r.eps = 0.0), "refine.eps");
        assert_eq!(bad(|r| r.eps = -1e-3), "refine.eps");
        assert_eq!(bad(|r| r.eps = f64::NAN), "refine.eps");
        assert_eq!(bad(|r| r.max_level = 21), "refine.max_level");
        assert_eq!(bad(|r| r.min_level = 21), "refine.min_level");
        assert_eq!(
            bad(|r| {
                r.min_level = 3;
                r.max_elements = 511;
            }),
            "refine.max_elements"
        );
        assert!(Config::paper_defaults().validate().is_ok());
        let mut config = Config::paper_defaults();
        config.set("refine.max_level", "5").unwrap();
        assert_eq!(config.refine.max_level, 5);
    }

    #[test]
    fn set_changes_one_key_and_rejects_unknown_ones() {
        let mut config = Config::paper_defaults();
        config.set("mesh.self_intersections", "warn").unwrap();
        assert_eq!(config.mesh.self_intersections, SelfIntersectionPolicy::Warn);
        assert!(matches!(
            config.set("mesh.nope", "1"),
            Err(ConfigError::UnknownKey { .. })
        ));
        assert!(matches!(
            config.set("mesh.self_intersections", "maybe"),
            Err(ConfigError::BadValue { .. })
        ));
    }
}
