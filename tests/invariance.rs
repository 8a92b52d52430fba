//! Scale and placement invariance: a paper-sized mesh scaled by 1e-6 and 1e6 and translated by
//! 1e6 runs the whole pipeline to the same T-mesh (node, element and face counts by kind and
//! level, the same integer node keys), the same mapping statistics and octree error statistics
//! relative to the bounding-box diagonal (to 1e-9), and physical node coordinates scaled or
//! translated accordingly (to 1e-9 of the diagonal). Every tolerance in tsolid is relative to
//! the diagonal, so only rounding separates the runs.

mod common;

use glam::DVec3;
use serde_json::Value;
use tsolid::components::{NodeKey, PhysCoord};
use tsolid::{Config, Engine, InputMesh};

/// Report fields measured in model units (the rest are counts or dimensionless).
const LENGTH_KEYS: [&str; 3] = ["curve_lengths", "diagonal", "edge_length"];

/// Relative agreement required of every statistic.
const REL: f64 = 1e-9;

struct Run {
    mapping: Value,
    tmesh: Value,
    /// (node key, physical position), sorted by key.
    nodes: Vec<([u32; 3], DVec3)>,
    diagonal: f64,
}

/// Runs the pipeline on the mesh `rel` with every vertex `p` replaced by `p · scale + shift`,
/// after first snapping `p` to the grid of `snap` (`(p + snap) − snap`; 0 leaves it as read).
fn run(rel: &str, snap: f64, scale: f64, shift: f64) -> Run {
    let path = common::data_path(&format!("meshes/{rel}"));
    let mut raw = tsolid::io::read_mesh(&path).unwrap_or_else(|e| panic!("{e}"));
    for p in &mut raw.positions {
        let snapped = (*p + DVec3::splat(snap)) - DVec3::splat(snap);
        *p = snapped * scale + DVec3::splat(shift);
    }
    let (mesh, _) =
        InputMesh::from_raw(raw).unwrap_or_else(|e| panic!("{rel} ×{scale} +{shift}: {e}"));
    let diagonal = mesh.diagonal();
    let mut engine = Engine::new(mesh, Config::paper_defaults()).expect("valid config");
    // Only the mapping and the octree are compared: the quality stages are not needed.
    engine
        .run_until(tsolid::StageId::MeasureError)
        .unwrap_or_else(|e| panic!("{rel} ×{scale} +{shift}: {e}"));
    let res = engine.resources();
    let mapping = serde_json::to_value(&res.patch_map.as_ref().expect("map written").report)
        .expect("serialisable");
    let tmesh = serde_json::to_value(res.octree_report.as_ref().expect("octree report"))
        .expect("serialisable");
    let mut nodes: Vec<([u32; 3], DVec3)> = engine
        .world()
        .query::<(&NodeKey, &PhysCoord)>()
        .iter()
        .map(|(k, p)| (k.0, p.0))
        .collect();
    nodes.sort_by_key(|n| n.0);
    Run {
        mapping,
        tmesh,
        nodes,
        diagonal,
    }
}

/// Compares two reports: integers, strings and booleans exactly, numbers to [`REL`]
/// (lengths after dividing the transformed run's by `scale`).
fn same(path: &str, base: &Value, other: &Value, scale: f64, length: bool) {
    match (base, other) {
        (Value::Object(a), Value::Object(b)) => {
            assert_eq!(
                a.keys().collect::<Vec<_>>(),
                b.keys().collect::<Vec<_>>(),
                "{path}"
            );
            for (k, v) in a {
                let length = length || LENGTH_KEYS.contains(&k.as_str());
                same(&format!("{path}.{k}"), v, &b[k], scale, length);
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            assert_eq!(a.len(), b.len(), "{path}: lengths");
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                same(&format!("{path}[{i}]"), x, y, scale, length);
            }
        }
        (Value::Number(x), Value::Number(y)) if x.is_f64() || y.is_f64() => {
            let (x, y) = (x.as_f64().expect("a number"), y.as_f64().expect("a number"));
            let y = if length { y / scale } else { y };
            assert!(
                (x - y).abs() <= REL * x.abs().max(y.abs()).max(if length { 0.0 } else { 1.0 }),
                "{path}: {x} vs {y} (rel {:e})",
                (x - y).abs() / x.abs().max(1e-300)
            );
        }
        _ => assert_eq!(base, other, "{path}"),
    }
}

/// The translation is compared against the mesh snapped to the 1e6 grid, so that `p + 1e6` is
/// exact and any difference is the library's own rounding (the working mesh of the mapping
/// keeps its positions relative to the first input vertex for this reason) (translating the raw coordinates
/// would already round them by ulp(1e6) = 1.2e-10, a relative change of 1e-8 in the area of
/// a triangle 1/100 of the diagonal across: an input change, not a library one).
fn check(rel: &str) {
    let base = run(rel, 0.0, 1.0, 0.0);
    let snapped = run(rel, 1e6, 1.0, 0.0);
    assert!(base.nodes.len() > 1000, "{rel}: {} nodes", base.nodes.len());
    for (scale, shift) in [(1e-6, 0.0), (1e6, 0.0), (1.0, 1e6)] {
        let (base, snap) = if shift == 0.0 {
            (&base, 0.0)
        } else {
            (&snapped, shift)
        };
        let other = run(rel, snap, scale, shift);
        let what = format!("{rel} ×{scale:e} +{shift:e}");
        same(
            &format!("{what} mapping"),
            &base.mapping,
            &other.mapping,
            scale,
            false,
        );
        same(
            &format!("{what} tmesh"),
            &base.tmesh,
            &other.tmesh,
            scale,
            false,
        );
        assert_eq!(base.nodes.len(), other.nodes.len(), "{what}: node count");
        let tol = REL * other.diagonal;
        let mut worst = 0.0f64;
        for ((ka, pa), (kb, pb)) in base.nodes.iter().zip(&other.nodes) {
            assert_eq!(ka, kb, "{what}: node keys differ");
            let expected = *pa * scale + DVec3::splat(shift);
            let d = (*pb - expected).length();
            worst = worst.max(d / other.diagonal);
            assert!(
                d <= tol,
                "{what}: node {ka:?} at {pb}, expected {expected} (|d| = {d:e})"
            );
        }
        eprintln!(
            "{what}: {} nodes, worst relative deviation {worst:e}",
            other.nodes.len()
        );
    }
}

#[test]
fn duck_is_scale_and_translation_invariant() {
    check("paper/duck_319.obj");
}

#[test]
fn cow_is_scale_and_translation_invariant() {
    check("paper/cow_3661.obj");
}
