//! Worst-Jacobian node optimisation (paper §3.3: "for each node we find an optimal position
//! which maximizes the worst Jacobian"), exact per node by a small LP.
//!
//! For node `x` every corner of an adjacent (virtual) hex that depends on it has an affine
//! determinant `J_k(x0 + u) = g_k · u + h_k` ([`super::virtual_hex`] proves it). With the
//! current edge-length product `ŝ_k` as normaliser the node problem
//! `max t  s.t. g_k · u + h_k ≥ t ŝ_k,  |u_i| ≤ δ` is solved exactly by
//! [`crate::math::lp::max_min_ratio`] (in the node's tangent frame for `Surface`/`Curve`
//! nodes, whose result is then mapped back by [`NodeConstraint::project`]). The true worst
//! corner scaled Jacobian at the LP point is compared with the current one; the move is kept
//! only if it improves by more than [`OptimizeConfig::min_gain`], otherwise the box halves
//! (at most [`OptimizeConfig::max_shrinks`] times) — a sequential LP with trust region. The
//! initial half-width is `δ = trust_box · ℓ`, `ℓ` the shortest moving edge at the node.
//!
//! Two refinements, both measured on perturbed grids:
//! * untangled neighbourhoods use by default the first-order model of the true scaled
//!   Jacobians ([`LpModel::Linearised`]) instead of frozen normalisers
//!   ([`LpModel::FrozenNormaliser`], the literal form above), whose fixed point is not the
//!   true max–min;
//! * tangled neighbourhoods (local worst ≤ 0) solve the literal frozen-normaliser LP, with the
//!   trust box scaled by the *mean* moving edge length (with the shortest one, steps shrink
//!   with a collapsing edge and the corner converges to det → 0⁻ instead of flipping), and
//!   also accept a move that improves the LP objective `min_k J_k(x)/ŝ_k` while not lowering
//!   the true local worst (the true worst alone stalls where an inverted corner "improves" by
//!   stretching; accepting on the LP objective alone let the global worst jump to −0.9).
//!   A common normaliser `L³` (max–min determinant) was tried and untangled less.
//!
//! Nodes are processed by colour classes ([`QualityTopology::colours`]): nodes of one class
//! share no virtual hex, so they are optimised in parallel with results identical to any
//! sequential order; classes run one after the other (Gauss–Seidel). A node is skipped while
//! nothing in its neighbourhood moved since its last failed attempt (its LP would be the
//! same). Sweeps repeat until no node moves, or the mesh is untangled (worst > 0) and the
//! worst element quality improved by less than [`OptimizeConfig::tolerance`] over the last
//! [`OptimizeConfig::patience`] sweeps, or [`OptimizeConfig::max_sweeps`]. (A tangled mesh
//! is exempt from the tolerance stop: on bunny_4833 the untangler's remainder of 10 inverted
//! elements went to 0 in 39 sweeps, but stopping after 3 flat sweeps left 8.)
//!
//! Guard: a move is rejected (and the box halved) if it turns a corner that was positive
//! into a non-positive one, so the optimiser never adds inverted corners to what the
//! untangler left (without it, the max–min of a tangled neighbourhood traded positive
//! corners for the worst one: fish_2674 went from 57 to 2,039 inverted elements).

use glam::DVec3;

use super::smooth::tangential;
use super::{check, NodeConstraint, NodeMotion, QualityError, QualityReport, QualityTopology};
use crate::math::jacobian::scaled_from_edges;
use crate::math::lp::{max_min_ratio, RatioConstraint};
use crate::par;
use crate::quality::virtual_hex::corner_affine;

/// Optimisation parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizeConfig {
    /// Maximum sweeps over all nodes. Default 100 (badly tangled perturbed grids still
    /// improved after 40).
    pub max_sweeps: u32,
    /// Stop (once untangled) when the worst element quality improved by less than this over
    /// the last [`OptimizeConfig::patience`] sweeps. Default 1e-4.
    pub tolerance: f64,
    /// Sweeps over which [`OptimizeConfig::tolerance`] is measured. Default 3 (the worst
    /// element often waits a sweep for its neighbours to move).
    pub patience: u32,
    /// Successful sequential-LP steps per node and sweep (each re-linearised where the last
    /// one ended). Default 1: greedy full per-node optimisation stalls the non-smooth
    /// max–min (nodes settle on kinks their neighbours cannot leave); single trust-box steps
    /// reached higher worst values on perturbed grids.
    pub node_steps: u32,
    /// Initial trust-box half-width as a fraction of the shortest moving edge at the node.
    /// Default 0.25 (keeps the frozen normaliser ŝ within a factor ≈ 2 of the truth).
    pub trust_box: f64,
    /// Box halvings per node and sweep before giving up. Default 4.
    pub max_shrinks: u32,
    /// Minimum improvement of a node's local worst scaled Jacobian for a move to be kept.
    /// Default 1e-9 (rounding level; prevents ping-pong between equal optima).
    pub min_gain: f64,
    /// LP model of untangled neighbourhoods (tangled ones always use
    /// [`LpModel::FrozenNormaliser`]). Default [`LpModel::Linearised`].
    pub model: LpModel,
    /// Further attempts of `optimize_quality` when untangling and optimisation from the
    /// smoothed positions leave inverted elements, in this order until one leaves none: from
    /// the pillowed (unsmoothed) positions; from the smoothed positions with the other
    /// [`super::UntangleConfig::boundary`] mode (copies fixed instead of sliding, by
    /// default); from the pillowed positions with the other mode. The better result is
    /// kept (fewer inverted elements, then the higher worst value). Default 3 (all): where
    /// the untangler ends depends on where it starts and on which nodes move, and no one
    /// start wins on every mesh (inverted elements after the attempts: hand 4, 0; homer 2,
    /// 125, 0; fish_2674 5, 2, 44, 0; README "Status").
    /// Range 0..=3.
    pub retries: u32,
    /// No retry when the first attempt leaves more than this fraction of the elements
    /// inverted (a retry costs a whole attempt, and on meshes that far from untangled none
    /// reached zero: armadillo 8.1 %, sword 2.7 %). Default 0.01. Range [0, 1].
    pub retry_max_fraction: f64,
    /// When the kept attempt leaves no inverted element but its worst scaled Jacobian is
    /// below this, `optimize_quality` runs one more attempt (from the kept one's start and
    /// boundary mode) with boundary copies allowed nearer their seams
    /// ([`OptimizeConfig::retry_seam_margin`] instead of
    /// [`crate::quality::surface::SEAM_MARGIN`]) and keeps the better. The margin that keeps
    /// copies off their seams on most meshes holds some away from where they need to be
    /// (fandisk: worst 0.011 with 0.5, 0.284 with 0.25). Default 0.1; 0 never retries.
    /// Range [0, 1].
    #[serde(default = "default_retry_below")]
    pub retry_below: f64,
    /// The seam margin of that attempt (fraction of a copy's home distance from its seam it
    /// keeps). Default 0.25. Range [0, 0.5].
    #[serde(default = "default_retry_seam_margin")]
    pub retry_seam_margin: f64,
    /// Whether `optimize_quality` may end with inverted elements. Default false: it fails with
    /// [`QualityError::TmeshInverted`] (exit code 1, nothing written), since a T-mesh with a
    /// negative Jacobian is not analysis-suitable; true keeps the result with the
    /// `tmesh_inverted` diagnostic (for inspecting where the map folds, and for tests that
    /// cut the optimisation short). Of the 19 test meshes sword and armadillo end inverted
    /// (README "Status"). The same switch holds for the spline: with it false,
    /// `certify_jacobians` fails with [`crate::tspline::TSplineError::BezierInverted`] when a
    /// Bézier element is proven inverted or negative at a Gauss point (an inverted T-mesh
    /// gives an inverted spline, so one switch keeps both for inspection).
    #[serde(default)]
    pub allow_inverted: bool,
}

/// Which LP a node solves when its neighbourhood is untangled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LpModel {
    /// `max t s.t. J_k(x) ≥ t ŝ_k`: exact determinants, normalisers frozen at the current
    /// edge-length products. Exact for untangling; as a quality model it favours stretched
    /// corners, so its fixed point is not the max–min of the true scaled Jacobian.
    FrozenNormaliser,
    /// `max t s.t. J_s,k(x0) + ∇J_s,k · (x − x0) ≥ t`: the first-order model of the true
    /// scaled Jacobians (∇J_s = g/ŝ − J_s Σ β_i e_i/|e_i|², exact g); with the trust box this
    /// is a standard sequential LP for the minimax and converges to a stationary point of the
    /// true worst scaled Jacobian.
    Linearised,
}

fn default_retry_below() -> f64 {
    OptimizeConfig::paper_defaults().retry_below
}

fn default_retry_seam_margin() -> f64 {
    OptimizeConfig::paper_defaults().retry_seam_margin
}

impl OptimizeConfig {
    /// The defaults (see the field docs).
    pub fn paper_defaults() -> Self {
        OptimizeConfig {
            max_sweeps: 100,
            tolerance: 1e-4,
            patience: 3,
            node_steps: 1,
            trust_box: 0.25,
            max_shrinks: 4,
            min_gain: 1e-9,
            model: LpModel::Linearised,
            retries: 3,
            retry_max_fraction: 0.01,
            retry_below: 0.1,
            retry_seam_margin: 0.25,
            allow_inverted: false,
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), QualityError> {
        check(
            "optimize.tolerance",
            self.tolerance,
            (0.0..=1.0).contains(&self.tolerance),
            "0 <= tolerance <= 1",
        )?;
        check(
            "optimize.trust_box",
            self.trust_box,
            self.trust_box > 0.0 && self.trust_box <= 1.0,
            "0 < trust_box <= 1",
        )?;
        check(
            "optimize.min_gain",
            self.min_gain,
            (0.0..=1.0).contains(&self.min_gain),
            "0 <= min_gain <= 1",
        )?;
        check(
            "optimize.max_sweeps",
            f64::from(self.max_sweeps),
            self.max_sweeps <= 100_000,
            "at most 100000",
        )?;
        check(
            "optimize.node_steps",
            f64::from(self.node_steps),
            (1..=100).contains(&self.node_steps),
            "1 <= node_steps <= 100",
        )?;
        check(
            "optimize.patience",
            f64::from(self.patience),
            (1..=1000).contains(&self.patience),
            "1 <= patience <= 1000",
        )?;
        check(
            "optimize.retries",
            f64::from(self.retries),
            self.retries <= 3,
            "at most 3",
        )?;
        check(
            "optimize.retry_max_fraction",
            self.retry_max_fraction,
            (0.0..=1.0).contains(&self.retry_max_fraction),
            "0 <= retry_max_fraction <= 1",
        )?;
        check(
            "optimize.retry_below",
            self.retry_below,
            (0.0..=1.0).contains(&self.retry_below),
            "0 <= retry_below <= 1",
        )?;
        check(
            "optimize.retry_seam_margin",
            self.retry_seam_margin,
            (0.0..=0.5).contains(&self.retry_seam_margin),
            "0 <= retry_seam_margin <= 0.5",
        )?;
        check(
            "optimize.max_shrinks",
            f64::from(self.max_shrinks),
            self.max_shrinks <= 30,
            "at most 30",
        )
    }
}

/// What the optimiser did.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OptimizeReport {
    /// Statistics before.
    pub before: QualityReport,
    /// Statistics after.
    pub after: QualityReport,
    /// Sweeps run.
    pub sweeps: u32,
    /// Worst element quality after each sweep.
    pub worst_per_sweep: Vec<f64>,
    /// Node moves kept.
    pub accepted: u64,
    /// LPs solved.
    pub lp_solves: u64,
    /// LPs the solver gave up on (numerically singular basis); the node stays.
    pub lp_failures: u64,
}

#[derive(Default, Clone, Copy)]
struct NodeOutcome {
    moved_to: Option<DVec3>,
    solves: u32,
    failures: u32,
}

/// One sequential-LP step of one node (module docs).
fn node_step<C: NodeConstraint + ?Sized>(
    topo: &QualityTopology,
    pos: &[DVec3],
    node: u32,
    x0: DVec3,
    constraint: &C,
    cfg: &OptimizeConfig,
) -> NodeOutcome {
    let mut out = NodeOutcome::default();
    let motion = constraint.motion(node);
    if motion == NodeMotion::Fixed {
        return out;
    }
    let frame = match motion {
        NodeMotion::Free => glam::DMat3::IDENTITY,
        _ => constraint.frame(node, x0),
    };
    // Per dependent corner: exact determinant gradient g, value h, length product s, and the
    // first-order gradient of the scaled Jacobian.
    let mut corners: Vec<(DVec3, f64, f64, DVec3)> = Vec::new();
    let mut ell = f64::INFINITY;
    let (mut len_sum, mut len_count) = (0.0, 0u32);
    // The current local worst (equal to `topo.local_worst(pos, node, x0)`: same corners).
    let mut before = f64::INFINITY;
    // Which dependent corners are positive now (in visiting order): a move may not invert one.
    let mut positive: Vec<bool> = Vec::new();
    topo.for_each_dependent_corner(pos, node, x0, |e, beta| {
        let q = scaled_from_edges(e[0], e[1], e[2]);
        before = before.min(q);
        positive.push(q > 0.0);
        let (g, h) = corner_affine(e, beta);
        let lens = e.map(DVec3::length);
        for i in 0..3 {
            if beta[i] != 0.0 {
                ell = ell.min(lens[i]);
                len_sum += lens[i];
                len_count += 1;
            }
        }
        corners.push((g, h, lens[0] * lens[1] * lens[2], {
            let mut dlog = DVec3::ZERO;
            for i in 0..3 {
                if beta[i] != 0.0 && lens[i] > 0.0 {
                    dlog += beta[i] * e[i] / (lens[i] * lens[i]);
                }
            }
            dlog
        }));
    });
    if corners.is_empty() || !(ell > 0.0 && ell.is_finite()) {
        return out;
    }
    let floor = (1e-6 * ell).powi(3);
    for c in &mut corners {
        c.2 = c.2.max(floor);
    }
    debug_assert_eq!(before, topo.local_worst(pos, node, x0));
    let tangled = before <= 0.0;
    let mean_len = len_sum / f64::from(len_count.max(1));
    let ft = frame.transpose();
    let cons: Vec<RatioConstraint> = corners
        .iter()
        .map(|&(g, h, s, dlog)| {
            if tangled || cfg.model == LpModel::FrozenNormaliser {
                RatioConstraint { g: ft * g, h, s }
            } else {
                // J_s(x0 + u) ≈ J + u · (g/s − J ∇log s).
                let j = h / s;
                RatioConstraint {
                    g: ft * (g / s - j * dlog),
                    h: j,
                    s: 1.0,
                }
            }
        })
        .collect();
    // The LP's own objective, exact for any x since J_k is affine (module docs).
    let model = |x: DVec3| {
        corners
            .iter()
            .map(|&(g, h, s, _)| (g.dot(x - x0) + h) / s)
            .fold(f64::INFINITY, f64::min)
    };
    let model_before = model(x0);
    let mut delta = cfg.trust_box * if tangled { mean_len } else { ell };
    for _ in 0..=cfg.max_shrinks {
        let w = match motion {
            NodeMotion::Free => DVec3::splat(delta),
            NodeMotion::Surface => DVec3::new(delta, delta, 0.0),
            NodeMotion::Curve => DVec3::new(delta, 0.0, 0.0),
            NodeMotion::Fixed => DVec3::ZERO,
        };
        out.solves += 1;
        let Ok(sol) = max_min_ratio(&cons, DVec3::ZERO, w) else {
            out.failures += 1;
            return out;
        };
        let d = tangential(constraint, motion, node, x0, frame * sol.x);
        let x = if motion == NodeMotion::Free {
            Some(x0 + d)
        } else {
            constraint.project(node, x0, x0 + d)
        };
        if let Some(x) = x.filter(|x| x.is_finite() && *x != x0) {
            let mut after = f64::INFINITY;
            let mut inverts = false;
            let mut k = 0;
            topo.for_each_dependent_corner(pos, node, x, |e, _| {
                let q = scaled_from_edges(e[0], e[1], e[2]);
                after = after.min(q);
                inverts |= positive.get(k).copied().unwrap_or(false) && q <= 0.0;
                k += 1;
            });
            if inverts {
                delta *= 0.5;
                continue;
            }
            let better = after > before + cfg.min_gain
                || (tangled && after >= before && model(x) > model_before + cfg.min_gain);
            if better {
                out.moved_to = Some(x);
                return out;
            }
        }
        delta *= 0.5;
    }
    out
}

/// Up to [`OptimizeConfig::node_steps`] successful steps of one node, each re-linearised at
/// the point the previous one reached.
fn optimise_node<C: NodeConstraint + ?Sized>(
    topo: &QualityTopology,
    pos: &[DVec3],
    node: u32,
    constraint: &C,
    cfg: &OptimizeConfig,
) -> NodeOutcome {
    let mut total = NodeOutcome::default();
    let mut x = pos[node as usize];
    for _ in 0..cfg.node_steps.max(1) {
        let o = node_step(topo, pos, node, x, constraint, cfg);
        total.solves += o.solves;
        total.failures += o.failures;
        let Some(y) = o.moved_to else { break };
        total.moved_to = Some(y);
        x = y;
    }
    total
}

/// Optimises `pos` in place (module docs).
pub fn optimize<C: NodeConstraint + ?Sized>(
    topo: &QualityTopology,
    pos: &mut [DVec3],
    constraint: &C,
    cfg: &OptimizeConfig,
) -> Result<OptimizeReport, QualityError> {
    optimize_with_progress(topo, pos, constraint, cfg, &crate::progress::NoProgress)
}

/// [`optimize`], ticking `progress` once per sweep (of at most
/// [`OptimizeConfig::max_sweeps`]).
pub fn optimize_with_progress<C: NodeConstraint + ?Sized>(
    topo: &QualityTopology,
    pos: &mut [DVec3],
    constraint: &C,
    cfg: &OptimizeConfig,
    progress: &dyn crate::progress::Progress,
) -> Result<OptimizeReport, QualityError> {
    cfg.validate()?;
    topo.check_positions(pos)?;
    let before = topo.vhex.report(pos);
    let mut report = OptimizeReport {
        before: before.clone(),
        after: before.clone(),
        sweeps: 0,
        worst_per_sweep: Vec::new(),
        accepted: 0,
        lp_solves: 0,
        lp_failures: 0,
    };
    // A node is active when its neighbourhood changed since its last attempt; an inactive
    // node would solve the same problem again and fail again.
    let mut active = vec![true; topo.n_nodes];
    let mut history = vec![before.worst];
    progress.start("optimise: sweeps", u64::from(cfg.max_sweeps));
    for _ in 0..cfg.max_sweeps {
        progress.inc(1);
        let accepted_before = report.accepted;
        for class in &topo.colours {
            let todo: Vec<u32> = class
                .iter()
                .copied()
                .filter(|&n| active[n as usize])
                .collect();
            let cur: &[DVec3] = pos;
            let outcomes = par::map(&todo, |&node| {
                optimise_node(topo, cur, node, constraint, cfg)
            });
            for &node in &todo {
                active[node as usize] = false;
            }
            for (&node, o) in todo.iter().zip(&outcomes) {
                report.lp_solves += u64::from(o.solves);
                report.lp_failures += u64::from(o.failures);
                if let Some(x) = o.moved_to {
                    pos[node as usize] = x;
                    report.accepted += 1;
                    for &v in topo.node_vhexes(node) {
                        for other in topo.vhex.nodes(v as usize) {
                            active[other as usize] = true;
                        }
                    }
                }
            }
        }
        report.sweeps += 1;
        let now = topo.worst(pos);
        report.worst_per_sweep.push(now);
        history.push(now);
        let window = cfg.patience.max(1) as usize;
        let stalled =
            history.len() > window && now - history[history.len() - 1 - window] < cfg.tolerance;
        if report.accepted == accepted_before || (now > 0.0 && stalled) {
            break;
        }
    }
    progress.finish();
    report.after = topo.vhex.report(pos);
    Ok(report)
}
