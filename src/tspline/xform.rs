//! Exact frame maps between element charts: signed permutations (det +1) plus an integer
//! translation, all in units of 2^-Lmax.

use crate::access::{Fingerprint, Fingerprinter};

/// An exact rigid map `y_k = sign_k · x_{perm_k} + t_k` between two integer frames.
///
/// Knot coordinates are integers in units of 2^-Lmax, so composing and inverting these maps
/// is exact. Every map the T-mesh produces is a rotation (determinant +1): the identity, or
/// a composition of the 90° crease rotations of the 12 seams.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct Xform {
    /// Output axis `k` reads input axis `perm[k]`.
    pub perm: [u8; 3],
    /// Sign applied to that input coordinate (+1 or −1).
    pub sign: [i8; 3],
    /// Translation added after the signed permutation, in units.
    pub t: [i64; 3],
}

impl Xform {
    /// The identity map.
    pub const IDENTITY: Xform = Xform {
        perm: [0, 1, 2],
        sign: [1, 1, 1],
        t: [0, 0, 0],
    };

    /// Whether this is the identity.
    pub fn is_identity(&self) -> bool {
        *self == Self::IDENTITY
    }

    /// Image of a point.
    pub fn apply(&self, p: [i64; 3]) -> [i64; 3] {
        std::array::from_fn(|k| i64::from(self.sign[k]) * p[self.perm[k] as usize] + self.t[k])
    }

    /// Image of a direction (linear part only).
    pub fn apply_dir(&self, d: [i64; 3]) -> [i64; 3] {
        std::array::from_fn(|k| i64::from(self.sign[k]) * d[self.perm[k] as usize])
    }

    /// The output axis that input axis `j` goes to, with its sign.
    pub fn image_axis(&self, j: usize) -> (usize, i64) {
        let k = (0..3)
            .find(|&k| self.perm[k] as usize == j)
            .expect("invariant: perm is a permutation");
        (k, i64::from(self.sign[k]))
    }

    /// `self ∘ inner` (apply `inner` first).
    pub fn compose(&self, inner: &Xform) -> Xform {
        let mut out = Xform::IDENTITY;
        for k in 0..3 {
            let j = self.perm[k] as usize;
            out.perm[k] = inner.perm[j];
            out.sign[k] = self.sign[k] * inner.sign[j];
            out.t[k] = i64::from(self.sign[k]) * inner.t[j] + self.t[k];
        }
        out
    }

    /// The inverse map.
    pub fn inverse(&self) -> Xform {
        let mut out = Xform::IDENTITY;
        for k in 0..3 {
            let j = self.perm[k] as usize;
            out.perm[j] = k as u8;
            out.sign[j] = self.sign[k];
            out.t[j] = -i64::from(self.sign[k]) * self.t[k];
        }
        out
    }

    /// Determinant of the linear part (+1 for rotations).
    pub fn det(&self) -> i64 {
        let mut m = [[0i64; 3]; 3];
        for k in 0..3 {
            m[k][self.perm[k] as usize] = i64::from(self.sign[k]);
        }
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    }

    /// Image of the closed box `[lo, hi]`, returned as `(lo, hi)` again.
    pub fn apply_box(&self, lo: [i64; 3], hi: [i64; 3]) -> ([i64; 3], [i64; 3]) {
        let (a, b) = (self.apply(lo), self.apply(hi));
        (
            std::array::from_fn(|k| a[k].min(b[k])),
            std::array::from_fn(|k| a[k].max(b[k])),
        )
    }

    /// Maps knot intervals `[2nd−, 1st−, 1st+, 2nd+]` per input axis to the output frame
    /// (a reversed axis swaps the two sides).
    pub fn map_intervals(&self, iv: [[i64; 4]; 3]) -> [[i64; 4]; 3] {
        std::array::from_fn(|k| {
            let src = iv[self.perm[k] as usize];
            if self.sign[k] > 0 {
                src
            } else {
                [src[3], src[2], src[1], src[0]]
            }
        })
    }

    /// Maps local knot vectors (5 non-decreasing knots per input axis) to the output frame.
    pub fn map_knots(&self, kn: [[i64; 5]; 3]) -> [[i64; 5]; 3] {
        std::array::from_fn(|k| {
            let src = kn[self.perm[k] as usize];
            let (s, t) = (i64::from(self.sign[k]), self.t[k]);
            if s > 0 {
                src.map(|v| v + t)
            } else {
                std::array::from_fn(|i| -src[4 - i] + t)
            }
        })
    }
}

impl Fingerprint for Xform {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        for k in 0..3 {
            h.u64(u64::from(self.perm[k]));
            h.u64(self.sign[k] as u64);
            h.u64(self.t[k] as u64);
        }
    }
}

/// Knot vector `t + [−(i0+i1), −i1, 0, i2, i2+i3]` of one axis from its intervals.
pub fn knots_from_intervals(t: i64, iv: [i64; 4]) -> [i64; 5] {
    [
        t - iv[0] - iv[1],
        t - iv[1],
        t,
        t + iv[2],
        t + iv[2] + iv[3],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rot() -> Xform {
        // (x, y, z) ↦ (8 − z, y, x): the +x → +z crease map for N = 4.
        Xform {
            perm: [2, 1, 0],
            sign: [-1, 1, 1],
            t: [8, 0, 0],
        }
    }

    #[test]
    fn compose_inverse_and_det_are_exact() {
        let r = rot();
        assert_eq!(r.det(), 1);
        assert_eq!(r.apply([5, 1, 4]), [4, 1, 5]);
        assert!(r.compose(&r.inverse()).is_identity());
        assert!(r.inverse().compose(&r).is_identity());
        let r2 = r.compose(&r);
        assert_eq!(r2.apply([5, 1, 4]), r.apply(r.apply([5, 1, 4])));
        assert_eq!(r2.det(), 1);
    }

    #[test]
    fn knots_and_intervals_map_consistently() {
        let r = rot();
        let iv = [[1, 2, 3, 4], [1, 1, 1, 1], [5, 6, 7, 8]];
        let p = [5, 1, 4];
        let kn: [[i64; 5]; 3] = std::array::from_fn(|k| knots_from_intervals(p[k], iv[k]));
        let q = r.apply(p);
        let iv2 = r.map_intervals(iv);
        let kn2: [[i64; 5]; 3] = std::array::from_fn(|k| knots_from_intervals(q[k], iv2[k]));
        assert_eq!(r.map_knots(kn), kn2);
    }
}
