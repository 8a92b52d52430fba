//! Lattice untangling: the joint untangling of [`super::untangle`] for the few elements the
//! certificate leaves unproven after the sample-based passes, with each element of the
//! region sampled on a dense lattice instead of at its [`super::optimize::NS`] samples.
//!
//! # Why
//! The passes see an element at 48 samples plus 8 witness points. On the bundled bunny a
//! cluster of 21 Bézier elements at an irregular zone of the pillow layer ends positive at
//! every Gauss point while a quarter of a dense lattice of one of them is negative; more
//! passes move the fold between the samples (29 → 43 → 52 → 30 elements not certified) and
//! the certificate repair ([`super::repair`]), one control point at a time, stalls at 20.
//!
//! # Method
//! Moving functions: the movable functions of the failing elements and, with [`Slide`], their
//! boundary copies too (each in the tangent plane of the input mesh at it, the boundary
//! surface held on the mesh by a normal-shift term). Active elements: every element in the
//! support of a moving function whose row there is not negligible. Each active element is
//! sampled on a lattice of [`LATTICE_INSET`, 1 − `LATTICE_INSET`]³ (`per_axis³` points, a
//! failing element `per_axis_failing³`; off the zero-weight faces), a failing element also at
//! its certificate witnesses ([`super::jacobian::witnesses`]). The Jacobian at a sample is
//! linear in the control points (`J(s) = Σ_A C_A ∇R_A(s)ᵀ`, `R_A` independent of them), and
//! the energy `Σ (τ − sj)^p` (`exponent` p, 2 in the stage) over the samples whose scaled
//! Jacobian `sj` is below the target τ (scale-free and bounded, so one badly folded sample
//! cannot outweigh the rest; a shape energy over all samples of thousands of active
//! elements left the fold in place on the bunny) is minimised jointly with L-BFGS (restarted up to `max_rounds` times). The run
//! with the fewest elements negative at a sample (then the highest worst sample) is the
//! candidate; it is kept only if, with the certificate at `depth`, fewer active elements
//! fail than before (a few may lose their certificate while more gain one). Otherwise the
//! elements the candidate leaves failing gain the witnesses of the candidate and the round
//! is repeated from where it started; outer rounds stop when the witnesses stop growing, no
//! element fails, or after `outer_rounds`.
//!
//! # Where it stops (bundled bunny, the passes' 29 failing elements)
//! 7–15 are left with every setting tried (p = 4; every control point movable, with and
//! without the surface term; 16³ lattices and 8 outer rounds), all in T-mesh elements
//! 7149 and 7152 (reconciled zone, pillow layer) and their neighbours; only every point
//! free without the surface term on 16³ lattices leaves none proven inverted, with the
//! boundary off the mesh there (ARCHITECTURE.md "Where the passes stop short"). The dense
//! minima lie on the Bézier elements' faces; the basis gradients keep full rank (ratio
//! ≥ 0.03, `examples/fold_sites`).
//!
//! Determinism: per-element terms in parallel into arrays, summed in element order; the
//! L-BFGS iteration is sequential.

use glam::{DMat3, DVec3};

use super::fidelity::{bounds_of, TriangleGrid};
use super::fit_boundary::{boundary_rows, TargetMesh};
use super::jacobian::{scaled_jacobian, witnesses};
use super::optimize::{incidence, SplineCell};
use super::untangle::blocks_and_support;
use crate::math::bernstein::cubic_with_derivative;
use crate::math::lbfgs::{self, LbfgsConfig};
use crate::par;

/// Distance of the lattice's outer planes from the element's faces (parametric).
pub const LATTICE_INSET: f64 = 0.002;

/// Rows whose largest basis gradient is below this fraction of the element's largest are
/// left out (as in [`super::untangle`]); an element left with none is not active.
const PRUNE: f64 = 2e-2;

/// Witness points per failing element added to its lattice per outer round.
pub const LATTICE_WITNESSES: usize = 16;

/// Parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeUntangle {
    /// Lattice points per parametric axis (at least 2).
    pub per_axis: usize,
    /// Lattice points per axis of the failing elements themselves.
    pub per_axis_failing: usize,
    /// L-BFGS runs (restarts) per outer round.
    pub max_rounds: u32,
    /// L-BFGS iterations per run.
    pub iterations: u32,
    /// Outer rounds (lattice untangling, certificate, witnesses).
    pub outer_rounds: u32,
    /// Certificate depth (`jacobians.certificate_depth`).
    pub depth: u32,
    /// Penalty target τ > 0: the energy is Σ (τ − sj)^p over the samples whose scaled
    /// Jacobian sj is below τ.
    pub penalty: f64,
    /// The exponent p ≥ 2 of the penalty: the larger, the more the worst samples dominate.
    pub exponent: i32,
}

/// Boundary copies may slide: each moves in the tangent plane of the input mesh at its
/// position (nearest triangle), and the boundary surface samples of the active elements pay
/// `weight · (n · ΔS / (tolerance · diagonal))²` for moving off it along the mesh normal.
#[derive(Debug, Clone, Copy)]
pub struct Slide<'a> {
    /// The input surface.
    pub target: TargetMesh<'a>,
    /// Weight of the surface term relative to one lattice sample's penalty.
    pub weight: f64,
    /// Normal shift (× diagonal) that costs `weight`.
    pub tolerance: f64,
}

/// What the lattice untangling did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LatticeOutcome {
    /// Elements not certified before (over all elements).
    pub failing_before: u64,
    /// After.
    pub failing_after: u64,
    /// Outer rounds run.
    pub outer_rounds: u32,
    /// Outer rounds whose result was kept.
    pub kept: u32,
    /// Moving control points (last outer round).
    pub moving: u64,
    /// Active elements (last outer round).
    pub active: u64,
    /// Active elements negative at a lattice sample after the last round's L-BFGS runs.
    pub lattice_negative: u64,
    /// The worst scaled Jacobian at their lattice samples then.
    pub lattice_worst: f64,
}

/// One active element: dof blocks of its moving rows, per sample their basis gradients
/// (sample-major, `samples × blocks.len()`) and the Jacobian at the start.
struct Active {
    blocks: Vec<u32>,
    grads: Vec<[f64; 3]>,
    j0: Vec<DMat3>,
    /// Mean Jacobian column length at the start (sets the dof unit).
    size: f64,
}

/// Per row of `cell` and per point of `points`: the rational basis gradient ∇R_r, and the
/// Jacobian at `control` per point.
pub fn basis_gradients(
    cell: &SplineCell<'_>,
    weights: &[f64],
    control: &[DVec3],
    points: &[DVec3],
) -> (Vec<Vec<DVec3>>, Vec<DMat3>) {
    let nr = cell.functions.len();
    let mut grads = vec![Vec::with_capacity(points.len()); nr];
    let mut jac = Vec::with_capacity(points.len());
    let mut n = vec![0.0; nr];
    let mut g = vec![DVec3::ZERO; nr];
    for &s in points {
        let b = [s.x, s.y, s.z].map(cubic_with_derivative);
        let (mut w, mut dw) = (0.0, DVec3::ZERO);
        for r in 0..nr {
            let row = &cell.operator[64 * r..64 * r + 64];
            let (mut v, mut d) = (0.0, DVec3::ZERO);
            for k in 0..4 {
                for j in 0..4 {
                    for i in 0..4 {
                        let m = row[i + 4 * j + 16 * k];
                        if m != 0.0 {
                            v += m * b[0].0[i] * b[1].0[j] * b[2].0[k];
                            d += m * DVec3::new(
                                b[0].1[i] * b[1].0[j] * b[2].0[k],
                                b[0].0[i] * b[1].1[j] * b[2].0[k],
                                b[0].0[i] * b[1].0[j] * b[2].1[k],
                            );
                        }
                    }
                }
            }
            let wf = weights[cell.functions[r] as usize];
            n[r] = v;
            g[r] = d;
            w += wf * v;
            dw += wf * d;
        }
        let mut j = DMat3::ZERO;
        for r in 0..nr {
            let f = cell.functions[r] as usize;
            let gr = weights[f] * (g[r] * w - n[r] * dw) / (w * w);
            let c = control[f];
            j.x_axis += c * gr.x;
            j.y_axis += c * gr.y;
            j.z_axis += c * gr.z;
            grads[r].push(gr);
        }
        jac.push(j);
    }
    (grads, jac)
}

/// The `per_axis³` lattice of [`LATTICE_INSET`, 1 − `LATTICE_INSET`]³, ξ fastest.
pub fn lattice(per_axis: usize) -> Vec<DVec3> {
    let n = per_axis.max(2);
    let t = |i: usize| LATTICE_INSET + (1.0 - 2.0 * LATTICE_INSET) * i as f64 / (n - 1) as f64;
    let mut out = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                out.push(DVec3::new(t(i), t(j), t(k)));
            }
        }
    }
    out
}

/// Whether the certificate at `depth` proves element `cell` positive at `control`.
fn certified(cell: &SplineCell<'_>, weights: &[f64], control: &[DVec3], depth: u32) -> bool {
    cell.rational(weights, control, None)
        .is_ok_and(|b| witnesses(&b, depth, 1).is_empty())
}

/// Untangles the elements `failing` (not certified at `control`) on dense lattices by moving
/// the `movable` control points of their supports jointly (module docs).
pub fn untangle_lattice(
    cells: &[SplineCell<'_>],
    weights: &[f64],
    control: &mut [DVec3],
    movable: &[bool],
    failing: &[usize],
    cfg: &LatticeUntangle,
    slide: Option<&Slide<'_>>,
) -> LatticeOutcome {
    let incident = incidence(cells, control.len());
    let grid = slide.map(|s| {
        let [lo, hi] = bounds_of(s.target.positions);
        let pad = DVec3::splat(0.1 * (hi - lo).max_element());
        TriangleGrid::new(s.target.positions, s.target.triangles, [lo - pad, hi + pad])
    });
    let normal_at = |p: DVec3| -> DVec3 {
        match (slide, &grid) {
            (Some(s), Some(g)) => {
                let (_, _, t) = g.nearest_triangle(p);
                s.target
                    .triangles
                    .get(t as usize)
                    .map(|tri| {
                        let v = tri.map(|i| s.target.positions[i as usize]);
                        (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero()
                    })
                    .unwrap_or(DVec3::ZERO)
            }
            _ => DVec3::ZERO,
        }
    };
    let base = lattice(cfg.per_axis);
    let dense = lattice(cfg.per_axis_failing);
    let mut failing: Vec<usize> = failing.to_vec();
    failing.sort_unstable();
    failing.dedup();
    let mut out = LatticeOutcome {
        failing_before: failing.len() as u64,
        failing_after: failing.len() as u64,
        ..LatticeOutcome::default()
    };
    // Per element: its certificate at the current control points, once computed.
    let mut known: Vec<Option<bool>> = vec![None; cells.len()];
    // Per failing element: its witness points so far.
    let mut extra: std::collections::BTreeMap<usize, Vec<DVec3>> = Default::default();
    for _ in 0..cfg.outer_rounds {
        if failing.is_empty() {
            break;
        }
        out.outer_rounds += 1;
        for &e in &failing {
            let pts = extra.entry(e).or_default();
            if let Ok(b) = cells[e].rational(weights, control, None) {
                for p in witnesses(&b, cfg.depth, LATTICE_WITNESSES) {
                    crate::bezier::jacobian::spaced_push(pts, p, 4 * LATTICE_WITNESSES);
                }
            }
        }
        let mut moving: Vec<u32> = failing
            .iter()
            .flat_map(|&e| cells[e].functions.iter().copied())
            .filter(|&f| movable[f as usize] || slide.is_some())
            .collect();
        moving.sort_unstable();
        moving.dedup();
        // Per moving function: the normal its moves are projected off (zero: free).
        let normals: Vec<DVec3> = par::map(&moving, |&f| {
            if movable[f as usize] {
                DVec3::ZERO
            } else {
                normal_at(control[f as usize])
            }
        });
        let (block, active_ids) = blocks_and_support(&moving, control.len(), &incident);
        out.moving = moving.len() as u64;
        out.active = active_ids.len() as u64;
        // Certificates known from an earlier round are still valid: every element whose
        // control points a kept round moved was active in it and certified after it.
        let unknown: Vec<u32> = active_ids
            .iter()
            .copied()
            .filter(|&e| known[e as usize].is_none())
            .collect();
        let fresh = par::map(&unknown, |&e| {
            certified(&cells[e as usize], weights, control, cfg.depth)
        });
        for (&e, ok) in unknown.iter().zip(fresh) {
            known[e as usize] = Some(ok);
        }
        let before_ok: Vec<bool> = active_ids
            .iter()
            .map(|&e| known[e as usize].unwrap_or(false))
            .collect();
        let snapshot = control.to_vec();
        let active: Vec<Active> = par::map(&active_ids, |&e| {
            let cell = &cells[e as usize];
            let mut points = if failing.binary_search(&(e as usize)).is_ok() {
                dense.clone()
            } else {
                base.clone()
            };
            if let Some(w) = extra.get(&(e as usize)) {
                points.extend_from_slice(w);
            }
            let (grads, j0) = basis_gradients(cell, weights, &snapshot, &points);
            let size = |g: &Vec<DVec3>| g.iter().fold(0.0f64, |m, v| m.max(v.length()));
            let largest = grads.iter().fold(0.0f64, |m, g| m.max(size(g)));
            let rows: Vec<(u32, &Vec<DVec3>)> = cell
                .functions
                .iter()
                .zip(&grads)
                .filter(|(f, g)| block[**f as usize] != u32::MAX && size(g) > PRUNE * largest)
                .map(|(f, g)| (block[*f as usize], g))
                .collect();
            let mut flat = Vec::with_capacity(points.len() * rows.len());
            for q in 0..points.len() {
                flat.extend(rows.iter().map(|(_, g)| g[q].to_array()));
            }
            let size = j0
                .iter()
                .map(|j| (j.x_axis.length() + j.y_axis.length() + j.z_axis.length()) / 3.0)
                .sum::<f64>()
                / j0.len().max(1) as f64;
            Active {
                blocks: rows.iter().map(|r| r.0).collect(),
                grads: flat,
                j0,
                size,
            }
        });
        let active: Vec<Active> = active
            .into_iter()
            .filter(|a| !a.blocks.is_empty())
            .collect();
        // The boundary surface samples of the active elements that a sliding point moves,
        // with their normals: the surface term keeps them from moving off the surface.
        let surface: Vec<(Vec<(u32, f64)>, DVec3)> = match slide {
            Some(_) => {
                let sub: Vec<SplineCell<'_>> =
                    active_ids.iter().map(|&e| cells[e as usize]).collect();
                let rows = boundary_rows(&sub, weights, 3);
                let picked: Vec<usize> = (0..rows.len())
                    .filter(|&k| {
                        rows.functions[rows.offsets[k]..rows.offsets[k + 1]]
                            .iter()
                            .any(|&f| block[f as usize] != u32::MAX)
                    })
                    .collect();
                par::map(&picked, |&k| {
                    let (a, b) = (rows.offsets[k], rows.offsets[k + 1]);
                    let entries: Vec<(u32, f64)> = rows.functions[a..b]
                        .iter()
                        .zip(&rows.coeffs[a..b])
                        .filter(|(f, _)| block[**f as usize] != u32::MAX)
                        .map(|(f, c)| (block[*f as usize], *c))
                        .collect();
                    (entries, normal_at(rows.point(k, &snapshot)))
                })
            }
            None => Vec::new(),
        };
        let surface_scale = slide.map_or(0.0, |s| {
            let l = s.tolerance * s.target.diagonal;
            s.weight / (l * l)
        });
        let unit = {
            let s: f64 = active.iter().map(|a| a.size).sum();
            let u = s / active.len().max(1) as f64;
            if u > 0.0 && u.is_finite() {
                u
            } else {
                1.0
            }
        };
        let penalty = cfg.penalty;
        let displacements = |x: &[f64]| -> Vec<DVec3> {
            normals
                .iter()
                .enumerate()
                .map(|(d, n)| {
                    let v = unit * DVec3::new(x[3 * d], x[3 * d + 1], x[3 * d + 2]);
                    v - n.dot(v) * *n
                })
                .collect()
        };
        let eval = |x: &[f64], g: Option<&mut [f64]>| -> (f64, u64, f64) {
            let with_grad = g.is_some();
            let disp = displacements(x);
            let terms = par::map(&active, |a| {
                element_energy(a, &disp, penalty, cfg.exponent, with_grad)
            });
            let shifts = par::map(&surface, |(entries, n)| {
                n.dot(
                    entries
                        .iter()
                        .map(|&(d, c)| c * disp[d as usize])
                        .sum::<DVec3>(),
                )
            });
            let (mut e, mut dmin, mut worst, mut neg) = (0.0, f64::INFINITY, f64::INFINITY, 0u64);
            for t in &terms {
                e += t.0;
                dmin = dmin.min(t.2);
                worst = worst.min(t.3);
                neg += u64::from(t.2 <= 0.0 || t.2.is_nan());
            }
            for s in &shifts {
                e += surface_scale * s * s;
            }
            if let Some(g) = g {
                let mut gd = vec![DVec3::ZERO; disp.len()];
                for (a, t) in active.iter().zip(&terms) {
                    for (d, gr) in a.blocks.iter().zip(&t.1) {
                        gd[*d as usize] += *gr;
                    }
                }
                for ((entries, n), s) in surface.iter().zip(&shifts) {
                    for &(d, c) in entries {
                        gd[d as usize] += (2.0 * surface_scale * s * c) * *n;
                    }
                }
                for (d, (gr, n)) in gd.iter().zip(&normals).enumerate() {
                    let gr = unit * (*gr - n.dot(*gr) * *n);
                    g[3 * d] = gr.x;
                    g[3 * d + 1] = gr.y;
                    g[3 * d + 2] = gr.z;
                }
            }
            (e, neg, worst)
        };
        let mut x = vec![0.0; 3 * moving.len()];
        let (_, neg0, worst0) = eval(&x, None);
        let lb = LbfgsConfig {
            max_iterations: cfg.iterations,
            ..LbfgsConfig::default()
        };
        // The run with the fewest elements negative at a sample, then the highest worst.
        let mut best = (neg0, worst0, x.clone());
        for _ in 0..cfg.max_rounds {
            let r = lbfgs::minimize(&mut x, |xs, g| eval(xs, Some(g)).0, &lb);
            let (_, neg, worst) = eval(&x, None);
            if neg < best.0 || (neg == best.0 && worst > best.1) {
                best = (neg, worst, x.clone());
            }
            if (neg == 0 && worst >= penalty) || r.iterations == 0 {
                break;
            }
        }
        for (&f, d) in moving.iter().zip(displacements(&best.2)) {
            control[f as usize] += d;
        }
        let after_ok: Vec<bool> = par::map(&active_ids, |&e| {
            certified(&cells[e as usize], weights, control, cfg.depth)
        });
        let fails = |ok: &[bool]| ok.iter().filter(|&&o| !o).count();
        out.lattice_negative = best.0;
        out.lattice_worst = best.1;
        if fails(&after_ok) >= fails(&before_ok) {
            // The elements the candidate leaves failing are sampled where it fails them
            // too, and the round starts again from the snapshot.
            let mut grew = false;
            for (&e, ok) in active_ids.iter().zip(&after_ok) {
                if *ok {
                    continue;
                }
                let e = e as usize;
                if let Ok(b) = cells[e].rational(weights, control, None) {
                    let pts = extra.entry(e).or_default();
                    for p in witnesses(&b, cfg.depth, LATTICE_WITNESSES) {
                        grew |= crate::bezier::jacobian::spaced_push(pts, p, 4 * LATTICE_WITNESSES);
                    }
                }
            }
            control.copy_from_slice(&snapshot);
            if !grew {
                break;
            }
            continue;
        }
        out.kept += 1;
        for (&e, &ok) in active_ids.iter().zip(&after_ok) {
            known[e as usize] = Some(ok);
        }
        failing = active_ids
            .iter()
            .zip(&after_ok)
            .filter(|(_, ok)| !**ok)
            .map(|(&e, _)| e as usize)
            .chain(
                failing
                    .iter()
                    .copied()
                    .filter(|e| active_ids.binary_search(&(*e as u32)).is_err()),
            )
            .collect();
        failing.sort_unstable();
        out.failing_after = failing.len() as u64;
    }
    out
}

/// Energy, gradient per block (order of `a.blocks`), smallest normalised determinant and worst
/// scaled Jacobian (∞ with `with_grad`) of one active element at displacements `x`.
fn element_energy(
    a: &Active,
    displacement: &[DVec3],
    penalty: f64,
    exponent: i32,
    with_grad: bool,
) -> (f64, Vec<DVec3>, f64, f64) {
    let n = a.blocks.len();
    let disp: Vec<DVec3> = a.blocks.iter().map(|&d| displacement[d as usize]).collect();
    let mut grad = if with_grad {
        vec![DVec3::ZERO; n]
    } else {
        Vec::new()
    };
    let (mut e, mut dmin, mut worst) = (0.0, f64::INFINITY, f64::INFINITY);
    for (q, j0) in a.j0.iter().enumerate() {
        let gs = &a.grads[q * n..q * n + n];
        let mut j = *j0;
        for (g, &d) in gs.iter().zip(&disp) {
            j.x_axis += d * g[0];
            j.y_axis += d * g[1];
            j.z_axis += d * g[2];
        }
        let jn = [j.x_axis, j.y_axis, j.z_axis];
        // sj = det / (|j0||j1||j2|) below τ, squared: ∂sj/∂j_k = cof_k / Π|j| − sj j_k / |j_k|².
        let k = [jn[1].cross(jn[2]), jn[2].cross(jn[0]), jn[0].cross(jn[1])];
        let det = jn[0].dot(k[0]);
        let l2 = jn.map(|v| v.length_squared());
        let norm = (l2[0] * l2[1] * l2[2]).sqrt();
        let sj = if norm > 0.0 { det / norm } else { -1.0 };
        let (eq, dj) = if sj < penalty && norm > 0.0 {
            let r = penalty - sj;
            let slope = f64::from(exponent) * r.powi(exponent - 1);
            let d: [DVec3; 3] =
                std::array::from_fn(|c| -slope * (k[c] / norm - sj * jn[c] / l2[c]));
            (r.powi(exponent), d)
        } else {
            (0.0, [DVec3::ZERO; 3])
        };
        e += eq;
        dmin = dmin.min(det);
        if with_grad {
            for (gr, g) in grad.iter_mut().zip(gs) {
                *gr += dj[0] * g[0] + dj[1] * g[1] + dj[2] * g[2];
            }
        } else {
            worst = worst.min(scaled_jacobian(j));
        }
    }
    (e, grad, dmin, worst)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bezier::optimize::tests::{corner, lattice as identity};

    fn settings() -> LatticeUntangle {
        LatticeUntangle {
            per_axis: 6,
            per_axis_failing: 8,
            max_rounds: 10,
            iterations: 100,
            outer_rounds: 4,
            depth: 3,
            penalty: 0.1,
            exponent: 2,
        }
    }

    /// The identity lattice with two points pulled through the element (folded near two
    /// corners): with the 8 corner points fixed, the joint lattice untangling makes it
    /// certified, and the corners stay.
    #[test]
    fn a_folded_element_is_certified_with_its_corners_fixed() {
        let (functions, operator, mut control) = identity();
        control[1].x = -0.6;
        control[62].z = 1.7;
        let cell = SplineCell {
            functions: &functions,
            operator: &operator,
        };
        assert!(!certified(&cell, &[1.0; 64], &control, 3));
        let start = control.clone();
        let movable: Vec<bool> = (0..64).map(|n| !corner(n)).collect();
        let out = untangle_lattice(
            &[cell],
            &[1.0; 64],
            &mut control,
            &movable,
            &[0],
            &settings(),
            None,
        );
        assert_eq!((out.failing_before, out.failing_after), (1, 0), "{out:?}");
        assert!(
            out.kept >= 1 && out.moving == 56 && out.active == 1,
            "{out:?}"
        );
        assert!(certified(&cell, &[1.0; 64], &control, 3));
        for n in (0..64).filter(|&n| corner(n)) {
            assert_eq!(control[n], start[n], "corner {n} moved");
        }
    }

    /// No point movable, all may slide along the plane z = 0: a fold in that plane (the
    /// point next to corner 0 pushed past it along ξ) is undone by moves within the plane
    /// only; no point's z changes.
    #[test]
    fn sliding_points_move_in_the_tangent_plane_only() {
        let (functions, operator, mut control) = identity();
        control[1].x = -0.3;
        let cell = SplineCell {
            functions: &functions,
            operator: &operator,
        };
        assert!(!certified(&cell, &[1.0; 64], &control, 3));
        let start = control.clone();
        let positions = [
            DVec3::new(-10.0, -10.0, 0.0),
            DVec3::new(10.0, -10.0, 0.0),
            DVec3::new(0.0, 10.0, 0.0),
        ];
        let triangles = [[0u32, 1, 2]];
        let slide = Slide {
            target: TargetMesh {
                positions: &positions,
                triangles: &triangles,
                diagonal: 1.0,
            },
            weight: 1.0,
            tolerance: 1e-3,
        };
        let out = untangle_lattice(
            &[cell],
            &[1.0; 64],
            &mut control,
            &[false; 64],
            &[0],
            &settings(),
            Some(&slide),
        );
        assert_eq!(out.failing_after, 0, "{out:?}");
        assert_eq!(out.moving, 64, "{out:?}");
        assert!(certified(&cell, &[1.0; 64], &control, 3));
        assert!(control.iter().zip(&start).any(|(a, b)| a != b));
        for (n, (a, b)) in control.iter().zip(&start).enumerate() {
            assert!((a.z - b.z).abs() < 1e-12, "point {n}: z {} -> {}", b.z, a.z);
        }
    }

    /// The gradient of one element's energy is the derivative of its energy (central
    /// differences) for the exponents 2 and 4, with samples below the target and above it.
    #[test]
    fn the_energy_gradient_matches_finite_differences() {
        let j0 = [
            DMat3::from_cols(
                DVec3::new(1.0, 0.2, -0.1),
                DVec3::new(0.3, 0.1, 0.4),
                DVec3::new(-0.2, 0.5, 0.05),
            ),
            DMat3::IDENTITY,
        ];
        let grads = vec![
            [0.3, -0.2, 0.7],
            [0.1, 0.4, -0.5],
            [-0.6, 0.2, 0.1],
            [0.2, 0.2, 0.3],
        ];
        let a = Active {
            blocks: vec![0, 1],
            grads,
            j0: j0.to_vec(),
            size: 1.0,
        };
        let x = [DVec3::new(0.05, -0.02, 0.03), DVec3::new(-0.04, 0.01, 0.02)];
        for exponent in [2, 4] {
            let (e, g, _, _) = element_energy(&a, &x, 0.5, exponent, true);
            assert!(e > 0.0);
            for (b, gb) in g.iter().enumerate() {
                for k in 0..3 {
                    let h = 1e-6;
                    let shifted = |t: f64| {
                        let mut y = x;
                        y[b][k] += t;
                        element_energy(&a, &y, 0.5, exponent, false).0
                    };
                    let fd = (shifted(h) - shifted(-h)) / (2.0 * h);
                    assert!(
                        (fd - gb[k]).abs() < 1e-6 * (1.0 + fd.abs()),
                        "p {exponent} block {b} axis {k}: {fd} against {}",
                        gb[k]
                    );
                }
            }
        }
    }
}
