//! Gap-free Bézier extraction (paper §4.2, Eq. 7–9; theory note §3.3, §5).
//!
//! Reads: `TSPLINE`, `CONTROL_POINTS`. Writes: `BEZIER` (one entity per Bézier element with
//! `BezierCell`, `BezierOperator`, `BezierGeometry`; resource `extraction_stats`). Per T-mesh
//! element and Bézier box: one operator row per active function from its local knot vectors
//! (1-D knot-insertion rows, tensor product, ξ fastest), then the "measure, then reconcile"
//! step at the irregular zone (theory §3.3: conflicting Bézier slots get one averaged column,
//! in homogeneous form), so the basis is exactly C0 there and unchanged (C2) elsewhere; then
//! w^b = Σ w_i M[i,·] and w^b P^b = Σ w_i M[i,·] C_i with control points = the optimised
//! T-mesh nodes and weights 1. A re-run replaces the previous Bézier entities.
//! Cost: O(Bézier elements · IEN · 64), parallel per element. Progress: ticks per zone element
//! in every zone round, per T-mesh element (Step A) and per Bézier element (rational form).

use hecs::Entity;

use crate::access::Data;
use crate::components::{BezierCell, BezierGeometry, BezierOperator};
use crate::config::Config;
use crate::error::StageError;
use crate::stage::{Ctx, StageDesc, StageId, StageKind, StageReport};
use crate::tspline::extract_with_progress;

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::ExtractBezier,
    kind: StageKind::Structural,
    reads: Data::TSPLINE.union(Data::CONTROL_POINTS),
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
    let extraction = extract_with_progress(&model.topology, &control, &weights, ctx.progress)?;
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
    ctx.res.bezier_report = None;
    Ok(StageReport {
        n_items: n as u64,
        diagnostics: Vec::new(),
    })
}
