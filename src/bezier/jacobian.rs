//! Jacobian quality of a rational Bézier element: the scaled Jacobian of seed Eq. (12) at the
//! 2×2×2 Gauss points, and a certificate of det J > 0 on the whole element from the Bernstein
//! coefficients of the numerator of det J (docs/tspline-theory.md §6.5, docs/formats.md §4).
//!
//! With H = (W, W·x) the numerator det[H, ∂₀H, ∂₁H, ∂₂H] = W⁴·det J is a tensor Bernstein
//! polynomial of degree (4p₀−1, 4p₁−1, 4p₂−1) — (11,11,11), 1,728 coefficients, for a tricubic.
//! All coefficients > 0 ⇒ det J > 0 everywhere (convex hull); a negative coefficient at a corner
//! of the element or of a de Casteljau sub-box is a value of det J·W⁴ there ⇒ inverted.

use glam::{DMat3, DVec3};

use super::element::RationalBezier;
use crate::math::bernstein::Tensor;

/// The two Gauss–Legendre points of [0,1]: (1 ∓ 1/√3)/2.
pub const GAUSS_POINTS: [f64; 2] = [0.211_324_865_405_187_1, 0.788_675_134_594_812_9];

/// The eight Gauss points of [0,1]^3, first coordinate fastest.
pub fn gauss_points() -> [DVec3; 8] {
    std::array::from_fn(|c| {
        DVec3::new(
            GAUSS_POINTS[c & 1],
            GAUSS_POINTS[(c >> 1) & 1],
            GAUSS_POINTS[(c >> 2) & 1],
        )
    })
}

/// Scaled Jacobian det J / (|J₀||J₁||J₂|) of a Jacobian matrix (columns = ∂x/∂s_k); 0 when a
/// column vanishes.
pub fn scaled_jacobian(j: DMat3) -> f64 {
    let denom = j.x_axis.length() * j.y_axis.length() * j.z_axis.length();
    if denom > 0.0 {
        j.determinant() / denom
    } else {
        0.0
    }
}

/// Scaled Jacobians (Eq. 12) of the element at its 8 Gauss points, in [`gauss_points`] order.
pub fn gauss_scaled_jacobians(element: &RationalBezier) -> [f64; 8] {
    gauss_points().map(|s| scaled_jacobian(element.eval_with_jacobian(s).1))
}

/// Bernstein coefficients of det[H, ∂₀H, ∂₁H, ∂₂H] with H = (W, W·x, W·y, W·z) given as four
/// tensor polynomials of equal degrees (Laplace expansion over 2×2 minors, exact products).
pub fn det_numerator_of(h: &[Tensor; 4]) -> Tensor {
    let d: [[Tensor; 4]; 3] = std::array::from_fn(|dir| std::array::from_fn(|r| h[r].derivative(dir)));
    // Minors of columns (H, ∂₀H) and of (∂₁H, ∂₂H) for row pairs (r,s).
    let minor = |a: &[Tensor; 4], b: &[Tensor; 4], r: usize, s: usize| {
        let mut m = a[r].product(&b[s]);
        m.add_scaled(&a[s].product(&b[r]), -1.0);
        m
    };
    // (pair, complementary pair, sign (−1)^(r+s+1)).
    const PAIRS: [([usize; 2], [usize; 2], f64); 6] = [
        ([0, 1], [2, 3], 1.0),
        ([0, 2], [1, 3], -1.0),
        ([0, 3], [1, 2], 1.0),
        ([1, 2], [0, 3], 1.0),
        ([1, 3], [0, 2], -1.0),
        ([2, 3], [0, 1], 1.0),
    ];
    let mut out: Option<Tensor> = None;
    for ([r, s], [u, v], sign) in PAIRS {
        let left = minor(h, &d[0], r, s);
        let right = minor(&d[1], &d[2], u, v);
        let term = left.product(&right);
        match out.as_mut() {
            None => {
                let mut t = term;
                if sign < 0.0 {
                    t.coeffs.iter_mut().for_each(|c| *c = -*c);
                }
                out = Some(t);
            }
            Some(acc) => acc.add_scaled(&term, sign),
        }
    }
    out.expect("invariant: six Laplace terms")
}

/// The det-J numerator of the element after cancelling zero-weight boundary faces (so it does
/// not vanish identically on ∂Ω); its sign is the sign of det J wherever W ≠ 0.
pub fn det_numerator(element: &RationalBezier) -> Tensor {
    let (h, _) = element.cancelled_homogeneous();
    det_numerator_of(&h)
}

/// Outcome of the positivity certificate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum CertificateClass {
    /// det J > 0 on the whole element (every coefficient of every examined box > 0).
    CertifiedPositive,
    /// Neither proven positive nor proven inverted within the subdivision depth.
    NotCertified,
    /// det J < 0 at a corner of the element or of a sub-box: the element is inverted.
    ProvenInverted,
}

impl CertificateClass {
    /// Integer code written to files: 0 certified positive, 1 not certified, 2 proven inverted.
    pub fn code(self) -> i32 {
        match self {
            CertificateClass::CertifiedPositive => 0,
            CertificateClass::NotCertified => 1,
            CertificateClass::ProvenInverted => 2,
        }
    }
}

/// The certificate of one element with the numbers behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Certificate {
    /// The classification.
    pub class: CertificateClass,
    /// Smallest Bernstein coefficient of the numerator on the whole element (depth 0).
    pub min_coefficient: f64,
    /// Deepest subdivision level that was examined (0 = the element itself).
    pub depth: u32,
    /// Number of boxes whose coefficients were examined.
    pub boxes: u32,
}

/// Certifies det J > 0 on the whole element, subdividing inconclusive boxes at ½ in all three
/// directions up to `max_depth` levels.
pub fn certify(element: &RationalBezier, max_depth: u32) -> Certificate {
    certify_numerator(det_numerator(element), max_depth)
}

/// [`certify`] for a numerator that is already computed.
pub fn certify_numerator(numerator: Tensor, max_depth: u32) -> Certificate {
    let min_coefficient = numerator.min_coeff();
    let mut stats = Certificate {
        class: CertificateClass::CertifiedPositive,
        min_coefficient,
        depth: 0,
        boxes: 0,
    };
    stats.class = classify_box(numerator, 0, max_depth, &mut stats);
    stats
}

fn classify_box(t: Tensor, depth: u32, max_depth: u32, stats: &mut Certificate) -> CertificateClass {
    stats.boxes += 1;
    stats.depth = stats.depth.max(depth);
    if t.corners().iter().any(|&c| c < 0.0) {
        return CertificateClass::ProvenInverted;
    }
    if t.min_coeff() > 0.0 {
        return CertificateClass::CertifiedPositive;
    }
    if depth >= max_depth {
        return CertificateClass::NotCertified;
    }
    let mut result = CertificateClass::CertifiedPositive;
    let (x0, x1) = t.subdivide(0);
    for half_x in [x0, x1] {
        let (y0, y1) = half_x.subdivide(1);
        for half_y in [y0, y1] {
            let (z0, z1) = half_y.subdivide(2);
            for child in [z0, z1] {
                match classify_box(child, depth + 1, max_depth, stats) {
                    CertificateClass::ProvenInverted => return CertificateClass::ProvenInverted,
                    CertificateClass::NotCertified => result = CertificateClass::NotCertified,
                    CertificateClass::CertifiedPositive => {}
                }
            }
        }
    }
    result
}

/// Gauss-point scaled Jacobians and certificate of one element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementQuality {
    /// Scaled Jacobian at the 8 Gauss points ([`gauss_points`] order).
    pub gauss_scaled_jacobians: [f64; 8],
    /// The positivity certificate.
    pub certificate: Certificate,
}

impl ElementQuality {
    /// Smallest Gauss-point scaled Jacobian (the number of seed Table 1).
    pub fn min_scaled_jacobian(&self) -> f64 {
        self.gauss_scaled_jacobians
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }
    /// Largest Gauss-point scaled Jacobian.
    pub fn max_scaled_jacobian(&self) -> f64 {
        self.gauss_scaled_jacobians
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Gauss-point scaled Jacobians plus the certificate (subdivision depth `max_depth`).
pub fn element_quality(element: &RationalBezier, max_depth: u32) -> ElementQuality {
    ElementQuality {
        gauss_scaled_jacobians: gauss_scaled_jacobians(element),
        certificate: certify(element, max_depth),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(f: impl Fn(f64, f64, f64) -> DVec3) -> RationalBezier {
        let mut points = Vec::new();
        for k in 0..4 {
            for j in 0..4 {
                for i in 0..4 {
                    points.push(f(i as f64 / 3.0, j as f64 / 3.0, k as f64 / 3.0));
                }
            }
        }
        RationalBezier::from_points([3, 3, 3], &points, &[1.0; 64]).expect("valid lattice")
    }

    #[test]
    fn unit_cube_has_scaled_jacobian_one_and_is_certified() {
        let e = lattice(|x, y, z| DVec3::new(x, y, z));
        for j in gauss_scaled_jacobians(&e) {
            assert!((j - 1.0).abs() < 1e-14);
        }
        let num = det_numerator(&e);
        assert_eq!(num.degrees, [11, 11, 11]);
        assert_eq!(num.coeffs.len(), 1728);
        for c in &num.coeffs {
            assert!((c - 1.0).abs() < 1e-12, "coefficient {c}");
        }
        let cert = certify(&e, 3);
        assert_eq!(cert.class, CertificateClass::CertifiedPositive);
        assert_eq!(cert.boxes, 1);
    }

    #[test]
    fn mirrored_cube_is_proven_inverted() {
        let e = lattice(|x, y, z| DVec3::new(-x, y, z));
        for j in gauss_scaled_jacobians(&e) {
            assert!((j + 1.0).abs() < 1e-14);
        }
        assert_eq!(certify(&e, 2).class, CertificateClass::ProvenInverted);
    }
}
