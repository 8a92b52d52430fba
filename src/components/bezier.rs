//! Components of the Bézier elements (paper §4.2), written by `extract_bezier` and
//! `certify_jacobians`. Bézier elements are entities of their own: one or more per T-mesh
//! element.

use glam::DVec3;

use crate::access::{Fingerprint, Fingerprinter};
use crate::tspline::Chart;

/// Where a Bézier element lies: its parent T-mesh element (index in the T-spline placement:
/// octree leaves in `OctreeIndex::leaves` order, then the pillow hexes) and its parametric box
/// in the element's chart (integer units of 2^-20), plus its position in the extraction order
/// (the order of every output file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BezierCell {
    /// Position in the extraction order.
    pub order: u32,
    /// Parent T-mesh element.
    pub element: u32,
    /// Chart of the parent element.
    pub chart: Chart,
    /// Lower corner of the parametric box.
    pub lo: [i64; 3],
    /// Upper corner of the parametric box.
    pub hi: [i64; 3],
    /// Whether the gap-free reconciliation (theory §3.3 Step C) changed its operator.
    pub reconciled: bool,
}

/// Extraction operator of a Bézier element (Eq. 7–9): one row per active T-spline function
/// (`functions`, T-spline node ids), 64 columns, ξ fastest.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BezierOperator {
    /// Active functions (T-spline node ids).
    pub functions: Vec<u32>,
    /// Row-major `functions.len() × 64`.
    pub operator: Vec<f64>,
}

/// Rational Bézier form: weights w^b and weighted points w^b·P^b, lattice order.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BezierGeometry {
    /// Bézier weights.
    pub weights: Vec<f64>,
    /// Weighted Bézier points.
    pub weighted_points: Vec<DVec3>,
}

impl BezierGeometry {
    /// The tricubic rational Bézier element of these weights and points.
    pub fn to_rational(&self) -> crate::bezier::RationalBezier {
        crate::bezier::RationalBezier {
            degrees: [3, 3, 3],
            weights: self.weights.clone(),
            weighted_points: self.weighted_points.clone(),
        }
    }
}

/// Jacobian quality of a Bézier element (Eq. 12, formats.md §4).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BezierQuality {
    /// Smallest scaled Jacobian over the 8 Gauss points.
    pub gauss_min: f64,
    /// Certificate class code: 0 certified positive, 1 not certified, 2 proven inverted.
    pub certificate: i32,
}

impl Fingerprint for BezierCell {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(u64::from(self.order));
        h.u64(u64::from(self.element));
        h.u64(self.chart.index() as u64);
        for v in self.lo.iter().chain(&self.hi) {
            h.u64(*v as u64);
        }
        h.u64(u64::from(self.reconciled));
    }
}
impl Fingerprint for BezierOperator {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        for &f in &self.functions {
            h.u64(u64::from(f));
        }
        self.operator.fingerprint(h);
    }
}
impl Fingerprint for BezierGeometry {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.weights.fingerprint(h);
        self.weighted_points.fingerprint(h);
    }
}
impl Fingerprint for BezierQuality {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.gauss_min.fingerprint(h);
        h.u64(self.certificate as u64);
    }
}
