//! The four mapping stages (select_corners, trace_cube_edges, partition_patches, map_patches)
//! on the paper-sized meshes and on igea (268k triangles), and the inverse map's point
//! location on meshes whose maps crowd triangles (hand, sword) and one whose map does not.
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

/// Meshes whose maps crowd many triangles into a small part of a patch (hand, sword) and
/// one whose map does not (bunny_4833).
const CROWDED: [&str; 3] = ["paper/bunny_4833.obj", "hand.obj", "sword.obj"];

/// The inverse map's point location (`PatchMap::locate_on_face`) at the centre of every
/// mapped triangle of every patch: the queries crowd where the triangles do, as the
/// surface-constrained moves of the quality stages do.
#[divan::bench(args = CROWDED, sample_count = 10, sample_size = 1)]
fn locate_on_face_at_triangle_centres(bencher: divan::Bencher, name: &str) {
    let mut engine = Engine::new(load(name), Config::paper_defaults()).expect("valid config");
    engine
        .run_until(StageId::MapPatches)
        .expect("mapping succeeds");
    let map = engine.resources().patch_map.clone().expect("mapped");
    let queries: Vec<(tsolid::math::cube::CubeFace, glam::DVec2)> = map
        .faces
        .iter()
        .flat_map(|fp| {
            let s = &fp.solution;
            s.local_triangles.iter().map(move |t| {
                let c = t.map(|v| s.uv[v as usize]);
                (s.face, (c[0] + c[1] + c[2]) / 3.0)
            })
        })
        .collect();
    bencher.bench_local(|| {
        queries
            .iter()
            .map(|&(face, uv)| map.locate_on_face(face, uv).triangle)
            .fold(0u64, |a, t| a.wrapping_add(u64::from(t)))
    });
}
