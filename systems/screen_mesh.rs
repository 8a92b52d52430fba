//! Screen the input surface: area, volume, triangle quality, self-intersections.
//!
//! Reads: `INPUT_MESH`, config `mesh`. Writes: `SURFACE_STATS`.
//! Invariant: under the `reject` policy (default) the input has no intersecting triangle pair
//! (exact test, see `mesh::self_intersect`: pairs without a common vertex meeting anywhere,
//! pairs with a common vertex meeting beyond it, neighbours folded onto each other); a
//! self-intersecting input fails with `InputDefect::SelfIntersections`. Under `warn` the pairs
//! are counted in `SurfaceStats` and reported as a `self_intersections` diagnostic.
//! Cost: O(n_triangles) for the statistics, O(n_triangles) expected for the grid screen
//! (pairs per cell bounded for meshes with bounded triangle size ratio), parallel.

use crate::access::Data;
use crate::config::{Config, SelfIntersectionPolicy};
use crate::error::StageError;
use crate::mesh::{self_intersections, InputDefect, MAX_LISTED};
use crate::par;
use crate::resources::SurfaceStats;
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::ScreenMesh,
    kind: StageKind::Numeric,
    reads: Data::INPUT_MESH,
    writes: Data::SURFACE_STATS,
    summary: "surface statistics and self-intersection screen of the input mesh",
    config_changed: |a: &Config, b: &Config| a.mesh != b.mesh,
    run,
};

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let mesh = &ctx.res.input_mesh;
    let per_triangle = par::map_range(mesh.n_triangles(), |t| {
        let [a, b, c] = mesh.triangle_positions(t);
        let (ab, bc, ca) = ((b - a).length(), (c - b).length(), (a - c).length());
        let area = 0.5 * (b - a).cross(c - a).length();
        let longest = ab.max(bc).max(ca);
        let quality = 2.0 * 3f64.sqrt() * area / (longest * (ab + bc + ca));
        (area, ab.min(bc).min(ca), longest, quality)
    });
    let area = par::chunked_sum(per_triangle.len(), |t| per_triangle[t].0);
    let edge_min = per_triangle
        .iter()
        .map(|t| t.1)
        .fold(f64::INFINITY, f64::min);
    let edge_max = per_triangle.iter().map(|t| t.2).fold(0.0, f64::max);
    let min_quality = per_triangle.iter().map(|t| t.3).fold(1.0, f64::min);
    let intersections = self_intersections(mesh, MAX_LISTED);
    let mut diagnostics = Vec::new();
    if intersections.count > 0 {
        match ctx.config.mesh.self_intersections {
            SelfIntersectionPolicy::Reject => {
                return Err(StageError::Input(InputDefect::SelfIntersections {
                    count: intersections.count,
                    first: intersections.first,
                }));
            }
            SelfIntersectionPolicy::Warn => diagnostics.push(Diagnostic::new(
                "self_intersections",
                format!(
                    "{} pairs of triangles intersect ({} of them share a vertex and cross beyond it; first pairs: {:?}); continuing because mesh.self_intersections = \"warn\"",
                    intersections.count, intersections.sharing_vertex, intersections.first
                ),
            )),
        }
    }
    let stats = SurfaceStats {
        vertices: mesh.n_vertices(),
        edges: mesh.topology.n_edges(),
        triangles: mesh.n_triangles(),
        bbox: mesh.bbox,
        diagonal: mesh.diagonal(),
        area,
        volume: mesh.volume(),
        edge_length: [edge_min, edge_max],
        min_quality,
        self_intersecting_pairs: intersections.count,
        first_intersecting_pairs: intersections.first,
    };
    let n_items = stats.triangles as u64;
    ctx.res.surface_stats = Some(stats);
    Ok(StageReport {
        n_items,
        diagnostics,
        phases: Vec::new(),
    })
}
