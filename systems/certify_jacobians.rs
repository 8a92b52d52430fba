//! Jacobians of the Bézier elements (paper Eq. 10–12, Table 1; formats.md §4).
//!
//! Reads: `BEZIER`, `INPUT_MESH`, config `jacobians`. Writes: `JACOBIANS` (`BezierQuality` on every Bézier
//! element, resource `bezier_report`). The scaled Jacobian at the 8 Gauss points (the number
//! Table 1 reports), and beyond the paper a certificate that det J > 0 on the whole element
//! from the Bernstein coefficients of the numerator of det J (degree 11 per direction), with
//! de Casteljau subdivision up to `jacobians.certificate_depth` levels when inconclusive:
//! certified positive, not certified, or proven inverted. Elements with a zero-weight face
//! (the boundary convention, theory §2.4) have the common factor cancelled first. Then the
//! boundary fidelity ([`crate::bezier::fidelity::fidelity`]): sampled two-sided distances
//! between the solid's boundary and the input mesh, and the volume error. An element proven
//! inverted or negative at a Gauss point fails the stage with
//! [`TSplineError::BezierInverted`] (before the fidelity) unless `optimize.allow_inverted`.
//! Cost: O(elements · 12³ coefficients · boxes), parallel per element (≈ 95% of it in the
//! certificate).

use hecs::Entity;

use crate::access::Data;
use crate::bezier::fidelity::{fidelity, Fidelity};
use crate::bezier::jacobian::classify;
use crate::bezier::{CertificateClass, RationalBezier};
use crate::components::{BezierCell, BezierGeometry, BezierQuality};
use crate::config::Config;
use crate::error::StageError;
use crate::par;
use crate::profile::PhaseClock;
use crate::resources::BezierReport;
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};
use crate::tspline::TSplineError;

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::CertifyJacobians,
    kind: StageKind::Numeric,
    reads: Data::BEZIER.union(Data::INPUT_MESH),
    writes: Data::JACOBIANS,
    summary: "Gauss-point scaled Jacobians and the det J > 0 certificate per Bézier element",
    config_changed: |a: &Config, b: &Config| {
        a.jacobians != b.jacobians
            || a.spline != b.spline
            || a.optimize.allow_inverted != b.optimize.allow_inverted
    },
    run,
};

/// A Bézier element as certified: extraction order, entity, irregular-zone flag, parent
/// T-mesh element, geometry.
type Cell = (u32, Entity, bool, u32, RationalBezier);

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    if !ctx.config.spline.enabled {
        ctx.res.bezier_report = None;
        return Ok(super::spline_disabled());
    }
    let depth = ctx.config.jacobians.certificate_depth;
    let mut clock = PhaseClock::start();
    let mut cells: Vec<Cell> = ctx
        .world
        .query::<(Entity, &BezierCell, &BezierGeometry)>()
        .iter()
        .map(|(e, c, g)| (c.order, e, c.reconciled, c.element, g.to_rational()))
        .collect();
    cells.sort_unstable_by_key(|c| c.0);
    let progress = ctx.progress;
    progress.start("certify: Bézier elements", cells.len() as u64);
    let results = par::map(&cells, |(_, _, _, _, b)| {
        progress.inc(1);
        classify(b, depth)
    });
    progress.finish();
    clock.lap("certificate");
    let mut report = BezierReport {
        elements: cells.len(),
        worst: f64::INFINITY,
        best: f64::NEG_INFINITY,
        negative: 0,
        deciles: [0; 10],
        certified_positive: 0,
        not_certified: 0,
        proven_inverted: 0,
        irregular_zone: cells.iter().filter(|c| c.2).count(),
        extraction: ctx.res.extraction_stats.unwrap_or_default(),
        fidelity: Fidelity::default(),
    };
    // The worst element (the lowest Gauss-point value, a NaN first; the first in extraction
    // order among equals), which the error names.
    let mut worst = 0;
    for (i, (cell, &(gauss, class))) in cells.iter().zip(&results).enumerate() {
        let lowest = results[worst].0;
        if !lowest.is_nan() && (gauss.is_nan() || gauss < lowest) {
            worst = i;
        }
        report.worst = report.worst.min(gauss);
        report.best = report.best.max(gauss);
        if gauss < 0.0 || gauss.is_nan() {
            report.negative += 1;
        } else {
            report.deciles[((gauss * 10.0) as usize).min(9)] += 1;
        }
        match class {
            CertificateClass::CertifiedPositive => report.certified_positive += 1,
            CertificateClass::NotCertified => report.not_certified += 1,
            CertificateClass::ProvenInverted => report.proven_inverted += 1,
        }
        ctx.world
            .insert_one(
                cell.1,
                BezierQuality {
                    gauss_min: gauss,
                    certificate: class.code(),
                },
            )
            .map_err(|_| StageError::Missing {
                what: "Bézier entity",
            })?;
    }
    if (report.proven_inverted > 0 || report.negative > 0) && !ctx.config.optimize.allow_inverted {
        return Err(inverted(&cells[worst], results[worst].0, &report).into());
    }
    let mesh = &ctx.res.input_mesh;
    let elements: Vec<RationalBezier> = cells.into_iter().map(|c| c.4).collect();
    report.fidelity = fidelity(
        &elements,
        &mesh.positions,
        &mesh.triangles,
        mesh.diagonal(),
        mesh.volume(),
    )
    .map_err(|source| TSplineError::Fidelity { source })?;
    clock.lap("fidelity");
    let mut diagnostics = Vec::new();
    if report.proven_inverted > 0 || report.negative > 0 {
        diagnostics.push(Diagnostic::new(
            "bezier_inverted",
            format!(
                "{} of {} Bézier elements are proven inverted and {} have a negative \
                 Gauss-point scaled Jacobian (worst {:.3e}); kept because \
                 optimize.allow_inverted is set",
                report.proven_inverted, report.elements, report.negative, report.worst
            ),
        ));
    }
    let n = elements.len() as u64;
    ctx.res.bezier_report = Some(report);
    Ok(StageReport {
        n_items: n,
        diagnostics,
        phases: clock.into_phases(),
    })
}

/// [`TSplineError::BezierInverted`] with the counts of `report`, naming the `worst` element
/// (Gauss-point value `gauss`) by its parent and its centre.
fn inverted(worst: &Cell, gauss: f64, report: &BezierReport) -> TSplineError {
    TSplineError::BezierInverted {
        proven_inverted: report.proven_inverted,
        negative: report.negative,
        elements: report.elements,
        worst: gauss,
        parent: worst.3,
        at: worst.4.eval(glam::DVec3::splat(0.5)).to_array(),
    }
}
