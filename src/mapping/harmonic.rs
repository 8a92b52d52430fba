//! The harmonic map of each patch onto its unit square (Eq. 1–2), with the mean-value
//! fallback where cotangent weights fold triangles over.
//!
//! Boundary vertices sit at their curve's chord-length parameter on the square's sides;
//! interior vertices solve Σ_j w_ij (f(V_j) − f(V_i)) = 0. Every mapped coordinate is
//! quantised to a multiple of 2⁻⁵² (see [`super::quantize`]) *before* the exact orientation
//! check, so the stored map is the checked one.

use glam::{DVec2, DVec3};

use super::patches::{face_curve_mask, PatchLayout};
use super::predicates::orient2d;
use super::{quantize, solve, weights, MappingError};
use crate::math::cube::CubeFace;

/// Which weights produced a patch's final map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WeightKind {
    /// Cotangent (harmonic) weights, Eq. (2).
    Cotangent,
    /// Mean-value weights (Floater 2003), used where cotangent weights flip triangles.
    MeanValue,
}

/// The mapped triangulation of one patch.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PatchSolution {
    /// The cube face.
    pub face: CubeFace,
    /// Working-mesh triangles of the patch, increasing.
    pub triangles: Vec<u32>,
    /// Working-mesh vertices of the patch (local index → global).
    pub vertices: Vec<u32>,
    /// Square coordinates per local vertex (quantised).
    pub uv: Vec<DVec2>,
    /// The triangles in local vertex indices.
    pub local_triangles: Vec<[u32; 3]>,
    /// Interior (solved) vertices.
    pub n_interior: usize,
    /// Flipped or degenerate triangles with cotangent weights.
    pub flips_cot: usize,
    /// Flipped or degenerate triangles in the final map (0 on success).
    pub flips_final: usize,
    /// The weights of the final map.
    pub weights: WeightKind,
}

fn count_flips(uv: &[DVec2], tris: &[[u32; 3]]) -> usize {
    tris.iter()
        .filter(|t| orient2d(uv[t[0] as usize], uv[t[1] as usize], uv[t[2] as usize]) <= 0.0)
        .count()
}

/// The shortest non-zero edge of the mapped triangles (`f64::INFINITY` if none): how far
/// the map compresses the patch, against the 2⁻⁵² grid of [`super::quantize`].
fn shortest_mapped_edge(uv: &[DVec2], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .map(|(a, b)| (uv[a as usize] - uv[b as usize]).length())
        .filter(|&d| d > 0.0)
        .fold(f64::INFINITY, f64::min)
}

/// Maps patch `face` of `layout`; `cube` holds the cube position of every boundary vertex
/// (other entries are ignored).
pub fn solve_patch(
    layout: &PatchLayout,
    face: CubeFace,
    cube: &[DVec3],
) -> Result<PatchSolution, MappingError> {
    let mesh = &layout.mesh;
    let f = face.index() as u8;
    let mask = face_curve_mask(face);
    let triangles: Vec<u32> = (0..mesh.n_triangles() as u32)
        .filter(|&t| layout.triangle_face[t as usize] == f)
        .collect();
    let mut local = vec![u32::MAX; mesh.n_vertices()];
    let mut vertices = Vec::new();
    // Boundary vertices first, then interior ones: unknowns are a contiguous tail.
    for pass in [true, false] {
        for &t in &triangles {
            for &v in &mesh.triangles[t as usize] {
                let on_boundary = layout.curve_mask[v as usize] & mask != 0;
                if on_boundary == pass && local[v as usize] == u32::MAX {
                    local[v as usize] = vertices.len() as u32;
                    vertices.push(v);
                }
            }
        }
    }
    let n_boundary = vertices
        .iter()
        .take_while(|&&v| layout.curve_mask[v as usize] & mask != 0)
        .count();
    let n_interior = vertices.len() - n_boundary;
    let local_triangles: Vec<[u32; 3]> = triangles
        .iter()
        .map(|&t| mesh.triangles[t as usize].map(|v| local[v as usize]))
        .collect();
    let mut uv: Vec<DVec2> = vertices
        .iter()
        .take(n_boundary)
        .map(|&v| face.project(cube[v as usize]))
        .collect();
    uv.resize(vertices.len(), DVec2::ZERO);
    let pos: Vec<DVec3> = vertices
        .iter()
        .map(|&v| mesh.positions[v as usize])
        .collect();
    let unknown = |i: u32| (i as usize).checked_sub(n_boundary);

    let solve_with = |kind: WeightKind| -> Result<Vec<DVec2>, MappingError> {
        let mut trip = Vec::with_capacity(local_triangles.len() * 9);
        let mut rhs = vec![[0.0f64; 2]; n_interior];
        let mut add = |i: u32, j: u32, w: f64, trip: &mut Vec<(u32, u32, f64)>| {
            if let Some(r) = unknown(i) {
                trip.push((r as u32, r as u32, w));
                match unknown(j) {
                    Some(c) => trip.push((r as u32, c as u32, -w)),
                    None => {
                        rhs[r][0] += w * uv[j as usize].x;
                        rhs[r][1] += w * uv[j as usize].y;
                    }
                }
            }
        };
        match kind {
            WeightKind::Cotangent => {
                // Sum Eq. (2) per edge first (one entry per edge, lower triangle only: the
                // Cholesky reads only that side), in first-touch order.
                let mut slot = vec![u32::MAX; mesh.topology.n_edges()];
                let mut ends: Vec<([u32; 2], f64)> = Vec::with_capacity(local_triangles.len() * 2);
                for (tri, &t) in local_triangles.iter().zip(&triangles) {
                    let cots = weights::triangle_cots(tri.map(|v| pos[v as usize]));
                    let edges = mesh.topology.triangle_edges[t as usize];
                    for k in 0..3 {
                        // Corner k is opposite the triangle's edge k+1 (corners k+1, k+2).
                        let e = edges[(k + 1) % 3] as usize;
                        if slot[e] == u32::MAX {
                            slot[e] = ends.len() as u32;
                            ends.push(([tri[(k + 1) % 3], tri[(k + 2) % 3]], 0.0));
                        }
                        ends[slot[e] as usize].1 += cots[k];
                    }
                }
                let mut diag = vec![0.0f64; n_interior];
                for &([i, j], w) in &ends {
                    match (unknown(i), unknown(j)) {
                        (Some(r), Some(c)) => {
                            diag[r] += w;
                            diag[c] += w;
                            trip.push((r.max(c) as u32, r.min(c) as u32, -w));
                        }
                        (Some(r), None) | (None, Some(r)) => {
                            let b = if unknown(i).is_some() { j } else { i };
                            diag[r] += w;
                            rhs[r][0] += w * uv[b as usize].x;
                            rhs[r][1] += w * uv[b as usize].y;
                        }
                        (None, None) => {}
                    }
                }
                trip.extend(
                    diag.iter()
                        .enumerate()
                        .map(|(r, &d)| (r as u32, r as u32, d)),
                );
            }
            WeightKind::MeanValue => {
                for tri in &local_triangles {
                    let w = weights::triangle_mean_value(tri.map(|v| pos[v as usize]));
                    for k in 0..3 {
                        add(tri[k], tri[(k + 1) % 3], w[k][0], &mut trip);
                        add(tri[k], tri[(k + 2) % 3], w[k][1], &mut trip);
                    }
                }
            }
        }
        let (solver, result) = match kind {
            WeightKind::Cotangent => ("cholesky", solve::solve_spd(n_interior, &trip, &rhs)),
            WeightKind::MeanValue => ("lu", solve::solve_general(n_interior, &trip, &rhs)),
        };
        let x = result.map_err(|reason| MappingError::SolveFailed {
            face: face.index(),
            solver,
            unknowns: n_interior,
            reason,
        })?;
        let bad = x
            .iter()
            .filter(|x| !(x[0].is_finite() && x[1].is_finite()))
            .count();
        if bad > 0 {
            return Err(MappingError::NonFinite {
                face: face.index(),
                count: bad,
            });
        }
        let mut out = uv.clone();
        for (i, xi) in x.iter().enumerate() {
            out[n_boundary + i] = DVec2::new(quantize(xi[0]), quantize(xi[1]));
        }
        Ok(out)
    };

    let (uv, flips_cot, flips_final, weights) = if n_interior == 0 {
        let flips = count_flips(&uv, &local_triangles);
        (uv, flips, flips, WeightKind::Cotangent)
    } else {
        let cot = solve_with(WeightKind::Cotangent)?;
        let flips_cot = count_flips(&cot, &local_triangles);
        if flips_cot == 0 {
            (cot, 0, 0, WeightKind::Cotangent)
        } else {
            let mv = solve_with(WeightKind::MeanValue)?;
            let flips = count_flips(&mv, &local_triangles);
            (mv, flips_cot, flips, WeightKind::MeanValue)
        }
    };
    if flips_final > 0 {
        return Err(MappingError::FlippedTriangles {
            face: face.index(),
            flipped: flips_final,
            with_cot: flips_cot,
            shortest_edge: shortest_mapped_edge(&uv, &local_triangles),
        });
    }
    Ok(PatchSolution {
        face,
        triangles,
        vertices,
        uv,
        local_triangles,
        n_interior,
        flips_cot,
        flips_final,
        weights,
    })
}

/// Area ratio (mapped / original, each normalised by its patch total) and angle distortion
/// (degrees) statistics of one patch: `[min ratio, max ratio, mean |Δangle|, max |Δangle|]`.
pub fn distortion(sol: &PatchSolution, positions: &[DVec3]) -> [f64; 4] {
    let p3 = |v: u32| positions[sol.vertices[v as usize] as usize];
    let area3: Vec<f64> = sol
        .local_triangles
        .iter()
        .map(|t| 0.5 * (p3(t[1]) - p3(t[0])).cross(p3(t[2]) - p3(t[0])).length())
        .collect();
    let total3 = area3.iter().fold(0.0, |a, &b| a + b);
    let (mut lo, mut hi, mut sum, mut max) = (f64::INFINITY, 0.0f64, 0.0, 0.0f64);
    for (t, tri) in sol.local_triangles.iter().enumerate() {
        let q = tri.map(|v| sol.uv[v as usize]);
        let area2 = 0.5 * (q[1] - q[0]).perp_dot(q[2] - q[0]);
        let ratio = area2 / (area3[t] / total3);
        lo = lo.min(ratio);
        hi = hi.max(ratio);
        for k in 0..3 {
            let (a, b, c) = (k, (k + 1) % 3, (k + 2) % 3);
            let a3 = (p3(tri[b]) - p3(tri[a])).angle_between(p3(tri[c]) - p3(tri[a]));
            let a2 = (q[b] - q[a]).angle_to(q[c] - q[a]).abs();
            let d = (a3 - a2).abs().to_degrees();
            sum += d;
            max = max.max(d);
        }
    }
    let mean = sum / (3 * sol.local_triangles.len()).max(1) as f64;
    [lo, hi, mean, max]
}
