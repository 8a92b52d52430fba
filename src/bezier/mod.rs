//! Rational Bézier elements of the extracted T-spline: construction from extraction operators
//! (seed Eq. 7–11), Jacobian quality, certificate and volume (Eq. 12, docs/tspline-theory.md
//! §6.5), the VTK Bézier hexahedron output (docs/formats.md §1), and the sampled boundary
//! surface with two-sided distances to a mesh (`fidelity`).
//!
//! Pure kernels (no hecs): the `extract_bezier` / `check_jacobians` stages call
//! [`analyze_element`] per Bézier element, in parallel through [`crate::par`].

pub mod element;
pub mod fidelity;
pub mod fit_boundary;
pub mod jacobian;
pub mod lattice;
pub mod optimize;
pub mod repair;
pub mod untangle;
pub mod vtk;
pub mod vtk_order;

pub use element::{function_row, support_meets_box, tensor_row, BezierError, RationalBezier};
pub use jacobian::{Certificate, CertificateClass, ElementQuality};

/// One extracted Bézier element with its quality.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyzedElement {
    /// The rational tricubic Bézier form (weights may be 0 on boundary faces).
    pub bezier: RationalBezier,
    /// Gauss-point scaled Jacobians and certificate.
    pub quality: ElementQuality,
}

/// Builds the rational Bézier element of extraction operator `m` (row-major, n_e × 64, ξ
/// fastest) with per-row function weights and control points, then evaluates the scaled
/// Jacobian at the 8 Gauss points and runs the certificate with subdivision depth `max_depth`.
pub fn analyze_element(
    m: &[f64],
    weights: &[f64],
    control_points: &[glam::DVec3],
    max_depth: u32,
) -> Result<AnalyzedElement, BezierError> {
    let bezier = RationalBezier::from_extraction(m, weights, control_points)?;
    let quality = jacobian::element_quality(&bezier, max_depth);
    Ok(AnalyzedElement { bezier, quality })
}
