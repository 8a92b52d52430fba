//! Selection and validation of the 8 corner vertices V0..V7 (for cube corners C0..C7).
//!
//! **Automatic rule.** Take the principal axes e1, e2, e3 of the vertex cloud (eigenvectors of
//! its covariance, largest variance first, e1 and e2 oriented so that the farthest vertex along
//! each is on its positive side, e3 = e1 × e2 so the frame is right-handed) and the bounding
//! box of the vertices in that frame. Cube corner Ci at (x, y, z) ∈ {0,1}³ gets the box corner
//! on the sides (2x−1, 2y−1, 2z−1) and the vertex nearest to it (Euclidean). Compared with
//! "farthest along the diagonal", this keeps protrusions across a long shape (a sword's
//! guard) from pulling all 8 corners to one place: on an elongated shape the 4 corners of
//! each end go to that end, so the 4 side patches are strips along the shape and no patch is
//! a long tube (which a harmonic map would compress exponentially). Repeats go to the next
//! nearest vertex not yet taken, in corner order. A right-handed frame makes the corners'
//! cyclic order match the outward orientation of the mesh.

use glam::{DMat3, DVec3};

use super::MappingError;
use crate::math::cube::CORNERS;

/// Checks a user's corner override against a mesh of `n_vertices` vertices.
pub fn validate_override(corners: &[u32; 8], n_vertices: usize) -> Result<(), MappingError> {
    for (corner, &vertex) in corners.iter().enumerate() {
        if vertex as usize >= n_vertices {
            return Err(MappingError::CornerOutOfRange {
                corner,
                vertex,
                n_vertices,
            });
        }
    }
    for second in 0..8 {
        for first in 0..second {
            if corners[first] == corners[second] {
                return Err(MappingError::RepeatedCorner {
                    vertex: corners[first],
                    first,
                    second,
                });
            }
        }
    }
    Ok(())
}

/// Eigen-decomposition of a symmetric 3×3 matrix by cyclic Jacobi rotations: eigenvalues and
/// eigenvectors (columns), sorted by decreasing eigenvalue.
pub fn symmetric_eigen(m: DMat3) -> ([f64; 3], [DVec3; 3]) {
    let mut a = m.to_cols_array_2d();
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..64 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        if off <= 1e-30 * (a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2]) {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for row in &mut a {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * rp[k] - s * rq[k];
                a[q][k] = s * rp[k] + c * rq[k];
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| a[j][j].total_cmp(&a[i][i]));
    let values = order.map(|i| a[i][i]);
    let vectors = order.map(|i| DVec3::new(v[0][i], v[1][i], v[2][i]));
    (values, vectors)
}

/// The automatic corners (see the module docs).
pub fn select_automatic(positions: &[DVec3]) -> Result<[u32; 8], MappingError> {
    let n = positions.len();
    if n < 8 {
        return Err(MappingError::TooFewVertices { n_vertices: n });
    }
    let centroid = positions.iter().fold(DVec3::ZERO, |a, &p| a + p) / n as f64;
    let mut cov = DMat3::ZERO;
    for &p in positions {
        let d = p - centroid;
        cov += DMat3::from_cols(d * d.x, d * d.y, d * d.z);
    }
    cov *= 1.0 / n as f64;
    let (values, mut axes) = symmetric_eigen(cov);
    // Only the axes matter; the variances order them.
    for axis in axes.iter_mut().take(2) {
        // Orient towards the farthest vertex (deterministic sign).
        let (lo, hi) = positions.iter().fold((0.0f64, 0.0f64), |(lo, hi), &p| {
            let s = (p - centroid).dot(*axis);
            (lo.min(s), hi.max(s))
        });
        if -lo > hi {
            *axis = -*axis;
        }
    }
    axes[2] = axes[0].cross(axes[1]).normalize();
    let _ = values;
    let local: Vec<DVec3> = positions
        .iter()
        .map(|&p| {
            let d = p - centroid;
            DVec3::new(d.dot(axes[0]), d.dot(axes[1]), d.dot(axes[2]))
        })
        .collect();
    let lo = local.iter().fold(DVec3::INFINITY, |a, &b| a.min(b));
    let hi = local.iter().fold(DVec3::NEG_INFINITY, |a, &b| a.max(b));
    let mut chosen = [u32::MAX; 8];
    for (i, c) in CORNERS.iter().enumerate() {
        let target = DVec3::new(
            if c[0] == 1 { hi.x } else { lo.x },
            if c[1] == 1 { hi.y } else { lo.y },
            if c[2] == 1 { hi.z } else { lo.z },
        );
        let mut best = (f64::INFINITY, u32::MAX);
        for (v, q) in local.iter().enumerate() {
            let d = (*q - target).length_squared();
            if d < best.0 && !chosen[..i].contains(&(v as u32)) {
                best = (d, v as u32);
            }
        }
        if best.1 == u32::MAX {
            return Err(MappingError::TooFewVertices { n_vertices: n });
        }
        chosen[i] = best.1;
    }
    Ok(chosen)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_diagonalises() {
        let m = DMat3::from_cols_array(&[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 1.0]);
        let (l, v) = symmetric_eigen(m);
        assert!(l[0] >= l[1] && l[1] >= l[2]);
        for k in 0..3 {
            assert!((m * v[k] - l[k] * v[k]).length() < 1e-12);
        }
    }

    #[test]
    fn override_errors_name_the_corner() {
        assert_eq!(
            validate_override(&[0, 1, 2, 3, 4, 5, 6, 9], 9),
            Err(MappingError::CornerOutOfRange {
                corner: 7,
                vertex: 9,
                n_vertices: 9
            })
        );
        assert_eq!(
            validate_override(&[0, 1, 2, 3, 4, 5, 2, 7], 9),
            Err(MappingError::RepeatedCorner {
                vertex: 2,
                first: 2,
                second: 6
            })
        );
        assert!(validate_override(&[0, 1, 2, 3, 4, 5, 6, 7], 9).is_ok());
    }

    #[test]
    fn a_box_gets_its_own_corners() {
        // The 8 corners of a box plus its centre: each cube corner picks the matching one.
        let mut pts: Vec<DVec3> = CORNERS
            .iter()
            .map(|c| {
                DVec3::new(
                    f64::from(c[0]) * 3.0,
                    f64::from(c[1]) * 2.0,
                    f64::from(c[2]),
                )
            })
            .collect();
        pts.push(DVec3::new(1.5, 1.0, 0.5));
        let chosen = select_automatic(&pts).unwrap();
        let mut sorted = chosen;
        sorted.sort_unstable();
        assert_eq!(sorted, [0, 1, 2, 3, 4, 5, 6, 7]);
        // Opposite corners stay opposite (C0 ↔ C6).
        let p0 = pts[chosen[0] as usize];
        let p6 = pts[chosen[6] as usize];
        assert!(((p0 - p6).length() - 14f64.sqrt()).abs() < 1e-12);
    }
}
