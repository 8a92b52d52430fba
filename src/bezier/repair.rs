//! Certificate repair: the last step of the control-point optimisation, for the elements the
//! sample-based passes of [`super::optimize`] leave without a positivity certificate.
//!
//! # Why
//! The optimiser and the untangler see an element only at its [`super::optimize::NS`]
//! samples and its witness points. A fold that lies between them escapes: on the bundled
//! bunny (T-mesh after the quality retry) the passes ended with 29 elements not certified,
//! some positive at every Gauss point while a quarter of a dense lattice of the element was
//! negative, and more passes oscillated (29 → 43 → 52 → 30 not certified, ~200 s a pass).
//!
//! # Method
//! The certificate's own numbers are the objective. The numerator of det J of a rational
//! Bézier element ([`super::jacobian::det_numerator`]) is, at every parametric point, an
//! affine function of any one control point `C_A` (moving `C_A` by `δ` changes the Jacobian
//! by a rank-one term; the weights do not depend on the control points), so every one of its
//! Bernstein coefficients is affine in `δ` too: `c_k(δ) = c_k(0) + g_k · δ`, with `g_k` read
//! off three exact evaluations at `δ = h e_x, h e_y, h e_z`. Per movable function `A` of a
//! failing element, the LP of [`crate::math::lp::max_min_ratio`] maximises the smallest
//! coefficient, each element's coefficients divided by that element's largest `|c_k(0)|`,
//! over the failing elements of `A`'s support within a trust box. When every coefficient is
//! positive the element is certified; before that, the smallest coefficient is a lower bound
//! of det J·W⁴ that rises. A move is kept only if, recomputed exactly, the smallest
//! normalised coefficient of those elements rises by more than [`MIN_GAIN`] or one of them
//! becomes certified, and no element of the support that was certified loses its
//! certificate (the full certificate at the configured depth); otherwise the box halves, at
//! most [`MAX_SHRINKS`] times. Rows that cannot reach the smallest value an objective row
//! can reach within the box are left out of the LP (as in the optimiser).
//!
//! Nodes are visited in ascending order (Gauss–Seidel), the failing set updated after every
//! accepted move; rounds repeat while a move is kept and elements fail, at most
//! `max_rounds`. Sequential, so the result does not depend on the thread count; the
//! certificates of a support run in parallel, ordered.

use glam::DVec3;

use super::jacobian::{cancelled_or_as_is, certify_numerator, det_numerator};
use super::optimize::SplineCell;
use crate::math::bernstein::Tensor;
use crate::math::lp::{max_min_ratio, RatioConstraint};
use crate::par;

/// Smallest rise of the objective for a move to be kept.
pub const MIN_GAIN: f64 = 1e-9;

/// Box halvings per node visit.
pub const MAX_SHRINKS: u32 = 4;

/// What the repair did (diagnostic `certificate_repair` of `extract_bezier`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RepairOutcome {
    /// Elements not certified before.
    pub failing_before: u64,
    /// Elements not certified after.
    pub failing_after: u64,
    /// Rounds run.
    pub rounds: u32,
    /// Moves kept.
    pub moves: u64,
}

/// The det-J numerator (zero faces cancelled, as the certificate sees it).
fn numerator(
    cell: &SplineCell<'_>,
    weights: &[f64],
    control: &[DVec3],
    moved: Option<(u32, DVec3)>,
) -> Option<Tensor> {
    cell.rational(weights, control, moved)
        .ok()
        .map(|b| det_numerator(&cancelled_or_as_is(&b)))
}

/// Whether the certificate at `depth` proves the numerator positive.
fn certified(n: Option<Tensor>, depth: u32) -> bool {
    n.is_some_and(|n| {
        certify_numerator(n, depth).class == super::CertificateClass::CertifiedPositive
    })
}

/// Smallest coefficient of `n` relative to `scale`.
fn lowest(n: &Tensor, scale: f64) -> f64 {
    n.min_coeff() / scale
}

/// Moves the `movable` control points of the elements of `cells` that the certificate at
/// `depth` does not prove positive until it does (module docs). `step[A]`: the length node
/// `A`'s trust box is relative to; `trust_box`: its initial half-width as a fraction of it.
#[allow(clippy::too_many_arguments)]
pub fn repair_certificates(
    cells: &[SplineCell<'_>],
    weights: &[f64],
    control: &mut [DVec3],
    movable: &[bool],
    step: &[f64],
    trust_box: f64,
    depth: u32,
    max_rounds: u32,
) -> RepairOutcome {
    let n = control.len();
    let incident = super::optimize::incidence(cells, n);
    let mut failing: Vec<bool> = par::map(cells, |c| {
        !certified(numerator(c, weights, control, None), depth)
    });
    let count = |f: &[bool]| f.iter().filter(|&&x| x).count() as u64;
    let mut out = RepairOutcome {
        failing_before: count(&failing),
        ..RepairOutcome::default()
    };
    for _ in 0..max_rounds {
        let mut candidates: Vec<u32> = cells
            .iter()
            .zip(&failing)
            .filter(|(_, &f)| f)
            .flat_map(|(c, _)| c.functions.iter().copied())
            .filter(|&f| movable.get(f as usize).copied().unwrap_or(false))
            .collect();
        candidates.sort_unstable();
        candidates.dedup();
        if candidates.is_empty() {
            break;
        }
        out.rounds += 1;
        let mut moved_this_round = 0u64;
        for &a in &candidates {
            let inc = &incident[a as usize];
            let objective: Vec<usize> = inc
                .iter()
                .map(|&(e, _)| e as usize)
                .filter(|&e| failing[e])
                .collect();
            if objective.is_empty() {
                continue;
            }
            let h = step[a as usize].max(f64::MIN_POSITIVE);
            // Per objective element: its numerator, scale and coefficient gradients in δ.
            let lin: Vec<Option<(Tensor, f64, [Tensor; 3])>> = par::map(&objective, |&e| {
                let c = &cells[e];
                let n0 = numerator(c, weights, control, None)?;
                let scale = n0.coeffs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                if !(scale > 0.0 && scale.is_finite()) {
                    return None;
                }
                let axis = |k: usize| {
                    let mut d = DVec3::ZERO;
                    d[k] = h;
                    numerator(c, weights, control, Some((a, d)))
                };
                let (gx, gy, gz) = (axis(0)?, axis(1)?, axis(2)?);
                Some((n0, scale, [gx, gy, gz]))
            });
            if lin.iter().any(Option::is_none) {
                continue;
            }
            let lin: Vec<(Tensor, f64, [Tensor; 3])> = lin.into_iter().flatten().collect();
            let local = lin
                .iter()
                .map(|(n0, s, _)| lowest(n0, *s))
                .fold(f64::INFINITY, f64::min);
            // Rows: per coefficient, (g·x + c0)/scale ≥ t, with g per unit displacement;
            // with the value c0/scale and Σ|g| (the reach within a box is Σ|g|·hw/scale).
            let mut rows: Vec<(RatioConstraint, f64, f64)> = Vec::new();
            for (n0, scale, g) in &lin {
                for k in 0..n0.coeffs.len() {
                    let c0 = n0.coeffs[k];
                    let grad = DVec3::new(
                        g[0].coeffs[k] - c0,
                        g[1].coeffs[k] - c0,
                        g[2].coeffs[k] - c0,
                    ) / h;
                    rows.push((
                        RatioConstraint {
                            g: grad,
                            h: c0,
                            s: *scale,
                        },
                        c0 / scale,
                        grad.x.abs() + grad.y.abs() + grad.z.abs(),
                    ));
                }
            }
            let reach = |r: &(RatioConstraint, f64, f64), hw: f64| r.2 * hw / r.0.s;
            let mut hw = trust_box * h;
            for _ in 0..=MAX_SHRINKS {
                let cap = rows
                    .iter()
                    .map(|r| r.1 + reach(r, hw))
                    .fold(f64::INFINITY, f64::min);
                let constraints: Vec<RatioConstraint> = rows
                    .iter()
                    .filter(|r| r.1 - reach(r, hw) <= cap)
                    .map(|r| r.0)
                    .collect();
                let Ok(sol) = max_min_ratio(&constraints, DVec3::ZERO, DVec3::splat(hw)) else {
                    break;
                };
                if sol.t.is_nan() || sol.t <= local + MIN_GAIN || sol.x == DVec3::ZERO {
                    break;
                }
                let d = sol.x;
                // The exact effect on the whole support.
                let after: Vec<(f64, bool)> = par::map(inc, |&(e, _)| {
                    let e = e as usize;
                    let nm = numerator(&cells[e], weights, control, Some((a, d)));
                    // Failing elements are the objective ones, normalised as in the LP.
                    let scale = objective.iter().position(|&o| o == e).map(|i| lin[i].1);
                    let low = match (&nm, scale) {
                        (Some(t), Some(s)) => lowest(t, s),
                        _ => f64::INFINITY,
                    };
                    (low, certified(nm, depth))
                });
                let kept_certified = inc
                    .iter()
                    .zip(&after)
                    .all(|(&(e, _), &(_, ok))| failing[e as usize] || ok);
                let newly = inc
                    .iter()
                    .zip(&after)
                    .any(|(&(e, _), &(_, ok))| failing[e as usize] && ok);
                let new_local = inc
                    .iter()
                    .zip(&after)
                    .filter(|(&(e, _), _)| failing[e as usize])
                    .map(|(_, &(low, _))| low)
                    .fold(f64::INFINITY, f64::min);
                if kept_certified && (newly || new_local > local + MIN_GAIN) {
                    control[a as usize] += d;
                    for (&(e, _), &(_, ok)) in inc.iter().zip(&after) {
                        failing[e as usize] = !ok;
                    }
                    moved_this_round += 1;
                    break;
                }
                hw *= 0.5;
            }
        }
        out.moves += moved_this_round;
        if moved_this_round == 0 || !failing.iter().any(|&f| f) {
            break;
        }
    }
    out.failing_after = count(&failing);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bezier::optimize::tests::lattice;

    /// The identity lattice with the control point next to corner 0 along ξ pushed past
    /// the corner (∂x/∂ξ < 0 there): proven inverted; the repair moves that point (the only
    /// movable one) until the certificate holds, and never moves a fixed point.
    #[test]
    fn a_folded_element_is_repaired_until_certified() {
        let (functions, operator, mut control) = lattice();
        let cell = SplineCell {
            functions: &functions,
            operator: &operator,
        };
        let a = 1;
        control[a] = DVec3::new(-0.3, 0.05, 0.0);
        let before = control.clone();
        assert!(!certified(numerator(&cell, &[1.0; 64], &control, None), 3));
        let mut movable = vec![false; 64];
        movable[a] = true;
        let step = vec![1.0 / 3.0; 64];
        let r = repair_certificates(
            &[cell],
            &[1.0; 64],
            &mut control,
            &movable,
            &step,
            0.5,
            3,
            50,
        );
        assert_eq!((r.failing_before, r.failing_after), (1, 0), "{r:?}");
        assert!(r.moves > 0 && r.rounds > 0, "{r:?}");
        assert!(certified(numerator(&cell, &[1.0; 64], &control, None), 3));
        for (n, (p, q)) in control.iter().zip(&before).enumerate() {
            if n != a {
                assert_eq!(p, q, "fixed point {n} moved");
            }
        }
    }

    /// A certified element is left alone.
    #[test]
    fn a_certified_element_is_left_alone() {
        let (functions, operator, mut control) = lattice();
        let cell = SplineCell {
            functions: &functions,
            operator: &operator,
        };
        let before = control.clone();
        let r = repair_certificates(
            &[cell],
            &[1.0; 64],
            &mut control,
            &[true; 64],
            &[1.0 / 3.0; 64],
            0.5,
            3,
            50,
        );
        assert_eq!(r, RepairOutcome::default());
        assert_eq!(control, before);
    }
}
