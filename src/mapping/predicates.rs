//! The exact 2-D orientation predicate.
//!
//! Uses the `robust` crate (Shewchuk's adaptive-precision `orient2d`): exact sign for every
//! finite input, at the cost of a plain determinant except in near-degenerate cases.

use glam::DVec2;

/// Twice the signed area of (a, b, c), with the exact sign: > 0 counter-clockwise, < 0
/// clockwise, 0 exactly collinear.
pub fn orient2d(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    robust::orient2d(
        robust::Coord { x: a.x, y: a.y },
        robust::Coord { x: b.x, y: b.y },
        robust::Coord { x: c.x, y: c.y },
    )
}

/// Twice the signed area of (a, b, c) in plain floating point (the sign may be wrong for
/// near-collinear points; use [`orient2d`] for decisions).
pub fn orient2d_fast(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signs_of_simple_triangles() {
        let (a, b, c) = (DVec2::ZERO, DVec2::X, DVec2::Y);
        assert_eq!(orient2d(a, b, c), 1.0);
        assert_eq!(orient2d(a, c, b), -1.0);
        assert_eq!(orient2d(a, b, DVec2::new(2.0, 0.0)), 0.0);
    }

    #[test]
    fn near_degenerate_cases_get_the_exact_sign() {
        // Points on the line y = x shifted by one ulp: the naive determinant can be 0 or of the
        // wrong sign, the exact predicate is not.
        let a = DVec2::new(0.5, 0.5);
        let b = DVec2::new(12.0, 12.0);
        let c_on = DVec2::new(24.0, 24.0);
        assert_eq!(orient2d(a, b, c_on), 0.0);
        let above = DVec2::new(24.0, f64::from_bits(24.0f64.to_bits() + 1));
        let below = DVec2::new(24.0, f64::from_bits(24.0f64.to_bits() - 1));
        assert!(orient2d(a, b, above) > 0.0);
        assert!(orient2d(a, b, below) < 0.0);
        // Kettner et al.'s classic: a point a few ulps right of the line y = x through
        // (12, 12) and (24, 24). The exact sign is 0 on the line and negative for every
        // shift to the right, whatever the naive determinant says.
        let (b, c) = (DVec2::splat(12.0), DVec2::splat(24.0));
        let mut naive_wrong = 0;
        for k in 0..256u64 {
            let p = DVec2::new(f64::from_bits(0.5f64.to_bits() + k), 0.5);
            let o = orient2d(p, b, c);
            if k == 0 {
                assert_eq!(o, 0.0);
            } else {
                assert!(o < 0.0, "shift {k}: {o}");
                assert!(orient2d(p, c, b) > 0.0);
            }
            let fast = orient2d_fast(p, b, c);
            if (fast < 0.0) != (k > 0) || (k == 0 && fast != 0.0) {
                naive_wrong += 1;
            }
        }
        // The naive formula is wrong for some of these (that is why the exact one exists).
        assert!(naive_wrong > 0);
    }
}
