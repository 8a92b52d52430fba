//! Knot inference + IEN + Bézier cells on an adaptive pillowed octree (sphere-refined,
//! strongly balanced), about 6k elements.

use std::collections::BTreeSet;

use tsolid::tspline::{Placement, TSplineTopology};

type Leaf = (u32, [u32; 3]);

/// The coarsest strongly 2:1-balanced refinement of the tiling `set` (the library's
/// `Octree::balance`), in (level, index) order.
fn strongly_balanced(set: BTreeSet<Leaf>) -> Vec<Leaf> {
    let mut tree = tsolid::octree::Octree::from_leaves(set.into_iter().map(|(l, ijk)| {
        tsolid::octree::CellKey {
            level: l as u8,
            ijk,
        }
    }));
    tree.balance();
    let out: BTreeSet<Leaf> = tree
        .sorted_leaves()
        .into_iter()
        .map(|k| (u32::from(k.level), k.ijk))
        .collect();
    out.into_iter().collect()
}

fn children((l, i): Leaf) -> impl Iterator<Item = Leaf> {
    (0..8u32).map(move |c| {
        (
            l + 1,
            [
                2 * i[0] + (c & 1),
                2 * i[1] + ((c >> 1) & 1),
                2 * i[2] + ((c >> 2) & 1),
            ],
        )
    })
}

/// Refines every leaf crossed by the sphere |x − ½| = r (unit cube) down to `lmax`, then
/// enforces the strong 2:1 balance.
fn sphere_octree(lmax: u32, r: f64) -> Vec<Leaf> {
    let mut set: BTreeSet<Leaf> = [(0, [0, 0, 0])].into_iter().collect();
    loop {
        let split: Vec<Leaf> = set
            .iter()
            .copied()
            .filter(|&(l, i)| {
                let s = 1.0 / f64::from(1u32 << l);
                let lo = i.map(|v| f64::from(v) * s - 0.5);
                let near = (0..3)
                    .map(|k| (lo[k].max(-lo[k] - s).max(0.0)).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let far = (0..3)
                    .map(|k| lo[k].abs().max((lo[k] + s).abs()).powi(2))
                    .sum::<f64>()
                    .sqrt();
                l < lmax && near <= r && r <= far
            })
            .collect();
        if split.is_empty() {
            break;
        }
        for l in split {
            set.remove(&l);
            set.extend(children(l));
        }
    }
    strongly_balanced(set)
}

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn build_topology(bencher: divan::Bencher) {
    let leaves = sphere_octree(5, 0.3);
    let placement = Placement::from_octree_leaves(5, &leaves, 1).expect("valid octree");
    eprintln!("elements: {}", placement.elements().len());
    bencher.bench(|| TSplineTopology::build(divan::black_box(&placement)).expect("build"));
}

/// The sphere octree's T-spline with its nodes' parametric positions as control points (the
/// unit cube), unit weights, and the finest level's number of cells per side.
fn sphere_spline() -> (TSplineTopology, Vec<glam::DVec3>, Vec<f64>, f64) {
    let leaves = sphere_octree(5, 0.3);
    let placement = Placement::from_octree_leaves(5, &leaves, 1).expect("valid octree");
    let topo = TSplineTopology::build(&placement).expect("build");
    let n = placement.side() as f64;
    let control: Vec<glam::DVec3> = topo
        .nodes
        .iter()
        .map(|nd| glam::DVec3::from_array(nd.position.map(|v| v as f64 / n)))
        .collect();
    let weights = vec![1.0; topo.nodes.len()];
    eprintln!("T-mesh elements: {}", placement.elements().len());
    (topo, control, weights, n)
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn extract_bezier(bencher: divan::Bencher) {
    let (topo, control, weights, _) = sphere_spline();
    let ext = tsolid::tspline::extract(&topo, &control, &weights).expect("extract");
    eprintln!("{:?}", ext.stats);
    bencher.bench(|| {
        tsolid::tspline::extract(
            divan::black_box(&topo),
            divan::black_box(&control),
            divan::black_box(&weights),
        )
        .expect("extract")
    });
}

/// [`extract_bezier`] with the conforming split of the zone (the scheme before the nested
/// default).
#[divan::bench(sample_count = 3, sample_size = 1)]
fn extract_bezier_conforming(bencher: divan::Bencher) {
    use tsolid::tspline::{extract_with, ZoneSplit};
    let (topo, control, weights, _) = sphere_spline();
    let run = |topo: &TSplineTopology| {
        extract_with(
            topo,
            &control,
            &weights,
            usize::MAX,
            ZoneSplit::Conforming,
            &tsolid::progress::NoProgress,
        )
        .expect("extract")
    };
    eprintln!("{:?}", run(&topo).stats);
    bencher.bench(|| run(divan::black_box(&topo)));
}

/// The global untangling of the spline's control points ([`tsolid::bezier::untangle`]) on
/// the extracted sphere octree with every interior control point displaced by a
/// deterministic ±1.5 of the finest element size (692 of the 13,856 Bézier elements fold):
/// continuation rounds of 10 L-BFGS iterations over every element (the first untangles all).
#[divan::bench(sample_count = 3, sample_size = 1)]
fn untangle_spline(bencher: divan::Bencher) {
    use tsolid::bezier::untangle::{untangle_control_points, SplineUntangle};
    let (topo, mut control, weights, n) = sphere_spline();
    let ext = tsolid::tspline::extract(&topo, &control, &weights).expect("extract");
    let interior: Vec<bool> = control
        .iter()
        .map(|p| p.min_element() > 1e-9 && p.max_element() < 1.0 - 1e-9)
        .collect();
    // A fixed pseudo-random displacement per node (splitmix64).
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for (p, &free) in control.iter_mut().zip(&interior) {
        let d = glam::DVec3::new(next(), next(), next()) * (1.5 / n);
        if free {
            *p += d;
        }
    }
    let cells = tsolid::bezier::optimize::cells(&ext.elements);
    let incident = tsolid::bezier::optimize::incidence(&cells, control.len());
    let cfg = SplineUntangle {
        max_rounds: 3,
        iterations: 10,
        theta: 0.1,
        target: 1.0,
        patience: 10,
        net_weight: 0.0,
    };
    let first = untangle_control_points(
        &cells,
        &weights,
        &mut control.clone(),
        &interior,
        &incident,
        None,
        &cfg,
    );
    eprintln!("Bézier elements: {}, {first:?}", cells.len());
    bencher.bench(|| {
        let mut c = control.clone();
        untangle_control_points(
            divan::black_box(&cells),
            &weights,
            &mut c,
            &interior,
            &incident,
            None,
            &cfg,
        )
    });
}
