//! The four mapping stages (select_corners, trace_cube_edges, partition_patches, map_patches)
//! on the paper-sized meshes and on igea (268k triangles).
//!
//! Run: `nice cargo bench --bench mapping` (release, the machine's 2 threads).

use std::path::Path;

use tsolid::{Config, Engine, InputMesh, StageId};

fn main() {
    divan::main();
}

fn load(name: &str) -> InputMesh {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/meshes")
        .join(name);
    let raw = tsolid::io::read_mesh(&path).expect("bench mesh readable");
    InputMesh::from_raw(raw).expect("bench mesh valid").0
}

const MESHES: [&str; 6] = [
    "paper/duck_319.obj",
    "paper/fish_2674.obj",
    "paper/cow_3661.obj",
    "paper/egea_4500.obj",
    "paper/bunny_4833.obj",
    "igea.obj",
];

#[divan::bench(args = MESHES, sample_count = 10, sample_size = 1)]
fn mapping_stages(bencher: divan::Bencher, name: &str) {
    let mesh = load(name);
    bencher
        .with_inputs(|| {
            let mut engine =
                Engine::new(mesh.clone(), Config::paper_defaults()).expect("valid config");
            engine
                .run_until(StageId::ScreenMesh)
                .expect("screening passes");
            engine
        })
        .bench_local_values(|mut engine| {
            engine
                .run_until(StageId::MapPatches)
                .expect("mapping succeeds");
            engine
        });
}
