//! Parametric mapping (paper §3.1) on the 19 real meshes: curves, patches, bijectivity,
//! exact round trips, seam consistency, areas; plus a property test of the inverse map.

use std::path::Path;
use std::sync::{Arc, OnceLock};

use glam::{DVec2, DVec3};
use proptest::prelude::*;
use tsolid::mapping::predicates::orient2d;
use tsolid::mapping::MappingError;
use tsolid::math::cube::{CubeFace, EDGES};
use tsolid::resources::{CubeSurfaceMap, PatchMap};
use tsolid::{Config, Engine, Error, InputMesh, StageError, StageId};

const MESHES: [&str; 19] = [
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
    "paper/duck_319.obj",
    "paper/fish_2674.obj",
    "paper/cow_3661.obj",
    "paper/egea_4500.obj",
    "paper/bunny_4833.obj",
];

fn load(name: &str) -> InputMesh {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/meshes")
        .join(name);
    let raw = tsolid::io::read_mesh(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    InputMesh::from_raw(raw)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .0
}

fn mapped(name: &str, config: Config) -> Result<Engine, Error> {
    let mut engine = Engine::new(load(name), config)?;
    engine.run_until(StageId::MapPatches)?;
    Ok(engine)
}

/// Every invariant of the acceptance list, on one mesh file.
fn check_mesh(name: &str) {
    check_input(name, load(name));
}

/// Every invariant of the acceptance list, on one mesh.
fn check_input(name: &str, mesh: InputMesh) -> Engine {
    let mut engine = Engine::new(mesh, Config::paper_defaults()).unwrap();
    engine
        .run_until(StageId::MapPatches)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    check_engine(name, &engine);
    engine
}

fn check_engine(name: &str, engine: &Engine) {
    let res = engine.resources();
    let input = &res.input_mesh;
    let diag = input.diagonal();
    let map: &PatchMap = res.patch_map.as_deref().expect("map written");
    let corners = res.corners.as_ref().expect("corners written").vertices;
    assert!(res.corners.as_ref().is_some_and(|c| c.automatic));

    // 12 valid curves: right end corners, consecutive vertices joined by edges, simple, and
    // pairwise disjoint except at shared corners.
    let topo = &map.mesh.topology;
    let mut owner = vec![usize::MAX; map.mesh.n_vertices()];
    for (k, c) in map.curves.iter().enumerate() {
        let v = &c.vertices;
        assert_eq!(
            v[0], corners[EDGES[k][0] as usize],
            "{name}: curve {k} start"
        );
        assert_eq!(
            *v.last().unwrap(),
            corners[EDGES[k][1] as usize],
            "{name}: curve {k} end"
        );
        assert!(v.len() >= 2);
        for w in v.windows(2) {
            assert!(
                topo.edge_between(w[0], w[1]).is_some(),
                "{name}: curve {k} jumps"
            );
        }
        for &x in &v[1..v.len() - 1] {
            assert_eq!(
                owner[x as usize],
                usize::MAX,
                "{name}: curves meet at vertex {x}"
            );
            assert!(
                !corners.contains(&x),
                "{name}: curve {k} passes through a corner"
            );
            owner[x as usize] = k;
        }
        assert_eq!(c.params[0], 0.0);
        assert_eq!(*c.params.last().unwrap(), 1.0);
        assert!(c.params.windows(2).all(|w| w[0] <= w[1]));
    }

    // Corner sectors: three per corner, summing to 360°; where every curve left its corners
    // inside the balanced cones, none is wider than 170° or narrower than 60° (a sector of
    // 180° or more would leave the corner copy's pillow hex inverted).
    let report = &map.report;
    for (ci, sectors) in report.corner_sectors_deg.iter().enumerate() {
        if report.cones_dropped {
            // Plain shortest paths may wind around a thin blade: no order in the plane.
            continue;
        }
        let sum: f64 = sectors.iter().sum();
        assert!(
            (sum - 360.0).abs() < 1e-6,
            "{name}: corner {ci} sectors {sectors:?}"
        );
        if report.relaxed_cones == 0 {
            assert!(
                sectors.iter().all(|&a| (60.0..=170.0).contains(&a)),
                "{name}: corner {ci} sectors {sectors:?}"
            );
        }
    }
    assert_eq!(
        report.corner_sector_range_deg[1],
        report
            .corner_sectors_deg
            .iter()
            .flatten()
            .fold(0.0, |a: f64, &b| a.max(b))
    );

    // 6 disk patches (checked by the stage) covering every working triangle exactly once.
    assert_eq!(map.faces.len(), 6);
    let total: usize = map.faces.iter().map(|f| f.solution.triangles.len()).sum();
    assert_eq!(total, map.mesh.n_triangles(), "{name}");
    for (f, fp) in map.faces.iter().enumerate() {
        let s = &fp.solution;
        assert_eq!(s.face, CubeFace::ALL[f]);
        // 0 flipped triangles (exact predicate), and mapped area 1.
        let flipped = s
            .local_triangles
            .iter()
            .filter(|t| {
                orient2d(
                    s.uv[t[0] as usize],
                    s.uv[t[1] as usize],
                    s.uv[t[2] as usize],
                ) <= 0.0
            })
            .count();
        assert_eq!(flipped, 0, "{name}: face {f}");
        assert_eq!(s.flips_final, 0);
        let area: f64 = s
            .local_triangles
            .iter()
            .map(|t| {
                0.5 * (s.uv[t[1] as usize] - s.uv[t[0] as usize])
                    .perp_dot(s.uv[t[2] as usize] - s.uv[t[0] as usize])
            })
            .sum();
        assert!((area - 1.0).abs() <= 1e-12, "{name}: face {f} area {area}");
        let r = &map.report.patches[f];
        assert!((r.mapped_area - 1.0).abs() <= 1e-12);
        assert!(r.min_area_ratio > 0.0 && r.max_area_ratio.is_finite());
        assert!(s
            .uv
            .iter()
            .all(|p| p.x >= 0.0 && p.x <= 1.0 && p.y >= 0.0 && p.y <= 1.0));
    }

    // Every input vertex maps into the square of its own patch(es) and back to itself exactly.
    for v in 0..input.n_vertices() as u32 {
        let p = input.positions[v as usize];
        let c = map.cube[v as usize];
        let faces = map.faces_of_vertex(v);
        assert!(!faces.is_empty(), "{name}: vertex {v} not on the cube: {c}");
        assert_eq!(map.surface_point(c), p, "{name}: vertex {v}");
        for face in faces {
            let uv = map.vertex_uv(face, v);
            assert!(uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0);
            assert_eq!(
                map.surface_point_on_face(face, uv),
                p,
                "{name}: vertex {v} on {face:?}"
            );
            assert_eq!(face.embed(uv), c, "{name}: embed/project round trip");
        }
    }
    for (i, &v) in corners.iter().enumerate() {
        assert_eq!(
            map.cube[v as usize],
            tsolid::math::cube::corner_position(i as u8)
        );
    }

    // Seams: both faces of each cube edge give the same point (≤ 1e-12 × diagonal), the 3-D
    // entry point is one evaluation, and points just inside each face approach it.
    for (k, &[a, b]) in EDGES.iter().enumerate() {
        let faces: Vec<CubeFace> = CubeFace::ALL
            .into_iter()
            .filter(|f| f.corners().contains(&a) && f.corners().contains(&b))
            .collect();
        assert_eq!(faces.len(), 2);
        for i in 0..=64 {
            let t = i as f64 / 64.0 + if i % 2 == 1 { 1e-3 / 7.0 } else { 0.0 };
            let t = t.min(1.0);
            let q = tsolid::mapping::curves::edge_point(k, t);
            let p3 = map.surface_point(q);
            for &face in &faces {
                let uv = face.project(q);
                let pf = map.surface_point_on_face(face, uv);
                assert!(
                    (pf - p3).length() <= 1e-12 * diag,
                    "{name}: edge {k} t {t} face {face:?}"
                );
                // Just inside the face: continuity of the piecewise-linear map.
                let centre = DVec2::splat(0.5);
                let inside = uv + (centre - uv) * 1e-13;
                let pi = map.surface_point_on_face(face, inside);
                assert!(
                    (pi - p3).length() <= 1e-9 * diag,
                    "{name}: edge {k} inside {face:?}"
                );
            }
        }
    }

    // Samples: one per working vertex plus one per triangle, all consistent with the map.
    let samples = map.samples();
    assert_eq!(
        samples.len(),
        map.mesh.n_vertices() + map.mesh.n_triangles()
    );
    for s in samples.iter().step_by(97) {
        assert!(
            (map.surface_point(s.cube) - s.surface).length() <= 1e-12 * diag,
            "{name}"
        );
    }
}

macro_rules! mesh_tests {
    ($($test:ident => $file:literal),* $(,)?) => {$(
        #[test]
        fn $test() {
            check_mesh($file);
        }
    )*};
}

mesh_tests! {
    duck => "duck.obj",
    fish_blub_lowres => "fish_blub_lowres.obj",
    cubespikes => "cubespikes.obj",
    spot => "spot.obj",
    bunny_closed => "bunny_closed.obj",
    homer => "homer.obj",
    fandisk => "fandisk.obj",
    cheburashka => "cheburashka.obj",
    fish_blub => "fish_blub.obj",
    hand => "hand.obj",
    sword => "sword.obj",
    armadillo => "armadillo.obj",
    nefertiti => "nefertiti.obj",
    igea => "igea.obj",
    paper_duck_319 => "paper/duck_319.obj",
    paper_fish_2674 => "paper/fish_2674.obj",
    paper_cow_3661 => "paper/cow_3661.obj",
    paper_egea_4500 => "paper/egea_4500.obj",
    paper_bunny_4833 => "paper/bunny_4833.obj",
}

#[test]
fn coarse_fixtures_are_refined_and_still_map() {
    // 18 and 66 vertices: corners of valence 4, curves that must share the few edges.
    let e1 = check_input("icosphere(1)", tsolid::mesh::fixtures::icosphere(1));
    let r1 = &e1.resources().patch_map.as_ref().unwrap().report;
    assert!(r1.refinement_rounds > 0, "{r1:?}");
    assert!(r1.working_vertices > r1.input_vertices);
    let e2 = check_input("icosphere(2)", tsolid::mesh::fixtures::icosphere(2));
    // On such coarse meshes the corner cones would cut the fans into slivers: the working
    // mesh stays within the growth bound (plain curves are kept when the cones exceed it).
    for e in [&e1, &e2] {
        let r = &e.resources().patch_map.as_ref().unwrap().report;
        assert!(
            r.cones_dropped || r.working_vertices as f64 <= 1.25 * r.input_vertices as f64 + 64.0,
            "{r:?}"
        );
    }
    // Every added vertex lies on its recorded input triangle.
    let map = e1.resources().patch_map.clone().unwrap();
    let input = &e1.resources().input_mesh;
    for (v, o) in map.mesh.origin.iter().enumerate() {
        let [a, b, c] = input.triangle_positions(o.triangle as usize);
        let p = a * o.bary[0] + b * o.bary[1] + c * o.bary[2];
        assert!((p - map.mesh.positions[v]).length() <= 1e-15 * input.diagonal());
        assert!(
            o.bary.iter().all(|&x| x >= 0.0) && (o.bary.iter().sum::<f64>() - 1.0).abs() < 1e-15
        );
    }
    // The octahedron has 6 vertices: no 8 distinct corners.
    let mut engine = Engine::new(
        tsolid::mesh::fixtures::octahedron(),
        Config::paper_defaults(),
    )
    .unwrap();
    assert!(matches!(
        engine.run_until(StageId::MapPatches),
        Err(Error::Stage {
            stage: StageId::SelectCorners,
            source: StageError::Mapping(MappingError::TooFewVertices { n_vertices: 6 })
        })
    ));
}

#[test]
fn all_nineteen_meshes_are_listed() {
    assert_eq!(MESHES.len(), 19);
    for m in MESHES {
        assert!(Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/meshes")
            .join(m)
            .exists());
    }
}

#[test]
fn corner_overrides_are_checked() {
    // Out of range: named at stage time.
    let mut config = Config::paper_defaults();
    config.corners.corners = Some([0, 1, 2, 3, 4, 5, 6, 1_000_000]);
    match mapped("duck.obj", config) {
        Err(Error::Stage {
            stage: StageId::SelectCorners,
            source:
                StageError::Mapping(MappingError::CornerOutOfRange {
                    corner: 7,
                    vertex: 1_000_000,
                    n_vertices: 256,
                }),
        }) => {}
        other => panic!("{:?}", other.err()),
    }
    // The CLI path: `--set corners.corners=[..]` parses into the section.
    let mut config = Config::paper_defaults();
    config.set("corners.corners", "[1,2,3,4,5,6,7,8]").unwrap();
    assert_eq!(config.corners.corners, Some([1, 2, 3, 4, 5, 6, 7, 8]));
    assert!(matches!(
        config.set("corners.corners", "[1,2,3,4,5,6,7,1]"),
        Err(tsolid::ConfigError::BadCorners { .. })
    ));
    // Repeated: rejected by config validation.
    let mut config = Config::paper_defaults();
    config.corners.corners = Some([0, 1, 2, 3, 4, 5, 6, 0]);
    assert!(matches!(
        Engine::new(load("duck.obj"), config),
        Err(Error::Config(tsolid::ConfigError::BadCorners { .. }))
    ));
    // A valid override (the automatic corners, permuted by a rotation of the cube that
    // keeps the orientation) is used as given and still maps bijectively.
    let auto = mapped("duck.obj", Config::paper_defaults()).unwrap();
    let c = auto.resources().corners.as_ref().unwrap().vertices;
    // Rotation by 90° about z: C0→C1→C2→C3→C0, C4→C5→C6→C7→C4 (new Ci = old C(i-1)).
    let rotated = [c[3], c[0], c[1], c[2], c[7], c[4], c[5], c[6]];
    let mut config = Config::paper_defaults();
    config.corners.corners = Some(rotated);
    let engine = mapped("duck.obj", config).unwrap();
    let res = engine.resources();
    assert_eq!(res.corners.as_ref().unwrap().vertices, rotated);
    assert!(res
        .patch_map
        .as_ref()
        .unwrap()
        .report
        .patches
        .iter()
        .all(|p| p.flips_final == 0));
    // No refinement budget on a mirrored (orientation-reversing) override of a coarse mesh
    // either succeeds or names the blocked curve, never panics.
    let mirrored = [c[1], c[0], c[3], c[2], c[5], c[4], c[7], c[6]];
    let mut config = Config::paper_defaults();
    config.corners.corners = Some(mirrored);
    config.curves.max_refinement_rounds = 0;
    match mapped("duck.obj", config) {
        Ok(e) => assert!(e.resources().patch_map.is_some()),
        Err(Error::Stage {
            stage: StageId::TraceCubeEdges,
            source: StageError::Mapping(MappingError::CurveBlocked { rounds: 0, .. }),
        }) => {}
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn stages_write_what_they_declare_and_outputs_render() {
    let mut engine = Engine::new(load("paper/duck_319.obj"), Config::paper_defaults()).unwrap();
    engine.run_until(StageId::ScreenMesh).unwrap();
    for &stage in &[
        StageId::SelectCorners,
        StageId::TraceCubeEdges,
        StageId::PartitionPatches,
        StageId::MapPatches,
    ] {
        let desc = tsolid::systems::desc(stage);
        let before: Vec<u64> = tsolid::Data::all()
            .iter()
            .map(|b| tsolid::access::fingerprint(engine.world(), engine.resources(), b))
            .collect();
        engine.run_stage(stage).unwrap();
        for (i, b) in tsolid::Data::all().iter().enumerate() {
            let after = tsolid::access::fingerprint(engine.world(), engine.resources(), b);
            if after != before[i] {
                assert!(
                    desc.writes.contains(b),
                    "{stage} wrote {:?} undeclared",
                    b.names()
                );
            } else {
                assert!(
                    !desc.writes.contains(b),
                    "{stage} declared {:?} but did not change it",
                    b.names()
                );
            }
        }
    }
    let map = engine.resources().patch_map.clone().unwrap();
    let vtu = tsolid::mapping::output::patches_vtu(&map);
    assert!(vtu.contains("Name=\"patch\"") && vtu.contains("Name=\"curve\""));
    let n_lines: usize = map.curves.iter().map(|c| c.vertices.len() - 1).sum();
    assert!(vtu.contains(&format!(
        "NumberOfCells=\"{}\"",
        map.mesh.n_triangles() + n_lines
    )));
    let obj = tsolid::mapping::output::cube_map_obj(&map);
    assert_eq!(
        obj.lines().filter(|l| l.starts_with("v ")).count(),
        map.mesh.n_vertices()
    );
    assert_eq!(
        obj.lines().filter(|l| l.starts_with("f ")).count(),
        map.mesh.n_triangles()
    );
    let json = serde_json::to_string(&map.report).unwrap();
    assert!(json.contains("\"curve_lengths\""));
    // The same map twice: bit-identical.
    let again = mapped("paper/duck_319.obj", Config::paper_defaults()).unwrap();
    assert_eq!(
        again.resources().patch_map.as_ref().unwrap().fingerprint(),
        map.fingerprint()
    );
}

fn small_maps() -> &'static Vec<(f64, Arc<PatchMap>)> {
    static MAPS: OnceLock<Vec<(f64, Arc<PatchMap>)>> = OnceLock::new();
    MAPS.get_or_init(|| {
        [
            "duck.obj",
            "paper/duck_319.obj",
            "fish_blub_lowres.obj",
            "cubespikes.obj",
        ]
        .iter()
        .map(|m| {
            let e = mapped(m, Config::paper_defaults()).unwrap();
            let r = e.resources();
            (r.input_mesh.diagonal(), r.patch_map.clone().unwrap())
        })
        .collect()
    })
}

fn distance_to_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> f64 {
    // Closest point on a triangle (Ericson, Real-Time Collision Detection 5.1.5).
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (p - a).length();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (p - b).length();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (p - (a + ab * (d1 / (d1 - d3)))).length();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (p - c).length();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (p - (a + ac * (d2 / (d2 - d6)))).length();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).length();
    }
    let denom = 1.0 / (va + vb + vc);
    (p - (a + ab * (vb * denom) + ac * (vc * denom))).length()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn random_square_points_land_on_the_input_surface(
        m in 0usize..4, f in 0usize..6, u in 0.0f64..=1.0, v in 0.0f64..=1.0
    ) {
        let (diag, map) = &small_maps()[m];
        let face = CubeFace::ALL[f];
        let uv = DVec2::new(u, v);
        let p = map.surface_point_on_face(face, uv);
        let loc = map.locate_on_face(face, uv);
        let tri = map.input_triangles[loc.triangle as usize];
        let corners = tri.map(|x| map.mesh.positions[x as usize]);
        prop_assert!(distance_to_triangle(p, corners) <= 1e-12 * diag);
        prop_assert!(loc.bary.iter().all(|&b| b >= -1e-12));
        prop_assert!((loc.bary.iter().sum::<f64>() - 1.0).abs() <= 1e-12);
        let from_bary = corners[0] * loc.bary[0] + corners[1] * loc.bary[1] + corners[2] * loc.bary[2];
        if uv.x > 0.0 && uv.x < 1.0 && uv.y > 0.0 && uv.y < 1.0 {
            prop_assert!((from_bary - p).length() <= 1e-12 * diag);
        }
        // The 3-D entry point agrees with the per-face one.
        let q = map.surface_point(face.embed(uv));
        prop_assert!((q - p).length() <= 1e-12 * diag);
    }
}

#[test]
fn the_map_is_bit_identical_for_any_thread_count() {
    let run = |threads: usize| {
        let pool = Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap(),
        );
        let mut engine = Engine::new(load("paper/fish_2674.obj"), Config::paper_defaults())
            .unwrap()
            .with_thread_pool(pool);
        engine.run_until(StageId::MapPatches).unwrap();
        let map = engine.resources().patch_map.clone().unwrap();
        let probe: Vec<DVec3> = (0..500)
            .map(|i| {
                let face = CubeFace::ALL[i % 6];
                face.embed(DVec2::new(
                    (i as f64 * 0.618).fract(),
                    (i as f64 * 0.377).fract(),
                ))
            })
            .collect();
        (map.fingerprint(), map.surface_points(&probe))
    };
    let (h1, p1) = run(1);
    let (h2, p2) = run(2);
    assert_eq!(h1, h2);
    assert_eq!(p1, p2);
}

#[test]
fn folded_cotangent_maps_fall_back_to_mean_value_weights() {
    // cheburashka's ears fold one patch over with cotangent weights.
    let engine = mapped("cheburashka.obj", Config::paper_defaults()).unwrap();
    let report = &engine.resources().patch_map.as_ref().unwrap().report;
    let fallback: Vec<_> = report
        .patches
        .iter()
        .filter(|p| p.weights == tsolid::mapping::harmonic::WeightKind::MeanValue)
        .collect();
    assert!(!fallback.is_empty());
    for p in fallback {
        assert!(p.flips_cot > 0 && p.flips_final == 0, "{p:?}");
    }
    let diag = engine
        .diagnostics()
        .iter()
        .any(|(s, d)| *s == StageId::MapPatches && d.code == "mean_value_fallback");
    assert!(diag);
}

/// The balanced departure cones (`curves.corner_cone_degrees`) narrow the widest corner sector
/// on the paper's meshes: plain shortest paths leave sectors of up to ~300° (the corner
/// copy's pillow hex is then inverted whatever the optimiser does); with the cones every
/// sector is below 170°.
#[test]
fn corner_cones_balance_the_sectors() {
    for name in [
        "paper/duck_319.obj",
        "paper/bunny_4833.obj",
        "paper/cow_3661.obj",
        "paper/fish_2674.obj",
    ] {
        let widest = |degrees: f64| {
            let mut config = Config::paper_defaults();
            config.curves.corner_cone_degrees = degrees;
            let engine = mapped(name, config).unwrap();
            let r = &engine.resources().patch_map.as_ref().unwrap().report;
            (r.corner_sector_range_deg, r.relaxed_cones, r.cones_dropped)
        };
        let (off, relaxed_off, dropped_off) = widest(0.0);
        let (on, _, dropped_on) = widest(25.0);
        assert_eq!(
            (relaxed_off, dropped_off, dropped_on),
            (0, false, false),
            "{name}"
        );
        assert!(on[1] < 170.0 && on[0] > 60.0, "{name}: cones {on:?}");
        assert!(on[1] < off[1], "{name}: cones {on:?} vs plain {off:?}");
    }
}
