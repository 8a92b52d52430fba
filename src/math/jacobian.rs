//! Trilinear hexahedron corner Jacobians and scaled Jacobians (paper Eq. 3–4; Verdict
//! `HexScaledJacobian` restricted to the 8 corners).
//!
//! At corner `c` with right-handed edge-neighbours `[n1, n2, n3]` ([`CORNER_NEIGHBOURS`]) the
//! trilinear Jacobian matrix has the columns `e_i = p(n_i) − p(c)` (up to the positive factor
//! of the reference-cube size), so `J = det[e1, e2, e3]` and
//! `J_s = J / (|e1| |e2| |e3|)` ∈ [−1, 1]. A corner with a zero-length edge has `J_s = −1`:
//! a collapsed corner is as invalid as an inverted one (Verdict returns 0 there, which would
//! let a quality guard that only rejects negative values accept collapsing nodes onto each
//! other — measured in the optimiser).

use glam::DVec3;

use super::hex::CORNER_NEIGHBOURS;

/// `det[e1, e2, e3] = e1 · (e2 × e3)`.
pub fn det3(e1: DVec3, e2: DVec3, e3: DVec3) -> f64 {
    e1.dot(e2.cross(e3))
}

/// Scaled Jacobian of three edge vectors: `det / (|e1||e2||e3|)` (computed as Verdict does,
/// `det / sqrt(|e1|²|e2|²|e3|²)`), −1 when an edge is degenerate.
pub fn scaled_from_edges(e1: DVec3, e2: DVec3, e3: DVec3) -> f64 {
    let s2 = e1.length_squared() * e2.length_squared() * e3.length_squared();
    if s2 <= f64::MIN_POSITIVE {
        return -1.0;
    }
    (det3(e1, e2, e3) / s2.sqrt()).clamp(-1.0, 1.0)
}

/// The three edge vectors leaving corner `c` in right-handed order.
pub fn corner_edges(p: &[DVec3; 8], c: usize) -> [DVec3; 3] {
    CORNER_NEIGHBOURS[c].map(|n| p[n as usize] - p[c])
}

/// Trilinear Jacobian determinant at corner `c`.
pub fn corner_jacobian(p: &[DVec3; 8], c: usize) -> f64 {
    let [a, b, d] = corner_edges(p, c);
    det3(a, b, d)
}

/// Scaled Jacobian at corner `c` (Eq. 4).
pub fn corner_scaled_jacobian(p: &[DVec3; 8], c: usize) -> f64 {
    let [a, b, d] = corner_edges(p, c);
    scaled_from_edges(a, b, d)
}

/// Scaled Jacobians at all 8 corners.
pub fn scaled_jacobians(p: &[DVec3; 8]) -> [f64; 8] {
    std::array::from_fn(|c| corner_scaled_jacobian(p, c))
}

/// Worst (minimum) corner scaled Jacobian of a hex: the element quality of Table 1.
pub fn min_scaled_jacobian(p: &[DVec3; 8]) -> f64 {
    scaled_jacobians(p)
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::cube::corner_position;
    use proptest::prelude::*;

    fn unit() -> [DVec3; 8] {
        std::array::from_fn(|c| corner_position(c as u8))
    }

    #[test]
    fn unit_cube_is_one_mirrored_is_minus_one() {
        assert_eq!(scaled_jacobians(&unit()), [1.0; 8]);
        let mirrored = unit().map(|p| DVec3::new(-p.x, p.y, p.z));
        assert_eq!(scaled_jacobians(&mirrored), [-1.0; 8]);
        for c in 0..8 {
            assert_eq!(corner_jacobian(&unit(), c), 1.0);
        }
    }

    #[test]
    fn degenerate_corner_is_minus_one() {
        let mut p = unit();
        p[1] = p[0];
        assert_eq!(corner_scaled_jacobian(&p, 0), -1.0);
    }

    #[test]
    fn skewed_hex_matches_closed_form() {
        // Shear x += 0.5 z: at corner 0 the edges are (1,0,0), (0,1,0), (0.5,0,1).
        let p = unit().map(|q| DVec3::new(q.x + 0.5 * q.z, q.y, q.z));
        let expected = 1.0 / (1.25f64).sqrt();
        assert!((corner_scaled_jacobian(&p, 0) - expected).abs() < 1e-15);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn invariant_under_similarity(s in 0.1f64..10.0, tx in -5.0f64..5.0, angle in 0.0f64..std::f64::consts::TAU) {
            let rot = glam::DMat3::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), angle);
            let base = unit().map(|q| q + DVec3::new(0.1 * q.y * q.z, -0.2 * q.x, 0.15 * q.x * q.y));
            let moved = base.map(|q| rot * (s * q) + DVec3::splat(tx));
            let (a, b) = (scaled_jacobians(&base), scaled_jacobians(&moved));
            for c in 0..8 {
                prop_assert!((a[c] - b[c]).abs() < 1e-12);
            }
        }
    }
}
