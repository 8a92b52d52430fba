//! The T-spline outputs of a finished run: `bezier.vtu` (formats.md §1–§3) and `tspline.iga`
//! (formats.md §6), in the extraction order of the Bézier elements. `tspline.iga` is
//! streamed ([`write_spline_iga`]) from the Bézier entities' operators: no copy of them and
//! no whole text in memory (the bunny's file is 4.5 GB).

use glam::DVec3;

use super::iga::{write_iga_to, IgaElementRef, IgaIds};
use crate::bezier::vtk::{bezier_grid, BezierCellData, VtkError};
use crate::bezier::{CertificateClass, RationalBezier};
use crate::components::{BezierCell, BezierGeometry, BezierOperator, BezierQuality};
use crate::engine::Engine;
use crate::error::Error;

/// The T-spline output that is rendered in memory (`tspline.iga` is streamed:
/// [`write_spline_iga`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SplineOutputs {
    /// `bezier.vtu`, or why it cannot be written: VTK evaluates rational cells as
    /// Σ w P B / Σ w B, so a cell whose weights vanish on part of a face (the boundary
    /// convention after reconciliation, not a whole face the writer can cancel) has no VTK
    /// form. `tspline.iga` carries the exact extraction either way.
    pub bezier_vtu: Result<String, String>,
}

/// The spline's control points (the T-mesh nodes moved by the control-point optimisation of
/// `extract_bezier`) once `certify_jacobians` ran (its report is there), `None` before: the
/// spline outputs exist exactly then.
fn spline_control(engine: &Engine) -> Option<&[DVec3]> {
    let res = engine.resources();
    res.bezier_report.as_ref()?;
    res.spline_fit.as_ref().map(|fit| fit.control.as_slice())
}

/// The in-memory T-spline outputs once `certify_jacobians` ran, `None` before.
pub fn spline_outputs(engine: &Engine) -> Result<Option<SplineOutputs>, Error> {
    if spline_control(engine).is_none() {
        return Ok(None);
    }
    let world = engine.world();
    // The entities with all four Bézier components, as in `write_spline_iga`.
    let mut query = world
        .query::<(&BezierCell, &BezierGeometry, &BezierQuality)>()
        .with::<&BezierOperator>();
    let mut cells: Vec<_> = query.iter().collect();
    cells.sort_unstable_by_key(|c| c.0.order);
    let elements: Vec<RationalBezier> = cells.iter().map(|(_, g, _)| g.to_rational()).collect();
    let data: Vec<BezierCellData> = cells
        .iter()
        .map(|(c, _, q)| BezierCellData {
            scaled_jacobian_min: q.gauss_min,
            certificate: CertificateClass::from_code(q.certificate),
            parent_element: c.element as i32,
            irregular_zone: c.reconciled,
        })
        .collect();
    let bezier_vtu = bezier_grid(&elements, &data)
        .map(|grid| grid.to_xml())
        .map_err(|e: VtkError| e.to_string());
    Ok(Some(SplineOutputs { bezier_vtu }))
}

/// Streams `tspline.iga` to `out` once `certify_jacobians` ran; `Ok(false)` (nothing written)
/// before. The control points are the spline's (the T-mesh nodes moved by the control-point
/// optimisation of `extract_bezier`), weights 1.
pub fn write_spline_iga<W: std::io::Write + ?Sized>(
    engine: &Engine,
    out: &mut W,
) -> std::io::Result<bool> {
    let Some(control) = spline_control(engine) else {
        return Ok(false);
    };
    let world = engine.world();
    // The entities with all four Bézier components, as in `spline_outputs`.
    let mut query = world
        .query::<(&BezierCell, &BezierOperator)>()
        .with::<(&BezierGeometry, &BezierQuality)>();
    let mut cells: Vec<_> = query.iter().collect();
    cells.sort_unstable_by_key(|c| c.0.order);
    let weights = vec![1.0; control.len()];
    let elements = cells.iter().map(|(_, o)| IgaElementRef {
        degrees: [3, 3, 3],
        nodes: IgaIds::Narrow(&o.functions),
        operator: &o.operator,
    });
    write_iga_to(out, control, &weights, elements, &[])?;
    Ok(true)
}

/// `tspline.iga` as text once `certify_jacobians` ran, `None` before (what
/// [`write_spline_iga`] streams, in memory: for tests and small models).
pub fn spline_iga(engine: &Engine) -> Option<String> {
    let mut bytes = Vec::new();
    match write_spline_iga(engine, &mut bytes) {
        Ok(true) => Some(String::from_utf8_lossy(&bytes).into_owned()),
        _ => None,
    }
}
