//! Trace the 12 curves V_iV_j of the cube edges (paper §3.1): Dijkstra on edge lengths, made
//! robust (simple, pairwise disjoint except at corners, in the cube's cyclic order at every
//! corner), refining the working mesh locally where no route exists, and leaving every corner
//! in balanced directions (sectors near 120°; `curves.corner_cone_degrees`), which the pillow
//! hexes at the corner copies A'..H' need to be well shaped.
//!
//! Reads: `INPUT_MESH`, `CORNERS`, config `curves`. Writes: `CUBE_EDGE_PATHS`.
//! Invariant: the curves cut the surface into six disks in cube-face order (verified by
//! `partition_patches`). Cost: 12 early-terminating Dijkstra runs, O(n log n) each.

use crate::access::Data;
use crate::config::Config;
use crate::error::StageError;
use crate::mapping::curves::{curve_length, trace};
use crate::mapping::WorkingMesh;
use crate::resources::CubeEdgePaths;
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::TraceCubeEdges,
    kind: StageKind::Numeric,
    reads: Data::INPUT_MESH.union(Data::CORNERS),
    writes: Data::CUBE_EDGE_PATHS,
    summary: "trace the 12 non-crossing shortest curves between the corners",
    config_changed: |a: &Config, b: &Config| a.curves != b.curves,
    run,
};

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let mesh = &ctx.res.input_mesh;
    let corners = ctx
        .res
        .corners
        .as_ref()
        .expect("invariant: the engine checked that CORNERS exists")
        .vertices;
    let traced = trace(
        &mesh.triangles,
        WorkingMesh::from_input(mesh),
        corners,
        ctx.config.curves.max_refinement_rounds,
        ctx.config.curves.cones(),
    )?;
    let lengths = std::array::from_fn(|k| curve_length(&traced.mesh.positions, &traced.curves[k]));
    let mut diagnostics = Vec::new();
    if traced.refinement_rounds > 0 {
        diagnostics.push(Diagnostic::new(
            "curves_refined",
            format!(
                "{} local refinement rounds added {} vertices to route the curves",
                traced.refinement_rounds,
                traced.mesh.n_vertices() - mesh.n_vertices()
            ),
        ));
    }
    if traced.cones_dropped {
        diagnostics.push(Diagnostic::new(
            "corner_cones_dropped",
            "the balanced departure cones at the corners blocked a curve or needed too \
             much refinement of a coarse mesh; the curves were traced as plain shortest paths \
             (expect poorly shaped hexes at the corners; try other corners, a finer input mesh \
             or a smaller curves.corner_cone_radius)"
                .to_string(),
        ));
    } else if traced.relaxed_cones > 0 {
        diagnostics.push(Diagnostic::new(
            "corner_cones_relaxed",
            format!(
                "{} curve ends left their corner outside the balanced cone",
                traced.relaxed_cones
            ),
        ));
    }
    let n_items = traced.mesh.n_vertices() as u64;
    ctx.res.cube_edge_paths = Some(CubeEdgePaths { traced, lengths });
    Ok(StageReport {
        n_items,
        diagnostics,
        phases: Vec::new(),
    })
}
