//! Global untangling of the spline's control points before the per-node LP of
//! [`super::optimize`]: the regularised shape energy of the T-mesh untangler
//! ([`crate::quality::untangle`], Garanzha et al. 2021) evaluated at the Bézier samples
//! instead of the virtual-hex corners, minimised over all movable control points near the
//! poor elements at once with L-BFGS, under the same continuation of ε.
//!
//! # Why
//! The per-node LP moves one control point at a time and keeps every non-negative sample
//! above its floor, so it stalls where a fold needs several points to move together (the
//! T-mesh showed the same: the per-node max–min stalls at a negative worst, the global
//! energy untangles whole regions). The Jacobian matrix at a sample is *linear* in the
//! control points — `J(s) = Σ_A C_A ∇R_A(s)ᵀ` with `R_A` independent of them — so the energy
//! and its gradient are as cheap as the T-mesh's: per sample, `J = J₀ + Σ_A δ_A ∇R_Aᵀ` over
//! the moving functions `A` of the element, `δ_A` their displacements.
//!
//! # Energy
//! Per sample of every *active* element (an element in the support of a moving function):
//! `E(J̃)` of [`crate::quality::untangle`] with `J̃ = J diag(1/h)`, `h_k` the element's
//! reference length along parametric axis `k` (the mean length of the `k`-th Jacobian column
//! over its samples at the start, at least 0.1 of the longest), so a flat Bézier element of a
//! conforming split is not pushed towards a cube. Moving functions: the movable functions of
//! every element whose worst sample scaled Jacobian is below the target.
//!
//! # Result
//! The round with the fewest elements that have a negative sample (then the highest worst
//! sample) is kept; elements outside the active set do not change. Determinism: per-element
//! terms in parallel into arrays, summed and scattered in element order.

use glam::{DMat3, DVec3};

use super::jacobian::scaled_jacobian;
use super::optimize::{
    element_samples, movable_functions_below, row_at_samples, sample_worst, table, ControlNet,
    Sample, SplineCell, Table, NS,
};
use crate::math::lbfgs::{self, LbfgsConfig};
use crate::par;
use crate::quality::untangle::{
    initial_eps, jacobian_energy, next_eps, reference_sizes, robust_det, vhex_energy, MIN_ASPECT,
};

/// Parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplineUntangle {
    /// Continuation rounds (0 disables).
    pub max_rounds: u32,
    /// L-BFGS iterations per round.
    pub iterations: u32,
    /// Weight θ of the volume term.
    pub theta: f64,
    /// Elements below this worst sample scaled Jacobian set the moving functions.
    pub target: f64,
    /// Stop when the number of negative elements has not fallen for this many rounds, or
    /// has not halved over the last this many rounds (the few elements left then go to the
    /// LP sweeps, and under a fitted boundary to its retreat: on cow, 25 of 50 rounds took the
    /// count from 8 to 3).
    pub patience: u32,
    /// Weight of the control net's virtual-hex corners in the energy relative to a Bézier
    /// sample (0: the net is left out and may tangle; the geometry is what the analysis
    /// sees).
    pub net_weight: f64,
}

/// What the untangling did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UntangleOutcome {
    /// Rounds run.
    pub rounds: u32,
    /// L-BFGS iterations over all rounds.
    pub iterations: u64,
    /// Control points that moved.
    pub moving: u64,
    /// Elements in the support of the moving control points.
    pub active: u64,
    /// Elements with a negative sample before and after (over all elements).
    pub negative_before: u64,
    /// After.
    pub negative_after: u64,
}

/// Rows whose largest basis gradient is below this fraction of the element's largest are
/// left out of the energy.
const PRUNE: f64 = 2e-2;

/// One active element: the dof blocks of its moving rows, their basis gradients at the
/// samples (sample-major, `NS × blocks.len()`, in f32: the energy only steers the search,
/// the result is measured exactly afterwards, and the gradients are the memory traffic of
/// every evaluation), its Jacobians at the start, and its reference lengths.
struct Active {
    blocks: Vec<u32>,
    grads: Vec<[f32; 3]>,
    j0: [DMat3; NS],
    inv_h: [f64; 3],
}

/// Energy, per-row gradient (in the order of `blocks`), smallest normalised determinant and
/// worst scaled Jacobian of one active element at displacements `x` (3 per moving node, in
/// units of `unit`); with `with_grad` the gradient is computed and the worst value is not
/// (it is ∞).
fn element_energy(
    a: &Active,
    x: &[f64],
    unit: f64,
    eps: f64,
    theta: f64,
    with_grad: bool,
) -> (f64, Vec<DVec3>, f64, f64) {
    let n = a.blocks.len();
    let mut e = 0.0;
    let mut grad = if with_grad {
        vec![DVec3::ZERO; n]
    } else {
        Vec::new()
    };
    let mut dmin = f64::INFINITY;
    let mut worst = f64::INFINITY;
    let disp: Vec<DVec3> = a
        .blocks
        .iter()
        .map(|&d| {
            let o = 3 * d as usize;
            unit * DVec3::new(x[o], x[o + 1], x[o + 2])
        })
        .collect();
    for q in 0..NS {
        let gs = &a.grads[q * n..q * n + n];
        let mut j = a.j0[q];
        for (g, &d) in gs.iter().zip(&disp) {
            j.x_axis += d * f64::from(g[0]);
            j.y_axis += d * f64::from(g[1]);
            j.z_axis += d * f64::from(g[2]);
        }
        let jn = [
            j.x_axis * a.inv_h[0],
            j.y_axis * a.inv_h[1],
            j.z_axis * a.inv_h[2],
        ];
        let (eq, dj, det) = jacobian_energy(&jn, eps, theta);
        e += eq;
        dmin = dmin.min(det);
        if with_grad {
            // dE/dδ_A = Σ_k (dE/dJ̃_k / h_k) g_A[k].
            let djh = [dj[0] * a.inv_h[0], dj[1] * a.inv_h[1], dj[2] * a.inv_h[2]];
            for (gr, g) in grad.iter_mut().zip(gs) {
                *gr +=
                    djh[0] * f64::from(g[0]) + djh[1] * f64::from(g[1]) + djh[2] * f64::from(g[2]);
            }
        } else {
            // The worst value is for the rounds' bookkeeping, not for the minimiser's
            // energy-and-gradient calls.
            worst = worst.min(scaled_jacobian(j));
        }
    }
    (e, grad, dmin, worst)
}

/// Untangles the Bézier samples by moving the `movable` entries of `control` near the
/// elements below the target (module docs); returns what it did. `incident[A]`: the
/// (element, row) pairs of function `A`.
pub fn untangle_control_points(
    cells: &[SplineCell<'_>],
    weights: &[f64],
    control: &mut [DVec3],
    movable: &[bool],
    incident: &[Vec<(u32, u32)>],
    net: Option<ControlNet<'_>>,
    cfg: &SplineUntangle,
) -> UntangleOutcome {
    let t = table();
    let data = par::map(cells, |c| element_samples(&t, c, 0, weights, control));
    let worst: Vec<f64> = data.iter().map(sample_worst).collect();
    let set = vec![0; cells.len()];
    let problem = SplineProblem {
        cells,
        weights,
        movable,
        incident,
        table: &t,
        set: &set,
        data: &data,
        worst: &worst,
    };
    untangle_samples(&problem, control, net, cfg)
}

/// What [`untangle_samples`] works on: the elements, the per-element sample data and worst
/// sample at the current control points (the caller has them already).
pub(super) struct SplineProblem<'a> {
    pub(super) cells: &'a [SplineCell<'a>],
    pub(super) weights: &'a [f64],
    pub(super) movable: &'a [bool],
    pub(super) incident: &'a [Vec<(u32, u32)>],
    pub(super) table: &'a Table,
    /// Per element: its witness set ([`Table::index`]).
    pub(super) set: &'a [u32],
    pub(super) data: &'a [[Sample; NS]],
    pub(super) worst: &'a [f64],
}

/// The dof block of every function (`u32::MAX`: not moving; block `d` is `moving[d]`) and
/// the elements in the support of a moving function, ascending (`incident[A]`: the
/// (element, row) pairs of function `A`).
pub(super) fn blocks_and_support(
    moving: &[u32],
    n_functions: usize,
    incident: &[Vec<(u32, u32)>],
) -> (Vec<u32>, Vec<u32>) {
    let mut block = vec![u32::MAX; n_functions];
    for (d, &f) in moving.iter().enumerate() {
        block[f as usize] = d as u32;
    }
    let mut support: Vec<u32> = moving
        .iter()
        .flat_map(|&f| incident[f as usize].iter().map(|&(e, _)| e))
        .collect();
    support.sort_unstable();
    support.dedup();
    (block, support)
}

/// [`untangle_control_points`] from sample data computed at `control`.
pub(super) fn untangle_samples(
    p: &SplineProblem<'_>,
    control: &mut [DVec3],
    net: Option<ControlNet<'_>>,
    cfg: &SplineUntangle,
) -> UntangleOutcome {
    let SplineProblem {
        cells,
        weights,
        movable,
        incident,
        table: t,
        set,
        data,
        worst,
    } = *p;
    let negative = |w: f64| w < 0.0 || w.is_nan();
    let mut out = UntangleOutcome {
        negative_before: worst.iter().filter(|&&w| negative(w)).count() as u64,
        ..UntangleOutcome::default()
    };
    out.negative_after = out.negative_before;
    if cfg.max_rounds == 0 || out.negative_before == 0 {
        return out;
    }
    // Moving functions and their dof blocks.
    let moving = movable_functions_below(cells, worst, movable, cfg.target);
    if moving.is_empty() {
        return out;
    }
    let (block, active_ids) = blocks_and_support(&moving, control.len(), incident);
    let active: Vec<Active> = par::map(&active_ids, |&e| {
        let cell = &cells[e as usize];
        let d = &data[e as usize];
        let rows: Vec<(u32, [DVec3; NS])> = cell
            .functions
            .iter()
            .enumerate()
            .filter(|&(_, &f)| block[f as usize] != u32::MAX)
            .map(|(r, &f)| {
                let row = &cell.operator[64 * r..64 * r + 64];
                let wf = weights[f as usize];
                let at = row_at_samples(t, row, set[e as usize]);
                let g: [DVec3; NS] = std::array::from_fn(|q| {
                    let (n, g) = at.at(q);
                    let s = &d[q];
                    wf * (g * s.w - n * s.dw) / (s.w * s.w)
                });
                (block[f as usize], g)
            })
            .collect();
        // Rows whose gradients are negligible against the element's largest leave the
        // energy (the function's tail barely moves this element).
        let size = |g: &[DVec3; NS]| g.iter().fold(0.0f64, |m, v| m.max(v.length()));
        let largest = rows.iter().fold(0.0f64, |m, (_, g)| m.max(size(g)));
        let rows: Vec<(u32, [DVec3; NS])> = rows
            .into_iter()
            .filter(|(_, g)| size(g) > PRUNE * largest)
            .collect();
        let mut grads = Vec::with_capacity(NS * rows.len());
        for q in 0..NS {
            grads.extend(rows.iter().map(|(_, g)| g[q].as_vec3().to_array()));
        }
        let mut h = [0.0; 3];
        for s in d {
            for (k, hk) in h.iter_mut().enumerate() {
                *hk += s.j.col(k).length() / NS as f64;
            }
        }
        let longest = h.iter().fold(0.0f64, |m, &v| m.max(v));
        let inv_h = h.map(|v| 1.0 / v.max(MIN_ASPECT * longest).max(f64::MIN_POSITIVE));
        Active {
            blocks: rows.iter().map(|r| r.0).collect(),
            grads,
            j0: std::array::from_fn(|q| d[q].j),
            inv_h,
        }
    });
    out.moving = moving.len() as u64;
    out.active = active.len() as u64;
    // Dof unit: the mean reference length (L-BFGS's first step is one unit).
    let unit = {
        let s: f64 = active
            .iter()
            .map(|a| a.inv_h.iter().map(|v| 1.0 / v).sum::<f64>() / 3.0)
            .sum();
        let u = s / active.len() as f64;
        if u > 0.0 && u.is_finite() {
            u
        } else {
            1.0
        }
    };
    let n_dofs = 3 * moving.len();
    // The control net's virtual hexes around the moving nodes join the energy, so the net
    // stays untangled where it moves (its corners are linear in the node positions too).
    let net_weight = cfg.net_weight;
    let net_terms = net.filter(|_| net_weight > 0.0).map(|n| {
        let topo = n.topology;
        let pos0 = n.positions(control);
        let mut net_block = vec![u32::MAX; topo.n_nodes];
        let mut vh: Vec<u32> = Vec::new();
        for (d, &f) in moving.iter().enumerate() {
            if let Some(&i) = n.net_index.get(f as usize) {
                if let Some(b) = net_block.get_mut(i as usize) {
                    *b = d as u32;
                    vh.extend_from_slice(topo.node_vhexes(i));
                }
            }
        }
        vh.sort_unstable();
        vh.dedup();
        let sizes = reference_sizes(topo, &pos0);
        (topo, pos0, net_block, vh, sizes)
    });
    let eval = |x: &[f64], eps: f64, g: Option<&mut [f64]>| -> (f64, f64, f64, [u64; 2], f64) {
        let with_grad = g.is_some();
        let terms = par::map(&active, |a| {
            element_energy(a, x, unit, eps, cfg.theta, with_grad)
        });
        let net_eval = net_terms
            .as_ref()
            .map(|(topo, pos0, net_block, vh, sizes)| {
                let mut pos = pos0.clone();
                for (i, &b) in net_block.iter().enumerate() {
                    if b != u32::MAX {
                        let o = 3 * b as usize;
                        pos[i] += unit * DVec3::new(x[o], x[o + 1], x[o + 2]);
                    }
                }
                par::map(vh, |&v| {
                    let v = v as usize;
                    vhex_energy(&topo.vhex.positions(v, &pos), sizes[v], eps, cfg.theta)
                })
            });
        let mut e = 0.0;
        let mut dmin = f64::INFINITY;
        let mut worst = f64::INFINITY;
        let mut neg = 0u64;
        let mut dets: Vec<f64> = Vec::with_capacity(terms.len());
        for t in &terms {
            e += t.0;
            dmin = dmin.min(t.2);
            worst = worst.min(t.3);
            neg += u64::from(t.2 <= 0.0 || t.2.is_nan());
            dets.push(t.2);
        }
        let mut net_neg = 0u64;
        for t in net_eval.iter().flatten() {
            e += net_weight * t.0;
            dmin = dmin.min(t.2);
            net_neg += u64::from(t.2 <= 0.0 || t.2.is_nan());
            dets.push(t.2);
        }
        let robust = robust_det(dmin, (neg + net_neg) as usize, || dets);
        if let Some(g) = g {
            g.iter_mut().for_each(|v| *v = 0.0);
            for (a, t) in active.iter().zip(&terms) {
                for (d, gr) in a.blocks.iter().zip(&t.1) {
                    let o = 3 * *d as usize;
                    let gr = unit * *gr;
                    g[o] += gr.x;
                    g[o + 1] += gr.y;
                    g[o + 2] += gr.z;
                }
            }
            if let (Some((topo, _, net_block, vh, _)), Some(ts)) = (&net_terms, &net_eval) {
                for (&v, t) in vh.iter().zip(ts) {
                    for (c, gc) in t.1.iter().enumerate() {
                        for &(m, w) in topo.vhex.corner(v as usize, c) {
                            let b = net_block[m as usize];
                            if b != u32::MAX {
                                let o = 3 * b as usize;
                                let gr = (net_weight * unit * w) * *gc;
                                g[o] += gr.x;
                                g[o + 1] += gr.y;
                                g[o + 2] += gr.z;
                            }
                        }
                    }
                }
            }
        }
        (e, dmin, robust, [neg, net_neg], worst)
    };
    let mut x = vec![0.0; n_dofs];
    let (_, dmin0, _, neg0, worst0) = eval(&x, 1.0, None);
    let mut eps = initial_eps(dmin0);
    let lb = LbfgsConfig {
        max_iterations: cfg.iterations,
        ..LbfgsConfig::default()
    };
    // Negative elements outside the active set stay as they are.
    let outside = out.negative_before - neg0[0];
    // The best round: fewest negative Bézier elements plus negative net virtual hexes, then
    // the highest worst sample.
    let key = |n: [u64; 2]| n[0] + n[1];
    let mut best = (neg0, worst0, x.clone());
    // The best count after every round (index 0: the start).
    let mut best_counts = vec![key(neg0)];
    for _ in 0..cfg.max_rounds {
        let (e_prev, ..) = eval(&x, eps, None);
        let r = lbfgs::minimize(&mut x, |xs, g| eval(xs, eps, Some(g)).0, &lb);
        out.rounds += 1;
        out.iterations += u64::from(r.iterations);
        let (e, _, robust, neg, worst) = eval(&x, eps, None);
        let better = key(neg) < key(best.0);
        if better || (key(neg) == key(best.0) && worst > best.1) {
            best = (neg, worst, x.clone());
        }
        best_counts.push(key(best.0));
        // Over the last `patience` rounds the best count has not fallen at all, or not to
        // half.
        let now = key(best.0);
        let slow = best_counts
            .len()
            .checked_sub(1 + cfg.patience as usize)
            .is_some_and(|r| best_counts[r] == now || 2 * now > best_counts[r]);
        if key(neg) == 0 || slow {
            break;
        }
        eps = next_eps(e, e_prev, robust, eps);
    }
    for (d, &f) in moving.iter().enumerate() {
        let o = 3 * d;
        control[f as usize] += unit * DVec3::new(best.2[o], best.2[o + 1], best.2[o + 2]);
    }
    out.negative_after = outside + best.0[0];
    out
}

#[cfg(test)]
mod tests {
    use super::super::optimize::row_at;
    use super::super::optimize::tests::{corner, lattice};
    use super::*;

    fn settings() -> SplineUntangle {
        SplineUntangle {
            max_rounds: 100,
            iterations: 30,
            theta: 0.1,
            target: 0.2,
            patience: 10,
            net_weight: 0.0,
        }
    }

    fn worst_sample(operator: &[f64], functions: &[u32], control: &[DVec3]) -> f64 {
        let t = table();
        let cell = SplineCell {
            functions,
            operator,
        };
        element_samples(&t, &cell, 0, &[1.0; 64], control)
            .iter()
            .map(|s| scaled_jacobian(s.j))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn a_folded_element_is_untangled_with_its_corners_fixed() {
        let (functions, operator, mut control) = lattice();
        // Two points pulled through the element: it folds near two corners.
        control[1].x = -0.6;
        control[62].z = 1.7;
        let start = control.clone();
        assert!(worst_sample(&operator, &functions, &control) < 0.0);
        let cells = [SplineCell {
            functions: &functions,
            operator: &operator,
        }];
        let incident: Vec<Vec<(u32, u32)>> = (0..64).map(|r| vec![(0, r)]).collect();
        let movable: Vec<bool> = (0..64).map(|n| !corner(n)).collect();
        let out = untangle_control_points(
            &cells,
            &[1.0; 64],
            &mut control,
            &movable,
            &incident,
            None,
            &settings(),
        );
        assert_eq!(out.negative_before, 1, "{out:?}");
        assert_eq!(out.negative_after, 0, "{out:?}");
        assert!(
            out.rounds >= 1 && out.moving == 56 && out.active == 1,
            "{out:?}"
        );
        assert!(worst_sample(&operator, &functions, &control) > 0.0);
        for n in (0..64).filter(|&n| corner(n)) {
            assert_eq!(control[n], start[n], "fixed control point {n} moved");
        }
    }

    #[test]
    fn a_positive_element_is_not_touched() {
        let (functions, operator, mut control) = lattice();
        control[21] += DVec3::new(0.05, -0.03, 0.02);
        let start = control.clone();
        let cells = [SplineCell {
            functions: &functions,
            operator: &operator,
        }];
        let incident: Vec<Vec<(u32, u32)>> = (0..64).map(|r| vec![(0, r)]).collect();
        let out = untangle_control_points(
            &cells,
            &[1.0; 64],
            &mut control,
            &[true; 64],
            &incident,
            None,
            &settings(),
        );
        assert_eq!((out.rounds, out.negative_after), (0, 0));
        assert_eq!(control, start);
    }

    #[test]
    fn the_energy_gradient_matches_finite_differences() {
        let (functions, operator, mut control) = lattice();
        control[1].x = -0.2;
        control[42] += DVec3::new(0.1, 0.2, -0.1);
        let t = table();
        let cell = SplineCell {
            functions: &functions,
            operator: &operator,
        };
        let d = element_samples(&t, &cell, 0, &[1.0; 64], &control);
        // Three moving functions, blocks 0..3.
        let moving = [1usize, 21, 42];
        let grads: Vec<[DVec3; NS]> = moving
            .iter()
            .map(|&f| {
                let row = &operator[64 * f..64 * f + 64];
                std::array::from_fn(|q| {
                    let (n, g) = row_at(&t, row, q);
                    (g * d[q].w - n * d[q].dw) / (d[q].w * d[q].w)
                })
            })
            .collect();
        let mut flat = Vec::new();
        for q in 0..NS {
            flat.extend(grads.iter().map(|g| g[q].as_vec3().to_array()));
        }
        let a = Active {
            blocks: vec![0, 1, 2],
            grads: flat,
            j0: std::array::from_fn(|q| d[q].j),
            inv_h: [3.0, 3.0, 3.0],
        };
        let x = [0.01, -0.02, 0.03, 0.0, 0.01, -0.01, 0.02, 0.0, 0.01];
        let (_, g, _, _) = element_energy(&a, &x, 0.5, 1.0, 0.1, true);
        for (k, gk) in g.iter().enumerate() {
            for c in 0..3 {
                let h = 1e-6;
                let mut xp = x;
                let mut xm = x;
                xp[3 * k + c] += h;
                xm[3 * k + c] -= h;
                let fp = element_energy(&a, &xp, 0.5, 1.0, 0.1, false).0;
                let fm = element_energy(&a, &xm, 0.5, 1.0, 0.1, false).0;
                // The analytic gradient is per unit displacement: dE/dx = unit · dE/dδ.
                let fd = (fp - fm) / (2.0 * h);
                let an = 0.5 * gk.to_array()[c];
                assert!(
                    (fd - an).abs() <= 1e-5 * an.abs().max(1.0),
                    "block {k} axis {c}: {fd} vs {an}"
                );
            }
        }
    }
}
