//! Cubic B-splines on local knot vectors and their Bézier extraction in 1-D.
//!
//! * [`eval`]: Cox–de Boor for one cubic B-spline on a 5-knot local knot vector (repeated knots
//!   and zero-length intervals allowed, 0/0 := 0), with its first two derivatives
//!   (docs/tspline-theory.md §4.2);
//! * [`extraction_row`]: the four Bernstein coefficients of one such function on an interval
//!   [a,b] inside one of its knot spans, by blossoming (de Boor's triangle with level-wise
//!   arguments on the extended knot vector, §5.2 (b));
//! * [`borden_operators`]: the extraction operators C^e of a whole open knot vector
//!   (Borden et al. 2011, §5.3), the test oracle for tensor grids.

/// Polynomial degree of the T-spline (tricubic).
pub const DEGREE: usize = 3;

/// Which half-open convention decides the span at a knot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Spans are [t_k, t_{k+1}) (right-continuous; the usual choice).
    Right,
    /// Spans are (t_k, t_{k+1}] (left limit; for the right end of a domain).
    Left,
}

/// Why a 1-D extraction could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BsplineError {
    /// Knots decrease somewhere, or the vector has zero total length, or a knot is not finite.
    #[error("knot vector is not non-decreasing with positive length: {knots:?}")]
    BadKnots {
        /// The knots.
        knots: Vec<f64>,
    },
    /// The interval is empty or reversed.
    #[error("empty interval [{a}, {b}]")]
    EmptyInterval {
        /// Start.
        a: f64,
        /// End.
        b: f64,
    },
    /// A knot lies strictly inside the interval: the function is not one polynomial there.
    #[error("knot {knot} lies strictly inside [{a}, {b}]")]
    KnotInside {
        /// The knot.
        knot: f64,
        /// Start.
        a: f64,
        /// End.
        b: f64,
    },
    /// The knot vector is not open (end multiplicity ≠ p+1) or too short for the degree.
    #[error("knot vector is not an open knot vector of degree {degree}: {knots:?}")]
    NotOpen {
        /// The degree.
        degree: usize,
        /// The knots.
        knots: Vec<f64>,
    },
}

fn check_knots(knots: &[f64]) -> Result<(), BsplineError> {
    let ok = knots.iter().all(|k| k.is_finite())
        && knots.windows(2).all(|w| w[0] <= w[1])
        && knots[knots.len() - 1] > knots[0];
    if ok {
        Ok(())
    } else {
        Err(BsplineError::BadKnots {
            knots: knots.to_vec(),
        })
    }
}

/// Value and first two derivatives `[N, N', N'']` of the cubic B-spline with local knot
/// vector `knots` at t (Cox–de Boor with 0/0 := 0). Outside [t0,t4] all three are 0; `side`
/// decides the span at a knot (and whether t = t4 / t = t0 counts as inside).
pub fn eval(knots: &[f64; 5], t: f64, side: Side) -> [f64; 3] {
    // Degree-0 indicators of the four intervals.
    let mut n = [0.0f64; 4];
    for (k, v) in n.iter_mut().enumerate() {
        let inside = match side {
            Side::Right => knots[k] <= t && t < knots[k + 1],
            Side::Left => knots[k] < t && t <= knots[k + 1],
        };
        if inside {
            *v = 1.0;
        }
    }
    // ratio with 0/0 := 0 (and x/0 := 0: a zero-length interval carries no function).
    let div = |a: f64, b: f64| if b == 0.0 { 0.0 } else { a / b };
    // levels[q] holds the 4−q functions of degree q on the sub-vectors knots[i..=i+q+1].
    let mut levels = [[0.0f64; 4]; 4];
    levels[0] = n;
    for q in 1..=3 {
        for i in 0..4 - q {
            let left = div(t - knots[i], knots[i + q] - knots[i]) * levels[q - 1][i];
            let right =
                div(knots[i + q + 1] - t, knots[i + q + 1] - knots[i + 1]) * levels[q - 1][i + 1];
            levels[q][i] = left + right;
        }
    }
    // Derivative of a degree-q function N_{i,q}: q (N_{i,q−1}/(t_{i+q}−t_i) − N_{i+1,q−1}/(…)).
    let d = |q: usize, i: usize, lower: &[f64; 4]| {
        let qf = q as f64;
        qf * (div(lower[i], knots[i + q] - knots[i])
            - div(lower[i + 1], knots[i + q + 1] - knots[i + 1]))
    };
    let first = d(3, 0, &levels[2]);
    // Second derivative: derivative of the degree-2 derivatives of the two degree-2 pieces.
    let d2_0 = d(2, 0, &levels[1]);
    let d2_1 = d(2, 1, &levels[1]);
    let second = 3.0 * (div(d2_0, knots[3] - knots[0]) - div(d2_1, knots[4] - knots[1]));
    [levels[3][0], first, second]
}

/// The four Bernstein coefficients d of the cubic B-spline N[knots] on [a,b]:
/// N(t) = Σ_k d_k B³_k((t−a)/(b−a)) for t ∈ [a,b]. [a,b] must not contain a knot strictly
/// inside; outside the support the row is zero.
///
/// ```
/// use tsolid::math::bspline::extraction_row;
/// // The uniform cubic B-spline on its second span.
/// let d = extraction_row(&[0.0, 1.0, 2.0, 3.0, 4.0], 1.0, 2.0)?;
/// let expected = [1.0 / 6.0, 1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0];
/// assert!(d.iter().zip(expected).all(|(x, y)| (x - y).abs() < 1e-15));
/// // A boundary node under the zero-interval convention vanishes at the boundary.
/// assert_eq!(extraction_row(&[0.5, 0.75, 1.0, 1.0, 1.0], 0.75, 1.0)?[3], 0.0);
/// # Ok::<(), tsolid::math::bspline::BsplineError>(())
/// ```
pub fn extraction_row(knots: &[f64; 5], a: f64, b: f64) -> Result<[f64; 4], BsplineError> {
    check_knots(knots)?;
    if a >= b || !a.is_finite() || !b.is_finite() {
        return Err(BsplineError::EmptyInterval { a, b });
    }
    if let Some(&knot) = knots.iter().find(|&&k| a < k && k < b) {
        return Err(BsplineError::KnotInside { knot, a, b });
    }
    if b <= knots[0] || a >= knots[4] {
        return Ok([0.0; 4]);
    }
    // Extended knot vector: ends repeated to multiplicity 4.
    let m0 = knots.iter().filter(|&&k| k == knots[0]).count();
    let m4 = knots.iter().filter(|&&k| k == knots[4]).count();
    let mut ext = [0.0f64; 13];
    let mut len = 0;
    for _ in 0..4 - m0 {
        ext[len] = knots[0];
        len += 1;
    }
    for &k in knots {
        ext[len] = k;
        len += 1;
    }
    for _ in 0..4 - m4 {
        ext[len] = knots[4];
        len += 1;
    }
    let function = 4 - m0;
    // Span s with ext[s] ≤ a < b ≤ ext[s+1], ext[s] < ext[s+1].
    let s = (3..len - 4)
        .find(|&s| ext[s] <= a && b <= ext[s + 1] && ext[s] < ext[s + 1])
        .expect(
            "invariant: an interval inside the support lies in one span of the extended vector",
        );
    let mut row = [0.0; 4];
    for (k, out) in row.iter_mut().enumerate() {
        // Blossom arguments (a,a,a), (a,a,b), (a,b,b), (b,b,b).
        let args: [f64; 3] = std::array::from_fn(|r| if r < 3 - k { a } else { b });
        let mut d: [f64; 4] =
            std::array::from_fn(|i| if s - 3 + i == function { 1.0 } else { 0.0 });
        for r in 1..=3 {
            for i in (r..=3).rev() {
                let j = s - 3 + i;
                let denom = ext[j + 4 - r] - ext[j];
                let alpha = if denom == 0.0 {
                    0.0
                } else {
                    (args[r - 1] - ext[j]) / denom
                };
                d[i] = (1.0 - alpha) * d[i - 1] + alpha * d[i];
            }
        }
        *out = d[3];
    }
    Ok(row)
}

/// The extraction operator of one non-empty span of an open knot vector (Borden et al. 2011).
#[derive(Debug, Clone, PartialEq)]
pub struct SpanOperator {
    /// The span [U_a, U_{a+1}].
    pub interval: [f64; 2],
    /// Global index of the first of the p+1 functions active on the span (row 0).
    pub first_function: usize,
    /// (p+1)×(p+1), row-major: row r = function `first_function + r`, column = Bernstein index.
    pub c: Vec<f64>,
}

/// Borden's extraction operators of every non-empty span of the open knot vector `u` of
/// degree `p` (docs/tspline-theory.md §5.3): N_span = C^e · B.
pub fn borden_operators(u: &[f64], p: usize) -> Result<Vec<SpanOperator>, BsplineError> {
    let m = u.len();
    let open = m >= 2 * (p + 1)
        && u[..=p].iter().all(|&k| k == u[0])
        && u[m - p - 1..].iter().all(|&k| k == u[m - 1]);
    if !open {
        return Err(BsplineError::NotOpen {
            degree: p,
            knots: u.to_vec(),
        });
    }
    check_knots(u)?;
    let n1 = p + 1;
    let identity = || {
        let mut c = vec![0.0; n1 * n1];
        for i in 0..n1 {
            c[i * n1 + i] = 1.0;
        }
        c
    };
    let mut a = p;
    let mut b = a + 1;
    let mut ops: Vec<Vec<f64>> = vec![identity()];
    let mut spans: Vec<usize> = Vec::new();
    let mut alphas = vec![0.0; n1];
    let mut ne = 0;
    while b < m - 1 {
        ops.push(identity());
        let i = b;
        while b < m - 1 && u[b + 1] == u[b] {
            b += 1;
        }
        let mult = b - i + 1;
        if mult < p {
            let numer = u[b] - u[a];
            for j in (mult + 1..=p).rev() {
                alphas[j - mult - 1] = numer / (u[a + j] - u[a]);
            }
            let r = p - mult;
            for j in 1..=r {
                let save = r - j;
                let s = mult + j;
                for k in (s..=p).rev() {
                    let alpha = alphas[k - s];
                    for row in 0..n1 {
                        let cur = &mut ops[ne];
                        cur[row * n1 + k] =
                            alpha * cur[row * n1 + k] + (1.0 - alpha) * cur[row * n1 + k - 1];
                    }
                }
                if b < m - 1 {
                    for t in 0..=j {
                        let v = ops[ne][(p - j + t) * n1 + p];
                        ops[ne + 1][(save + t) * n1 + save] = v;
                    }
                }
            }
        }
        spans.push(a);
        ne += 1;
        if b < m - 1 {
            a = b;
            b += 1;
        }
    }
    Ok(spans
        .into_iter()
        .zip(ops)
        .map(|(a, c)| SpanOperator {
            interval: [u[a], u[a + 1]],
            first_function: a - p,
            c,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::bernstein;
    use proptest::prelude::*;

    /// A random non-decreasing 5-knot vector with repeated knots: integer steps 0..=2
    /// (0 = repeated knot) scaled.
    fn local_knots() -> impl Strategy<Value = [f64; 5]> {
        (prop::array::uniform4(0u8..3), -2.0f64..2.0, 0.1f64..2.0).prop_filter_map(
            "positive length",
            |(steps, origin, scale)| {
                if steps.iter().all(|&s| s == 0) {
                    return None;
                }
                let mut k = [origin; 5];
                for i in 0..4 {
                    k[i + 1] = k[i] + scale * f64::from(steps[i]);
                }
                Some(k)
            },
        )
    }

    #[test]
    fn uniform_cubic_b_spline_values() {
        let k = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert!((eval(&k, 2.0, Side::Right)[0] - 2.0 / 3.0).abs() < 1e-15);
        assert!((eval(&k, 1.0, Side::Right)[0] - 1.0 / 6.0).abs() < 1e-15);
        assert_eq!(eval(&k, 4.0, Side::Right)[0], 0.0);
        let row = extraction_row(&k, 1.0, 2.0).expect("valid");
        for (x, y) in row.iter().zip([1.0 / 6.0, 1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0]) {
            assert!((x - y).abs() < 1e-15);
        }
    }

    #[test]
    fn boundary_convention_b0_vanishes_with_exact_zero_end_coefficient() {
        // Boundary node of docs/tspline-theory.md §2.4: [b−c−h, b−c, b, b, b].
        let k = [0.5, 0.75, 1.0, 1.0, 1.0];
        let row = extraction_row(&k, 0.75, 1.0).expect("valid");
        assert_eq!(row[3], 0.0);
        assert!(row[2] > 0.0);
    }

    #[test]
    fn errors_carry_the_numbers() {
        let k = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(
            extraction_row(&k, 0.5, 1.5),
            Err(BsplineError::KnotInside {
                knot: 1.0,
                a: 0.5,
                b: 1.5
            })
        );
        assert!(matches!(
            extraction_row(&k, 1.0, 1.0),
            Err(BsplineError::EmptyInterval { .. })
        ));
        assert!(matches!(
            extraction_row(&[0.0, 2.0, 1.0, 3.0, 4.0], 0.0, 1.0),
            Err(BsplineError::BadKnots { .. })
        ));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn extraction_rows_equal_cox_de_boor(
            knots in local_knots(),
            span_pick in 0usize..4,
            lo in 0.0f64..1.0,
            hi in 0.0f64..1.0,
            samples in prop::collection::vec(0.0f64..1.0, 5),
        ) {
            // A sub-interval [a,b] of a non-empty span.
            let spans: Vec<usize> = (0..4).filter(|&k| knots[k] < knots[k + 1]).collect();
            let k = spans[span_pick % spans.len()];
            let (l, h) = (lo.min(hi), lo.max(hi));
            let len = knots[k + 1] - knots[k];
            let (a, b) = (knots[k] + l * len, knots[k] + (l + (h - l).max(0.05)).min(1.0) * len);
            prop_assume!(a < b);
            let row = extraction_row(&knots, a, b).expect("valid interval");
            for &u in &samples {
                let t = a + u * (b - a);
                let side = if t == knots[k + 1] { Side::Left } else { Side::Right };
                let direct = eval(&knots, t, side)[0];
                let bez = bernstein::eval(&row, u);
                prop_assert!((direct - bez).abs() <= 1e-13, "t={} direct={} bez={}", t, direct, bez);
            }
            // Derivative: d/dt of the Bézier form = (1/(b−a)) d/du.
            let u = samples[0].clamp(0.05, 0.95);
            let t = a + u * (b - a);
            let d = bernstein::eval(&bernstein::derivative(&row), u) / (b - a);
            let direct = eval(&knots, t, Side::Right)[1];
            prop_assert!((d - direct).abs() <= 1e-11 * (1.0 + direct.abs()));
        }

        #[test]
        fn second_derivative_matches_finite_difference(knots in local_knots(), u in 0.05f64..0.95) {
            let spans: Vec<usize> = (0..4).filter(|&k| knots[k] < knots[k + 1]).collect();
            let k = spans[0];
            let t = knots[k] + u * (knots[k + 1] - knots[k]);
            let h = 1e-5 * (knots[k + 1] - knots[k]);
            let [_, d1p, _] = eval(&knots, t + h, Side::Right);
            let [_, d1m, _] = eval(&knots, t - h, Side::Right);
            let [_, _, d2] = eval(&knots, t, Side::Right);
            prop_assert!((d2 - (d1p - d1m) / (2.0 * h)).abs() <= 1e-5 * (1.0 + d2.abs()));
        }

        #[test]
        fn open_knot_vector_rows_are_a_partition_of_unity(
            steps in prop::collection::vec(0u8..3, 1..7),
            scale in 0.1f64..3.0,
        ) {
            // First interior knot distinct from the start (the ends have multiplicity exactly 4).
            let mut u = vec![0.0; 4];
            let mut x = 0.0;
            for (i, &s) in steps.iter().enumerate() {
                let s = if i == 0 { s.max(1) } else { s };
                x += scale * f64::from(s);
                u.push(x);
            }
            x += scale;
            u.extend([x; 4]);
            let n_functions = u.len() - 4;
            for e in 0..u.len() - 1 {
                if u[e] == u[e + 1] {
                    continue;
                }
                let mut sum = [0.0; 4];
                for f in 0..n_functions {
                    let local: [f64; 5] = std::array::from_fn(|t| u[f + t]);
                    if local[4] == local[0] {
                        continue;
                    }
                    let row = extraction_row(&local, u[e], u[e + 1]).expect("valid");
                    for c in 0..4 {
                        sum[c] += row[c];
                    }
                }
                for v in sum {
                    prop_assert!((v - 1.0).abs() < 1e-13, "sum {}", v);
                }
            }
        }

        #[test]
        fn borden_equals_row_wise_extraction(
            steps in prop::collection::vec(0u8..3, 1..7),
            scale in 0.1f64..3.0,
        ) {
            // First interior knot distinct from the start (the ends have multiplicity exactly 4).
            let mut u = vec![0.0; 4];
            let mut x = 0.0;
            for (i, &s) in steps.iter().enumerate() {
                let s = if i == 0 { s.max(1) } else { s };
                x += scale * f64::from(s);
                u.push(x);
            }
            x += scale;
            u.extend([x; 4]);
            let ops = borden_operators(&u, 3).expect("open knot vector");
            let n_spans = u.windows(2).filter(|w| w[0] < w[1]).count();
            prop_assert_eq!(ops.len(), n_spans);
            for op in &ops {
                for r in 0..4 {
                    let f = op.first_function + r;
                    let local: [f64; 5] = std::array::from_fn(|t| u[f + t]);
                    let row = extraction_row(&local, op.interval[0], op.interval[1]).expect("valid");
                    for c in 0..4 {
                        prop_assert!((row[c] - op.c[r * 4 + c]).abs() < 1e-13,
                            "u={:?} span {:?} f={} row={:?} borden={:?}", u, op.interval, f, row, &op.c[r*4..r*4+4]);
                    }
                }
            }
        }
    }
}
