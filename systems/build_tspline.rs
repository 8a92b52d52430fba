//! The solid T-spline topology (paper §2, §3.4, §4.1; theory note §1–§5).
//!
//! Reads: `TMESH`, `PILLOW`. Writes: `TSPLINE` (resource `tspline`). Places the octree leaves
//! and the pillow layer in one global integer frame with the 12 crease seams
//! (`tspline::Placement`, units of 2^-20, pillow interval c = `pillow.c`), classifies the
//! nodes (regular, edge/face T-junction, partial extraordinary, extraordinary), infers every
//! node's knot intervals exactly by the closed-rectangle ray rule with the boundary
//! convention and the mirror rule at the irregular edges, finds every element's active
//! functions (IEN) by a search with a geometric stop, and its Bézier boxes (theory §5.1).
//! Each topology node is tied to its control point: an octree node or a pillow copy.
//! Cost: O(elements · IEN size), parallel per element. Progress: one tick per node (knot
//! intervals) and per element (IEN, Bézier boxes).

use std::collections::HashMap;

use crate::access::Data;
use crate::components::{MAX_LEVEL, UNIT};
use crate::config::Config;
use crate::error::StageError;
use crate::resources::TSplineModel;
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};
use crate::tspline::{node_sources, NodeSource, Placement, TSplineTopology};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::BuildTspline,
    kind: StageKind::Structural,
    reads: Data::TMESH.union(Data::PILLOW),
    writes: Data::TSPLINE,
    summary: "T-spline topology: node kinds, knot intervals, IENs, Bézier boxes",
    config_changed: |a: &Config, b: &Config| a.spline != b.spline,
    run,
};

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    if !ctx.config.spline.enabled {
        ctx.res.tspline = None;
        return Ok(super::spline_disabled());
    }
    let index = ctx
        .res
        .octree_index
        .as_ref()
        .ok_or(StageError::missing("octree_index"))?;
    let qm = ctx
        .res
        .quality_mesh
        .as_ref()
        .ok_or(StageError::missing("quality_mesh"))?;
    let leaves: Vec<(u32, [u32; 3])> = index
        .leaves
        .iter()
        .map(|l| {
            let s = l.size();
            (u32::from(l.level), l.origin().map(|o| o / s))
        })
        .collect();
    let c_units = (qm.c * f64::from(UNIT)).round() as i64;
    let placement = Placement::from_octree_leaves(u32::from(MAX_LEVEL), &leaves, c_units)?;
    let topology = TSplineTopology::build_with_progress(&placement, ctx.progress)?;
    // Control points: octree nodes by key, copies by their original's key.
    let copy_of_original: HashMap<u32, u32> = qm
        .copy_of
        .iter()
        .enumerate()
        .map(|(c, &o)| (o, (qm.n_octree_nodes + c) as u32))
        .collect();
    let control_index = node_sources(&topology)
        .into_iter()
        .map(|src| {
            let (key, copy) = match src {
                NodeSource::Octree(k) => (k, false),
                NodeSource::PillowCopy(k) => (k, true),
            };
            let octree = index
                .node_index(key)
                .ok_or(StageError::missing("T-spline node without an octree node"))?
                as u32;
            if copy {
                copy_of_original
                    .get(&octree)
                    .copied()
                    .ok_or(StageError::missing(
                        "T-spline slab node without a pillow copy",
                    ))
            } else {
                Ok(octree)
            }
        })
        .collect::<Result<Vec<u32>, StageError>>()?;
    let summary = topology.summary();
    let mut diagnostics = Vec::new();
    if summary.n_holonomy_flags > 0 {
        diagnostics.push(Diagnostic::new(
            "tspline_holonomy",
            format!(
                "{} nodes are reached through two frame paths with different transforms \
                 (theory §2.6); the reconciliation of the irregular zone covers them",
                summary.n_holonomy_flags
            ),
        ));
    }
    let n = topology.nodes.len() as u64;
    ctx.res.tspline = Some(TSplineModel {
        topology,
        control_index,
        summary,
    });
    Ok(StageReport {
        n_items: n,
        diagnostics,
        phases: Vec::new(),
    })
}
