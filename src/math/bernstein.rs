//! Bernstein polynomials: 1-D and tensor-product (3-D) coefficient arithmetic.
//!
//! Everything works on coefficient vectors in the Bernstein basis of [0,1]
//! (B^n_k(s) = C(n,k) s^k (1−s)^(n−k)): evaluation (de Casteljau), derivatives (n·Δ), products
//! with the binomial formula, degree elevation, subdivision at ½, and the exact cancellation of a
//! boundary factor (1−s) or s that the zero-weight boundary convention of the T-spline requires
//! (docs/tspline-theory.md §2.4, docs/formats.md §1).
//!
//! A tensor polynomial of degrees (p0,p1,p2) stores (p0+1)(p1+1)(p2+1) coefficients with the
//! first index fastest: `i + (p0+1)·(j + (p1+1)·k)`, the order of seed Eq. (9).

/// Largest degree for which [`binomial`] uses its table (the det-J numerator has degree 11).
pub const MAX_TABLE_DEGREE: usize = 16;

/// Binomial coefficient C(n,k) as f64 (exact for n ≤ 60); 0 when k > n.
pub fn binomial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    let k = k.min(n - k);
    let mut c = 1.0f64;
    for i in 0..k {
        c = c * (n - i) as f64 / (i + 1) as f64;
    }
    c.round()
}

/// Values of all degree-n Bernstein polynomials at s, written to `out[0..=n]`.
///
/// ```
/// let mut b = [0.0; 4];
/// tsolid::math::bernstein::basis(3, 0.5, &mut b);
/// assert_eq!(b, [0.125, 0.375, 0.375, 0.125]);
/// ```
pub fn basis(n: usize, s: f64, out: &mut [f64]) {
    assert!(out.len() > n, "invariant: output holds n+1 values");
    out[0] = 1.0;
    let t = 1.0 - s;
    for d in 1..=n {
        let mut saved = 0.0;
        for v in out.iter_mut().take(d) {
            let tmp = *v;
            *v = saved + t * tmp;
            saved = s * tmp;
        }
        out[d] = saved;
    }
}

/// Values and first derivatives of the four cubic Bernstein polynomials at s.
pub fn cubic_with_derivative(s: f64) -> ([f64; 4], [f64; 4]) {
    let t = 1.0 - s;
    let v = [t * t * t, 3.0 * s * t * t, 3.0 * s * s * t, s * s * s];
    let d = [
        -3.0 * t * t,
        3.0 * t * t - 6.0 * s * t,
        6.0 * s * t - 3.0 * s * s,
        3.0 * s * s,
    ];
    (v, d)
}

/// Values and first derivatives of all degree-n Bernstein polynomials at s
/// (`n ≤ MAX_TABLE_DEGREE`).
pub fn basis_with_derivative(n: usize, s: f64, value: &mut [f64], derivative: &mut [f64]) {
    assert!(
        n <= MAX_TABLE_DEGREE,
        "invariant: degree {n} ≤ {MAX_TABLE_DEGREE}"
    );
    basis(n, s, value);
    if n == 0 {
        derivative[0] = 0.0;
        return;
    }
    let mut lower = [0.0; MAX_TABLE_DEGREE + 1];
    basis(n - 1, s, &mut lower);
    let nf = n as f64;
    for k in 0..=n {
        let left = if k > 0 { lower[k - 1] } else { 0.0 };
        let right = if k < n { lower[k] } else { 0.0 };
        derivative[k] = nf * (left - right);
    }
}

/// Value at s of the 1-D Bernstein polynomial with coefficients `c` (de Casteljau).
pub fn eval(c: &[f64], s: f64) -> f64 {
    let mut work: Vec<f64> = c.to_vec();
    let n = work.len();
    for r in 1..n {
        for k in 0..n - r {
            work[k] = (1.0 - s) * work[k] + s * work[k + 1];
        }
    }
    work.first().copied().unwrap_or(0.0)
}

/// Coefficients (degree n−1) of the derivative of a degree-n polynomial: n·(c_{k+1} − c_k).
pub fn derivative(c: &[f64]) -> Vec<f64> {
    let n = c.len().saturating_sub(1) as f64;
    c.windows(2).map(|w| n * (w[1] - w[0])).collect()
}

/// Coefficients of the product of two 1-D polynomials (degrees m, n → m+n):
/// c_k = Σ_{i+j=k} C(m,i) C(n,j) / C(m+n,k) · a_i b_j.
///
/// ```
/// use tsolid::math::bernstein::{eval, product};
/// // (1−s)·s = ½·B²₁(s)
/// assert_eq!(product(&[1.0, 0.0], &[0.0, 1.0]), vec![0.0, 0.5, 0.0]);
/// let (a, b) = ([1.0, -2.0, 3.0], [0.5, 4.0]);
/// assert!((eval(&product(&a, &b), 0.3) - eval(&a, 0.3) * eval(&b, 0.3)).abs() < 1e-15);
/// ```
pub fn product(a: &[f64], b: &[f64]) -> Vec<f64> {
    let (m, n) = (a.len() - 1, b.len() - 1);
    let mut c = vec![0.0; m + n + 1];
    for (i, &ai) in a.iter().enumerate() {
        for (j, &bj) in b.iter().enumerate() {
            c[i + j] += binomial(m, i) * binomial(n, j) * ai * bj;
        }
    }
    for (k, ck) in c.iter_mut().enumerate() {
        *ck /= binomial(m + n, k);
    }
    c
}

/// Degree elevation by r: the same polynomial with degree n+r coefficients.
pub fn elevate(c: &[f64], r: usize) -> Vec<f64> {
    // Elevation = product with the constant 1 of degree r.
    product(c, &vec![1.0; r + 1])
}

/// De Casteljau subdivision at ½: the coefficients of the polynomial on [0,½] and on [½,1],
/// each reparametrised to [0,1].
pub fn subdivide(c: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = c.len();
    let mut work = c.to_vec();
    let mut left = vec![0.0; n];
    let mut right = vec![0.0; n];
    for r in 0..n {
        left[r] = work[0];
        right[n - 1 - r] = work[n - 1 - r];
        for k in 0..n - 1 - r {
            work[k] = 0.5 * (work[k] + work[k + 1]);
        }
    }
    (left, right)
}

/// Which end of [0,1] a boundary factor vanishes at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum End {
    /// s = 0: the factor is s.
    Low,
    /// s = 1: the factor is (1−s).
    High,
}

/// Divides a degree-n polynomial that vanishes at the given end by its linear factor
/// (docs/tspline-theory.md §2.4): at `End::High`, p = (1−s)·q with q_k = n p_k/(n−k), k < n;
/// at `End::Low`, p = s·q with q_{k−1} = n p_k/k, k ≥ 1. The coefficient at that end is ignored
/// (the caller asserts it is zero).
pub fn cancel_factor(c: &[f64], end: End) -> Vec<f64> {
    let n = c.len() - 1;
    let nf = n as f64;
    match end {
        End::High => (0..n).map(|k| nf * c[k] / (n - k) as f64).collect(),
        End::Low => (1..=n).map(|k| nf * c[k] / k as f64).collect(),
    }
}

/// A tensor-product Bernstein polynomial on [0,1]^3 (one scalar coefficient per lattice index,
/// first index fastest).
#[derive(Debug, Clone, PartialEq)]
pub struct Tensor {
    /// Degrees (p0, p1, p2).
    pub degrees: [usize; 3],
    /// (p0+1)(p1+1)(p2+1) coefficients, `i + (p0+1)·(j + (p1+1)·k)`.
    pub coeffs: Vec<f64>,
}

/// Number of coefficients of a tensor polynomial of the given degrees.
pub fn tensor_len(degrees: [usize; 3]) -> usize {
    (degrees[0] + 1) * (degrees[1] + 1) * (degrees[2] + 1)
}

impl Tensor {
    /// A tensor polynomial from its coefficients. Panics (invariant) if the length is wrong.
    pub fn new(degrees: [usize; 3], coeffs: Vec<f64>) -> Self {
        assert_eq!(
            coeffs.len(),
            tensor_len(degrees),
            "invariant: coefficient count matches degrees"
        );
        Tensor { degrees, coeffs }
    }

    /// The zero polynomial of the given degrees.
    pub fn zeros(degrees: [usize; 3]) -> Self {
        Tensor {
            degrees,
            coeffs: vec![0.0; tensor_len(degrees)],
        }
    }

    /// Strides of the three directions in `coeffs`.
    pub fn strides(&self) -> [usize; 3] {
        let n0 = self.degrees[0] + 1;
        [1, n0, n0 * (self.degrees[1] + 1)]
    }

    /// Flat index of lattice index (i,j,k).
    pub fn index(&self, ijk: [usize; 3]) -> usize {
        let s = self.strides();
        ijk[0] * s[0] + ijk[1] * s[1] + ijk[2] * s[2]
    }

    /// Value at s ∈ [0,1]^3 (every degree ≤ [`MAX_TABLE_DEGREE`]).
    pub fn eval(&self, s: [f64; 3]) -> f64 {
        let [p0, p1, p2] = self.degrees;
        assert!(
            self.degrees.iter().all(|&p| p <= MAX_TABLE_DEGREE),
            "invariant: degrees {:?} ≤ {MAX_TABLE_DEGREE}",
            self.degrees
        );
        let mut b0 = [0.0; MAX_TABLE_DEGREE + 1];
        let mut b1 = [0.0; MAX_TABLE_DEGREE + 1];
        let mut b2 = [0.0; MAX_TABLE_DEGREE + 1];
        basis(p0, s[0], &mut b0);
        basis(p1, s[1], &mut b1);
        basis(p2, s[2], &mut b2);
        let mut sum = 0.0;
        let mut idx = 0;
        for &bk in &b2[..=p2] {
            for &bj in &b1[..=p1] {
                let mut row = 0.0;
                for &bi in &b0[..=p0] {
                    row += bi * self.coeffs[idx];
                    idx += 1;
                }
                sum += bk * bj * row;
            }
        }
        sum
    }

    /// Applies a 1-D linear map `f` to every coefficient line along direction `dir`; `f` maps
    /// p+1 coefficients to `new_len` coefficients.
    pub fn map_lines(&self, dir: usize, new_len: usize, f: impl Fn(&[f64]) -> Vec<f64>) -> Tensor {
        let mut degrees = self.degrees;
        degrees[dir] = new_len - 1;
        let mut out = Tensor::zeros(degrees);
        let n = self.degrees.map(|p| p + 1);
        let (so, sn) = (self.strides(), out.strides());
        let others: [usize; 2] = match dir {
            0 => [1, 2],
            1 => [0, 2],
            _ => [0, 1],
        };
        let mut line = vec![0.0; n[dir]];
        for a in 0..n[others[0]] {
            for b in 0..n[others[1]] {
                let base_o = a * so[others[0]] + b * so[others[1]];
                let base_n = a * sn[others[0]] + b * sn[others[1]];
                for (t, v) in line.iter_mut().enumerate() {
                    *v = self.coeffs[base_o + t * so[dir]];
                }
                let mapped = f(&line);
                for (t, v) in mapped.iter().enumerate() {
                    out.coeffs[base_n + t * sn[dir]] = *v;
                }
            }
        }
        out
    }

    /// Partial derivative along `dir` (degree drops by one in that direction).
    pub fn derivative(&self, dir: usize) -> Tensor {
        assert!(self.degrees[dir] > 0, "invariant: derivative of degree ≥ 1");
        self.map_lines(dir, self.degrees[dir], derivative)
    }

    /// Degree elevation by `r` along `dir`.
    pub fn elevate(&self, dir: usize, r: usize) -> Tensor {
        self.map_lines(dir, self.degrees[dir] + r + 1, |c| elevate(c, r))
    }

    /// De Casteljau subdivision at ½ along `dir`: (lower half, upper half).
    pub fn subdivide(&self, dir: usize) -> (Tensor, Tensor) {
        let len = self.degrees[dir] + 1;
        let lo = self.map_lines(dir, len, |c| subdivide(c).0);
        let hi = self.map_lines(dir, len, |c| subdivide(c).1);
        (lo, hi)
    }

    /// Exact division by the boundary factor (1−s) or s along `dir` (see [`cancel_factor`]).
    pub fn cancel_factor(&self, dir: usize, end: End) -> Tensor {
        assert!(
            self.degrees[dir] > 0,
            "invariant: cancel a factor of degree ≥ 1"
        );
        self.map_lines(dir, self.degrees[dir], |c| cancel_factor(c, end))
    }

    /// Largest |coefficient| on the face `dir = 0` (`End::Low`) or `dir = p` (`End::High`).
    pub fn face_max_abs(&self, dir: usize, end: End) -> f64 {
        let n = self.degrees.map(|p| p + 1);
        let fixed = match end {
            End::Low => 0,
            End::High => self.degrees[dir],
        };
        let mut m = 0.0f64;
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let ijk = [i, j, k];
                    if ijk[dir] == fixed {
                        m = m.max(self.coeffs[self.index(ijk)].abs());
                    }
                }
            }
        }
        m
    }

    /// Product of two tensor polynomials (degrees add per direction), by the binomial formula
    /// applied per direction: scale to the unnormalised power-of-(s,1−s) basis, convolve, and
    /// rescale.
    pub fn product(&self, other: &Tensor) -> Tensor {
        let da = self.degrees;
        let db = other.degrees;
        let dc = [da[0] + db[0], da[1] + db[1], da[2] + db[2]];
        let sa = scaled(self);
        let sb = scaled(other);
        let mut out = Tensor::zeros(dc);
        let (na, nb) = (da.map(|p| p + 1), db.map(|p| p + 1));
        let nc = dc.map(|p| p + 1);
        for ka in 0..na[2] {
            for ja in 0..na[1] {
                for ia in 0..na[0] {
                    let a = sa[ia + na[0] * (ja + na[1] * ka)];
                    if a == 0.0 {
                        continue;
                    }
                    for kb in 0..nb[2] {
                        for jb in 0..nb[1] {
                            let row_b = nb[0] * (jb + nb[1] * kb);
                            let row_c = ia + nc[0] * ((ja + jb) + nc[1] * (ka + kb));
                            let line_b = &sb[row_b..row_b + nb[0]];
                            let line_c = &mut out.coeffs[row_c..row_c + nb[0]];
                            for (c, &b) in line_c.iter_mut().zip(line_b) {
                                *c += a * b;
                            }
                        }
                    }
                }
            }
        }
        unscale(&mut out);
        out
    }

    /// Adds `other` (same degrees) times `factor` to `self`.
    pub fn add_scaled(&mut self, other: &Tensor, factor: f64) {
        assert_eq!(self.degrees, other.degrees, "invariant: same degrees");
        for (a, b) in self.coeffs.iter_mut().zip(&other.coeffs) {
            *a += factor * b;
        }
    }

    /// Smallest coefficient.
    pub fn min_coeff(&self) -> f64 {
        self.coeffs.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// The eight corner coefficients (= values at the corners of [0,1]^3).
    pub fn corners(&self) -> [f64; 8] {
        let [p0, p1, p2] = self.degrees;
        let mut out = [0.0; 8];
        for (c, v) in out.iter_mut().enumerate() {
            let ijk = [
                if c & 1 != 0 { p0 } else { 0 },
                if c & 2 != 0 { p1 } else { 0 },
                if c & 4 != 0 { p2 } else { 0 },
            ];
            *v = self.coeffs[self.index(ijk)];
        }
        out
    }
}

fn scaled(t: &Tensor) -> Vec<f64> {
    let [p0, p1, p2] = t.degrees;
    let mut out = t.coeffs.clone();
    let mut idx = 0;
    for k in 0..=p2 {
        let bk = binomial(p2, k);
        for j in 0..=p1 {
            let bjk = bk * binomial(p1, j);
            for i in 0..=p0 {
                out[idx] *= bjk * binomial(p0, i);
                idx += 1;
            }
        }
    }
    out
}

fn unscale(t: &mut Tensor) {
    let [p0, p1, p2] = t.degrees;
    let mut idx = 0;
    for k in 0..=p2 {
        let bk = binomial(p2, k);
        for j in 0..=p1 {
            let bjk = bk * binomial(p1, j);
            for i in 0..=p0 {
                t.coeffs[idx] /= bjk * binomial(p0, i);
                idx += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn coeffs(max_len: usize) -> impl Strategy<Value = Vec<f64>> {
        prop::collection::vec(-2.0f64..2.0, 1..=max_len)
    }

    #[test]
    fn binomials_are_exact() {
        assert_eq!(binomial(11, 5), 462.0);
        assert_eq!(binomial(3, 4), 0.0);
        assert_eq!(binomial(0, 0), 1.0);
    }

    #[test]
    fn cubic_basis_derivative_matches_general_one() {
        let (v, d) = cubic_with_derivative(0.3);
        let mut v2 = [0.0; 4];
        let mut d2 = [0.0; 4];
        basis_with_derivative(3, 0.3, &mut v2, &mut d2);
        for k in 0..4 {
            assert!((v[k] - v2[k]).abs() < 1e-15 && (d[k] - d2[k]).abs() < 1e-14);
        }
        assert!((v.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn product_evaluates_to_product(a in coeffs(6), b in coeffs(6), s in 0.0f64..1.0) {
            let c = product(&a, &b);
            prop_assert_eq!(c.len(), a.len() + b.len() - 1);
            prop_assert!((eval(&c, s) - eval(&a, s) * eval(&b, s)).abs() < 1e-12);
        }

        #[test]
        fn elevation_keeps_the_polynomial(a in coeffs(6), r in 0usize..6, s in 0.0f64..1.0) {
            let e = elevate(&a, r);
            prop_assert_eq!(e.len(), a.len() + r);
            prop_assert!((eval(&e, s) - eval(&a, s)).abs() < 1e-12);
        }

        #[test]
        fn subdivision_halves_reproduce(a in coeffs(12), s in 0.0f64..1.0) {
            let (lo, hi) = subdivide(&a);
            prop_assert!((eval(&lo, s) - eval(&a, 0.5 * s)).abs() < 1e-12);
            prop_assert!((eval(&hi, s) - eval(&a, 0.5 + 0.5 * s)).abs() < 1e-12);
        }

        #[test]
        fn derivative_matches_finite_difference(a in coeffs(8), s in 0.1f64..0.9) {
            let d = derivative(&a);
            let h = 1e-6;
            let fd = (eval(&a, s + h) - eval(&a, s - h)) / (2.0 * h);
            let dv = if d.is_empty() { 0.0 } else { eval(&d, s) };
            prop_assert!((dv - fd).abs() < 1e-7);
        }

        #[test]
        fn cancelled_factor_reproduces(q in prop::collection::vec(0.1f64..2.0, 3), s in 0.0f64..1.0) {
            // p = (1−s)·q and p = s·q built by products, then cancelled back.
            for (end, factor) in [(End::High, [1.0, 0.0]), (End::Low, [0.0, 1.0])] {
                let p = product(&q, &factor);
                let back = cancel_factor(&p, end);
                for (x, y) in back.iter().zip(&q) {
                    prop_assert!((x - y).abs() < 1e-14);
                }
                let lin = if end == End::High { 1.0 - s } else { s };
                prop_assert!((eval(&p, s) - lin * eval(&back, s)).abs() < 1e-14);
            }
        }

        #[test]
        fn tensor_product_evaluates_to_product(
            a in prop::collection::vec(-1.0f64..1.0, 18),
            b in prop::collection::vec(-1.0f64..1.0, 12),
            s in prop::array::uniform3(0.0f64..1.0),
        ) {
            let ta = Tensor::new([2, 2, 1], a);
            let tb = Tensor::new([1, 2, 1], b);
            let tc = ta.product(&tb);
            prop_assert_eq!(tc.degrees, [3, 4, 2]);
            prop_assert!((tc.eval(s) - ta.eval(s) * tb.eval(s)).abs() < 1e-12);
            let (lo, hi) = tc.subdivide(1);
            prop_assert!((lo.eval(s) - tc.eval([s[0], 0.5 * s[1], s[2]])).abs() < 1e-12);
            prop_assert!((hi.eval(s) - tc.eval([s[0], 0.5 + 0.5 * s[1], s[2]])).abs() < 1e-12);
            let el = tc.elevate(2, 3);
            prop_assert!((el.eval(s) - tc.eval(s)).abs() < 1e-12);
        }
    }
}
