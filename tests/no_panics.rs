//! No panics on any input: `tsolid build` (the built binary, the whole current pipeline) on
//! every mesh of `tests/data/meshes/invalid/` and on a synthetic corpus of broken files exits
//! with code 1, names the defect and where it is (file, first offending indices) on stderr, and
//! leaves no file in the output directory. Valid but awkward inputs (fewer vertices than cube
//! corners, slivers, extreme aspect ratios) either complete or fail the same clean way.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::Poly;

fn tsolid() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tsolid"))
}

/// A fresh folder for this test process.
fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir()
        .join(format!("tsolid-nopanic-{}", std::process::id()))
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir is writable");
    dir
}

/// Files left in `dir` (none when it does not exist).
fn files_in(dir: &Path) -> Vec<PathBuf> {
    match std::fs::read_dir(dir) {
        Ok(entries) => entries.filter_map(|e| e.ok().map(|e| e.path())).collect(),
        Err(_) => Vec::new(),
    }
}

/// Runs `tsolid build -o <out> <mesh>` with extra arguments.
fn build(mesh: &Path, out: &Path, extra: &[&str]) -> Output {
    tsolid()
        .args(["build", "-o"])
        .arg(out)
        // These tests are about completing or failing cleanly, not about quality: short
        // untangling and optimisation keep the full-pipeline cases (sword, spheres) quick.
        .args([
            "--set",
            "untangle.max_rounds=3",
            "--set",
            "optimize.max_sweeps=3",
            "--set",
            "optimize.allow_inverted=true",
        ])
        .args(extra)
        .arg(mesh)
        .output()
        .expect("binary runs")
}

/// Asserts exit code 1, a message naming `mesh` and every one of `words` (case-insensitive),
/// and an output directory without files.
fn assert_rejected(mesh: &Path, out: &Path, words: &[&str]) {
    assert_rejected_with(mesh, out, &[], words);
}

/// [`assert_rejected`] for a build with the arguments `extra`; returns the error output.
fn assert_rejected_with(mesh: &Path, out: &Path, extra: &[&str], words: &[&str]) -> String {
    let output = build(mesh, out, extra);
    let stderr = String::from_utf8_lossy(&output.stderr);
    let name = mesh.display().to_string();
    assert_eq!(
        output.status.code(),
        Some(1),
        "{name}: exit {:?}, stderr: {stderr}",
        output.status
    );
    assert!(stderr.starts_with("error: "), "{name}: {stderr}");
    assert!(
        !stderr.contains("panicked"),
        "{name}: panic message on stderr: {stderr}"
    );
    assert!(stderr.contains(&name), "{name}: file not named: {stderr}");
    let lower = stderr.to_lowercase();
    for w in words {
        assert!(
            lower.contains(&w.to_lowercase()),
            "{name}: {w:?} missing from: {stderr}"
        );
    }
    assert!(
        files_in(out).is_empty(),
        "{name}: partial outputs {:?}",
        files_in(out)
    );
    stderr.into_owned()
}

/// Expected defect words for each mesh of `tests/data/meshes/invalid/` (from its MANIFEST row).
const INVALID: [(&str, &[&str]); 10] = [
    ("genus1_torus.obj", &["genus 1", "V - E + F = 0"]),
    ("genus1_kitten_lowres.obj", &["genus 1"]),
    ("genus4_fertility.obj", &["genus 4", "V - E + F = -6"]),
    (
        "open_stanford_bunny.obj",
        &["open", "223 boundary edges", "5 holes"],
    ),
    (
        "nonmanifold_vertex_cow.obj",
        &["1 non-manifold vertices", "first: [253]"],
    ),
    // Welding the two coincident vertices makes two triangles share an edge with a third.
    (
        "coincident_vertices_cow.obj",
        &["1 non-manifold edges", "[[619, 620]]"],
    ),
    (
        "nonmanifold_edges_beetle.obj",
        &["47 non-manifold edges", "[[56, 62]"],
    ),
    (
        "two_components_spheres.obj",
        &["2 connected components", "[1056, 1056]"],
    ),
    (
        "self_intersecting_horse.obj",
        &[
            "screen_mesh",
            "4 pairs of triangles intersect",
            "(70670, 70686)",
        ],
    ),
    (
        "self_intersecting_wingnut.obj",
        &[
            "screen_mesh",
            "3 pairs of triangles intersect",
            "(3106, 4372)",
        ],
    ),
];

#[test]
fn every_invalid_mesh_is_a_named_error_with_exit_1_and_no_outputs() {
    let dir = common::data_path("meshes/invalid");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .expect("invariant: tests/data/meshes/invalid exists")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = INVALID.iter().map(|(n, _)| n.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "every invalid mesh has expected words");
    let out = scratch("invalid").join("out");
    for (name, words) in INVALID {
        assert_rejected(&dir.join(name), &out, words);
    }
}

/// xorshift64*: deterministic bytes without a dependency.
fn garbage(n: usize, mut state: u64) -> Vec<u8> {
    (0..n)
        .map(|_| {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 56) as u8
        })
        .collect()
}

fn poly(positions: &[[f64; 3]], faces: &[[usize; 3]]) -> Poly {
    Poly {
        positions: positions.to_vec(),
        faces: faces.iter().map(|f| f.to_vec()).collect(),
    }
}

const TET: [[f64; 3]; 4] = [
    [1.0, 1.0, 1.0],
    [1.0, -1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
];
const TET_FACES: [[usize; 3]; 4] = [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]];

const OCT: [[f64; 3]; 6] = [
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, -1.0],
];
const OCT_FACES: [[usize; 3]; 8] = [
    [0, 2, 4],
    [2, 1, 4],
    [1, 3, 4],
    [3, 0, 4],
    [2, 0, 5],
    [1, 2, 5],
    [3, 1, 5],
    [0, 3, 5],
];

/// Two copies of the tetrahedron, the second shifted by `shift` (vertex indices 4..8).
fn two_tets(shift: [f64; 3]) -> Poly {
    let mut positions = TET.to_vec();
    positions.extend(
        TET.iter()
            .map(|p| [p[0] + shift[0], p[1] + shift[1], p[2] + shift[2]]),
    );
    let mut faces: Vec<[usize; 3]> = TET_FACES.to_vec();
    faces.extend(TET_FACES.iter().map(|f| f.map(|v| v + 4)));
    poly(&positions, &faces)
}

/// The synthetic corpus: (file name, bytes, words the error must contain).
fn synthetic() -> Vec<(&'static str, Vec<u8>, Vec<&'static str>)> {
    let obj = |p: &Poly| common::obj(p).into_bytes();
    let oct = poly(&OCT, &OCT_FACES);
    let with_vertex = |i: usize, v: [f64; 3]| {
        let mut p = poly(&OCT, &OCT_FACES);
        p.positions[i] = v;
        obj(&p)
    };
    // The octahedron without its last triangle: one hole of 3 edges.
    let open = poly(&OCT, &OCT_FACES[..7]);
    // Tetrahedron 0..3 with the midpoint 4 = (1,0,0) of edge 0-1 splitting triangle (0,1,2),
    // and the flat triangle (0,1,4) closing the other side: closed, but of zero area.
    let mut degenerate = poly(
        &TET,
        &[
            [0, 4, 2],
            [4, 1, 2],
            [0, 3, 1],
            [0, 2, 3],
            [1, 3, 2],
            [0, 1, 4],
        ],
    );
    degenerate.positions.push([1.0, 0.0, 0.0]);
    // A second tetrahedron (0, 1, 4, 5) on the edge 0-1: four triangles on that edge.
    let mut nonmanifold = poly(&TET, &TET_FACES);
    nonmanifold
        .positions
        .extend([[3.0, 1.0, -1.0], [3.0, -1.0, 1.0]]);
    nonmanifold
        .faces
        .extend([vec![0, 1, 4], vec![0, 5, 1], vec![0, 4, 5], vec![1, 5, 4]]);
    let apart = two_tets([10.0, 10.0, 10.0]);
    // Two tetrahedra touching in one point, written as two distinct vertices (0 and 4) with
    // equal coordinates: welding makes a pinch vertex.
    let mut pinch = two_tets([0.0, 0.0, 0.0]);
    for (k, p) in pinch.positions.iter_mut().enumerate().skip(4) {
        // Reflect the second copy through vertex 0 = (1,1,1): 2·(1,1,1) − p.
        let q = TET[k - 4];
        *p = [2.0 - q[0], 2.0 - q[1], 2.0 - q[2]];
    }
    // Reflection reverses orientation: flip the second copy's triangles.
    for f in pinch.faces.iter_mut().skip(4) {
        f.swap(1, 2);
    }
    // One triangle of the octahedron wound the other way.
    let mut flipped = poly(&OCT, &OCT_FACES);
    flipped.faces[3].swap(1, 2);
    // The octahedron with its first triangle twice.
    let mut duplicate = poly(&OCT, &OCT_FACES);
    duplicate.faces.push(duplicate.faces[0].clone());
    let torus = Poly::from_raw(&tsolid::mesh::fixtures::torus_raw(12, 8));
    let huge = Poly {
        positions: OCT.iter().map(|p| p.map(|x| x * 1e300)).collect(),
        faces: oct.faces.clone(),
    };
    let tiny = Poly {
        positions: OCT.iter().map(|p| p.map(|x| x * 1e-200)).collect(),
        faces: oct.faces.clone(),
    };
    let mut stl_garbage = garbage(84 + 50 * 12, 7);
    // A binary STL header claiming 12 triangles of random bytes (NaN/inf/huge floats).
    stl_garbage[80..84].copy_from_slice(&12u32.to_le_bytes());
    vec![
        ("empty.obj", Vec::new(), vec!["is empty (0 bytes)"]),
        ("empty.stl", Vec::new(), vec!["is empty (0 bytes)"]),
        (
            "garbage.obj",
            garbage(4096, 1),
            vec!["not a text obj file", "at byte"],
        ),
        (
            "garbage.ply",
            garbage(4096, 2),
            vec!["syntax error at line 1", "`ply`"],
        ),
        (
            "garbage.off",
            garbage(4096, 3),
            vec!["not a text off file", "at byte 0"],
        ),
        // Random but finite floats: flat or repeated-corner triangles.
        (
            "garbage.stl",
            stl_garbage,
            vec!["degenerate", "first: [1, 2"],
        ),
        (
            "nan.obj",
            with_vertex(2, [f64::NAN, 0.0, 0.0]),
            // The OBJ reader numbers vertices in order of first use (file vertex 2 is the
            // second one the first face uses).
            vec!["1 vertices have non-finite", "first: [1]"],
        ),
        (
            "inf.obj",
            with_vertex(4, [0.0, f64::INFINITY, 0.0]),
            vec!["1 vertices have non-finite", "first: [2]"],
        ),
        (
            "index_range.obj",
            format!("{}f 1 2 99\n", common::obj(&oct)).into_bytes(),
            vec!["line 16", "vertex index 99", "6 vertices"],
        ),
        (
            "degenerate.obj",
            obj(&degenerate),
            vec!["1 degenerate", "first: [5]"],
        ),
        (
            "nonmanifold.obj",
            obj(&nonmanifold),
            vec!["1 non-manifold edges", "[[0, 1]]"],
        ),
        (
            "open.obj",
            obj(&open),
            vec!["open", "3 boundary edges in 1 holes"],
        ),
        (
            "two_components.obj",
            obj(&apart),
            vec!["2 connected components", "[4, 4]"],
        ),
        ("torus.obj", obj(&torus), vec!["genus 1"]),
        (
            "duplicated_vertex.obj",
            obj(&pinch),
            vec!["1 non-manifold vertices", "first: [0]"],
        ),
        (
            "flipped.obj",
            obj(&flipped),
            vec![
                "inconsistent orientation: 3 edges",
                "[[0, 2], [0, 4], [2, 4]]",
            ],
        ),
        (
            "duplicate_triangle.obj",
            obj(&duplicate),
            vec!["1 duplicate triangles", "(0, 8)"],
        ),
        // Found by this test: areas overflowed to inf and the triangles were called degenerate.
        (
            "huge.obj",
            obj(&huge),
            vec!["coordinates out of range", "largest magnitude 1e300"],
        ),
        (
            "tiny.obj",
            obj(&tiny),
            vec![
                "coordinates out of range",
                "diagonal 3.4641016151377545e-200",
            ],
        ),
        (
            "single_triangle.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(),
            vec!["too small", "3 vertices, 1 triangles"],
        ),
    ]
}

#[test]
fn synthetic_broken_inputs_are_named_errors_with_exit_1_and_no_outputs() {
    let dir = scratch("synthetic");
    let out = dir.join("out");
    for (name, bytes, words) in synthetic() {
        let path = dir.join(name);
        std::fs::write(&path, &bytes).expect("temp file is writable");
        assert_rejected(&path, &out, &words);
    }
}

/// The same corpus through `tsolid check`: exit 1, never a panic.
#[test]
fn check_rejects_the_synthetic_corpus_with_exit_1() {
    let dir = scratch("check");
    for (name, bytes, _) in synthetic() {
        let path = dir.join(name);
        std::fs::write(&path, &bytes).expect("temp file is writable");
        let output = tsolid()
            .arg("check")
            .arg(&path)
            .output()
            .expect("binary runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{name}: {stderr}");
        assert!(stderr.starts_with("error: "), "{name}: {stderr}");
    }
}

/// Valid but awkward meshes run the whole pipeline: each completes (exit 0 and a report) or
/// fails as expected with exit 1, a named error and no outputs — never a panic or an internal
/// error.
#[test]
fn awkward_valid_meshes_complete_or_fail_cleanly() {
    let dir = scratch("awkward");
    let out = dir.join("out");
    let sphere = || Poly::from_raw(&tsolid::mesh::fixtures::icosphere_raw(1));
    let map = |f: fn([f64; 3]) -> [f64; 3]| {
        let mut p = sphere();
        for q in &mut p.positions {
            *q = f(*q);
        }
        p
    };
    // One vertex pulled almost onto the segment between two of its neighbours: needles.
    let mut sliver = sphere();
    let (a, b) = (sliver.positions[0], sliver.positions[2]);
    let m = sliver
        .faces
        .iter()
        .flatten()
        .copied()
        .find(|&v| v > 5)
        .unwrap_or(6);
    sliver.positions[m] = [
        0.5 * (a[0] + b[0]) + 1e-7,
        0.5 * (a[1] + b[1]) + 1e-7,
        0.5 * (a[2] + b[2]) + 1e-7,
    ];
    let cube = {
        let c = |i: usize| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64];
        Poly {
            positions: (0..8).map(c).collect(),
            faces: [
                [0, 2, 3, 1],
                [4, 5, 7, 6],
                [0, 1, 5, 4],
                [2, 6, 7, 3],
                [0, 4, 6, 2],
                [1, 3, 7, 5],
            ]
            .iter()
            .map(|f| f.to_vec())
            .collect(),
        }
    };
    let too_coarse = "cannot select 8 distinct corner vertices";
    let cases: Vec<(&str, Vec<u8>, Option<&str>)> = vec![
        (
            "tetrahedron.obj",
            common::obj(&poly(&TET, &TET_FACES)).into_bytes(),
            Some(too_coarse),
        ),
        (
            "octahedron.obj",
            common::obj(&poly(&OCT, &OCT_FACES)).into_bytes(),
            Some(too_coarse),
        ),
        ("cube.obj", common::obj(&cube).into_bytes(), None),
        ("sphere.obj", common::obj(&sphere()).into_bytes(), None),
        // Zero facet normals (automesh panics on these): normals are ignored.
        (
            "sphere_zero_normals.stl",
            common::stl_binary(&sphere()),
            None,
        ),
        (
            "sphere_zero_normals_ascii.stl",
            common::stl_ascii(&sphere()).into_bytes(),
            None,
        ),
        ("sliver.obj", common::obj(&sliver).into_bytes(), None),
        (
            "long.obj",
            common::obj(&map(|q| [q[0] * 1e3, q[1], q[2]])).into_bytes(),
            // 1000:1: the boundary folds back inside one pillow face at the default ε; the
            // pillow moves such nodes towards their elements' centre (it used to stop with
            // "no inward direction").
            None,
        ),
        (
            "flat.obj",
            common::obj(&map(|q| [q[0], q[1], q[2] * 1e-3])).into_bytes(),
            None,
        ),
        (
            "far.obj",
            common::obj(&map(|q| q.map(|x| x * 1e-3 + 1e5))).into_bytes(),
            None,
        ),
    ];
    for (name, bytes, expected) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).expect("temp file is writable");
        let _ = std::fs::remove_dir_all(&out);
        let output = build(&path, &out, &["--quiet"]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        match expected {
            None => {
                assert_eq!(output.status.code(), Some(0), "{name}: {stderr}");
                assert!(out.join("report.json").is_file(), "{name}: no report");
            }
            Some(words) => {
                assert_eq!(output.status.code(), Some(1), "{name}: {stderr}");
                assert!(
                    stderr.starts_with("error: ") && stderr.contains(words),
                    "{name}: {stderr}"
                );
                assert!(files_in(&out).is_empty(), "{name}: partial outputs");
            }
        }
    }
}

/// The resource limits of the CLI: `--max-input-bytes` refuses a file before reading it, and
/// `--max-elements` stops the octree with the actionable message — exit 1, no outputs.
#[test]
fn resource_limits_are_named_errors_with_exit_1_and_no_outputs() {
    let out = scratch("limits").join("out");
    let duck = common::data_path("meshes/paper/duck_319.obj");
    let bytes = std::fs::metadata(&duck).expect("duck exists").len();
    let cases: [(&[&str], Vec<String>); 2] = [
        (
            &["--max-input-bytes", "1000"],
            vec![format!(
                "has {bytes} bytes, more than the limit of 1000 bytes"
            )],
        ),
        (
            &["--max-elements", "100"],
            vec![
                "subdivide_octree".to_string(),
                "more than refine.max_elements = 100".to_string(),
                "raise refine.max_elements or refine.eps (--max-elements, --eps)".to_string(),
            ],
        ),
    ];
    for (args, words) in cases {
        let output = build(&duck, &out, args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(&duck.display().to_string()), "{stderr}");
        for w in &words {
            assert!(
                stderr.contains(w.as_str()),
                "{args:?}: {w:?} missing from {stderr}"
            );
        }
        assert!(files_in(&out).is_empty(), "{args:?}: partial outputs");
    }
    // Within the limits the same mesh builds.
    let output = build(
        &duck,
        &out,
        &[
            "--quiet",
            "--max-input-bytes",
            &bytes.to_string(),
            "--max-elements",
            "100000",
        ],
    );
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(out.join("report.json").is_file());
}

/// The thin `sword` blade leaves boundary faces above ε at the level cap: the run completes
/// and the diagnostic names a fix that exists (at the deepest level, "raise max_level" is not
/// one).
#[test]
fn sword_level_cap_diagnostic_is_actionable() {
    let out = scratch("sword").join("out");
    let sword = common::data_path("meshes/sword.obj");
    for (args, words) in [
        (
            &[][..],
            &[
                "24 boundary faces still exceed eps = 0.005 x diagonal at max_level 20",
                "20 is the deepest level the octree holds",
                "raise refine.eps, --eps",
            ][..],
        ),
        (
            &["--max-level", "9"][..],
            &[
                "19 boundary faces still exceed eps = 0.005 x diagonal at max_level 9",
                "raise refine.max_level (--max-level)",
            ][..],
        ),
    ] {
        let output = build(&sword, &out, args);
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert_eq!(output.status.code(), Some(0), "{args:?}: {stdout}");
        for w in words {
            assert!(stdout.contains(w), "{args:?}: {w:?} missing from {stdout}");
        }
        assert!(out.join("report.json").is_file());
    }
}

/// A T-mesh the optimiser leaves inverted is not analysis-suitable: by default the run fails
/// with exit code 1, a message that counts the inverted elements, says where the worst one is
/// and names the way out, and no output file (duck_319 with the untangling cut to 3 rounds
/// and 3 sweeps, no retries: 353 of its elements are inverted after smoothing). With
/// `optimize.allow_inverted=true` the same run completes and reports them.
#[test]
fn an_inverted_t_mesh_fails_unless_allowed() {
    let out = scratch("inverted").join("out");
    let duck = common::data_path("meshes/paper/duck_319.obj");
    let strict = [
        "--set",
        "optimize.retries=0",
        "--set",
        "optimize.allow_inverted=false",
    ];
    let output = build(&duck, &out, &strict);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for w in [
        "T-mesh elements keep a negative scaled Jacobian after 1 untangling and optimisation attempt",
        "in the element centred at (",
        "--corners",
        "--set optimize.allow_inverted=true",
    ] {
        assert!(stderr.contains(w), "{w:?} missing from {stderr}");
    }
    let count: usize = stderr
        .split(" of ")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    assert!(count > 0, "no inverted count in {stderr}");
    // The stages before the failure still say what they noticed.
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains("note (select_corners): corners: cube corners C0..C7"),
        "notes of the earlier stages missing from {stdout}"
    );
    assert!(
        files_in(&out).is_empty(),
        "partial outputs {:?}",
        files_in(&out)
    );

    let allowed = build(&duck, &out, &["--set", "optimize.retries=0"]);
    let stdout = String::from_utf8_lossy(&allowed.stdout);
    assert_eq!(allowed.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains(&format!("tmesh_inverted: {count} of ")),
        "{count} inverted not reported in {stdout}"
    );
    assert!(out.join("tmesh.vtu").is_file());
}

/// Corners that bound a patch the map cannot flatten are a named input error: exit code 1,
/// the patch, its flipped count, its shortest mapped edge and the way out, and no output.
/// The sword with the four tips of its cross (blade tip, the guard's two ends, pommel) as
/// corners on each flat side: the blade and the guard's arms are long and thin, so the map of
/// a flat side squeezes them into the square's corners down to the 2⁻⁵² grid of the cube
/// coordinates (patch 3: 1018 triangles flipped or of zero area, shortest edge 2.2e-16).
/// Before, this was exit code 3, an internal error, with no word on the cause.
#[test]
fn corners_the_map_cannot_flatten_are_a_named_error() {
    let out = scratch("flatten").join("out");
    let sword = common::data_path("meshes/sword.obj");
    let stderr = assert_rejected_with(
        &sword,
        &out,
        &["--corners", "22129,9809,13858,7720,22097,9819,14061,7963"],
        &[],
    );
    for w in [
        "stage map_patches failed: patch 3: 1018 triangles are flipped or degenerate",
        "(726 with cotangent weights)",
        "its shortest mapped edge is 2.2e-16",
        "resolution of the cube coordinates",
        "Other cube corners (--corners) give another map",
    ] {
        assert!(stderr.contains(w), "{w:?} missing from {stderr}");
    }
}
