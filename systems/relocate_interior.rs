//! Interior nodes by the averages of paper §3.2 (Fig. 6), coarse to fine.
//!
//! Reads: `TMESH`, `NODE_PHYS` (the projected boundary nodes). Writes: `NODE_PHYS`
//! (interior nodes only). Interior edge nodes = mean of the edge's end points; interior face
//! nodes = mass centre of the face (mean of its corners); interior body nodes = weighted
//! average of the mass centres of the 8 children around them, equal weights, at the fixed
//! point (see `octree::relocate` for the closed form and the evaluation order: level by
//! level from the root, each cell's edge and face nodes before its body node).
//! Invariant: an affine boundary gives the same affine interior; edge T-junctions lie on
//! their coarse edges. Cost: O(internal cells · 27), parallel per level.

use glam::DVec3;

use crate::access::Data;
use crate::components::{BoundaryFlags, PhysCoord};
use crate::config::Config;
use crate::error::StageError;
use crate::octree::relocate::relocate_interior;
use crate::octree::OctreeError;
use crate::stage::{Ctx, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::RelocateInterior,
    kind: StageKind::Numeric,
    reads: Data::TMESH.union(Data::NODE_PHYS),
    writes: Data::NODE_PHYS,
    summary: "interior nodes by edge, face and body averages, coarse to fine",
    config_changed: |_: &Config, _: &Config| false,
    run,
};

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let index = ctx
        .res
        .octree_index
        .as_ref()
        .ok_or(OctreeError::IndexMismatch {
            n_index: 0,
            n_world: ctx.world.len() as usize,
        })?;
    let n_world = ctx.world.query::<&PhysCoord>().iter().count();
    let mut positions = Vec::with_capacity(n_world);
    let mut flags = Vec::with_capacity(n_world);
    for &e in &index.node_entities {
        let (p, f) = ctx
            .world
            .query_one_mut::<(&PhysCoord, &BoundaryFlags)>(e)
            .map_err(|_| OctreeError::IndexMismatch {
                n_index: index.node_entities.len(),
                n_world,
            })?;
        positions.push(p.0);
        flags.push(*f);
    }
    relocate_interior(&index.leaves, index.node_lookup(), &flags, &mut positions);
    let mut n_interior = 0u64;
    for ((&e, p), f) in index.node_entities.iter().zip(&positions).zip(&flags) {
        if f.is_empty() {
            n_interior += 1;
            if let Ok(phys) = ctx.world.query_one_mut::<&mut PhysCoord>(e) {
                phys.0 = *p;
            }
        }
    }
    if positions.iter().any(|p: &DVec3| !p.is_finite()) {
        return Err(StageError::NonFinite {
            data: Data::NODE_PHYS,
            n_entities: positions.iter().filter(|p| !p.is_finite()).count() as u64,
        });
    }
    Ok(StageReport {
        n_items: n_interior,
        diagnostics: Vec::new(),
        phases: Vec::new(),
    })
}
