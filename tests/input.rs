//! Mesh input and validation: every real mesh of `tests/data/meshes` (accepted with the V/F of
//! the manifest, or rejected with the defect it names) and synthetic malformed files.

use std::path::{Path, PathBuf};

use tsolid::config::SelfIntersectionPolicy;
use tsolid::io::{self, Format, Location, ReadError};
use tsolid::{Config, Engine, Error, InputDefect, InputMesh, MeshReport, StageError, StageId};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/meshes")
        .join(rel)
}

fn load(rel: &str) -> Result<(InputMesh, MeshReport), Error> {
    io::load_mesh(&data(rel))
}

fn defect(rel: &str) -> InputDefect {
    match load(rel) {
        Err(Error::InvalidInput(d)) => d,
        other => panic!("{rel}: expected an input defect, got {other:?}"),
    }
}

/// The 14 accepted meshes with V and F from `manifest.json`, plus the 5 paper-sized ones.
fn accepted() -> Vec<(String, usize, usize)> {
    let text = std::fs::read_to_string(data("manifest.json")).expect("manifest.json is readable");
    let manifest: serde_json::Value = serde_json::from_str(&text).expect("manifest.json parses");
    let mut list: Vec<(String, usize, usize)> = manifest["accepted"]
        .as_array()
        .expect("accepted list")
        .iter()
        .map(|e| {
            (
                e["file"].as_str().expect("file").to_string(),
                e["V"].as_u64().expect("V") as usize,
                e["F"].as_u64().expect("F") as usize,
            )
        })
        .collect();
    assert_eq!(list.len(), 14);
    // MANIFEST.md, "Paper-sized stand-ins".
    for (file, v, f) in [
        ("paper/duck_319.obj", 319, 634),
        ("paper/fish_2674.obj", 2674, 5344),
        ("paper/egea_4500.obj", 4500, 8996),
        ("paper/bunny_4833.obj", 4833, 9662),
        ("paper/cow_3661.obj", 3661, 7318),
    ] {
        list.push((file.to_string(), v, f));
    }
    list
}

fn screen(mesh: InputMesh, policy: SelfIntersectionPolicy) -> Result<Engine, Error> {
    let mut config = Config::paper_defaults();
    config.mesh.self_intersections = policy;
    let mut engine = Engine::new(mesh, config)?;
    engine.run_until(StageId::ScreenMesh)?;
    Ok(engine)
}

#[test]
fn every_accepted_mesh_is_accepted_with_the_manifest_counts_and_no_intersections() {
    for (file, v, f) in accepted() {
        let (mesh, report) = load(&file).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!((mesh.n_vertices(), mesh.n_triangles()), (v, f), "{file}");
        assert_eq!(mesh.topology.n_edges(), v + f - 2, "{file}: Euler characteristic 2");
        assert_eq!(report.welded_vertices, 0, "{file}");
        assert_eq!(report.unreferenced_vertices, 0, "{file}");
        assert!(!report.flipped, "{file}");
        assert!(mesh.volume() > 0.0, "{file}");
        let engine = screen(mesh, SelfIntersectionPolicy::Reject)
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        let stats = engine.resources().surface_stats.as_ref().expect("stats");
        assert_eq!(stats.self_intersecting_pairs, 0, "{file}");
    }
}
