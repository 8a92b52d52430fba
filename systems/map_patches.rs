//! Map each patch onto its unit-square cube face (paper §3.1, Eq. 1–2) and build the inverse
//! map ∂[0,1]³ → surface.
//!
//! Reads: `INPUT_MESH`, `CORNERS`, `CUBE_EDGE_PATHS`, `PATCHES`. Writes: `PATCH_MAP`,
//! `SURFACE_MAP`.
//! Invariant: every mapped triangle is strictly counter-clockwise (exact predicate) on its
//! face: cotangent weights, re-solved with mean-value weights where they flip; each face's
//! mapped area is 1. Cost: one sparse Cholesky (rarely one LU) per patch, patches in
//! parallel; O(n) point-location grids.

use std::sync::Arc;

use glam::DVec3;

use crate::access::Data;
use crate::config::Config;
use crate::error::StageError;
use crate::mapping::curves::{chord_params, edge_point};
use crate::mapping::harmonic::{distortion, solve_patch, WeightKind};
use crate::mapping::locate::TriangleGrid;
use crate::mapping::predicates::orient2d_fast;
use crate::mapping::MappingError;
use crate::math::cube::CubeFace;
use crate::par;
use crate::resources::{CurveParams, FacePatch, MappingReport, PatchMap, PatchReport};
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::MapPatches,
    kind: StageKind::Numeric,
    reads: Data::INPUT_MESH
        .union(Data::CORNERS)
        .union(Data::CUBE_EDGE_PATHS)
        .union(Data::PATCHES),
    writes: Data::PATCH_MAP.union(Data::SURFACE_MAP),
    summary:
        "harmonic map of each patch onto its cube face (mean-value where it folds), inverse map",
    config_changed: |_: &Config, _: &Config| false,
    run,
};

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let input = &ctx.res.input_mesh;
    let corners = ctx
        .res
        .corners
        .as_ref()
        .expect("invariant: the engine checked that CORNERS exists");
    let paths = ctx
        .res
        .cube_edge_paths
        .as_ref()
        .expect("invariant: the engine checked that CUBE_EDGE_PATHS exists");
    let layout = &ctx
        .res
        .patches
        .as_ref()
        .expect("invariant: the engine checked that PATCHES exists")
        .layout;
    let mesh = &layout.mesh;
    // Cube positions of the boundary vertices: chord-length parameters along each curve.
    let curves: Vec<CurveParams> = layout
        .curves
        .iter()
        .map(|c| CurveParams {
            vertices: c.clone(),
            params: chord_params(&mesh.positions, c),
        })
        .collect();
    let mut cube = vec![DVec3::splat(f64::NAN); mesh.n_vertices()];
    for (k, c) in curves.iter().enumerate() {
        for (&v, &t) in c.vertices.iter().zip(&c.params) {
            cube[v as usize] = edge_point(k, t);
        }
    }
    let progress = ctx.progress;
    progress.start("harmonic map: patches", CubeFace::ALL.len() as u64);
    let solutions = par::map(&CubeFace::ALL, |&face| {
        let s = solve_patch(layout, face, &cube);
        progress.inc(1);
        s
    });
    progress.finish();
    let mut faces = Vec::with_capacity(6);
    for s in solutions {
        let s = s?;
        let grid = TriangleGrid::build(&s.uv, &s.local_triangles);
        faces.push(FacePatch { solution: s, grid });
    }
    for fp in &faces {
        let s = &fp.solution;
        for (i, &v) in s
            .vertices
            .iter()
            .enumerate()
            .skip(s.vertices.len() - s.n_interior)
        {
            cube[v as usize] = s.face.embed(s.uv[i]);
        }
    }
    let mut diagnostics = Vec::new();
    let stats = par::map(&faces, |fp| distortion(&fp.solution, &mesh.positions));
    let mut patches = Vec::with_capacity(6);
    for (fp, st) in faces.iter().zip(stats) {
        let s = &fp.solution;
        let mapped_area = par::chunked_sum(s.local_triangles.len(), |t| {
            let [a, b, c] = s.local_triangles[t].map(|v| s.uv[v as usize]);
            0.5 * orient2d_fast(a, b, c)
        });
        if (mapped_area - 1.0).abs() > 1e-12 {
            return Err(StageError::Mapping(MappingError::AreaMismatch {
                face: s.face.index(),
                area: mapped_area,
            }));
        }
        if s.weights == WeightKind::MeanValue {
            diagnostics.push(Diagnostic::new(
                "mean_value_fallback",
                format!(
                    "patch {:?}: cotangent weights flipped {} of {} triangles; mean-value weights flip 0",
                    s.face,
                    s.flips_cot,
                    s.triangles.len()
                ),
            ));
        }
        patches.push(PatchReport {
            face: s.face,
            triangles: s.triangles.len(),
            interior_vertices: s.n_interior,
            boundary_vertices: s.vertices.len() - s.n_interior,
            flips_cot: s.flips_cot,
            flips_final: s.flips_final,
            weights: s.weights,
            min_area_ratio: st[0],
            max_area_ratio: st[1],
            mean_angle_distortion_deg: st[2],
            max_angle_distortion_deg: st[3],
            mapped_area,
        });
    }
    let report = MappingReport {
        corners: corners.vertices,
        automatic_corners: corners.automatic,
        curve_lengths: paths.lengths,
        curve_edges: std::array::from_fn(|k| layout.curves[k].len() - 1),
        refinement_rounds: paths.traced.refinement_rounds,
        corner_sectors_deg: paths.traced.corner_sectors_deg,
        corner_sector_range_deg: paths
            .traced
            .corner_sectors_deg
            .iter()
            .flatten()
            .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], &a| {
                [lo.min(a), hi.max(a)]
            }),
        relaxed_cones: paths.traced.relaxed_cones,
        cones_dropped: paths.traced.cones_dropped,
        split_edges: layout.split_edges,
        split_triangles: layout.split_triangles,
        input_vertices: input.n_vertices(),
        working_vertices: mesh.n_vertices(),
        working_triangles: mesh.n_triangles(),
        patches,
    };
    let n_items = mesh.n_triangles() as u64;
    // The statistics above are computed relative to the working mesh's offset (placement
    // invariant); the map evaluates surface points in model coordinates.
    let mut absolute = mesh.clone();
    absolute.make_absolute(&input.positions);
    let map = Arc::new(PatchMap::new(
        input.triangles.clone(),
        absolute,
        layout.triangle_face.clone(),
        cube,
        corners.vertices,
        curves,
        faces,
        report,
    ));
    ctx.res.surface_map = Some(map.clone());
    ctx.res.patch_map = Some(map);
    Ok(StageReport {
        n_items,
        diagnostics,
        phases: Vec::new(),
    })
}
