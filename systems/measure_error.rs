//! Surface error of the boundary faces and the octree report (paper §3.2).
//!
//! Reads: `TMESH`, `NODE_PHYS`, `NODE_KIND`, `SURFACE_MAP`, config `refine`. Writes:
//! `APPROX_ERROR` (resource `octree_report`).
//! Measures every boundary face with the same two-sided measure the subdivision used
//! (`octree::surface_error`), through the world's projected corner nodes, and counts nodes
//! by kind and elements by level. Invariant: `faces_above_eps == 0` unless the level cap
//! stopped refinement (then a `surface_error_above_eps` diagnostic names the count).
//! Cost: O(boundary faces · (samples per face + 81 map evaluations)), parallel per face.

use glam::DVec3;

use crate::access::Data;
use crate::components::{
    BoundaryFace, BoundaryFlags, FaceCell, FaceNodes, NodeKind, PhysCoord, UNIT,
};
use crate::config::Config;
use crate::error::StageError;
use crate::math::cube::CubeFace;
use crate::octree::surface_error::{face_error, BoundarySquare, SampleIndex};
use crate::octree::topology::plane_axes;
use crate::octree::OctreeError;
use crate::par;
use crate::resources::{NodesByKind, OctreeReport};
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::MeasureError,
    kind: StageKind::Numeric,
    reads: Data::TMESH
        .union(Data::NODE_PHYS)
        .union(Data::NODE_KIND)
        .union(Data::SURFACE_MAP),
    writes: Data::APPROX_ERROR,
    summary: "two-sided surface error of the boundary faces; octree report",
    config_changed: |a: &Config, b: &Config| a.refine != b.refine,
    run,
};

fn square(cell: FaceCell, face: CubeFace) -> BoundarySquare {
    let [u, v] = plane_axes(usize::from(cell.axis));
    let unit = f64::from(UNIT);
    BoundarySquare {
        face,
        lo: [
            f64::from(cell.origin[u]) / unit,
            f64::from(cell.origin[v]) / unit,
        ],
        size: f64::from(UNIT >> cell.level) / unit,
    }
}

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let eps = ctx.config.refine.eps;
    let map = ctx
        .res
        .surface_map
        .clone()
        .ok_or(OctreeError::NoSurfaceMap)?;
    let index = ctx
        .res
        .octree_index
        .as_ref()
        .ok_or(OctreeError::IndexMismatch {
            n_index: 0,
            n_world: ctx.world.len() as usize,
        })?;
    let world = &*ctx.world;
    let mut faces: Vec<(BoundarySquare, [DVec3; 4])> = Vec::new();
    for &f in &index.face_entities {
        let mut q = world.query_one::<(&FaceCell, &FaceNodes, &BoundaryFace)>(f);
        let Ok((cell, nodes, boundary)) = q.get() else {
            continue;
        };
        let corners = nodes.0.map(|n| {
            world
                .get::<&PhysCoord>(n)
                .map(|p| p.0)
                .expect("invariant: face nodes are node entities")
        });
        faces.push((square(*cell, boundary.0), corners));
    }
    let samples = SampleIndex::new(map.samples());
    let errors = par::map(&faces, |(sq, corners)| {
        face_error(map.as_ref(), &samples, *sq, corners)
    });
    let errors: Vec<f64> = errors.into_iter().collect::<Result<_, _>>()?;
    let diagonal = index.refinement.diagonal;
    let relative: Vec<f64> = errors.iter().map(|e| e / diagonal).collect();
    let max_error = relative.iter().copied().fold(0.0, f64::max);
    let mean_error = if relative.is_empty() {
        0.0
    } else {
        par::chunked_sum(relative.len(), |i| relative[i]) / relative.len() as f64
    };
    let faces_above_eps = relative.iter().filter(|&&e| e > eps).count() as u64;

    let mut nodes_by_kind = NodesByKind::default();
    let mut boundary_nodes = 0u64;
    for (kind, flags) in world.query::<(&NodeKind, &BoundaryFlags)>().iter() {
        nodes_by_kind.add(*kind);
        boundary_nodes += u64::from(!flags.is_empty());
    }
    let report = OctreeReport {
        nodes: index.node_entities.len() as u64,
        nodes_by_kind,
        boundary_nodes,
        elements: index.element_entities.len() as u64,
        elements_by_level: index.elements_by_level(),
        faces: index.face_entities.len() as u64,
        boundary_faces: faces.len() as u64,
        edges: index.edge_entities.len() as u64,
        eps,
        diagonal,
        max_error,
        mean_error,
        faces_above_eps,
        refinement: index.refinement,
    };
    let mut diagnostics = Vec::new();
    if faces_above_eps > 0 {
        diagnostics.push(Diagnostic::new(
            "surface_error_above_eps",
            format!(
                "{faces_above_eps} of {} boundary faces exceed eps = {eps} (max error {max_error:.3e} x diagonal); refinement stopped at max_level {}",
                faces.len(),
                ctx.config.refine.max_level
            ),
        ));
    }
    ctx.res.octree_report = Some(report);
    Ok(StageReport {
        n_items: faces.len() as u64,
        diagnostics,
        phases: Vec::new(),
    })
}
