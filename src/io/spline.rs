//! The T-spline outputs of a finished run: `bezier.vtu` (formats.md §1–§3) and `tspline.iga`
//! (formats.md §6), in the extraction order of the Bézier elements.

use super::iga::{write_iga, IgaElement, IgaVolume};
use crate::bezier::vtk::{bezier_grid, BezierCellData, VtkError};
use crate::bezier::{CertificateClass, RationalBezier};
use crate::components::{BezierCell, BezierGeometry, BezierOperator, BezierQuality};
use crate::engine::Engine;
use crate::error::Error;

/// The T-spline output files of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SplineOutputs {
    /// `bezier.vtu`, or why it cannot be written: VTK evaluates rational cells as
    /// Σ w P B / Σ w B, so a cell whose weights vanish on part of a face (the boundary
    /// convention after reconciliation, not a whole face the writer can cancel) has no VTK
    /// form. `tspline.iga` carries the exact extraction either way.
    pub bezier_vtu: Result<String, String>,
    /// `tspline.iga`.
    pub iga: String,
}

/// The T-spline outputs once `certify_jacobians` ran, `None` before.
pub fn spline_outputs(engine: &Engine) -> Result<Option<SplineOutputs>, Error> {
    let res = engine.resources();
    // `extract_bezier` writes the spline's control points (the T-mesh nodes moved by the
    // control-point optimisation) with the Bézier elements `certify_jacobians` reads.
    let (Some(fit), Some(_)) = (&res.spline_fit, &res.bezier_report) else {
        return Ok(None);
    };
    let world = engine.world();
    let mut cells: Vec<(BezierCell, BezierOperator, BezierGeometry, BezierQuality)> = world
        .query::<(
            &BezierCell,
            &BezierOperator,
            &BezierGeometry,
            &BezierQuality,
        )>()
        .iter()
        .map(|(c, o, g, q)| (*c, o.clone(), g.clone(), *q))
        .collect();
    cells.sort_unstable_by_key(|c| c.0.order);
    let elements: Vec<RationalBezier> = cells.iter().map(|(_, _, g, _)| g.to_rational()).collect();
    let data: Vec<BezierCellData> = cells
        .iter()
        .map(|(c, _, _, q)| BezierCellData {
            scaled_jacobian_min: q.gauss_min,
            certificate: CertificateClass::from_code(q.certificate),
            parent_element: c.element as i32,
            irregular_zone: c.reconciled,
        })
        .collect();
    let bezier_vtu = bezier_grid(&elements, &data)
        .map(|grid| grid.to_xml())
        .map_err(|e: VtkError| e.to_string());
    let nodes = fit.control.clone();
    let volume = IgaVolume {
        weights: vec![1.0; nodes.len()],
        nodes,
        elements: cells
            .iter()
            .map(|(_, o, _, _)| IgaElement {
                degrees: [3, 3, 3],
                nodes: o.functions.iter().map(|&f| f as usize).collect(),
                operator: o.operator.clone(),
            })
            .collect(),
        sets: Vec::new(),
    };
    Ok(Some(SplineOutputs {
        bezier_vtu,
        iga: write_iga(&volume),
    }))
}
