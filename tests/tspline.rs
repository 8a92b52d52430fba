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
    loop {
        let mut to_split = BTreeSet::new();
        for &(l, i) in &set {
            let m = 1i64 << l;
            for off in 0..27 {
                let d = [off % 3 - 1, (off / 3) % 3 - 1, off / 9 - 1];
                let q: [i64; 3] = std::array::from_fn(|k| i64::from(i[k]) + d[k]);
                if q.iter().any(|&v| v < 0 || v >= m) {
                    continue;
                }
                for lv in (0..l).rev() {
                    let key = (lv, q.map(|v| (v >> (l - lv)) as u32));
                    if set.contains(&key) {
                        if lv + 1 < l {
                            to_split.insert(key);
                        }
                        break;
                    }
                }
            }
        }
        if to_split.is_empty() {
            break;
        }
        for l in to_split {
            set.remove(&l);
            set.extend(children(l));
        }
    }
    set.into_iter().collect()
}

fn build(lmax: u32, leaves: &[Leaf], c: i64) -> TSplineTopology {
    let placement = Placement::from_octree_leaves(lmax, leaves, c).unwrap_or_else(|e| panic!("{e}"));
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
    let mut n: [f64; 4] = std::array::from_fn(|i| {
        if t[i] <= x && x < t[i + 1] {
            1.0
        } else {
            0.0
        }
    });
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
        std::array::from_fn(|j| global[(i + j as i64 - 2).clamp(0, global.len() as i64 - 1) as usize])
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
            let els = t.placement.elements();
            let h = c
                .face
                .elements
                .iter()
                .map(|&e| els[e as usize].max_extent())
                .max()
                .unwrap_or(0);
            assert!(
                c.feature_distance <= 3 * h,
                "{name}: conflict at distance {} (h = {h}): {c:?}",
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
        eprintln!("seed {seed}: {:?} pu defect {defect:e} over {sampled}", t.summary());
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
            let h = c.face.elements.iter().map(|&e| t.placement.elements()[e as usize].max_extent()).max().unwrap_or(0);
            prop_assert!(c.feature_distance <= 3 * h);
        }
    }
}

