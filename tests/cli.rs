//! The command line: exit codes, no partial outputs, report contents.

mod common;

use std::path::PathBuf;
use std::process::Command;

fn tsolid() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tsolid"))
}

/// The report.json of an output directory.
fn report_json(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("report.json")).expect("report written");
    serde_json::from_str(&text).expect("report is JSON")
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
    let report = report_json(&out);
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

/// A T-spline beyond the Bézier budget is a named error (exit 1) found before the operators
/// are built, and nothing is written.
#[test]
fn the_bezier_budget_is_a_named_error_and_writes_nothing() {
    let out = scratch("budget");
    let budget = [
        "--set",
        "spline.enabled=true",
        "--set",
        "spline.max_bezier_elements=1000",
    ];
    let output = duck_command(&out, &budget).output().expect("binary runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert!(
        stderr.contains("stage extract_bezier failed")
            && stderr.contains("more than spline.max_bezier_elements = 1000"),
        "{stderr}"
    );
    assert!(!out.exists(), "output directory must not be created");
}

/// A spline the control-point optimisation leaves inverted is not analysis-suitable: on a
/// coarse duck (ε 0.05, max level 4; its T-mesh untangles at the defaults) with the
/// optimisation off (the paper's control points: the T-mesh nodes) the run fails in
/// `certify_jacobians` with exit code 1, the counts, where the worst element is and the way
/// out, and writes nothing; with `optimize.allow_inverted=true` it writes the outputs and
/// reports the same counts; at the default optimisation every element is certified positive.
#[test]
fn an_inverted_spline_fails_unless_allowed() {
    let root = scratch("bezier-inverted");
    let run = |out: &std::path::Path, extra: &[&str]| {
        tsolid()
            .args(["build", "--eps", "0.05", "--max-level", "4", "-o"])
            .arg(out)
            .args(["--set", "spline.enabled=true"])
            .args(extra)
            .arg(common::data_path("meshes/paper/duck_319.obj"))
            .output()
            .expect("binary runs")
    };
    let paper = [
        "--set",
        "spline.optimize_sweeps=0",
        "--set",
        "spline.untangle_rounds=0",
        "--set",
        "spline.fit_iterations=0",
    ];
    let strict = root.join("strict");
    let output = run(&strict, &paper);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    for w in [
        "stage certify_jacobians failed: ",
        " Bézier elements are proven inverted and ",
        "have a negative Gauss-point scaled Jacobian (worst ",
        "in a Bézier element of T-mesh element ",
        "centred at (",
        "(spline.untangle_*, spline.optimize_*)",
        "--eps, --corners",
        "--set optimize.allow_inverted=true",
    ] {
        assert!(stderr.contains(w), "{w:?} missing from {stderr}");
    }
    let counts = stderr
        .split("certify_jacobians failed: ")
        .nth(1)
        .unwrap_or("")
        .split(' ')
        .filter_map(|w| w.parse::<usize>().ok())
        .take(3)
        .collect::<Vec<_>>();
    let [proven, elements, negative] = counts[..] else {
        panic!("no counts in {stderr}")
    };
    assert!(proven + negative > 0 && proven <= elements && negative <= elements);
    assert!(!strict.exists(), "output directory must not be created");

    let allowed = root.join("allowed");
    let mut extra = paper.to_vec();
    extra.extend(["--set", "optimize.allow_inverted=true"]);
    let output = run(&allowed, &extra);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(output.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains(&format!(
            "bezier_inverted: {proven} of {elements} Bézier elements are proven inverted and \
             {negative} have"
        )),
        "{stdout}"
    );
    let bezier = &report_json(&allowed)["bezier"];
    assert_eq!(bezier["elements"].as_u64(), Some(elements as u64));
    assert_eq!(bezier["proven_inverted"].as_u64(), Some(proven as u64));
    assert_eq!(bezier["negative"].as_u64(), Some(negative as u64));
    assert!(allowed.join("tspline.iga").is_file() && allowed.join("bezier.vtu").is_file());

    let optimised = root.join("optimised");
    let output = run(&optimised, &[]);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let bezier = &report_json(&optimised)["bezier"];
    assert_eq!(bezier["proven_inverted"].as_u64(), Some(0), "{bezier}");
    assert_eq!(bezier["negative"].as_u64(), Some(0), "{bezier}");
    assert_eq!(bezier["certified_positive"], bezier["elements"], "{bezier}");
    let _ = std::fs::remove_dir_all(&root);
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

/// `--corners` takes the comma-separated list its help and the README show, before or after
/// the mesh: duck_319's automatic corners given back by hand give the same outputs, and a
/// list of the wrong length is a usage error naming the count.
#[test]
fn corners_are_a_comma_separated_list() {
    let auto = scratch("corners-auto");
    let given = scratch("corners-given");
    build_duck(&auto, &[]);
    let a = report_json(&auto);
    let corners: Vec<String> = a["mapping"]["corners"]
        .as_array()
        .expect("mapping.corners")
        .iter()
        .map(|c| c.to_string())
        .collect();
    assert_eq!(corners.len(), 8);
    assert_eq!(a["mapping"]["automatic_corners"], true);
    build_duck(&given, &["--corners", &corners.join(",")]);
    let b = report_json(&given);
    assert_eq!(b["mapping"]["automatic_corners"], false);
    for part in ["quality", "tmesh", "surface"] {
        assert_eq!(a[part], b[part], "report part {part}");
    }
    for f in ["tmesh.vtu", "patches.vtu"] {
        assert_eq!(
            std::fs::read(auto.join(f)).ok(),
            std::fs::read(given.join(f)).ok(),
            "{f}"
        );
    }
    let short = scratch("corners-short");
    let output = tsolid()
        .args(["build", "--corners", "1,2,3", "-o"])
        .arg(&short)
        .arg(common::data_path("meshes/paper/duck_319.obj"))
        .output()
        .expect("binary runs");
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("needs 8 vertex indices, got 3"), "{stderr}");
    assert!(!short.exists(), "no output directory on a usage error");
    for d in [auto, given] {
        let _ = std::fs::remove_dir_all(d);
    }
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

/// report.json without the timing sections, and the per-stage run counts.
fn report_parts(dir: &std::path::Path) -> (String, Vec<(String, u64)>) {
    let mut report = report_json(dir);
    let obj = report.as_object_mut().expect("object");
    let stages = obj.remove("stages").expect("stages section");
    obj.remove("total_seconds");
    let runs = stages
        .as_array()
        .expect("array")
        .iter()
        .map(|s| {
            (
                s["stage"].as_str().expect("name").to_string(),
                s["runs"].as_u64().expect("runs"),
            )
        })
        .collect();
    (
        serde_json::to_string_pretty(&report).expect("serialises"),
        runs,
    )
}

/// `tsolid build --quiet -o OUT duck_319.obj` with a short optimiser run and `extra`.
fn duck_command(out: &std::path::Path, extra: &[&str]) -> Command {
    let mut command = tsolid();
    command
        .args(["build", "--quiet", "-o"])
        .arg(out)
        .arg(common::data_path("meshes/paper/duck_319.obj"))
        // A short optimiser run: these tests are about the workflow, not quality.
        .args(["--set", "optimize.max_sweeps=4"])
        .args(["--set", "untangle.max_rounds=3"])
        .args(["--set", "optimize.allow_inverted=true"])
        .args(extra);
    command
}

fn build_duck(out: &std::path::Path, extra: &[&str]) {
    let output = duck_command(out, extra).output().expect("binary runs");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn assert_same_files(a: &std::path::Path, b: &std::path::Path, what: &str) {
    for name in ["tmesh.vtu", "patches.vtu", "cube_map.obj"] {
        let (fa, fb) = (std::fs::read(a.join(name)), std::fs::read(b.join(name)));
        assert!(
            fa.as_ref().expect("written") == fb.as_ref().expect("written"),
            "{what}: {name} differs"
        );
    }
    assert_eq!(
        report_parts(a).0,
        report_parts(b).0,
        "{what}: report differs"
    );
}

#[test]
fn rerun_from_every_stage_matches_a_fresh_build() {
    let root = scratch("rerun");
    let base = root.join("base");
    let state = root.join("run.tsolid");
    build_duck(
        &base,
        &["--save-state", state.to_str().expect("utf-8 path")],
    );
    assert!(state.exists());
    let leftovers: Vec<_> = std::fs::read_dir(&root)
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let report = report_json(&base);
    let corners = report["mapping"]["corners"].to_string();
    let sets: Vec<(&str, Option<String>)> = vec![
        ("screen_mesh", Some("mesh.self_intersections=warn".into())),
        ("select_corners", Some(format!("corners.corners={corners}"))),
        (
            "trace_cube_edges",
            Some("curves.max_refinement_rounds=9".into()),
        ),
        ("partition_patches", None),
        ("map_patches", None),
        ("subdivide_octree", Some("refine.eps=0.01".into())),
        ("project_boundary", None),
        ("relocate_interior", None),
        ("measure_error", None),
        ("pillow", Some("pillow.kappa=0.3".into())),
        ("smooth", Some("smooth.omega=0.4".into())),
        ("optimize_quality", Some("untangle.max_rounds=2".into())),
        // The T-spline stages are off by default (spline.enabled): re-run unchanged.
        ("build_tspline", None),
        ("extract_bezier", None),
        ("certify_jacobians", None),
    ];
    assert_eq!(sets.len(), tsolid::StageId::ALL.len());
    for (i, (stage, set)) in sets.iter().enumerate() {
        let rerun = root.join(format!("rerun-{stage}"));
        let mut cmd = tsolid();
        cmd.args(["rerun", "--quiet", "--from", stage, "-o"])
            .arg(&rerun)
            .arg(&state);
        let fresh = match set {
            Some(set) => {
                cmd.args(["--set", set]);
                let fresh = root.join(format!("fresh-{stage}"));
                build_duck(&fresh, &["--set", set]);
                fresh
            }
            None => base.clone(),
        };
        let output = cmd.output().expect("binary runs");
        assert!(
            output.status.success(),
            "{stage}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        assert_same_files(&rerun, &fresh, &format!("rerun --from {stage}"));
        let (_, runs) = report_parts(&rerun);
        for (j, (name, n)) in runs.iter().enumerate() {
            if j < i {
                assert_eq!(*n, 0, "rerun --from {stage}: {name} ran");
            } else if j == i {
                assert_eq!(*n, 1, "rerun --from {stage}: {name} did not run");
            }
        }
    }
    // A re-run can save its own state, which loads again.
    let next = root.join("next.tsolid");
    let status = tsolid()
        .args(["rerun", "--quiet", "--from", "measure_error", "-o"])
        .arg(root.join("again"))
        .arg(&state)
        .arg("--save-state")
        .arg(&next)
        .status()
        .expect("binary runs");
    assert!(status.success());
    assert!(std::fs::read(&next)
        .expect("written")
        .starts_with(b"TSOLIDST"));
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn bad_state_files_exit_1_and_write_nothing() {
    let root = scratch("badstate");
    let state = root.join("run.tsolid");
    build_duck(
        &root.join("base"),
        &["--save-state", state.to_str().expect("utf-8 path")],
    );
    let good = std::fs::read(&state).expect("state written");
    let mut flipped = good.clone();
    let mid = good.len() / 2;
    flipped[mid] ^= 0x01;
    let mut version = good.clone();
    version[8] = 0x7f;
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated", good[..good.len() / 3].to_vec(), "truncated"),
        ("flipped", flipped, "checksum"),
        ("version", version, "version 127"),
        (
            "garbage",
            b"hello world, not a state".to_vec(),
            "not a tsolid state file",
        ),
    ];
    for (name, bytes, message) in cases {
        let path = root.join(format!("{name}.tsolid"));
        std::fs::write(&path, bytes).expect("write");
        let out = root.join(format!("out-{name}"));
        let output = tsolid()
            .args(["rerun", "--from", "subdivide_octree", "-o"])
            .arg(&out)
            .arg(&path)
            .output()
            .expect("binary runs");
        assert_eq!(output.status.code(), Some(1), "{name}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(message), "{name}: {stderr}");
        assert!(!out.exists(), "{name}: outputs written");
    }
    let unknown = tsolid()
        .args(["rerun", "--from", "smooth_everything"])
        .arg(&state)
        .output()
        .expect("binary runs");
    assert_eq!(unknown.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&unknown.stderr);
    assert!(
        stderr.contains("subdivide_octree") && stderr.contains("measure_error"),
        "{stderr}"
    );
    // The state was saved with the spline off: re-running its extraction with the spline on
    // skips the stale build_tspline, whose model is missing — a usage error (exit 2) that
    // names the missing input, and nothing is written.
    let skipped = root.join("skipped");
    let output = tsolid()
        .args(["rerun", "--quiet", "--from", "extract_bezier"])
        .args(["--set", "spline.enabled=true", "-o"])
        .arg(&skipped)
        .arg(&state)
        .output()
        .expect("binary runs");
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("tspline is missing") && stderr.contains("build_tspline"),
        "{stderr}"
    );
    assert!(!skipped.exists(), "outputs written");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn output_files_are_identical_for_one_two_and_four_threads() {
    let root = scratch("threads");
    let run = |threads: &str| {
        let out = root.join(format!("t{threads}"));
        build_duck(&out, &["--threads", threads]);
        out
    };
    let one = run("1");
    for threads in ["2", "4"] {
        let other = run(threads);
        assert_same_files(&one, &other, &format!("{threads} threads vs 1"));
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn table1_names_the_missing_mesh_and_writes_nothing() {
    let dir = scratch("table1-missing");
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::copy(
        common::data_path("meshes/paper/duck_319.obj"),
        dir.join("duck_319.obj"),
    )
    .expect("copy mesh");
    let md = dir.join("table1.md");
    let output = tsolid()
        .args(["table1", "--quiet", "-o"])
        .arg(&md)
        .arg(&dir)
        .output()
        .expect("binary runs");
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains(&dir.join("fish_2674.obj").display().to_string()),
        "{stderr}"
    );
    assert!(!md.exists());
    // A bad --set is a config error (exit 2), before any mesh is read.
    let output = tsolid()
        .args(["table1", "--quiet", "--set", "optimize.no_such_key=1"])
        .arg(&dir)
        .output()
        .expect("binary runs");
    assert_eq!(output.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}
