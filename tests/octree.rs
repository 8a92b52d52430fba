//! The adaptive strongly balanced octree and the initial T-mesh (paper §3.2) on analytic
//! surface maps: balance, tiling, hanging nodes, projection, error bound, guards,
//! multi-resolution and thread-count determinism.

use std::collections::{BTreeMap, BTreeSet, HashSet};
use std::sync::Arc;

use glam::DVec3;
use tsolid::access::fingerprint;
use tsolid::components::{
    BoundaryFace, BoundaryFlags, EdgeCell, EdgeNodes, ElementHanging, ElementNodes, FaceCell,
    FaceElements, HangingOn, KnotInterval, NodeKey, NodeKind, OctreeCell, ParamCoord, PhysCoord,
    MAX_LEVEL, UNIT,
};
use tsolid::io::tmesh::tmesh_grid;
use tsolid::io::vtu::Values;
use tsolid::math::cube::{CubeFace, CORNERS, EDGES};
use tsolid::octree::key::NEIGHBOUR_OFFSETS;
use tsolid::octree::{CellKey, Octree, OctreeError};
use tsolid::resources::{CubeSurfaceMap, OctreeReport, RadialMap, RadialShape};

mod common;
use tsolid::{Config, Data, Engine, Error, StageError, StageId};

fn ellipsoid() -> RadialMap {
    RadialMap::new(
        DVec3::new(0.1, -0.2, 0.3),
        RadialShape::Ellipsoid {
            radii: DVec3::new(1.0, 0.7, 0.5),
        },
        48,
    )
}

fn bumpy() -> RadialMap {
    RadialMap::new(
        DVec3::ZERO,
        RadialShape::Bumpy {
            radius: 1.0,
            amplitude: 0.15,
            frequency: 5.0,
        },
        48,
    )
}

fn engine(map: &RadialMap, config: Config) -> Engine {
    let mut engine =
        Engine::new(tsolid::mesh::fixtures::icosphere(3), config).expect("valid config");
    let map = map.clone();
    engine.edit(Data::SURFACE_MAP, |_, res| {
        res.surface_map = Some(Arc::new(map))
    });
    engine
}

fn config(eps: f64) -> Config {
    let mut config = Config::paper_defaults();
    config.refine.eps = eps;
    config
}

fn build(map: &RadialMap, config: Config) -> Engine {
    let mut e = engine(map, config);
    e.run_span(StageId::SubdivideOctree, StageId::MeasureError)
        .expect("octree stages run");
    e
}

fn report(engine: &Engine) -> &OctreeReport {
    engine
        .resources()
        .octree_report
        .as_ref()
        .expect("measure_error wrote the report")
}

fn leaves(engine: &Engine) -> Vec<CellKey> {
    let mut out: Vec<CellKey> = engine
        .world()
        .query::<&OctreeCell>()
        .iter()
        .map(|c| CellKey::of_cell(*c))
        .collect();
    out.sort_by_key(|k| k.sort_key());
    out
}

/// The leaves tile [0,1]³ exactly and are strongly balanced (checked independently of the
/// library's own balance code).
fn check_balanced_tiling(leaves: &[CellKey]) {
    let leaf_set: HashSet<CellKey> = leaves.iter().copied().collect();
    assert_eq!(leaf_set.len(), leaves.len(), "duplicate leaves");
    // Tiling: dyadic volume sum is exactly 1 and no leaf has a leaf ancestor (dyadic cells are
    // nested or disjoint, so this excludes overlaps).
    let volume: u128 = leaves
        .iter()
        .map(|k| 1u128 << (3 * u32::from(MAX_LEVEL - k.level)))
        .sum();
    assert_eq!(volume, 1u128 << (3 * u32::from(MAX_LEVEL)));
    for k in leaves {
        for l in 0..k.level {
            assert!(
                !leaf_set.contains(&k.ancestor(l)),
                "{k:?} overlaps an ancestor"
            );
        }
    }
    // Strong balance: the leaf covering each of the 26 neighbours is at most one level
    // coarser (or the region is finer).
    let covering = |n: CellKey| {
        (0..=n.level)
            .rev()
            .map(|l| n.ancestor(l))
            .find(|a| leaf_set.contains(a))
    };
    for k in leaves {
        for d in NEIGHBOUR_OFFSETS {
            if let Some(c) = k.neighbour(d).and_then(covering) {
                assert!(
                    c.level + 1 >= k.level,
                    "{k:?} next to {c:?} in direction {d:?}"
                );
            }
        }
    }
}

/// Every invariant of §3.2 that holds for any map and ε.
fn check_tmesh(engine: &Engine, map: &dyn CubeSurfaceMap) {
    let world = engine.world();
    let leaves = leaves(engine);
    check_balanced_tiling(&leaves);

    // Nodes by line: at most one node strictly inside any element edge (its midpoint) and
    // at most one strictly inside any element face (its centre), none inside an element.
    let keys: Vec<[u32; 3]> = world.query::<&NodeKey>().iter().map(|k| k.0).collect();
    let key_set: HashSet<[u32; 3]> = keys.iter().copied().collect();
    let mut lines: [BTreeMap<(u32, u32), Vec<u32>>; 3] = Default::default();
    for k in &keys {
        for axis in 0..3 {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            lines[axis].entry((k[u], k[v])).or_default().push(k[axis]);
        }
    }
    let mut planes: BTreeMap<(usize, u32), BTreeSet<(u32, u32)>> = BTreeMap::new();
    for k in &keys {
        for axis in 0..3 {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            planes
                .entry((axis, k[axis]))
                .or_default()
                .insert((k[u], k[v]));
        }
    }
    for line in lines.iter_mut() {
        for v in line.values_mut() {
            v.sort_unstable();
        }
    }
    let inside = |axis: usize, a: [u32; 3], len: u32| -> Vec<u32> {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let line = &lines[axis][&(a[u], a[v])];
        let lo = line.partition_point(|&x| x <= a[axis]);
        let hi = line.partition_point(|&x| x < a[axis] + len);
        line[lo..hi].to_vec()
    };
    let mut hanging_edges = 0;
    let mut hanging_faces = 0;
    for (cell, hanging) in world.query::<(&OctreeCell, &ElementHanging)>().iter() {
        let s = UNIT >> cell.level;
        let corner = |c: [u8; 3]| [0, 1, 2].map(|a| cell.origin[a] + s * u32::from(c[a]));
        for (e, [a, b]) in EDGES.iter().enumerate() {
            let (p, q) = (corner(CORNERS[*a as usize]), corner(CORNERS[*b as usize]));
            let axis = (0..3).find(|&i| p[i] != q[i]).unwrap_or(0);
            let within = inside(axis, p, s);
            assert!(within.len() <= 1, "edge {e} of {cell:?} holds {within:?}");
            if let Some(&m) = within.first() {
                assert_eq!(m, p[axis] + s / 2, "the only edge node is the midpoint");
                hanging_edges += 1;
            }
            assert_eq!(
                within.len(),
                usize::from(hanging.edges[e].is_some()),
                "edge {e} of {cell:?}: nodes inside {within:?}, hanging {:?}",
                hanging.edges[e]
            );
        }
        for f in CubeFace::ALL {
            let (axis, u, v) = (f.axis(), (f.axis() + 1) % 3, (f.axis() + 2) % 3);
            let mut lo = cell.origin;
            lo[axis] += s * u32::from(f.side());
            let plane = &planes[&(axis, lo[axis])];
            let within: Vec<(u32, u32)> = plane
                .range((lo[u] + 1, 0)..(lo[u] + s, 0))
                .filter(|&&(_, b)| b > lo[v] && b < lo[v] + s)
                .copied()
                .collect();
            assert!(within.len() <= 1, "face {f:?} of {cell:?} holds {within:?}");
            // A one-unit leaf (level MAX_LEVEL) has no centre distinct from its corners.
            let centre = (lo[u] + s / 2, lo[v] + s / 2);
            let centre_node = s > 1 && plane.contains(&centre);
            assert_eq!(!within.is_empty(), centre_node);
            assert_eq!(hanging.faces[f.index()].is_some(), centre_node);
            hanging_faces += within.len();
        }
        let body = [0, 1, 2].map(|a| cell.origin[a] + s / 2);
        assert!(s == 1 || !key_set.contains(&body), "node inside {cell:?}");
    }

    // Node kinds agree with the hanging-node lists.
    let mut kinds = BTreeMap::new();
    for (kind, on) in world.query::<(&NodeKind, &HangingOn)>().iter() {
        *kinds.entry(*kind).or_insert(0usize) += 1;
        assert_eq!(on.0.is_empty(), *kind == NodeKind::Regular);
        assert!(on.0.len() <= 3);
    }
    let r = report(engine);
    assert_eq!(r.nodes as usize, keys.len());
    assert_eq!(r.nodes_by_kind.total(), r.nodes);
    assert_eq!(r.elements as usize, leaves.len());
    assert_eq!(r.elements_by_level.iter().sum::<u64>(), r.elements);
    assert!(
        hanging_edges > 0 && hanging_faces > 0,
        "adaptive meshes have T-junctions"
    );
    assert_eq!(
        kinds.get(&NodeKind::FaceTJunction).copied().unwrap_or(0) as u64,
        r.nodes_by_kind.face_t_junction
    );

    // Boundary nodes: flags match the parametric position and the physical position is the
    // map's value exactly; interior nodes are strictly inside the bounding box of the cube.
    let diagonal = r.diagonal;
    for (key, param, phys, flags) in world
        .query::<(&NodeKey, &ParamCoord, &PhysCoord, &BoundaryFlags)>()
        .iter()
    {
        assert_eq!(*flags, BoundaryFlags::of_key(key.0));
        assert_eq!(
            param.0,
            DVec3::from_array(key.0.map(|v| f64::from(v) / f64::from(UNIT)))
        );
        if !flags.is_empty() {
            let on_surface = map.surface_point(param.0);
            assert!((phys.0 - on_surface).length() <= 1e-12 * diagonal);
            assert_eq!(phys.0, on_surface);
        } else {
            assert!(phys.0.is_finite());
        }
    }

    // Faces: boundary faces have one element, interior faces two; every element face is
    // covered by elementary faces (total area per element = 6 faces).
    let mut n_boundary = 0;
    for (cell, elems, bf) in world
        .query::<(&FaceCell, &FaceElements, Option<&BoundaryFace>)>()
        .iter()
    {
        let n = elems.0.iter().flatten().count();
        assert_eq!(n, if bf.is_some() { 1 } else { 2 }, "{cell:?}");
        n_boundary += usize::from(bf.is_some());
    }
    assert_eq!(n_boundary as u64, r.boundary_faces);
    let boundary_area: u128 = world
        .query::<(&FaceCell, &BoundaryFace)>()
        .iter()
        .map(|(c, _)| 1u128 << (2 * u32::from(MAX_LEVEL - c.level)))
        .sum();
    assert_eq!(boundary_area, 6u128 << (2 * u32::from(MAX_LEVEL)));
    // Edges: knot interval = parametric length, ends consistent.
    for (cell, nodes, knot) in world
        .query::<(&EdgeCell, &EdgeNodes, &KnotInterval)>()
        .iter()
    {
        assert_eq!(knot.0, f64::from(cell.length) / f64::from(UNIT));
        let a = world.get::<&NodeKey>(nodes.0[0]).map(|k| k.0).ok();
        let b = world.get::<&NodeKey>(nodes.0[1]).map(|k| k.0).ok();
        let mut end = cell.origin;
        end[usize::from(cell.axis)] += cell.length;
        assert_eq!((a, b), (Some(cell.origin), Some(end)));
        // Elementary: no node strictly between the ends.
        assert!(inside(usize::from(cell.axis), cell.origin, cell.length).is_empty());
    }
    // Element corners are in VTK order.
    for (cell, nodes) in world.query::<(&OctreeCell, &ElementNodes)>().iter() {
        let s = UNIT >> cell.level;
        for (i, c) in CORNERS.iter().enumerate() {
            let key = world.get::<&NodeKey>(nodes.0[i]).map(|k| k.0).ok();
            assert_eq!(
                key,
                Some([0, 1, 2].map(|a| cell.origin[a] + s * u32::from(c[a])))
            );
        }
    }
}

#[test]
fn boundary_flags_name_faces_edges_and_corners() {
    let face = BoundaryFlags::of_key([0, 5, 7]);
    assert_eq!(face, BoundaryFlags::X_MIN);
    assert!(!face.is_on_cube_edge());
    let edge = BoundaryFlags::of_key([0, UNIT, 7]);
    assert_eq!(edge, BoundaryFlags::X_MIN | BoundaryFlags::Y_MAX);
    assert!(edge.is_on_cube_edge());
    let corner = BoundaryFlags::of_key([UNIT, 0, UNIT]);
    assert_eq!(
        corner.faces().collect::<Vec<_>>(),
        [CubeFace::XMax, CubeFace::YMin, CubeFace::ZMax]
    );
    assert!(BoundaryFlags::of_key([1, 2, 3]).is_empty());
}

#[test]
fn default_eps_on_an_ellipsoid_meets_every_invariant() {
    let map = ellipsoid();
    let engine = build(&map, Config::paper_defaults());
    check_tmesh(&engine, &map);
    let r = report(&engine);
    println!("{}", serde_json::to_string(r).unwrap_or_default());
    assert_eq!(r.faces_above_eps, 0);
    assert!(r.max_error <= r.eps, "{} > {}", r.max_error, r.eps);
    assert!(r.mean_error <= r.max_error);
    assert!(
        engine.diagnostics().is_empty(),
        "{:?}",
        engine.diagnostics()
    );
    // The refinement is adaptive: more than one level on the boundary-adjacent elements.
    assert!(r.elements_by_level.iter().filter(|&&n| n > 0).count() >= 3);
}

#[test]
fn finer_eps_on_a_bumpy_sphere_meets_every_invariant() {
    let map = bumpy();
    let coarse = build(&map, Config::paper_defaults());
    let fine = build(&map, config(5e-4));
    check_tmesh(&fine, &map);
    let (rc, rf) = (report(&coarse), report(&fine));
    println!("{}", serde_json::to_string(rc).unwrap_or_default());
    println!("{}", serde_json::to_string(rf).unwrap_or_default());
    assert_eq!(rf.faces_above_eps, 0);
    assert!(rf.max_error <= 5e-4);
    assert!(rf.elements > rc.elements);
    // The fine tree refines the coarse one: every fine leaf lies inside a coarse leaf.
    let coarse_set: HashSet<CellKey> = leaves(&coarse).into_iter().collect();
    for k in leaves(&fine) {
        assert!(
            (0..=k.level).any(|l| coarse_set.contains(&k.ancestor(l))),
            "{k:?}"
        );
    }
}

#[test]
fn max_level_gives_the_coarser_tmesh_of_the_same_construction() {
    let map = bumpy();
    let full = build(&map, Config::paper_defaults());
    let full_max = report(&full).refinement.max_level_reached;
    let mut capped_config = Config::paper_defaults();
    capped_config.refine.max_level = full_max - 1;
    let capped = build(&map, capped_config);
    check_tmesh(&capped, &map);
    let r = report(&capped);
    assert!(r.refinement.max_level_reached < full_max);
    assert!(r.elements < report(&full).elements);
    // The cap is reported, named in a diagnostic of each stage that sees it.
    assert!(r.faces_above_eps > 0);
    assert_eq!(r.refinement.capped_faces, r.faces_above_eps);
    let codes: Vec<&str> = capped.diagnostics().iter().map(|(_, d)| d.code).collect();
    assert_eq!(codes, ["refine_level_cap", "surface_error_above_eps"]);
    // Every leaf of the capped tree is a union of leaves of the full one.
    let capped_set: HashSet<CellKey> = leaves(&capped).into_iter().collect();
    for k in leaves(&full) {
        assert!(
            (0..=k.level).any(|l| capped_set.contains(&k.ancestor(l))),
            "{k:?}"
        );
    }
}

#[test]
fn the_element_budget_stops_refinement_with_a_named_error() {
    let map = bumpy();
    let mut config = Config::paper_defaults();
    config.refine.eps = 1e-3;
    config.refine.max_elements = 2000;
    let mut engine = engine(&map, config);
    match engine.run_span(StageId::SubdivideOctree, StageId::MeasureError) {
        Err(Error::Stage {
            stage: StageId::SubdivideOctree,
            source:
                StageError::Octree(OctreeError::TooManyElements {
                    needed,
                    max_elements,
                    ..
                }),
        }) => {
            assert!(needed > 2000);
            assert_eq!(max_elements, 2000);
        }
        other => panic!("expected TooManyElements, got {other:?}"),
    }
    let message = engine
        .run_span(StageId::SubdivideOctree, StageId::MeasureError)
        .err()
        .map(|e| {
            // The full chain, as the CLI prints it.
            let mut text = e.to_string();
            let mut source = std::error::Error::source(&e);
            while let Some(cause) = source {
                text = format!("{text}: {cause}");
                source = cause.source();
            }
            text
        })
        .unwrap_or_default();
    assert!(
        message.contains("raise refine.max_elements or refine.eps"),
        "{message}"
    );
}

#[test]
fn a_missing_map_is_a_named_error() {
    let mut engine = Engine::new(
        tsolid::mesh::fixtures::icosphere(1),
        Config::paper_defaults(),
    )
    .expect("valid config");
    assert!(matches!(
        engine.run_stage(StageId::SubdivideOctree),
        Err(Error::NotComputed { .. })
    ));
    engine.edit(Data::SURFACE_MAP, |_, res| res.surface_map = None);
    assert!(matches!(
        engine.run_stage(StageId::SubdivideOctree),
        Err(Error::Stage {
            source: StageError::Octree(OctreeError::NoSurfaceMap),
            ..
        })
    ));
}

#[test]
fn output_is_identical_for_one_and_two_threads() {
    let map = bumpy();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let mut e = engine(&map, Config::paper_defaults()).with_thread_pool(Arc::new(pool));
        e.run_span(StageId::SubdivideOctree, StageId::MeasureError)
            .expect("octree stages run");
        let bits = [
            Data::TMESH,
            Data::NODE_PHYS,
            Data::NODE_KIND,
            Data::APPROX_ERROR,
        ];
        let prints = bits.map(|b| fingerprint(e.world(), e.resources(), b));
        let grid = tmesh_grid(e.world()).to_xml();
        (prints, grid)
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.0, two.0);
    assert_eq!(one.1, two.1);
}

#[test]
fn stages_write_only_what_they_declare_and_rerun_when_stale() {
    let map = ellipsoid();
    let mut engine = engine(&map, Config::paper_defaults());
    engine.run_until(StageId::ScreenMesh).expect("screen");
    let all = [
        Data::TMESH,
        Data::NODE_PHYS,
        Data::NODE_KIND,
        Data::APPROX_ERROR,
        Data::SURFACE_MAP,
    ];
    for stage in [
        StageId::SubdivideOctree,
        StageId::ProjectBoundary,
        StageId::RelocateInterior,
        StageId::MeasureError,
    ] {
        let before = all.map(|b| fingerprint(engine.world(), engine.resources(), b));
        engine.run_stage(stage).expect("stage runs");
        let after = all.map(|b| fingerprint(engine.world(), engine.resources(), b));
        let writes = tsolid::systems::desc(stage).writes;
        for ((b, x), y) in all.iter().zip(before).zip(after) {
            if x != y {
                assert!(
                    writes.contains(*b),
                    "{stage} changed {b:?} without declaring it"
                );
            }
        }
    }
    // A finer eps makes the whole chain stale and gives a larger mesh.
    let n0 = report(&engine).elements;
    engine.set_config(config(1e-3)).expect("valid");
    assert!(engine.is_stale(StageId::SubdivideOctree));
    engine.run_from(StageId::SubdivideOctree).expect("rerun");
    assert!(report(&engine).elements > n0);
    assert_eq!(engine.profile().stats(StageId::RelocateInterior).runs, 2);
}

#[test]
fn tmesh_grid_has_one_cell_per_element_and_the_node_kinds() {
    let map = ellipsoid();
    let engine = build(&map, Config::paper_defaults());
    let grid = tmesh_grid(engine.world());
    let r = report(&engine);
    assert_eq!(grid.n_cells() as u64, r.elements);
    assert_eq!(grid.points.len() as u64, r.nodes);
    assert!(grid.types.iter().all(|&t| t == 12));
    let kinds = match &grid.point_data[0].values {
        Values::U8(v) => v.clone(),
        other => panic!("node_kind is u8, got {other:?}"),
    };
    let count = |code: u8| kinds.iter().filter(|&&k| k == code).count() as u64;
    assert_eq!(count(0), r.nodes_by_kind.regular);
    assert_eq!(count(1), r.nodes_by_kind.edge_t_junction);
    assert_eq!(count(2), r.nodes_by_kind.face_t_junction);
    assert_eq!(count(3) + count(4), 0);
    // Every node is a corner of some (finer) element, hanging ones included.
    let referenced: HashSet<u32> = grid.connectivity.iter().copied().collect();
    assert_eq!(referenced.len(), grid.points.len());
    let xml = grid.to_xml();
    assert!(xml.contains("Name=\"node_kind\"") && xml.contains("Name=\"scaled_jacobian_min\""));
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

    /// Random refinement marks, each pass followed by balancing, always give a strongly
    /// balanced exact tiling; balancing never splits a marked leaf's finer neighbours.
    #[test]
    fn random_marks_give_a_strongly_balanced_tiling(
        passes in proptest::collection::vec(proptest::collection::vec(0usize..10_000, 1..6), 1..6),
        min_level in 0u8..2,
    ) {
        let mut tree = Octree::uniform(min_level);
        for marks in passes {
            let leaves = tree.sorted_leaves();
            let picked: Vec<CellKey> = marks
                .iter()
                .map(|&i| leaves[i % leaves.len()])
                .filter(|k| k.level < 6)
                .collect();
            tree.refine(&picked);
            for k in &picked {
                proptest::prop_assert!(!tree.is_leaf(*k));
            }
            proptest::prop_assert!(tree.is_strongly_balanced());
            check_balanced_tiling(&tree.sorted_leaves());
        }
    }
}

/// `rel` run to `measure_error` at the defaults changed by `edit`, with its surface map.
fn octree_of(rel: &str, edit: impl FnOnce(&mut Config)) -> (Engine, Arc<dyn CubeSurfaceMap>) {
    let mut config = Config::paper_defaults();
    edit(&mut config);
    let mut engine = Engine::new(common::load(rel), config).expect("valid config");
    engine
        .run_until(StageId::MeasureError)
        .unwrap_or_else(|e| panic!("{rel}: {e}"));
    let map = engine
        .resources()
        .surface_map
        .clone()
        .expect("map_patches wrote the map");
    (engine, map)
}

/// The real meshes: the harmonic map of §3.1 feeding the octree at the default ε, and at a
/// finer ε on the paper-sized meshes.
fn check_real(rel: &str, eps: Option<f64>) {
    let (engine, map) = octree_of(rel, |c| {
        if let Some(eps) = eps {
            c.refine.eps = eps;
        }
    });
    check_tmesh(&engine, map.as_ref());
    let r = report(&engine);
    let capped = engine
        .diagnostics()
        .iter()
        .any(|(_, d)| d.code == "refine_level_cap");
    if r.faces_above_eps > 0 {
        // Only the level cap may leave faces above ε, and then it is named.
        assert!(
            capped,
            "{rel}: {} faces above eps without a diagnostic",
            r.faces_above_eps
        );
    } else {
        assert!(
            r.max_error <= engine.config().refine.eps,
            "{rel}: {}",
            r.max_error
        );
    }
}

const REAL_MESHES: [&str; 19] = [
    "paper/duck_319.obj",
    "paper/fish_2674.obj",
    "paper/egea_4500.obj",
    "paper/bunny_4833.obj",
    "paper/cow_3661.obj",
    "duck.obj",
    "fish_blub_lowres.obj",
    "cubespikes.obj",
    "spot.obj",
    "bunny_closed.obj",
    "homer.obj",
    "fandisk.obj",
    "cheburashka.obj",
    "fish_blub.obj",
    "hand.obj",
    "sword.obj",
    "armadillo.obj",
    "nefertiti.obj",
    "igea.obj",
];

#[test]
fn real_meshes_paper_sized_default_eps() {
    for rel in &REAL_MESHES[..5] {
        check_real(rel, None);
    }
}

#[test]
fn real_meshes_paper_sized_finer_eps() {
    for rel in &REAL_MESHES[..5] {
        check_real(rel, Some(2.5e-3));
    }
}

#[test]
fn real_meshes_small_default_eps() {
    for rel in &REAL_MESHES[5..13] {
        check_real(rel, None);
    }
}

#[test]
fn real_meshes_large_default_eps() {
    for rel in &REAL_MESHES[13..] {
        check_real(rel, None);
    }
}

/// Runs `rel` to `measure_error` at ratio 0 and at `ratio` and checks the thickness
/// criterion on the second: every T-mesh invariant holds, and no boundary face below the
/// level cap is larger than the ratio × the local thickness at its corners and centre,
/// unless it is within 2 ε · diagonal or on a part thinner than ε · diagonal. Returns the
/// leaf counts (plain, criterion), the faces checked and the faces thinner than 5 % of the
/// diagonal.
fn check_thickness_criterion(rel: &str, ratio: f64) -> (usize, usize, usize, usize) {
    let (plain, _) = octree_of(rel, |_| {});
    let (thick, map) = octree_of(rel, |c| c.refine.thickness_ratio = ratio);
    check_tmesh(&thick, map.as_ref());
    let mesh = &thick.resources().input_mesh;
    let thickness = tsolid::octree::thickness::Thickness::new(&mesh.positions, &mesh.triangles);
    let tol = thick.config().refine.eps * mesh.diagonal();
    let mut checked = 0;
    let mut thin_faces = 0;
    for leaf in leaves(&thick) {
        for f in tsolid::octree::refine::leaf_boundary_faces(leaf) {
            let square = tsolid::octree::refine::leaf_square(leaf, f);
            let c = tsolid::octree::refine::projected_corners(map.as_ref(), square);
            let size = (c[0] - c[2]).length().max((c[1] - c[3]).length());
            let centre = map.surface_point(square.cube_point(0.5, 0.5));
            let least = c
                .iter()
                .chain([&centre])
                .map(|&p| thickness.at(p))
                .fold(f64::INFINITY, f64::min);
            assert!(least > 0.0, "{rel} {leaf:?} {f:?}: thickness {least}");
            if least < 0.05 * mesh.diagonal() {
                thin_faces += 1;
            }
            if size > 2.0 * tol && least >= tol && leaf.level < thick.config().refine.max_level {
                assert!(
                    size <= ratio * least,
                    "{rel} {leaf:?} {f:?}: size {size} > {ratio} x thickness {least}"
                );
            }
            checked += 1;
        }
    }
    (
        leaves(&plain).len(),
        leaves(&thick).len(),
        checked,
        thin_faces,
    )
}

/// The thickness criterion on the bunny, whose ears are about 2 % of its diagonal thick:
/// it holds (`check_thickness_criterion`) and adds elements to the plain ε criterion's.
#[test]
fn the_thickness_criterion_refines_thin_parts_until_it_holds() {
    let (plain, thick, checked, thin) = check_thickness_criterion("paper/bunny_4833.obj", 1.0);
    assert!(thick > plain, "{thick} vs {plain} leaves");
    assert!(checked > 1000 && thin > 0, "{checked} faces, {thin} thin");
}

/// A part thinner than ε · diagonal is left to the ε criterion: the sword's blade is
/// thinner than ε over 71 % of its surface, and refining it for thickness down to the
/// 2 ε floor took the sword from 6,483 to 126,939 leaves at ratio 3 (6,644 with the rule).
#[test]
fn the_thickness_criterion_leaves_parts_thinner_than_eps_alone() {
    let (plain, thick, checked, thin) = check_thickness_criterion("sword.obj", 3.0);
    assert!(
        thick >= plain && (thick as f64) < 1.1 * plain as f64,
        "{thick} vs {plain} leaves"
    );
    assert!(2 * thin > checked, "{checked} faces, {thin} thin");
}

/// The placement criterion on the bundled bunny at R = 2: every T-mesh invariant holds, the
/// octree gains leaves, and no boundary face below the level cap and larger than 2 ε ·
/// diagonal has a placement error (the paper's placement's bicubic surface at its corners
/// against the mesh) above R ε · diagonal.
#[test]
fn the_placement_criterion_bounds_the_placement_error_of_every_large_face() {
    let rel = "paper/bunny_4833.obj";
    let ratio = 2.0;
    let (plain, _) = octree_of(rel, |_| {});
    let (placed, map) = octree_of(rel, |c| c.refine.placement_ratio = ratio);
    check_tmesh(&placed, map.as_ref());
    let mesh = &placed.resources().input_mesh;
    let surface = tsolid::octree::thickness::Thickness::new(&mesh.positions, &mesh.triangles);
    let tol = placed.config().refine.eps * mesh.diagonal();
    let (mut checked, mut worst) = (0, 0.0f64);
    for leaf in leaves(&placed) {
        for f in tsolid::octree::refine::leaf_boundary_faces(leaf) {
            let square = tsolid::octree::refine::leaf_square(leaf, f);
            let c = tsolid::octree::refine::projected_corners(map.as_ref(), square);
            let size = (c[0] - c[2]).length().max((c[1] - c[3]).length());
            if size <= 2.0 * tol || leaf.level >= placed.config().refine.max_level {
                continue;
            }
            let e = tsolid::octree::refine::placement_error(
                map.as_ref(),
                &|p| surface.distance(p),
                square,
            );
            assert!(
                e <= ratio * tol,
                "{leaf:?} {f:?}: placement error {e} > {ratio} x {tol}"
            );
            worst = worst.max(e);
            checked += 1;
        }
    }
    let (n_plain, n_placed) = (leaves(&plain).len(), leaves(&placed).len());
    eprintln!("{rel}: {n_plain} -> {n_placed} leaves, {checked} faces, worst {worst}");
    assert!(
        n_placed > n_plain && checked > 1000,
        "{n_plain} {n_placed} {checked}"
    );
}
