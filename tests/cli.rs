//! The command line: exit codes, no partial outputs, report contents.

mod common;

use std::path::PathBuf;
use std::process::Command;

fn tsolid() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tsolid"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tsolid-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn build_writes_a_versioned_report() {
    let out = scratch("build");
    let status = tsolid()
        .args(["build", "--quiet", "-o"])
        .arg(&out)
        .arg(common::data_path("meshes/paper/duck_319.obj"))
        .status()
        .expect("binary runs");
    assert!(status.success());
    let text = std::fs::read_to_string(out.join("report.json")).expect("report written");
    let report: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    assert_eq!(report["schema"], "tsolid-report");
    assert_eq!(report["version"], 1);
    assert_eq!(report["input"]["vertices"], 319);
    assert_eq!(report["input"]["triangles"], 634);
    assert!(report["stages"].as_array().is_some_and(|s| !s.is_empty()));
    assert!(report["config"]["mesh"].is_object());
    let q = &report["quality"]["optimize"]["after"];
    assert!(q["elements"].as_u64().is_some_and(|n| n > 0), "{q}");
    assert!(report["tmesh"]["nodes"].as_u64().is_some_and(|n| n > 0));
    for f in ["patches.vtu", "cube_map.obj", "tmesh.vtu"] {
        assert!(out.join(f).is_file(), "{f} written");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_input_exits_1_and_writes_nothing() {
    let out = scratch("bad");
    for rel in [
        "meshes/invalid/genus1_torus.obj",
        "meshes/invalid/self_intersecting_wingnut.obj",
    ] {
        let path = common::data_path(rel);
        let output = tsolid()
            .args(["build", "-o"])
            .arg(&out)
            .arg(&path)
            .output()
            .expect("binary runs");
        assert_eq!(output.status.code(), Some(1), "{rel}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.starts_with("error: "), "{rel}: {stderr}");
        assert!(!out.exists(), "{rel}: output directory must not be created");
    }
    let missing = tsolid()
        .args(["check", "/nonexistent/mesh.obj"])
        .output()
        .expect("binary runs");
    assert_eq!(missing.status.code(), Some(1));
}

#[test]
fn usage_errors_exit_2() {
    let status = tsolid()
        .args(["build", "--no-such-flag"])
        .status()
        .expect("binary runs");
    assert_eq!(status.code(), Some(2));
    let output = tsolid()
        .args(["build", "--set", "nope.key=1"])
        .arg(common::data_path("meshes/paper/duck_319.obj"))
        .output()
        .expect("binary runs");
    assert_eq!(output.status.code(), Some(2));
}

#[test]
fn check_prints_the_summary() {
    let output = tsolid()
        .arg("check")
        .arg(common::data_path("meshes/paper/duck_319.obj"))
        .output()
        .expect("binary runs");
    assert!(output.status.success());
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("vertices:  319"), "{stdout}");
    assert!(stdout.contains("genus:     0"), "{stdout}");
}

#[test]
fn stages_lists_every_stage() {
    let output = tsolid().arg("stages").output().expect("binary runs");
    assert!(output.status.success());
    let stdout = String::from_utf8_lossy(&output.stdout);
    for desc in tsolid::systems::STAGES {
        assert!(stdout.contains(desc.id.name()), "{stdout}");
    }
}
