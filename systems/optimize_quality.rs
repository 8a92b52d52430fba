//! Worst-scaled-Jacobian optimisation of the pillowed T-mesh (paper §3.3, Eq. 3–4, Fig. 10).
//!
//! Reads: `PILLOW`, `SMOOTH_POS`, `SURFACE_MAP`, config
//! `untangle`, `optimize`. Writes: `CONTROL_POINTS` (component `ControlPoint` on every node, resource
//! `quality_report`). For each node the position maximising the worst corner scaled
//! Jacobian over its adjacent virtual hexes, after a global untangling phase
//! (`quality::untangle`: regularised shape energy over all interior nodes at once, L-BFGS,
//! which the per-node LP cannot replace on regionally folded octrees) (an element with an edge T-junction counts as 2,
//! with a face T-junction as 4) by an exact small LP per node (`quality::optimize`: the corner
//! determinants are affine in the node position), over the colour classes of a deterministic
//! graph colouring (parallel within a class, Gauss–Seidel between classes), until the worst
//! value stops improving. Boundary copies are optimised within the surface as in `smooth`.
//! Cost: O(sweeps · virtual hexes · LP).

use crate::access::Data;
use crate::components::{ControlPoint, SmoothPos};
use crate::config::Config;
use crate::error::StageError;
use crate::quality::columns::{gather, scatter};
use crate::quality::surface::SurfaceConstraint;
use crate::quality::{self};
use crate::resources::QualityStats;
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::OptimizeQuality,
    kind: StageKind::Numeric,
    reads: Data::PILLOW
        .union(Data::SMOOTH_POS)
        .union(Data::SURFACE_MAP),
    writes: Data::CONTROL_POINTS,
    summary: "global untangling (L-BFGS), then per-node LP maximising the worst scaled Jacobian over virtual hexes",
    config_changed: |a: &Config, b: &Config| a.optimize != b.optimize || a.untangle != b.untangle,
    run,
};

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let qm = ctx.res.quality_mesh.as_ref().ok_or(StageError::Missing {
        what: "quality_mesh",
    })?;
    let map = ctx.res.surface_map.clone().ok_or(StageError::Missing {
        what: "surface_map",
    })?;
    let smooth = ctx.res.smooth_report.clone().ok_or(StageError::Missing {
        what: "smooth_report",
    })?;
    let mut pos = gather::<SmoothPos>(ctx.world, &qm.nodes, |p| p.0)?;
    let constraint = SurfaceConstraint::new(map.as_ref(), &qm.charts);
    let untangle = quality::untangle_with_progress(
        &qm.topology,
        &mut pos,
        &constraint,
        &ctx.config.untangle,
        ctx.progress,
    )?;
    let report = quality::optimize_with_progress(
        &qm.topology,
        &mut pos,
        &constraint,
        &ctx.config.optimize,
        ctx.progress,
    )?;
    let mut diagnostics = Vec::new();
    if report.after.negative > 0 {
        diagnostics.push(Diagnostic::new(
            "tmesh_inverted",
            format!(
                "{} of {} T-mesh elements keep a negative scaled Jacobian after {} sweeps \
                 (worst {:.3e})",
                report.after.negative, report.after.elements, report.sweeps, report.after.worst
            ),
        ));
    }
    let nodes = qm.nodes.clone();
    let n_items = u64::from(report.sweeps) * nodes.len() as u64;
    let stats = QualityStats {
        pillow: qm.summary.clone(),
        smooth,
        untangle,
        optimize: report,
    };
    scatter(ctx.world, &nodes, &pos, ControlPoint)?;
    ctx.res.quality_report = Some(stats);
    Ok(StageReport {
        n_items,
        diagnostics,
    })
}
