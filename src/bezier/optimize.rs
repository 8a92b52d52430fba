//! Control-point optimisation of the extracted spline: raise the worst Gauss-point scaled
//! Jacobian of the Bézier elements by moving interior control points (beyond the paper,
//! whose control points are the T-mesh nodes as they are).
//!
//! The spline can fold where its control net does not: in the reconciled zone (docs/
//! tspline-theory.md §3.3) the averaged Bézier columns change the geometry, and a smooth
//! basis over a strongly graded net overshoots. Every Bézier element is
//! `x(s) = Σ_A R_A(s) C_A` with rational basis functions `R_A` that do not depend on the
//! control points, so moving one control point `C_A` by `δ` changes the Jacobian matrix by
//! the rank-one term `δ ⊗ ∇R_A(s)`, and by the matrix determinant lemma
//!
//! `det(J + δ ∇R_Aᵀ) = det J + ∇R_Aᵀ adj(J) δ`,
//!
//! an affine function of `δ` at every point `s`. With the current column-norm product as
//! normaliser, the per-node problem "maximise the worst scaled Jacobian over the sample
//! points of every Bézier element in the support of `A`" is therefore the same exact
//! max–min ratio LP as the T-mesh optimiser's ([`crate::math::lp::max_min_ratio`]), with a
//! trust box. Objective rows are the samples below `target` that the node influences (a
//! sample it cannot change would cap the max–min for nothing); every sample with a
//! non-negative value also gets a floor row that keeps it above min(value, target) (the plain
//! max–min let positive samples fall to the negative worst: on duck_319, without floor rows
//! and without the net guard, the elements with a negative sample went from 155 to 5,272). A move is kept only when the true worst over the objective
//! samples (recomputed exactly from the rank-one update) improves by more than `min_gain`,
//! every floor holds within [`FLOOR_SLACK`], and the control net's own quality (the
//! virtual-hex corners of the T-mesh around the node) does not fall below the smaller of
//! its value before the move and `net_floor`; otherwise the box halves. Only nodes marked movable move (the stage passes the interior nodes: the
//! boundary control points define the boundary surface, which stays as it is).
//!
//! Nodes are visited in ascending order, Gauss–Seidel, the support's sample data updated
//! after each accepted move; a sweep visits the movable functions of every element whose
//! worst sample is below `target`. The sweeps stop when no element is below `target`, no
//! node moved, after [`PATIENCE`] sweeps without progress (worst up by [`PROGRESS`] or fewer
//! elements below `target`), or after `max_sweeps`. A node is skipped while nothing in its
//! support changed since its last failed visit. Sequential and in a fixed order, so the result does not
//! depend on the thread count; the per-element sample set-up runs in parallel.
//!
//! Cost: the rational basis does not depend on the control points, so a node's basis
//! gradients at the samples of its support are computed once and kept for its later visits
//! (up to [`CACHE_ENTRIES`]); LP rows that cannot reach the smallest value an objective row
//! can reach within the trust box never bind and are left out of the LP (the acceptance test
//! checks every sample).
//!
//! Before the sweeps, the global untangling of [`super::untangle`] moves the interior
//! control points near the poor elements jointly (config `spline.untangle_*`); the LP
//! sweeps start from where it left them.
//!
//! Samples per Bézier element ([`NS`] = 48): the 8 Gauss points of the 2-point rule (Table 1's
//! measure), the 8 points of the outermost abscissae of the 4-point rule (0.069, 0.931), and
//! 8 points at 0.002 / 0.998 near the corners, where the certificate found the inversions the
//! inner samples miss (duck_319 after the untangling: 52 proven-inverted elements with the
//! first 16 samples, 8 with all 24), then 4 near each face (48 in all). An element the
//! certificate did not prove positive after a pass carries up to [`MAX_WITNESSES`] witness
//! points ([`crate::bezier::jacobian::witnesses`]: where it failed) in place of its outer
//! 4-point samples ([`WITNESS_SLOTS`], [`SampleData::add_witnesses`]).

use glam::{DMat3, DVec3};

use super::jacobian::scaled_jacobian;
use crate::math::bernstein;
use crate::math::lp::{max_min_ratio, RatioConstraint};
use crate::par;
use crate::quality::QualityTopology;

/// One Bézier element as the optimiser sees it: its active functions and their operator rows
/// (`functions.len() × 64`, ξ fastest).
#[derive(Debug, Clone, Copy)]
pub struct SplineCell<'a> {
    /// Global function ids of the rows.
    pub functions: &'a [u32],
    /// Extraction operator rows.
    pub operator: &'a [f64],
}

impl<'a> SplineCell<'a> {
    /// The optimiser's view of one extracted Bézier element.
    pub fn of(b: &'a crate::tspline::BezierElement) -> Self {
        SplineCell {
            functions: &b.functions,
            operator: &b.operator,
        }
    }

    /// The rational Bézier form at the control points `control` (per function), except that
    /// function `moved.0`, if given, sits at `control[moved.0] + moved.1`.
    pub fn rational(
        &self,
        weights: &[f64],
        control: &[DVec3],
        moved: Option<(u32, DVec3)>,
    ) -> Result<super::RationalBezier, super::BezierError> {
        let rows: Vec<DVec3> = self
            .functions
            .iter()
            .map(|&f| match moved {
                Some((a, d)) if a == f => control[f as usize] + d,
                _ => control[f as usize],
            })
            .collect();
        let w: Vec<f64> = self
            .functions
            .iter()
            .map(|&f| weights[f as usize])
            .collect();
        super::RationalBezier::from_extraction(self.operator, &w, &rows)
    }
}

/// The optimiser's view of extracted Bézier elements.
pub fn cells(elements: &[crate::tspline::BezierElement]) -> Vec<SplineCell<'_>> {
    elements.iter().map(SplineCell::of).collect()
}

/// The operators of the Bézier entities of `world` in element order
/// ([`crate::components::BezierCell::order`]), for [`operator_cells`].
pub fn operators_in_order(world: &hecs::World) -> Vec<crate::components::BezierOperator> {
    let mut ops: Vec<(u32, crate::components::BezierOperator)> = world
        .query::<(
            &crate::components::BezierCell,
            &crate::components::BezierOperator,
        )>()
        .iter()
        .map(|(c, o)| (c.order, o.clone()))
        .collect();
    ops.sort_by_key(|o| o.0);
    ops.into_iter().map(|o| o.1).collect()
}

/// The optimiser's view of stored Bézier operators.
pub fn operator_cells(ops: &[crate::components::BezierOperator]) -> Vec<SplineCell<'_>> {
    ops.iter()
        .map(|o| SplineCell {
            functions: &o.functions,
            operator: &o.operator,
        })
        .collect()
}

/// Incidence of `cells`: per function (`n_functions` of them), its (element, row) pairs in
/// element order; ids at or past `n_functions` are left out.
pub fn incidence(cells: &[SplineCell<'_>], n_functions: usize) -> Vec<Vec<(u32, u32)>> {
    let mut incident: Vec<Vec<(u32, u32)>> = vec![Vec::new(); n_functions];
    for (e, c) in cells.iter().enumerate() {
        for (r, &f) in c.functions.iter().enumerate() {
            if let Some(list) = incident.get_mut(f as usize) {
                list.push((e as u32, r as u32));
            }
        }
    }
    incident
}

/// Parameters (config section `spline`, keys `optimize_*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitConfig {
    /// Maximum sweeps; 0 disables the optimisation.
    pub max_sweeps: u32,
    /// Elements whose worst sample scaled Jacobian is below this are worked on.
    pub target: f64,
    /// Initial trust-box half-width as a fraction of the node's shortest control-net edge.
    pub trust_box: f64,
    /// Box halvings per node visit before giving up.
    pub max_shrinks: u32,
    /// Minimum improvement of the local worst for a move to be kept.
    pub min_gain: f64,
    /// The global untangling before the LP sweeps ([`super::untangle`]; `max_rounds` 0
    /// disables it).
    pub untangle: super::untangle::SplineUntangle,
}

/// What the optimisation did (report section `bezier.optimize`).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct FitReport {
    /// Sweeps run.
    pub sweeps: u32,
    /// Accepted moves.
    pub moves: u64,
    /// Distinct control points moved.
    pub moved_nodes: u64,
    /// Largest displacement of a control point from its T-mesh position, relative to the
    /// bounding-box diagonal.
    pub max_displacement: f64,
    /// Worst sample scaled Jacobian over all Bézier elements before.
    pub worst_before: f64,
    /// After.
    pub worst_after: f64,
    /// Elements with a negative sample scaled Jacobian before.
    pub negative_before: u64,
    /// After.
    pub negative_after: u64,
    /// Elements whose worst sample is below the target, before.
    pub below_target_before: u64,
    /// After.
    pub below_target_after: u64,
    /// Worst virtual-hex corner scaled Jacobian of the control net after (`+∞` without a
    /// net).
    pub net_worst_after: f64,
    /// Rounds of the global untangling ([`super::untangle`]).
    pub untangle_rounds: u32,
    /// Elements with a negative sample after the untangling, before the LP sweeps.
    pub untangle_negative_after: u64,
    /// Optimisation passes the stage ran (the figures above are those of the last; the
    /// stage runs another after each round of certificate witnesses and retreats).
    pub passes: u32,
    /// Elements sampled at certificate witness points (where the certificate failed after a
    /// pass) as well as at the standard samples.
    pub witnessed_elements: u64,
}

/// The control net the guard watches: its virtual-hex topology, the map from spline node to
/// net node, and the floor below which no move may push a corner that was above it.
#[derive(Debug, Clone, Copy)]
pub struct ControlNet<'a> {
    /// Virtual hexes and adjacency of the T-mesh.
    pub topology: &'a QualityTopology,
    /// `net_index[A]`: the T-mesh node of spline node `A`.
    pub net_index: &'a [u32],
    /// Floor (the T-mesh's reported worst).
    pub floor: f64,
}

/// A sample counts as influenced by a node when the node's trust box can change its
/// determinant by more than this fraction of its normaliser.
const INFLUENCE: f64 = 1e-6;

/// Normaliser factor of the floor rows: a floor row `(det − b·s)/(FLOOR_SCALE·s) ≥ t` lets
/// a sample fall at most `|t|·FLOOR_SCALE` below its floor `b`.
const FLOOR_SCALE: f64 = 1e-3;

/// How far below its floor a sample may end in an accepted move.
const FLOOR_SLACK: f64 = 1e-3;

/// Sweeps without progress (the worst value up by [`PROGRESS`], or fewer elements below the
/// target) before the optimisation stops.
const PATIENCE: u32 = 3;

/// Smallest rise of the worst value that counts as progress.
const PROGRESS: f64 = 1e-3;

/// Incident (element, node) gradient sets kept between visits (24 vectors each, 576 bytes:
/// at most ≈ 290 MB).
const CACHE_ENTRIES: usize = 500_000;

/// One sample a node influences: its index in the node's incident samples, the gradient of
/// its determinant in the node's move, determinant, normaliser and scaled value now, the
/// largest change of that value within the trust box, whether it is an objective row (below
/// the target) and its floor (non-negative samples: min(value, target)).
struct Row {
    k: usize,
    c: DVec3,
    h: f64,
    norm: f64,
    v: f64,
    reach: f64,
    objective: bool,
    floor: Option<f64>,
}

impl ControlNet<'_> {
    /// The control points `control` (spline order) in the net's node order.
    pub fn positions(&self, control: &[DVec3]) -> Vec<DVec3> {
        let mut pos = vec![DVec3::ZERO; self.topology.n_nodes];
        for (a, &i) in self.net_index.iter().enumerate() {
            if let (Some(p), Some(&c)) = (pos.get_mut(i as usize), control.get(a)) {
                *p = c;
            }
        }
        pos
    }

    /// Per spline node: the length of its shortest control-net edge (hex edges; 0 for a node
    /// on no hex), the length its trust box is relative to.
    pub fn shortest_edges(&self, control: &[DVec3]) -> Vec<f64> {
        let pos = self.positions(control);
        let mut shortest = vec![f64::INFINITY; pos.len()];
        for hex in &self.topology.hexes {
            for [a, b] in crate::math::hex::EDGES {
                let (a, b) = (hex[a as usize] as usize, hex[b as usize] as usize);
                let l = (pos[a] - pos[b]).length();
                shortest[a] = shortest[a].min(l);
                shortest[b] = shortest[b].min(l);
            }
        }
        self.net_index
            .iter()
            .map(|&i| {
                let l = shortest.get(i as usize).copied().unwrap_or(0.0);
                if l.is_finite() {
                    l
                } else {
                    0.0
                }
            })
            .collect()
    }
}

/// Number of samples per element.
pub const NS: usize = 48;

/// The samples: 2-point Gauss–Legendre, the outer 4-point points, points near the 8
/// corners, then 4 points near each of the 6 faces (tangential ¼, ¾).
fn samples() -> [DVec3; NS] {
    let g2 = [0.211_324_865_405_187_1, 0.788_675_134_594_812_9];
    let g4 = [0.069_431_844_202_973_71, 0.930_568_155_797_026_3];
    let near = [0.002, 0.998];
    let mut out = [DVec3::ZERO; NS];
    for (t, set) in [g2, g4, near].iter().enumerate() {
        for k in 0..2 {
            for j in 0..2 {
                for i in 0..2 {
                    out[8 * t + i + 2 * j + 4 * k] = DVec3::new(set[i], set[j], set[k]);
                }
            }
        }
    }
    let quarter = [0.25, 0.75];
    for dir in 0..3 {
        let (u, v) = ((dir + 1) % 3, (dir + 2) % 3);
        for (side, &n) in near.iter().enumerate() {
            for (j, &b) in quarter.iter().enumerate() {
                for (i, &a) in quarter.iter().enumerate() {
                    let mut p = DVec3::ZERO;
                    p[dir] = n;
                    p[u] = a;
                    p[v] = b;
                    out[24 + 8 * dir + 4 * side + 2 * j + i] = p;
                }
            }
        }
    }
    out
}

/// The sample slots an element's witness points take (the outer 4-point samples): an
/// element the certificate did not prove positive is sampled where it failed instead.
pub const WITNESS_SLOTS: std::ops::Range<usize> = 8..16;

/// Witness points per element (the size of [`WITNESS_SLOTS`]).
pub const MAX_WITNESSES: usize = 8;

/// Bernstein values and gradients of the 64 tricubic functions at the samples: the
/// [`NS`] standard ones, then per witness set its [`MAX_WITNESSES`] slot points.
pub(super) struct Table {
    value: Vec<[f64; 64]>,
    grad: Vec<[[f64; 64]; 3]>,
    /// The standard samples' entries transposed, per Bernstein function its values (and
    /// gradients) at the [`NS`] samples: [`row_at_samples`] runs over the samples innermost.
    by_function: Box<ByFunction>,
}

/// Per Bernstein function `j`: `value[j][q]` and `grad[k][j][q]` at the standard samples.
struct ByFunction {
    value: [[f64; NS]; 64],
    grad: [[[f64; NS]; 64]; 3],
}

impl Table {
    fn push(&mut self, s: DVec3) {
        let (v, g) = Table::entry(s);
        self.value.push(v);
        self.grad.push(g);
    }

    /// Values and gradients of the 64 Bernstein polynomials at `s`.
    fn entry(s: DVec3) -> ([f64; 64], [[f64; 64]; 3]) {
        let b = [s.x, s.y, s.z].map(bernstein::cubic_with_derivative);
        let mut v = [0.0; 64];
        let mut g = [[0.0; 64]; 3];
        for k in 0..4 {
            for j in 0..4 {
                for i in 0..4 {
                    let n = i + 4 * j + 16 * k;
                    v[n] = b[0].0[i] * b[1].0[j] * b[2].0[k];
                    g[0][n] = b[0].1[i] * b[1].0[j] * b[2].0[k];
                    g[1][n] = b[0].0[i] * b[1].1[j] * b[2].0[k];
                    g[2][n] = b[0].0[i] * b[1].0[j] * b[2].1[k];
                }
            }
        }
        (v, g)
    }

    /// The table entry of sample `q` of an element with witness set `set` (0: none).
    pub(super) fn index(set: u32, q: usize) -> usize {
        if set == 0 || !WITNESS_SLOTS.contains(&q) {
            q
        } else {
            NS + (set as usize - 1) * MAX_WITNESSES + (q - WITNESS_SLOTS.start)
        }
    }
}

/// The table of the standard samples (no witness sets).
pub(super) fn table() -> Table {
    let mut t = Table {
        value: Vec::with_capacity(NS),
        grad: Vec::with_capacity(NS),
        by_function: Box::new(ByFunction {
            value: [[0.0; NS]; 64],
            grad: [[[0.0; NS]; 64]; 3],
        }),
    };
    for s in samples() {
        t.push(s);
    }
    for q in 0..NS {
        for j in 0..64 {
            t.by_function.value[j][q] = t.value[q][j];
            for k in 0..3 {
                t.by_function.grad[k][j][q] = t.grad[q][k][j];
            }
        }
    }
    t
}

/// Value and gradient of one operator row at sample `q`.
pub(super) fn row_at(t: &Table, row: &[f64], q: usize) -> (f64, DVec3) {
    let (v, g) = (&t.value[q], &t.grad[q]);
    let (mut n, mut d) = (0.0, [0.0; 3]);
    for j in 0..64 {
        let m = row[j];
        if m != 0.0 {
            n += m * v[j];
            d[0] += m * g[0][j];
            d[1] += m * g[1][j];
            d[2] += m * g[2][j];
        }
    }
    (n, DVec3::from_array(d))
}

/// [`row_at`] at every sample of an element with witness set `set`: per sample the same
/// sums in the same order (so the same bits), with the samples innermost over the
/// transposed table (the standard samples), then the witness slots of the set one by one.
pub(super) fn row_at_samples(t: &Table, row: &[f64], set: u32) -> RowAtSamples {
    let bf = &*t.by_function;
    let mut n = [0.0; NS];
    let mut d = [[0.0; NS]; 3];
    for (j, &m) in row.iter().enumerate().take(64) {
        if m != 0.0 {
            for (nq, v) in n.iter_mut().zip(&bf.value[j]) {
                *nq += m * v;
            }
            for (dk, gk) in d.iter_mut().zip(&bf.grad) {
                for (dq, g) in dk.iter_mut().zip(&gk[j]) {
                    *dq += m * g;
                }
            }
        }
    }
    if set != 0 {
        for q in WITNESS_SLOTS {
            let (v, g) = row_at(t, row, Table::index(set, q));
            n[q] = v;
            for k in 0..3 {
                d[k][q] = g[k];
            }
        }
    }
    RowAtSamples { n, d }
}

/// A row's values `n[q]` and gradients `d[k][q]` at the samples ([`row_at_samples`]).
pub(super) struct RowAtSamples {
    n: [f64; NS],
    d: [[f64; NS]; 3],
}

impl RowAtSamples {
    /// Value and gradient at sample `q`.
    pub(super) fn at(&self, q: usize) -> (f64, DVec3) {
        (
            self.n[q],
            DVec3::new(self.d[0][q], self.d[1][q], self.d[2][q]),
        )
    }
}

/// Per element and sample: weight W, its gradient, and the Jacobian matrix.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sample {
    pub(super) w: f64,
    pub(super) dw: DVec3,
    pub(super) j: DMat3,
}

/// The samples of one element whose witness set is `set` (0: the standard samples).
pub(super) fn element_samples(
    t: &Table,
    cell: &SplineCell<'_>,
    set: u32,
    weights: &[f64],
    control: &[DVec3],
) -> [Sample; NS] {
    // Per sample the sums over the rows in row order, as a loop over the samples per row.
    let mut w = [0.0; NS];
    let mut dw = [DVec3::ZERO; NS];
    let mut h = [DVec3::ZERO; NS];
    let mut dh = [[DVec3::ZERO; 3]; NS];
    for (r, &f) in cell.functions.iter().enumerate() {
        let at = row_at_samples(t, &cell.operator[64 * r..64 * r + 64], set);
        let wf = weights[f as usize];
        let c = control[f as usize];
        for q in 0..NS {
            let (n, g) = at.at(q);
            w[q] += wf * n;
            dw[q] += wf * g;
            h[q] += wf * n * c;
            for k in 0..3 {
                dh[q][k] += wf * g[k] * c;
            }
        }
    }
    std::array::from_fn(|q| {
        let (w, dw, dh) = (w[q], dw[q], dh[q]);
        let x = h[q] / w;
        let cols = [0, 1, 2].map(|k| (dh[k] - x * dw[k]) / w);
        Sample {
            w,
            dw,
            j: DMat3::from_cols(cols[0], cols[1], cols[2]),
        }
    })
}

pub(super) fn sample_worst(s: &[Sample; NS]) -> f64 {
    s.iter()
        .map(|s| scaled_jacobian(s.j))
        .fold(f64::INFINITY, f64::min)
}

/// `adj(J)ᵀ g`: the gradient in `δ` of `det(J + δ gᵀ)`.
fn det_gradient(j: &DMat3, g: DVec3) -> DVec3 {
    let (a, b, c) = (j.x_axis, j.y_axis, j.z_axis);
    g.x * b.cross(c) + g.y * c.cross(a) + g.z * a.cross(b)
}

fn normaliser(j: &DMat3) -> f64 {
    j.x_axis.length() * j.y_axis.length() * j.z_axis.length()
}

/// Raises the worst sample scaled Jacobian of `cells` by moving the `movable` entries of
/// `control` (module docs). `step[A]`: the length the trust box of node `A` is relative to
/// (its shortest control-net edge); `diagonal` scales the reported displacement.
#[allow(clippy::too_many_arguments)]
pub fn optimize_control_points(
    cells: &[SplineCell<'_>],
    weights: &[f64],
    control: &mut [DVec3],
    movable: &[bool],
    step: &[f64],
    net: Option<ControlNet<'_>>,
    diagonal: f64,
    cfg: &FitConfig,
    samples: &mut SampleData,
) -> FitReport {
    let start: Vec<DVec3> = control.to_vec();
    let worst = &samples.worst;
    let below = |v: f64| v < cfg.target || v.is_nan();
    let count_negative = |w: &[f64]| w.iter().filter(|&&v| v < 0.0 || v.is_nan()).count() as u64;
    let count_below = |w: &[f64]| w.iter().filter(|&&v| below(v)).count() as u64;
    let mut report = FitReport {
        worst_before: worst.iter().copied().fold(f64::INFINITY, f64::min),
        negative_before: count_negative(worst),
        below_target_before: count_below(worst),
        net_worst_after: f64::INFINITY,
        ..FitReport::default()
    };
    let incident = incidence(cells, control.len());
    // Global untangling first (module docs of `super::untangle`); the LP starts from there.
    let untangled = super::untangle::untangle_samples(
        &super::untangle::SplineProblem {
            cells,
            weights,
            movable,
            incident: &incident,
            table: &samples.table,
            set: &samples.set,
            data: &samples.data,
            worst,
        },
        control,
        net,
        &cfg.untangle,
    );
    report.untangle_rounds = untangled.rounds;
    report.untangle_negative_after = untangled.negative_after;
    if untangled.rounds > 0 {
        samples.refresh_changed(cells, weights, control, &start);
    }
    let SampleData {
        data,
        worst,
        table: t,
        set,
        ..
    } = samples;
    let (t, set): (&Table, &[u32]) = (t, set);
    // The control net in its own order (the guard's positions).
    let mut net_pos: Vec<DVec3> = net.as_ref().map_or(Vec::new(), |n| n.positions(control));
    // Skip bookkeeping: a counter of accepted moves, the count at which each element last
    // changed, and the count at which each node last failed.
    let mut epoch = 0u64;
    let mut changed_at = vec![0u64; cells.len()];
    let mut failed_at: Vec<Option<u64>> = vec![None; control.len()];
    let mut constraints: Vec<RatioConstraint> = Vec::new();
    let mut grads: Vec<DVec3> = Vec::new();
    let mut rows: Vec<Row> = Vec::new();
    let mut cache: Vec<Option<Vec<[DVec3; NS]>>> = vec![None; control.len()];
    let mut cached = 0usize;
    let mut best = (report.worst_before, usize::MAX);
    let mut stalled = 0u32;
    for _ in 0..cfg.max_sweeps {
        let candidates = movable_functions_below(cells, worst, movable, cfg.target);
        if candidates.is_empty() {
            break;
        }
        report.sweeps += 1;
        let mut moves_this_sweep = 0u64;
        for &a in &candidates {
            let a = a as usize;
            let inc = &incident[a];
            // Constraints: one per (incident element, sample) that the node influences within
            // its trust box (a sample it cannot move caps the max–min without being
            // changeable: it stays as it is whatever the node does).
            constraints.clear();
            grads.clear();
            rows.clear();
            if let Some(f) = failed_at[a] {
                if inc.iter().all(|&(e, _)| changed_at[e as usize] <= f) {
                    // Nothing in its support changed since its last failed visit.
                    continue;
                }
            }
            let wa = weights[a];
            let hw0 = cfg.trust_box * step[a];
            // ∇R_A at every sample of every incident element (parallel, ordered). R_A does not
            // depend on the control points, so the gradients of a node are kept for its later
            // visits while the cache has room.
            let computed;
            let basis_grads: &[[DVec3; NS]] = match &cache[a] {
                Some(g) => g,
                None => {
                    let g: Vec<[DVec3; NS]> = par::map(inc, |&(e, r)| {
                        let cell = &cells[e as usize];
                        let row = &cell.operator[64 * r as usize..64 * r as usize + 64];
                        let d = &data[e as usize];
                        let at = row_at_samples(t, row, set[e as usize]);
                        std::array::from_fn(|q| {
                            let (n, g) = at.at(q);
                            let s = &d[q];
                            wa * (g * s.w - n * s.dw) / (s.w * s.w)
                        })
                    });
                    if cached + g.len() <= CACHE_ENTRIES {
                        cached += g.len();
                        cache[a] = Some(g);
                        cache[a].as_deref().unwrap_or(&[])
                    } else {
                        computed = g;
                        &computed
                    }
                }
            };
            // One row per influenced sample.
            for (&(e, _), bg) in inc.iter().zip(basis_grads) {
                for (q, s) in data[e as usize].iter().enumerate() {
                    let grad = bg[q];
                    let c = det_gradient(&s.j, grad);
                    let norm = normaliser(&s.j).max(f64::MIN_POSITIVE);
                    let k = grads.len();
                    grads.push(grad);
                    if c.length() * hw0 > INFLUENCE * norm {
                        let h = s.j.determinant();
                        let v = h / norm;
                        // Largest change of the ratio within the box.
                        let reach = (c.x.abs() + c.y.abs() + c.z.abs()) * hw0 / norm;
                        rows.push(Row {
                            k,
                            c,
                            h,
                            norm,
                            v,
                            reach,
                            objective: below(v),
                            floor: (v >= 0.0).then(|| v.min(cfg.target)),
                        });
                    }
                }
            }
            // The LP optimum is at most the smallest value an objective row can reach; rows
            // that stay above it everywhere in the box never bind and are left out of the LP
            // (the acceptance test below still checks every sample).
            let cap = rows
                .iter()
                .filter(|r| r.objective)
                .map(|r| r.v + r.reach)
                .fold(f64::INFINITY, f64::min);
            for r in &rows {
                if r.objective && (r.v - r.reach <= cap || r.v.is_nan()) {
                    constraints.push(RatioConstraint {
                        g: r.c,
                        h: r.h,
                        s: r.norm,
                    });
                }
                // Floor row: the sample may not fall below min(v, target).
                if let Some(b) = r.floor {
                    if (r.v - b - r.reach) / FLOOR_SCALE <= cap {
                        constraints.push(RatioConstraint {
                            g: r.c,
                            h: r.h - b * r.norm,
                            s: FLOOR_SCALE * r.norm,
                        });
                    }
                }
            }
            if !rows.iter().any(|r| r.objective) {
                continue;
            }
            let local = rows
                .iter()
                .filter(|r| r.objective)
                .map(|r| r.v)
                .fold(f64::INFINITY, f64::min);
            let net_before = net.as_ref().map(|n| {
                let i = n.net_index[a];
                n.topology.local_worst(&net_pos, i, net_pos[i as usize])
            });
            let mut hw = cfg.trust_box * step[a];
            let mut accepted = false;
            for _ in 0..=cfg.max_shrinks {
                let Ok(sol) = max_min_ratio(&constraints, DVec3::ZERO, DVec3::splat(hw)) else {
                    break;
                };
                if sol.t <= local + cfg.min_gain || sol.t.is_nan() || sol.x == DVec3::ZERO {
                    // The LP sees no gain in this box; a smaller one will not either.
                    break;
                }
                let d = sol.x;
                // The true values at the move (exact rank-one update of each Jacobian).
                let mut new_local = f64::INFINITY;
                let mut floors_ok = true;
                for r in &rows {
                    let (e, q) = (inc[r.k / NS].0 as usize, r.k % NS);
                    let value = scaled_jacobian(data[e][q].j + outer(d, grads[r.k]));
                    if r.objective {
                        new_local = new_local.min(value);
                    }
                    if let Some(b) = r.floor {
                        floors_ok &= value >= b - FLOOR_SLACK;
                    }
                }
                let net_ok = floors_ok
                    && match (&net, net_before) {
                        (Some(n), Some(before)) => {
                            let i = n.net_index[a];
                            let after =
                                n.topology.local_worst(&net_pos, i, net_pos[i as usize] + d);
                            after >= before.min(n.floor)
                        }
                        _ => true,
                    };
                if new_local > local + cfg.min_gain && net_ok {
                    let mut k = 0;
                    for &(e, _) in inc {
                        for s in data[e as usize].iter_mut() {
                            s.j += outer(d, grads[k]);
                            k += 1;
                        }
                        worst[e as usize] = sample_worst(&data[e as usize]);
                    }
                    epoch += 1;
                    for &(e, _) in inc {
                        changed_at[e as usize] = epoch;
                    }
                    accepted = true;
                    control[a] += d;
                    if let Some(n) = &net {
                        net_pos[n.net_index[a] as usize] += d;
                    }
                    moves_this_sweep += 1;
                    break;
                }
                hw *= 0.5;
            }
            failed_at[a] = if accepted { None } else { Some(epoch) };
        }
        report.moves += moves_this_sweep;
        if moves_this_sweep == 0 {
            break;
        }
        // Progress: the worst value and the number of elements below the target.
        let now = (
            worst.iter().copied().fold(f64::INFINITY, f64::min),
            worst.iter().filter(|&&v| below(v)).count(),
        );
        if now.0 > best.0 + PROGRESS || now.1 < best.1 {
            best = now;
            stalled = 0;
        } else {
            stalled += 1;
            if stalled >= PATIENCE {
                break;
            }
        }
    }
    let (moved, largest) = moved_points(control, &start, |_| true);
    report.moved_nodes = moved;
    report.max_displacement = largest / diagonal;
    report.worst_after = worst.iter().copied().fold(f64::INFINITY, f64::min);
    report.negative_after = count_negative(worst);
    report.below_target_after = count_below(worst);
    if let Some(n) = &net {
        report.net_worst_after = n.topology.worst(&net_pos);
    }
    report
}

/// The optimiser's samples of every element at the current control points: per element
/// its [`NS`] samples and their worst scaled Jacobian. [`optimize_control_points`] starts
/// from it and leaves it at the control points it returns, so a caller that changes a few
/// control points between passes recomputes only the elements they enter
/// ([`SampleData::refresh_changed`]). An element may carry witness points
/// ([`SampleData::add_witnesses`]: where the certificate failed) in its
/// [`WITNESS_SLOTS`]; they stay with it across passes.
pub struct SampleData {
    data: Vec<[Sample; NS]>,
    worst: Vec<f64>,
    table: Table,
    /// Per element: its witness set (0: none; set `k` holds `witnesses[k − 1]`).
    set: Vec<u32>,
    witnesses: Vec<Vec<DVec3>>,
}

impl SampleData {
    /// The samples of every element of `cells` at `control` (parallel over elements).
    pub fn new(cells: &[SplineCell<'_>], weights: &[f64], control: &[DVec3]) -> Self {
        let t = table();
        let data: Vec<[Sample; NS]> =
            par::map(cells, |c| element_samples(&t, c, 0, weights, control));
        let worst = data.iter().map(sample_worst).collect();
        SampleData {
            data,
            worst,
            table: t,
            set: vec![0; cells.len()],
            witnesses: Vec::new(),
        }
    }

    /// Per element: its worst sample scaled Jacobian.
    pub fn worst(&self) -> &[f64] {
        &self.worst
    }

    /// The witness points element `e` is sampled at (empty: none).
    pub fn witnesses(&self, e: usize) -> &[DVec3] {
        match self.set.get(e) {
            Some(&k) if k > 0 => &self.witnesses[k as usize - 1],
            _ => &[],
        }
    }

    /// Elements that carry witness points.
    pub fn witnessed_elements(&self) -> usize {
        self.witnesses.len()
    }

    /// Samples element `e` also at `points` (parametric, in [0,1]³, lowest first): they
    /// take its [`WITNESS_SLOTS`] ahead of the witnesses it has (those within
    /// [`crate::bezier::jacobian::WITNESS_SPACING`] of a new one go), at most
    /// [`MAX_WITNESSES`]; the slots left over keep their standard samples. Re-samples the
    /// element at `control`; returns whether its witnesses changed.
    pub fn add_witnesses(
        &mut self,
        cells: &[SplineCell<'_>],
        weights: &[f64],
        control: &[DVec3],
        e: usize,
        points: &[DVec3],
    ) -> bool {
        let old = self.witnesses(e);
        let mut merged: Vec<DVec3> = points.iter().copied().take(MAX_WITNESSES).collect();
        for &p in old {
            crate::bezier::jacobian::spaced_push(&mut merged, p, MAX_WITNESSES);
        }
        if merged.is_empty() || merged.as_slice() == old {
            return false;
        }
        if self.set[e] == 0 {
            // A new set: its table entries, written below.
            self.witnesses.push(Vec::new());
            self.set[e] = self.witnesses.len() as u32;
            for _ in WITNESS_SLOTS {
                self.table.value.push([0.0; 64]);
                self.table.grad.push([[0.0; 64]; 3]);
            }
        }
        let k = self.set[e];
        let standard = samples();
        for (i, q) in WITNESS_SLOTS.enumerate() {
            let p = merged.get(i).copied().unwrap_or(standard[q]);
            let at = Table::index(k, q);
            (self.table.value[at], self.table.grad[at]) = Table::entry(p);
        }
        self.witnesses[k as usize - 1] = merged;
        let d = element_samples(&self.table, &cells[e], k, weights, control);
        self.worst[e] = sample_worst(&d);
        self.data[e] = d;
        true
    }

    /// Recomputes the elements with a function whose control point differs between
    /// `before` (the points the data was computed at) and `control`; returns how many.
    pub fn refresh_changed(
        &mut self,
        cells: &[SplineCell<'_>],
        weights: &[f64],
        control: &[DVec3],
        before: &[DVec3],
    ) -> usize {
        let changed: Vec<u32> = (0..cells.len() as u32)
            .filter(|&e| {
                cells[e as usize]
                    .functions
                    .iter()
                    .any(|&f| control[f as usize] != before[f as usize])
            })
            .collect();
        let (t, set) = (&self.table, &self.set);
        let fresh = par::map(&changed, |&e| {
            element_samples(t, &cells[e as usize], set[e as usize], weights, control)
        });
        for (&e, d) in changed.iter().zip(fresh) {
            self.worst[e as usize] = sample_worst(&d);
            self.data[e as usize] = d;
        }
        changed.len()
    }
}

/// How many of the points `control[f]` with `counted(f)` differ from `reference[f]`, and
/// the largest such displacement (absolute).
pub fn moved_points(
    control: &[DVec3],
    reference: &[DVec3],
    counted: impl Fn(usize) -> bool,
) -> (u64, f64) {
    let mut moved = 0u64;
    let mut largest = 0.0f64;
    for (f, (c, r)) in control.iter().zip(reference).enumerate() {
        if counted(f) && c != r {
            moved += 1;
            largest = largest.max((*c - *r).length());
        }
    }
    (moved, largest)
}

/// The movable functions of every element whose worst sample is below `target` (or NaN),
/// ascending and distinct: the nodes both phases of the optimisation work on.
pub(super) fn movable_functions_below(
    cells: &[SplineCell<'_>],
    worst: &[f64],
    movable: &[bool],
    target: f64,
) -> Vec<u32> {
    let mut out: Vec<u32> = Vec::new();
    for (c, &w) in cells.iter().zip(worst) {
        if w < target || w.is_nan() {
            out.extend(
                c.functions
                    .iter()
                    .copied()
                    .filter(|&f| movable.get(f as usize).copied().unwrap_or(false)),
            );
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// `d gᵀ`: column k is `d · g_k`.
fn outer(d: DVec3, g: DVec3) -> DMat3 {
    DMat3::from_cols(d * g.x, d * g.y, d * g.z)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// One tricubic Bézier element whose 64 functions are its Bernstein polynomials (identity
    /// operator), control points on the uniform lattice of the unit cube.
    pub(in crate::bezier) fn lattice() -> (Vec<u32>, Vec<f64>, Vec<DVec3>) {
        let functions: Vec<u32> = (0..64).collect();
        let mut operator = vec![0.0; 64 * 64];
        for i in 0..64 {
            operator[65 * i] = 1.0;
        }
        let control = (0..64)
            .map(|n| DVec3::new((n % 4) as f64, ((n / 4) % 4) as f64, (n / 16) as f64) / 3.0)
            .collect();
        (functions, operator, control)
    }

    /// Whether lattice point `n` is one of the element's 8 corners.
    pub(in crate::bezier) fn corner(n: usize) -> bool {
        [n % 4, (n / 4) % 4, n / 16]
            .iter()
            .all(|&c| c == 0 || c == 3)
    }

    proptest::proptest! {
        /// The all-samples evaluation has `row_at`'s bits at every sample, with and without
        /// a witness set, for rows with zero entries (skipped by both).
        #[test]
        fn row_at_samples_has_the_bits_of_row_at(
            entries in proptest::collection::vec((-2.0f64..2.0, 0u8..3), 64),
            w in (0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0),
        ) {
            let row: Vec<f64> = entries
                .iter()
                .map(|&(v, z)| if z == 0 { 0.0 } else { v })
                .collect();
            let mut t = table();
            // Witness set 1: its slots at points of their own.
            for i in 0..MAX_WITNESSES {
                let p = DVec3::new(w.0, w.1, w.2) * ((i + 1) as f64 / MAX_WITNESSES as f64);
                t.push(p);
            }
            for set in [0u32, 1] {
                let all = row_at_samples(&t, &row, set);
                for q in 0..NS {
                    let (n, g) = row_at(&t, &row, Table::index(set, q));
                    let (an, ag) = all.at(q);
                    proptest::prop_assert_eq!(an.to_bits(), n.to_bits(), "set {} sample {}", set, q);
                    for k in 0..3 {
                        proptest::prop_assert_eq!(ag[k].to_bits(), g[k].to_bits());
                    }
                }
            }
        }
    }

    fn config() -> FitConfig {
        FitConfig {
            max_sweeps: 200,
            target: 0.2,
            trust_box: 0.25,
            max_shrinks: 4,
            min_gain: 1e-9,
            untangle: crate::bezier::untangle::SplineUntangle {
                max_rounds: 0,
                iterations: 30,
                theta: 0.1,
                target: 0.2,
                patience: 10,
                net_weight: 0.0,
            },
        }
    }

    #[test]
    fn a_folded_element_is_untangled_by_its_movable_control_points() {
        let (functions, operator, mut control) = lattice();
        // The 8 corner points stay; the rest may move.
        // Pull the edge point next to corner 0 back through the corner: the element folds
        // there (dx/dξ ≈ 3(P₁ − P₀) < 0).
        control[1].x = -0.6;
        let start = control.clone();
        let cells = [SplineCell {
            functions: &functions,
            operator: &operator,
        }];
        let movable: Vec<bool> = (0..64).map(|n| !corner(n)).collect();
        let step = vec![1.0 / 3.0; 64];
        let mut samples = SampleData::new(&cells, &[1.0; 64], &control);
        let report = optimize_control_points(
            &cells,
            &[1.0; 64],
            &mut control,
            &movable,
            &step,
            None,
            3f64.sqrt(),
            &config(),
            &mut samples,
        );
        assert!(report.worst_before < 0.0, "{report:?}");
        assert_eq!(report.negative_before, 1);
        assert_eq!(report.negative_after, 0, "{report:?}");
        assert!(report.worst_after >= 0.2, "{report:?}");
        assert!(report.moves > 0 && report.moved_nodes >= 1);
        for n in (0..64).filter(|&n| corner(n)) {
            assert_eq!(control[n], start[n], "fixed control point {n} moved");
        }
        // The reported worst is the element's true worst sample at the new control points.
        let element =
            crate::bezier::RationalBezier::from_extraction(&operator, &[1.0; 64], &control)
                .expect("valid element");
        let gauss = crate::bezier::jacobian::gauss_scaled_jacobians(&element)
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        assert!(gauss >= report.worst_after - 1e-12, "{gauss} {report:?}");
    }

    #[test]
    fn a_good_element_is_left_alone() {
        let (functions, operator, mut control) = lattice();
        let start = control.clone();
        let cells = [SplineCell {
            functions: &functions,
            operator: &operator,
        }];
        let mut samples = SampleData::new(&cells, &[1.0; 64], &control);
        let report = optimize_control_points(
            &cells,
            &[1.0; 64],
            &mut control,
            &[true; 64],
            &[1.0 / 3.0; 64],
            None,
            3f64.sqrt(),
            &config(),
            &mut samples,
        );
        assert_eq!(report.moves, 0);
        assert_eq!(report.sweeps, 0);
        assert_eq!(control, start);
        assert!((report.worst_after - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_determinant_is_affine_in_one_control_point() {
        let j = DMat3::from_cols(
            DVec3::new(1.0, 0.2, -0.1),
            DVec3::new(0.3, 0.9, 0.4),
            DVec3::new(-0.2, 0.1, 1.1),
        );
        let g = DVec3::new(0.7, -0.4, 0.25);
        let c = det_gradient(&j, g);
        for d in [
            DVec3::new(0.1, 0.0, 0.0),
            DVec3::new(-0.3, 0.5, 0.2),
            DVec3::new(2.0, -1.0, 3.0),
        ] {
            let exact = (j + outer(d, g)).determinant();
            let affine = j.determinant() + c.dot(d);
            assert!((exact - affine).abs() <= 1e-12 * exact.abs().max(1.0));
        }
    }

    #[test]
    fn a_fold_between_the_samples_is_found_by_its_witnesses_and_untangled() {
        let (functions, operator, mut control) = lattice();
        // The two inner points of the edge η = ζ = 0 pushed into the element past the next
        // row: det J < 0 along the middle of that edge, where no standard sample is.
        for n in [1usize, 2] {
            control[n].y += 0.5;
        }
        let cells = [SplineCell {
            functions: &functions,
            operator: &operator,
        }];
        let weights = [1.0; 64];
        let movable: Vec<bool> = (0..64).map(|n| !corner(n)).collect();
        let element = |c: &[DVec3]| {
            crate::bezier::RationalBezier::from_extraction(&operator, &weights, c)
                .expect("valid element")
        };
        let mut samples = SampleData::new(&cells, &weights, &control);
        assert!(samples.worst()[0] > 0.5, "{}", samples.worst()[0]);
        let found = crate::bezier::jacobian::witnesses(&element(&control), 2, MAX_WITNESSES);
        assert!(!found.is_empty());
        let at = |c: &[DVec3], p: DVec3| scaled_jacobian(element(c).eval_with_jacobian(p).1);
        assert!(at(&control, found[0]) < 0.0, "{found:?}");
        // The optimiser does not see the fold from the standard samples.
        let run = |control: &mut Vec<DVec3>, samples: &mut SampleData| {
            optimize_control_points(
                &cells,
                &weights,
                control,
                &movable,
                &[1.0 / 3.0; 64],
                None,
                3f64.sqrt(),
                &config(),
                samples,
            )
        };
        assert_eq!(run(&mut control, &mut samples).moves, 0);
        // With the witnesses in its slots it does, and takes them above the target; the
        // stage's loop (witnesses, optimise) ends with the element certified.
        assert!(samples.add_witnesses(&cells, &weights, &control, 0, &found));
        assert_eq!(samples.witnesses(0), found.as_slice());
        assert!(samples.worst()[0] < 0.0);
        assert!(!samples.add_witnesses(&cells, &weights, &control, 0, &found));
        for _ in 0..3 {
            let report = run(&mut control, &mut samples);
            assert!(report.moves > 0 || report.sweeps == 0, "{report:?}");
            let found = crate::bezier::jacobian::witnesses(&element(&control), 2, MAX_WITNESSES);
            if found.is_empty() {
                break;
            }
            samples.add_witnesses(&cells, &weights, &control, 0, &found);
        }
        let cert = crate::bezier::jacobian::certify(&element(&control), 2);
        assert_eq!(
            cert.class,
            crate::bezier::CertificateClass::CertifiedPositive
        );
        for p in samples.witnesses(0) {
            assert!(at(&control, *p) >= 0.2 - 1e-9, "{p} {}", at(&control, *p));
        }
        // The sample data (updated move by move) is that of the element at the control
        // points it ends with, witnesses included.
        let mut again = SampleData::new(&cells, &weights, &control);
        again.add_witnesses(&cells, &weights, &control, 0, samples.witnesses(0));
        assert!((again.worst()[0] - samples.worst()[0]).abs() < 1e-12);
    }
}
