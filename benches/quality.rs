//! Benchmarks of the §3.3 kernels on grids of ~10k–20k hexes, on rayon pools of 1 and 2
//! threads: `cargo bench --bench quality`.

use glam::DVec3;
use tsolid::quality::pillow::conforming_boundary_faces;
use tsolid::quality::{
    optimize, pillow, smooth, untangle, FixedNodes, HexMesh, OptimizeConfig, PillowConfig,
    QualityTopology, SmoothConfig, UntangleConfig,
};

fn main() {
    divan::main();
}

const N: usize = 22; // 10,648 hexes; 13,552 after pillowing.

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

/// The pillowed N³ grid with interior nodes perturbed by ±0.3 h (fixed seed), its topology
/// and a constraint fixing the outer boundary.
fn perturbed() -> (QualityTopology, Vec<DVec3>, FixedNodes) {
    perturbed_by(0.3)
}

/// [`perturbed`] with perturbation `amp · h`.
fn perturbed_by(amp: f64) -> (QualityTopology, Vec<DVec3>, FixedNodes) {
    let mesh = HexMesh::grid(N, 1.0);
    let boundary = conforming_boundary_faces(&mesh.hexes);
    let r = pillow(&mesh, &boundary, &PillowConfig::paper_defaults()).expect("pillows");
    let topo = QualityTopology::from_mesh(&r.mesh).expect("valid");
    let mut state = 0x1234_5678_u64;
    let mut rnd = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let n_old = mesh.positions.len();
    let mut pos = r.mesh.positions.clone();
    let fixed: Vec<bool> = (0..pos.len()).map(|i| i >= n_old).collect();
    for p in pos.iter_mut().take(n_old) {
        *p += amp * DVec3::new(rnd(), rnd(), rnd());
    }
    (topo, pos, FixedNodes(fixed))
}

#[divan::bench(args = [1, 2], sample_count = 5)]
fn pillow_grid(bencher: divan::Bencher, threads: usize) {
    let mesh = HexMesh::grid(N, 1.0);
    let boundary = conforming_boundary_faces(&mesh.hexes);
    let pool = pool(threads);
    bencher.bench_local(|| {
        pool.install(|| pillow(&mesh, &boundary, &PillowConfig::paper_defaults()))
            .expect("pillows")
    });
}

#[divan::bench(args = [1, 2], sample_count = 5)]
fn smooth_10_iterations(bencher: divan::Bencher, threads: usize) {
    let (topo, pos, fixed) = perturbed();
    let pool = pool(threads);
    bencher
        .with_inputs(|| pos.clone())
        .bench_local_values(|mut p| {
            pool.install(|| smooth(&topo, &mut p, &fixed, &SmoothConfig::paper_defaults()))
                .expect("smooths")
        });
}

#[divan::bench(args = [1, 2], sample_count = 3)]
fn optimise_to_convergence(bencher: divan::Bencher, threads: usize) {
    let (topo, pos, fixed) = perturbed();
    let pool = pool(threads);
    bencher
        .with_inputs(|| pos.clone())
        .bench_local_values(|mut p| {
            pool.install(|| optimize(&topo, &mut p, &fixed, &OptimizeConfig::paper_defaults()))
                .expect("optimises")
        });
}

#[divan::bench(args = [1, 2], sample_count = 3)]
fn optimise_one_sweep(bencher: divan::Bencher, threads: usize) {
    let (topo, pos, fixed) = perturbed();
    let pool = pool(threads);
    let cfg = OptimizeConfig {
        max_sweeps: 1,
        ..OptimizeConfig::paper_defaults()
    };
    bencher
        .with_inputs(|| pos.clone())
        .bench_local_values(|mut p| {
            pool.install(|| optimize(&topo, &mut p, &fixed, &cfg))
                .expect("optimises")
        });
}

#[divan::bench(sample_count = 3)]
fn build_topology() -> QualityTopology {
    let mesh = HexMesh::grid(N, 1.0);
    let boundary = conforming_boundary_faces(&mesh.hexes);
    let r = pillow(&mesh, &boundary, &PillowConfig::paper_defaults()).expect("pillows");
    QualityTopology::from_mesh(divan::black_box(&r.mesh)).expect("valid")
}

/// Global untangling of the grid perturbed by ±0.7 h (thousands of inverted elements) until
/// no element is inverted.
#[divan::bench(args = [1, 2], sample_count = 3)]
fn untangle_tangled_grid(bencher: divan::Bencher, threads: usize) {
    let (topo, pos, fixed) = perturbed_by(0.7);
    let pool = pool(threads);
    bencher
        .with_inputs(|| pos.clone())
        .bench_local_values(|mut p| {
            let r = pool
                .install(|| untangle(&topo, &mut p, &fixed, &UntangleConfig::paper_defaults()))
                .expect("untangles");
            assert_eq!(r.after.negative, 0, "{:?}", r.negative_per_round);
            r
        });
}
