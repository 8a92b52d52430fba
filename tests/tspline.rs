//! T-spline topology kernels: worked examples of the theory note §2.3, node-kind counts,
//! tensor-product reproduction on uniform grids, IEN completeness by brute force, Bézier
//! tiling, conflict locality, and random strongly balanced refinements.

use std::collections::BTreeSet;

use proptest::prelude::*;
use tsolid::access::{Fingerprint, Fingerprinter};
use tsolid::math::cube::CubeFace;
use tsolid::tspline::{
    cube_edge_distance, Chart, NodeKind, PlacedElement, Placement, TSplineTopology,
};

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

fn uniform(level: u32) -> Vec<Leaf> {
    let m = 1u32 << level;
    let mut out = Vec::new();
    for z in 0..m {
        for y in 0..m {
            for x in 0..m {
                out.push((level, [x, y, z]));
            }
        }
    }
    out
}

/// Replaces leaf `(level, index)` by its 8 children.
fn split(leaves: &mut Vec<Leaf>, level: u32, index: [u32; 3]) {
    let pos = leaves
        .iter()
        .position(|&l| l == (level, index))
        .unwrap_or_else(|| panic!("no leaf {level} {index:?}"));
    leaves.remove(pos);
    for c in 0..8u32 {
        leaves.push((
            level + 1,
            [
                2 * index[0] + (c & 1),
                2 * index[1] + ((c >> 1) & 1),
                2 * index[2] + ((c >> 2) & 1),
            ],
        ));
    }
}

/// A tiny deterministic generator (splitmix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random refinement from the level-1 octree, then strong 2:1 balance over the
/// 26-neighbourhood.
fn balanced_random(lmax: u32, seed: u64, n_splits: usize) -> Vec<Leaf> {
    let mut rng = Rng(seed);
    let mut set: BTreeSet<Leaf> = uniform(1).into_iter().collect();
    let children = |(l, i): Leaf| {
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
    };
    for _ in 0..n_splits {
        let open: Vec<Leaf> = set.iter().copied().filter(|l| l.0 < lmax).collect();
        if open.is_empty() {
            break;
        }
        let l = open[rng.below(open.len())];
        set.remove(&l);
        set.extend(children(l));
    }
    strongly_balanced(set)
}

fn build(lmax: u32, leaves: &[Leaf], c: i64) -> TSplineTopology {
    let placement =
        Placement::from_octree_leaves(lmax, leaves, c).unwrap_or_else(|e| panic!("{e}"));
    TSplineTopology::build(&placement).unwrap_or_else(|e| panic!("{e}"))
}

fn node_id(t: &TSplineTopology, chart: Chart, position: [i64; 3]) -> usize {
    t.nodes
        .iter()
        .position(|n| n.chart == chart && n.position == position)
        .unwrap_or_else(|| panic!("no node {chart:?} {position:?}"))
}

fn element_id(t: &TSplineTopology, chart: Chart, lo: [i64; 3], hi: [i64; 3]) -> usize {
    t.placement
        .elements()
        .iter()
        .position(|e| e.chart == chart && e.lo == lo && e.hi == hi)
        .unwrap_or_else(|| panic!("no element {chart:?} {lo:?} {hi:?}"))
}

/// Cubic B-spline on 5 knots by Cox–de Boor (right-continuous spans, 0/0 := 0).
fn bspline(t: [f64; 5], x: f64) -> f64 {
    let mut n: [f64; 4] =
        std::array::from_fn(|i| if t[i] <= x && x < t[i + 1] { 1.0 } else { 0.0 });
    for p in 1..=3 {
        for i in 0..(4 - p) {
            let a = if t[i + p] > t[i] {
                (x - t[i]) / (t[i + p] - t[i]) * n[i]
            } else {
                0.0
            };
            let b = if t[i + p + 1] > t[i + 1] {
                (t[i + p + 1] - x) / (t[i + p + 1] - t[i + 1]) * n[i + 1]
            } else {
                0.0
            };
            n[i] = a + b;
        }
    }
    n[0]
}

fn basis(knots: &[[i64; 5]; 3], x: [f64; 3]) -> f64 {
    (0..3)
        .map(|k| bspline(knots[k].map(|v| v as f64), x[k]))
        .product()
}

fn random_point(e: &PlacedElement, rng: &mut Rng) -> [f64; 3] {
    std::array::from_fn(|k| {
        let s = 0.02 + 0.96 * rng.unit();
        e.lo[k] as f64 + s * (e.hi[k] - e.lo[k]) as f64
    })
}

fn element_edge_distance(t: &TSplineTopology, e: &PlacedElement) -> i64 {
    cube_edge_distance(e.lo, e.hi, t.placement.side())
}

/// Every IEN function's open support meets its element.
fn check_supports(t: &TSplineTopology) {
    for (i, (e, ien)) in t.placement.elements().iter().zip(&t.ien).enumerate() {
        assert!(!ien.is_empty(), "element {i} has no functions");
        for a in ien {
            for k in 0..3 {
                assert!(
                    a.knots[k][0] < e.hi[k] && e.lo[k] < a.knots[k][4],
                    "element {i}: node {} support misses axis {k}",
                    a.node
                );
                assert!(a.knots[k].windows(2).all(|w| w[0] <= w[1]));
            }
        }
    }
}

/// Brute force: for every cube-chart element, every regular / T-junction node whose support,
/// placed in the global frame, meets it is in its IEN, with those knots when the kept frame
/// map is the identity, or is flagged as a holonomy conflict otherwise.
fn check_ien_complete(t: &TSplineTopology) {
    for (i, e) in t.placement.elements().iter().enumerate() {
        if e.chart != Chart::Cube {
            continue;
        }
        for (id, (nd, iv)) in t.nodes.iter().zip(&t.intervals).enumerate() {
            if nd.kind.is_irregular() {
                continue;
            }
            let knots: [[i64; 5]; 3] = std::array::from_fn(|k| {
                tsolid::tspline::knots_from_intervals(nd.position[k], iv[k])
            });
            let active = (0..3).all(|k| knots[k][0] < e.hi[k] && e.lo[k] < knots[k][4]);
            let entry = t.ien[i].iter().find(|a| a.node as usize == id);
            if !active {
                continue;
            }
            let entry = entry.unwrap_or_else(|| {
                panic!("element {i} {e:?}: active node {id} {nd:?} missing from the IEN")
            });
            if entry.xform.is_identity() {
                assert_eq!(entry.knots, knots, "element {i} node {id}");
            } else {
                assert!(
                    t.holonomy
                        .iter()
                        .any(|h| h.element as usize == i && h.node as usize == id),
                    "element {i} node {id}: non-identity frame without a holonomy flag"
                );
            }
        }
    }
}

/// Bézier boxes tile every element and no knot rectangle of an active function cuts a box.
fn check_bezier(t: &TSplineTopology) {
    for (i, (e, boxes)) in t.placement.elements().iter().zip(&t.bezier).enumerate() {
        let vol = |lo: [i64; 3], hi: [i64; 3]| (0..3).map(|k| hi[k] - lo[k]).product::<i64>();
        let total: i64 = boxes.iter().map(|b| vol(b.lo, b.hi)).sum();
        assert_eq!(total, vol(e.lo, e.hi), "element {i}: boxes do not tile");
        for (j, b) in boxes.iter().enumerate() {
            assert!((0..3).all(|k| e.lo[k] <= b.lo[k] && b.lo[k] < b.hi[k] && b.hi[k] <= e.hi[k]));
            for c in &boxes[j + 1..] {
                assert!(
                    !(0..3).all(|k| b.lo[k] < c.hi[k] && c.lo[k] < b.hi[k]),
                    "element {i}: boxes overlap"
                );
            }
            for a in &t.ien[i] {
                for k in 0..3 {
                    let (u, v) = ((k + 1) % 3, (k + 2) % 3);
                    let meets = a.knots[u][0] < b.hi[u]
                        && b.lo[u] < a.knots[u][4]
                        && a.knots[v][0] < b.hi[v]
                        && b.lo[v] < a.knots[v][4];
                    for &x in &a.knots[k] {
                        assert!(
                            !(meets && b.lo[k] < x && x < b.hi[k]),
                            "element {i}: knot plane {x} of node {} cuts box {b:?}",
                            a.node
                        );
                    }
                }
            }
        }
    }
}

/// Largest |Σ N_A − 1| over random points of cube elements at L∞ distance ≥ `margin` from
/// the 12 cube edges, and the number of elements sampled.
fn partition_defect(t: &TSplineTopology, margin: i64, seed: u64) -> (f64, usize) {
    let mut rng = Rng(seed);
    let mut worst = 0.0f64;
    let mut n = 0;
    for (e, ien) in t.placement.elements().iter().zip(&t.ien) {
        if e.chart != Chart::Cube || element_edge_distance(t, e) < margin {
            continue;
        }
        n += 1;
        for _ in 0..4 {
            let x = random_point(e, &mut rng);
            let s: f64 = ien.iter().map(|a| basis(&a.knots, x)).sum();
            worst = worst.max((s - 1.0).abs());
        }
    }
    (worst, n)
}

#[test]
fn uniform_interior_node_has_uniform_knots() {
    let t = build(3, &uniform(3), 1);
    let id = node_id(&t, Chart::Cube, [4, 4, 4]);
    assert_eq!(t.nodes[id].kind, NodeKind::Regular);
    assert_eq!(t.intervals[id], [[1, 1, 1, 1]; 3]);
    let e = element_id(&t, Chart::Cube, [4, 4, 4], [5, 5, 5]);
    let a = t.ien[e]
        .iter()
        .find(|a| a.node as usize == id)
        .expect("node in IEN");
    assert_eq!(a.knots, [[2, 3, 4, 5, 6]; 3]);
    assert_eq!(t.ien[e].len(), 64);
}

#[test]
fn coarse_vertex_next_to_refined_neighbour() {
    // H = 2 units; the leaf [H,2H]×[0,H]×[0,H] relative to O = (4,4,4) is refined.
    let mut leaves = uniform(3);
    split(&mut leaves, 3, [3, 2, 2]);
    let t = build(4, &leaves, 1);
    let id = node_id(&t, Chart::Cube, [4, 4, 4]);
    assert_eq!(t.nodes[id].kind, NodeKind::Regular);
    // ξ = [−2H, −H, 0, H, 1.5H].
    assert_eq!(t.intervals[id][0], [2, 2, 2, 1]);
    assert_eq!(t.intervals[id][1], [2, 2, 2, 2]);
    assert_eq!(t.intervals[id][2], [2, 2, 2, 2]);
    let mid = node_id(&t, Chart::Cube, [7, 5, 4]);
    assert_eq!(t.nodes[mid].kind, NodeKind::FaceTJunction);
    let edge_mid = node_id(&t, Chart::Cube, [7, 4, 4]);
    assert_eq!(t.nodes[edge_mid].kind, NodeKind::EdgeTJunction);
}

#[test]
fn face_t_junction_rays() {
    // Coarse K = [4,6]×[4,6]×[4,6]; the leaf below it is refined; Q = centre of K's bottom.
    let mut leaves = uniform(3);
    split(&mut leaves, 3, [2, 2, 1]);
    let t = build(4, &leaves, 1);
    let id = node_id(&t, Chart::Cube, [5, 5, 4]);
    assert_eq!(t.nodes[id].kind, NodeKind::FaceTJunction);
    // +z enters K (H, then H above); −z runs along the fine cells' common edge (H/2, H/2).
    assert_eq!(t.intervals[id][2], [1, 1, 2, 2]);
    assert_eq!(t.intervals[id][0], [2, 1, 1, 2]);
    assert_eq!(t.intervals[id][1], [2, 1, 1, 2]);
}

#[test]
fn pillow_slab_normal_intervals() {
    for c in [1, 3] {
        let t = build(3, &uniform(3), c);
        let top = node_id(&t, Chart::Cube, [3, 3, 8]);
        assert_eq!(t.intervals[top][2], [1, 1, c, 0], "c = {c}");
        assert!(!t.nodes[top].on_boundary);
        let outer = node_id(&t, Chart::Slab(CubeFace::ZMax), [3, 3, 8 + c]);
        assert!(t.nodes[outer].on_boundary);
        assert_eq!(t.nodes[outer].kind, NodeKind::Regular);
        assert_eq!(t.intervals[outer][2], [1, c, 0, 0]);
        let bottom = node_id(&t, Chart::Cube, [3, 3, 0]);
        assert_eq!(t.intervals[bottom][2], [0, c, 1, 1]);
        // A crease node on the outer surface continues around the cube edge.
        let crease = node_id(&t, Chart::Slab(CubeFace::XMax), [8 + c, 3, 8]);
        assert_eq!(t.intervals[crease][2], [1, 1, 1, 1], "c = {c}");
    }
}

#[test]
fn uniform_grid_counts() {
    // Octree grids are dyadic: n = 2, 4, 8 (n = 1 has no regular interior at all).
    for level in 1..=3u32 {
        let n = 1usize << level;
        let t = build(level, &uniform(level), 1);
        let s = t.summary();
        assert_eq!(s.n_nodes, (n + 1).pow(3) + 6 * n * n + 2, "n = {n}");
        assert_eq!(s.n_elements, n.pow(3) + 6 * n * n);
        assert_eq!(s.kinds.partial_extraordinary_interior, 12 * (n - 1));
        assert_eq!(s.kinds.extraordinary, 8);
        assert_eq!(s.kinds.partial_extraordinary_boundary, 8);
        assert_eq!(s.kinds.edge_t_junction + s.kinds.face_t_junction, 0);
        assert_eq!(s.kinds.boundary, 6 * n * n + 2);
        // Under B0 with no T-junctions the Bézier boxes are exactly the elements.
        assert_eq!(s.n_bezier_boxes, n.pow(3) + 6 * n * n, "n = {n}");
        check_supports(&t);
        check_bezier(&t);
    }
}

#[test]
fn uniform_grid_is_the_tensor_product_b_spline_away_from_cube_edges() {
    let (lmax, c) = (3u32, 1i64);
    let t = build(lmax, &uniform(lmax), c);
    let n = t.placement.side();
    // Global knot vector per axis under B0: −c, 0, 1, …, N, N + c, clamped at both ends.
    let mut global: Vec<i64> = vec![-c];
    global.extend(0..=n);
    global.push(n + c);
    let window = |x: i64| -> [i64; 5] {
        let i = global.iter().position(|&g| g == x).expect("grid value") as i64;
        std::array::from_fn(|j| {
            global[(i + j as i64 - 2).clamp(0, global.len() as i64 - 1) as usize]
        })
    };
    let mut checked = 0;
    for (e, ien) in t.placement.elements().iter().zip(&t.ien) {
        if element_edge_distance(&t, e) < 3 {
            continue;
        }
        for a in ien {
            let p = t.nodes[a.node as usize].position;
            assert!(a.xform.is_identity());
            for k in 0..3 {
                assert_eq!(a.knots[k], window(p[k]), "node {p:?} axis {k}");
            }
            checked += 1;
        }
    }
    assert!(checked > 5_000, "{checked}");
    let (defect, sampled) = partition_defect(&t, 3, 7);
    assert!(sampled >= 60, "{sampled}");
    assert!(defect < 1e-13, "{defect}");
    check_ien_complete(&t);
}

#[test]
fn ien_contains_the_node_the_two_ring_misses() {
    // Coarse vertex O = (2,2,2) of H = 2 leaves; the leaf [H,2H]³ relative to O is refined.
    let mut leaves = uniform(2);
    split(&mut leaves, 2, [2, 2, 2]);
    let t = build(3, &leaves, 1);
    let o = node_id(&t, Chart::Cube, [2, 2, 2]);
    let e = element_id(&t, Chart::Cube, [5, 5, 5], [6, 6, 6]);
    assert!(t.ien[e].iter().any(|a| a.node as usize == o));
    // The 2-ring (nodes of elements sharing a node with e) does not contain O.
    let els = t.placement.elements();
    let e_nodes: Vec<[i64; 3]> = (0..8).map(|i| els[e].corner(i)).collect();
    let ring = els.iter().filter(|f| {
        f.chart == Chart::Cube
            && e_nodes
                .iter()
                .any(|p| (0..3).all(|k| f.lo[k] <= p[k] && p[k] <= f.hi[k]))
    });
    for f in ring {
        assert!((0..8).all(|i| f.corner(i) != [2, 2, 2]));
    }
    check_supports(&t);
    check_ien_complete(&t);
    check_bezier(&t);
}

/// Largest support width (any axis, units) of the functions in conflict on a face, over both
/// sides: a function can only disagree across a face if its support reaches from the face to
/// an extraordinary feature (it wraps around an extraordinary edge or a corner column).
fn conflict_reach(t: &TSplineTopology, c: &tsolid::tspline::FaceConflict) -> i64 {
    c.functions
        .iter()
        .flat_map(|f| {
            c.face.elements.iter().flat_map(move |&e| {
                t.ien[e as usize]
                    .iter()
                    .filter(move |a| a.node == f.node)
                    .map(|a| {
                        (0..3)
                            .map(|k| a.knots[k][4] - a.knots[k][0])
                            .max()
                            .unwrap_or(0)
                    })
            })
        })
        .max()
        .unwrap_or(0)
}

#[test]
fn conflicts_stay_near_the_irregular_features() {
    for (name, lmax, leaves) in [
        ("uniform n=4", 2, uniform(2)),
        ("uniform n=8", 3, uniform(3)),
        ("adaptive", 4, balanced_random(4, 11, 40)),
    ] {
        let t = build(lmax, &leaves, 1);
        let s = t.summary();
        eprintln!("{name}: {s:?}");
        for c in &t.conflicts {
            let reach = conflict_reach(&t, c);
            assert!(
                c.feature_distance <= reach,
                "{name}: conflict at distance {} (support width {reach}): {c:?}",
                c.feature_distance
            );
        }
        assert!(s.n_conflicting_faces > 0, "{name}");
    }
}

#[test]
fn adaptive_examples_keep_the_invariants() {
    for seed in [1u64, 2, 3] {
        let leaves = balanced_random(4, seed, 30);
        let t = build(4, &leaves, 1);
        check_supports(&t);
        check_ien_complete(&t);
        check_bezier(&t);
        let (defect, sampled) = partition_defect(&t, 6, seed);
        eprintln!(
            "seed {seed}: {:?} pu defect {defect:e} over {sampled}",
            t.summary()
        );
    }
}

#[test]
fn build_is_deterministic_across_thread_counts() {
    let leaves = balanced_random(4, 5, 25);
    let placement = Placement::from_octree_leaves(4, &leaves, 1).expect("valid");
    let hash = |threads: usize| {
        let pool = tsolid::par::thread_pool(threads).expect("pool");
        let t = pool.install(|| TSplineTopology::build(&placement).expect("build"));
        let mut h = Fingerprinter::new();
        t.fingerprint(&mut h);
        h.finish()
    };
    assert_eq!(hash(1), hash(2));
}

#[test]
fn invalid_octrees_are_rejected() {
    use tsolid::tspline::TSplineError;
    let mut leaves = uniform(1);
    leaves.pop();
    assert!(matches!(
        Placement::from_octree_leaves(1, &leaves, 1),
        Err(TSplineError::NotATiling { .. })
    ));
    let mut leaves = uniform(1);
    split(&mut leaves, 1, [0, 0, 0]);
    split(&mut leaves, 2, [1, 1, 1]);
    assert!(matches!(
        Placement::from_octree_leaves(3, &leaves, 1),
        Err(TSplineError::NotBalanced { .. })
    ));
    assert!(matches!(
        Placement::from_octree_leaves(1, &uniform(1), 0),
        Err(TSplineError::PillowThickness { .. })
    ));
    let mut leaves = uniform(1);
    leaves.push((1, [0, 0, 0]));
    assert!(matches!(
        Placement::from_octree_leaves(1, &leaves, 1),
        Err(TSplineError::Overlap { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]
    #[test]
    fn random_balanced_refinements_keep_the_invariants(seed in 0u64..1_000_000, splits in 1usize..25) {
        let leaves = balanced_random(3, seed, splits);
        let t = build(3, &leaves, 1);
        check_supports(&t);
        check_ien_complete(&t);
        check_bezier(&t);
        for c in &t.conflicts {
            prop_assert!(c.feature_distance <= conflict_reach(&t, c));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Extraction (Step A), reconciliation (Step C) and the extracted rational T-spline.

use glam::DVec3;
use tsolid::bezier::jacobian::{certify, gauss_scaled_jacobians};
use tsolid::bezier::CertificateClass;
use tsolid::progress::NoProgress;
use tsolid::tspline::{
    apply_xform, bezier_faces, extract, extract_with, node_sources, polynomial_jet, Extraction,
    NodeSource, ZoneSplit,
};

fn leaf_children((l, i): Leaf) -> impl Iterator<Item = Leaf> {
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

/// Refines from the uniform level-`base` octree every leaf whose closed unit-cube box meets `target`
/// (lo, hi in [0,1]) down to `lmax`, then enforces the strong 2:1 balance.
fn toward(base: u32, lmax: u32, target: impl Fn([f64; 3], [f64; 3]) -> bool) -> Vec<Leaf> {
    let mut set: BTreeSet<Leaf> = uniform(base).into_iter().collect();
    loop {
        let split: Vec<Leaf> = set
            .iter()
            .copied()
            .filter(|&(l, i)| {
                let s = 1.0 / f64::from(1u32 << l);
                l < lmax && target(i.map(|v| f64::from(v) * s), i.map(|v| f64::from(v + 1) * s))
            })
            .collect();
        if split.is_empty() {
            break;
        }
        for l in split {
            set.remove(&l);
            set.extend(leaf_children(l));
        }
    }
    strongly_balanced(set)
}

/// The test meshes of the extraction (built once per test binary): uniform n = 4, 8 and
/// adaptive ones refined from n = 8 toward a corner and a face, and from n = 4 toward an edge.
fn extraction_meshes() -> &'static [(&'static str, TSplineTopology)] {
    static MESHES: std::sync::OnceLock<Vec<(&'static str, TSplineTopology)>> =
        std::sync::OnceLock::new();
    MESHES.get_or_init(|| {
        vec![
            ("uniform n=4", build(2, &uniform(2), 1)),
            ("uniform n=8", build(3, &uniform(3), 1)),
            (
                "corner",
                build(4, &toward(3, 4, |lo, _| lo.iter().all(|&v| v == 0.0)), 1),
            ),
            (
                "edge",
                build(3, &toward(2, 3, |lo, _| lo[0] == 0.0 && lo[1] == 0.0), 1),
            ),
            ("face", build(4, &toward(3, 4, |_, hi| hi[2] == 1.0), 1)),
        ]
    })
}

/// Identity-like control points (unit-cube coordinates; pillow copies pushed out by c),
/// optionally perturbed, and weights (1 or random in [0.5, 1.5]).
fn controls(t: &TSplineTopology, perturb: bool, seed: u64) -> (Vec<DVec3>, Vec<f64>) {
    let n = t.placement.side() as f64;
    let mut rng = Rng(seed);
    let mut pts = Vec::new();
    let mut w = Vec::new();
    let c = t.placement.c_units() as f64 / n;
    for (nd, src) in t.nodes.iter().zip(node_sources(t)) {
        // Cube nodes at their position; a pillow copy outside its octree node along the sum of
        // the outward normals of the cube faces through that node (1 on a face, 2 on a cube
        // edge, 3 at a corner).
        let mut p = DVec3::from_array(nd.position.map(|v| v as f64 / n));
        if let NodeSource::PillowCopy(k) = src {
            let key = DVec3::from_array(k.map(|v| f64::from(v) / n));
            let normal = DVec3::from_array(std::array::from_fn(|a| {
                if k[a] == 0 {
                    -1.0
                } else if f64::from(k[a]) == n {
                    1.0
                } else {
                    0.0
                }
            }));
            p = key + normal * c;
        }
        if perturb {
            p += DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5) * (0.2 / n);
            w.push(0.5 + rng.unit());
        } else {
            w.push(1.0);
        }
        pts.push(p);
    }
    (pts, w)
}

fn diag(t: &TSplineTopology) -> f64 {
    let n = t.placement.side() as f64;
    3f64.sqrt() * (1.0 + 2.0 * t.placement.c_units() as f64 / n)
}

/// Largest geometry and function-trace jumps over all Bézier faces (5×5 interior samples).
fn face_jumps(
    t: &TSplineTopology,
    ext: &Extraction,
    weights: &[f64],
    functions: bool,
) -> (f64, f64, usize) {
    let faces = bezier_faces(t, ext);
    let (mut gx, mut gf) = (0.0f64, 0.0f64);
    for f in &faces {
        let [e0, e1] = f.elements.map(|e| &ext.elements[e as usize]);
        let inv = f.xform.inverse();
        let a = f.axis as usize;
        let (u, v) = ((a + 1) % 3, (a + 2) % 3);
        for i in 0..5 {
            for j in 0..5 {
                let mut p = [f.lo[a] as f64; 3];
                p[u] = f.lo[u] as f64 + (i as f64 + 0.5) / 5.0 * (f.hi[u] - f.lo[u]) as f64;
                p[v] = f.lo[v] as f64 + (j as f64 + 0.5) / 5.0 * (f.hi[v] - f.lo[v]) as f64;
                let s0 = e0.local(p);
                let s1 = e1.local(apply_xform(&inv, p));
                let (x0, x1) = (e0.bezier.eval(s0), e1.bezier.eval(s1));
                gx = gx.max((x0 - x1).length());
                if !functions {
                    continue;
                }
                let (r0, r1) = (
                    e0.rational_basis(s0, weights),
                    e1.rational_basis(s1, weights),
                );
                let mut vals: Vec<(u32, f64)> = e0.functions.iter().copied().zip(r0).collect();
                vals.extend(e1.functions.iter().copied().zip(r1.into_iter().map(|x| -x)));
                vals.sort_by_key(|x| x.0);
                let mut k = 0;
                while k < vals.len() {
                    let mut s = vals[k].1;
                    let mut m = k + 1;
                    while m < vals.len() && vals[m].0 == vals[k].0 {
                        s += vals[m].1;
                        m += 1;
                    }
                    gf = gf.max(s.abs());
                    k = m;
                }
            }
        }
    }
    (gx / diag(t), gf, faces.len())
}

#[test]
fn extraction_is_watertight_with_partition_of_unity() {
    for (name, t) in extraction_meshes() {
        for (perturb, split) in [
            (false, ZoneSplit::Nested),
            (true, ZoneSplit::Nested),
            (false, ZoneSplit::Conforming),
            (true, ZoneSplit::Conforming),
        ] {
            let (c, w) = controls(t, perturb, 3);
            let ext = extract_with(t, &c, &w, usize::MAX, split, &NoProgress)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let st = ext.stats;
            eprintln!("{name} perturbed={perturb}: {st:?}");
            assert_eq!(st.zone_split, split);
            assert!(st.max_frozen_jump < 1e-12, "{name}: {st:?}");
            assert!(st.max_zone_jump < 1e-12, "{name}: {st:?}");
            assert!(st.n_reconciled > 0 && st.n_reconciled <= st.n_bezier);
            // The nested split keeps hanging faces (their fine sides constrained); the
            // conforming one has none.
            if split == ZoneSplit::Conforming {
                assert_eq!(st.n_constrained_slots, 0, "{name}");
            }
            let mut rng = Rng(17);
            let (mut pu, mut repro, mut checked) = (0.0f64, 0.0f64, 0usize);
            for b in &ext.elements {
                let e = &t.placement.elements()[b.element as usize];
                for _ in 0..2 {
                    let s = DVec3::new(rng.unit(), rng.unit(), rng.unit()) * 0.96 + 0.02;
                    let r = b.rational_basis(s, &w);
                    pu = pu.max((r.iter().sum::<f64>() - 1.0).abs());
                    if b.reconciled {
                        continue;
                    }
                    let u: [f64; 3] =
                        std::array::from_fn(|k| b.lo[k] as f64 + s[k] * (b.hi[k] - b.lo[k]) as f64);
                    let nb = b.basis(s);
                    for (a, v) in b.functions.iter().zip(nb) {
                        let entry = t.ien[b.element as usize]
                            .iter()
                            .find(|x| x.node == *a)
                            .expect("row of an IEN function");
                        repro = repro.max((basis(&entry.knots, u) - v).abs());
                        checked += 1;
                    }
                    let _ = e;
                }
            }
            assert!(pu < 1e-12, "{name}: partition of unity {pu:e}");
            assert!(repro < 1e-12, "{name}: basis reproduction {repro:e}");
            // Function traces with the random weights (they do not depend on the points).
            let (gx, gf, nf) = face_jumps(t, &ext, &w, perturb);
            eprintln!(
                "{name}: {nf} faces, geometry jump {gx:e}, function jump {gf:e}, {checked} reproduced values"
            );
            assert!(gx < 1e-12, "{name}: geometry gap {gx:e}");
            assert!(gf < 1e-12, "{name}: function trace gap {gf:e}");
        }
    }
}

/// Derivatives of a row polynomial in parametric units, mapped to side 0's frame and scaled
/// by side 0's extents: (value, h·gradient, h h·Hessian).
fn jet_in_frame0(
    row: &[f64],
    s: DVec3,
    ext: [f64; 3],
    to0: &tsolid::tspline::Xform,
    h0: [f64; 3],
) -> [f64; 13] {
    let (v, g, h) = polynomial_jet(row, s);
    let mut out = [0.0; 13];
    out[0] = v;
    for k in 0..3 {
        let j = to0.perm[k] as usize;
        let sk = f64::from(to0.sign[k]);
        out[1 + k] = sk * g[j] / ext[j] * h0[k];
        for l in 0..3 {
            let m = to0.perm[l] as usize;
            let sl = f64::from(to0.sign[l]);
            out[4 + 3 * k + l] = sk * sl * h[j][m] / (ext[j] * ext[m]) * h0[k] * h0[l];
        }
    }
    out
}

#[test]
fn c2_outside_the_reconciled_zone() {
    for ((name, t), split) in extraction_meshes()
        .iter()
        .flat_map(|m| [(m, ZoneSplit::Nested), (m, ZoneSplit::Conforming)])
    {
        let (c, w) = controls(t, true, 5);
        let ext = extract_with(t, &c, &w, usize::MAX, split, &NoProgress)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let faces = bezier_faces(t, &ext);
        let (mut worst, mut n_faces) = (0.0f64, 0usize);
        for f in &faces {
            let [e0, e1] = f.elements.map(|e| &ext.elements[e as usize]);
            if e0.reconciled || e1.reconciled {
                continue;
            }
            n_faces += 1;
            let inv = f.xform.inverse();
            let a = f.axis as usize;
            let (u, v) = ((a + 1) % 3, (a + 2) % 3);
            for (i, j) in [(0.2, 0.3), (0.5, 0.5), (0.8, 0.7)] {
                let mut p = [f.lo[a] as f64; 3];
                p[u] = f.lo[u] as f64 + i * (f.hi[u] - f.lo[u]) as f64;
                p[v] = f.lo[v] as f64 + j * (f.hi[v] - f.lo[v]) as f64;
                let (s0, s1) = (e0.local(p), e1.local(apply_xform(&inv, p)));
                let h0 = e0.extent();
                let id = tsolid::tspline::Xform::IDENTITY;
                let mut ids: Vec<u32> = e0.functions.iter().chain(&e1.functions).copied().collect();
                ids.sort_unstable();
                ids.dedup();
                for a_id in ids {
                    let jet = |el: &tsolid::tspline::BezierElement, s, xf| {
                        el.functions
                            .binary_search(&a_id)
                            .map(|r| {
                                jet_in_frame0(
                                    &el.operator[r * 64..(r + 1) * 64],
                                    s,
                                    el.extent(),
                                    xf,
                                    h0,
                                )
                            })
                            .unwrap_or([0.0; 13])
                    };
                    let (j0, j1) = (jet(e0, s0, &id), jet(e1, s1, &f.xform));
                    let scale = j0.iter().chain(&j1).fold(1e-300f64, |m, x| m.max(x.abs()));
                    for q in 0..13 {
                        worst = worst.max((j0[q] - j1[q]).abs() / scale.max(1e-3));
                    }
                }
            }
        }
        eprintln!(
            "{name}: {n_faces} of {} Bézier faces outside the zone, {} of {} Bézier elements reconciled, worst C2 jump {worst:e}",
            faces.len(),
            ext.stats.n_reconciled,
            ext.stats.n_bezier
        );
        assert!(worst < 1e-9, "{name}: C2 jump {worst:e}");
        if ext.stats.n_reconciled < ext.stats.n_bezier {
            assert!(n_faces > 0, "{name}: no face outside the zone");
        }
    }
}

/// Greville abscissae (t1 + t2 + t3)/3 of every node's canonical knot vectors, in unit-cube
/// coordinates.
fn greville(t: &TSplineTopology) -> Vec<DVec3> {
    let n = t.placement.side() as f64;
    t.nodes
        .iter()
        .zip(&t.intervals)
        .map(|(nd, iv)| {
            DVec3::from_array(std::array::from_fn(|k| {
                let kn = tsolid::tspline::knots_from_intervals(nd.position[k], iv[k]);
                (kn[1] + kn[2] + kn[3]) as f64 / 3.0 / n
            }))
        })
        .collect()
}

#[test]
fn linear_parametric_reproduction_in_the_cube_chart() {
    for (name, t) in extraction_meshes() {
        let n = t.placement.side() as f64;
        // Control points at the Greville points: a node next to a level change, or a slab node
        // under the B0 boundary, is not its own Greville point.
        let c = greville(t);
        let w = vec![1.0; t.nodes.len()];
        let ext = extract(t, &c, &w).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut rng = Rng(23);
        // Linear precision holds where the basis is standard (Σ N_A = 1, theory §6.7); report
        // the non-standard elements separately.
        let (mut worst, mut worst_ns, mut checked, mut nonstandard) =
            (0.0f64, 0.0f64, 0usize, 0usize);
        let mut far_nonstandard = 0.0f64;
        for b in &ext.elements {
            if b.reconciled || b.chart != Chart::Cube {
                continue;
            }
            checked += 1;
            let defect = b
                .bezier
                .weights
                .iter()
                .fold(0.0f64, |m, &x| m.max((x - 1.0).abs()));
            nonstandard += usize::from(defect > 1e-13);
            if defect > 1e-13 {
                // Distance to the cube edges in units of the widest support over the
                // element: ≤ 1 means some active function reaches an extraordinary edge.
                let el = &t.placement.elements()[b.element as usize];
                let reach = t.ien[b.element as usize]
                    .iter()
                    .flat_map(|a| (0..3).map(|k| a.knots[k][4] - a.knots[k][0]))
                    .max()
                    .unwrap_or(1);
                far_nonstandard =
                    far_nonstandard.max(element_edge_distance(t, el) as f64 / reach as f64);
            }
            for _ in 0..3 {
                let s = DVec3::new(rng.unit(), rng.unit(), rng.unit());
                let u = DVec3::from_array(std::array::from_fn(|k| {
                    (b.lo[k] as f64 + s[k] * (b.hi[k] - b.lo[k]) as f64) / n
                }));
                let err = (b.bezier.eval(s) - u).length();
                if defect > 1e-13 {
                    worst_ns = worst_ns.max(err);
                } else {
                    worst = worst.max(err);
                }
            }
        }
        eprintln!(
            "{name}: {checked} cube-chart elements outside the zone, identity error {worst:e}; {nonstandard} non-standard (Σ N ≠ 1) with error {worst_ns:e}, at most {far_nonstandard} support widths from a cube edge"
        );
        assert!(worst < 1e-12, "{name}: {worst:e}");
        // Σ N ≠ 1 only where a support reaches an extraordinary edge (the missing corner
        // column of a valence-3 edge and the mirror rule), never in the bulk of the cube.
        assert!(
            far_nonstandard <= 1.0,
            "{name}: a non-standard element {far_nonstandard} support widths from the cube edges ({nonstandard} of {checked})"
        );
        if ext.stats.n_reconciled < ext.stats.n_bezier {
            assert!(checked > 0, "{name}");
        }
    }
}

#[test]
fn identity_like_geometry_is_certified_positive_outside_the_zone() {
    for (name, t) in extraction_meshes() {
        let (c, w) = controls(t, false, 0);
        let ext = extract(t, &c, &w).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut min_sj = f64::INFINITY;
        // [outside, zone] × [positive, not certified, inverted]
        let mut counts = [[0usize; 3]; 2];
        for (i, b) in ext.elements.iter().enumerate() {
            let cert = certify(&b.bezier, 1);
            let class = match cert.class {
                CertificateClass::CertifiedPositive => 0,
                CertificateClass::NotCertified => 1,
                CertificateClass::ProvenInverted => 2,
            };
            counts[usize::from(b.reconciled)][class] += 1;
            if !b.reconciled {
                assert_eq!(
                    class, 0,
                    "{name}: Bézier element {i} (T-mesh {}, {:?} {:?}..{:?}): {cert:?}",
                    b.element, b.chart, b.lo, b.hi
                );
                min_sj = gauss_scaled_jacobians(&b.bezier)
                    .iter()
                    .fold(min_sj, |m, &x| m.min(x));
            }
        }
        eprintln!(
            "{name}: certificate [positive, not certified, inverted] outside the zone {:?}, in the zone {:?}; min Gauss scaled Jacobian outside {min_sj:.4}",
            counts[0], counts[1]
        );
        if ext.stats.n_reconciled < ext.stats.n_bezier {
            assert!(counts[0][0] > 0 && min_sj > 0.0, "{name}");
        }
        // Without wound-around images in the IENs the averaged zone functions sit where
        // their control points are: no zone element is inverted either (before: 120 of 760
        // on the uniform 8³ octree).
        assert_eq!(counts[1][2], 0, "{name}: inverted zone elements");
    }
}

#[test]
fn node_sources_point_at_octree_nodes() {
    let t = build(2, &toward(1, 2, |lo, _| lo[0] == 0.0 && lo[1] == 0.0), 2);
    let n = t.placement.side();
    let src = node_sources(&t);
    let octree: BTreeSet<[u32; 3]> = src
        .iter()
        .filter_map(|s| match s {
            NodeSource::Octree(k) => Some(*k),
            NodeSource::PillowCopy(_) => None,
        })
        .collect();
    let mut copies = BTreeSet::new();
    for (nd, s) in t.nodes.iter().zip(&src) {
        match (nd.chart, s) {
            (Chart::Cube, NodeSource::Octree(k)) => {
                assert_eq!(k.map(i64::from), nd.position)
            }
            (Chart::Slab(f), NodeSource::PillowCopy(k)) => {
                let a = f.axis();
                assert_eq!(i64::from(k[a]), if f.side() == 1 { n } else { 0 });
                assert!(octree.contains(k), "copy of a missing octree node {k:?}");
                assert!(nd.on_boundary);
                copies.insert(*k);
            }
            other => panic!("{other:?}"),
        }
    }
    // Every octree node on the cube surface has exactly one pillow copy.
    let surface = octree
        .iter()
        .filter(|k| k.iter().any(|&v| v == 0 || i64::from(v) == n))
        .count();
    assert_eq!(copies.len(), surface);
    assert_eq!(t.nodes.len(), octree.len() + copies.len());
}

#[test]
fn extraction_is_deterministic_across_thread_counts() {
    let t = build(3, &toward(2, 3, |lo, _| lo[2] == 0.0 && lo[0] == 0.0), 1);
    let (c, w) = controls(&t, true, 9);
    let hash = |threads: usize| {
        let pool = tsolid::par::thread_pool(threads).expect("pool");
        let ext = pool.install(|| extract(&t, &c, &w).expect("extract"));
        let mut h = Fingerprinter::new();
        for b in &ext.elements {
            h.u64(u64::from(b.element));
            for &a in &b.functions {
                h.u64(u64::from(a));
            }
            for x in b.operator.iter().chain(&b.bezier.weights) {
                h.u64(x.to_bits());
            }
        }
        h.finish()
    };
    assert_eq!(hash(1), hash(2));
}

/// The Bézier budget: one element fewer than the extraction makes is the named error, found
/// before any operator is built; exactly as many is the same extraction as no budget.
#[test]
fn the_bezier_budget_stops_the_extraction_with_the_count_so_far() {
    use tsolid::progress::NoProgress;
    use tsolid::tspline::{extract_with_progress, TSplineError};
    for (name, t) in extraction_meshes() {
        let (c, w) = controls(t, false, 3);
        let ext = extract(t, &c, &w).unwrap_or_else(|e| panic!("{name}: {e}"));
        let n = ext.stats.n_bezier;
        let exact = extract_with_progress(t, &c, &w, n, &NoProgress)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(exact, ext, "{name}");
        match extract_with_progress(t, &c, &w, n - 1, &NoProgress) {
            Err(e @ TSplineError::TooManyBezier { at_least, max, .. }) => {
                assert!(
                    at_least > max && at_least <= n && max == n - 1,
                    "{name}: {e}"
                );
                let text = e.to_string();
                assert!(
                    text.contains("spline.max_bezier_elements"),
                    "{name}: {text}"
                );
            }
            other => panic!("{name}: {other:?}"),
        }
    }
}
