//! Boundary nodes onto the input surface through the inverse map (paper §3.2).
//!
//! Reads: `TMESH`, `SURFACE_MAP`. Writes: `NODE_PHYS` (boundary nodes only).
//! Every node on ∂\[0,1\]³ gets `PhysCoord = surface_point(ParamCoord)`, so it lies exactly on
//! the surface (for the patch map: inside the input triangle that contains its parameters,
//! by barycentric coordinates). Interior nodes are left to `relocate_interior`.
//! Cost: O(boundary nodes) map evaluations, parallel.

use glam::DVec3;

use crate::access::Data;
use crate::components::{BoundaryFlags, ParamCoord, PhysCoord};
use crate::config::Config;
use crate::error::StageError;
use crate::octree::OctreeError;
use crate::par;
use crate::stage::{Ctx, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::ProjectBoundary,
    kind: StageKind::Numeric,
    reads: Data::TMESH.union(Data::SURFACE_MAP),
    writes: Data::NODE_PHYS,
    summary: "boundary nodes onto the surface through the inverse map",
    config_changed: |_: &Config, _: &Config| false,
    run,
};

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let map = ctx
        .res
        .surface_map
        .clone()
        .ok_or(OctreeError::NoSurfaceMap)?;
    let params: Vec<DVec3> = ctx
        .world
        .query::<(&ParamCoord, &BoundaryFlags)>()
        .iter()
        .filter(|(_, flags)| !flags.is_empty())
        .map(|(p, _)| p.0)
        .collect();
    let projected = par::map(&params, |&p| map.surface_point(p));
    if let Some(i) = projected.iter().position(|q| !q.is_finite()) {
        return Err(OctreeError::NonFiniteSurfacePoint {
            cube: params[i].to_array(),
        }
        .into());
    }
    let mut next = projected.into_iter();
    for (phys, flags) in ctx.world.query_mut::<(&mut PhysCoord, &BoundaryFlags)>() {
        if !flags.is_empty() {
            phys.0 = next.next().expect("invariant: same query order twice");
        }
    }
    Ok(StageReport {
        n_items: params.len() as u64,
        diagnostics: Vec::new(),
        phases: Vec::new(),
    })
}
