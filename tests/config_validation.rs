//! Absurd parameters are rejected at `Config::set` / `Config::validate` with a message naming
//! the parameter, for every numeric key of the configuration (the list of keys is read from
//! the serialised defaults, so a new key without bad values here fails the test), and the
//! CLI maps them to exit code 2 before reading the mesh.

use std::process::Command;

use serde_json::Value;
use tsolid::{Config, ConfigError};

/// Values no numeric parameter accepts.
const ALWAYS_BAD: [&str; 11] = [
    "-1", "-0.5", "NaN", "nan", "inf", "-inf", "1e400", "null", "\"5\"", "[]", "1e300",
];

/// Further bad values per key (range ends, types); every numeric key must be listed.
const BAD: [(&str, &[&str]); 48] = [
    ("untangle.max_rounds", &["10001", "1.5"]),
    ("untangle.iterations", &["0", "100001"]),
    ("untangle.theta", &["1", "1.5"]),
    ("untangle.tolerance", &["1.5", "1e9"]),
    ("untangle.boundary_step", &["0", "1.5"]),
    ("untangle.global_rounds", &["10001", "1.5"]),
    ("untangle.rings", &["0", "101"]),
    ("untangle.polish_rounds", &["10001", "1.5"]),
    ("untangle.patience", &["0", "10001"]),
    ("jacobians.certificate_depth", &["7", "100", "1.5"]),
    ("spline.optimize_sweeps", &["10001", "1.5", "4294967296"]),
    ("spline.optimize_target", &["1.5", "1e9"]),
    ("spline.optimize_trust_box", &["0", "1.5"]),
    ("spline.optimize_net_floor", &["1.5", "1e9"]),
    ("spline.untangle_rounds", &["10001", "1.5"]),
    ("spline.untangle_iterations", &["0", "100001"]),
    ("spline.untangle_net_weight", &["101", "1e9"]),
    ("spline.fit_iterations", &["10001", "1.5"]),
    ("spline.fit_samples", &["0", "17"]),
    ("spline.fit_tolerance", &["1.5", "1e9"]),
    ("spline.fit_vertex_weight", &["101", "1e9"]),
    (
        "spline.max_bezier_elements",
        &["0", "1.5", "-1", "1000000001"],
    ),
    ("optimize.max_shrinks", &["31", "1.5"]),
    ("optimize.max_sweeps", &["100001", "4294967296"]),
    ("optimize.min_gain", &["1.5", "1e9"]),
    ("optimize.node_steps", &["0", "101"]),
    ("optimize.patience", &["0", "1001"]),
    ("optimize.retries", &["4", "1.5"]),
    ("optimize.retry_max_fraction", &["1.5", "1e9"]),
    ("optimize.retry_below", &["-0.1", "1.5"]),
    ("optimize.retry_seam_margin", &["-0.1", "0.6"]),
    ("optimize.tolerance", &["1.5", "1e9"]),
    ("optimize.trust_box", &["0", "1.5"]),
    ("pillow.c", &["0", "1.5"]),
    ("pillow.kappa", &["0", "1", "1.5"]),
    ("pillow.max_shrink_rounds", &["61", "1.5"]),
    ("smooth.floor", &["-1.5", "1.5"]),
    ("smooth.iterations", &["100001", "1.5"]),
    ("smooth.omega", &["0", "1.5"]),
    (
        "curves.max_refinement_rounds",
        &["33", "1000", "4294967296", "1.5"],
    ),
    ("curves.corner_cone_degrees", &["-1", "90.5", "NaN", "inf"]),
    ("curves.corner_cone_radius", &["-0.1", "0.51", "NaN"]),
    (
        "refine.eps",
        &["0", "-0", "1e-300", "5e-324", "1.0000001", "2", "1e9"],
    ),
    ("refine.min_level", &["21", "30", "255", "256", "2.5"]),
    ("refine.max_level", &["21", "30", "64", "255", "256", "3.5"]),
    ("refine.max_elements", &["0", "1.5", "18446744073709551616"]),
    (
        "refine.thickness_ratio",
        &["-0.5", "-1e-300", "100.5", "1e9", "nan", "inf"],
    ),
    (
        "refine.placement_ratio",
        &["-0.5", "-1e-300", "100.5", "1e9", "nan", "inf"],
    ),
];

/// Every `section.key` whose default is a number.
fn numeric_keys() -> Vec<String> {
    let tree = serde_json::to_value(Config::paper_defaults()).expect("serialisable");
    let mut keys = Vec::new();
    for (section, fields) in tree.as_object().expect("an object") {
        for (key, value) in fields.as_object().expect("sections are objects") {
            if matches!(value, Value::Number(_)) {
                keys.push(format!("{section}.{key}"));
            }
        }
    }
    keys.sort();
    keys
}

#[test]
fn every_numeric_key_rejects_absurd_values_naming_the_parameter() {
    let keys = numeric_keys();
    let mut listed: Vec<String> = BAD.iter().map(|(k, _)| k.to_string()).collect();
    listed.sort();
    assert_eq!(
        keys, listed,
        "every numeric config key needs bad values here"
    );
    let mut rejected = 0;
    for (key, extra) in BAD {
        for value in ALWAYS_BAD.iter().chain(extra.iter()) {
            let mut config = Config::paper_defaults();
            let err = match config.set(key, value) {
                Ok(()) => panic!("{key} = {value} was accepted: {config:?}"),
                Err(e) => e,
            };
            assert!(
                matches!(
                    err,
                    ConfigError::OutOfRange { .. } | ConfigError::BadValue { .. }
                ),
                "{key} = {value}: {err:?}"
            );
            let message = err.to_string();
            assert!(message.contains(key), "{key} = {value}: {message}");
            assert_eq!(
                config,
                Config::paper_defaults(),
                "{key} = {value}: a rejected set changed the config"
            );
            rejected += 1;
        }
    }
    let expected: usize = BAD.iter().map(|(_, e)| ALWAYS_BAD.len() + e.len()).sum();
    assert_eq!(rejected, expected);
}

/// The values a direct field assignment can hold but `set` cannot express (NaN, ±inf) are
/// caught by `validate`, naming the parameter.
#[test]
fn validate_rejects_non_finite_and_out_of_range_fields() {
    type Edit = fn(&mut Config);
    let cases: [(&str, Edit); 13] = [
        ("refine.eps", |c| c.refine.eps = f64::NAN),
        ("refine.eps", |c| c.refine.eps = f64::INFINITY),
        ("refine.eps", |c| c.refine.eps = f64::NEG_INFINITY),
        ("refine.eps", |c| c.refine.eps = 0.0),
        ("refine.eps", |c| c.refine.eps = -1e-3),
        ("refine.max_level", |c| c.refine.max_level = 30),
        ("refine.min_level", |c| {
            c.refine.min_level = 5;
            c.refine.max_level = 4;
        }),
        ("refine.max_elements", |c| c.refine.max_elements = 0),
        ("refine.thickness_ratio", |c| {
            c.refine.thickness_ratio = f64::NAN
        }),
        ("refine.placement_ratio", |c| {
            c.refine.placement_ratio = f64::INFINITY
        }),
        ("curves.max_refinement_rounds", |c| {
            c.curves.max_refinement_rounds = u32::MAX
        }),
        ("curves.corner_cone_degrees", |c| {
            c.curves.corner_cone_degrees = f64::NAN
        }),
        ("curves.corner_cone_radius", |c| {
            c.curves.corner_cone_radius = 0.6
        }),
    ];
    for (key, f) in cases {
        let mut config = Config::paper_defaults();
        f(&mut config);
        match config.validate() {
            Err(ConfigError::OutOfRange { parameter, .. }) => assert_eq!(parameter, key),
            other => panic!("{key}: expected OutOfRange, got {other:?}"),
        }
    }
    // The smallest uniform start that fits the budget is accepted, one element less is not.
    let mut config = Config::paper_defaults();
    config.refine.min_level = 2;
    config.refine.max_elements = 64;
    assert!(config.validate().is_ok());
    config.refine.max_elements = 63;
    assert!(config.validate().is_err());
}

/// The CLI rejects bad values of its own flags and of `--set` with exit code 2 and the
/// parameter's name, before it reads the mesh (the mesh path does not exist).
#[test]
fn cli_rejects_absurd_parameters_with_exit_2() {
    let cases: [(&[&str], &str); 7] = [
        (&["--eps", "0"], "refine.eps"),
        (&["--eps", "-1e-3"], "refine.eps"),
        (&["--eps", "NaN"], "refine.eps"),
        (&["--eps", "inf"], "refine.eps"),
        (&["--max-level", "30"], "refine.max_level"),
        (&["--max-elements", "0"], "refine.max_elements"),
        (
            &["--set", "curves.max_refinement_rounds=99"],
            "curves.max_refinement_rounds",
        ),
    ];
    for (args, key) in cases {
        let output = Command::new(env!("CARGO_BIN_EXE_tsolid"))
            .arg("build")
            .args(args)
            .arg("/nonexistent/mesh.obj")
            .output()
            .expect("binary runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(key), "{args:?}: {stderr}");
    }
}
