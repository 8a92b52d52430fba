//! Smoothing of the pillowed T-mesh (paper §3.3): every free node moves toward the mass
//! centre of its neighbouring elements.
//!
//! Reads: `PILLOW`, `PILLOW_POS`, `SURFACE_MAP`, config `smooth`. Writes: `SMOOTH_POS`
//! (every node; resource `smooth_report`). Jacobi update (all new positions from the old
//! ones, parallel over nodes, deterministic), damped by `smooth.omega`, with the quality guard
//! of `quality::smooth` (a move that drops an adjacent virtual hex below `smooth.floor` or
//! below its current quality is undone). Boundary copies move within the input surface: in
//! the patch parameters, mapped back through the §3.1 inverse map
//! (`quality::surface::SurfaceConstraint`); seam copies along their seam; A'..H' stay.
//! Cost: O(iterations · virtual hexes).

use crate::access::Data;
use crate::components::{PillowPos, SmoothPos};
use crate::config::Config;
use crate::error::StageError;
use crate::quality::columns::{gather, scatter};
use crate::quality::surface::SurfaceConstraint;
use crate::quality::{self};
use crate::stage::{Ctx, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::Smooth,
    kind: StageKind::Numeric,
    reads: Data::PILLOW
        .union(Data::PILLOW_POS)
        .union(Data::SURFACE_MAP),
    writes: Data::SMOOTH_POS,
    summary: "mass-centre smoothing, boundary nodes within the surface",
    config_changed: |a: &Config, b: &Config| a.smooth != b.smooth,
    run,
};

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let qm = ctx.res.quality_mesh.as_ref().ok_or(StageError::Missing {
        what: "quality_mesh",
    })?;
    let map = ctx.res.surface_map.clone().ok_or(StageError::Missing {
        what: "surface_map",
    })?;
    let mut pos = gather::<PillowPos>(ctx.world, &qm.nodes, |p| p.0)?;
    let constraint = SurfaceConstraint::new(map.as_ref(), &qm.charts);
    let report = quality::smooth(&qm.topology, &mut pos, &constraint, &ctx.config.smooth)?;
    let nodes = qm.nodes.clone();
    scatter(ctx.world, &nodes, &pos, SmoothPos)?;
    let n_items = u64::from(report.iterations) * nodes.len() as u64;
    ctx.res.smooth_report = Some(report);
    Ok(StageReport {
        n_items,
        diagnostics: Vec::new(),
        phases: Vec::new(),
    })
}
