//! Knot-interval inference by the closed-rectangle ray rule (theory §2.1–2.5), exact in
//! integer units, with the B0 boundary convention (§2.4) and the frame-independent mirror rule
//! at extraordinary edges (§2.5).

use super::index::View;
use super::nodes::irregular_point;
use super::placement::Placement;

/// Knot intervals of one node: per axis `[2nd−, 1st−, 1st+, 2nd+]`, in units.
pub type KnotIntervals = [[i64; 4]; 3];

/// Scratch buffers reused across ray casts.
#[derive(Default)]
pub(crate) struct RayScratch {
    cand: Vec<u32>,
}

/// First face of constant `axis` hit by the ray from `p` in direction `dir` (±1): the nearest
/// far face among the images whose closure contains the ray's first open piece. Returns the
/// face coordinate and one image providing it; `None` when the ray leaves the domain.
fn cast(
    view: &View,
    p: [i64; 3],
    axis: usize,
    dir: i64,
    scratch: &mut RayScratch,
) -> Option<(i64, u32)> {
    view.segment_images(p, axis, dir, &mut scratch.cand);
    let mut best: Option<(i64, u32)> = None;
    for &i in &scratch.cand {
        let b = view.index.get(i);
        let v = if dir > 0 { b.hi[axis] } else { b.lo[axis] };
        let closer = match best {
            None => true,
            Some((w, _)) => (v - w) * dir < 0,
        };
        if closer {
            best = Some((v, i));
        }
    }
    best
}

/// Whether the point `q` (view frame), reached along `axis`, is on an extraordinary edge
/// crossed transversally (or at an EN / column), judged in the own chart of image `image`.
fn arrives_irregular(view: &View, image: u32, q: [i64; 3], axis: usize, n: i64) -> bool {
    let im = view.images[image as usize];
    let own = im.xf.inverse().apply(q);
    match irregular_point(own, n) {
        None => false,
        Some(None) => true,
        Some(Some(own_axis)) => im.xf.image_axis(own_axis).0 != axis,
    }
}

/// The two knot intervals `[1st, 2nd]` of the half-ray from `p` along `dir·e_axis`.
///
/// B0 convention: a ray leaving the domain gets zero intervals from there on. Mirror rule
/// (H2S): when the first interval ends on an extraordinary edge crossed transversally (or at
/// an EN or on a corner column) and the ray could continue, the second interval repeats the
/// first instead of continuing into one arbitrarily chosen chart.
pub(crate) fn half_ray(
    view: &View,
    p: [i64; 3],
    axis: usize,
    dir: i64,
    n: i64,
    scratch: &mut RayScratch,
) -> [i64; 2] {
    let Some((q1, image)) = cast(view, p, axis, dir, scratch) else {
        return [0, 0];
    };
    let first = (q1 - p[axis]).abs();
    let mut q = p;
    q[axis] = q1;
    let next = cast(view, q, axis, dir, scratch);
    let second = match next {
        None => 0,
        Some(_) if arrives_irregular(view, image, q, axis, n) => first,
        Some((q2, _)) => (q2 - q1).abs(),
    };
    [first, second]
}

/// Reference knot intervals of a regular node or T-junction at `p` in the view of its chart.
pub(crate) fn node_intervals(
    view: &View,
    p: [i64; 3],
    placement: &Placement,
    scratch: &mut RayScratch,
) -> KnotIntervals {
    let n = placement.side();
    std::array::from_fn(|axis| {
        let m = half_ray(view, p, axis, -1, n, scratch);
        let q = half_ray(view, p, axis, 1, n, scratch);
        [m[1], m[0], q[0], q[1]]
    })
}

/// Knot intervals of an EN / PEN at `p` as seen from a corner element `lo..hi` (same frame):
/// along the node's regular axis (the cube-edge direction, if any) both half-rays are cast;
/// along every other axis only the half-ray into the element is cast and the opposite half
/// mirrors its first interval (theory §2.5), or gets zeros where it would leave the domain.
pub(crate) fn irregular_intervals(
    view: &View,
    p: [i64; 3],
    element_lo: [i64; 3],
    element_hi: [i64; 3],
    regular_axis: Option<usize>,
    placement: &Placement,
    scratch: &mut RayScratch,
) -> KnotIntervals {
    let n = placement.side();
    std::array::from_fn(|axis| {
        if regular_axis == Some(axis) {
            let m = half_ray(view, p, axis, -1, n, scratch);
            let q = half_ray(view, p, axis, 1, n, scratch);
            return [m[1], m[0], q[0], q[1]];
        }
        let toward: i64 = if element_lo[axis] + element_hi[axis] > 2 * p[axis] {
            1
        } else {
            -1
        };
        let inward = half_ray(view, p, axis, toward, n, scratch);
        let outward = if cast(view, p, axis, -toward, scratch).is_none() {
            [0, 0]
        } else {
            [inward[0], inward[0]]
        };
        if toward > 0 {
            [outward[1], outward[0], inward[0], inward[1]]
        } else {
            [inward[1], inward[0], outward[0], outward[1]]
        }
    })
}
