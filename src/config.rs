//! Configuration: one section per stage, with documented defaults.
//!
//! [`Config::paper_defaults`] gives the values used by `tsolid build`; every field says where
//! its default comes from. [`Config::validate`] rejects absurd values before anything runs, and
//! [`Config::set`] changes one `section.key` from text (the CLI's `--set`).

use serde::{Deserialize, Serialize};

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
}

impl Config {
    /// The defaults used by `tsolid build`.
    pub fn paper_defaults() -> Self {
        Config {
            mesh: MeshConfig::paper_defaults(),
            corners: CornersConfig::paper_defaults(),
            curves: CurvesConfig::paper_defaults(),
        }
    }

    /// Checks every parameter; the error names the first offending one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.mesh.validate()?;
        self.corners.validate()?;
        self.curves.validate()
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
}

impl CurvesConfig {
    /// Defaults (see the field docs).
    pub fn paper_defaults() -> Self {
        CurvesConfig {
            max_refinement_rounds: 8,
        }
    }

    fn validate(&self) -> Result<(), ConfigError> {
        check_range(
            "curves.max_refinement_rounds",
            f64::from(self.max_refinement_rounds),
            0.0,
            32.0,
            "an integer in [0, 32]",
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
