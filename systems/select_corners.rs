//! Select the 8 input vertices V0..V7 for the cube corners C0..C7 (paper §3.1).
//!
//! Reads: `INPUT_MESH`, config `corners`. Writes: `CORNERS`.
//! Invariant: 8 distinct, in-range input vertices; the user's override (validated) or the
//! automatic rule of `mapping::corners` (extremal vertices along the 8 diagonal directions of
//! the right-handed, variance-normalised principal-axes frame). Cost: O(n_vertices).

use crate::access::Data;
use crate::config::Config;
use crate::error::StageError;
use crate::mapping::corners;
use crate::resources::Corners;
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::SelectCorners,
    kind: StageKind::Numeric,
    reads: Data::INPUT_MESH,
    writes: Data::CORNERS,
    summary: "select the 8 corner vertices of the cube (principal-axes diagonals or --corners)",
    config_changed: |a: &Config, b: &Config| a.corners != b.corners,
    run,
};

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let mesh = &ctx.res.input_mesh;
    let (vertices, automatic) = match ctx.config.corners.corners {
        Some(c) => {
            corners::validate_override(&c, mesh.n_vertices())?;
            (c, false)
        }
        None => (corners::select_automatic(&mesh.positions)?, true),
    };
    ctx.res.corners = Some(Corners {
        vertices,
        automatic,
    });
    Ok(StageReport {
        n_items: mesh.n_vertices() as u64,
        diagnostics: vec![Diagnostic::new(
            "corners",
            format!(
                "cube corners C0..C7 = vertices {vertices:?} ({})",
                if automatic { "automatic" } else { "override" }
            ),
        )],
        phases: Vec::new(),
    })
}
