//! Integration tests of the §3.3 quality kernels: pillowing, smoothing, optimisation, virtual
//! hexes, determinism across thread counts.

use std::collections::BTreeMap;

use glam::{DMat3, DVec3};
use tsolid::math::hex::{EDGES, FACES};
use tsolid::math::jacobian::min_scaled_jacobian;
use tsolid::quality::pillow::conforming_boundary_faces;
use tsolid::quality::{
    optimize, pillow, smooth, BoundaryFace, ElementHanging, FixedNodes, HexMesh, NodeConstraint,
    NodeMotion, OptimizeConfig, PillowConfig, PillowEdge, QualityTopology, SmoothConfig,
};

/// splitmix64: a fixed-seed generator for reproducible perturbations.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.next_f64() - 1.0)
    }
}

/// Nodes on an axis-aligned box slide on its faces, along its edges, and stay at its corners.
struct BoxSurface {
    lo: DVec3,
    hi: DVec3,
    pinned: Vec<[Option<f64>; 3]>,
}

impl BoxSurface {
    fn new(pos: &[DVec3], lo: DVec3, hi: DVec3) -> BoxSurface {
        let pinned = pos
            .iter()
            .map(|p| {
                std::array::from_fn(|a| {
                    if (p[a] - lo[a]).abs() < 1e-12 {
                        Some(lo[a])
                    } else if (p[a] - hi[a]).abs() < 1e-12 {
                        Some(hi[a])
                    } else {
                        None
                    }
                })
            })
            .collect();
        BoxSurface { lo, hi, pinned }
    }
    fn on_surface(&self, p: DVec3) -> bool {
        (0..3).any(|a| p[a] == self.lo[a] || p[a] == self.hi[a])
    }
}

impl NodeConstraint for BoxSurface {
    fn motion(&self, node: u32) -> NodeMotion {
        match self.pinned[node as usize].iter().flatten().count() {
            0 => NodeMotion::Free,
            1 => NodeMotion::Surface,
            2 => NodeMotion::Curve,
            _ => NodeMotion::Fixed,
        }
    }
    fn frame(&self, node: u32, _pos: DVec3) -> DMat3 {
        let pin = self.pinned[node as usize];
        let mut axes: Vec<DVec3> = Vec::new();
        for (a, p) in pin.iter().enumerate() {
            if p.is_none() {
                axes.push(DVec3::AXES[a]);
            }
        }
        for (a, p) in pin.iter().enumerate() {
            if p.is_some() {
                axes.push(DVec3::AXES[a]);
            }
        }
        // Keep the frame right-handed (only orthonormality matters to the kernels).
        DMat3::from_cols(axes[0], axes[1], axes[2])
    }
    fn project(&self, node: u32, _from: DVec3, to: DVec3) -> Option<DVec3> {
        let mut p = to;
        for (a, v) in self.pinned[node as usize].iter().enumerate() {
            if let Some(v) = v {
                p[a] = *v;
            }
        }
        Some(p)
    }
}

fn all_positive(topo: &QualityTopology, pos: &[DVec3]) -> f64 {
    (0..topo.vhex.len())
        .map(|v| topo.vhex.min_scaled_jacobian(v, pos))
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn pillow_counts_on_uniform_grids() {
    for n in 1..=5usize {
        let mesh = HexMesh::grid(n, 1.0);
        let boundary = conforming_boundary_faces(&mesh.hexes);
        assert_eq!(boundary.len(), 6 * n * n);
        let r = pillow(&mesh, &boundary, &PillowConfig::paper_defaults()).expect("pillows");
        let nn = n + 1;
        assert_eq!(
            r.mesh.positions.len(),
            nn * nn * nn + 6 * n * n + 2,
            "n = {n}"
        );
        assert_eq!(r.mesh.hexes.len(), n * n * n + 6 * n * n, "n = {n}");
        assert_eq!(r.copy_of.len(), 6 * n * n + 2);
        assert_eq!(r.normal_edges.len(), 6 * n * n + 2);
        assert_eq!(r.inverted, 0);
        assert_eq!(r.shrink_rounds, 0, "a uniform grid needs no shrink");
        assert_eq!(r.c, PillowConfig::paper_defaults().c);
        // Copies keep the surface positions.
        for (i, &orig) in r.copy_of.iter().enumerate() {
            assert_eq!(
                r.mesh.positions[n_old(&mesh) + i],
                mesh.positions[orig as usize]
            );
        }
        // The new boundary is exactly the top faces of the pillow hexes, every element has at
        // most one boundary face.
        let new_boundary = conforming_boundary_faces(&r.mesh.hexes);
        let mut listed = r.boundary.clone();
        listed.sort_unstable();
        assert_eq!(new_boundary, listed);
        let mut per_hex = vec![0u32; r.mesh.hexes.len()];
        for bf in &new_boundary {
            per_hex[bf.hex as usize] += 1;
        }
        assert!(per_hex.iter().all(|&k| k <= 1));
        // All scaled Jacobians positive; the old elements keep J_s ≥ 0.5 on a grid.
        let topo = QualityTopology::from_mesh(&r.mesh).expect("valid");
        let worst = all_positive(&topo, &r.mesh.positions);
        assert!(worst > 0.3, "n = {n}: worst {worst}");
        // Old cube corners: 4 hexes (1 octree + 3 pillow); their copies A'..H' touch 3
        // boundary faces.
        let corners: Vec<u32> = r
            .copy_of
            .iter()
            .copied()
            .filter(|&o| {
                let p = mesh.positions[o as usize];
                (0..3).all(|a| p[a] == 0.0 || p[a] == n as f64)
            })
            .collect();
        assert_eq!(corners.len(), 8);
        for &c in &corners {
            assert_eq!(topo.node_elements(c).len(), 4);
            let copy = r.normal_edges.iter().find(|e| e[0] == c).expect("copied")[1];
            let faces = new_boundary
                .iter()
                .filter(|bf| {
                    FACES[bf.face as usize]
                        .iter()
                        .any(|&k| r.mesh.hexes[bf.hex as usize][k as usize] == copy)
                })
                .count();
            assert_eq!(faces, 3);
        }
        // Knot-interval roles of the pillow hex edges.
        let h = r.mesh.hexes[r.first_pillow_hex as usize];
        for (e, &[a, b]) in EDGES.iter().enumerate() {
            let is_normal = r
                .normal_edges
                .iter()
                .any(|ne| ne == &[h[a as usize], h[b as usize]]);
            assert_eq!(
                is_normal,
                PillowEdge::of_local_edge(e) == PillowEdge::Normal
            );
        }
    }
}

fn n_old(mesh: &HexMesh) -> usize {
    mesh.positions.len()
}

/// One coarse cube [0,2]³ face-adjacent to a 2×2 block of unit cubes on x ∈ [2,3]: the coarse
/// element has 4 edge T-junctions and 1 face T-junction on its x = 2 face.
fn hanging_mesh() -> (HexMesh, Vec<BoundaryFace>) {
    let mut ids: BTreeMap<[i64; 3], u32> = BTreeMap::new();
    let mut positions = Vec::new();
    let mut id = |q: [i64; 3], positions: &mut Vec<DVec3>| -> u32 {
        *ids.entry(q).or_insert_with(|| {
            positions.push(DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64));
            (positions.len() - 1) as u32
        })
    };
    let cell = |o: [i64; 3],
                s: i64,
                positions: &mut Vec<DVec3>,
                id: &mut dyn FnMut([i64; 3], &mut Vec<DVec3>) -> u32| {
        tsolid::math::hex::CORNERS.map(|c| {
            id(
                [
                    o[0] + s * i64::from(c[0]),
                    o[1] + s * i64::from(c[1]),
                    o[2] + s * i64::from(c[2]),
                ],
                positions,
            )
        })
    };
    let mut hexes = vec![cell([0, 0, 0], 2, &mut positions, &mut id)];
    for k in 0..2 {
        for j in 0..2 {
            hexes.push(cell([2, j, k], 1, &mut positions, &mut id));
        }
    }
    let lookup: BTreeMap<[i64; 3], u32> = positions
        .iter()
        .enumerate()
        .map(|(i, p)| ([p.x as i64 * 2, p.y as i64 * 2, p.z as i64 * 2], i as u32))
        .collect();
    let q2 = |n: u32, positions: &[DVec3]| {
        let p = positions[n as usize] * 2.0;
        [p.x as i64, p.y as i64, p.z as i64]
    };
    let mut hanging = Vec::new();
    for h in &hexes {
        let mut eh = ElementHanging::default();
        for (e, &[a, b]) in EDGES.iter().enumerate() {
            let (qa, qb) = (q2(h[a as usize], &positions), q2(h[b as usize], &positions));
            let mid = [
                (qa[0] + qb[0]) / 2,
                (qa[1] + qb[1]) / 2,
                (qa[2] + qb[2]) / 2,
            ];
            eh.edges[e] = lookup.get(&mid).copied();
        }
        for (f, face) in FACES.iter().enumerate() {
            let qs = face.map(|c| q2(h[c as usize], &positions));
            let c: [i64; 3] = std::array::from_fn(|a| qs.iter().map(|q| q[a]).sum::<i64>() / 4);
            eh.faces[f] = lookup.get(&c).copied();
        }
        hanging.push(eh);
    }
    let mut boundary = Vec::new();
    for (hi, h) in hexes.iter().enumerate() {
        for (f, face) in FACES.iter().enumerate() {
            let c = face
                .iter()
                .fold(DVec3::ZERO, |s, &k| s + positions[h[k as usize] as usize])
                / 4.0;
            if c.x == 0.0 || c.x == 3.0 || c.y == 0.0 || c.y == 2.0 || c.z == 0.0 || c.z == 2.0 {
                boundary.push(BoundaryFace {
                    hex: hi as u32,
                    face: f as u8,
                });
            }
        }
    }
    (
        HexMesh {
            positions,
            hexes,
            hanging,
        },
        boundary,
    )
}

#[test]
fn virtual_hexes_of_a_t_junction_mesh() {
    let (mesh, boundary) = hanging_mesh();
    assert_eq!(mesh.positions.len(), 22);
    let coarse = mesh.hanging[0];
    assert_eq!(coarse.edges.iter().flatten().count(), 4);
    assert_eq!(coarse.faces.iter().flatten().count(), 1);
    let topo = QualityTopology::from_mesh(&mesh).expect("valid");
    assert_eq!(topo.vhex.of_element(0).len(), 4);
    assert_eq!(topo.vhex.len(), 8);
    for v in 0..topo.vhex.len() {
        let p = topo.vhex.positions(v, &mesh.positions);
        assert_eq!(
            tsolid::math::jacobian::scaled_jacobians(&p),
            [1.0; 8],
            "v {v}"
        );
    }
    assert_eq!(boundary.len(), 17);

    // Pillowing carries the edge T-junctions into the pillow layer.
    let r = pillow(&mesh, &boundary, &PillowConfig::paper_defaults()).expect("pillows");
    assert_eq!(r.mesh.positions.len(), 22 + 21);
    assert_eq!(r.mesh.hexes.len(), 5 + 17);
    let topo = QualityTopology::from_mesh(&r.mesh).expect("valid");
    // Coarse pillow hexes on y = 0, y = 2, z = 0, z = 2 carry one edge T-junction on their
    // inner and outer edge: 2 virtual hexes each.
    let split: usize = (r.first_pillow_hex as usize..r.mesh.hexes.len())
        .filter(|&e| topo.vhex.of_element(e).len() == 2)
        .count();
    assert_eq!(split, 4);
    let worst = all_positive(&topo, &r.mesh.positions);
    assert!(worst > 0.0, "worst {worst}");
    assert_eq!(r.inverted, 0);

    // Perturb, then optimise with the box surface: positive everywhere, boundary on the box.
    let mut pos = r.mesh.positions.clone();
    let bx = BoxSurface::new(&pos, DVec3::ZERO, DVec3::new(3.0, 2.0, 2.0));
    let mut rng = Rng(7);
    for (i, p) in pos.iter_mut().enumerate() {
        let d = DVec3::new(rng.sym(0.15), rng.sym(0.15), rng.sym(0.15));
        *p = bx.project(i as u32, *p, *p + d).expect("box");
        if bx.motion(i as u32) == NodeMotion::Fixed {
            *p = r.mesh.positions[i];
        }
    }
    let rep = optimize(&topo, &mut pos, &bx, &OptimizeConfig::paper_defaults()).expect("runs");
    assert!(rep.after.worst > 0.2, "{rep:?}");
    for (i, p) in pos.iter().enumerate() {
        if bx.motion(i as u32) != NodeMotion::Free {
            assert!(bx.on_surface(*p), "node {i} left the box: {p}");
        }
    }
    eprintln!(
        "t-junction mesh: worst {:.4} -> {:.4} in {} sweeps",
        rep.before.worst, rep.after.worst, rep.sweeps
    );
}

#[test]
fn lp_step_untangles_a_hand_made_configuration() {
    // 2×2×2 grid, the centre node pushed through the x = 2 face: 4 elements invert.
    let mesh = HexMesh::grid(2, 1.0);
    let centre = 13u32;
    assert_eq!(mesh.positions[centre as usize], DVec3::ONE);
    let mut pos = mesh.positions.clone();
    pos[centre as usize] = DVec3::new(2.4, 0.8, 1.3);
    let topo = QualityTopology::from_mesh(&mesh).expect("valid");
    let before = topo.vhex.report(&pos);
    assert!(before.worst < 0.0 && before.negative > 0, "{before:?}");
    let fixed = FixedNodes((0..27).map(|i| i != centre as usize).collect());
    let rep = optimize(&topo, &mut pos, &fixed, &OptimizeConfig::paper_defaults()).expect("runs");
    eprintln!("{:?}", rep.worst_per_sweep);
    assert_eq!(rep.after.negative, 0);
    // The optimum of a single free node in a regular grid is its regular position, J_s = 1.
    assert!(rep.after.worst > 0.99, "{rep:?}");
    assert!((pos[centre as usize] - DVec3::ONE).length() < 0.02);
}

fn perturbed_grid(n: usize, amplitude: f64, seed: u64) -> (HexMesh, Vec<bool>) {
    let mut mesh = HexMesh::grid(n, 1.0);
    let mut rng = Rng(seed);
    let mut fixed = vec![false; mesh.positions.len()];
    for (i, p) in mesh.positions.iter_mut().enumerate() {
        let interior = (0..3).all(|a| p[a] > 0.0 && p[a] < n as f64);
        fixed[i] = !interior;
        if interior {
            *p += DVec3::new(rng.sym(amplitude), rng.sym(amplitude), rng.sym(amplitude));
        }
    }
    (mesh, fixed)
}

#[test]
fn smoothing_and_optimisation_untangle_a_perturbed_grid() {
    let (mesh, fixed) = perturbed_grid(6, 0.6, 42);
    let topo = QualityTopology::from_mesh(&mesh).expect("valid");
    let mut pos = mesh.positions.clone();
    let start = topo.vhex.report(&pos);
    assert!(start.negative >= 10, "tangled start: {start:?}");
    let constraint = FixedNodes(fixed);
    let s = smooth(
        &topo,
        &mut pos,
        &constraint,
        &SmoothConfig::paper_defaults(),
    )
    .expect("smooth");
    assert!(s.worst_after >= s.worst_before.min(0.3));
    let o = optimize(
        &topo,
        &mut pos,
        &constraint,
        &OptimizeConfig::paper_defaults(),
    )
    .expect("optimise");
    assert_eq!(o.after.negative, 0, "{o:?}");
    assert!(o.after.worst > 0.5, "{o:?}");
    assert_eq!(o.after.deciles.iter().sum::<u64>(), 216);
    assert!(o.after.worst >= o.before.worst);
    eprintln!(
        "perturbed 6³: start worst {:.4} ({} negative) → smooth {:.4} → optimise {:.4} ({} sweeps, {} LPs), below 0.3: {}",
        start.worst, start.negative, s.worst_after, o.after.worst, o.sweeps, o.lp_solves, o.after.below[3]
    );
}

#[test]
fn pillowed_grid_quality_with_sliding_boundary() {
    let n = 5;
    let mesh = HexMesh::grid(n, 1.0);
    let boundary = conforming_boundary_faces(&mesh.hexes);
    let r = pillow(&mesh, &boundary, &PillowConfig::paper_defaults()).expect("pillows");
    let topo = QualityTopology::from_mesh(&r.mesh).expect("valid");
    let mut pos = r.mesh.positions.clone();
    let bx = BoxSurface::new(&pos, DVec3::ZERO, DVec3::splat(n as f64));
    let mut rng = Rng(3);
    for (i, p) in pos.iter_mut().enumerate() {
        if bx.motion(i as u32) != NodeMotion::Fixed {
            let d = DVec3::new(rng.sym(0.25), rng.sym(0.25), rng.sym(0.25));
            *p = bx.project(i as u32, *p, *p + d).expect("box");
        }
    }
    let s = smooth(&topo, &mut pos, &bx, &SmoothConfig::paper_defaults()).expect("smooth");
    let o = optimize(&topo, &mut pos, &bx, &OptimizeConfig::paper_defaults()).expect("optimise");
    assert_eq!(o.after.negative, 0);
    assert!(o.after.worst > 0.3, "{o:?}");
    let copies_on_box = r
        .copy_of
        .iter()
        .enumerate()
        .all(|(i, _)| bx.on_surface(pos[mesh.positions.len() + i]));
    assert!(copies_on_box);
    eprintln!(
        "pillowed 5³: worst after perturbation {:.4}, smooth {:.4}, optimise {:.4} ({} sweeps)",
        s.worst_before, s.worst_after, o.after.worst, o.sweeps
    );
}

#[test]
fn pillowed_perturbed_grids_reach_a_good_worst_jacobian() {
    // Pillowed 8³ grids, old nodes perturbed by ±0.3 h (tangled), copies fixed on the box.
    // 1/√3 ≈ 0.577 is the best possible worst value: at a fixed box corner A' the pillow hex
    // has two box edges and the edge to A.
    for seed in [11u64, 12, 13] {
        let n = 8;
        let mesh = HexMesh::grid(n, 1.0);
        let boundary = conforming_boundary_faces(&mesh.hexes);
        let r = pillow(&mesh, &boundary, &PillowConfig::paper_defaults()).expect("pillows");
        let topo = QualityTopology::from_mesh(&r.mesh).expect("valid");
        let mut pos = r.mesh.positions.clone();
        let n_old = mesh.positions.len();
        let mut rng = Rng(seed);
        for p in pos.iter_mut().take(n_old) {
            *p += DVec3::new(rng.sym(0.3), rng.sym(0.3), rng.sym(0.3));
        }
        let fixed = FixedNodes((0..pos.len()).map(|i| i >= n_old).collect());
        let start = topo.vhex.report(&pos);
        let s = smooth(&topo, &mut pos, &fixed, &SmoothConfig::paper_defaults()).expect("smooth");
        let o =
            optimize(&topo, &mut pos, &fixed, &OptimizeConfig::paper_defaults()).expect("optimise");
        eprintln!(
            "pillowed 8³ seed {seed}: start {:.4} ({} negative), smooth {:.4}, optimise {:.4} in {} sweeps; deciles {:?}",
            start.worst, start.negative, s.worst_after, o.after.worst, o.sweeps, o.after.deciles
        );
        assert!(start.negative > 0);
        assert_eq!(o.after.negative, 0);
        assert!(o.after.worst > 0.4, "seed {seed}: {:?}", o.after);
        assert!(o.after.worst <= 1.0 / 3f64.sqrt() + 1e-9);
    }
}

fn pipeline(n: usize) -> Vec<DVec3> {
    let (mesh, _) = perturbed_grid(n, 0.3, 9);
    let boundary = conforming_boundary_faces(&mesh.hexes);
    let r = pillow(&mesh, &boundary, &PillowConfig::paper_defaults()).expect("pillows");
    let topo = QualityTopology::from_mesh(&r.mesh).expect("valid");
    let mut pos = r.mesh.positions.clone();
    let bx = BoxSurface::new(&pos, DVec3::ZERO, DVec3::splat(n as f64));
    smooth(&topo, &mut pos, &bx, &SmoothConfig::paper_defaults()).expect("smooth");
    optimize(&topo, &mut pos, &bx, &OptimizeConfig::paper_defaults()).expect("optimise");
    pos
}

#[test]
fn identical_for_one_and_two_threads() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool")
            .install(|| pipeline(6))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.len(), b.len());
    for (p, q) in a.iter().zip(&b) {
        assert_eq!(
            p.to_array().map(f64::to_bits),
            q.to_array().map(f64::to_bits)
        );
    }
}

#[test]
fn configs_validate() {
    assert!(PillowConfig::paper_defaults().validate().is_ok());
    assert!(SmoothConfig::paper_defaults().validate().is_ok());
    assert!(OptimizeConfig::paper_defaults().validate().is_ok());
    let mut p = PillowConfig::paper_defaults();
    p.kappa = 1.5;
    assert!(p.validate().is_err());
    let mut o = OptimizeConfig::paper_defaults();
    o.trust_box = 0.0;
    assert!(o.validate().is_err());
    let cube = HexMesh::grid(1, 2.0);
    let min = min_scaled_jacobian(&cube.hexes[0].map(|n| cube.positions[n as usize]));
    assert_eq!(min, 1.0);
}

#[test]
fn pillow_shrinks_a_move_that_would_invert() {
    // One unit cube: the 8 corners move along (±1,±1,±1)/√3 by κ = 0.9, i.e. 0.52 per
    // coordinate, past the centre; one halving makes everything valid again.
    let mesh = HexMesh::grid(1, 1.0);
    let boundary = conforming_boundary_faces(&mesh.hexes);
    let cfg = PillowConfig {
        kappa: 0.9,
        ..PillowConfig::paper_defaults()
    };
    let r = pillow(&mesh, &boundary, &cfg).expect("pillows");
    assert_eq!(r.shrink_rounds, 1);
    assert_eq!(r.min_offset_fraction, 0.5);
    assert_eq!(r.inverted, 0);
    let topo = QualityTopology::from_mesh(&r.mesh).expect("valid");
    assert!(all_positive(&topo, &r.mesh.positions) > 0.0);
    // The old cube shrank about its centre by 2 · 0.45/√3 per side.
    let p0 = r.mesh.positions[0];
    assert!(
        (p0 - DVec3::splat(0.45 / 3f64.sqrt())).length() < 1e-12,
        "{p0}"
    );
}

#[test]
fn pillow_rejects_bad_boundary_lists() {
    let mesh = HexMesh::grid(2, 1.0);
    let mut boundary = conforming_boundary_faces(&mesh.hexes);
    boundary.push(boundary[3]);
    let cfg = PillowConfig::paper_defaults();
    assert!(matches!(
        pillow(&mesh, &boundary, &cfg),
        Err(tsolid::quality::QualityError::DuplicateBoundaryFace { .. })
    ));
    let bad = [BoundaryFace { hex: 8, face: 0 }];
    assert!(matches!(
        pillow(&mesh, &bad, &cfg),
        Err(tsolid::quality::QualityError::BadBoundaryFace { hex: 8, .. })
    ));
}

#[test]
fn report_bins_and_thresholds() {
    let r = tsolid::quality::QualityReport::from_qualities(&[-0.5, 0.05, 0.15, 0.25, 0.95, 1.0]);
    assert_eq!(r.negative, 1);
    assert_eq!(r.deciles, [1, 1, 1, 0, 0, 0, 0, 0, 0, 2]);
    assert_eq!(r.below, [1, 2, 3, 4]);
    assert_eq!((r.worst, r.best), (-0.5, 1.0));
}
