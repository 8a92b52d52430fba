//! Global untangling of the T-mesh before the per-node max–min optimisation: the
//! regularised shape energy of Garanzha, Kaporin, Kudryavtseva, Protais, Ray & Sokolov,
//! "Foldover-free maps in 50 lines of code" (ACM TOG 40(4), 2021), minimised over all free
//! nodes at once with L-BFGS ([`crate::math::lbfgs`]) under the continuation of its
//! regularisation parameter ε.
//!
//! # Why
//! The per-node LP of [`super::optimize`] is exact for one node, but an octree mapped through
//! a strongly distorting harmonic map is tangled over whole regions (hundreds of elements on
//! the paper's meshes): moving one node at a time cannot untangle a fold that needs many
//! nodes to move together, and the max–min stalls at a negative worst value. A global
//! energy that stays finite for inverted corners and becomes a barrier as ε → 0 moves all
//! nodes jointly.
//!
//! # Energy
//! Every corner `c` of every virtual hex (the same corners [`super::QualityReport`] measures)
//! contributes, with `J = [e1/h1, e2/h2, e3/h3]` its three right-handed edge vectors
//! normalised by the reference edge lengths `h_a` of the virtual hex (the mean length of its
//! four edges along that axis at the start, so the reference is the box the element should
//! be, pillow hexes and half-size virtual hexes included):
//!
//! `E_c = (1−θ) |J|²_F / χ(det J, ε)^{2/3} + θ (1 + det² J) / χ(det J, ε)`,
//! `χ(D, ε) = (D + √(ε² + D²)) / 2`,
//!
//! a scale-free shape term plus a small volume term (θ = [`UntangleConfig::theta`]). χ is
//! positive for every `D`, so the energy is smooth and finite on tangled meshes; as ε → 0
//! it tends to the barrier `|J|²/det^{2/3}` for `D > 0`. Rounds: L-BFGS at fixed ε, then the
//! paper's update `σ = max(1 − E/E_prev, 0.1)`, `μ = (1 − σ) χ(D_min, ε)`,
//! `ε ← 2√(μ(μ − D_min))` if `D_min < μ` else `ε ← 1e-10`, until `D_min > 0` and the energy
//! changed by less than [`UntangleConfig::tolerance`] (relative), or
//! [`UntangleConfig::max_rounds`]. The initial ε is `√(1e-12 + 0.04 min(D_min, 0)²)`.
//!
//! `Free` nodes move in space; boundary copies (`Surface`, `Curve`) move in their surface
//! parameters through [`NodeConstraint::eval_param`] (the energy gradient is pulled back by the
//! surface derivatives), so they stay on the surface; `Fixed` nodes (A'..H') stay. After
//! [`UntangleConfig::global_rounds`] rounds over the whole mesh only the neighbourhood of the
//! remaining inverted virtual hexes moves. The result is the round with the fewest inverted
//! elements.
//!
//! Determinism: the per-virtual-hex terms are computed in parallel into arrays and summed in
//! index order; each node's gradient is gathered in the fixed order of its virtual hexes.

use glam::DVec3;

use super::{check, NodeConstraint, NodeMotion, QualityError, QualityReport, QualityTopology};
use crate::math::hex::{CORNERS, CORNER_NEIGHBOURS};
use crate::math::lbfgs::{self, LbfgsConfig};
use crate::par;

/// Untangling parameters (config keys `optimize.untangle_*`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UntangleConfig {
    /// Continuation rounds (0 disables untangling). Default 150.
    pub max_rounds: u32,
    /// L-BFGS iterations per round. Default 30: short rounds let ε follow the mesh (on
    /// bunny_4833, 100 rounds of 30 left 12 inverted elements in 36 s, 30 rounds of 200 left
    /// 49 in 68 s).
    pub iterations: u32,
    /// Rounds over the whole mesh; later rounds move only the nodes within
    /// [`UntangleConfig::rings`] virtual-hex rings of an inverted virtual hex (the rest is
    /// untangled after the first rounds, and a local round costs a fraction of a global one).
    /// Default 5.
    pub global_rounds: u32,
    /// Neighbourhood of the local rounds, in rings of virtual hexes. Default 3.
    pub rings: u32,
    /// Rounds after the mesh is untangled, moving the neighbourhood of the virtual hexes
    /// with scaled Jacobian ≤ 0.2 (the barrier pushes just-positive corners away from 0).
    /// Default 0: the per-node max–min that follows reached a higher worst from the plain
    /// untangled mesh (egea_4500: 0.236 without, 0.217 after 5 polishing rounds; duck_319
    /// 0.184 both).
    pub polish_rounds: u32,
    /// Stop when the number of inverted elements has not decreased for this many rounds.
    /// Default 25.
    pub patience: u32,
    /// Weight θ of the volume term. Default 0.1 (Garanzha et al. use 1/128 on tet meshes; on
    /// the paper's meshes 0.1 left fewer inverted elements: bunny_4833 1 instead of 7 after
    /// optimisation, cow_3661 1 instead of 3, duck_319 untangled in 14 rounds instead of 36).
    pub theta: f64,
    /// Also move boundary nodes within the surface. Default true: the inverted elements that
    /// interior motion cannot repair are pillow hexes whose worst corner lies on the surface
    /// (duck_319: 5 left with fixed copies, 0 with sliding ones). A node the constraint
    /// parametrises ([`NodeConstraint::param`], the stages' surface map) moves in its surface
    /// parameters and stays exactly on the surface; any other moves in its tangent frame and
    /// is projected after every round, at most [`UntangleConfig::boundary_step`] per round.
    pub boundary: bool,
    /// Largest projected move of a boundary node without a parametrisation per round, as a
    /// fraction of its shortest reference edge. Default 0.1 (unlimited tangent moves followed
    /// by projection re-tangled the pillow layer on duck_319).
    pub boundary_step: f64,
    /// Stop once untangled and the energy of a round changed by less than this (relative).
    /// Default 1e-4.
    pub tolerance: f64,
}

impl UntangleConfig {
    /// The defaults (see the field docs).
    pub fn paper_defaults() -> Self {
        UntangleConfig {
            max_rounds: 150,
            iterations: 30,
            patience: 25,
            global_rounds: 5,
            polish_rounds: 0,
            rings: 3,
            theta: 0.1,
            tolerance: 1e-4,
            boundary: true,
            boundary_step: 0.1,
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), QualityError> {
        check(
            "untangle.max_rounds",
            f64::from(self.max_rounds),
            self.max_rounds <= 10_000,
            "at most 10000",
        )?;
        check(
            "untangle.iterations",
            f64::from(self.iterations),
            (1..=100_000).contains(&self.iterations),
            "1 <= iterations <= 100000",
        )?;
        check(
            "untangle.patience",
            f64::from(self.patience),
            (1..=10_000).contains(&self.patience),
            "1 <= patience <= 10000",
        )?;
        check(
            "untangle.global_rounds",
            f64::from(self.global_rounds),
            self.global_rounds <= 10_000,
            "at most 10000",
        )?;
        check(
            "untangle.polish_rounds",
            f64::from(self.polish_rounds),
            self.polish_rounds <= 10_000,
            "at most 10000",
        )?;
        check(
            "untangle.rings",
            f64::from(self.rings),
            (1..=100).contains(&self.rings),
            "1 <= rings <= 100",
        )?;
        check(
            "untangle.boundary_step",
            self.boundary_step,
            self.boundary_step > 0.0 && self.boundary_step <= 1.0,
            "0 < boundary_step <= 1",
        )?;
        check(
            "untangle.theta",
            self.theta,
            (0.0..1.0).contains(&self.theta),
            "0 <= theta < 1",
        )?;
        check(
            "untangle.tolerance",
            self.tolerance,
            (0.0..=1.0).contains(&self.tolerance),
            "0 <= tolerance <= 1",
        )
    }
}

/// What the untangler did.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UntangleReport {
    /// Statistics before.
    pub before: QualityReport,
    /// Statistics after.
    pub after: QualityReport,
    /// Continuation rounds run.
    pub rounds: u32,
    /// L-BFGS iterations over all rounds.
    pub iterations: u64,
    /// Energy evaluations over all rounds.
    pub evaluations: u64,
    /// Smallest normalised corner determinant after each round.
    pub min_det_per_round: Vec<f64>,
    /// Inverted elements after each round.
    pub negative_per_round: Vec<u64>,
}

/// Axis (0, 1, 2) of edge `i` of corner `c` (from `c` to `CORNER_NEIGHBOURS[c][i]`).
const fn corner_edge_axis(c: usize, i: usize) -> usize {
    let a = CORNERS[c];
    let b = CORNERS[CORNER_NEIGHBOURS[c][i] as usize];
    if a[0] != b[0] {
        0
    } else if a[1] != b[1] {
        1
    } else {
        2
    }
}

const CORNER_EDGE_AXIS: [[usize; 3]; 8] = {
    let mut t = [[0usize; 3]; 8];
    let mut c = 0;
    while c < 8 {
        let mut i = 0;
        while i < 3 {
            t[c][i] = corner_edge_axis(c, i);
            i += 1;
        }
        c += 1;
    }
    t
};

/// Smallest reference edge length as a fraction of the longest of the same virtual hex: a
/// pillow hex (κ = 0.4) split in half is 0.2 thick; an axis collapsed by the harmonic map must
/// not become the reference (the normalised Jacobian would be unbounded).
pub(crate) const MIN_ASPECT: f64 = 0.1;

/// Polishing rounds move the neighbourhood of virtual hexes at or below this scaled Jacobian.
const POLISH_BELOW: f64 = 0.2;

/// ε follows the `⌊n⁻/ROBUST_DIVISOR⌋`-th smallest virtual-hex determinant
/// ([`Problem::eval_with`]).
const ROBUST_DIVISOR: usize = 30;

/// The determinant that drives ε: the `⌊negative/ROBUST_DIVISOR⌋`-th smallest of `dets`
/// (built only when that is not the minimum `dmin` itself), so a few hopeless terms cannot
/// hold ε, and with it the untangling pressure, at their level.
pub(crate) fn robust_det(dmin: f64, negative: usize, dets: impl FnOnce() -> Vec<f64>) -> f64 {
    let k = negative / ROBUST_DIVISOR;
    if k == 0 {
        return dmin;
    }
    let mut dets = dets();
    if dets.is_empty() {
        return dmin;
    }
    let k = k.min(dets.len() - 1);
    *dets.select_nth_unstable_by(k, f64::total_cmp).1
}

/// χ(D, ε) and dχ/dD (module docs), in the cancellation-free form for D ≤ 0.
fn chi(d: f64, eps: f64) -> (f64, f64) {
    let r = (eps * eps + d * d).sqrt();
    let c = if d > 0.0 {
        0.5 * (d + r)
    } else {
        0.5 * eps * eps / (r - d)
    };
    (c, 0.5 + 0.5 * d / r)
}

/// Reference edge lengths of every virtual hex: per axis, the mean length of its 4 edges
/// along that axis at `pos` (floored to a tiny positive value).
pub(crate) fn reference_sizes(topo: &QualityTopology, pos: &[DVec3]) -> Vec<[f64; 3]> {
    par::map_range(topo.vhex.len(), |v| {
        let p = topo.vhex.positions(v, pos);
        let mut sum = [0.0; 3];
        for (c, nb) in CORNER_NEIGHBOURS.iter().enumerate() {
            for (i, &n) in nb.iter().enumerate() {
                // Every edge is seen from both ends: 8 visits per axis.
                sum[CORNER_EDGE_AXIS[c][i]] += (p[n as usize] - p[c]).length();
            }
        }
        let longest = sum.iter().fold(0.0f64, |m, &s| m.max(s)) / 8.0;
        sum.map(|s| (s / 8.0).max(MIN_ASPECT * longest).max(f64::MIN_POSITIVE))
    })
}

/// The energy `E(J)` of one normalised Jacobian (columns `j`, module docs), its gradient
/// with respect to the three columns, and `det J`.
pub(crate) fn jacobian_energy(j: &[DVec3; 3], eps: f64, theta: f64) -> (f64, [DVec3; 3], f64) {
    let k = [j[1].cross(j[2]), j[2].cross(j[0]), j[0].cross(j[1])];
    let det = j[0].dot(k[0]);
    let (x, xd) = chi(det, eps);
    let x23 = x.cbrt().powi(2);
    let fro = j[0].length_squared() + j[1].length_squared() + j[2].length_squared();
    let f = fro / x23;
    let g = (1.0 + det * det) / x;
    // dE/dJ = (1−θ)(2J/χ^{2/3} − (2/3) f χ'/χ K) + θ (2 det K − g χ' K)/χ.
    let kf = (1.0 - theta) * (-(2.0 / 3.0) * f * xd / x) + theta * (2.0 * det - g * xd) / x;
    let dj = std::array::from_fn(|i| (1.0 - theta) * 2.0 * j[i] / x23 + kf * k[i]);
    ((1.0 - theta) * f + theta * g, dj, det)
}

/// The paper's ε update after a round (module docs): energy `e` at the end and `e_prev` at
/// the start of the round, `robust` the determinant that drives ε.
pub(crate) fn next_eps(e: f64, e_prev: f64, robust: f64, eps: f64) -> f64 {
    let sigma = (1.0 - e / e_prev).max(0.1);
    let mu = (1.0 - sigma) * chi(robust, eps).0;
    if robust < mu {
        2.0 * (mu * (mu - robust)).sqrt()
    } else {
        1e-10
    }
}

/// The initial ε for the smallest determinant `dmin` (module docs).
pub(crate) fn initial_eps(dmin: f64) -> f64 {
    (1e-12 + 0.04 * dmin.min(0.0).powi(2)).sqrt()
}

/// Energy of one virtual hex and its gradient with respect to its 8 corner positions; also
/// the smallest normalised corner determinant.
pub(crate) fn vhex_energy(
    p: &[DVec3; 8],
    h: [f64; 3],
    eps: f64,
    theta: f64,
) -> (f64, [DVec3; 8], f64) {
    let mut e_sum = 0.0;
    let mut grad = [DVec3::ZERO; 8];
    let mut dmin = f64::INFINITY;
    for (c, nb) in CORNER_NEIGHBOURS.iter().enumerate() {
        let hs = CORNER_EDGE_AXIS[c].map(|a| h[a]);
        let j: [DVec3; 3] = std::array::from_fn(|i| (p[nb[i] as usize] - p[c]) / hs[i]);
        let (e, dj, det) = jacobian_energy(&j, eps, theta);
        dmin = dmin.min(det);
        e_sum += e;
        for i in 0..3 {
            let de = dj[i] / hs[i];
            grad[nb[i] as usize] += de;
            grad[c] -= de;
        }
    }
    (e_sum, grad, dmin)
}

struct Problem<'a> {
    topo: &'a QualityTopology,
    sizes: Vec<[f64; 3]>,
    /// Nodes allowed to move, in index order, with their number of dofs.
    eligible: Vec<(u32, usize)>,
    /// Moving nodes of the round in index order with their first dof and number of dofs.
    moving: Vec<(u32, usize, usize)>,
    /// Virtual hexes of the round (those touching a moving node), ascending.
    active: Vec<u32>,
    /// Per moving node: position at the start of the round, tangent frame (columns), and the
    /// surface parameters at the start when the constraint parametrises the node.
    base: Vec<(DVec3, glam::DMat3, Option<[f64; 2]>)>,
    /// Per moving node: parameter change per unit dof (`unit / |∂x/∂t_k|` at the start, so a
    /// unit dof moves a boundary node about as far as an interior one).
    param_scale: Vec<[f64; 2]>,
    /// Per moving node: the directions its dofs move it in at the current point (frame
    /// columns, or the surface derivatives for parametrised nodes).
    dirs: Vec<[DVec3; 3]>,
    n_dofs: usize,
    theta: f64,
    /// Length unit of the spatial dofs (the mean reference edge length), so that L-BFGS sees
    /// the same numbers at any model scale.
    unit: f64,
}

impl Problem<'_> {
    /// Positions of the moving nodes for displacements `x` (in their frames, or in their
    /// surface parameters), and the directions of their dofs there.
    fn apply<C: NodeConstraint + ?Sized>(&mut self, work: &mut [DVec3], x: &[f64], constraint: &C) {
        for (((&(n, off, k), &(x0, f, t0)), dirs), ps) in self
            .moving
            .iter()
            .zip(&self.base)
            .zip(self.dirs.iter_mut())
            .zip(&self.param_scale)
        {
            if let Some(t0) = t0 {
                let mut t = t0;
                for d in 0..k {
                    t[d] += ps[d] * x[off + d];
                }
                if let Some((p, tan)) = constraint.eval_param(n, t) {
                    work[n as usize] = p;
                    *dirs = [ps[0] * tan[0], ps[1] * tan[1], DVec3::ZERO];
                } else {
                    work[n as usize] = x0;
                    *dirs = [DVec3::ZERO; 3];
                }
                continue;
            }
            let mut p = x0;
            for d in 0..k {
                p += (self.unit * x[off + d]) * f.col(d);
            }
            work[n as usize] = p;
            *dirs = [f.col(0), f.col(1), f.col(2)].map(|c| self.unit * c);
        }
    }

    /// Chooses the round's moving nodes: every eligible node (`rings = None`), or those within
    /// `rings` virtual-hex rings of a virtual hex whose worst scaled Jacobian (`minima`, per
    /// virtual hex) is ≤ `below`.
    fn select(&mut self, minima: &[f64], rings: Option<u32>, below: f64) {
        let topo = self.topo;
        let chosen: Vec<(u32, usize)> = match rings {
            None => self.eligible.clone(),
            Some(r) => {
                let mut near = vec![false; topo.n_nodes];
                let mut frontier: Vec<u32> = Vec::new();
                for (v, &q) in minima.iter().enumerate() {
                    if q <= below {
                        for n in topo.vhex.nodes(v) {
                            if !near[n as usize] {
                                near[n as usize] = true;
                                frontier.push(n);
                            }
                        }
                    }
                }
                for _ in 0..r {
                    let mut next = Vec::new();
                    for &n in &frontier {
                        for &v in topo.node_vhexes(n) {
                            for m in topo.vhex.nodes(v as usize) {
                                if !near[m as usize] {
                                    near[m as usize] = true;
                                    next.push(m);
                                }
                            }
                        }
                    }
                    frontier = next;
                }
                self.eligible
                    .iter()
                    .copied()
                    .filter(|&(n, _)| near[n as usize])
                    .collect()
            }
        };
        self.moving.clear();
        self.n_dofs = 0;
        for (n, k) in chosen {
            self.moving.push((n, self.n_dofs, k));
            self.n_dofs += k;
        }
        self.active = if rings.is_none() {
            (0..topo.vhex.len() as u32).collect()
        } else {
            let mut a: Vec<u32> = self
                .moving
                .iter()
                .flat_map(|&(n, _, _)| topo.node_vhexes(n).iter().copied())
                .collect();
            a.sort_unstable();
            a.dedup();
            a
        };
    }

    /// Sets the round's base positions and frames from `pos`.
    fn rebase<C: NodeConstraint + ?Sized>(&mut self, pos: &[DVec3], constraint: &C) {
        self.base = self
            .moving
            .iter()
            .map(|&(n, _, k)| {
                let x0 = pos[n as usize];
                if k == 3 {
                    (x0, glam::DMat3::IDENTITY, None)
                } else {
                    (x0, constraint.frame(n, x0), constraint.param(n, x0))
                }
            })
            .collect();
        self.param_scale = self
            .moving
            .iter()
            .zip(&self.base)
            .map(|(&(n, _, _), &(_, _, t0))| {
                let tan = t0
                    .and_then(|t| constraint.eval_param(n, t))
                    .map(|(_, tan)| tan);
                let tan = tan.unwrap_or([DVec3::ZERO; 2]);
                tan.map(|v| {
                    let l = v.length();
                    if l > 0.0 && l.is_finite() {
                        self.unit / l
                    } else {
                        0.0
                    }
                })
            })
            .collect();
        self.dirs = self
            .base
            .iter()
            .map(|&(_, f, t0)| {
                let s = if t0.is_some() { 1.0 } else { self.unit };
                [f.col(0), f.col(1), f.col(2)].map(|c| s * c)
            })
            .collect();
    }

    /// Energy at `pos`, gradient over the dofs into `g`, smallest determinant.
    fn eval(&self, pos: &[DVec3], eps: f64, g: Option<&mut [f64]>) -> (f64, f64) {
        let (e, dmin, _) = self.eval_with(pos, eps, g, false);
        (e, dmin)
    }

    /// [`Self::eval`] plus, when `robust`, the *robust* smallest determinant that drives ε:
    /// the `⌊n⁻/30⌋`-th smallest virtual-hex minimum (`n⁻` the inverted ones), so one
    /// hopeless corner cannot hold ε, and with it the whole mesh's untangling pressure, at
    /// its level (without `robust`, or with fewer than 30 inverted, the plain minimum; the
    /// L-BFGS evaluations do not pay for the selection).
    fn eval_with(
        &self,
        pos: &[DVec3],
        eps: f64,
        g: Option<&mut [f64]>,
        robust: bool,
    ) -> (f64, f64, f64) {
        let vh = &self.topo.vhex;
        let terms = par::map(&self.active, |&v| {
            let v = v as usize;
            vhex_energy(&vh.positions(v, pos), self.sizes[v], eps, self.theta)
        });
        let mut e = 0.0;
        let mut dmin = f64::INFINITY;
        for t in &terms {
            e += t.0;
            dmin = dmin.min(t.2);
        }
        let negative = if robust {
            terms.iter().filter(|t| t.2 <= 0.0).count()
        } else {
            0
        };
        let robust = robust_det(dmin, negative, || terms.iter().map(|t| t.2).collect());
        if let Some(g) = g {
            // Sequential scatter in virtual-hex order: deterministic.
            let mut node_grad = vec![DVec3::ZERO; self.topo.n_nodes];
            for (&v, t) in self.active.iter().zip(&terms) {
                let v = v as usize;
                for c in 0..8 {
                    for &(m, w) in vh.corner(v, c) {
                        node_grad[m as usize] += w * t.1[c];
                    }
                }
            }
            for (&(n, off, k), dirs) in self.moving.iter().zip(&self.dirs) {
                for d in 0..k {
                    g[off + d] = node_grad[n as usize].dot(dirs[d]);
                }
            }
        }
        (e, dmin, robust)
    }
}

/// Untangles `pos` in place (module docs). `Free` nodes move in space, `Surface` and `Curve`
/// nodes in their surface parameters (or, without a parametrisation, in their tangent frame
/// with a projection onto the surface after every round); `Fixed` nodes stay.
pub fn untangle<C: NodeConstraint + ?Sized>(
    topo: &QualityTopology,
    pos: &mut [DVec3],
    constraint: &C,
    cfg: &UntangleConfig,
) -> Result<UntangleReport, QualityError> {
    untangle_with_progress(topo, pos, constraint, cfg, &crate::progress::NoProgress)
}

/// [`untangle`], ticking `progress` once per round (of at most
/// [`UntangleConfig::max_rounds`]).
pub fn untangle_with_progress<C: NodeConstraint + ?Sized>(
    topo: &QualityTopology,
    pos: &mut [DVec3],
    constraint: &C,
    cfg: &UntangleConfig,
    progress: &dyn crate::progress::Progress,
) -> Result<UntangleReport, QualityError> {
    cfg.validate()?;
    topo.check_positions(pos)?;
    let before = topo.vhex.report(pos);
    let mut report = UntangleReport {
        before: before.clone(),
        after: before,
        rounds: 0,
        iterations: 0,
        evaluations: 0,
        min_det_per_round: Vec::new(),
        negative_per_round: Vec::new(),
    };
    if cfg.max_rounds == 0 || report.before.negative == 0 {
        return Ok(report);
    }
    let eligible: Vec<(u32, usize)> = (0..topo.n_nodes as u32)
        .filter_map(|n| {
            let motion = constraint.motion(n);
            let k = motion.dofs();
            ((motion == NodeMotion::Free || cfg.boundary)
                && k > 0
                && !topo.node_vhexes(n).is_empty())
            .then_some((n, k))
        })
        .collect();
    let sizes = reference_sizes(topo, pos);
    // Dof unit: the bounding-box diagonal (scale-free; L-BFGS's first step is one unit).
    let (lo, hi) = pos.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let unit = (hi - lo).length();
    let mut problem = Problem {
        topo,
        sizes,
        unit: if unit > 0.0 && unit.is_finite() {
            unit
        } else {
            1.0
        },
        eligible,
        moving: Vec::new(),
        active: Vec::new(),
        base: Vec::new(),
        dirs: Vec::new(),
        param_scale: Vec::new(),
        n_dofs: 0,
        theta: cfg.theta,
    };
    problem.select(&[], None, 0.0);
    let mut work = pos.to_vec();
    let (_, mut dmin) = problem.eval(&work, 1.0, None);
    let mut eps = initial_eps(dmin);
    let lb = LbfgsConfig {
        max_iterations: cfg.iterations,
        ..LbfgsConfig::default()
    };
    // The best round: fewest inverted elements, then the highest worst element.
    let mut best: (u64, f64, Vec<DVec3>) =
        (report.before.negative, report.before.worst, pos.to_vec());
    // Rounds left after the mesh became untangled.
    let mut polishing: Option<u32> = None;
    let mut since_best = 0u32;
    progress.start("untangle: rounds", u64::from(cfg.max_rounds));
    let mut minima = topo.vhex_minima(pos);
    for round in 0..cfg.max_rounds {
        progress.inc(1);
        if polishing.is_some() {
            problem.select(&minima, Some(cfg.rings), POLISH_BELOW);
        } else if round >= cfg.global_rounds {
            problem.select(&minima, Some(cfg.rings), 0.0);
        }
        problem.rebase(&work, constraint);
        let mut x = vec![0.0; problem.n_dofs];
        problem.apply(&mut work, &x, constraint);
        let (e_prev, _) = problem.eval(&work, eps, None);
        let r = lbfgs::minimize(
            &mut x,
            |xs, g| {
                problem.apply(&mut work, xs, constraint);
                problem.eval(&work, eps, Some(g)).0
            },
            &lb,
        );
        problem.apply(&mut work, &x, constraint);
        // Back onto the surface, at most `boundary_step` reference lengths per round (a
        // rejected projection keeps the round's start).
        for (&(n, _, k), &(x0, _, t0)) in problem.moving.iter().zip(&problem.base) {
            if k < 3 && t0.is_none() {
                let ell = topo
                    .node_vhexes(n)
                    .iter()
                    .map(|&v| {
                        problem.sizes[v as usize]
                            .iter()
                            .fold(f64::INFINITY, |m, &h| m.min(h))
                    })
                    .fold(f64::INFINITY, f64::min);
                let mut d = work[n as usize] - x0;
                let cap = cfg.boundary_step * ell;
                if d.length() > cap {
                    d *= cap / d.length();
                }
                work[n as usize] = constraint.project(n, x0, x0 + d).unwrap_or(x0);
            }
        }
        report.rounds += 1;
        report.iterations += u64::from(r.iterations);
        report.evaluations += u64::from(r.evaluations);
        let (e, d, robust) = problem.eval_with(&work, eps, None, true);
        dmin = d;
        report.min_det_per_round.push(dmin);
        // One pass of corner Jacobians serves the statistics and the next round's selection.
        minima = topo.vhex_minima(&work);
        let stats = QualityReport::from_qualities(
            &(0..topo.vhex.n_elements())
                .map(|e| {
                    topo.vhex
                        .of_element(e)
                        .map(|v| minima[v])
                        .fold(f64::INFINITY, f64::min)
                })
                .collect::<Vec<_>>(),
        );
        let negative = stats.negative;
        report.negative_per_round.push(negative);
        if negative < best.0 {
            since_best = 0;
        } else {
            since_best += 1;
        }
        if negative < best.0 || (negative == best.0 && stats.worst > best.1) {
            best = (negative, stats.worst, work.clone());
        }
        if since_best >= cfg.patience {
            break;
        }
        if negative == 0 {
            let left = polishing.unwrap_or(cfg.polish_rounds);
            if left == 0 {
                break;
            }
            polishing = Some(left - 1);
        }
        eps = next_eps(e, e_prev, robust, eps);
        if dmin > 0.0 && (e_prev - e).abs() <= cfg.tolerance * e.abs() {
            break;
        }
    }
    progress.finish();
    pos.copy_from_slice(&best.2);
    report.after = topo.vhex.report(pos);
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quality::{FixedNodes, HexMesh};

    #[test]
    fn corner_edge_axes_follow_the_cube() {
        assert_eq!(CORNER_EDGE_AXIS[0], [0, 1, 2]);
        assert_eq!(CORNER_EDGE_AXIS[1], [1, 0, 2]);
        assert_eq!(CORNER_EDGE_AXIS[4], [1, 0, 2]);
    }

    #[test]
    fn energy_gradient_matches_finite_differences() {
        let mut p: [DVec3; 8] = std::array::from_fn(|c| {
            let k = CORNERS[c];
            DVec3::new(f64::from(k[0]), f64::from(k[1]), f64::from(k[2]))
        });
        p[6] = DVec3::new(0.2, 0.3, 0.1); // folds three corners
        let h = [1.0, 0.8, 1.3];
        for eps in [1e-3, 0.5] {
            let (_, g, dmin) = vhex_energy(&p, h, eps, 0.3);
            assert!(dmin < 0.0);
            let gmax = g.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max);
            for c in 0..8 {
                for a in 0..3 {
                    let step = 1e-6;
                    let mut q = p;
                    q[c][a] += step;
                    let mut r = p;
                    r[c][a] -= step;
                    let fd = (vhex_energy(&q, h, eps, 0.3).0 - vhex_energy(&r, h, eps, 0.3).0)
                        / (2.0 * step);
                    let tol = 1e-6 * (1.0 + gmax);
                    assert!(
                        (fd - g[c][a]).abs() < tol,
                        "eps {eps} c {c} a {a}: {fd} vs {}",
                        g[c][a]
                    );
                }
            }
        }
    }

    #[test]
    fn untangles_a_folded_grid() {
        // 4×4×4 grid, boundary fixed, an interior node pushed through its neighbours.
        let mesh = HexMesh::grid(4, 1.0);
        let topo = QualityTopology::from_mesh(&mesh).expect("grid topology");
        let mut pos = mesh.positions.clone();
        let id = |i: usize, j: usize, k: usize| i + 5 * (j + 5 * k);
        pos[id(2, 2, 2)] += DVec3::new(1.7, 1.4, -1.6);
        pos[id(1, 2, 2)] += DVec3::new(1.5, 0.2, 0.0);
        let fixed = FixedNodes(
            (0..pos.len())
                .map(|n| {
                    let (i, j, k) = (n % 5, (n / 5) % 5, n / 25);
                    [i, j, k].iter().any(|&c| c == 0 || c == 4)
                })
                .collect(),
        );
        let r =
            untangle(&topo, &mut pos, &fixed, &UntangleConfig::paper_defaults()).expect("untangle");
        assert!(r.before.negative > 0, "{:?}", r.before);
        assert_eq!(r.after.negative, 0, "{r:?}");
        assert!(r.after.worst > 0.5, "{r:?}");
    }

    proptest::proptest! {
        /// The analytic gradient of the corner energy equals central differences for any
        /// (possibly inverted) hex, reference box, ε and θ.
        #[test]
        fn energy_gradient_is_exact(
            moves in proptest::collection::vec(-0.9f64..0.9, 24),
            h in proptest::array::uniform3(0.2f64..3.0),
            eps in 1e-2f64..1.0,
            theta in 0.0f64..0.9,
        ) {
            let p: [DVec3; 8] = std::array::from_fn(|c| {
                let k = CORNERS[c];
                DVec3::new(f64::from(k[0]), f64::from(k[1]), f64::from(k[2]))
                    + DVec3::new(moves[3 * c], moves[3 * c + 1], moves[3 * c + 2])
            });
            let (_, g, _) = vhex_energy(&p, h, eps, theta);
            let gmax = g.iter().map(|v| v.abs().max_element()).fold(0.0, f64::max);
            for c in 0..8 {
                for a in 0..3 {
                    let step = 1e-6;
                    let (mut q, mut r) = (p, p);
                    q[c][a] += step;
                    r[c][a] -= step;
                    let fd = (vhex_energy(&q, h, eps, theta).0 - vhex_energy(&r, h, eps, theta).0)
                        / (2.0 * step);
                    proptest::prop_assert!((fd - g[c][a]).abs() <= 1e-5 * (1.0 + gmax), "c {} a {}: {} vs {}", c, a, fd, g[c][a]);
                }
            }
        }
    }
}
