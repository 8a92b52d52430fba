//! Bézier extraction kernels per 1,000 elements: rational Bézier form from the extraction
//! operator M (weights and points), Gauss-point scaled Jacobians, and the det-J certificate;
//! single-threaded and on a 2-thread pool; and the `tspline.iga` text of the 1,000 elements.
//!
//! `cargo bench --bench bezier`

use glam::DVec3;
use tsolid::bezier::{self, jacobian, tensor_row, RationalBezier};
use tsolid::math::bspline;

fn main() {
    divan::main();
}

/// Certificate subdivision depth used in the benchmarks.
const DEPTH: u32 = 2;
/// Elements per benchmark iteration.
const N: usize = 1000;

/// One element's extraction input: M (n_e × 64), function weights, control points.
struct Input {
    m: Vec<f64>,
    weights: Vec<f64>,
    points: Vec<DVec3>,
}

struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random valid elements: the 64 uniform tricubic B-splines of a span with perturbed Greville
/// points and random weights, with random neighbouring rows merged (functions summed, points
/// averaged) down to 27–64 active functions.
fn inputs() -> Vec<Input> {
    let mut rng = Rng(42);
    let rows: [[f64; 4]; 4] = std::array::from_fn(|a| {
        let k: [f64; 5] = std::array::from_fn(|t| (a + t) as f64 - 3.0);
        bspline::extraction_row(&k, 0.0, 1.0).expect("valid span")
    });
    (0..N)
        .map(|_| {
            let mut m: Vec<[f64; 64]> = Vec::new();
            let mut weights = Vec::new();
            let mut points = Vec::new();
            for c in 0..4 {
                for b in 0..4 {
                    for a in 0..4 {
                        m.push(tensor_row(&rows[a], &rows[b], &rows[c]));
                        let g = DVec3::new(a as f64, b as f64, c as f64) - DVec3::splat(1.0);
                        let bump = DVec3::new(rng.unit(), rng.unit(), rng.unit()) - 0.5;
                        points.push(g + 0.1 * bump);
                        weights.push(0.8 + 0.4 * rng.unit());
                    }
                }
            }
            let target = 27 + (rng.unit() * 38.0) as usize;
            while m.len() > target {
                let i = (rng.unit() * (m.len() - 1) as f64) as usize;
                let (wi, wj) = (weights[i], weights[i + 1]);
                let w = 0.5 * (wi + wj);
                let merged: [f64; 64] =
                    std::array::from_fn(|t| (wi * m[i][t] + wj * m[i + 1][t]) / w);
                m[i] = merged;
                points[i] = (wi * points[i] + wj * points[i + 1]) / (wi + wj);
                weights[i] = w;
                m.remove(i + 1);
                points.remove(i + 1);
                weights.remove(i + 1);
            }
            Input {
                m: m.concat(),
                weights,
                points,
            }
        })
        .collect()
}

fn analyze(input: &Input) -> f64 {
    let e = bezier::analyze_element(&input.m, &input.weights, &input.points, DEPTH)
        .expect("valid element");
    e.quality.min_scaled_jacobian()
}

#[divan::bench(sample_count = 5)]
fn extract_jacobian_certify_1000_single(bencher: divan::Bencher) {
    let inputs = inputs();
    bencher.bench_local(|| inputs.iter().map(analyze).fold(f64::INFINITY, f64::min));
}

#[divan::bench(sample_count = 5)]
fn extract_jacobian_certify_1000_two_threads(bencher: divan::Bencher) {
    let inputs = inputs();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("thread pool");
    bencher.bench_local(|| {
        pool.install(|| tsolid::par::map(&inputs, analyze))
            .into_iter()
            .fold(f64::INFINITY, f64::min)
    });
}

#[divan::bench(sample_count = 5)]
fn extract_only_1000(bencher: divan::Bencher) {
    let inputs = inputs();
    bencher.bench_local(|| {
        inputs
            .iter()
            .map(|i| {
                RationalBezier::from_extraction(&i.m, &i.weights, &i.points)
                    .expect("valid")
                    .weights[0]
            })
            .sum::<f64>()
    });
}

#[divan::bench(sample_count = 5)]
fn gauss_jacobians_only_1000(bencher: divan::Bencher) {
    let elements: Vec<RationalBezier> = inputs()
        .iter()
        .map(|i| RationalBezier::from_extraction(&i.m, &i.weights, &i.points).expect("valid"))
        .collect();
    bencher.bench_local(|| {
        elements
            .iter()
            .map(|e| jacobian::gauss_scaled_jacobians(e)[0])
            .sum::<f64>()
    });
}

#[divan::bench(sample_count = 5)]
fn certificate_only_1000(bencher: divan::Bencher) {
    let elements: Vec<RationalBezier> = inputs()
        .iter()
        .map(|i| RationalBezier::from_extraction(&i.m, &i.weights, &i.points).expect("valid"))
        .collect();
    bencher.bench_local(|| {
        elements
            .iter()
            .filter(|e| {
                jacobian::certify(e, DEPTH).class == jacobian::CertificateClass::CertifiedPositive
            })
            .count()
    });
}

#[divan::bench(sample_count = 3)]
fn numerator_only_1000(bencher: divan::Bencher) {
    let elements: Vec<RationalBezier> = inputs()
        .iter()
        .map(|i| RationalBezier::from_extraction(&i.m, &i.weights, &i.points).expect("valid"))
        .collect();
    let boxes: u32 = elements
        .iter()
        .map(|e| jacobian::certify(e, DEPTH).boxes)
        .sum();
    eprintln!("boxes examined per 1000 elements: {boxes}");
    bencher.bench_local(|| {
        elements
            .iter()
            .map(|e| jacobian::det_numerator(e).coeffs[0])
            .sum::<f64>()
    });
}

/// The fidelity measure's two-sided sampled distance (the nearest-triangle queries that the
/// boundary fitting and `bezier.fidelity` spend most of `extract_bezier` in): egea_4500
/// against a copy of itself with every vertex moved by up to 0.2 % of the diagonal.
#[divan::bench(sample_count = 5)]
fn surface_distance_egea(bencher: divan::Bencher) {
    let path = format!(
        "{}/tests/data/meshes/paper/egea_4500.obj",
        env!("CARGO_MANIFEST_DIR")
    );
    let mesh = tsolid::io::load_mesh(std::path::Path::new(&path))
        .unwrap_or_else(|e| panic!("{path}: {e}"))
        .0;
    let diagonal = (mesh.bbox[1] - mesh.bbox[0]).length();
    let mut rng = Rng(7);
    let moved: Vec<DVec3> = mesh
        .positions
        .iter()
        .map(|&p| {
            let d = DVec3::new(rng.unit(), rng.unit(), rng.unit()) - 0.5;
            p + 0.004 * diagonal * d
        })
        .collect();
    bencher.bench(|| {
        bezier::fidelity::surface_distance(
            &moved,
            &mesh.triangles,
            &mesh.positions,
            &mesh.triangles,
        )
    });
}

/// `tspline.iga` text of the 1,000 elements (ids 0.., unit weights), streamed into memory.
fn write_iga(inputs: &[Input]) -> usize {
    use tsolid::io::iga::{write_iga_to, IgaElementRef, IgaIds};
    let ids: Vec<Vec<u32>> = inputs
        .iter()
        .map(|i| (0..i.weights.len() as u32).collect())
        .collect();
    let nodes: Vec<DVec3> = inputs
        .iter()
        .flat_map(|i| i.points.iter().copied())
        .collect();
    let weights = vec![1.0; nodes.len()];
    let elements = inputs.iter().zip(&ids).map(|(i, ids)| IgaElementRef {
        degrees: [3, 3, 3],
        nodes: IgaIds::Narrow(ids),
        operator: &i.m,
    });
    let mut out = Vec::new();
    write_iga_to(&mut out, &nodes, &weights, elements, &[]).expect("writes into memory");
    out.len()
}

/// [`write_iga`] on a pool of `threads`.
fn bench_iga(bencher: divan::Bencher, threads: usize) {
    let inputs = inputs();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    bencher.bench_local(|| pool.install(|| write_iga(&inputs)));
}

#[divan::bench(sample_count = 5)]
fn iga_write_1000_single(bencher: divan::Bencher) {
    bench_iga(bencher, 1);
}

#[divan::bench(sample_count = 5)]
fn iga_write_1000_two_threads(bencher: divan::Bencher) {
    bench_iga(bencher, 2);
}
