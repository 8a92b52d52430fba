//! `tsolid::table1`: the reproduced paper Table 1 on the two small paper-sized meshes with
//! short quality phases, against a normal run's report.

mod common;

use std::path::PathBuf;

use tsolid::report::{self, InputInfo};
use tsolid::table1::{self, thousands, PaperRow, Table1Error, PAPER_TABLE_1};
use tsolid::{Config, Engine};

fn short_config() -> Config {
    let mut config = Config::paper_defaults();
    config.spline.enabled = true;
    config.set("untangle.max_rounds", "3").expect("known key");
    config.set("optimize.max_sweeps", "3").expect("known key");
    config
        .set("optimize.allow_inverted", "true")
        .expect("known key");
    config
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tsolid-table1-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The report.json of a normal (non-table) run of a paper mesh.
fn normal_report(file: &str, config: &Config) -> serde_json::Value {
    let path = common::data_path(&format!("meshes/paper/{file}"));
    let (mesh, mesh_report) = tsolid::io::load_mesh(&path).expect("valid mesh");
    let mut engine = Engine::new(mesh, config.clone()).expect("valid config");
    engine.run().expect("pipeline runs");
    report::build(
        &engine,
        &InputInfo {
            file: path.display().to_string(),
            mesh_report,
        },
    )
}

#[test]
fn table_rows_hold_the_paper_values_and_the_report_numbers_and_a_failure_row() {
    let dir = scratch("rows");
    for file in ["duck_319.obj", "egea_4500.obj"] {
        std::fs::copy(
            common::data_path(&format!("meshes/paper/{file}")),
            dir.join(file),
        )
        .expect("copy mesh");
    }
    std::fs::copy(
        common::data_path("meshes/invalid/genus1_torus.obj"),
        dir.join("torus.obj"),
    )
    .expect("copy mesh");
    let duck = table1::paper_row("duck_319.obj").expect("paper row");
    let egea = table1::paper_row("egea_4500.obj").expect("paper row");
    let torus = PaperRow {
        model: "Torus",
        file: "torus.obj",
        ..duck
    };
    let config = short_config();
    let mut prepared = Vec::new();
    let table = table1::run(&dir, &[duck, torus, egea], &config, &mut |engine| {
        assert!(engine.config().spline.enabled);
        prepared.push(engine.input_info().map(|i| i.file.clone()));
    })
    .expect("all files present");
    assert_eq!(
        prepared.len(),
        2,
        "the torus fails before its engine exists"
    );
    assert_eq!(table.rows.len(), 3);
    assert_eq!(table.failures(), 1);
    let err = table.rows[1]
        .outcome
        .as_ref()
        .expect_err("genus 1 is rejected");
    assert!(err.contains("torus.obj") && err.contains("genus"), "{err}");

    let md = table.to_markdown();
    // The paper's published numbers (ICES 11-40 Table 1) for both models.
    for s in [
        "| Duck | paper | (319, 634) | 4,794 | (0.08, 1.00) | 3,636 | (0.01, 1.00) | 8.63 |",
        "| Egea | paper | (4,500, 8,996) | 9,296 | (0.08, 1.00) | 10,124 | (0.03, 1.00) | 48.56 |",
        "| Torus | tsolid | error: ",
    ] {
        assert!(md.contains(s), "{s} missing in\n{md}");
    }
    assert_eq!(md.lines().count(), 2 + 2 * 3, "{md}");

    // Egea's figures equal those of report.json from a normal run with the same config.
    let m = table.rows[2].outcome.as_ref().expect("egea runs");
    let r = normal_report("egea_4500.obj", &config);
    let f = |v: &serde_json::Value| v.as_f64().expect("number");
    let u = |v: &serde_json::Value| v.as_u64().expect("count") as usize;
    assert_eq!(m.vertices, u(&r["input"]["vertices"]));
    assert_eq!(m.triangles, u(&r["input"]["triangles"]));
    assert_eq!((m.vertices, m.triangles), (4_500, 8_996));
    assert_eq!(m.tmesh_nodes, u(&r["tspline"]["n_nodes"]));
    let after = &r["quality"]["optimize"]["after"];
    assert_eq!(m.tmesh_jacobian, [f(&after["worst"]), f(&after["best"])]);
    assert_eq!(m.bezier_elements, u(&r["bezier"]["elements"]));
    assert_eq!(
        m.bezier_jacobian,
        [f(&r["bezier"]["worst"]), f(&r["bezier"]["best"])]
    );
    assert_eq!(m.certified_positive, u(&r["bezier"]["certified_positive"]));
    assert_eq!(m.tmesh_surface_error, f(&r["tmesh"]["max_error"]));
    let egea_row = format!(
        "| Egea | tsolid | (4,500, 8,996) | {} | ({:.3}, {:.3}) |",
        thousands(m.tmesh_nodes),
        m.tmesh_jacobian[0],
        m.tmesh_jacobian[1]
    );
    assert!(md.contains(&egea_row), "{egea_row} missing in\n{md}");

    // Invariants of both measured rows.
    for row in [&table.rows[0], &table.rows[2]] {
        let m = row.outcome.as_ref().expect("runs");
        assert_eq!(
            (m.vertices, m.triangles),
            (row.paper.vertices, row.paper.triangles)
        );
        assert!(m.bezier_elements > 0 && m.certified_positive <= m.bezier_elements);
        assert!(m.bezier_jacobian[0] <= m.bezier_jacobian[1] && m.bezier_jacobian[1] <= 1.0);
        assert!(m.tmesh_jacobian[0] <= m.tmesh_jacobian[1] && m.tmesh_jacobian[1] <= 1.0);
        // The boundary lies within a few ε of the input (ε = 0.005 × diagonal) and the
        // solid's volume within a few percent of the enclosed one.
        assert!(m.hausdorff > 0.0 && m.hausdorff < 0.05, "{m:?}");
        assert!(
            m.mean_distance > 0.0 && m.mean_distance < m.hausdorff,
            "{m:?}"
        );
        assert!(m.volume_error.abs() < 0.05, "{m:?}");
        assert!(m.seconds_paper_scope > 0.0 && m.seconds_paper_scope < m.seconds_total);
        let line = format!(
            "| {} of {} |",
            thousands(m.certified_positive),
            thousands(m.bezier_elements)
        );
        assert!(md.contains(&line), "{line} missing in\n{md}");
    }

    let json = table.to_json();
    assert_eq!(json["rows"].as_array().map(Vec::len), Some(3));
    assert_eq!(json["rows"][0]["paper"]["tmesh_nodes"], 4_794);
    assert_eq!(json["rows"][2]["tsolid"]["tmesh_nodes"], m.tmesh_nodes);
    assert!(json["rows"][1]["tsolid"].is_null() && json["rows"][1]["error"].is_string());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_mesh_is_named_before_anything_runs() {
    let dir = scratch("missing");
    std::fs::copy(
        common::data_path("meshes/paper/duck_319.obj"),
        dir.join("duck_319.obj"),
    )
    .expect("copy mesh");
    let mut runs = 0;
    let err = table1::run(&dir, &PAPER_TABLE_1, &short_config(), &mut |_| runs += 1)
        .expect_err("fish_2674.obj is missing");
    assert_eq!(runs, 0);
    match &err {
        Table1Error::MissingMesh { path, expected, .. } => {
            assert_eq!(path, &dir.join("fish_2674.obj"));
            assert_eq!(*expected, 5);
        }
        other => panic!("unexpected {other}"),
    }
    assert_eq!(err.exit_code(), 1);
    assert!(err.to_string().contains("fish_2674.obj"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
