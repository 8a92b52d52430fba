//! Resources of the T-spline stages (paper §3.4, §4).

use serde::{Deserialize, Serialize};

use crate::access::{Fingerprint, Fingerprinter};
use crate::tspline::{ExtractionStats, TSplineTopology, TopologySummary};

/// The solid T-spline topology and where its control points come from, written by
/// `build_tspline` ([`crate::Data::TSPLINE`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TSplineModel {
    /// Node kinds, knot intervals, IENs, Bézier boxes, conflicts (theory §1–§5).
    pub topology: TSplineTopology,
    /// Per topology node: its index in `QualityMesh::nodes` (whose `ControlPoint` is the
    /// control point).
    pub control_index: Vec<u32>,
    /// Summary figures (report section `tspline`).
    pub summary: TopologySummary,
}

impl TSplineModel {
    /// The control point of every topology node (`ControlPoint` of its T-mesh node), `None`
    /// while one is missing.
    pub fn control_points(
        &self,
        world: &hecs::World,
        qm: &crate::resources::QualityMesh,
    ) -> Option<Vec<glam::DVec3>> {
        self.control_index
            .iter()
            .map(|&i| {
                let e = *qm.nodes.get(i as usize)?;
                world
                    .get::<&crate::components::ControlPoint>(e)
                    .ok()
                    .map(|c| c.0)
            })
            .collect()
    }
}

impl Fingerprint for TSplineModel {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.topology.fingerprint(h);
        for &i in &self.control_index {
            h.u64(u64::from(i));
        }
    }
}

/// The spline's control points, written with the Bézier elements by `extract_bezier`
/// ([`crate::Data::BEZIER`]): the T-mesh nodes (`ControlPoint`) moved by the control-point
/// optimisation ([`crate::bezier::optimize`]; equal to them when it is off), one per topology
/// node, and what the optimisation did. `tspline.iga` writes these.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SplineFit {
    /// Control point of every topology node.
    pub control: Vec<glam::DVec3>,
    /// The optimiser's figures (report section `bezier.optimize`).
    pub report: crate::bezier::optimize::FitReport,
    /// The boundary fitting's figures (report section `bezier.fit_boundary`).
    pub boundary: crate::bezier::fit_boundary::BoundaryFitReport,
}

impl Fingerprint for SplineFit {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        for p in &self.control {
            for v in p.to_array() {
                v.fingerprint(h);
            }
        }
        h.u64(self.report.moves);
    }
}

/// Bézier Jacobian statistics (report section `bezier`; paper Table 1 "Bézier Jacobian"),
/// written by `certify_jacobians` ([`crate::Data::JACOBIANS`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BezierReport {
    /// Bézier elements.
    pub elements: usize,
    /// Worst Gauss-point scaled Jacobian (Table 1 "worst").
    pub worst: f64,
    /// Best of the per-element worst values (Table 1 "best").
    pub best: f64,
    /// Elements with a negative Gauss-point scaled Jacobian.
    pub negative: usize,
    /// Elements per decile of the per-element worst scaled Jacobian (negative ones excluded).
    pub deciles: [u64; 10],
    /// Certificate classes: det J > 0 proven on the whole element.
    pub certified_positive: usize,
    /// Neither proven positive nor inverted within the subdivision depth.
    pub not_certified: usize,
    /// Proven inverted somewhere.
    pub proven_inverted: usize,
    /// Elements touching the reconciled (irregular) zone.
    pub irregular_zone: usize,
    /// Extraction figures.
    pub extraction: ExtractionStats,
    /// Boundary distances to the input mesh and volume error.
    pub fidelity: crate::bezier::fidelity::Fidelity,
}

impl Fingerprint for BezierReport {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(self.elements as u64);
        self.worst.fingerprint(h);
        self.best.fingerprint(h);
        for d in self.deciles {
            h.u64(d);
        }
        h.u64(self.certified_positive as u64);
        h.u64(self.not_certified as u64);
        h.u64(self.proven_inverted as u64);
        self.fidelity.hausdorff.fingerprint(h);
        self.fidelity.volume.fingerprint(h);
    }
}
