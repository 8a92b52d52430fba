//! Load + validate of the paper-sized meshes and igea versus the bare tobj parse of the same
//! file. Meshes are taken from `$TSOLID_MESH_DIR` (default `tests/data/meshes`); a missing
//! mesh is skipped with a message.
//!
//! Run: `cargo bench --bench load`.

use std::path::PathBuf;

fn main() {
    divan::main();
}

const MESHES: &[&str] = &[
    "paper/duck_319.obj",
    "paper/fish_2674.obj",
    "paper/cow_3661.obj",
    "paper/egea_4500.obj",
    "paper/bunny_4833.obj",
    "igea.obj",
];

fn path(rel: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("TSOLID_MESH_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes"));
    let path = dir.join(rel);
    if path.exists() {
        Some(path)
    } else {
        eprintln!("skipping {}: not found", path.display());
        None
    }
}

/// `tsolid::io::load_mesh`: read (tobj for OBJ) + weld + validate + topology.
#[divan::bench(args = MESHES, sample_count = 10)]
fn load_and_validate(bencher: divan::Bencher, rel: &str) {
    let Some(path) = path(rel) else { return };
    bencher.bench(|| tsolid::io::load_mesh(&path).map(|(mesh, _)| mesh.n_triangles()));
}

/// The bare tobj parse with the options tsolid uses.
#[divan::bench(args = MESHES, sample_count = 10)]
fn bare_tobj(bencher: divan::Bencher, rel: &str) {
    let Some(path) = path(rel) else { return };
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    bencher.bench(|| tobj::load_obj(&path, &options).map(|(models, _)| models.len()));
}

/// Validation alone (weld, checks, topology) on an already read raw mesh.
#[divan::bench(args = MESHES, sample_count = 10)]
fn validate_only(bencher: divan::Bencher, rel: &str) {
    let Some(path) = path(rel) else { return };
    let Ok(raw) = tsolid::io::read_mesh(&path) else {
        eprintln!("skipping {rel}: unreadable");
        return;
    };
    bencher
        .with_inputs(|| raw.clone())
        .bench_values(|raw| tsolid::InputMesh::from_raw(raw).map(|(m, _)| m.n_triangles()));
}
