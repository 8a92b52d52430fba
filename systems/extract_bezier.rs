//! Gap-free Bézier extraction (paper §4.2, Eq. 7–9; theory note §3.3, §5).
//!
//! Reads: `TSPLINE`, `CONTROL_POINTS`, `PILLOW`, `INPUT_MESH`, config `spline` and
//! `jacobians.certificate_depth` (the certificate after each pass). Writes: `BEZIER` (one entity
//! per Bézier element with `BezierCell`, `BezierOperator`, `BezierGeometry`; resources
//! `extraction_stats`, `spline_fit`). Per T-mesh
//! element and Bézier box: one operator row per active function from its local knot vectors
//! (1-D knot-insertion rows, tensor product, ξ fastest), then the "measure, then reconcile"
//! step at the irregular zone (theory §3.3: conflicting Bézier slots get one averaged column,
//! in homogeneous form), so the basis is exactly C0 there and unchanged (C2) elsewhere; then
//! w^b = Σ w_i M[i,·] and w^b P^b = Σ w_i M[i,·] C_i with weights 1 and control points = the
//! optimised T-mesh nodes, after the boundary fitting ([`crate::bezier::fit_boundary`],
//! `spline.fit_iterations` > 0: the boundary copies move so that the boundary surface lies on
//! the input mesh, aiming within ε = `refine.eps` on both sides) and the control-point
//! optimisation ([`crate::bezier::optimize`]: the global untangling of
//! [`crate::bezier::untangle`], `spline.untangle_rounds` > 0, then the per-node LP sweeps,
//! `spline.optimize_sweeps` > 0) has moved interior ones to raise the
//! worst sample scaled Jacobian of the Bézier elements (boundary copies stay).
//!
//! After each optimisation pass the certificate of `certify_jacobians`
//! (`jacobians.certificate_depth`) runs on every element. Where it fails, its failure points
//! ([`crate::bezier::jacobian::witnesses`]) become samples of the element
//! ([`SampleData::add_witnesses`]), so the next pass sees folds that lie between the standard
//! samples (on fish_2674 they sit on element edges and faces). An element negative at a
//! sample, or failing again after a pass with witnesses, also puts its fitted boundary points
//! back towards the T-mesh positions (on the surface, where the paper has them): half of the
//! fit at a point's first retreat, all of it at its second, at most
//! [`crate::bezier::fit_boundary::MAX_RETREATS`] retreats. Then the optimisation runs again
//! from there (only the elements whose points moved are re-sampled), at most [`MAX_PASSES`]
//! passes in all. When elements are still not certified after the passes (and the
//! optimisation is on), [`certificate_repair`] runs on them: the lattice untangling of
//! [`crate::bezier::lattice`] (the failing elements' supports on dense lattices, interior
//! points moving jointly, boundary copies sliding along the input mesh), then the
//! certificate repair of [`crate::bezier::repair`] (one point at a time on det J's Bernstein
//! coefficients, no certified element losing its certificate); diagnostic
//! `certificate_repair` gives the counts. Last, [`advance_retreated`] moves the boundary
//! points the retreats put back towards their fit again (alone, or carrying their movable
//! control-net neighbours) wherever no element of their
//! support loses its certificate or falls below min(its Gauss-point worst,
//! `spline.optimize_target`) (diagnostic `boundary_advance`). A re-run replaces the previous
//! Bézier entities.
//!
//! Cost: O(Bézier elements · IEN · 64), parallel per element, plus one certificate of every
//! element per pass after the first. Progress: ticks per zone element
//! in every zone round, per T-mesh element (Step A) and per Bézier element (rational form).

use glam::DVec3;
use hecs::Entity;

use crate::access::Data;
use crate::bezier::fit_boundary::{fit_boundary, BoundaryFitReport, TargetMesh, MAX_RETREATS};
use crate::bezier::jacobian::{certify, gauss_worst_cancelled, witnesses, CertificateClass};
use crate::bezier::lattice::{untangle_lattice, LatticeOutcome, LatticeUntangle, Slide};
use crate::bezier::optimize::{
    moved_points, optimize_control_points, ControlNet, FitConfig, FitReport, SampleData,
    SplineCell, MAX_WITNESSES,
};
use crate::bezier::repair::{repair_certificates, RepairOutcome};
use crate::bezier::RationalBezier;
use crate::components::{BezierCell, BezierGeometry, BezierOperator};
use crate::config::Config;
use crate::error::StageError;
use crate::par;
use crate::profile::PhaseClock;
use crate::quality::NodeMotion;
use crate::resources::{QualityMesh, SplineFit, TSplineModel};
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};
use crate::tspline::extract_with;
use crate::tspline::TSplineError;

/// Optimisation passes at most: the first, then one after each round of witnesses and
/// retreats.
pub const MAX_PASSES: u32 = 6;

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::ExtractBezier,
    kind: StageKind::Structural,
    reads: Data::TSPLINE
        .union(Data::CONTROL_POINTS)
        .union(Data::PILLOW)
        .union(Data::INPUT_MESH),
    // A re-run replaces the Bézier entities, so it also clears their `BezierQuality`.
    writes: Data::BEZIER.union(Data::JACOBIANS),
    summary: "gap-free Bézier extraction: operators, rational Bézier points and weights",
    // The retreat runs the certificate at `jacobians.certificate_depth`.
    config_changed: |a: &Config, b: &Config| a.spline != b.spline || a.jacobians != b.jacobians,
    run,
};

/// Drops the rows of functions that vanish identically on the element (every coefficient
/// exactly 0: the element's IEN is that of its T-mesh element, a Bézier box may see fewer).
fn nonzero_rows(functions: Vec<u32>, operator: Vec<f64>) -> BezierOperator {
    let mut out = BezierOperator {
        functions: Vec::with_capacity(functions.len()),
        operator: Vec::with_capacity(operator.len()),
    };
    for (f, row) in functions.into_iter().zip(operator.chunks_exact(64)) {
        if row.iter().any(|&v| v != 0.0) {
            out.functions.push(f);
            out.operator.extend_from_slice(row);
        }
    }
    out
}

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let world = &mut *ctx.world;
    let old: Vec<Entity> = world
        .query::<(Entity, &BezierCell)>()
        .iter()
        .map(|(e, _)| e)
        .collect();
    for e in old {
        world
            .despawn(e)
            .map_err(|_| StageError::missing("Bézier entity"))?;
    }
    if !ctx.config.spline.enabled {
        ctx.res.extraction_stats = None;
        ctx.res.spline_fit = None;
        ctx.res.bezier_report = None;
        return Ok(super::spline_disabled());
    }
    let model = ctx
        .res
        .tspline
        .as_ref()
        .ok_or(StageError::missing("tspline"))?;
    let qm = ctx
        .res
        .quality_mesh
        .as_ref()
        .ok_or(StageError::missing("quality_mesh"))?;
    let control = model
        .control_points(world, qm)
        .ok_or(StageError::missing("control point"))?;
    let weights = vec![1.0; control.len()];
    let mut clock = PhaseClock::start();
    let max_bezier = usize::try_from(ctx.config.spline.max_bezier_elements).unwrap_or(usize::MAX);
    let mut extraction = extract_with(
        &model.topology,
        &control,
        &weights,
        max_bezier,
        ctx.config.spline.zone_split,
        ctx.progress,
    )?;
    clock.lap("extraction");
    let tmesh_control = control.clone();
    let mut control = control;
    let movable = movable_functions(model, qm);
    let cells: Vec<SplineCell<'_>> = crate::bezier::optimize::cells(&extraction.elements);
    let mesh = &ctx.res.input_mesh;
    let diagonal = mesh.diagonal();
    let target = TargetMesh::of(mesh);
    // The boundary first (boundary copies only), then the interior against it.
    let boundary = fit_boundary(
        &cells,
        &weights,
        &mut control,
        &movable,
        &target,
        &ctx.config.spline.boundary_fit(ctx.config.refine.eps),
    );
    let mut boundary = boundary;
    let fitted = control.clone();
    clock.lap("boundary fit");
    let mut samples = SampleData::new(&cells, &weights, &control);
    clock.lap("samples");
    let problem = PassProblem {
        qm,
        model,
        cells: &cells,
        movable: &movable,
        weights: &weights,
        tmesh_control: &tmesh_control,
        diagonal,
        config: ctx.config,
        max_passes: MAX_PASSES,
    };
    let (mut report, passes, checked) = optimize_passes(
        &problem,
        &mut control,
        &mut boundary,
        &mut samples,
        |_, _| {},
        &mut clock,
    );
    let mut diagnostics = Vec::new();
    // The boundary points the retreats moved (the lattice untangling below may slide others).
    let retreated: Vec<usize> = (0..control.len())
        .filter(|&f| !movable[f] && control[f] != fitted[f])
        .collect();
    if problem.optimising() {
        let failing = checked.unwrap_or_else(|| {
            failing_elements(&cells, &weights, &control, problem.depth())
                .into_iter()
                .map(|f| f.0)
                .collect()
        });
        clock.lap("certificate");
        if !failing.is_empty() {
            let (lattice, repaired) = certificate_repair(
                &problem,
                &mut control,
                &failing,
                &target,
                &CERTIFICATE_REPAIR,
                &mut clock,
            );
            diagnostics.push(Diagnostic::new(
                "certificate_repair",
                format!(
                    "{} Bézier elements not certified after {passes} optimisation passes; the \
                     lattice untangling ({} outer rounds, {} kept, {} control points moving) left \
                     {}, the certificate repair ({} moves) {}",
                    failing.len(),
                    lattice.outer_rounds,
                    lattice.kept,
                    lattice.moving,
                    lattice.failing_after,
                    repaired.moves,
                    repaired.failing_after
                ),
            ));
        }
    }
    if !retreated.is_empty() {
        let a = advance_retreated(&problem, &mut control, &fitted, &retreated);
        clock.lap("advance");
        diagnostics.push(Diagnostic::new(
            "boundary_advance",
            format!(
                "{} of the {} boundary points the retreats moved went back towards their fit \
                 ({} of them all the way, {} carrying their interior neighbours) without an \
                 element of their support losing its certificate or falling below min(its \
                 Gauss-point worst, spline.optimize_target)",
                a.advanced,
                retreated.len(),
                a.full,
                a.carried
            ),
        ));
    }
    // Over all passes: which control points differ from the T-mesh nodes.
    boundary.fitted_points = moved_points(&control, &tmesh_control, |f| !movable[f]).0;
    report.moved_nodes = moved_points(&control, &tmesh_control, |f| movable[f]).0;
    report.passes = passes;
    report.witnessed_elements = samples.witnessed_elements() as u64;
    drop(cells);
    if report.moved_nodes > 0 || boundary.fitted_points > 0 {
        // The rational Bézier form of the moved control points (the operators are unchanged).
        let geometries = par::map(&extraction.elements, |b| {
            SplineCell::of(b).rational(&weights, &control, None)
        });
        for (i, (b, g)) in extraction.elements.iter_mut().zip(geometries).enumerate() {
            b.bezier = g.map_err(|source| TSplineError::Bezier {
                bezier: i,
                element: b.element as usize,
                source,
            })?;
        }
    }
    clock.lap("rational form");
    let n = extraction.elements.len();
    world.spawn_batch(extraction.elements.into_iter().enumerate().map(|(i, b)| {
        (
            BezierCell {
                order: i as u32,
                element: b.element,
                chart: b.chart,
                lo: b.lo,
                hi: b.hi,
                reconciled: b.reconciled,
            },
            nonzero_rows(b.functions, b.operator),
            BezierGeometry {
                weights: b.bezier.weights,
                weighted_points: b.bezier.weighted_points,
            },
        )
    }));
    ctx.res.extraction_stats = Some(extraction.stats);
    ctx.res.spline_fit = Some(SplineFit {
        control,
        report,
        boundary,
    });
    ctx.res.bezier_report = None;
    clock.lap("entities");
    Ok(StageReport {
        n_items: n as u64,
        diagnostics,
        phases: clock.into_phases(),
    })
}

/// Per T-spline function: whether the optimisation may move its control point (its T-mesh
/// node is free: the interior nodes; boundary copies and fixed nodes are not).
pub fn movable_functions(model: &TSplineModel, qm: &QualityMesh) -> Vec<bool> {
    model
        .control_index
        .iter()
        .map(|&i| {
            qm.charts
                .get(i as usize)
                .is_some_and(|c| c.motion == NodeMotion::Free)
        })
        .collect()
}

/// What the optimisation passes work on (see [`optimize_passes`]).
pub struct PassProblem<'a> {
    /// The optimised T-mesh (its control net guards the moves).
    pub qm: &'a QualityMesh,
    /// The T-spline (control-point index of the net).
    pub model: &'a TSplineModel,
    /// The Bézier elements.
    pub cells: &'a [SplineCell<'a>],
    /// Per function: whether the optimisation may move it (the free interior nodes).
    pub movable: &'a [bool],
    /// Per function: its weight.
    pub weights: &'a [f64],
    /// Per function: the T-mesh node position (where a retreat puts a fitted point back).
    pub tmesh_control: &'a [DVec3],
    /// Bounding-box diagonal of the input.
    pub diagonal: f64,
    /// `spline` and `jacobians.certificate_depth` are read.
    pub config: &'a Config,
    /// Passes at most ([`MAX_PASSES`] in the stage).
    pub max_passes: u32,
}

impl PassProblem<'_> {
    /// Whether the configuration optimises at all (`spline.optimize_sweeps` or
    /// `spline.untangle_rounds` > 0).
    pub fn optimising(&self) -> bool {
        let fit = self.config.spline.fit();
        fit.max_sweeps > 0 || fit.untangle.max_rounds > 0
    }

    /// The certificate depth (`jacobians.certificate_depth`).
    pub fn depth(&self) -> u32 {
        self.config.jacobians.certificate_depth
    }

    /// The control net the moves are guarded by (floor `spline.optimize_net_floor`).
    fn net(&self) -> ControlNet<'_> {
        ControlNet {
            topology: &self.qm.topology,
            net_index: &self.model.control_index,
            floor: self.config.spline.optimize_net_floor,
        }
    }
}

/// The optimisation passes of the stage (module docs): optimise, certify every element,
/// add the failure points as witnesses, retreat fitted points, and again, at most
/// `max_passes` passes. `on_pass(pass, failing)` is told the number of elements the
/// certificate does not prove positive after each pass it checks. Returns the last pass's
/// report, the number of passes, and the elements the certificate does not prove positive
/// at the returned control points when the last check was after the last pass (`None`:
/// the passes ended unchecked). `clock` gets the laps "optimisation" (the LP and the
/// untangling of [`crate::bezier::optimize`]), "certificate" and "retreat".
pub fn optimize_passes(
    p: &PassProblem<'_>,
    control: &mut [DVec3],
    boundary: &mut BoundaryFitReport,
    samples: &mut SampleData,
    mut on_pass: impl FnMut(u32, usize),
    clock: &mut PhaseClock,
) -> (FitReport, u32, Option<Vec<usize>>) {
    let (cells, movable, weights, tmesh_control) = (p.cells, p.movable, p.weights, p.tmesh_control);
    let fit = p.config.spline.fit();
    // Witnesses alone change nothing without an optimisation to use them.
    let optimising = p.optimising();
    // Per control point: how many retreats moved it.
    let mut steps = vec![0u8; control.len()];
    let depth = p.config.jacobians.certificate_depth;
    let mut passes = 0u32;
    let mut report;
    let mut checked = None;
    loop {
        report = optimize(p, control, &fit, samples);
        clock.lap("optimisation");
        passes += 1;
        if passes >= p.max_passes {
            break;
        }
        let failing = failing_elements(cells, weights, control, depth);
        clock.lap("certificate");
        on_pass(passes, failing.len());
        if failing.is_empty() {
            checked = Some(Vec::new());
            break;
        }
        // The certificate's failure points become samples of their elements, so the next
        // pass sees the folds between the standard samples. An element negative at a sample,
        // or failing again at new points after a pass with witnesses, puts the fitted points
        // it has back towards where the paper has them (on the surface).
        let mut retreating: Vec<usize> = Vec::new();
        let mut witnessed = 0usize;
        for (e, points) in &failing {
            let e = *e;
            let negative = samples.worst()[e] < 0.0 || samples.worst()[e].is_nan();
            let had = !samples.witnesses(e).is_empty();
            if samples.add_witnesses(cells, weights, control, e, points) {
                witnessed += 1;
            }
            if negative || had {
                retreating.push(e);
            }
        }
        let mut reverted = 0u64;
        if boundary.retreats < MAX_RETREATS && boundary.fitted_points > 0 {
            // A fitted point goes half of its fit back at its first retreat and all the way
            // at its second (the fit is kept where half of it suffices).
            let before = control.to_vec();
            for &e in &retreating {
                for &f in cells[e].functions {
                    let f = f as usize;
                    if movable[f] || control[f] == tmesh_control[f] || control[f] != before[f] {
                        continue;
                    }
                    steps[f] += 1;
                    control[f] = if steps[f] >= 2 {
                        tmesh_control[f]
                    } else {
                        tmesh_control[f] + 0.5 * (control[f] - tmesh_control[f])
                    };
                    reverted += 1;
                }
            }
            if reverted > 0 {
                boundary.retreats += 1;
                boundary.reverted_points += reverted;
                // Only the elements the retreated points enter have new samples.
                samples.refresh_changed(cells, weights, control, &before);
            }
        }
        clock.lap("retreat");
        if reverted == 0 && (witnessed == 0 || !optimising) {
            checked = Some(failing.into_iter().map(|f| f.0).collect());
            break;
        }
    }
    (report, passes, checked)
}

/// Steps of [`advance_retreated`], as fractions of the way from a point's position to its fit.
pub const ADVANCE_STEPS: [f64; 3] = [1.0, 0.5, 0.25];

/// After the passes and the repair: each boundary point of `retreated` (ascending) tries to go
/// back towards its fitted position `fitted` ([`ADVANCE_STEPS`], the first that holds is
/// kept), where no element of its support that the certificate proves positive loses that,
/// and none falls below the smaller of its Gauss-point worst and `spline.optimize_target`
/// (Gauss–Seidel: each point sees the moves before it). At each step the point first moves
/// alone; when that does not hold, its movable control-net neighbours (for a boundary copy,
/// the node it was pillowed from) move with it by the same displacement, so the pillow hexes
/// under it are carried instead of stretched, under the same rule over the union of the
/// supports. The retreats put whole elements' fitted points back at once; once the interior
/// has moved, many of them can return (on bunny_4833 the retreats took the boundary from
/// 3.8e-3 to 1.8e-2 of the diagonal from the mesh). Returns how many points moved, how many
/// of them reached their fit, and how many moved with their neighbours.
pub fn advance_retreated(
    p: &PassProblem<'_>,
    control: &mut [DVec3],
    fitted: &[DVec3],
    retreated: &[usize],
) -> AdvanceOutcome {
    let incident = crate::bezier::optimize::incidence(p.cells, control.len());
    let depth = p.depth();
    let target = p.config.spline.optimize_target;
    let carried = carried_neighbours(p, retreated);
    // Per element: its Gauss-point worst and its element with zero faces cancelled (None:
    // no rational form), then the certificate's class.
    let gauss = |e: usize, control: &[DVec3]| {
        p.cells[e]
            .rational(p.weights, control, None)
            .ok()
            .map(|b| gauss_worst_cancelled(&b))
    };
    let class = |b: &RationalBezier| certify(b, depth).class;
    // An element without a rational form counts as not certified with worst −∞.
    const UNMEASURED: (f64, CertificateClass) = (f64::NEG_INFINITY, CertificateClass::NotCertified);
    // Gauss worst and class of the elements seen so far, at the current control points.
    let mut known: Vec<Option<(f64, CertificateClass)>> = vec![None; p.cells.len()];
    let mut out = AdvanceOutcome::default();
    for (&f, neighbours) in retreated.iter().zip(&carried) {
        let start = control[f];
        if start == fitted[f] {
            continue;
        }
        let support_of = |points: &[usize]| -> Vec<usize> {
            let mut s: Vec<usize> = points
                .iter()
                .flat_map(|&g| incident[g].iter().map(|&(e, _)| e as usize))
                .collect();
            s.sort_unstable();
            s.dedup();
            s
        };
        let alone = [f];
        let mut group = vec![f];
        group.extend_from_slice(neighbours);
        let groups: Vec<&[usize]> = if neighbours.is_empty() {
            vec![&alone]
        } else {
            vec![&alone, &group]
        };
        let supports: Vec<Vec<usize>> = groups.iter().map(|g| support_of(g)).collect();
        let unknown: Vec<usize> = supports
            .last()
            .into_iter()
            .flatten()
            .copied()
            .filter(|&e| known[e].is_none())
            .collect();
        let measured = par::map(&unknown, |&e| {
            gauss(e, control).map(|(g, b)| (g, class(&b)))
        });
        for (&e, m) in unknown.iter().zip(measured) {
            known[e] = Some(m.unwrap_or(UNMEASURED));
        }
        let starts: Vec<DVec3> = group.iter().map(|&g| control[g]).collect();
        'steps: for (k, &t) in ADVANCE_STEPS.iter().enumerate() {
            let delta = t * (fitted[f] - start);
            for (points, support) in groups.iter().zip(&supports) {
                for &g in points.iter() {
                    control[g] += delta;
                }
                // The Gauss points first (cheap), then the certificates of the certified.
                let trial = par::map(support, |&e| gauss(e, control));
                let before = |e: usize| known[e].unwrap_or(UNMEASURED);
                let gauss_holds = support.iter().zip(&trial).all(|(&e, g)| {
                    g.as_ref()
                        .is_some_and(|(g, _)| *g >= before(e).0.min(target))
                });
                let classes = if gauss_holds {
                    par::map(&trial, |g| g.as_ref().map(|(_, b)| class(b)))
                } else {
                    Vec::new()
                };
                let holds = gauss_holds
                    && support.iter().zip(&classes).all(|(&e, c)| {
                        before(e).1 != CertificateClass::CertifiedPositive
                            || *c == Some(CertificateClass::CertifiedPositive)
                    });
                if holds {
                    for ((&e, g), c) in support.iter().zip(&trial).zip(&classes) {
                        if let (Some((g, _)), Some(c)) = (g, c) {
                            known[e] = Some((*g, *c));
                        }
                    }
                    out.advanced += 1;
                    out.full += u64::from(k == 0);
                    out.carried += u64::from(points.len() > 1);
                    break 'steps;
                }
                for (&g, &s) in group.iter().zip(&starts) {
                    control[g] = s;
                }
            }
        }
    }
    out
}

/// What [`advance_retreated`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AdvanceOutcome {
    /// Points that moved towards their fit.
    pub advanced: u64,
    /// Of them, points that reached it.
    pub full: u64,
    /// Of them, points that moved with their movable control-net neighbours.
    pub carried: u64,
}

/// Per point of `retreated`: its movable control-net neighbours (spline order, ascending),
/// the points [`advance_retreated`] carries with it.
fn carried_neighbours(p: &PassProblem<'_>, retreated: &[usize]) -> Vec<Vec<usize>> {
    let net = p.net();
    // Net node → spline node.
    let mut function = vec![usize::MAX; net.topology.n_nodes];
    for (a, &i) in net.net_index.iter().enumerate() {
        if let Some(slot) = function.get_mut(i as usize) {
            *slot = a;
        }
    }
    let mut slot = vec![usize::MAX; net.topology.n_nodes];
    for (k, &f) in retreated.iter().enumerate() {
        if let Some(&i) = net.net_index.get(f) {
            if let Some(s) = slot.get_mut(i as usize) {
                *s = k;
            }
        }
    }
    let mut out = vec![Vec::new(); retreated.len()];
    for hex in &net.topology.hexes {
        for [a, b] in crate::math::hex::EDGES {
            let (a, b) = (hex[a as usize] as usize, hex[b as usize] as usize);
            for (x, y) in [(a, b), (b, a)] {
                let (k, g) = (slot[x], function[y]);
                if k != usize::MAX && g != usize::MAX && p.movable.get(g) == Some(&true) {
                    out[k].push(g);
                }
            }
        }
    }
    for n in &mut out {
        n.sort_unstable();
        n.dedup();
    }
    out
}

/// Rounds of the certificate repair at most ([`crate::bezier::repair`]).
pub const REPAIR_ROUNDS: u32 = 20;

/// The certificate repair ([`crate::bezier::repair`]) of the elements the passes leave
/// without a certificate: the movable control points of each move by the LP on the
/// certificate's own coefficients, without taking a certificate from any other element.
pub fn repair(p: &PassProblem<'_>, control: &mut [DVec3]) -> RepairOutcome {
    let step = p.net().shortest_edges(control);
    repair_certificates(
        p.cells,
        p.weights,
        control,
        p.movable,
        &step,
        p.config.spline.fit().trust_box,
        p.config.jacobians.certificate_depth,
        REPAIR_ROUNDS,
    )
}

/// The lattice untangling of the stage ([`crate::bezier::lattice`]): penalty target, lattice
/// sizes and rounds (measured on the bundled bunny's saved state, see the module docs).
pub const LATTICE: LatticeUntangle = LatticeUntangle {
    per_axis: 6,
    per_axis_failing: 10,
    max_rounds: 15,
    iterations: 50,
    outer_rounds: 4,
    depth: 0,
    penalty: 0.2,
    exponent: 2,
};

/// Settings of [`certificate_repair`]: the lattice untangling (its `depth` is replaced by the
/// problem's) and the surface term of its sliding boundary copies, in which a normal shift
/// of `slide_tolerance` × diagonal costs `slide_weight` times one lattice sample at the
/// penalty target's distance 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CertificateRepair {
    /// The lattice untangling.
    pub lattice: LatticeUntangle,
    /// Weight of the surface term (0: the boundary copies slide in their tangent planes
    /// with nothing holding the surface).
    pub slide_weight: f64,
    /// Normal shift (× diagonal) that costs `slide_weight`.
    pub slide_tolerance: f64,
}

/// What the stage runs ([`certificate_repair`]).
pub const CERTIFICATE_REPAIR: CertificateRepair = CertificateRepair {
    lattice: LATTICE,
    slide_weight: 1.0,
    slide_tolerance: 1e-3,
};

/// What the stage does with the elements `failing` that the passes leave not certified:
/// the lattice untangling of their supports (interior points move, boundary copies slide
/// along `target`), then the certificate repair ([`repair`]). The stage passes
/// [`CERTIFICATE_REPAIR`]; `examples/spline_passes` other settings. `clock` gets the laps
/// "lattice untangling" and "certificate repair".
pub fn certificate_repair(
    p: &PassProblem<'_>,
    control: &mut [DVec3],
    failing: &[usize],
    target: &TargetMesh<'_>,
    settings: &CertificateRepair,
    clock: &mut PhaseClock,
) -> (LatticeOutcome, RepairOutcome) {
    let cfg = LatticeUntangle {
        depth: p.depth(),
        ..settings.lattice
    };
    let slide = Slide {
        target: *target,
        weight: settings.slide_weight,
        tolerance: settings.slide_tolerance,
    };
    let lattice = untangle_lattice(
        p.cells,
        p.weights,
        control,
        p.movable,
        failing,
        &cfg,
        Some(&slide),
    );
    clock.lap("lattice untangling");
    let repaired = if lattice.failing_after > 0 {
        repair(p, control)
    } else {
        RepairOutcome::default()
    };
    clock.lap("certificate repair");
    (lattice, repaired)
}

/// The elements the certificate of `certify_jacobians` (at `depth`) does not prove positive,
/// each with its failure points ([`witnesses`], lowest first; empty when its rational form
/// cannot be built). Every element is certified: the folds the samples miss are in
/// elements whose samples are good.
pub fn failing_elements(
    cells: &[SplineCell<'_>],
    weights: &[f64],
    control: &[DVec3],
    depth: u32,
) -> Vec<(usize, Vec<DVec3>)> {
    let found = par::map(cells, |c| {
        c.rational(weights, control, None)
            .map_or(Some(Vec::new()), |element| {
                let w = witnesses(&element, depth, MAX_WITNESSES);
                (!w.is_empty()).then_some(w)
            })
    });
    found
        .into_iter()
        .enumerate()
        .filter_map(|(e, w)| w.map(|w| (e, w)))
        .collect()
}

/// The control-point optimisation ([`crate::bezier::optimize`]) over the extracted elements:
/// the free (interior) T-mesh nodes (`p.movable`) move, the boundary copies stay; each trust
/// box is relative to the node's shortest control-net edge; the guard keeps every
/// control-net corner at or above the smaller of its value and `spline.optimize_net_floor`.
fn optimize(
    p: &PassProblem<'_>,
    control: &mut [DVec3],
    fit: &FitConfig,
    samples: &mut SampleData,
) -> FitReport {
    let net = p.net();
    let step = net.shortest_edges(control);
    optimize_control_points(
        p.cells,
        p.weights,
        control,
        p.movable,
        &step,
        Some(net),
        p.diagonal,
        fit,
        samples,
    )
}
