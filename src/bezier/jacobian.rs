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
use crate::math::bernstein::{binomial, Tensor};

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

/// Four-point Gauss–Legendre rule on [0,1]: (points, weights).
const GAUSS4: ([f64; 4], [f64; 4]) = (
    [
        0.069_431_844_202_973_71,
        0.330_009_478_207_571_9,
        0.669_990_521_792_428_1,
        0.930_568_155_797_026_3,
    ],
    [
        0.173_927_422_568_726_9,
        0.326_072_577_431_273_1,
        0.326_072_577_431_273_1,
        0.173_927_422_568_726_9,
    ],
);

/// Signed volume ∫ det J over the element by the 4×4×4 Gauss–Legendre rule (exact up to degree
/// 7 per direction: exact for trilinear geometry; a polynomial tricubic's det J has degree 8, a
/// rational one is not polynomial, so in general this is a quadrature approximation).
/// Inverted parts count negative. The points are interior, so zero-weight boundary faces need
/// no cancellation. Summed in a fixed order.
pub fn volume(element: &RationalBezier) -> f64 {
    let (x, w) = GAUSS4;
    let mut sum = 0.0;
    for k in 0..4 {
        for j in 0..4 {
            for i in 0..4 {
                let s = DVec3::new(x[i], x[j], x[k]);
                sum += w[i] * w[j] * w[k] * element.eval_with_jacobian(s).1.determinant();
            }
        }
    }
    sum
}

/// Bernstein coefficients of det[H, ∂₀H, ∂₁H, ∂₂H] with H = (W, W·x, W·y, W·z) given as four
/// tensor polynomials of equal degrees p (every p_d ≥ 1); the result has degrees 4p−1.
///
/// Exact Bernstein arithmetic, organised for speed: expansion along the H column,
/// det = Σ_r (−1)^r H_r·D_r, where D_r is the 3×3 minor of the derivative columns (itself
/// expanded over the 2×2 minors of ∂₁H, ∂₂H). All products are done in the scaled basis
/// C(n,i)·B^n_i (where a product is a plain convolution of coefficient arrays) with the larger
/// factor stored zero-padded in the strides of the result, so that each term is one contiguous
/// axpy; the result is unscaled once at the end.
pub fn det_numerator_of(h: &[Tensor; 4]) -> Tensor {
    let p = h[0].degrees;
    assert!(
        p.iter().all(|&d| d >= 1) && h.iter().all(|t| t.degrees == p),
        "invariant: four components of equal degrees ≥ 1"
    );
    let deg_m = [2 * p[0], 2 * p[1] - 1, 2 * p[2] - 1];
    let deg_d = [3 * p[0] - 1, 3 * p[1] - 1, 3 * p[2] - 1];
    let deg_n = [4 * p[0] - 1, 4 * p[1] - 1, 4 * p[2] - 1];
    let layout_d = Layout::of(deg_d);
    let layout_n = Layout::of(deg_n);
    let hs: [Scaled; 4] = std::array::from_fn(|r| Scaled::of(&h[r]));
    let d: [[Scaled; 4]; 3] =
        std::array::from_fn(|dir| std::array::from_fn(|r| Scaled::of(&h[r].derivative(dir))));
    // ∂₂H padded in the layout of D (where the 2×2 minors live).
    let d2_padded: [Vec<f64>; 4] = std::array::from_fn(|r| layout_d.pad(&d[2][r]));
    let d2_degrees = d[2][0].degrees;
    // 2×2 minors m[r][s] = ∂₁H_r ∂₂H_s − ∂₁H_s ∂₂H_r (r < s), in the layout of D.
    let mut minors: [[Vec<f64>; 4]; 4] = Default::default();
    for r in 0..4 {
        for s in r + 1..4 {
            let mut m = vec![0.0; layout_d.len];
            layout_d.conv_acc(&mut m, &d[1][r], &d2_padded[s], d2_degrees, 1.0);
            layout_d.conv_acc(&mut m, &d[1][s], &d2_padded[r], d2_degrees, -1.0);
            minors[r][s] = m;
        }
    }
    let mut numerator = vec![0.0; layout_n.len];
    for (r, h_r) in hs.iter().enumerate() {
        // D_r: rows (a,b,c) = the three rows other than r.
        let rows: Vec<usize> = (0..4).filter(|&q| q != r).collect();
        let (a, b, c) = (rows[0], rows[1], rows[2]);
        let mut dr = vec![0.0; layout_d.len];
        layout_d.conv_acc(&mut dr, &d[0][a], &minors[b][c], deg_m, 1.0);
        layout_d.conv_acc(&mut dr, &d[0][b], &minors[a][c], deg_m, -1.0);
        layout_d.conv_acc(&mut dr, &d[0][c], &minors[a][b], deg_m, 1.0);
        let dr_padded = layout_n.repack(&dr, &layout_d, deg_d);
        let sign = if r % 2 == 0 { 1.0 } else { -1.0 };
        layout_n.conv_acc(&mut numerator, h_r, &dr_padded, deg_d, sign);
    }
    // Unscale: divide by C(n0,i)·C(n1,j)·C(n2,k).
    let b: [Vec<f64>; 3] =
        std::array::from_fn(|dir| (0..=deg_n[dir]).map(|i| binomial(deg_n[dir], i)).collect());
    let mut idx = 0;
    for k in 0..=deg_n[2] {
        for j in 0..=deg_n[1] {
            let bjk = b[1][j] * b[2][k];
            for bi in &b[0] {
                numerator[idx] /= bi * bjk;
                idx += 1;
            }
        }
    }
    Tensor::new(deg_n, numerator)
}

/// A tensor polynomial's coefficients in the scaled basis C(n,i)·B^n_i (compact layout).
struct Scaled {
    degrees: [usize; 3],
    coeffs: Vec<f64>,
}

impl Scaled {
    fn of(t: &Tensor) -> Scaled {
        let [p0, p1, p2] = t.degrees;
        let mut coeffs = t.coeffs.clone();
        let mut idx = 0;
        for k in 0..=p2 {
            for j in 0..=p1 {
                let bjk = binomial(p1, j) * binomial(p2, k);
                for i in 0..=p0 {
                    coeffs[idx] *= bjk * binomial(p0, i);
                    idx += 1;
                }
            }
        }
        Scaled {
            degrees: t.degrees,
            coeffs,
        }
    }
}

/// Strides of a dense tensor of given degrees, used to hold factors zero-padded.
struct Layout {
    strides: [usize; 3],
    len: usize,
}

impl Layout {
    fn of(degrees: [usize; 3]) -> Layout {
        let s1 = degrees[0] + 1;
        let s2 = s1 * (degrees[1] + 1);
        Layout {
            strides: [1, s1, s2],
            len: s2 * (degrees[2] + 1),
        }
    }

    fn pad(&self, t: &Scaled) -> Vec<f64> {
        let mut out = vec![0.0; self.len];
        let [p0, p1, p2] = t.degrees;
        let mut idx = 0;
        for k in 0..=p2 {
            for j in 0..=p1 {
                let base = j * self.strides[1] + k * self.strides[2];
                out[base..base + p0 + 1].copy_from_slice(&t.coeffs[idx..idx + p0 + 1]);
                idx += p0 + 1;
            }
        }
        out
    }

    /// Copies a tensor of `degrees` held in layout `from` into this layout.
    fn repack(&self, values: &[f64], from: &Layout, degrees: [usize; 3]) -> Vec<f64> {
        let mut out = vec![0.0; self.len];
        for k in 0..=degrees[2] {
            for j in 0..=degrees[1] {
                let src = j * from.strides[1] + k * from.strides[2];
                let dst = j * self.strides[1] + k * self.strides[2];
                out[dst..dst + degrees[0] + 1].copy_from_slice(&values[src..src + degrees[0] + 1]);
            }
        }
        out
    }

    /// out += sign · a ⊛ b in the scaled basis, with `a` compact and `b` (of degrees
    /// `b_degrees`) padded in this layout: one contiguous axpy per coefficient of `a` and
    /// z-slab of `b` (the zero padding between slabs is skipped).
    fn conv_acc(&self, out: &mut [f64], a: &Scaled, b: &[f64], b_degrees: [usize; 3], sign: f64) {
        let [p0, p1, p2] = a.degrees;
        let [s1, s2] = [self.strides[1], self.strides[2]];
        let slab = b_degrees[1] * s1 + b_degrees[0] + 1;
        let mut idx = 0;
        for k in 0..=p2 {
            for j in 0..=p1 {
                for i in 0..=p0 {
                    let av = sign * a.coeffs[idx];
                    idx += 1;
                    if av == 0.0 {
                        continue;
                    }
                    let off = i + j * s1 + k * s2;
                    for kb in 0..=b_degrees[2] {
                        let (o0, b0) = (off + kb * s2, kb * s2);
                        for (o, &bv) in out[o0..o0 + slab].iter_mut().zip(&b[b0..b0 + slab]) {
                            *o += av * bv;
                        }
                    }
                }
            }
        }
    }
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

    /// The class of a [`CertificateClass::code`] (unknown codes: not certified).
    pub fn from_code(code: i32) -> CertificateClass {
        match code {
            0 => CertificateClass::CertifiedPositive,
            2 => CertificateClass::ProvenInverted,
            _ => CertificateClass::NotCertified,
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
///
/// ```
/// use glam::DVec3;
/// use tsolid::bezier::{jacobian, CertificateClass, RationalBezier};
/// // The identity map of the unit cube: det J ≡ 1.
/// let points: Vec<DVec3> = (0..64)
///     .map(|j| DVec3::new((j % 4) as f64, ((j / 4) % 4) as f64, (j / 16) as f64) / 3.0)
///     .collect();
/// let cube = RationalBezier::from_points([3, 3, 3], &points, &[1.0; 64])?;
/// assert_eq!(jacobian::certify(&cube, 3).class, CertificateClass::CertifiedPositive);
/// # Ok::<(), tsolid::bezier::BezierError>(())
/// ```
pub fn certify(element: &RationalBezier, max_depth: u32) -> Certificate {
    certify_numerator(det_numerator(element), max_depth)
}

/// What `certify_jacobians` records per Bézier element: the worst Gauss-point scaled
/// Jacobian and the certificate's class, both of the element with its zero-weight boundary
/// faces cancelled ([`RationalBezier::cancel_zero_faces`]; the element as it is when that
/// fails).
pub fn classify(element: &RationalBezier, max_depth: u32) -> (f64, CertificateClass) {
    let (gauss, element) = gauss_worst_cancelled(element);
    (gauss, certify(&element, max_depth).class)
}

/// The first half of [`classify`]: the worst Gauss-point scaled Jacobian of the element with
/// its zero-weight faces cancelled, and that element (for the certificate, when wanted).
pub fn gauss_worst_cancelled(element: &RationalBezier) -> (f64, RationalBezier) {
    let element = cancelled_or_as_is(element);
    let gauss = gauss_scaled_jacobians(&element)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    (gauss, element)
}

/// The element with its zero-weight boundary faces cancelled
/// ([`RationalBezier::cancel_zero_faces`]), or the element as it is when that fails: what
/// [`classify`] and [`witnesses`] examine.
pub fn cancelled_or_as_is(element: &RationalBezier) -> RationalBezier {
    element
        .cancel_zero_faces()
        .map_or_else(|_| element.clone(), |(cancelled, _)| cancelled)
}

/// Relative round-off margin of the certificate: a box is positive when every coefficient
/// exceeds `CERTIFICATE_MARGIN · max|c|` of the element's numerator, and inverted when a corner
/// value is below `−CERTIFICATE_MARGIN · max|c|` (so an exact zero is never taken as a proof).
pub const CERTIFICATE_MARGIN: f64 = 1e-12;

/// [`certify`] for a numerator that is already computed.
pub fn certify_numerator(numerator: Tensor, max_depth: u32) -> Certificate {
    certify_boxes(numerator, max_depth, None)
}

/// The certificate's box search; with `witnesses`, it also collects (value, point) where it
/// fails and then examines every box instead of stopping at the first inverted one.
fn certify_boxes(
    numerator: Tensor,
    max_depth: u32,
    witnesses: Option<&mut Vec<(f64, DVec3)>>,
) -> Certificate {
    let min_coefficient = numerator.min_coeff();
    let margin = CERTIFICATE_MARGIN * numerator.coeffs.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    let mut stats = Certificate {
        class: CertificateClass::CertifiedPositive,
        min_coefficient,
        depth: 0,
        boxes: 0,
    };
    let mut search = BoxSearch {
        max_depth,
        margin,
        stats: &mut stats,
        witnesses,
    };
    let class = search.classify(numerator, DVec3::ZERO, 1.0, 0);
    stats.class = class;
    stats
}

/// What one certificate search carries from box to box.
struct BoxSearch<'a> {
    max_depth: u32,
    margin: f64,
    stats: &'a mut Certificate,
    witnesses: Option<&'a mut Vec<(f64, DVec3)>>,
}

impl BoxSearch<'_> {
    /// The class of the box `lo + [0, size]³` at `depth` whose numerator is `t`.
    fn classify(&mut self, t: Tensor, lo: DVec3, size: f64, depth: u32) -> CertificateClass {
        self.stats.boxes += 1;
        self.stats.depth = self.stats.depth.max(depth);
        let margin = self.margin;
        if t.corners().iter().any(|&c| c < -margin) {
            if let Some(found) = self.witnesses.as_deref_mut() {
                for (c, &v) in t.corners().iter().enumerate() {
                    if v < -margin {
                        let corner = DVec3::new(
                            (c & 1) as f64,
                            ((c >> 1) & 1) as f64,
                            ((c >> 2) & 1) as f64,
                        );
                        found.push((v, lo + size * corner));
                    }
                }
            }
            return CertificateClass::ProvenInverted;
        }
        if t.min_coeff() > margin {
            return CertificateClass::CertifiedPositive;
        }
        if depth >= self.max_depth {
            if let Some(found) = self.witnesses.as_deref_mut() {
                // The Greville point of the smallest coefficient.
                let [p0, p1, p2] = t.degrees;
                let (idx, &best) = t
                    .coeffs
                    .iter()
                    .enumerate()
                    .fold((0, &f64::INFINITY), |m, c| if *c.1 < *m.1 { c } else { m });
                let (i, j, k) = (
                    idx % (p0 + 1),
                    (idx / (p0 + 1)) % (p1 + 1),
                    idx / ((p0 + 1) * (p1 + 1)),
                );
                let greville = DVec3::new(
                    i as f64 / p0 as f64,
                    j as f64 / p1 as f64,
                    k as f64 / p2 as f64,
                );
                found.push((best, lo + size * greville));
            }
            return CertificateClass::NotCertified;
        }
        let half = 0.5 * size;
        let mut result = CertificateClass::CertifiedPositive;
        let (x0, x1) = t.subdivide(0);
        for (a, half_x) in [x0, x1].into_iter().enumerate() {
            let (y0, y1) = half_x.subdivide(1);
            for (b, half_y) in [y0, y1].into_iter().enumerate() {
                let (z0, z1) = half_y.subdivide(2);
                for (c, child) in [z0, z1].into_iter().enumerate() {
                    let child_lo = lo + half * DVec3::new(a as f64, b as f64, c as f64);
                    match self.classify(child, child_lo, half, depth + 1) {
                        CertificateClass::ProvenInverted => {
                            if self.witnesses.is_none() {
                                return CertificateClass::ProvenInverted;
                            }
                            result = CertificateClass::ProvenInverted;
                        }
                        CertificateClass::NotCertified => {
                            if result != CertificateClass::ProvenInverted {
                                result = CertificateClass::NotCertified;
                            }
                        }
                        CertificateClass::CertifiedPositive => {}
                    }
                }
            }
        }
        result
    }
}

/// Where the certificate of `element` (cancelled zero faces as in [`classify`]) at
/// `max_depth` fails to prove det J > 0: up to `max` points of [0,1]³, lowest first, at
/// least [`WITNESS_SPACING`] apart (per coordinate, [`spaced_push`]). A box with a corner
/// below the margin gives that corner (a value of det J·W⁴ there: the element is inverted
/// at it); an inconclusive box at the deepest level gives the Greville point of its
/// smallest coefficient (where the polynomial is lowest, to the control polygon's
/// accuracy). Every point is clamped to [`WITNESS_INSET`, 1 − `WITNESS_INSET`] so a sample
/// there stays off zero-weight faces. Empty when the element is certified positive.
pub fn witnesses(element: &RationalBezier, max_depth: u32, max: usize) -> Vec<DVec3> {
    let mut found: Vec<(f64, DVec3)> = Vec::new();
    certify_boxes(
        det_numerator(&cancelled_or_as_is(element)),
        max_depth,
        Some(&mut found),
    );
    found.sort_by(|a, b| {
        (a.0.total_cmp(&b.0))
            .then(a.1.x.total_cmp(&b.1.x))
            .then(a.1.y.total_cmp(&b.1.y))
            .then(a.1.z.total_cmp(&b.1.z))
    });
    let mut out: Vec<DVec3> = Vec::new();
    for (_, p) in found {
        let p = p.clamp(
            DVec3::splat(WITNESS_INSET),
            DVec3::splat(1.0 - WITNESS_INSET),
        );
        spaced_push(&mut out, p, max);
    }
    out
}

/// Appends `p` to `points` if they hold fewer than `max` and none is within
/// [`WITNESS_SPACING`] of it (per coordinate); returns whether it did.
pub fn spaced_push(points: &mut Vec<DVec3>, p: DVec3, max: usize) -> bool {
    let apart = points
        .iter()
        .all(|q| (*q - p).abs().max_element() >= WITNESS_SPACING);
    let pushed = points.len() < max && apart;
    if pushed {
        points.push(p);
    }
    pushed
}

/// Smallest per-coordinate distance between two witness points of one element.
pub const WITNESS_SPACING: f64 = 0.05;

/// Distance of a witness point from the element's faces (the optimiser's near-corner
/// samples sit at the same inset).
pub const WITNESS_INSET: f64 = 0.002;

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

    #[test]
    fn volume_of_an_affine_box_and_of_a_curved_element() {
        // x = (2ξ, 3η, 0.5ζ) + shear: volume 3 exactly.
        let affine = lattice(|a, b, c| DVec3::new(2.0 * a + 0.3 * b, 3.0 * b, 0.5 * c + 0.1 * a));
        assert!((volume(&affine) - 3.0).abs() < 1e-14, "{}", volume(&affine));
        // x = (ξ, η, ζ(1 + ξη)) has det J = 1 + ξη, degree 1 per direction: volume 1.25.
        let curved = lattice(|a, b, c| DVec3::new(a, b, c * (1.0 + a * b)));
        assert!(
            (volume(&curved) - 1.25).abs() < 1e-14,
            "{}",
            volume(&curved)
        );
        // Mirrored: negative.
        let mirrored = lattice(|a, b, c| DVec3::new(-a, b, c));
        assert!((volume(&mirrored) + 1.0).abs() < 1e-14);
    }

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

    /// The straightforward Laplace expansion over 2×2 minors with [`Tensor::product`].
    fn det_numerator_reference(h: &[Tensor; 4]) -> Tensor {
        let d: [[Tensor; 4]; 3] =
            std::array::from_fn(|dir| std::array::from_fn(|r| h[r].derivative(dir)));
        let minor = |a: &[Tensor; 4], b: &[Tensor; 4], r: usize, s: usize| {
            let mut m = a[r].product(&b[s]);
            m.add_scaled(&a[s].product(&b[r]), -1.0);
            m
        };
        let pairs = [
            ([0, 1], [2, 3], 1.0),
            ([0, 2], [1, 3], -1.0),
            ([0, 3], [1, 2], 1.0),
            ([1, 2], [0, 3], 1.0),
            ([1, 3], [0, 2], -1.0),
            ([2, 3], [0, 1], 1.0),
        ];
        let mut out = Tensor::zeros([
            4 * h[0].degrees[0] - 1,
            4 * h[0].degrees[1] - 1,
            4 * h[0].degrees[2] - 1,
        ]);
        for ([r, s], [u, v], sign) in pairs {
            let term = minor(h, &d[0], r, s).product(&minor(&d[1], &d[2], u, v));
            out.add_scaled(&term, sign);
        }
        out
    }

    #[test]
    fn fast_numerator_equals_the_reference_expansion() {
        let mut seed = 1u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for degrees in [[3, 3, 3], [3, 3, 2], [2, 3, 2], [1, 2, 3]] {
            let n = crate::math::bernstein::tensor_len(degrees);
            let h: [Tensor; 4] = std::array::from_fn(|r| {
                Tensor::new(
                    degrees,
                    (0..n)
                        .map(|_| next() + if r == 0 { 2.0 } else { 0.0 })
                        .collect(),
                )
            });
            let fast = det_numerator_of(&h);
            let reference = det_numerator_reference(&h);
            assert_eq!(fast.degrees, reference.degrees);
            let scale = reference.coeffs.iter().fold(0.0f64, |m, c| m.max(c.abs()));
            for (a, b) in fast.coeffs.iter().zip(&reference.coeffs) {
                assert!((a - b).abs() <= 1e-13 * scale, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn unit_cube_has_scaled_jacobian_one_and_is_certified() {
        let e = lattice(DVec3::new);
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
    fn a_degenerate_corner_is_not_a_proof_of_inversion() {
        // x = s₀·(something), collapsing the face s₀ = 0 to an edge: det J = 0 there exactly.
        let e = lattice(|x, y, z| DVec3::new(x, x * y, z));
        let c = certify(&e, 2);
        assert_eq!(c.class, CertificateClass::NotCertified);
    }

    #[test]
    fn mirrored_cube_is_proven_inverted() {
        let e = lattice(|x, y, z| DVec3::new(-x, y, z));
        for j in gauss_scaled_jacobians(&e) {
            assert!((j + 1.0).abs() < 1e-14);
        }
        assert_eq!(certify(&e, 2).class, CertificateClass::ProvenInverted);
    }

    #[test]
    fn witnesses_are_where_the_certificate_fails() {
        assert!(witnesses(&lattice(DVec3::new), 2, 8).is_empty());
        // Mirrored: inverted everywhere; the 8 corners (inset) come first, spaced apart.
        let mirrored = lattice(|x, y, z| DVec3::new(-x, y, z));
        let w = witnesses(&mirrored, 2, 8);
        assert_eq!(w.len(), 8);
        for p in &w {
            assert!(p.min_element() >= WITNESS_INSET && p.max_element() <= 1.0 - WITNESS_INSET);
            assert!(scaled_jacobian(mirrored.eval_with_jacobian(*p).1) < 0.0);
        }
        // Folded near the face s₀ = 0 only (x control points 0, −0.05, 0.6, 1: ∂x/∂s₀ < 0
        // for s₀ below ≈ 0.04): the points are there.
        let folded = lattice(|x, y, z| {
            let xs = [0.0, -0.05, 0.6, 1.0];
            DVec3::new(xs[(3.0 * x).round() as usize], y, z)
        });
        let w = witnesses(&folded, 2, 4);
        assert!(!w.is_empty() && w.len() <= 4);
        for p in &w {
            assert!(p.x < 0.1, "{p}");
        }
    }
}
