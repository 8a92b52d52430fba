//! A rational Bézier hexahedron, built from an extraction operator (seed Eq. 7–11).
//!
//! The element is stored in homogeneous form: Bézier weights w^b_j and weighted points
//! w^b_j·P^b_j. Under the zero-weight boundary convention (docs/tspline-theory.md §2.4) some w^b_j
//! are exactly 0, where the Cartesian point P^b_j is undefined; the homogeneous form stays
//! exact, and [`RationalBezier::cancel_zero_faces`] removes the common boundary factor.

use glam::{DMat3, DVec3};

use crate::math::bernstein::{self, End, Tensor};
use crate::math::bspline;

/// Number of Bernstein functions of a tricubic element (columns of M^e).
pub const N_TRICUBIC: usize = 64;

/// Why a Bézier element could not be built or reduced.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BezierError {
    /// The extraction operator is not a whole number of 64-column rows.
    #[error("extraction operator has {len} entries, not a multiple of 64")]
    RowLength {
        /// Number of entries.
        len: usize,
    },
    /// Rows, function weights and control points differ in number.
    #[error("{rows} extraction rows but {weights} weights and {control_points} control points")]
    CountMismatch {
        /// Rows of M.
        rows: usize,
        /// Function weights.
        weights: usize,
        /// Control points.
        control_points: usize,
    },
    /// A function weight is not positive and finite.
    #[error("weight {weight} of function {function} is not positive and finite")]
    BadWeight {
        /// Row of the function.
        function: usize,
        /// Its weight.
        weight: f64,
    },
    /// A coefficient, point or weight is not finite.
    #[error("non-finite value in row {row}")]
    NonFinite {
        /// Offending row (or lattice index for point input).
        row: usize,
    },
    /// Lattice data of the wrong length for the degrees.
    #[error("{found} values for degrees {degrees:?}, expected {expected}")]
    LatticeLength {
        /// Degrees.
        degrees: [usize; 3],
        /// Expected count.
        expected: usize,
        /// Given count.
        found: usize,
    },
    /// After cancelling zero boundary faces a Bézier weight is still not positive.
    #[error("Bézier weight {weight} at lattice index {index} is not positive after boundary cancellation")]
    NonPositiveWeight {
        /// Lattice index (first index fastest).
        index: usize,
        /// The weight.
        weight: f64,
    },
}

/// Relative size below which a face of Bézier weights counts as zero (exact 0 under §2.4).
pub const ZERO_FACE_TOLERANCE: f64 = 1e-13;

/// Faces whose common linear factor was cancelled: `[dir][0]` is the face s_dir = 0,
/// `[dir][1]` the face s_dir = 1.
pub type CancelledFaces = [[bool; 2]; 3];

/// A rational Bézier volume of degrees (p0,p1,p2) on [0,1]^3, in homogeneous form.
#[derive(Debug, Clone, PartialEq)]
pub struct RationalBezier {
    /// Degrees per direction (3,3,3 from extraction; lower after boundary cancellation).
    pub degrees: [usize; 3],
    /// Bézier weights w^b_j, lattice order (first index fastest).
    pub weights: Vec<f64>,
    /// Weighted Bézier points w^b_j·P^b_j = Σ_i w_i M[i,j] C_i.
    pub weighted_points: Vec<DVec3>,
}

/// The 64 entries of one row of M^b from three 1-D rows: M[i + 4j + 16k] = dξ[i]·dη[j]·dζ[k]
/// (docs/tspline-theory.md §5.4, seed Eq. 9 order).
pub fn tensor_row(xi: &[f64; 4], eta: &[f64; 4], zeta: &[f64; 4]) -> [f64; N_TRICUBIC] {
    let mut row = [0.0; N_TRICUBIC];
    for (k, &c) in zeta.iter().enumerate() {
        for (j, &b) in eta.iter().enumerate() {
            for (i, &a) in xi.iter().enumerate() {
                row[i + 4 * j + 16 * k] = a * b * c;
            }
        }
    }
    row
}

/// Whether the open support of a function with local knot vectors `knots` (ξ, η, ζ) meets the
/// open box (lo, hi): the row-selection rule of docs/tspline-theory.md §5.4.
pub fn support_meets_box(knots: &[[f64; 5]; 3], lo: DVec3, hi: DVec3) -> bool {
    (0..3).all(|d| knots[d][0] < hi[d] && lo[d] < knots[d][4])
}

/// The row of M^b of one function on the Bézier box [lo, hi] (which no knot plane of the
/// function crosses): the Kronecker product of its three 1-D extraction rows
/// ([`bspline::extraction_row`]), ξ fastest.
pub fn function_row(
    knots: &[[f64; 5]; 3],
    lo: DVec3,
    hi: DVec3,
) -> Result<[f64; N_TRICUBIC], bspline::BsplineError> {
    let rows = [
        bspline::extraction_row(&knots[0], lo.x, hi.x)?,
        bspline::extraction_row(&knots[1], lo.y, hi.y)?,
        bspline::extraction_row(&knots[2], lo.z, hi.z)?,
    ];
    Ok(tensor_row(&rows[0], &rows[1], &rows[2]))
}

/// The extracted (polynomial) basis B_t = M·B_b at s ∈ [0,1]^3: one value per row of `m`.
pub fn extracted_basis(m: &[f64], s: DVec3) -> Vec<f64> {
    let b = tricubic_basis(s);
    m.chunks_exact(N_TRICUBIC)
        .map(|row| row.iter().zip(&b).map(|(x, y)| x * y).sum())
        .collect()
}

/// The 64 tricubic Bernstein values at s, lattice order.
pub fn tricubic_basis(s: DVec3) -> [f64; N_TRICUBIC] {
    let (b0, _) = bernstein::cubic_with_derivative(s.x);
    let (b1, _) = bernstein::cubic_with_derivative(s.y);
    let (b2, _) = bernstein::cubic_with_derivative(s.z);
    let mut out = [0.0; N_TRICUBIC];
    for k in 0..4 {
        for j in 0..4 {
            for i in 0..4 {
                out[i + 4 * j + 16 * k] = b0[i] * b1[j] * b2[k];
            }
        }
    }
    out
}

impl RationalBezier {
    /// The rational tricubic Bézier element of an extraction operator `m` (row-major,
    /// rows = active functions, 64 columns, ξ fastest) with function weights `weights` and
    /// control points `control_points` (one per row):
    /// w^b_j = Σ_i w_i M[i,j], w^b_j P^b_j = Σ_i w_i M[i,j] C_i.
    pub fn from_extraction(
        m: &[f64],
        weights: &[f64],
        control_points: &[DVec3],
    ) -> Result<RationalBezier, BezierError> {
        if m.len() % N_TRICUBIC != 0 {
            return Err(BezierError::RowLength { len: m.len() });
        }
        let rows = m.len() / N_TRICUBIC;
        if weights.len() != rows || control_points.len() != rows {
            return Err(BezierError::CountMismatch {
                rows,
                weights: weights.len(),
                control_points: control_points.len(),
            });
        }
        let mut wb = vec![0.0; N_TRICUBIC];
        let mut pb = vec![DVec3::ZERO; N_TRICUBIC];
        for (a, row) in m.chunks_exact(N_TRICUBIC).enumerate() {
            let w = weights[a];
            if !(w > 0.0 && w.is_finite()) {
                return Err(BezierError::BadWeight {
                    function: a,
                    weight: w,
                });
            }
            let c = control_points[a];
            if !c.is_finite() || row.iter().any(|x| !x.is_finite()) {
                return Err(BezierError::NonFinite { row: a });
            }
            for j in 0..N_TRICUBIC {
                let wm = w * row[j];
                wb[j] += wm;
                pb[j] += wm * c;
            }
        }
        Ok(RationalBezier {
            degrees: [3, 3, 3],
            weights: wb,
            weighted_points: pb,
        })
    }

    /// A rational Bézier element from Cartesian points and weights in lattice order.
    pub fn from_points(
        degrees: [usize; 3],
        points: &[DVec3],
        weights: &[f64],
    ) -> Result<RationalBezier, BezierError> {
        let expected = bernstein::tensor_len(degrees);
        for found in [points.len(), weights.len()] {
            if found != expected {
                return Err(BezierError::LatticeLength {
                    degrees,
                    expected,
                    found,
                });
            }
        }
        if let Some(row) =
            (0..expected).find(|&j| !points[j].is_finite() || !weights[j].is_finite())
        {
            return Err(BezierError::NonFinite { row });
        }
        Ok(RationalBezier {
            degrees,
            weights: weights.to_vec(),
            weighted_points: points.iter().zip(weights).map(|(p, w)| *p * *w).collect(),
        })
    }

    /// Cartesian Bézier points P^b_j; where w^b_j = 0 the point is undefined and returned as
    /// the zero vector (use [`RationalBezier::cancel_zero_faces`] first for output).
    pub fn points(&self) -> Vec<DVec3> {
        self.weighted_points
            .iter()
            .zip(&self.weights)
            .map(|(p, &w)| if w == 0.0 { DVec3::ZERO } else { *p / w })
            .collect()
    }

    /// The four homogeneous components (W, W·x, W·y, W·z) as tensor Bernstein polynomials.
    pub fn homogeneous(&self) -> [Tensor; 4] {
        [
            Tensor::new(self.degrees, self.weights.clone()),
            Tensor::new(
                self.degrees,
                self.weighted_points.iter().map(|p| p.x).collect(),
            ),
            Tensor::new(
                self.degrees,
                self.weighted_points.iter().map(|p| p.y).collect(),
            ),
            Tensor::new(
                self.degrees,
                self.weighted_points.iter().map(|p| p.z).collect(),
            ),
        ]
    }

    fn from_homogeneous(h: &[Tensor; 4]) -> RationalBezier {
        RationalBezier {
            degrees: h[0].degrees,
            weights: h[0].coeffs.clone(),
            weighted_points: (0..h[0].coeffs.len())
                .map(|j| DVec3::new(h[1].coeffs[j], h[2].coeffs[j], h[3].coeffs[j]))
                .collect(),
        }
    }

    /// Homogeneous value (W·x, W) and its three partial derivatives at s.
    fn eval_homogeneous(&self, s: DVec3) -> ([f64; 4], [[f64; 4]; 3]) {
        let [p0, p1, p2] = self.degrees;
        let mut v = [[0.0; bernstein::MAX_TABLE_DEGREE + 1]; 3];
        let mut d = [[0.0; bernstein::MAX_TABLE_DEGREE + 1]; 3];
        for (dir, &p) in self.degrees.iter().enumerate() {
            bernstein::basis_with_derivative(p, s[dir], &mut v[dir], &mut d[dir]);
        }
        let mut h = [0.0; 4];
        let mut dh = [[0.0; 4]; 3];
        let mut idx = 0;
        for k in 0..=p2 {
            for j in 0..=p1 {
                for i in 0..=p0 {
                    let q = self.weighted_points[idx];
                    let c = [q.x, q.y, q.z, self.weights[idx]];
                    let b = v[0][i] * v[1][j] * v[2][k];
                    let db = [
                        d[0][i] * v[1][j] * v[2][k],
                        v[0][i] * d[1][j] * v[2][k],
                        v[0][i] * v[1][j] * d[2][k],
                    ];
                    for t in 0..4 {
                        h[t] += b * c[t];
                        for dir in 0..3 {
                            dh[dir][t] += db[dir] * c[t];
                        }
                    }
                    idx += 1;
                }
            }
        }
        (h, dh)
    }

    /// Position x(s) at s ∈ [0,1]^3 (NaN where W(s) = 0, i.e. on a zero-weight face).
    pub fn eval(&self, s: DVec3) -> DVec3 {
        let (h, _) = self.eval_homogeneous(s);
        DVec3::new(h[0], h[1], h[2]) / h[3]
    }

    /// Weight function W(s).
    pub fn weight(&self, s: DVec3) -> f64 {
        Tensor::new(self.degrees, self.weights.clone()).eval(s.to_array())
    }

    /// Position and Jacobian matrix (columns ∂x/∂s_0, ∂x/∂s_1, ∂x/∂s_2) at s.
    pub fn eval_with_jacobian(&self, s: DVec3) -> (DVec3, DMat3) {
        let (h, dh) = self.eval_homogeneous(s);
        let w = h[3];
        let x = DVec3::new(h[0], h[1], h[2]) / w;
        let cols = dh.map(|d| (DVec3::new(d[0], d[1], d[2]) - x * d[3]) / w);
        (x, DMat3::from_cols(cols[0], cols[1], cols[2]))
    }

    /// The element with every boundary face on which all Bézier weights vanish (relative
    /// tolerance [`ZERO_FACE_TOLERANCE`]) divided by its linear factor in numerator and weight
    /// alike (docs/formats.md §1): the same rational map, one degree lower in that direction,
    /// finite on that face. Errors if a weight is still ≤ 0 afterwards.
    pub fn cancel_zero_faces(&self) -> Result<(RationalBezier, CancelledFaces), BezierError> {
        let (h, faces) = self.cancelled_homogeneous();
        let out = RationalBezier::from_homogeneous(&h);
        if let Some((index, &weight)) = out
            .weights
            .iter()
            .enumerate()
            .find(|(_, &w)| w.is_nan() || w <= 0.0)
        {
            return Err(BezierError::NonPositiveWeight { index, weight });
        }
        Ok((out, faces))
    }

    /// Homogeneous components after cancelling the faces on which all four components (W and
    /// W·x) vanish — a removable 0/0 (no positivity check). A face where W vanishes but W·x
    /// does not is a pole, not a removable factor, and is left alone.
    pub fn cancelled_homogeneous(&self) -> ([Tensor; 4], CancelledFaces) {
        let mut h = self.homogeneous();
        let mut faces = [[false; 2]; 3];
        for (dir, dir_faces) in faces.iter_mut().enumerate() {
            for (side, end) in [End::Low, End::High].into_iter().enumerate() {
                if h[0].degrees[dir] == 0 {
                    continue;
                }
                let removable = h.iter().enumerate().all(|(c, t)| {
                    let scale = t.coeffs.iter().fold(0.0f64, |m, w| m.max(w.abs()));
                    let face = t.face_max_abs(dir, end);
                    // The weight must be non-zero somewhere; a coordinate may vanish entirely.
                    if c == 0 {
                        scale > 0.0 && face <= ZERO_FACE_TOLERANCE * scale
                    } else {
                        face <= ZERO_FACE_TOLERANCE * scale
                    }
                });
                if removable {
                    h = h.map(|t| t.cancel_factor(dir, end));
                    dir_faces[side] = true;
                }
            }
        }
        (h, faces)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The identity map of the unit cube as a tricubic Bézier element.
    pub(crate) fn unit_cube() -> RationalBezier {
        let mut points = Vec::new();
        for k in 0..4 {
            for j in 0..4 {
                for i in 0..4 {
                    points.push(DVec3::new(i as f64, j as f64, k as f64) / 3.0);
                }
            }
        }
        RationalBezier::from_points([3, 3, 3], &points, &[1.0; 64]).expect("valid lattice")
    }

    #[test]
    fn function_rows_select_by_open_support() {
        let uniform = [0.0, 1.0, 2.0, 3.0, 4.0];
        let knots = [uniform; 3];
        let (lo, hi) = (DVec3::splat(1.0), DVec3::splat(2.0));
        assert!(support_meets_box(&knots, lo, hi));
        // A box that only touches the support's end is not covered.
        assert!(!support_meets_box(
            &knots,
            DVec3::new(4.0, 1.0, 1.0),
            DVec3::new(5.0, 2.0, 2.0)
        ));
        let row = function_row(&knots, lo, hi).expect("one span");
        // Σ_j M[j] = (Σ_k d_k)^3 = (11/6)^3 with d = (1/6, 1/3, 2/3, 2/3).
        let sum: f64 = row.iter().sum();
        assert!((sum - (11.0f64 / 6.0).powi(3)).abs() < 1e-13);
        assert!(function_row(&knots, DVec3::splat(0.5), DVec3::splat(1.5)).is_err());
    }

    #[test]
    fn a_pole_is_not_cancelled() {
        // W vanishes on the face s0 = 1 but W·x does not: not a removable factor.
        let mut e = unit_cube();
        for k in 0..4 {
            for j in 0..4 {
                e.weights[3 + 4 * j + 16 * k] = 0.0;
            }
        }
        let (_, faces) = e.cancelled_homogeneous();
        assert_eq!(faces, [[false; 2]; 3]);
        assert!(matches!(
            e.cancel_zero_faces(),
            Err(BezierError::NonPositiveWeight { weight, .. }) if weight == 0.0
        ));
    }

    #[test]
    fn unit_cube_is_the_identity() {
        let e = unit_cube();
        let s = DVec3::new(0.2, 0.7, 0.4);
        let (x, j) = e.eval_with_jacobian(s);
        assert!((x - s).length() < 1e-15);
        assert!((j - DMat3::IDENTITY).abs_diff_eq(DMat3::ZERO, 1e-14));
    }

    #[test]
    fn extraction_of_bernstein_rows_reproduces_points_and_weights() {
        // M = identity (each function is one Bernstein polynomial), weights 2.
        let mut m = vec![0.0; 64 * 64];
        for j in 0..64 {
            m[j * 64 + j] = 1.0;
        }
        let pts: Vec<DVec3> = (0..64).map(|j| DVec3::new(j as f64, 1.0, -1.0)).collect();
        let e = RationalBezier::from_extraction(&m, &[2.0; 64], &pts).expect("valid");
        assert_eq!(e.weights, vec![2.0; 64]);
        assert_eq!(e.points(), pts);
        assert_eq!(
            RationalBezier::from_extraction(&m[..100], &[1.0], &pts[..1]),
            Err(BezierError::RowLength { len: 100 })
        );
        assert_eq!(
            RationalBezier::from_extraction(&m[..64], &[0.0], &pts[..1]),
            Err(BezierError::BadWeight {
                function: 0,
                weight: 0.0
            })
        );
    }
}
