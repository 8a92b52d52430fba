//! The JSON run report (`report.json`, docs/formats.md §3).
//!
//! A versioned object with one section per pipeline part; sections of stages that have not run
//! are absent. The schema is documented in README.md ("report.json").

use serde_json::{json, Map, Value};

use crate::engine::Engine;
use crate::mesh::MeshReport;

/// Schema identifier written into every report.
pub const SCHEMA: &str = "tsolid-report";
/// Schema version; bumped whenever a field changes meaning or disappears.
pub const VERSION: u32 = 1;

/// What the caller knows about the input that the engine does not.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InputInfo {
    /// The mesh file, as given.
    pub file: String,
    /// What validation did.
    pub mesh_report: MeshReport,
}

/// Builds the report of an engine after a run.
pub fn build(engine: &Engine, input: &InputInfo) -> Value {
    let res = engine.resources();
    let mesh = &res.input_mesh;
    let mut root = Map::new();
    root.insert("schema".into(), json!(SCHEMA));
    root.insert("version".into(), json!(VERSION));
    root.insert("tsolid".into(), json!(env!("CARGO_PKG_VERSION")));
    root.insert(
        "input".into(),
        json!({
            "file": input.file,
            "vertices": mesh.n_vertices(),
            "triangles": mesh.n_triangles(),
            "edges": mesh.topology.n_edges(),
            "bbox_min": mesh.bbox[0].to_array(),
            "bbox_max": mesh.bbox[1].to_array(),
            "bbox_diagonal": mesh.diagonal(),
            "raw_vertices": input.mesh_report.raw_vertices,
            "raw_triangles": input.mesh_report.raw_triangles,
            "welded_vertices": input.mesh_report.welded_vertices,
            "unreferenced_vertices": input.mesh_report.unreferenced_vertices,
            "flipped_inward": input.mesh_report.flipped,
        }),
    );
    root.insert(
        "config".into(),
        serde_json::to_value(engine.config()).unwrap_or(Value::Null),
    );
    if let Some(stats) = &res.surface_stats {
        root.insert(
            "surface".into(),
            serde_json::to_value(stats).unwrap_or(Value::Null),
        );
    }
    if let Some(map) = &res.patch_map {
        root.insert(
            "mapping".into(),
            serde_json::to_value(&map.report).unwrap_or(Value::Null),
        );
    }
    if let Some(model) = &res.tspline {
        root.insert(
            "tspline".into(),
            serde_json::to_value(&model.summary).unwrap_or(Value::Null),
        );
    }
    if let Some(bezier) = &res.bezier_report {
        let mut value = serde_json::to_value(bezier).unwrap_or(Value::Null);
        if let (Some(fit), Some(map)) = (&res.spline_fit, value.as_object_mut()) {
            map.insert(
                "optimize".into(),
                serde_json::to_value(fit.report).unwrap_or(Value::Null),
            );
            map.insert(
                "fit_boundary".into(),
                serde_json::to_value(fit.boundary).unwrap_or(Value::Null),
            );
        }
        root.insert("bezier".into(), value);
    }
    if let Some(quality) = &res.quality_report {
        root.insert(
            "quality".into(),
            serde_json::to_value(quality).unwrap_or(Value::Null),
        );
    }
    if let Some(octree) = &res.octree_report {
        root.insert(
            "tmesh".into(),
            serde_json::to_value(octree).unwrap_or(Value::Null),
        );
    }
    let diagnostics: Vec<Value> =
        input
            .mesh_report
            .diagnostics
            .iter()
            .map(|d| json!({"stage": "input", "code": d.code, "message": d.message}))
            .chain(engine.diagnostics().iter().map(
                |(stage, d)| json!({"stage": stage.name(), "code": d.code, "message": d.message}),
            ))
            .collect();
    root.insert("diagnostics".into(), Value::Array(diagnostics));
    root.insert(
        "stages".into(),
        serde_json::to_value(engine.profile()).unwrap_or(Value::Null),
    );
    root.insert(
        "total_seconds".into(),
        json!(engine.profile().total().as_secs_f64()),
    );
    Value::Object(root)
}
