//! Mesh input and validation: every real mesh of `tests/data/meshes` (accepted with the V/F of
//! the manifest, or rejected with the defect it names) and synthetic malformed files.

mod common;

use std::path::{Path, PathBuf};

use common::{obj, off, ply_ascii, ply_binary, scratch, stl_ascii, stl_binary, write, Poly};
use tsolid::io::{RawMesh, ReadOptions};
use tsolid::mesh::fixtures;

use tsolid::config::SelfIntersectionPolicy;
use tsolid::io::{self, Format, Location, ReadError};
use tsolid::{Config, Engine, Error, InputDefect, InputMesh, MeshReport, StageError, StageId};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/meshes")
        .join(rel)
}

fn load(rel: &str) -> Result<(InputMesh, MeshReport), Error> {
    io::load_mesh(&data(rel))
}

fn defect(rel: &str) -> InputDefect {
    match load(rel) {
        Err(Error::InvalidInput(d)) => d,
        other => panic!("{rel}: expected an input defect, got {other:?}"),
    }
}

/// The 14 accepted meshes with V and F from `manifest.json`, plus the 5 paper-sized ones.
fn accepted() -> Vec<(String, usize, usize)> {
    let text = std::fs::read_to_string(data("manifest.json")).expect("manifest.json is readable");
    let manifest: serde_json::Value = serde_json::from_str(&text).expect("manifest.json parses");
    let mut list: Vec<(String, usize, usize)> = manifest["accepted"]
        .as_array()
        .expect("accepted list")
        .iter()
        .map(|e| {
            (
                e["file"].as_str().expect("file").to_string(),
                e["V"].as_u64().expect("V") as usize,
                e["F"].as_u64().expect("F") as usize,
            )
        })
        .collect();
    assert_eq!(list.len(), 14);
    // MANIFEST.md, "Paper-sized stand-ins".
    for (file, v, f) in [
        ("paper/duck_319.obj", 319, 634),
        ("paper/fish_2674.obj", 2674, 5344),
        ("paper/egea_4500.obj", 4500, 8996),
        ("paper/bunny_4833.obj", 4833, 9662),
        ("paper/cow_3661.obj", 3661, 7318),
    ] {
        list.push((file.to_string(), v, f));
    }
    list
}

fn screen(mesh: InputMesh, policy: SelfIntersectionPolicy) -> Result<Engine, Error> {
    let mut config = Config::paper_defaults();
    config.mesh.self_intersections = policy;
    let mut engine = Engine::new(mesh, config)?;
    engine.run_until(StageId::ScreenMesh)?;
    Ok(engine)
}

#[test]
fn every_accepted_mesh_is_accepted_with_the_manifest_counts_and_no_intersections() {
    for (file, v, f) in accepted() {
        let (mesh, report) = load(&file).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!((mesh.n_vertices(), mesh.n_triangles()), (v, f), "{file}");
        assert_eq!(
            mesh.topology.n_edges(),
            v + f - 2,
            "{file}: Euler characteristic 2"
        );
        assert_eq!(report.welded_vertices, 0, "{file}");
        assert_eq!(report.unreferenced_vertices, 0, "{file}");
        assert!(!report.flipped, "{file}");
        assert!(mesh.volume() > 0.0, "{file}");
        let engine =
            screen(mesh, SelfIntersectionPolicy::Reject).unwrap_or_else(|e| panic!("{file}: {e}"));
        let stats = engine.resources().surface_stats.as_ref().expect("stats");
        assert_eq!(stats.self_intersecting_pairs, 0, "{file}");
    }
}

#[test]
fn genus_meshes_are_rejected_with_their_genus() {
    for (file, euler, genus) in [
        ("invalid/genus1_torus.obj", 0, 1),
        ("invalid/genus1_kitten_lowres.obj", 0, 1),
        ("invalid/genus4_fertility.obj", -6, 4),
    ] {
        assert_eq!(
            defect(file),
            InputDefect::WrongGenus { euler, genus },
            "{file}"
        );
    }
}

#[test]
fn open_bunny_has_223_boundary_edges_in_5_holes_and_1113_unreferenced_vertices() {
    match defect("invalid/open_stanford_bunny.obj") {
        InputDefect::OpenSurface {
            count,
            loops,
            first,
        } => {
            assert_eq!((count, loops), (223, 5));
            assert_eq!(first.len(), tsolid::mesh::MAX_LISTED);
        }
        other => panic!("expected OpenSurface, got {other:?}"),
    }
    // tobj drops the 1113 vertices no face uses; the reader still counts them.
    let read = io::read_mesh_detailed(
        &data("invalid/open_stanford_bunny.obj"),
        &ReadOptions::default(),
    )
    .expect("readable");
    assert_eq!(read.format, Format::Obj);
    assert_eq!(read.raw.positions.len(), 34834);
    assert_eq!(read.dropped_unreferenced, 1113);
    assert_eq!(read.raw.triangles.len(), 69451);
}

#[test]
fn non_manifold_and_multi_component_meshes_are_rejected_with_their_defect() {
    match defect("invalid/nonmanifold_vertex_cow.obj") {
        InputDefect::NonManifoldVertices { count, .. } => assert_eq!(count, 1),
        other => panic!("cow: {other:?}"),
    }
    match defect("invalid/nonmanifold_edges_beetle.obj") {
        InputDefect::NonManifoldEdges { count, .. } => assert_eq!(count, 47),
        other => panic!("beetle: {other:?}"),
    }
    assert_eq!(
        defect("invalid/two_components_spheres.obj"),
        InputDefect::MultipleComponents {
            count: 2,
            sizes: vec![1056, 1056]
        }
    );
}

#[test]
fn coincident_vertex_cow_becomes_non_manifold_after_welding() {
    let raw = io::read_mesh(&data("invalid/coincident_vertices_cow.obj")).expect("readable");
    let mut keys: Vec<[u64; 3]> = raw
        .positions
        .iter()
        .map(|p| p.to_array().map(f64::to_bits))
        .collect();
    assert_eq!(keys.len(), 2762);
    keys.sort_unstable();
    keys.dedup();
    assert_eq!(keys.len(), 2761, "exactly one pair of coincident vertices");
    match defect("invalid/coincident_vertices_cow.obj") {
        InputDefect::NonManifoldEdges { count, first } => {
            assert_eq!(count, 1);
            assert_eq!(first.len(), 1);
        }
        other => panic!("{other:?}"),
    }
}

/// (file, pairs found, of which share a vertex, flipped). The vertex-disjoint pairs (1 and 2)
/// are what MANIFEST.md's checker counts (it skips vertex-sharing pairs).
const SELF_INTERSECTING: [(&str, usize, usize, bool); 2] = [
    ("invalid/self_intersecting_wingnut.obj", 3, 2, false),
    ("invalid/self_intersecting_horse.obj", 4, 2, true),
];

#[test]
fn self_intersecting_meshes_pass_validation_and_fail_the_screen_by_default() {
    for (file, pairs, sharing, flipped) in SELF_INTERSECTING {
        let (mesh, report) = load(file).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(report.flipped, flipped, "{file}");
        assert_eq!(
            report
                .diagnostics
                .iter()
                .any(|d| d.code == "flipped_inward_mesh"),
            flipped,
            "{file}"
        );
        let found = tsolid::mesh::self_intersections(&mesh, 8);
        assert_eq!(
            (found.count, found.sharing_vertex),
            (pairs, sharing),
            "{file}"
        );
        match screen(mesh.clone(), SelfIntersectionPolicy::Reject) {
            Err(Error::Stage {
                stage: StageId::ScreenMesh,
                source: StageError::Input(InputDefect::SelfIntersections { count, first }),
            }) => {
                assert_eq!(count, pairs, "{file}");
                assert_eq!(first, found.first, "{file}");
                assert!(first.windows(2).all(|w| w[0] < w[1]));
            }
            other => panic!("{file}: expected SelfIntersections, got {:?}", other.err()),
        }
        let engine =
            screen(mesh, SelfIntersectionPolicy::Warn).unwrap_or_else(|e| panic!("{file}: {e}"));
        let stats = engine.resources().surface_stats.as_ref().expect("stats");
        assert_eq!(stats.self_intersecting_pairs, pairs);
        assert_eq!(stats.first_intersecting_pairs, found.first);
        assert!(engine
            .diagnostics()
            .iter()
            .any(|(stage, d)| *stage == StageId::ScreenMesh && d.code == "self_intersections"));
    }
}

#[test]
fn self_intersection_screen_is_independent_of_the_thread_count() {
    let (mesh, _) = load("invalid/self_intersecting_horse.obj").expect("loads");
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| {
                tsolid::mesh::self_intersect::intersecting_pairs(&mesh.positions, &mesh.triangles)
            })
    };
    assert_eq!(run(1), run(3));
}

// ---------------------------------------------------------------------------------------------
// Synthetic files
// ---------------------------------------------------------------------------------------------

fn octa() -> Poly {
    Poly::from_raw(&fixtures::octahedron_raw())
}

fn read_err(path: &Path) -> ReadError {
    match io::read_mesh(path) {
        Err(e) => e,
        Ok(raw) => panic!(
            "{}: expected a read error, read {} vertices",
            path.display(),
            raw.positions.len()
        ),
    }
}

fn load_defect(path: &Path) -> InputDefect {
    match io::load_mesh(path) {
        Err(Error::InvalidInput(d)) => d,
        other => panic!(
            "{}: expected an input defect, got {other:?}",
            path.display()
        ),
    }
}

#[test]
fn empty_file_is_a_named_read_error() {
    let dir = scratch("empty");
    for name in [
        "empty.obj",
        "empty.stl",
        "empty.ply",
        "empty.off",
        "empty.xyz",
    ] {
        let path = write(&dir, name, "");
        assert!(
            matches!(read_err(&path), ReadError::Empty { path: p } if p == path),
            "{name}"
        );
    }
}

#[test]
fn truncated_files_say_what_is_missing_and_where() {
    let dir = scratch("truncated");
    let m = octa();
    // OBJ cut inside the last face record.
    let text = obj(&m);
    let cut = &text[..text.len() - 4];
    let lines = cut.lines().count();
    match read_err(&write(&dir, "cut.obj", cut)) {
        ReadError::Truncated {
            format: Format::Obj,
            location,
            expected,
            ..
        } => {
            assert_eq!(location, Location::Line(lines));
            assert!(expected.contains("at least 3 vertices"), "{expected}");
        }
        other => panic!("obj: {other:?}"),
    }
    // OFF with fewer vertex lines than the header announces.
    let text = off(&m);
    let cut: String = text.lines().take(3 + 4).map(|l| format!("{l}\n")).collect();
    match read_err(&write(&dir, "cut.off", &cut)) {
        ReadError::Truncated {
            format: Format::Off,
            location,
            expected,
            ..
        } => {
            assert_eq!(location, Location::Line(7));
            assert_eq!(expected, "6 vertex lines, found 4");
        }
        other => panic!("off: {other:?}"),
    }
    // Binary STL cut in the middle of facet 5.
    let bytes = stl_binary(&m);
    let cut = &bytes[..84 + 50 * 5 + 20];
    match read_err(&write(&dir, "cut.stl", cut)) {
        ReadError::Truncated {
            format: Format::StlBinary,
            location,
            expected,
            ..
        } => {
            assert_eq!(location, Location::Byte(84 + 250 + 20));
            assert!(expected.contains("8 facets (484 bytes)"), "{expected}");
            assert!(expected.contains("facet 5 is cut"), "{expected}");
        }
        other => panic!("stl: {other:?}"),
    }
    // ASCII STL cut inside a facet.
    let text = stl_ascii(&m);
    let cut = &text[..text.len() / 2];
    assert!(matches!(
        read_err(&write(&dir, "cut_ascii.stl", cut)),
        ReadError::Truncated {
            format: Format::StlAscii,
            location: Location::Line(_),
            ..
        }
    ));
    // Binary PLY (both byte orders) cut inside the face list.
    for little in [true, false] {
        let bytes = ply_binary(&m, little);
        let cut = &bytes[..bytes.len() - 30];
        let format = if little {
            Format::PlyBinaryLe
        } else {
            Format::PlyBinaryBe
        };
        match read_err(&write(&dir, "cut_bin.ply", cut)) {
            ReadError::Truncated {
                format: f,
                location,
                expected,
                ..
            } => {
                assert_eq!(f, format);
                assert_eq!(location, Location::Byte(cut.len() as u64));
                assert!(expected.contains("`face` elements"), "{expected}");
            }
            other => panic!("ply: {other:?}"),
        }
    }
    // ASCII PLY missing its last face lines.
    let text = ply_ascii(&m);
    let keep = text.lines().count() - 3;
    let cut: String = text.lines().take(keep).map(|l| format!("{l}\n")).collect();
    match read_err(&write(&dir, "cut_ascii.ply", &cut)) {
        ReadError::Truncated {
            format: Format::PlyAscii,
            location,
            expected,
            ..
        } => {
            assert_eq!(location, Location::Line(keep));
            assert!(
                expected.starts_with("8 `face` elements, the file ends in element 6"),
                "{expected}"
            );
        }
        other => panic!("ply ascii: {other:?}"),
    }
}

#[test]
fn nan_coordinate_is_a_non_finite_defect() {
    let dir = scratch("nan");
    let text = obj(&octa()).replace("v 0.0 -1.0 0.0", "v 0.0 NaN 0.0");
    let path = write(&dir, "nan.obj", text);
    // tobj numbers OBJ vertices in order of first use by a face: file vertex 4 (1-based) is
    // used fifth, after vertices 1, 3, 5, 2.
    assert_eq!(
        load_defect(&path),
        InputDefect::NonFiniteCoordinates {
            count: 1,
            first: vec![4]
        }
    );
    let path = write(
        &dir,
        "nan.off",
        off(&octa()).replace("0.0 -1.0 0.0", "0.0 NaN 0.0"),
    );
    assert_eq!(
        load_defect(&path),
        InputDefect::NonFiniteCoordinates {
            count: 1,
            first: vec![3]
        }
    );
}

#[test]
fn out_of_range_and_huge_indices_name_the_line() {
    let dir = scratch("index");
    let mut m = octa();
    m.faces[2] = vec![0, 1, 6];
    match read_err(&write(&dir, "range.obj", obj(&m))) {
        ReadError::IndexOutOfRange {
            location,
            index,
            vertices,
            ..
        } => {
            assert_eq!((location, index, vertices), (Location::Line(10), 7, 6));
        }
        other => panic!("{other:?}"),
    }
    match read_err(&write(&dir, "range.off", off(&m))) {
        ReadError::IndexOutOfRange {
            location,
            index,
            vertices,
            ..
        } => {
            assert_eq!((location, index, vertices), (Location::Line(12), 6, 6));
        }
        other => panic!("{other:?}"),
    }
    let text = obj(&octa()) + "f 1 2 99999999999\n";
    match read_err(&write(&dir, "huge.obj", text)) {
        ReadError::IndexOutOfRange {
            location,
            index,
            vertices,
            ..
        } => {
            assert_eq!(
                (location, index, vertices),
                (Location::Line(16), 99_999_999_999, 6)
            );
        }
        other => panic!("{other:?}"),
    }
    let text = obj(&octa()) + "f 1 2 0\n";
    assert!(matches!(
        read_err(&write(&dir, "zero.obj", text)),
        ReadError::IndexOutOfRange {
            index: 0,
            location: Location::Line(16),
            ..
        }
    ));
}

#[test]
fn binary_garbage_is_not_read_as_text() {
    let dir = scratch("garbage");
    // A deterministic pseudo-random byte soup whose size is no binary STL size.
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let bytes: Vec<u8> = (0..1001)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 24) as u8
        })
        .collect();
    assert!(matches!(
        read_err(&write(&dir, "garbage.obj", &bytes)),
        ReadError::NotText {
            format: Format::Obj,
            location: Location::Byte(_),
            ..
        }
    ));
    assert!(matches!(
        read_err(&write(&dir, "garbage.bin", &bytes)),
        ReadError::UnknownFormat { ref extension, .. } if extension == "bin"
    ));
    assert!(matches!(
        read_err(&write(&dir, "garbage.stl", &bytes)),
        ReadError::Truncated {
            format: Format::StlBinary,
            ..
        }
    ));
    assert!(matches!(
        read_err(&write(&dir, "garbage.ply", &bytes)),
        ReadError::Syntax {
            format: Format::PlyAscii,
            location: Location::Line(1),
            ..
        }
    ));
}

#[test]
fn too_small_and_comment_only_files() {
    let dir = scratch("small");
    let tri = Poly {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        faces: vec![vec![0, 1, 2]],
    };
    assert_eq!(
        load_defect(&write(&dir, "triangle.obj", obj(&tri))),
        InputDefect::TooSmall {
            vertices: 3,
            triangles: 1
        }
    );
    let mut tet = Poly::from_raw(&fixtures::tetrahedron_raw());
    tet.faces.pop();
    assert_eq!(
        load_defect(&write(&dir, "open_tet.off", off(&tet))),
        InputDefect::TooSmall {
            vertices: 4,
            triangles: 3
        }
    );
    assert_eq!(
        load_defect(&write(&dir, "comments.obj", "# nothing\n# here\n\n")),
        InputDefect::TooSmall {
            vertices: 0,
            triangles: 0
        }
    );
}

#[test]
fn open_octahedron_reports_its_hole() {
    let dir = scratch("open");
    let mut m = octa();
    m.faces.remove(0);
    match load_defect(&write(&dir, "open.off", off(&m))) {
        InputDefect::OpenSurface {
            count,
            loops,
            first,
        } => {
            assert_eq!((count, loops), (3, 1));
            assert_eq!(first, vec![[0, 2], [0, 4], [2, 4]]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn two_disjoint_tetrahedra_are_two_components() {
    let dir = scratch("components");
    let mut m = Poly::from_raw(&fixtures::tetrahedron_raw());
    let n = m.positions.len();
    let shifted: Vec<[f64; 3]> = m
        .positions
        .iter()
        .map(|p| [p[0] + 5.0, p[1], p[2]])
        .collect();
    m.positions.extend(shifted);
    let faces: Vec<Vec<usize>> = m
        .faces
        .iter()
        .map(|f| f.iter().map(|v| v + n).collect())
        .collect();
    m.faces.extend(faces);
    assert_eq!(
        load_defect(&write(&dir, "two.ply", ply_ascii(&m))),
        InputDefect::MultipleComponents {
            count: 2,
            sizes: vec![4, 4]
        }
    );
}

#[test]
fn torus_has_genus_one() {
    let dir = scratch("torus");
    let m = Poly::from_raw(&fixtures::torus_raw(12, 8));
    assert_eq!(
        load_defect(&write(&dir, "torus.ply", ply_binary(&m, true))),
        InputDefect::WrongGenus { euler: 0, genus: 1 }
    );
}

#[test]
fn duplicated_and_zero_area_faces() {
    let dir = scratch("degenerate");
    let mut m = octa();
    m.faces.push(vec![2, 4, 0]); // face 0 again, rotated
    assert_eq!(
        load_defect(&write(&dir, "dup.obj", obj(&m))),
        InputDefect::DuplicateTriangles {
            count: 1,
            first: vec![(0, 8)]
        }
    );
    let mut m = octa();
    m.positions.push([0.0, 0.0, 0.0]);
    m.faces.push(vec![0, 6, 1]); // collinear corners
    assert_eq!(
        load_defect(&write(&dir, "flat.obj", obj(&m))),
        InputDefect::DegenerateTriangles {
            count: 1,
            first: vec![8]
        }
    );
}

#[test]
fn inward_winding_is_flipped_with_a_diagnostic() {
    let dir = scratch("inward");
    let mut m = octa();
    for f in &mut m.faces {
        f.reverse();
    }
    let (mesh, report) = io::load_mesh(&write(&dir, "inward.off", off(&m))).expect("accepted");
    assert!(report.flipped);
    assert!(mesh.volume() > 0.0);
    assert_eq!(report.diagnostics.len(), 1);
    assert_eq!(report.diagnostics[0].code, "flipped_inward_mesh");
    let (outward, _) = InputMesh::from_raw(fixtures::octahedron_raw()).expect("valid");
    assert!((mesh.volume() - outward.volume()).abs() < 1e-15);
}

#[test]
fn mixed_quads_and_triangles_are_fan_triangulated() {
    let dir = scratch("mixed");
    // A cube: two quads, the other four faces as two triangles each.
    let positions = (0..8)
        .map(|i| {
            [
                f64::from(i & 1),
                f64::from((i >> 1) & 1),
                f64::from((i >> 2) & 1),
            ]
        })
        .collect();
    let faces = vec![
        vec![0, 2, 3, 1], // z = 0, outward -z
        vec![4, 5, 7, 6], // z = 1
        vec![0, 1, 5],
        vec![0, 5, 4], // y = 0
        vec![2, 6, 7],
        vec![2, 7, 3], // y = 1
        vec![0, 4, 6],
        vec![0, 6, 2], // x = 0
        vec![1, 3, 7],
        vec![1, 7, 5], // x = 1
    ];
    let m = Poly { positions, faces };
    for (name, bytes) in [
        ("cube.obj", obj(&m).into_bytes()),
        ("cube.off", off(&m).into_bytes()),
        ("cube.ply", ply_binary(&m, false)),
    ] {
        let (mesh, report) =
            io::load_mesh(&write(&dir, name, bytes)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            (mesh.n_vertices(), mesh.n_triangles(), report.raw_triangles),
            (8, 12, 12),
            "{name}"
        );
        assert!((mesh.volume() - 1.0).abs() < 1e-15, "{name}");
        assert!(!report.flipped);
    }
}

#[test]
fn inconsistent_orientation_is_named() {
    let dir = scratch("orientation");
    let mut m = octa();
    m.faces[3].reverse();
    match load_defect(&write(&dir, "one_flipped.obj", obj(&m))) {
        InputDefect::InconsistentOrientation {
            count,
            orientable,
            first,
        } => {
            assert_eq!((count, orientable, first.len()), (3, true, 3));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn non_manifold_edge_and_pinch_vertex() {
    let dir = scratch("nonmanifold");
    // Three tetrahedra around the common edge 0-1 (each closed): the edge has 6 triangles.
    let mut positions = vec![[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]];
    let mut faces = Vec::new();
    for k in 0..3 {
        let a = f64::from(k) * std::f64::consts::TAU / 3.0;
        let b = a + 0.6;
        let (p, q) = (positions.len(), positions.len() + 1);
        positions.push([a.cos(), a.sin(), 0.0]);
        positions.push([b.cos(), b.sin(), 0.0]);
        faces.extend([vec![0, p, q], vec![1, q, p], vec![0, 1, p], vec![0, q, 1]]);
    }
    let m = Poly { positions, faces };
    match load_defect(&write(&dir, "three_tets.off", off(&m))) {
        InputDefect::NonManifoldEdges { count, first } => {
            assert_eq!((count, first), (1, vec![[0, 1]]));
        }
        other => panic!("{other:?}"),
    }
    // Two tetrahedra sharing only vertex 0.
    let tet = fixtures::tetrahedron_raw();
    let mut m = Poly::from_raw(&tet);
    let apex = m.positions[0];
    for p in &m.positions.clone()[1..] {
        m.positions.push([
            2.0 * apex[0] - p[0],
            2.0 * apex[1] - p[1],
            2.0 * apex[2] - p[2],
        ]);
    }
    let second: Vec<Vec<usize>> = m
        .faces
        .iter()
        .map(|f| f.iter().map(|&v| if v == 0 { 0 } else { v + 3 }).collect())
        .collect();
    m.faces.extend(second);
    match load_defect(&write(&dir, "pinch.off", off(&m))) {
        InputDefect::NonManifoldVertices { count, first } => {
            assert_eq!((count, first), (1, vec![0]))
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn stl_with_zero_normals_is_welded_without_a_diagnostic() {
    let dir = scratch("stl");
    let m = Poly::from_raw(&fixtures::octahedron_raw());
    for (name, bytes) in [
        ("octa.stl", stl_ascii(&m).into_bytes()),
        ("octa_bin.stl", stl_binary(&m)),
    ] {
        let (mesh, report) =
            io::load_mesh(&write(&dir, name, bytes)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((mesh.n_vertices(), mesh.n_triangles()), (6, 8), "{name}");
        assert_eq!(
            (report.raw_vertices, report.welded_vertices),
            (24, 18),
            "{name}"
        );
        assert!(
            report.diagnostics.is_empty(),
            "{name}: {:?}",
            report.diagnostics
        );
    }
}

#[test]
fn every_encoding_of_the_same_mesh_reads_identically() {
    let dir = scratch("encodings");
    let (sphere, _) = InputMesh::from_raw(fixtures::icosphere_raw(2)).expect("valid");
    // Round the coordinates to f32 so that STL holds them exactly.
    let m = Poly {
        positions: sphere
            .positions
            .iter()
            .map(|p| p.to_array().map(|c| f64::from(c as f32)))
            .collect(),
        faces: sphere
            .triangles
            .iter()
            .map(|t| t.iter().map(|&v| v as usize).collect())
            .collect(),
    };
    let read = |name: &str, bytes: Vec<u8>| -> (InputMesh, Format) {
        let path = write(&dir, name, bytes);
        let r = io::read_mesh_detailed(&path, &ReadOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let (mesh, _) = InputMesh::from_raw(r.raw).unwrap_or_else(|e| panic!("{name}: {e}"));
        (mesh, r.format)
    };
    // Triangles as corner positions: equal for any vertex numbering.
    let corners = |mesh: &InputMesh| -> Vec<[[u64; 3]; 3]> {
        mesh.triangles
            .iter()
            .map(|t| t.map(|v| mesh.positions[v as usize].to_array().map(f64::to_bits)))
            .collect()
    };
    let (reference, _) = read("s.off", off(&m).into_bytes());
    let (first_use, _) = read("s.obj", obj(&m).into_bytes());
    assert_eq!(corners(&first_use), corners(&reference));
    for (name, bytes, format) in [
        ("s.ply", ply_ascii(&m).into_bytes(), Format::PlyAscii),
        ("s_le.ply", ply_binary(&m, true), Format::PlyBinaryLe),
        ("s_be.ply", ply_binary(&m, false), Format::PlyBinaryBe),
        ("s_ascii.stl", stl_ascii(&m).into_bytes(), Format::StlAscii),
        ("s_bin.stl", stl_binary(&m), Format::StlBinary),
        // Lying extensions: the content decides.
        ("stl_named.obj", stl_binary(&m), Format::StlBinary),
        ("ply_named.stl", ply_binary(&m, true), Format::PlyBinaryLe),
        ("obj_named.off", obj(&m).into_bytes(), Format::Obj),
        ("off_named.obj", off(&m).into_bytes(), Format::Off),
    ] {
        let (mesh, f) = read(name, bytes);
        assert_eq!(f, format, "{name}");
        if matches!(
            format,
            Format::Off | Format::PlyAscii | Format::PlyBinaryLe | Format::PlyBinaryBe
        ) {
            assert!(mesh == reference, "{name}");
        } else {
            // STL (welded) and OBJ (through tobj) number vertices in order of first use.
            assert!(mesh == first_use, "{name}");
        }
    }
}

#[test]
fn obj_relative_indices_and_off_colours() {
    let dir = scratch("variants");
    let m = octa();
    let mut text = String::new();
    // Each face written right after its vertices would need them all first: write all vertices,
    // then faces with negative (relative) indices.
    for p in &m.positions {
        text += &format!("v {:?} {:?} {:?}\n", p[0], p[1], p[2]);
    }
    for f in &m.faces {
        text += &format!(
            "f {} {} {}\n",
            f[0] as i64 - 6,
            f[1] as i64 - 6,
            f[2] as i64 - 6
        );
    }
    let (relative, _) = io::load_mesh(&write(&dir, "relative.obj", text)).expect("accepted");
    let (absolute, _) = io::load_mesh(&write(&dir, "absolute.obj", obj(&m))).expect("accepted");
    assert_eq!(relative, absolute);
    // COFF with colour fields on vertices and faces, comments everywhere.
    let mut text = String::from("COFF # header\n# counts follow\n6 8 12\n");
    for p in &m.positions {
        text += &format!("{:?} {:?} {:?} 255 0 0 255 # red\n", p[0], p[1], p[2]);
    }
    for f in &m.faces {
        text += &format!("3 {} {} {} 0.5 0.5 0.5\n", f[0], f[1], f[2]);
    }
    let (colored, _) = io::load_mesh(&write(&dir, "colour.off", text)).expect("accepted");
    assert_eq!(colored.n_triangles(), 8);
    assert_eq!(colored.volume(), absolute.volume());
}

#[test]
fn size_guard_and_unsupported_content() {
    let dir = scratch("guard");
    let path = write(&dir, "octa.obj", obj(&octa()));
    let bytes = std::fs::metadata(&path).expect("exists").len();
    match io::read_mesh_with(&path, &ReadOptions { max_bytes: 100 }) {
        Err(ReadError::TooLarge {
            bytes: b,
            max_bytes: 100,
            ..
        }) => assert_eq!(b, bytes),
        other => panic!("{other:?}"),
    }
    assert_eq!(ReadOptions::default().max_bytes, 2 << 30);
    assert!(io::read_mesh_with(&path, &ReadOptions { max_bytes: bytes }).is_ok());
    let no_faces = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n";
    assert!(matches!(
        read_err(&write(&dir, "points.ply", no_faces)),
        ReadError::Unsupported {
            format: Format::PlyAscii,
            ..
        }
    ));
    assert!(matches!(
        read_err(&write(&dir, "binary.off", "OFF BINARY\n")),
        ReadError::Unsupported {
            format: Format::Off,
            ..
        }
    ));
    match read_err(&write(&dir, "bad.obj", "v 1 2 x\nv 0 0 0\n")) {
        ReadError::Syntax {
            format: Format::Obj,
            location,
            found,
            ..
        } => {
            assert_eq!((location, found.as_str()), (Location::Line(1), "v 1 2 x"));
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        read_err(&dir.join("missing.obj")),
        ReadError::Io { .. }
    ));
}

#[test]
fn load_mesh_errors_map_to_exit_code_1() {
    let dir = scratch("exit");
    assert_eq!(
        io::load_mesh(&write(&dir, "e.obj", ""))
            .err()
            .map(|e| e.exit_code()),
        Some(1)
    );
    assert_eq!(
        load("invalid/genus1_torus.obj")
            .err()
            .map(|e| e.exit_code()),
        Some(1)
    );
}

mod roundtrip {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
        /// Any f64 coordinates survive OBJ, OFF and PLY (ASCII and both binaries) bit for bit.
        #[test]
        fn coordinates_survive_every_text_and_binary_format(
            coords in proptest::collection::vec(-1e30f64..1e30, 18),
            scale in -300i32..300,
        ) {
            let dir = scratch("proptest");
            let factor = 2f64.powi(scale / 10);
            let mut m = octa();
            for (k, p) in m.positions.iter_mut().enumerate() {
                for a in 0..3 { p[a] = coords[3 * k + a] * factor; }
            }
            let expect: RawMesh = RawMesh {
                positions: m.positions.iter().map(|p| glam::DVec3::from_array(*p)).collect(),
                triangles: m.faces.iter().map(|f| [f[0] as u64, f[1] as u64, f[2] as u64]).collect(),
            };
            for (name, bytes) in [
                ("p.off", off(&m).into_bytes()),
                ("p.ply", ply_ascii(&m).into_bytes()),
                ("p_le.ply", ply_binary(&m, true)),
                ("p_be.ply", ply_binary(&m, false)),
            ] {
                let raw = io::read_mesh(&write(&dir, name, bytes)).expect("readable");
                prop_assert_eq!(&raw, &expect, "{}", name);
            }
            // tobj renumbers by first use, which for this face list is a permutation.
            let raw = io::read_mesh(&write(&dir, "p.obj", obj(&m))).expect("readable");
            let mut got: Vec<[u64; 3]> = raw.positions.iter().map(|p| p.to_array().map(f64::to_bits)).collect();
            let mut want: Vec<[u64; 3]> = expect.positions.iter().map(|p| p.to_array().map(f64::to_bits)).collect();
            got.sort_unstable();
            want.sort_unstable();
            prop_assert_eq!(got, want);
        }
    }
}
