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

#[divan::bench(sample_count = 3, sample_size = 1)]
fn extract_bezier(bencher: divan::Bencher) {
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
    let ext = tsolid::tspline::extract(&topo, &control, &weights).expect("extract");
    eprintln!(
        "T-mesh elements: {}, {:?}",
        placement.elements().len(),
        ext.stats
    );
    bencher.bench(|| {
        tsolid::tspline::extract(
            divan::black_box(&topo),
            divan::black_box(&control),
            divan::black_box(&weights),
        )
        .expect("extract")
    });
}
