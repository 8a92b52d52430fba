//! The paper's Table 1, reproduced: run paper-sized meshes through the whole pipeline (spline
//! stages on) and set the measured figures beside the published ones.
//!
//! [`PAPER_TABLE_1`] holds the published values of Zhang, Wang and Hughes, *Solid T-spline
//! Construction from Boundary Representations for Genus-Zero Geometry*, ICES Report 11-40
//! (2011), Table 1 "Statistics of all the tested models" (Intel X3470, 8 GB; time = T-mesh
//! and solid T-spline construction, without Bézier extraction and Jacobian evaluation). Each
//! row names the stand-in file of the same input size in `data/meshes/paper/` (MANIFEST.md
//! there: only Egea is the same model).
//!
//! [`run`] loads each file of a model list from a folder, runs an [`Engine`] with the given
//! config and `spline.enabled = true`, and reads the figures from the engine's results (the
//! same numbers `report.json` holds, [`Measured::from_engine`]); [`Table::to_markdown`] and
//! [`Table::to_json`] format the result. A model that fails keeps its row with the error and
//! the others still run.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::{json, Value};

use crate::config::{Config, ConfigError};
use crate::engine::Engine;
use crate::report::InputInfo;
use crate::stage::StageId;

/// One model of the paper's Table 1 with its published values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperRow {
    /// Model name as the paper prints it.
    pub model: &'static str,
    /// The stand-in mesh file with the paper's input size (in `data/meshes/paper/`).
    pub file: &'static str,
    /// Input mesh vertices.
    pub vertices: usize,
    /// Input mesh triangles ("elements").
    pub triangles: usize,
    /// T-mesh nodes.
    pub tmesh_nodes: usize,
    /// T-mesh Jacobian (worst, best), Eq. (4) at the element corners.
    pub tmesh_jacobian: [f64; 2],
    /// Bézier elements.
    pub bezier_elements: usize,
    /// Bézier Jacobian (worst, best), Eq. (12) at the 8 Gauss points.
    pub bezier_jacobian: [f64; 2],
    /// Time in seconds (T-mesh + T-spline construction; extraction and Jacobians excluded).
    pub seconds: f64,
}

/// The paper's Table 1 (ICES Report 11-40, 2011, §5), in the paper's row order, each with the
/// file name of its paper-sized stand-in.
pub const PAPER_TABLE_1: [PaperRow; 5] = [
    PaperRow {
        model: "Duck",
        file: "duck_319.obj",
        vertices: 319,
        triangles: 634,
        tmesh_nodes: 4_794,
        tmesh_jacobian: [0.08, 1.00],
        bezier_elements: 3_636,
        bezier_jacobian: [0.01, 1.00],
        seconds: 8.63,
    },
    PaperRow {
        model: "Fish",
        file: "fish_2674.obj",
        vertices: 2_674,
        triangles: 5_344,
        tmesh_nodes: 10_571,
        tmesh_jacobian: [0.04, 1.00],
        bezier_elements: 14_837,
        bezier_jacobian: [0.01, 1.00],
        seconds: 46.13,
    },
    PaperRow {
        model: "Egea",
        file: "egea_4500.obj",
        vertices: 4_500,
        triangles: 8_996,
        tmesh_nodes: 9_296,
        tmesh_jacobian: [0.08, 1.00],
        bezier_elements: 10_124,
        bezier_jacobian: [0.03, 1.00],
        seconds: 48.56,
    },
    PaperRow {
        model: "Bunny",
        file: "bunny_4833.obj",
        vertices: 4_833,
        triangles: 9_662,
        tmesh_nodes: 7_664,
        tmesh_jacobian: [0.07, 1.00],
        bezier_elements: 9_312,
        bezier_jacobian: [0.02, 1.00],
        seconds: 79.19,
    },
    PaperRow {
        model: "Cow",
        file: "cow_3661.obj",
        vertices: 3_661,
        triangles: 7_318,
        tmesh_nodes: 16_568,
        tmesh_jacobian: [0.01, 1.00],
        bezier_elements: 23_943,
        bezier_jacobian: [0.01, 1.00],
        seconds: 174.93,
    },
];

/// The paper row of `file` (e.g. `"egea_4500.obj"`).
pub fn paper_row(file: &str) -> Option<PaperRow> {
    PAPER_TABLE_1.iter().copied().find(|r| r.file == file)
}

/// What tsolid measured on one model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measured {
    /// Input vertices (after validation).
    pub vertices: usize,
    /// Input triangles.
    pub triangles: usize,
    /// T-mesh nodes: control points of the solid T-spline (octree nodes and pillow copies;
    /// report `tspline.n_nodes`).
    pub tmesh_nodes: usize,
    /// T-mesh Jacobian (worst, best) after optimisation (report `quality.optimize.after`).
    pub tmesh_jacobian: [f64; 2],
    /// Bézier elements (report `bezier.elements`).
    pub bezier_elements: usize,
    /// Bézier Jacobian (worst, best) at the Gauss points (report `bezier.worst`/`best`).
    pub bezier_jacobian: [f64; 2],
    /// Bézier elements with det J > 0 proven on the whole element (`bezier.certified_positive`).
    pub certified_positive: usize,
    /// Largest two-sided distance between the T-mesh's boundary faces and the input surface,
    /// relative to the bounding-box diagonal (report `tmesh.max_error`).
    pub tmesh_surface_error: f64,
    /// Sampled two-sided Hausdorff distance between the solid's boundary surface (the
    /// zero-weight faces of the Bézier elements, [`crate::bezier::fidelity::FIDELITY_SAMPLES`]²
    /// points each) and the input mesh, relative to the bounding-box diagonal (report
    /// `bezier.fidelity.hausdorff`).
    pub hausdorff: f64,
    /// Mean distance from the boundary samples to the input mesh, relative to the diagonal
    /// (`bezier.fidelity.solid_to_mesh_mean`).
    pub mean_distance: f64,
    /// Solid volume (Σ over Bézier elements of ∫ det J, 4×4×4 Gauss) relative to the input
    /// mesh's enclosed volume, minus 1 (`bezier.fidelity.volume_error`).
    pub volume_error: f64,
    /// Seconds of every stage except `extract_bezier` and `certify_jacobians` (the paper's
    /// scope).
    pub seconds_paper_scope: f64,
    /// Seconds of all stages.
    pub seconds_total: f64,
    /// Threads of the engine's pool.
    pub threads: usize,
}

/// Why the table cannot be made ([`run`]) or a row cannot be read ([`Measured::from_engine`]).
#[derive(Debug, thiserror::Error)]
pub enum Table1Error {
    /// A mesh file of the model list is not in the folder.
    #[error("{} is missing (table1 needs the {expected} paper-sized meshes: {files})", path.display())]
    MissingMesh {
        /// The missing file.
        path: PathBuf,
        /// How many files the list names.
        expected: usize,
        /// The file names of the list.
        files: String,
    },
    /// The configuration was rejected.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A result the table needs was not computed (the stage that writes it did not run).
    #[error("the run computed no {what}")]
    NotComputed {
        /// The missing result.
        what: &'static str,
    },
}

impl Table1Error {
    /// CLI exit code: 1 for a missing mesh file (bad input), 2 for a rejected config, 3
    /// otherwise (as [`crate::Error::exit_code`]).
    pub fn exit_code(&self) -> i32 {
        match self {
            Table1Error::MissingMesh { .. } => 1,
            Table1Error::Config(_) => 2,
            Table1Error::NotComputed { .. } => 3,
        }
    }
}

impl Measured {
    /// Reads the figures of a finished run (spline stages enabled).
    pub fn from_engine(engine: &Engine) -> Result<Measured, Table1Error> {
        let res = engine.resources();
        let missing = |what| Table1Error::NotComputed { what };
        let quality = res
            .quality_report
            .as_ref()
            .ok_or(missing("quality report"))?;
        let tspline = res.tspline.as_ref().ok_or(missing("T-spline"))?;
        let bezier = res.bezier_report.as_ref().ok_or(missing("Bézier report"))?;
        let tmesh = res.octree_report.as_ref().ok_or(missing("octree report"))?;
        let profile = engine.profile();
        let total = profile.total().as_secs_f64();
        let spline_only = [StageId::ExtractBezier, StageId::CertifyJacobians]
            .iter()
            .map(|&s| profile.stats(s).total.as_secs_f64())
            .sum::<f64>();
        Ok(Measured {
            vertices: res.input_mesh.n_vertices(),
            triangles: res.input_mesh.n_triangles(),
            tmesh_nodes: tspline.summary.n_nodes,
            tmesh_jacobian: [quality.after().worst, quality.after().best],
            bezier_elements: bezier.elements,
            bezier_jacobian: [bezier.worst, bezier.best],
            certified_positive: bezier.certified_positive,
            tmesh_surface_error: tmesh.max_error,
            hausdorff: bezier.fidelity.hausdorff,
            mean_distance: bezier.fidelity.solid_to_mesh_mean,
            volume_error: bezier.fidelity.volume_error,
            seconds_paper_scope: total - spline_only,
            seconds_total: total,
            threads: profile.rows().map(|(_, s)| s.threads).max().unwrap_or(0),
        })
    }
}

/// One row of the reproduced table: the paper's values and tsolid's (or why the run failed).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The published values.
    pub paper: PaperRow,
    /// The measured values, or the error (with its causes) of a model that failed.
    pub outcome: Result<Measured, String>,
}

/// The reproduced table.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// One row per model, in the order of the model list.
    pub rows: Vec<Row>,
}

impl Table {
    /// Models whose run failed.
    pub fn failures(&self) -> usize {
        self.rows.iter().filter(|r| r.outcome.is_err()).count()
    }

    /// Markdown table: per model one `paper` row and one `tsolid` row with the paper's
    /// columns, then tsolid's certified-positive count (of all Bézier elements), surface and
    /// volume errors. tsolid's time is "paper scope (all stages)".
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        s.push_str(
            "| model | source | input mesh (vertices, triangles) | T-mesh nodes | \
             T-mesh Jacobian (worst, best) | Bézier elements | Bézier Jacobian (worst, best) | \
             time (s) | certified positive | Hausdorff (×diag) | volume error |\n",
        );
        s.push_str("|---|---|---|---:|---|---:|---|---:|---:|---:|---:|\n");
        for row in &self.rows {
            let p = &row.paper;
            s.push_str(&format!(
                "| {} | paper | ({}, {}) | {} | ({:.2}, {:.2}) | {} | ({:.2}, {:.2}) | {:.2} | – | – | – |\n",
                p.model,
                thousands(p.vertices),
                thousands(p.triangles),
                thousands(p.tmesh_nodes),
                p.tmesh_jacobian[0],
                p.tmesh_jacobian[1],
                thousands(p.bezier_elements),
                p.bezier_jacobian[0],
                p.bezier_jacobian[1],
                p.seconds
            ));
            match &row.outcome {
                Ok(m) => s.push_str(&format!(
                    "| {} | tsolid | ({}, {}) | {} | ({:.3}, {:.3}) | {} | ({:.3}, {:.3}) | {:.2} ({:.2}) | {} of {} | {:.2e} | {:+.2e} |\n",
                    p.model,
                    thousands(m.vertices),
                    thousands(m.triangles),
                    thousands(m.tmesh_nodes),
                    m.tmesh_jacobian[0],
                    m.tmesh_jacobian[1],
                    thousands(m.bezier_elements),
                    m.bezier_jacobian[0],
                    m.bezier_jacobian[1],
                    m.seconds_paper_scope,
                    m.seconds_total,
                    thousands(m.certified_positive),
                    thousands(m.bezier_elements),
                    m.hausdorff,
                    m.volume_error
                )),
                Err(e) => s.push_str(&format!(
                    "| {} | tsolid | error: {} | | | | | | | | |\n",
                    p.model,
                    e.replace('|', "\\|").replace('\n', " ")
                )),
            }
        }
        s
    }

    /// The table as JSON: `{"paper_source": …, "rows": [{"paper": …, "tsolid": … | null,
    /// "error": null | "…"}]}`.
    pub fn to_json(&self) -> Value {
        let rows: Vec<Value> = self
            .rows
            .iter()
            .map(|r| {
                let (measured, error) = match &r.outcome {
                    Ok(m) => (serde_json::to_value(m).unwrap_or(Value::Null), Value::Null),
                    Err(e) => (Value::Null, json!(e)),
                };
                json!({
                    "paper": serde_json::to_value(r.paper).unwrap_or(Value::Null),
                    "tsolid": measured,
                    "error": error,
                })
            })
            .collect();
        json!({
            "paper_source": PAPER_SOURCE,
            "rows": rows,
        })
    }
}

/// Citation of [`PAPER_TABLE_1`].
pub const PAPER_SOURCE: &str = "Y. Zhang, W. Wang, T. J. R. Hughes, Solid T-spline Construction \
    from Boundary Representations for Genus-Zero Geometry, ICES Report 11-40 (2011), Table 1";

/// `12345` → `"12,345"` (the number format of [`Table::to_markdown`]).
pub fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// An error and its causes, `": "`-separated.
fn error_chain(err: &dyn std::error::Error) -> String {
    let mut s = err.to_string();
    let mut source = err.source();
    while let Some(e) = source {
        s.push_str(": ");
        s.push_str(&e.to_string());
        source = e.source();
    }
    s
}

/// Runs every model of `models` found in `dir` (file name [`PaperRow::file`]) with `config`
/// (`spline.enabled` forced on) and returns the table. `prepare` is called on each engine
/// before it runs (its `input_info` is set), e.g. to install a thread pool or progress bars.
///
/// Errors before any run: a file of the list missing from `dir`
/// ([`Table1Error::MissingMesh`], the first one), an invalid config. A model that fails to
/// load or run keeps its row with the error; the others still run.
pub fn run(
    dir: &Path,
    models: &[PaperRow],
    config: &Config,
    prepare: &mut dyn FnMut(&mut Engine),
) -> Result<Table, Table1Error> {
    let mut config = config.clone();
    config.spline.enabled = true;
    config.validate()?;
    if let Some(m) = models.iter().find(|m| !dir.join(m.file).is_file()) {
        return Err(Table1Error::MissingMesh {
            path: dir.join(m.file),
            expected: models.len(),
            files: models.iter().map(|m| m.file).collect::<Vec<_>>().join(", "),
        });
    }
    let rows = models
        .iter()
        .map(|&paper| Row {
            paper,
            outcome: run_one(&dir.join(paper.file), &config, prepare),
        })
        .collect();
    Ok(Table { rows })
}

fn run_one(
    path: &Path,
    config: &Config,
    prepare: &mut dyn FnMut(&mut Engine),
) -> Result<Measured, String> {
    let context = |e: &dyn std::error::Error| format!("{}: {}", path.display(), error_chain(e));
    let (mesh, mesh_report) = crate::io::load_mesh(path).map_err(|e| context(&e))?;
    let mut engine = Engine::new(mesh, config.clone()).map_err(|e| context(&e))?;
    engine.set_input_info(InputInfo {
        file: path.display().to_string(),
        mesh_report,
    });
    prepare(&mut engine);
    engine.run().map_err(|e| context(&e))?;
    Measured::from_engine(&engine).map_err(|e| context(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_rows_are_the_published_ones() {
        assert_eq!(PAPER_TABLE_1.len(), 5);
        let duck = paper_row("duck_319.obj").expect("duck row");
        assert_eq!((duck.vertices, duck.triangles), (319, 634));
        assert_eq!(duck.tmesh_nodes, 4_794);
        let cow = paper_row("cow_3661.obj").expect("cow row");
        assert_eq!(cow.seconds, 174.93);
        assert_eq!(cow.bezier_elements, 23_943);
        // The file names carry the input size.
        for r in PAPER_TABLE_1 {
            assert!(r.file.contains(&r.vertices.to_string()), "{}", r.file);
            assert_eq!(
                r.triangles,
                2 * r.vertices - 4,
                "closed genus 0: F = 2V − 4"
            );
        }
    }

    #[test]
    fn thousands_separators() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(1_000), "1,000");
        assert_eq!(thousands(23_943), "23,943");
        assert_eq!(thousands(1_234_567), "1,234,567");
    }
}
