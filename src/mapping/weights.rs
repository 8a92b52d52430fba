//! Edge weights of the linear system of Eq. (1): cotangent (harmonic, Eq. 2) and mean-value
//! (Floater 2003).

use glam::DVec3;

/// Cotangent of the angle at `apex` in the triangle (apex, b, c).
pub fn cot_at(apex: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (u, v) = (b - apex, c - apex);
    u.dot(v) / u.cross(v).length()
}

/// tan(θ/2) of the angle θ at `apex` in the triangle (apex, b, c), computed stably as
/// |u×v| / (|u||v| + u·v).
pub fn half_tan_at(apex: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (u, v) = (b - apex, c - apex);
    u.cross(v).length() / (u.length() * v.length() + u.dot(v))
}

/// The three cotangent contributions of one triangle `p`: entry `k` is cot of the angle at
/// corner `k`, the weight it adds to the opposite edge (corners k+1, k+2).
pub fn triangle_cots(p: [DVec3; 3]) -> [f64; 3] {
    [
        cot_at(p[0], p[1], p[2]),
        cot_at(p[1], p[2], p[0]),
        cot_at(p[2], p[0], p[1]),
    ]
}

/// Mean-value contributions of one triangle: entry `[k][0]` is the weight of the directed edge
/// k → k+1 and `[k][1]` of k → k+2 (tan of half the angle at k over the edge length).
pub fn triangle_mean_value(p: [DVec3; 3]) -> [[f64; 2]; 3] {
    let mut out = [[0.0; 2]; 3];
    for k in 0..3 {
        let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
        let t = half_tan_at(a, b, c);
        out[k] = [t / (b - a).length(), t / (c - a).length()];
    }
    out
}

/// Cotangent Laplacian of a triangle mesh as triplets `(i, j, value)` with
/// `L_ij = -w_ij`, `L_ii = Σ_j w_ij`, `w_ij = cot α_ij + cot β_ij` (Eq. 2). Constants are in
/// its null space.
pub fn cot_laplacian(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<(u32, u32, f64)> {
    let mut out = Vec::with_capacity(triangles.len() * 12);
    for tri in triangles {
        let cots = triangle_cots(tri.map(|v| positions[v as usize]));
        for k in 0..3 {
            let (i, j) = (tri[(k + 1) % 3], tri[(k + 2) % 3]);
            let w = cots[k];
            out.push((i, i, w));
            out.push((j, j, w));
            out.push((i, j, -w));
            out.push((j, i, -w));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cot_weights_of_known_triangles() {
        // Right isosceles triangle: angles 90°, 45°, 45°.
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let c = triangle_cots(p);
        assert!(c[0].abs() < 1e-16);
        assert!((c[1] - 1.0).abs() < 1e-15 && (c[2] - 1.0).abs() < 1e-15);
        // Equilateral: cot 60° = 1/√3 everywhere.
        let q = [
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 3f64.sqrt() / 2.0, 0.0),
        ];
        for x in triangle_cots(q) {
            assert!((x - 1.0 / 3f64.sqrt()).abs() < 1e-15);
        }
        // Obtuse angle (120°): negative cotangent −1/√3.
        let r = [
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(-0.5, 3f64.sqrt() / 2.0, 0.0),
        ];
        assert!((triangle_cots(r)[0] + 1.0 / 3f64.sqrt()).abs() < 1e-15);
        // tan(45°) = 1 at the right angle, tan(22.5°) = √2 − 1 at the others.
        assert!((half_tan_at(p[0], p[1], p[2]) - 1.0).abs() < 1e-15);
        assert!((half_tan_at(p[1], p[2], p[0]) - (2f64.sqrt() - 1.0)).abs() < 1e-15);
    }

    #[test]
    fn constants_are_in_the_null_space() {
        let mesh = crate::mesh::fixtures::icosphere(2);
        let trip = cot_laplacian(&mesh.positions, &mesh.triangles);
        let mut row = vec![0.0f64; mesh.n_vertices()];
        let mut scale = vec![0.0f64; mesh.n_vertices()];
        for &(i, _, v) in &trip {
            row[i as usize] += v * 3.7;
            scale[i as usize] += v.abs();
        }
        for (r, s) in row.iter().zip(&scale) {
            assert!(r.abs() <= 1e-13 * s, "{r} vs {s}");
        }
        // And the Laplacian of a linear function vanishes at interior vertices of a plane.
        let n = 5;
        let mut pos = Vec::new();
        for j in 0..n {
            for i in 0..n {
                pos.push(DVec3::new(i as f64 + 0.1 * (j as f64), j as f64, 0.0));
            }
        }
        let mut tris = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let v = (j * n + i) as u32;
                tris.push([v, v + 1, v + n as u32 + 1]);
                tris.push([v, v + n as u32 + 1, v + n as u32]);
            }
        }
        let trip = cot_laplacian(&pos, &tris);
        let mut lx = vec![0.0f64; pos.len()];
        for &(i, j, v) in &trip {
            lx[i as usize] += v * (2.0 * pos[j as usize].x - pos[j as usize].y);
        }
        let centre = (2 * n + 2) as usize;
        assert!(lx[centre].abs() < 1e-12, "{}", lx[centre]);
    }
}
