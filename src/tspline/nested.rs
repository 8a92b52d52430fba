//! "Coarse side wins" at the hanging faces of the reconciled zone
//! ([`super::ZoneSplit::Nested`],
//! theory note §3.3).
//!
//! With the nested split a face piece shared by two zone boxes is either a whole face of
//! both (its slots are averaged, as in the conforming scheme) or a whole face of one (the
//! fine side) inside a face of the other (the coarse side). A *constrained* slot is a slot of
//! a box whose minimal cell (the vertex, edge or face of the box that holds it in its
//! relative interior) lies strictly inside a cell of another zone box, its *master*. Its
//! column becomes the master box's polynomial restricted to the slot's cell: the blossom of
//! the master's tricubic at the slot's three arguments per axis (de Casteljau subdivision of
//! the master's coefficients). The restriction of non-negative coefficients is non-negative
//! and the restriction of a partition of unity is one, so both survive; every function's
//! trace on the fine face is then the coarse face's, so the zone is C0 without splitting the
//! coarse box.
//!
//! Constrained slots are resolved after the averaging of the unconstrained ones, in order of
//! decreasing master size, repeated until no column changes (a master's own slots may be
//! constrained by a larger cell). [`zone_gap`] then measures every face piece touching a
//! zone box exactly (the restricted face coefficients of both sides, per function); the
//! extraction fails with [`TSplineError::ZoneGap`] if any piece disagrees by more than
//! round-off.

use super::error::TSplineError;
use super::extract::{is_body, max_row_difference, shared_piece, WorkBox};
use super::index::Views;
use super::xform::Xform;
use super::TSplineTopology;

/// One constrained slot: box, slot index, master box, map from the master's frame to the
/// box's frame, and the master cell's size (sum of its side lengths, units).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Constraint {
    pub bx: u32,
    pub slot: u8,
    pub master: u32,
    pub xf: Xform,
    pub extent: i64,
}

/// Slot multi-index (ξ fastest).
fn slot_index(j: usize) -> [usize; 3] {
    [j % 4, (j / 4) % 4, j / 16]
}

/// The three blossom arguments per axis of slot index `idx` of the box `[lo, hi]`.
pub(crate) fn slot_args(lo: [i64; 3], hi: [i64; 3], idx: [usize; 3]) -> [[i64; 3]; 3] {
    std::array::from_fn(|k| {
        let (a, b) = (lo[k], hi[k]);
        match idx[k] {
            0 => [a, a, a],
            1 => [a, a, b],
            2 => [a, b, b],
            _ => [b, b, b],
        }
    })
}

/// Cubic Bernstein blossom weights β_m(t1, t2, t3), m = 0..4: the coefficient of the cubic
/// with Bernstein coefficients c at the blossom arguments is Σ β_m c_m (exactly 1 and 0 at
/// t ≡ 0 and t ≡ 1).
fn blossom_weights(t: [f64; 3]) -> [f64; 4] {
    let s = t.map(|x| 1.0 - x);
    [
        s[0] * s[1] * s[2],
        t[0] * s[1] * s[2] + s[0] * t[1] * s[2] + s[0] * s[1] * t[2],
        t[0] * t[1] * s[2] + t[0] * s[1] * t[2] + s[0] * t[1] * t[2],
        t[0] * t[1] * t[2],
    ]
}

/// The non-zero weights over the 64 slots of box `x` (its own frame) of the Bézier
/// coefficient with blossom arguments `args` (per axis of a target frame; `xf` maps x's
/// frame to it).
pub(crate) fn blossom_stencil(
    lo: [i64; 3],
    hi: [i64; 3],
    xf: &Xform,
    args: [[i64; 3]; 3],
    out: &mut Vec<(u8, f64)>,
) {
    let mut w = [[0.0f64; 4]; 3];
    for (k, a) in args.iter().enumerate() {
        let j = xf.perm[k] as usize;
        let s = i64::from(xf.sign[k]);
        let t = a.map(|y| {
            let x = s * (y - xf.t[k]);
            (x - lo[j]) as f64 / (hi[j] - lo[j]) as f64
        });
        w[j] = blossom_weights(t);
    }
    out.clear();
    for (m2, &w2) in w[2].iter().enumerate() {
        if w2 == 0.0 {
            continue;
        }
        for (m1, &w1) in w[1].iter().enumerate() {
            if w1 == 0.0 {
                continue;
            }
            for (m0, &w0) in w[0].iter().enumerate() {
                if w0 != 0.0 {
                    out.push(((m0 + 4 * m1 + 16 * m2) as u8, w0 * w1 * w2));
                }
            }
        }
    }
}

/// Σ weight · row[slot] over a stencil.
fn apply_stencil(row: &[f64], stencil: &[(u8, f64)]) -> f64 {
    stencil.iter().map(|&(j, w)| w * row[j as usize]).sum()
}

/// The minimal cell of slot index `idx` of box `[lo, hi]`: per axis `[lo, lo]`, `[hi, hi]`
/// or `[lo, hi]`.
fn slot_cell(lo: [i64; 3], hi: [i64; 3], idx: [usize; 3]) -> ([i64; 3], [i64; 3]) {
    let mut clo = lo;
    let mut chi = hi;
    for k in 0..3 {
        match idx[k] {
            0 => chi[k] = lo[k],
            3 => clo[k] = hi[k],
            _ => {}
        }
    }
    (clo, chi)
}

/// If the cell `[clo, chi]` lies strictly inside a cell (face or edge) of the closed box
/// `[lo, hi]` (same frame), that cell's size (sum of its side lengths).
fn master_extent(clo: [i64; 3], chi: [i64; 3], lo: [i64; 3], hi: [i64; 3]) -> Option<i64> {
    let (mut full, mut extent, mut same) = (0, 0, true);
    for k in 0..3 {
        if clo[k] < lo[k] || chi[k] > hi[k] {
            return None;
        }
        if clo[k] == chi[k] {
            let v = clo[k];
            if lo[k] < v && v < hi[k] {
                full += 1;
                extent += hi[k] - lo[k];
                same = false;
            }
        } else {
            full += 1;
            extent += hi[k] - lo[k];
            same &= clo[k] == lo[k] && chi[k] == hi[k];
        }
    }
    (!same && full < 3).then_some(extent)
}

/// Every constrained slot of the zone boxes with its master (the largest containing cell of
/// another zone box; ties to the lowest box index, then frame map), sorted by decreasing
/// master size, then box and slot. Parallel over zone boxes, deterministic.
pub(crate) fn constraints(
    topo: &TSplineTopology,
    views: &Views,
    zone: &[bool],
    boxes: &[WorkBox],
) -> Vec<Constraint> {
    let els = topo.placement.elements();
    let mut by_elem: Vec<Vec<u32>> = vec![Vec::new(); zone.len()];
    for (i, b) in boxes.iter().enumerate() {
        if zone[b.element as usize] {
            by_elem[b.element as usize].push(i as u32);
        }
    }
    let zone_boxes: Vec<usize> = (0..boxes.len())
        .filter(|&i| zone[boxes[i].element as usize])
        .collect();
    let per = crate::par::map(&zone_boxes, |&bi| {
        let b = &boxes[bi];
        let view = views.of(els[b.element as usize].chart);
        let mut cand = Vec::new();
        let mut out = Vec::new();
        for j in (0..64).filter(|&j| !is_body(j)) {
            let (clo, chi) = slot_cell(b.lo, b.hi, slot_index(j));
            view.index.box_candidates(clo, chi, &mut cand);
            let mut best: Option<(i64, u32, Xform)> = None;
            for &c in &cand {
                let im = &view.images[c as usize];
                if !zone[im.elem as usize] {
                    continue;
                }
                for &x in &by_elem[im.elem as usize] {
                    if x as usize == bi && im.xf.is_identity() {
                        continue;
                    }
                    let xb = &boxes[x as usize];
                    let (lo, hi) = im.xf.apply_box(xb.lo, xb.hi);
                    let Some(ext) = master_extent(clo, chi, lo, hi) else {
                        continue;
                    };
                    let better = match best {
                        None => true,
                        Some((e, bx, xf)) => {
                            (ext, std::cmp::Reverse((x, im.xf))) > (e, std::cmp::Reverse((bx, xf)))
                        }
                    };
                    if better {
                        best = Some((ext, x, im.xf));
                    }
                }
            }
            if let Some((extent, master, xf)) = best {
                out.push(Constraint {
                    bx: bi as u32,
                    slot: j as u8,
                    master,
                    xf,
                    extent,
                });
            }
        }
        out
    });
    let mut all: Vec<Constraint> = per.into_iter().flatten().collect();
    all.sort_by_key(|c| (std::cmp::Reverse(c.extent), c.bx, c.slot));
    all
}

/// Per (box, slot), indexed `box · 64 + slot`: whether the slot is constrained.
pub(crate) fn constrained_mask(cons: &[Constraint], n_boxes: usize) -> Vec<bool> {
    let mut mask = vec![false; n_boxes * 64];
    for c in cons {
        mask[c.bx as usize * 64 + c.slot as usize] = true;
    }
    mask
}

/// Rounds of [`resolve`] at most before it gives up (a chain of masters longer than this, or
/// a cycle).
const MAX_ROUNDS: usize = 64;

/// Sets every constrained slot (except those in `skip`, the frozen ones) to its master's
/// restricted column, round after round until no column changes. Returns the rounds used.
pub(crate) fn resolve(
    boxes: &mut [WorkBox],
    cons: &[Constraint],
    skip: &[bool],
) -> Result<usize, TSplineError> {
    let mut stencil = Vec::new();
    let mut column: Vec<(u32, f64)> = Vec::new();
    for round in 1..=MAX_ROUNDS {
        let mut changed = false;
        for (c, _) in cons.iter().zip(skip).filter(|(_, &s)| !s) {
            let (b, x) = (&boxes[c.bx as usize], &boxes[c.master as usize]);
            let args = slot_args(b.lo, b.hi, slot_index(c.slot as usize));
            blossom_stencil(x.lo, x.hi, &c.xf, args, &mut stencil);
            column.clear();
            column.extend(
                x.rows
                    .iter()
                    .map(|(a, row)| (*a, apply_stencil(row, &stencil))),
            );
            let rows = &mut boxes[c.bx as usize].rows;
            let j = c.slot as usize;
            // Functions of the master missing from the box get a zero row first.
            for &(a, v) in &column {
                if v != 0.0 {
                    if let Err(pos) = rows.binary_search_by_key(&a, |r| r.0) {
                        rows.insert(pos, (a, [0.0; 64]));
                    }
                }
            }
            let mut it = column.iter().peekable();
            for (a, row) in rows.iter_mut() {
                while it.peek().is_some_and(|(m, _)| m < a) {
                    it.next();
                }
                let v = match it.peek() {
                    Some((m, v)) if m == a => *v,
                    _ => 0.0,
                };
                if row[j] != v {
                    row[j] = v;
                    changed = true;
                }
            }
        }
        if !changed {
            return Ok(round);
        }
    }
    Err(TSplineError::ZoneConstraints {
        constraints: cons.len(),
        rounds: MAX_ROUNDS,
    })
}

/// Largest disagreement (operator units) of any function's restricted face coefficients
/// between the two sides of any face piece that touches a zone box: inside zone elements
/// and across every T-mesh face with a zone element on either side. Returns the jump and
/// the two boxes where it is largest.
pub(crate) fn zone_gap(
    topo: &TSplineTopology,
    boxes: &[WorkBox],
    zone: &[bool],
) -> (f64, usize, usize) {
    let mut by_elem: Vec<Vec<usize>> = vec![Vec::new(); zone.len()];
    for (i, b) in boxes.iter().enumerate() {
        by_elem[b.element as usize].push(i);
    }
    // (box 0, box 1, map box 1 → box 0's frame, axis, piece lo, piece hi)
    type Piece = (usize, usize, Xform, usize, [i64; 3], [i64; 3]);
    let inner = crate::par::map_range(zone.len(), |e| {
        let mut out: Vec<Piece> = Vec::new();
        if !zone[e] {
            return out;
        }
        let list = &by_elem[e];
        for (n, &i) in list.iter().enumerate() {
            for &j in &list[n + 1..] {
                let (p, q) = (&boxes[i], &boxes[j]);
                if let Some((a, lo, hi)) = shared_piece((p.lo, p.hi), (q.lo, q.hi)) {
                    out.push((i, j, Xform::IDENTITY, a, lo, hi));
                }
            }
        }
        out
    });
    let across = crate::par::map(&topo.faces, |f| {
        let [a, b] = f.elements.map(|e| e as usize);
        if !(zone[a] || zone[b]) {
            return Vec::new();
        }
        super::extract::face_pairs(f, &by_elem[a], &by_elem[b], |i| (boxes[i].lo, boxes[i].hi))
            .into_iter()
            .map(|(i, j, lo, hi)| (i, j, f.xform, f.axis as usize, lo, hi))
            .collect::<Vec<Piece>>()
    });
    let pieces: Vec<Piece> = inner.into_iter().chain(across).flatten().collect();
    let jumps = crate::par::map(&pieces, |&(i, j, xf, a, lo, hi)| {
        let (p, q) = (&boxes[i], &boxes[j]);
        let (mut s0, mut s1) = (Vec::new(), Vec::new());
        let mut d = 0.0f64;
        // The piece is degenerate along its normal, so that axis's index does not matter.
        let (tu, tv) = ((a + 1) % 3, (a + 2) % 3);
        for v in 0..4 {
            for u in 0..4 {
                let mut idx = [0; 3];
                idx[tu] = u;
                idx[tv] = v;
                let args = slot_args(lo, hi, idx);
                blossom_stencil(p.lo, p.hi, &Xform::IDENTITY, args, &mut s0);
                blossom_stencil(q.lo, q.hi, &xf, args, &mut s1);
                d = d.max(max_row_difference(
                    &p.rows,
                    &q.rows,
                    |r| apply_stencil(r, &s0),
                    |r| apply_stencil(r, &s1),
                ));
            }
        }
        d
    });
    let mut worst = (0.0f64, 0, 0);
    for (piece, &d) in pieces.iter().zip(&jumps) {
        if d > worst.0 {
            worst = (d, piece.0, piece.1);
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bezier::element::tricubic_basis;
    use glam::DVec3;

    /// A small deterministic generator in [0, 1).
    struct Lcg(u64);
    impl Lcg {
        fn unit(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn eval(row: &[f64], s: DVec3) -> f64 {
        tricubic_basis(s).iter().zip(row).map(|(b, c)| b * c).sum()
    }

    /// The blossom stencils of every slot of a sub-box, in a rotated frame, give the
    /// coefficients of the same polynomial on the sub-box: de Casteljau subdivision.
    #[test]
    fn blossom_restriction_reproduces_the_polynomial_on_a_sub_box() {
        let mut rng = Lcg(7);
        // x's own frame box and a frame map into the target frame (a crease-like rotation).
        let (xlo, xhi) = ([2, -3, 5], [10, 9, 11]);
        let xf = Xform {
            perm: [2, 1, 0],
            sign: [-1, 1, 1],
            t: [20, 0, 0],
        };
        let (tlo, thi) = xf.apply_box(xlo, xhi);
        let inv = xf.inverse();
        for _ in 0..20 {
            let row: Vec<f64> = (0..64).map(|_| rng.unit() * 2.0 - 1.0).collect();
            // A sub-box of x's image.
            let mut lo = [0i64; 3];
            let mut hi = [0i64; 3];
            for k in 0..3 {
                let span = thi[k] - tlo[k];
                let a = tlo[k] + (rng.unit() * span as f64) as i64;
                let b = a + (rng.unit() * (thi[k] - a) as f64) as i64;
                (lo[k], hi[k]) = (a, b.max(a + 1).min(thi[k]));
                if lo[k] == hi[k] {
                    lo[k] -= 1;
                }
            }
            let mut stencil = Vec::new();
            let sub: Vec<f64> = (0..64)
                .map(|j| {
                    blossom_stencil(
                        xlo,
                        xhi,
                        &xf,
                        slot_args(lo, hi, slot_index(j)),
                        &mut stencil,
                    );
                    apply_stencil(&row, &stencil)
                })
                .collect();
            for _ in 0..10 {
                let s = DVec3::new(rng.unit(), rng.unit(), rng.unit());
                let y: [f64; 3] =
                    std::array::from_fn(|k| lo[k] as f64 + s[k] * (hi[k] - lo[k]) as f64);
                let x = crate::tspline::apply_xform(&inv, y);
                let sx = DVec3::from_array(std::array::from_fn(|k| {
                    (x[k] - xlo[k] as f64) / (xhi[k] - xlo[k]) as f64
                }));
                let (a, b) = (eval(&sub, s), eval(&row, sx));
                assert!(
                    (a - b).abs() < 1e-12,
                    "{a} vs {b} at {s:?} on {lo:?}..{hi:?}"
                );
            }
        }
    }

    #[test]
    fn blossom_weights_are_a_partition_of_unity_and_exact_at_the_ends() {
        assert_eq!(blossom_weights([0.0; 3]), [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(blossom_weights([1.0; 3]), [0.0, 0.0, 0.0, 1.0]);
        let w = blossom_weights([0.2, 0.5, 0.9]);
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(w.iter().all(|&x| x >= 0.0));
    }

    #[test]
    fn master_cells_strictly_contain_the_slot_cell() {
        let (lo, hi) = ([0, 0, 0], [4, 4, 4]);
        // A fine face on the coarse box's top face: inside the 4×4 face (size 8).
        assert_eq!(master_extent([1, 1, 4], [3, 2, 4], lo, hi), Some(8));
        // The same face as the coarse one: not constrained.
        assert_eq!(master_extent([0, 0, 4], [4, 4, 4], lo, hi), None);
        // A vertex at a corner: the same cell; inside an edge: the edge (4).
        assert_eq!(master_extent([4, 4, 4], [4, 4, 4], lo, hi), None);
        assert_eq!(master_extent([2, 4, 4], [2, 4, 4], lo, hi), Some(4));
        // An edge along a longer edge; an edge across the face's interior.
        assert_eq!(master_extent([0, 1, 4], [0, 3, 4], lo, hi), Some(4));
        assert_eq!(master_extent([1, 0, 4], [1, 4, 4], lo, hi), Some(8));
        // Outside the box, or inside it (no cell of the box holds it).
        assert_eq!(master_extent([5, 0, 4], [5, 1, 4], lo, hi), None);
        assert_eq!(master_extent([1, 1, 1], [2, 2, 2], lo, hi), None);
    }
}
