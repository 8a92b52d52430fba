//! Per-stage cost and parallel speed-up: every stage of the pipeline on a paper-sized mesh,
//! on 1 and 2 threads (the ratio of the two is the stage's speed-up).
//!
//! Run: `cargo bench --bench stages` (bundled bunny_4833), or with another mesh:
//! `TSOLID_BENCH_MESH=path/to/mesh.obj cargo bench --bench stages`. The optimiser runs
//! `TSOLID_BENCH_SWEEPS` sweeps (default 10) so that one sample stays short.

use std::sync::OnceLock;

use divan::Bencher;
use tsolid::{Config, Engine, InputMesh, StageId};

fn main() {
    divan::main();
}

fn mesh() -> &'static InputMesh {
    static MESH: OnceLock<InputMesh> = OnceLock::new();
    MESH.get_or_init(|| {
        let path = std::env::var("TSOLID_BENCH_MESH").unwrap_or_else(|_| {
            format!(
                "{}/tests/data/meshes/paper/bunny_4833.obj",
                env!("CARGO_MANIFEST_DIR")
            )
        });
        tsolid::io::load_mesh(std::path::Path::new(&path))
            .unwrap_or_else(|e| panic!("{path}: {e}"))
            .0
    })
}

fn config() -> Config {
    let mut c = Config::paper_defaults();
    c.optimize.max_sweeps = std::env::var("TSOLID_BENCH_SWEEPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10);
    // The benchmark measures cost, also on meshes that end inverted (sword, armadillo).
    c.optimize.allow_inverted = true;
    c
}

/// An engine that has run every stage before `stage`, on `threads` threads.
fn prepared(stage: StageId, threads: usize) -> Engine {
    let pool = tsolid::par::thread_pool(threads).expect("thread pool");
    let mut e = Engine::new(mesh().clone(), config())
        .expect("valid config")
        .with_thread_pool(pool);
    if let Some(prev) = stage.index().checked_sub(1) {
        e.run_until(StageId::ALL[prev]).expect("earlier stages run");
    }
    e
}

fn bench_stage(bencher: Bencher, stage: StageId, threads: usize) {
    let mut engine = prepared(stage, threads);
    bencher.bench_local(|| engine.run_stage(stage).expect("stage runs"));
}

const THREADS: [usize; 2] = [1, 2];

#[divan::bench(args = THREADS, sample_count = 5, sample_size = 1)]
fn screen_mesh(b: Bencher, threads: usize) {
    bench_stage(b, StageId::ScreenMesh, threads);
}

#[divan::bench(args = THREADS, sample_count = 5, sample_size = 1)]
fn map_patches(b: Bencher, threads: usize) {
    bench_stage(b, StageId::MapPatches, threads);
}

#[divan::bench(args = THREADS, sample_count = 5, sample_size = 1)]
fn subdivide_octree(b: Bencher, threads: usize) {
    bench_stage(b, StageId::SubdivideOctree, threads);
}

/// `subdivide_octree` with the thickness criterion on (`refine.thickness_ratio` = 1): the
/// cost of the thickness queries (and of the larger octree they make on thin parts).
#[divan::bench(args = THREADS, sample_count = 5, sample_size = 1)]
fn subdivide_octree_thickness(b: Bencher, threads: usize) {
    let mut engine = prepared(StageId::SubdivideOctree, threads);
    let mut config = engine.config().clone();
    config.refine.thickness_ratio = 1.0;
    engine.set_config(config).expect("valid config");
    b.bench_local(|| {
        engine
            .run_stage(StageId::SubdivideOctree)
            .expect("stage runs")
    });
}

#[divan::bench(args = THREADS, sample_count = 5, sample_size = 1)]
fn measure_error(b: Bencher, threads: usize) {
    bench_stage(b, StageId::MeasureError, threads);
}

#[divan::bench(args = THREADS, sample_count = 5, sample_size = 1)]
fn pillow(b: Bencher, threads: usize) {
    bench_stage(b, StageId::Pillow, threads);
}

#[divan::bench(args = THREADS, sample_count = 3, sample_size = 1)]
fn smooth(b: Bencher, threads: usize) {
    bench_stage(b, StageId::Smooth, threads);
}

#[divan::bench(args = THREADS, sample_count = 3, sample_size = 1)]
fn optimize_quality(b: Bencher, threads: usize) {
    bench_stage(b, StageId::OptimizeQuality, threads);
}
