//! An exact small linear program: the max–min ratio problem of the node optimiser.
//!
//! Problem: maximise `t` over `(x, t)`, `x ∈ R³`, subject to
//! `g_k · x + h_k ≥ t · s_k` for every constraint `k` (all `s_k > 0`) and the box
//! `|x_i − c_i| ≤ w_i` (`w_i ≥ 0`; a coordinate with `w_i = 0` is fixed at `c_i`).
//! The optimum is `max_x min_k (g_k·x + h_k)/s_k` over the box, attained at a vertex.
//!
//! Method: the primal simplex method in inequality form on the ≤ 4 remaining variables
//! (active-set form). A basis is a set of `n` tight rows with a non-singular matrix, kept as
//! an explicit inverse (product-form update, refactored every 16 pivots); the vertex is
//! recomputed from the inverse and the basis rows after every pivot. The start is the box
//! corner towards the gradient of the constraint binding at the centre, with `t` at its
//! feasible maximum there. Entering and leaving rows follow
//! Bland's rule (smallest index among the improving multipliers, smallest index among the
//! minimum ratios), so the method terminates on degenerate problems; it is deterministic and
//! its cost per pivot is `O(m)`.

// Index loops below mirror the matrix algebra of the method on ≤ 4×4 arrays.
#![allow(clippy::needless_range_loop)]

use glam::DVec3;

/// One constraint `g · x + h ≥ t · s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RatioConstraint {
    /// Gradient of the affine function.
    pub g: DVec3,
    /// Value of the affine function at `x = 0`.
    pub h: f64,
    /// Positive normaliser.
    pub s: f64,
}

/// The optimum of [`max_min_ratio`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LpSolution {
    /// An optimal point (inside the box).
    pub x: DVec3,
    /// The optimum `min_k (g_k · x + h_k) / s_k`, evaluated at `x`.
    pub t: f64,
    /// Simplex pivots taken.
    pub pivots: u32,
}

/// Why the solver refused or failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LpError {
    /// No constraint: `t` is unbounded.
    #[error("the LP has no constraint, so t is unbounded")]
    NoConstraints,
    /// A normaliser is not positive and finite.
    #[error("constraint {index} has normaliser s = {s}, expected a finite positive number")]
    BadNormaliser {
        /// Constraint index.
        index: usize,
        /// Its normaliser.
        s: f64,
    },
    /// A constraint or the box has a non-finite number.
    #[error("constraint {index} has a non-finite coefficient (index ≥ m: the box)")]
    NonFinite {
        /// Constraint index (m + axis for the box).
        index: usize,
    },
    /// A box half-width is negative.
    #[error("box half-width {half_width} on axis {axis} is negative")]
    BadBox {
        /// Axis.
        axis: usize,
        /// Its half-width.
        half_width: f64,
    },
    /// The basis became numerically singular.
    #[error("simplex basis became singular after {pivots} pivots")]
    Singular {
        /// Pivots done.
        pivots: u32,
    },
    /// Pivot limit hit (only possible through rounding).
    #[error("simplex stopped after {pivots} pivots without reaching the optimum")]
    PivotLimit {
        /// Pivots done.
        pivots: u32,
    },
}

/// Maximum number of LP variables (3 coordinates + t).
const N: usize = 4;

type Row = [f64; N];

/// Solves `A z = b` for `n ≤ 4` by Gaussian elimination with partial pivoting; `None` when
/// a pivot is below `1e-13` of its row scale.
fn solve(a: &[Row; N], b: &[f64; N], n: usize) -> Option<[f64; N]> {
    let mut m = *a;
    let mut r = *b;
    for col in 0..n {
        let scale = (0..n)
            .map(|j| m[col][j].abs())
            .fold(0.0f64, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut piv = col;
        for row in col + 1..n {
            if m[row][col].abs() > m[piv][col].abs() {
                piv = row;
            }
        }
        if m[piv][col].abs() <= 1e-13 * scale || !m[piv][col].is_finite() {
            return None;
        }
        m.swap(col, piv);
        r.swap(col, piv);
        for row in col + 1..n {
            let f = m[row][col] / m[col][col];
            if f != 0.0 {
                for j in col..n {
                    m[row][j] -= f * m[col][j];
                }
                r[row] -= f * r[col];
            }
        }
    }
    let mut z = [0.0; N];
    for row in (0..n).rev() {
        let mut v = r[row];
        for j in row + 1..n {
            v -= m[row][j] * z[j];
        }
        z[row] = v / m[row][row];
    }
    Some(z)
}

/// Inverse of an `n × n` matrix (`n ≤ 4`) by Gauss–Jordan elimination with partial
/// pivoting; `None` when singular at the scale of [`solve`].
fn invert(a: &[Row; N], n: usize) -> Option<[Row; N]> {
    let mut inv = [[0.0; N]; N];
    for j in 0..n {
        let mut e = [0.0; N];
        e[j] = 1.0;
        let c = solve(a, &e, n)?;
        for i in 0..n {
            inv[i][j] = c[i];
        }
    }
    Some(inv)
}

fn dot(a: &Row, b: &[f64; N], n: usize) -> f64 {
    (0..n).map(|i| a[i] * b[i]).fold(0.0, |s, v| s + v)
}

fn norm(a: &Row, n: usize) -> f64 {
    dot(a, a, n).sqrt()
}

/// Solves the max–min ratio LP (module docs) exactly, up to rounding.
pub fn max_min_ratio(
    constraints: &[RatioConstraint],
    center: DVec3,
    half_width: DVec3,
) -> Result<LpSolution, LpError> {
    let m = constraints.len();
    if m == 0 {
        return Err(LpError::NoConstraints);
    }
    for (index, k) in constraints.iter().enumerate() {
        if !(k.g.is_finite() && k.h.is_finite()) {
            return Err(LpError::NonFinite { index });
        }
        if !(k.s.is_finite() && k.s > 0.0) {
            return Err(LpError::BadNormaliser { index, s: k.s });
        }
    }
    for axis in 0..3 {
        let w = half_width[axis];
        if !center[axis].is_finite() || !w.is_finite() {
            return Err(LpError::NonFinite { index: m + axis });
        }
        if w < 0.0 {
            return Err(LpError::BadBox {
                axis,
                half_width: w,
            });
        }
    }
    let free: Vec<usize> = (0..3).filter(|&i| half_width[i] > 0.0).collect();
    let nf = free.len();
    let n = nf + 1;
    // Rows a·z ≤ b in z = (u_free, t), u = x − center.
    let mut rows: Vec<(Row, f64)> = Vec::with_capacity(m + 2 * nf);
    for k in constraints {
        let mut a = [0.0; N];
        for (j, &i) in free.iter().enumerate() {
            a[j] = -k.g[i];
        }
        a[nf] = k.s;
        rows.push((a, k.g.dot(center) + k.h));
    }
    for (j, &i) in free.iter().enumerate() {
        let mut up = [0.0; N];
        up[j] = 1.0;
        rows.push((up, half_width[i]));
        let mut lo = [0.0; N];
        lo[j] = -1.0;
        rows.push((lo, half_width[i]));
    }
    // Start: the box corner towards the gradient of the constraint binding at the centre
    // (usually a few pivots from the optimum), t at its maximum there.
    let k0 = (0..m)
        .min_by(|&p, &q| (rows[p].1 / rows[p].0[nf]).total_cmp(&(rows[q].1 / rows[q].0[nf])))
        .expect("invariant: m > 0");
    let mut z = [0.0; N];
    let mut active = [0usize; N];
    for (j, &i) in free.iter().enumerate() {
        // Row k0 holds −g: a non-positive entry means g_j ≥ 0, so go up.
        if rows[k0].0[j] <= 0.0 {
            z[j] = half_width[i];
            active[j] = m + 2 * j;
        } else {
            z[j] = -half_width[i];
            active[j] = m + 2 * j + 1;
        }
    }
    let mut best = (f64::INFINITY, 0usize);
    for (k, (a, b)) in rows.iter().take(m).enumerate() {
        let t = (b - dot(a, &z, nf)) / a[nf];
        if t < best.0 {
            best = (t, k);
        }
    }
    z[nf] = best.0;
    active[nf] = best.1;

    let norms: Vec<f64> = rows.iter().map(|(a, _)| norm(a, n)).collect();
    let max_pivots = 64 * (rows.len() as u32 + 4);
    let mut pivots = 0u32;
    // Explicit basis inverse C (B C = I): multipliers are row nf of C, the edge direction
    // leaving row r is −(column r), the vertex is C b_B. Product-form updates, refactored
    // every 16 pivots.
    let basis_of = |active: &[usize; N]| {
        let mut basis = [[0.0; N]; N];
        for (r, &i) in active.iter().take(n).enumerate() {
            basis[r] = rows[i].0;
        }
        basis
    };
    let mut inv = invert(&basis_of(&active), n).ok_or(LpError::Singular { pivots })?;
    loop {
        // Bland: the improving active row with the smallest index.
        let mut leave: Option<usize> = None;
        for r in 0..n {
            let i = active[r];
            if inv[nf][r] * norms[i] < -1e-12 && leave.is_none_or(|l: usize| i < active[l]) {
                leave = Some(r);
            }
        }
        let Some(r_out) = leave else { break };
        if pivots >= max_pivots {
            return Err(LpError::PivotLimit { pivots });
        }
        let mut d = [0.0; N];
        for i in 0..n {
            d[i] = -inv[i][r_out];
        }
        let dn = norm(&d, n);
        let mut enter: Option<(f64, usize)> = None;
        for (i, (a, b)) in rows.iter().enumerate() {
            if active[..n].contains(&i) {
                continue;
            }
            let ad = dot(a, &d, n);
            if ad <= 1e-12 * norms[i] * dn {
                continue;
            }
            let step = ((b - dot(a, &z, n)) / ad).max(0.0);
            let tol = 1e-13 * step.abs().max(1e-300);
            match enter {
                Some((s, _)) if step >= s - tol => {}
                _ => enter = Some((step, i)),
            }
        }
        // t is bounded above by every constraint row (s > 0), so some row always blocks.
        let (_, i_in) = enter.ok_or(LpError::Singular { pivots })?;
        active[r_out] = i_in;
        pivots += 1;
        if pivots % 16 == 0 {
            inv = invert(&basis_of(&active), n).ok_or(LpError::Singular { pivots })?;
        } else {
            let a = &rows[i_in].0;
            let col = |inv: &[Row; N], j: usize| -> [f64; N] { std::array::from_fn(|i| inv[i][j]) };
            let alpha = dot(a, &col(&inv, r_out), n);
            for i in 0..n {
                inv[i][r_out] /= alpha;
            }
            let cr = col(&inv, r_out);
            for j in 0..n {
                if j != r_out {
                    let f = dot(a, &col(&inv, j), n);
                    for i in 0..n {
                        inv[i][j] -= f * cr[i];
                    }
                }
            }
        }
        let mut bb = [0.0; N];
        for (r, &i) in active.iter().take(n).enumerate() {
            bb[r] = rows[i].1;
        }
        for i in 0..n {
            z[i] = dot(&inv[i], &bb, n);
        }
    }
    let mut x = center;
    for (j, &i) in free.iter().enumerate() {
        x[i] = center[i] + z[j].clamp(-half_width[i], half_width[i]);
    }
    let t = constraints
        .iter()
        .map(|k| (k.g.dot(x) + k.h) / k.s)
        .fold(f64::INFINITY, f64::min);
    Ok(LpSolution { x, t, pivots })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Brute force: every vertex of the polytope in (x, t) is the intersection of 4 rows
    /// (constraints and box faces); the optimum is the best feasible one.
    fn brute(cons: &[RatioConstraint], c: DVec3, w: DVec3) -> f64 {
        let mut rows: Vec<([f64; 4], f64)> = cons
            .iter()
            .map(|k| ([-k.g.x, -k.g.y, -k.g.z, k.s], k.h))
            .collect();
        for i in 0..3 {
            let mut a = [0.0; 4];
            a[i] = 1.0;
            rows.push((a, c[i] + w[i]));
            a[i] = -1.0;
            rows.push((a, -(c[i] - w[i])));
        }
        let r = rows.len();
        let mut best = f64::NEG_INFINITY;
        for i in 0..r {
            for j in i + 1..r {
                for k in j + 1..r {
                    for l in k + 1..r {
                        let a = [rows[i].0, rows[j].0, rows[k].0, rows[l].0];
                        let b = [rows[i].1, rows[j].1, rows[k].1, rows[l].1];
                        let Some(z) = solve(&a, &b, 4) else { continue };
                        if rows.iter().all(|(a, b)| dot(a, &z, 4) <= b + 1e-9) {
                            best = best.max(z[3]);
                        }
                    }
                }
            }
        }
        best
    }

    fn arb_constraint() -> impl Strategy<Value = RatioConstraint> {
        (
            (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
            -1.0f64..1.0,
            0.1f64..2.0,
        )
            .prop_map(|((a, b, c), h, s)| RatioConstraint {
                g: DVec3::new(a, b, c),
                h,
                s,
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]
        #[test]
        fn matches_brute_force(
            cons in prop::collection::vec(arb_constraint(), 1..8),
            c in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
            w in (0.05f64..1.0, 0.05f64..1.0, 0.05f64..1.0),
        ) {
            let (c, w) = (DVec3::new(c.0, c.1, c.2), DVec3::new(w.0, w.1, w.2));
            let sol = max_min_ratio(&cons, c, w).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let bf = brute(&cons, c, w);
            prop_assert!((sol.t - bf).abs() <= 1e-9 * (1.0 + bf.abs()), "lp {} brute {}", sol.t, bf);
            prop_assert!(((sol.x - c).abs() - w).max_element() <= 1e-12);
        }

        #[test]
        fn fixed_axes_stay_fixed(
            cons in prop::collection::vec(arb_constraint(), 1..8),
            wx in 0.05f64..1.0,
        ) {
            let c = DVec3::new(0.2, -0.3, 0.5);
            let w = DVec3::new(wx, 0.0, 0.0);
            let sol = max_min_ratio(&cons, c, w).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(sol.x.y, c.y);
            prop_assert_eq!(sol.x.z, c.z);
            // Compare with a fine scan of the 1-D problem (piecewise linear concave in x).
            let f = |x: f64| cons.iter().map(|k| (k.g.dot(DVec3::new(x, c.y, c.z)) + k.h) / k.s).fold(f64::INFINITY, f64::min);
            let scan = (0..=4000).map(|i| f(c.x - wx + 2.0 * wx * i as f64 / 4000.0)).fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(sol.t >= scan - 1e-12 && sol.t <= scan + 2.0 * wx * 1e-3 * 10.0);
        }
    }

    #[test]
    fn degenerate_duplicates_terminate() {
        // Many identical and parallel constraints through one vertex.
        let mut cons = Vec::new();
        for i in 0..40 {
            let a = f64::from(i % 4) * 0.25;
            cons.push(RatioConstraint {
                g: DVec3::new(1.0, a, -a),
                h: 0.0,
                s: 1.0,
            });
            cons.push(RatioConstraint {
                g: DVec3::new(-1.0, -a, a),
                h: 0.0,
                s: 1.0,
            });
        }
        let sol = max_min_ratio(&cons, DVec3::ZERO, DVec3::ONE).expect("solves");
        assert!(sol.t.abs() < 1e-12, "{}", sol.t);
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(
            max_min_ratio(&[], DVec3::ZERO, DVec3::ONE),
            Err(LpError::NoConstraints)
        );
        let k = RatioConstraint {
            g: DVec3::X,
            h: 0.0,
            s: 0.0,
        };
        assert!(matches!(
            max_min_ratio(&[k], DVec3::ZERO, DVec3::ONE),
            Err(LpError::BadNormaliser { index: 0, .. })
        ));
    }
}
