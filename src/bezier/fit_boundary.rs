//! Boundary fitting (issue #6 item 5): the spline's boundary control points are moved so that
//! its boundary surface lies on the input mesh.
//!
//! The paper places the boundary control points on the surface and accepts the spline's
//! smoothing: the boundary surface then lies up to ~1–2 % of the diagonal inside the mesh
//! (README "Table 1"). This step is a least-squares fit with foot-point correction:
//!
//! 1. **The boundary surface is linear in the control points.** Under the B0 convention
//!    (docs/tspline-theory.md §2.4) every homogeneous Bernstein coefficient on a boundary face
//!    vanishes, and the face's value is the cancelled limit: with the face at s_d = 0 the
//!    numerator and weight are t·g(t) with g(0) ∝ the coefficients of the next layer, so
//!    S(u, v) = Σ_A c_A(u, v) C_A / Σ_A c_A(u, v) with c_A = w_A Σ_{a,b} M[A, (1, a, b)]
//!    B_a(u) B_b(v) (layer 2 for the face at s_d = 1). The c_A do not depend on the control
//!    points, are ≥ 0 (knot-insertion rows are), and only the functions with a non-zero
//!    layer-1 row enter: the boundary copies of the pillow layer.
//! 2. **Samples.** `samples`² points per boundary face of every Bézier element, at the cell
//!    centres of a uniform grid (never on the face's edges, where a second zero face could
//!    make Σ c_A vanish).
//! 3. **Iteration** (LSPIA, Lin–Zhang 2011 / Deng–Lin 2014, with foot points as targets):
//!    S_k from the current points, Q_k = nearest point of the mesh to S_k, then every fitted
//!    control point moves by the c-weighted mean of its samples' residuals,
//!    ΔC_A = Σ_k c_Ak (Q_k − S_k) / Σ_k c_Ak. With normalised non-negative c this is a
//!    gradient step on Σ_k |Q_k − S_k|² with step ≤ 1/λ_max, so it converges for fixed
//!    targets; the foot points are re-found every iteration (the residual is then normal to
//!    the mesh, so the points do not slide). The iterate with the smallest largest residual
//!    is kept.
//!
//! Control points flagged `fixed` (the interior ones, which the untangler and the LP move)
//! never move here; if one enters a sample its contribution is held.
//! Cost per iteration: O(samples · (functions per sample + nearest-triangle query)), parallel
//! over samples and over fitted points; every sum runs in a fixed order (bitwise identical
//! for any thread count).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::element::ZERO_FACE_TOLERANCE;
use super::fidelity::{bounds_of, TriangleGrid};
use super::optimize::{moved_points, SplineCell};
use crate::math::bernstein;
use crate::par;

/// Parameters (config section `spline`, keys `fit_*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryFit {
    /// Iterations; 0 disables the fitting.
    pub iterations: u32,
    /// Samples per side of every boundary face.
    pub samples: usize,
    /// Stop once the largest sample-to-mesh distance is at most this × the diagonal.
    pub tolerance: f64,
    /// Weight of a mesh vertex's pull on its nearest sample, relative to one sample's pull
    /// towards its foot point (0 = one-sided fit).
    pub vertex_weight: f64,
}

/// What the fitting did (report section `bezier.fit_boundary`). Distances are from the
/// boundary samples to the mesh, relative to the bounding-box diagonal.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BoundaryFitReport {
    /// Iterations run (updates applied).
    pub iterations: u32,
    /// The iteration whose points were kept (0 = the start).
    pub kept: u32,
    /// Boundary samples.
    pub samples: u64,
    /// Control points that moved.
    pub fitted_points: u64,
    /// Largest sample-to-mesh distance before.
    pub max_before: f64,
    /// Mean before.
    pub mean_before: f64,
    /// Largest after (at the kept iterate).
    pub max_after: f64,
    /// Mean after.
    pub mean_after: f64,
    /// Largest displacement of a control point, relative to the diagonal.
    pub max_displacement: f64,
    /// Retreats after the control-point optimisation: rounds that put the fitted points of
    /// the elements still negative at a sample, or below the optimisation's target and not
    /// certified positive, back towards where they started (half of the fit, then all of
    /// it) and optimised again (`extract_bezier`; [`MAX_RETREATS`] at most).
    pub retreats: u32,
    /// Retreat steps of fitted points: a point goes half of its fit back at its first
    /// retreat and the rest at its second, each a step (`fitted_points` counts the points
    /// still away from the T-mesh).
    pub reverted_points: u64,
}

/// At most this many retreats (see [`BoundaryFitReport::retreats`]).
pub const MAX_RETREATS: u32 = 4;

/// The boundary samples as sparse rows: sample k's normalised coefficients
/// `coeffs[offsets[k]..offsets[k+1]]` of functions `functions[..]` (each row sums to 1).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BoundaryRows {
    /// Row starts (samples + 1 entries).
    pub offsets: Vec<usize>,
    /// Function of each entry.
    pub functions: Vec<u32>,
    /// Normalised coefficient of each entry.
    pub coeffs: Vec<f64>,
}

impl BoundaryRows {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The surface point of sample `k`.
    pub fn point(&self, k: usize, control: &[DVec3]) -> DVec3 {
        let (a, b) = (self.offsets[k], self.offsets[k + 1]);
        self.functions[a..b]
            .iter()
            .zip(&self.coeffs[a..b])
            .map(|(&f, &c)| c * control[f as usize])
            .fold(DVec3::ZERO, |s, p| s + p)
    }
}

/// Lattice index of the tricubic coefficient with index `l` in direction `dir` and `a`, `b`
/// in the two others (ξ fastest).
fn lattice(dir: usize, l: usize, a: usize, b: usize) -> usize {
    let (u, v) = ((dir + 1) % 3, (dir + 2) % 3);
    let mut ijk = [0usize; 3];
    ijk[dir] = l;
    ijk[u] = a;
    ijk[v] = b;
    ijk[0] + 4 * ijk[1] + 16 * ijk[2]
}

/// The boundary samples of `cells` (docs above, item 1–2): `n × n` per boundary face.
pub fn boundary_rows(cells: &[SplineCell<'_>], weights: &[f64], n: usize) -> BoundaryRows {
    let n = n.max(1);
    let per_cell = par::map(cells, |cell| -> Vec<Vec<(u32, f64)>> {
        let rows = cell.functions.len();
        let mut wb = [0.0f64; 64];
        for (a, row) in cell.operator.chunks_exact(64).enumerate().take(rows) {
            let w = weights[cell.functions[a] as usize];
            for (j, &m) in row.iter().enumerate() {
                wb[j] += w * m;
            }
        }
        let scale = wb.iter().fold(0.0f64, |m, w| m.max(w.abs()));
        if scale <= 0.0 {
            return Vec::new();
        }
        let mut out = Vec::new();
        for dir in 0..3 {
            for side in 0..2 {
                let l_face = 3 * side;
                let face = (0..4)
                    .flat_map(|a| (0..4).map(move |b| (a, b)))
                    .map(|(a, b)| wb[lattice(dir, l_face, a, b)].abs())
                    .fold(0.0f64, f64::max);
                if face > ZERO_FACE_TOLERANCE * scale {
                    continue;
                }
                let layer = if side == 0 { 1 } else { 2 };
                for j in 0..n {
                    for i in 0..n {
                        let (mut bu, mut bv) = ([0.0; 4], [0.0; 4]);
                        bernstein::basis(3, (i as f64 + 0.5) / n as f64, &mut bu);
                        bernstein::basis(3, (j as f64 + 0.5) / n as f64, &mut bv);
                        let mut entries: Vec<(u32, f64)> = Vec::new();
                        for (a, row) in cell.operator.chunks_exact(64).enumerate().take(rows) {
                            let f = cell.functions[a];
                            let mut c = 0.0;
                            for (pa, &ba) in bu.iter().enumerate() {
                                for (pb, &bb) in bv.iter().enumerate() {
                                    c += row[lattice(dir, layer, pa, pb)] * ba * bb;
                                }
                            }
                            let c = weights[f as usize] * c;
                            if c > 0.0 {
                                entries.push((f, c));
                            }
                        }
                        let sum: f64 = entries.iter().map(|e| e.1).sum();
                        if sum > 0.0 && sum.is_finite() {
                            for e in &mut entries {
                                e.1 /= sum;
                            }
                            out.push(entries);
                        }
                    }
                }
            }
        }
        out
    });
    let mut rows = BoundaryRows {
        offsets: vec![0],
        ..BoundaryRows::default()
    };
    for sample in per_cell.into_iter().flatten() {
        for (f, c) in sample {
            rows.functions.push(f);
            rows.coeffs.push(c);
        }
        rows.offsets.push(rows.functions.len());
    }
    rows
}

/// Largest and mean of `d` (fixed-chunk mean: independent of the thread count).
fn max_mean(d: &[f64]) -> (f64, f64) {
    if d.is_empty() {
        return (0.0, 0.0);
    }
    let max = d.iter().copied().fold(0.0, f64::max);
    (max, par::chunked_sum(d.len(), |i| d[i]) / d.len() as f64)
}

/// The surface to fit: a triangle mesh and the length distances are reported relative to
/// (its bounding-box diagonal).
#[derive(Debug, Clone, Copy)]
pub struct TargetMesh<'a> {
    /// Vertex positions.
    pub positions: &'a [DVec3],
    /// Triangles (indices into `positions`).
    pub triangles: &'a [[u32; 3]],
    /// Reference length (> 0).
    pub diagonal: f64,
}

impl<'a> TargetMesh<'a> {
    /// The input mesh as a target, distances relative to its bounding-box diagonal.
    pub fn of(mesh: &'a crate::mesh::InputMesh) -> Self {
        TargetMesh {
            positions: &mesh.positions,
            triangles: &mesh.triangles,
            diagonal: mesh.diagonal(),
        }
    }
}

/// Fits the boundary control points of `cells` to `target` (module docs). `fixed[f]` control
/// points never move.
pub fn fit_boundary(
    cells: &[SplineCell<'_>],
    weights: &[f64],
    control: &mut [DVec3],
    fixed: &[bool],
    target: &TargetMesh<'_>,
    cfg: &BoundaryFit,
) -> BoundaryFitReport {
    let TargetMesh {
        positions,
        triangles,
        diagonal,
    } = *target;
    let mut report = BoundaryFitReport::default();
    if cfg.iterations == 0 || triangles.is_empty() || diagonal.is_nan() || diagonal <= 0.0 {
        return report;
    }
    let rows = boundary_rows(cells, weights, cfg.samples);
    report.samples = rows.len() as u64;
    if rows.is_empty() {
        return report;
    }
    // The transpose: per fitted function, its (sample, coefficient) entries in sample order.
    let n = control.len();
    let mut count = vec![0usize; n + 1];
    for &f in &rows.functions {
        count[f as usize + 1] += 1;
    }
    for i in 0..n {
        count[i + 1] += count[i];
    }
    let mut fill = count.clone();
    let mut by_function = vec![(0u32, 0.0f64); rows.functions.len()];
    for k in 0..rows.len() {
        for e in rows.offsets[k]..rows.offsets[k + 1] {
            let f = rows.functions[e] as usize;
            by_function[fill[f]] = (k as u32, rows.coeffs[e]);
            fill[f] += 1;
        }
    }
    let fitted: Vec<u32> = (0..n)
        .filter(|&f| count[f + 1] > count[f] && !fixed.get(f).copied().unwrap_or(true))
        .map(|f| f as u32)
        .collect();
    let start: Vec<DVec3> = control.to_vec();
    let [lo, hi] = bounds_of(positions);
    let pad = DVec3::splat(0.1 * (hi - lo).max_element());
    let grid = TriangleGrid::new(positions, triangles, [lo - pad, hi + pad]);
    let points_of: Vec<[u32; 3]> = (0..rows.len() as u32).map(|k| [k; 3]).collect();
    let mut best: Option<(f64, f64, u32, Vec<DVec3>)> = None;
    for it in 0..=cfg.iterations {
        let surface = par::map_range(rows.len(), |k| rows.point(k, control));
        let mut foot = par::map(&surface, |&s| {
            let (d, q) = grid.nearest(s);
            (d, q - s, 1.0)
        });
        // The other side: every mesh vertex pulls its nearest sample (degenerate triangles
        // [k, k, k] make the triangle grid a point grid), so features the samples' foot
        // points never reach (tips, sharp edges) are fitted too.
        if cfg.vertex_weight > 0.0 {
            let [slo, shi] = bounds_of(&surface);
            let pad = DVec3::splat(0.1 * (shi - slo).max_element());
            let sample_grid = TriangleGrid::new(&surface, &points_of, [slo - pad, shi + pad]);
            let nearest = par::map(positions, |&v| sample_grid.nearest_triangle(v));
            for (&v, &(_, _, k)) in positions.iter().zip(&nearest) {
                if let Some(f) = foot.get_mut(k as usize) {
                    f.1 += cfg.vertex_weight * (v - surface[k as usize]);
                    f.2 += cfg.vertex_weight;
                }
            }
        }
        let d: Vec<f64> = foot.iter().map(|f| f.0).collect();
        let (max, mean) = max_mean(&d);
        if it == 0 {
            report.max_before = max / diagonal;
            report.mean_before = mean / diagonal;
        }
        if best.as_ref().is_none_or(|b| max < b.0) {
            let points = fitted.iter().map(|&f| control[f as usize]).collect();
            best = Some((max, mean, it, points));
        }
        if it == cfg.iterations || max <= cfg.tolerance * diagonal {
            break;
        }
        let deltas = par::map(&fitted, |&f| {
            let f = f as usize;
            let (mut num, mut den) = (DVec3::ZERO, 0.0);
            for &(k, c) in &by_function[count[f]..count[f + 1]] {
                let (_, r, n) = foot[k as usize];
                num += c * r;
                den += c * n;
            }
            if den > 0.0 {
                num / den
            } else {
                DVec3::ZERO
            }
        });
        for (&f, delta) in fitted.iter().zip(deltas) {
            control[f as usize] += delta;
        }
        report.iterations = it + 1;
    }
    if let Some((max, mean, kept, points)) = best {
        for (&f, p) in fitted.iter().zip(points) {
            control[f as usize] = p;
        }
        report.max_after = max / diagonal;
        report.mean_after = mean / diagonal;
        report.kept = kept;
    }
    let (moved, largest) = moved_points(control, &start, |_| true);
    report.fitted_points = moved;
    report.max_displacement = largest / diagonal;
    report
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bezier::optimize::tests::lattice as lattice_element;

    #[test]
    fn lattice_index_is_xi_fastest() {
        assert_eq!(lattice(0, 1, 2, 3), 1 + 4 * 2 + 16 * 3);
        assert_eq!(lattice(1, 1, 2, 3), 3 + 4 + 16 * 2);
        assert_eq!(lattice(2, 1, 2, 3), 2 + 4 * 3 + 16);
    }

    /// The identity-operator element with the rows of the ζ = 0 layer zeroed: the face ζ = 0
    /// has zero weight, and its cancelled surface is the bicubic patch of the ζ = 1/3 layer.
    fn element_with_a_boundary_face() -> (Vec<u32>, Vec<f64>, Vec<DVec3>) {
        let (functions, mut operator, control) = lattice_element();
        for n in 0..16 {
            operator[64 * n..64 * n + 64].fill(0.0);
        }
        (functions, operator, control)
    }

    /// The plane z = 0.5 as two triangles covering the element's face.
    fn plane() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let p = [(-1.0, -1.0), (2.0, -1.0), (2.0, 2.0), (-1.0, 2.0)]
            .map(|(x, y)| DVec3::new(x, y, 0.5))
            .to_vec();
        (p, vec![[0, 1, 2], [0, 2, 3]])
    }

    fn settings() -> BoundaryFit {
        BoundaryFit {
            iterations: 20,
            samples: 4,
            tolerance: 1e-12,
            vertex_weight: 0.0,
        }
    }

    /// Fits `control` (points of [`element_with_a_boundary_face`]) to `mesh`.
    fn fit(
        control: &mut [DVec3],
        fixed: &[bool],
        mesh: &(Vec<DVec3>, Vec<[u32; 3]>),
        cfg: &BoundaryFit,
    ) -> BoundaryFitReport {
        let (functions, operator, _) = element_with_a_boundary_face();
        let cell = SplineCell {
            functions: &functions,
            operator: &operator,
        };
        let target = TargetMesh {
            positions: &mesh.0,
            triangles: &mesh.1,
            diagonal: 1.0,
        };
        fit_boundary(&[cell], &[1.0; 64], control, fixed, &target, cfg)
    }

    #[test]
    fn a_flat_boundary_is_fitted_onto_a_parallel_plane() {
        let (functions, operator, mut control) = element_with_a_boundary_face();
        let start = control.clone();
        let cell = SplineCell {
            functions: &functions,
            operator: &operator,
        };
        let rows = boundary_rows(&[cell], &[1.0; 64], 4);
        assert_eq!(rows.len(), 16, "one boundary face, 4 × 4 samples");
        assert!(rows.functions.iter().all(|&f| (16..32).contains(&f)));
        let r = fit(&mut control, &[false; 64], &plane(), &settings());
        // The residual is (0, 0, 1/6) at every sample: one step moves the layer onto the
        // plane, and the tolerance stops the iteration.
        assert!((r.max_before - 1.0 / 6.0).abs() < 1e-12, "{r:?}");
        assert!(
            r.max_after < 1e-12 && r.iterations == 1 && r.kept == 1,
            "{r:?}"
        );
        assert_eq!(r.fitted_points, 16);
        for (n, (p, q)) in control.iter().zip(&start).enumerate() {
            if (16..32).contains(&n) {
                assert!(
                    (p.z - 0.5).abs() < 1e-12 && (p.truncate() - q.truncate()).length() < 1e-12
                );
            } else {
                assert_eq!(p, q, "point {n} is not on the boundary surface");
            }
        }
    }

    #[test]
    fn fixed_points_and_zero_iterations_leave_the_control_points_alone() {
        let (_, _, mut control) = element_with_a_boundary_face();
        let start = control.clone();
        let off = BoundaryFit {
            iterations: 0,
            ..settings()
        };
        let r = fit(&mut control, &[false; 64], &plane(), &off);
        assert_eq!((r, &control), (BoundaryFitReport::default(), &start));
        let r = fit(&mut control, &[true; 64], &plane(), &settings());
        assert_eq!((r.fitted_points, &control), (0, &start));
        assert!((r.max_after - r.max_before).abs() < 1e-15, "{r:?}");
    }

    #[test]
    fn mesh_vertices_pull_the_surface_towards_a_feature_it_misses() {
        // A pyramid over the face, apex (½, ½, 0.9): the least-squares fit to foot points
        // rounds the apex off; the apex vertex pulls the surface up towards it.
        let (functions, operator, control) = element_with_a_boundary_face();
        let cell = SplineCell {
            functions: &functions,
            operator: &operator,
        };
        let pyramid = (
            vec![
                DVec3::new(0.0, 0.0, 0.5),
                DVec3::new(1.0, 0.0, 0.5),
                DVec3::new(1.0, 1.0, 0.5),
                DVec3::new(0.0, 1.0, 0.5),
                DVec3::new(0.5, 0.5, 0.9),
            ],
            vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]],
        );
        let top = |c: &[DVec3]| {
            let rows = boundary_rows(&[cell], &[1.0; 64], 8);
            (0..rows.len())
                .map(|k| rows.point(k, c).z)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let cfg = |vertex_weight| BoundaryFit {
            iterations: 50,
            samples: 4,
            tolerance: 0.0,
            vertex_weight,
        };
        let (mut one_sided, mut two_sided) = (control.clone(), control.clone());
        fit(&mut one_sided, &[false; 64], &pyramid, &cfg(0.0));
        fit(&mut two_sided, &[false; 64], &pyramid, &cfg(4.0));
        let (one, two) = (top(&one_sided), top(&two_sided));
        eprintln!("apex: one-sided {one}, two-sided {two}");
        assert!(
            one > 0.5 && two > one + 1e-3 && two < 0.9 + 1e-9,
            "{one} {two}"
        );
    }
}
