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
//!    the mesh, so the points do not slide).
//! 4. **The mesh's side, and the largest distances.** Foot points alone never reach features
//!    the samples miss (tips, sharp edges), so every mesh vertex also pulls the sampled
//!    surface (each face's samples triangulated) at its foot point on it: its residual along
//!    the vertex normal, shared among the triangle's samples by barycentric coordinates, with
//!    weight `vertex_weight`. Least squares rounds tips off by more than the ε the T-mesh
//!    keeps (egea_4500's nose: 5.2e-3 × diagonal against ε = 5e-3), so the pull of every
//!    sample or vertex farther than [`REWEIGHT_FROM`] × `target` is multiplied by its
//!    distance over that level, each iteration it stays there (at most ×2 per iteration and
//!    [`MAX_REWEIGHT`] in all): a monotone iteratively reweighted least squares that trades
//!    mean fit for the largest distance (Lawson's idea for minimax fits). The iterate with
//!    the smallest two-sided largest distance is kept.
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
    /// Weight of a mesh vertex's pull on the sampled surface at its foot point, relative to
    /// one sample's pull towards its foot point (0 = one-sided fit).
    pub vertex_weight: f64,
    /// The distance (× the diagonal) every sample and mesh vertex should end within: the
    /// pull of a sample or vertex farther than [`REWEIGHT_FROM`] × this grows (module docs,
    /// item 4); 0 = plain least squares. `extract_bezier` sets it to ε (`refine.eps`).
    pub target: f64,
}

/// A sample or mesh vertex farther than this × [`BoundaryFit::target`] from the other
/// surface has its pull multiplied by its distance over this × the target (at most ×2 per
/// iteration, [`MAX_REWEIGHT`] in all).
pub const REWEIGHT_FROM: f64 = 0.75;

/// The largest multiplier of a pull (see [`REWEIGHT_FROM`]).
pub const MAX_REWEIGHT: f64 = 64.0;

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
    /// Largest distance from a mesh vertex to the sampled surface (the samples of every
    /// boundary face triangulated) before.
    #[serde(default)]
    pub mesh_max_before: f64,
    /// Mean before.
    pub mean_before: f64,
    /// Largest after (at the kept iterate).
    pub max_after: f64,
    /// Mean after.
    pub mean_after: f64,
    /// Largest mesh-vertex-to-samples distance after (at the kept iterate).
    #[serde(default)]
    pub mesh_max_after: f64,
    /// Samples and mesh vertices whose pull grew (module docs, item 4).
    #[serde(default)]
    pub reweighted: u64,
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
    /// The samples of every boundary face triangulated (two triangles per grid cell whose
    /// corners are all samples; indices into the samples), for the mesh → spline side.
    pub triangles: Vec<[u32; 3]>,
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
    type Entries = Vec<(u32, f64)>;
    let per_cell = par::map(cells, |cell| -> Vec<Vec<Option<Entries>>> {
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
                let mut grid = Vec::with_capacity(n * n);
                for j in 0..n {
                    for i in 0..n {
                        let (mut bu, mut bv) = ([0.0; 4], [0.0; 4]);
                        bernstein::basis(3, (i as f64 + 0.5) / n as f64, &mut bu);
                        bernstein::basis(3, (j as f64 + 0.5) / n as f64, &mut bv);
                        let mut entries: Entries = Vec::new();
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
                            grid.push(Some(entries));
                        } else {
                            grid.push(None);
                        }
                    }
                }
                out.push(grid);
            }
        }
        out
    });
    let mut rows = BoundaryRows {
        offsets: vec![0],
        ..BoundaryRows::default()
    };
    for grid in per_cell.into_iter().flatten() {
        let mut index = vec![None; grid.len()];
        for (slot, sample) in grid.into_iter().enumerate() {
            let Some(sample) = sample else { continue };
            index[slot] = Some(rows.len() as u32);
            for (f, c) in sample {
                rows.functions.push(f);
                rows.coeffs.push(c);
            }
            rows.offsets.push(rows.functions.len());
        }
        let at = |i: usize, j: usize| index[i + n * j];
        for j in 0..n.saturating_sub(1) {
            for i in 0..n - 1 {
                for tri in [
                    [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                    [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
                ] {
                    if let [Some(a), Some(b), Some(c)] = tri {
                        rows.triangles.push([a, b, c]);
                    }
                }
            }
        }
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

/// Unit area-weighted vertex normals of a triangle mesh (orientation irrelevant here: only
/// the projection n nᵀ is used); `None` where the normals cancel or vanish.
fn vertex_normals(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<Option<DVec3>> {
    let mut sum = vec![DVec3::ZERO; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|v| positions[v as usize]);
        let n = (b - a).cross(c - a);
        for &v in t {
            sum[v as usize] += n;
        }
    }
    sum.into_iter()
        .map(|n| {
            let l = n.length();
            (l > 0.0 && l.is_finite()).then(|| n / l)
        })
        .collect()
}

/// Barycentric coordinates of `q` (a point of the triangle `t`, or near it) in `t`, clamped
/// to ≥ 0 and normalised; a degenerate triangle gives its first corner.
fn barycentric(q: DVec3, t: [DVec3; 3]) -> [f64; 3] {
    let (e0, e1, e2) = (t[1] - t[0], t[2] - t[0], q - t[0]);
    let (d00, d01, d11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
    let (d20, d21) = (e2.dot(e0), e2.dot(e1));
    let den = d00 * d11 - d01 * d01;
    if !den.is_finite() || den <= 1e-12 * d00 * d11 {
        return [1.0, 0.0, 0.0];
    }
    let v = ((d11 * d20 - d01 * d21) / den).max(0.0);
    let w = ((d00 * d21 - d01 * d20) / den).max(0.0);
    let u = (1.0 - v - w).max(0.0);
    let sum = u + v + w;
    if sum > 0.0 {
        [u / sum, v / sum, w / sum]
    } else {
        [1.0, 0.0, 0.0]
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
    // The sampled surface for the mesh → spline side: the faces' triangulated samples, and
    // samples in no triangle as points (degenerate triangles [k, k, k]).
    let mut surface_triangles = rows.triangles.clone();
    let mut covered = vec![false; rows.len()];
    for t in &rows.triangles {
        for &k in t {
            covered[k as usize] = true;
        }
    }
    surface_triangles.extend(
        (0..rows.len() as u32)
            .filter(|&k| !covered[k as usize])
            .map(|k| [k; 3]),
    );
    let normals = vertex_normals(positions, triangles);
    let threshold = REWEIGHT_FROM * cfg.target * diagonal;
    // A pull grows while its distance exceeds the threshold (measured against a fixed level
    // rather than half the current two-sided maximum, Lawson-style: egea_4500 Hausdorff
    // 3.9e-3 against 4.3e-3).
    // Multipliers never shrink, so a pull has grown exactly when its multiplier is above 1.
    let grow = |multiplier: &mut f64, d: f64| {
        if threshold > 0.0 && d > threshold && *multiplier < MAX_REWEIGHT {
            *multiplier = (*multiplier * (d / threshold).min(2.0)).min(MAX_REWEIGHT);
        }
    };
    let mut sample_pull = vec![1.0f64; rows.len()];
    let mut vertex_pull = vec![1.0f64; positions.len()];
    // (sample max, sample mean, mesh max, iteration, fitted points) of the kept iterate.
    let mut best: Option<(f64, f64, f64, u32, Vec<DVec3>)> = None;
    for it in 0..=cfg.iterations {
        let surface = par::map_range(rows.len(), |k| rows.point(k, control));
        let foot = par::map(&surface, |&s| grid.nearest(s));
        let d: Vec<f64> = foot.iter().map(|f| f.0).collect();
        let (max, mean) = max_mean(&d);
        // The other side: every mesh vertex's foot point on the sampled surface, and its
        // residual along the vertex normal (a foot point on the edge of a face's sample
        // grid — the grids leave strips between faces — is off only tangentially there).
        let mut vertex_feet: Vec<(usize, DVec3, [u32; 3], [f64; 3])> = Vec::new();
        let mut mesh_max = 0.0f64;
        if cfg.vertex_weight > 0.0 {
            let [slo, shi] = bounds_of(&surface);
            let [slo, shi] = [slo.min(lo), shi.max(hi)];
            let pad = DVec3::splat(0.1 * (shi - slo).max_element());
            let sample_grid =
                TriangleGrid::new(&surface, &surface_triangles, [slo - pad, shi + pad]);
            let nearest = par::map(positions, |&v| sample_grid.nearest_triangle(v));
            for (vi, (&v, &(_, q, t))) in positions.iter().zip(&nearest).enumerate() {
                let Some(&tri) = surface_triangles.get(t as usize) else {
                    continue;
                };
                let r = match normals[vi] {
                    Some(nv) => nv.dot(v - q) * nv,
                    None => v - q,
                };
                mesh_max = mesh_max.max(r.length());
                let bary = barycentric(q, tri.map(|k| surface[k as usize]));
                vertex_feet.push((vi, r, tri, bary));
            }
        }
        // Each sample's pull: its residual towards its foot point and its weight.
        let mut pull: Vec<(DVec3, f64)> = Vec::with_capacity(rows.len());
        for (k, (&(dk, q), &s)) in foot.iter().zip(&surface).enumerate() {
            grow(&mut sample_pull[k], dk);
            pull.push((sample_pull[k] * (q - s), sample_pull[k]));
        }
        // Every mesh vertex pulls the sampled surface at its foot point, shared among the
        // triangle's samples by the barycentric coordinates, so features the samples' foot
        // points never reach (tips, sharp edges) are fitted too.
        for &(vi, r, tri, bary) in &vertex_feet {
            grow(&mut vertex_pull[vi], r.length());
            let w = cfg.vertex_weight * vertex_pull[vi];
            for (&k, &b) in tri.iter().zip(&bary) {
                if b > 0.0 {
                    let p = &mut pull[k as usize];
                    p.0 += (w * b) * r;
                    p.1 += w * b;
                }
            }
        }
        if it == 0 {
            report.max_before = max / diagonal;
            report.mean_before = mean / diagonal;
            report.mesh_max_before = mesh_max / diagonal;
        }
        let both = max.max(mesh_max);
        if best.as_ref().is_none_or(|b| both < b.0.max(b.2)) {
            let points = fitted.iter().map(|&f| control[f as usize]).collect();
            best = Some((max, mean, mesh_max, it, points));
        }
        if it == cfg.iterations || both <= cfg.tolerance * diagonal {
            break;
        }
        let deltas = par::map(&fitted, |&f| {
            let f = f as usize;
            let (mut num, mut den) = (DVec3::ZERO, 0.0);
            for &(k, c) in &by_function[count[f]..count[f + 1]] {
                let (r, n) = pull[k as usize];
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
    if let Some((max, mean, mesh_max, kept, points)) = best {
        for (&f, p) in fitted.iter().zip(points) {
            control[f as usize] = p;
        }
        report.max_after = max / diagonal;
        report.mean_after = mean / diagonal;
        report.mesh_max_after = mesh_max / diagonal;
        report.kept = kept;
    }
    report.reweighted = sample_pull
        .iter()
        .chain(&vertex_pull)
        .filter(|&&m| m > 1.0)
        .count() as u64;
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
            target: 0.0,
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
        assert_eq!(
            rows.triangles.len(),
            18,
            "two triangles per cell of the 4 × 4 grid"
        );
        assert!(rows.triangles.iter().flatten().all(|&k| k < 16));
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

    /// A pyramid over the element's face (z = 0.5) with its apex at (½, ½, `apex`).
    fn pyramid(apex: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let mut p = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
            .map(|(x, y)| DVec3::new(x, y, 0.5))
            .to_vec();
        p.push(DVec3::new(0.5, 0.5, apex));
        (p, vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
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
        let pyramid = pyramid(0.9);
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
            target: 0.0,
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

    #[test]
    fn barycentric_coordinates_reproduce_the_point() {
        let t = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 1.0),
            DVec3::new(0.0, 3.0, 0.0),
        ];
        let b = barycentric(0.2 * t[0] + 0.5 * t[1] + 0.3 * t[2], t);
        for (x, y) in b.iter().zip([0.2, 0.5, 0.3]) {
            assert!((x - y).abs() < 1e-14, "{b:?}");
        }
        // Outside: clamped to the triangle, normalised.
        let b = barycentric(DVec3::new(-1.0, -1.0, 0.0), t);
        assert!(b.iter().all(|&x| x >= 0.0) && (b.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert_eq!(barycentric(DVec3::ONE, [DVec3::ZERO; 3]), [1.0, 0.0, 0.0]);
    }

    #[test]
    fn growing_pulls_bring_a_tip_within_the_target_that_least_squares_rounds_off() {
        // A spike over the face, apex (½, ½, 0.8): least squares rounds it off (mesh →
        // spline 0.033, spline → mesh 0.026); with the target at that distance, the pulls
        // beyond ¾ of it grow and both sides end near ¾ of it.
        let spike = pyramid(0.8);
        let cfg = |target| BoundaryFit {
            iterations: 60,
            samples: 4,
            tolerance: 0.0,
            vertex_weight: 4.0,
            target,
        };
        let (_, _, control) = element_with_a_boundary_face();
        let (mut plain, mut minimax) = (control.clone(), control.clone());
        let a = fit(&mut plain, &[false; 64], &spike, &cfg(0.0));
        let target = a.mesh_max_after;
        let b = fit(&mut minimax, &[false; 64], &spike, &cfg(target));
        eprintln!("plain {a:?}\nminimax {b:?}");
        assert_eq!(a.reweighted, 0, "{a:?}");
        assert!(b.reweighted > 0, "{b:?}");
        assert!(a.mesh_max_after > 0.03, "{a:?}");
        let both = |r: &BoundaryFitReport| r.mesh_max_after.max(r.max_after);
        assert!(both(&b) < 0.85 * both(&a), "{a:?} {b:?}");
    }
}
