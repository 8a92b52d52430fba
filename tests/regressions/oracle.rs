//! The fuzzing oracle, shared by the fuzz targets (`fuzz/src/lib.rs` includes this file), the
//! regression tests (`tests/regressions/main.rs`) and the smoke test (`tests/fuzz_smoke.rs`).
//!
//! [`check`] feeds bytes through `tsolid::io::read_bytes` (content sniffing, extension as the
//! fallback), `InputMesh::from_raw_with` and, for small valid meshes, the `screen_mesh` stage.
//! A panic anywhere is a finding; so is a broken invariant of what the pipeline accepts (the
//! oracle asserts them): indices in range, finite coordinates, bounding box holding every
//! vertex and with a finite positive diagonal, closed genus-zero topology (`V - E + F = 2`,
//! `2E = 3F`, each edge in two triangles), positive volume, finite surface statistics, and
//! error messages that are not empty.

#![allow(dead_code)]

use std::path::Path;

use tsolid::io::{read_bytes, Format};
use tsolid::mesh::ReadHints;
use tsolid::{Config, Engine, InputMesh, StageId};

/// Meshes up to this many triangles also run `screen_mesh` (the self-intersection screen is
/// the expensive part; bigger inputs would only slow the fuzzer down).
pub const SCREEN_MAX_TRIANGLES: usize = 4096;

/// What happened to one input.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The reader refused the bytes (the error's message).
    ReadError(String),
    /// The reader produced a raw mesh that validation rejected (the defect's message).
    Defect(Format, String),
    /// A valid mesh; `screen` is `screen_mesh`'s outcome (`None` when the mesh was too big to
    /// screen, `Some(Err(message))` when it was rejected, e.g. for self-intersections).
    Valid {
        /// The format read.
        format: Format,
        /// Vertices after welding.
        vertices: usize,
        /// Triangles.
        triangles: usize,
        /// The `screen_mesh` outcome.
        screen: Option<Result<(), String>>,
    },
}

/// Runs one input through reader, validation and (small meshes) `screen_mesh`; panics on any
/// broken invariant.
pub fn check(path: &Path, bytes: &[u8]) -> Outcome {
    let read = match read_bytes(path, bytes) {
        Ok(read) => read,
        Err(e) => {
            let message = e.to_string();
            assert!(!message.is_empty(), "empty read error message: {e:?}");
            return Outcome::ReadError(message);
        }
    };
    let format = read.format;
    let hints = ReadHints {
        dropped_unreferenced: read.dropped_unreferenced,
        shares_vertices: format.shares_vertices(),
    };
    let (mesh, report) = match InputMesh::from_raw_with(read.raw, hints) {
        Ok(ok) => ok,
        Err(e) => {
            let message = e.to_string();
            assert!(!message.is_empty(), "empty defect message: {e:?}");
            return Outcome::Defect(format, message);
        }
    };
    assert_valid(&mesh);
    assert!(
        report.raw_vertices >= mesh.n_vertices(),
        "report: {report:?}"
    );
    let (vertices, triangles) = (mesh.n_vertices(), mesh.n_triangles());
    let screen = (triangles <= SCREEN_MAX_TRIANGLES).then(|| screen(mesh));
    Outcome::Valid {
        format,
        vertices,
        triangles,
        screen,
    }
}

/// Asserts what `InputMesh` promises.
pub fn assert_valid(mesh: &InputMesh) {
    let (v, f) = (mesh.n_vertices(), mesh.n_triangles());
    assert!(
        v >= 4 && f >= 4,
        "valid mesh with {v} vertices, {f} triangles"
    );
    let [lo, hi] = mesh.bbox;
    for (i, p) in mesh.positions.iter().enumerate() {
        assert!(p.is_finite(), "vertex {i} is not finite: {p}");
        assert!(
            p.cmpge(lo).all() && p.cmple(hi).all(),
            "vertex {i} = {p} outside the bounding box {lo} .. {hi}"
        );
    }
    let diagonal = mesh.diagonal();
    assert!(
        diagonal.is_finite() && diagonal > 0.0,
        "bounding-box diagonal {diagonal} of {lo} .. {hi}"
    );
    for (t, tri) in mesh.triangles.iter().enumerate() {
        assert!(
            tri.iter().all(|&i| (i as usize) < v),
            "triangle {t} = {tri:?} indexes past {v} vertices"
        );
        assert!(
            tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2],
            "triangle {t} = {tri:?} repeats a vertex"
        );
    }
    let topo = &mesh.topology;
    let e = topo.n_edges();
    assert_eq!(2 * e, 3 * f, "2E = 3F fails: E = {e}, F = {f}");
    assert_eq!(
        v as i64 - e as i64 + f as i64,
        2,
        "Euler characteristic of V = {v}, E = {e}, F = {f}"
    );
    assert_eq!(topo.triangle_edges.len(), f);
    assert_eq!(topo.edge_triangles.len(), e);
    for (k, pair) in topo.edge_triangles.iter().enumerate() {
        assert!(
            pair.iter().all(|&t| (t as usize) < f) && pair[0] != pair[1],
            "edge {k} has triangles {pair:?}"
        );
    }
    let volume = mesh.volume();
    assert!(
        volume.is_finite() && volume > 0.0,
        "accepted mesh has volume {volume}"
    );
}

/// Runs `screen_mesh` on a valid mesh; panics if it panics or reports non-finite statistics.
pub fn screen(mesh: InputMesh) -> Result<(), String> {
    let mut engine = match Engine::new(mesh, Config::paper_defaults()) {
        Ok(engine) => engine,
        Err(e) => panic!("paper defaults rejected: {e}"),
    };
    match engine.run_until(StageId::ScreenMesh) {
        Ok(()) => {
            let Some(stats) = &engine.resources().surface_stats else {
                panic!("screen_mesh succeeded without writing surface statistics");
            };
            assert!(
                stats.area.is_finite() && stats.area > 0.0,
                "surface area {} of an accepted mesh",
                stats.area
            );
            assert!(
                stats.min_quality.is_finite() && stats.min_quality > 0.0,
                "minimum triangle quality {} of an accepted mesh",
                stats.min_quality
            );
            Ok(())
        }
        Err(e) => {
            let message = e.to_string();
            assert!(!message.is_empty(), "empty stage error message: {e:?}");
            Err(message)
        }
    }
}
