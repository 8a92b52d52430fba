//! Cut the surface along the 12 curves into 6 patches, one per cube face (paper §3.1), verify
//! each is a disk bounded by its 4 curves, and split what would collapse in the square.
//!
//! Reads: `INPUT_MESH`, `CUBE_EDGE_PATHS`. Writes: `PATCHES`.
//! Invariant: 6 regions, each with Euler characteristic 1 and boundary = its 4 curves; no
//! interior edge joins two vertices of one curve; no triangle has three boundary vertices.
//! Cost: O(n_triangles).

use crate::access::Data;
use crate::config::Config;
use crate::error::StageError;
use crate::mapping::patches::partition;
use crate::resources::Patches;
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::PartitionPatches,
    kind: StageKind::Numeric,
    reads: Data::INPUT_MESH.union(Data::CUBE_EDGE_PATHS),
    writes: Data::PATCHES,
    summary: "cut the surface into 6 disk patches and check their topology",
    config_changed: |_: &Config, _: &Config| false,
    run,
};

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let paths = ctx
        .res
        .cube_edge_paths
        .as_ref()
        .expect("invariant: the engine checked that CUBE_EDGE_PATHS exists");
    let layout = partition(
        &ctx.res.input_mesh.triangles,
        paths.traced.mesh.clone(),
        paths.traced.curves.clone(),
    )?;
    let mut diagnostics = Vec::new();
    if layout.split_edges + layout.split_triangles > 0 {
        diagnostics.push(Diagnostic::new(
            "patch_splits",
            format!(
                "split {} interior edges joining two vertices of one curve and {} triangles with three boundary vertices",
                layout.split_edges, layout.split_triangles
            ),
        ));
    }
    let n_items = layout.mesh.n_triangles() as u64;
    ctx.res.patches = Some(Patches { layout });
    Ok(StageReport {
        n_items,
        diagnostics,
        phases: Vec::new(),
    })
}
