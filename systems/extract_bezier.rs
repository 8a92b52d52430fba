//! Gap-free Bézier extraction (paper §4.2, Eq. 7–9; theory note §3.3, §5).
//!
//! Reads: `TSPLINE`, `CONTROL_POINTS`, `PILLOW`, `INPUT_MESH`, config `spline`. Writes: `BEZIER` (one entity
//! per Bézier element with `BezierCell`, `BezierOperator`, `BezierGeometry`; resources
//! `extraction_stats`, `spline_fit`). Per T-mesh
//! element and Bézier box: one operator row per active function from its local knot vectors
//! (1-D knot-insertion rows, tensor product, ξ fastest), then the "measure, then reconcile"
//! step at the irregular zone (theory §3.3: conflicting Bézier slots get one averaged column,
//! in homogeneous form), so the basis is exactly C0 there and unchanged (C2) elsewhere; then
//! w^b = Σ w_i M[i,·] and w^b P^b = Σ w_i M[i,·] C_i with weights 1 and control points = the
//! optimised T-mesh nodes, after the boundary fitting ([`crate::bezier::fit_boundary`],
//! `spline.fit_iterations` > 0: the boundary copies move so that the boundary surface lies on
//! the input mesh; where the optimisation then leaves an element negative at a sample, the
//! fitted points of those elements go back and it runs again, at most
//! [`crate::bezier::fit_boundary::MAX_RETREATS`] times) and the control-point optimisation ([`crate::bezier::optimize`]:
//! the global untangling of [`crate::bezier::untangle`], `spline.untangle_rounds` > 0, then
//! the per-node LP sweeps, `spline.optimize_sweeps` > 0) has moved interior ones to raise the
//! worst sample scaled Jacobian of the Bézier elements (boundary copies stay). A re-run
//! replaces the previous
//! Bézier entities.
//! Cost: O(Bézier elements · IEN · 64), parallel per element. Progress: ticks per zone element
//! in every zone round, per T-mesh element (Step A) and per Bézier element (rational form).

use glam::DVec3;
use hecs::Entity;

use crate::access::Data;
use crate::bezier::fit_boundary::{fit_boundary, TargetMesh, MAX_RETREATS};
use crate::bezier::optimize::{
    optimize_control_points, sample_worsts, ControlNet, FitConfig, FitReport, SplineCell,
};
use crate::bezier::RationalBezier;
use crate::components::{BezierCell, BezierGeometry, BezierOperator};
use crate::config::Config;
use crate::error::StageError;
use crate::par;
use crate::quality::NodeMotion;
use crate::resources::{QualityMesh, SplineFit, TSplineModel};
use crate::stage::{Ctx, StageDesc, StageId, StageKind, StageReport};
use crate::tspline::extract_with_progress;
use crate::tspline::TSplineError;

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
    config_changed: |a: &Config, b: &Config| a.spline != b.spline,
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
    let mut extraction = extract_with_progress(&model.topology, &control, &weights, ctx.progress)?;
    let tmesh_control = control.clone();
    let mut control = control;
    let movable: Vec<bool> = model
        .control_index
        .iter()
        .map(|&i| {
            qm.charts
                .get(i as usize)
                .is_some_and(|c| c.motion == NodeMotion::Free)
        })
        .collect();
    let cells: Vec<SplineCell<'_>> = extraction
        .elements
        .iter()
        .map(|b| SplineCell {
            functions: &b.functions,
            operator: &b.operator,
        })
        .collect();
    let mesh = &ctx.res.input_mesh;
    let diagonal = mesh.diagonal();
    // The boundary first (boundary copies only), then the interior against it.
    let boundary = fit_boundary(
        &cells,
        &weights,
        &mut control,
        &movable,
        &TargetMesh {
            positions: &mesh.positions,
            triangles: &mesh.triangles,
            diagonal,
        },
        &ctx.config.spline.boundary_fit(),
    );
    let fit = ctx.config.spline.fit();
    let mut boundary = boundary;
    let mut report;
    loop {
        report = optimize(
            qm,
            model,
            &cells,
            &movable,
            &mut control,
            &weights,
            ctx.config.spline.optimize_net_floor,
            diagonal,
            &fit,
        );
        // The interior could not unfold every element against the fitted boundary: put the
        // fitted points of the elements still negative back where the paper has them (on the
        // surface), then optimise again from there.
        if report.negative_after == 0 || boundary.retreats >= MAX_RETREATS {
            break;
        }
        let worst = sample_worsts(&cells, &weights, &control);
        let mut reverted = 0u64;
        for (cell, &w) in cells.iter().zip(&worst) {
            if w >= 0.0 {
                continue;
            }
            for &f in cell.functions {
                let f = f as usize;
                if !movable[f] && control[f] != tmesh_control[f] {
                    control[f] = tmesh_control[f];
                    reverted += 1;
                }
            }
        }
        if reverted == 0 {
            break;
        }
        boundary.retreats += 1;
        boundary.reverted_points += reverted;
    }
    // Over all passes: which control points differ from the T-mesh nodes.
    let moved = |f: usize| control[f] != tmesh_control[f];
    boundary.fitted_points = (0..control.len())
        .filter(|&f| !movable[f] && moved(f))
        .count() as u64;
    report.moved_nodes = (0..control.len())
        .filter(|&f| movable[f] && moved(f))
        .count() as u64;
    drop(cells);
    if report.moved_nodes > 0 || boundary.fitted_points > 0 {
        // The rational Bézier form of the moved control points (the operators are unchanged).
        let geometry = par::map(&extraction.elements, |b| {
            let rows: Vec<DVec3> = b.functions.iter().map(|&f| control[f as usize]).collect();
            let w: Vec<f64> = b.functions.iter().map(|&f| weights[f as usize]).collect();
            RationalBezier::from_extraction(&b.operator, &w, &rows)
        });
        for (i, (b, g)) in extraction.elements.iter_mut().zip(geometry).enumerate() {
            b.bezier = g.map_err(|source| TSplineError::Bezier {
                bezier: i,
                element: b.element as usize,
                source,
            })?;
        }
    }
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
    Ok(StageReport {
        n_items: n as u64,
        diagnostics: Vec::new(),
    })
}

/// The control-point optimisation ([`crate::bezier::optimize`]) over the extracted elements:
/// the free (interior) T-mesh nodes (`movable`) move, the boundary copies stay; each trust
/// box is relative to the node's shortest control-net edge; the guard keeps every
/// control-net corner at or above the smaller of its value and `net_floor`.
#[allow(clippy::too_many_arguments)]
fn optimize(
    qm: &QualityMesh,
    model: &TSplineModel,
    cells: &[SplineCell<'_>],
    movable: &[bool],
    control: &mut [DVec3],
    weights: &[f64],
    net_floor: f64,
    diagonal: f64,
    fit: &FitConfig,
) -> FitReport {
    let net = ControlNet {
        topology: &qm.topology,
        net_index: &model.control_index,
        floor: net_floor,
    };
    let step = net.shortest_edges(control);
    optimize_control_points(
        cells,
        weights,
        control,
        movable,
        &step,
        Some(net),
        diagonal,
        fit,
    )
}
