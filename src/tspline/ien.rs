//! Face adjacency with frame maps, and the active functions (IEN) of each element by a
//! Dijkstra-ordered search with a geometric stop (theory §2.6).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::index::{IntMap, IntSet, Views};
use super::knots::KnotIntervals;
use super::nodes::{Node, NodeTable};
use super::placement::{Placement, PlacedElement};
use super::xform::{knots_from_intervals, Xform};

/// Dilation factor of the geometric stop: an element image is explored while its L∞ distance
/// to the target element is below `STOP_FACTOR · max(extent(image), extent(target))`. Supports
/// reach at most two knot intervals (each at most twice the incident element size in a 2:1
/// octree) from their node, so 4 is a safe bound; the brute-force tests confirm it.
pub const STOP_FACTOR: i64 = 4;

/// Two elements sharing a face piece of positive area.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct InteriorFace {
    /// The two elements, `elements[0] < elements[1]`.
    pub elements: [u32; 2],
    /// Map from `elements[1]`'s frame to `elements[0]`'s frame (identity except across the 12
    /// crease seams).
    pub xform: Xform,
    /// Normal axis of the face in `elements[0]`'s frame.
    pub axis: u8,
    /// Lower corner of the shared face piece in `elements[0]`'s frame (`lo[axis] == hi[axis]`).
    pub lo: [i64; 3],
    /// Upper corner of the shared face piece.
    pub hi: [i64; 3],
}

/// A neighbour across one face of an element.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Neighbour {
    pub elem: u32,
    /// Neighbour's frame → this element's frame.
    pub xf: Xform,
    pub axis: u8,
    pub lo: [i64; 3],
    pub hi: [i64; 3],
}

pub(crate) fn build_adjacency(placement: &Placement, views: &Views) -> Vec<Vec<Neighbour>> {
    let els = placement.elements();
    crate::par::map_range(els.len(), |i| {
        let e = &els[i];
        let view = views.of(e.chart);
        let mut cand = Vec::new();
        let mut out = Vec::new();
        for axis in 0..3 {
            for high in [false, true] {
                let plane = if high { e.hi[axis] } else { e.lo[axis] };
                let (mut lo, mut hi) = (e.lo, e.hi);
                lo[axis] = plane;
                hi[axis] = plane;
                view.index.box_candidates(lo, hi, &mut cand);
                for &c in &cand {
                    let b = view.index.get(c);
                    let touches = if high {
                        b.lo[axis] == plane
                    } else {
                        b.hi[axis] == plane
                    };
                    let overlaps = (0..3)
                        .filter(|&k| k != axis)
                        .all(|k| b.lo[k] < e.hi[k] && e.lo[k] < b.hi[k]);
                    if touches && overlaps {
                        let im = view.images[c as usize];
                        let (mut flo, mut fhi) = (lo, hi);
                        for k in (0..3).filter(|&k| k != axis) {
                            flo[k] = flo[k].max(b.lo[k]);
                            fhi[k] = fhi[k].min(b.hi[k]);
                        }
                        out.push(Neighbour {
                            elem: im.elem,
                            xf: im.xf,
                            axis: axis as u8,
                            lo: flo,
                            hi: fhi,
                        });
                    }
                }
            }
        }
        out
    })
}

/// One active function of an element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct IenEntry {
    /// Node id.
    pub node: u32,
    /// Local knot vectors in the element frame, per element axis, in units.
    pub knots: [[i64; 5]; 3],
    /// Map from the node's canonical chart to the element frame along the chosen path.
    pub xform: Xform,
}

/// A node reached through two frame paths with different maps whose supports both meet the
/// element (holonomy around an extraordinary edge, theory §2.6 / §3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct HolonomyFlag {
    /// Element index.
    pub element: u32,
    /// Node id.
    pub node: u32,
    /// The map kept in the IEN and the competing one.
    pub xforms: [Xform; 2],
}

/// Shared read-only data of the IEN search.
pub(crate) struct IenCtx<'a> {
    pub elements: &'a [PlacedElement],
    pub adjacency: &'a [Vec<Neighbour>],
    pub nodes: &'a NodeTable,
    /// Reference intervals of regular nodes and T-junctions (in their chart frame).
    pub intervals: &'a [KnotIntervals],
    /// EN / PEN intervals per (node, corner element), in that element's frame.
    pub irregular: &'a IntMap<(u32, u32), KnotIntervals>,
}

fn dist_inf(lo: [i64; 3], hi: [i64; 3], e: &PlacedElement) -> i64 {
    (0..3)
        .map(|k| (e.lo[k] - hi[k]).max(lo[k] - e.hi[k]).max(0))
        .max()
        .unwrap_or(0)
}

/// Priority of a candidate path to a node: prefer the element's own chart, then the nearest
/// image, then fewer face hops, then the lower element index.
type PathKey = (bool, i64, u32, u32);

#[derive(Clone, Copy)]
struct Candidate {
    key: PathKey,
    via: u32,
    via_xf: Xform,
}

fn is_active(knots: &[[i64; 5]; 3], e: &PlacedElement) -> bool {
    (0..3).all(|k| knots[k][0] < e.hi[k] && e.lo[k] < knots[k][4])
}

/// IEN of element `target`, sorted by node id, and the holonomy flags found on the way.
pub(crate) fn element_ien(target: usize, ctx: &IenCtx<'_>) -> (Vec<IenEntry>, Vec<HolonomyFlag>) {
    let e = &ctx.elements[target];
    let ext_e = e.max_extent();
    let mut heap: BinaryHeap<Reverse<(i64, u32, u32, Xform)>> = BinaryHeap::new();
    let mut seen: IntSet<(u32, Xform)> = IntSet::default();
    let mut cands: IntMap<(u32, Xform), Candidate> = IntMap::default();
    heap.push(Reverse((0, 0, target as u32, Xform::IDENTITY)));
    seen.insert((target as u32, Xform::IDENTITY));
    while let Some(Reverse((d, hops, g, xf))) = heap.pop() {
        let ge = &ctx.elements[g as usize];
        for &(node, node_to_g) in &ctx.nodes.corners[g as usize] {
            let node_xf = xf.compose(&node_to_g);
            let key: PathKey = (ge.chart != e.chart, d, hops, g);
            let c = cands.entry((node, node_xf)).or_insert(Candidate {
                key,
                via: g,
                via_xf: xf,
            });
            if key < c.key {
                *c = Candidate {
                    key,
                    via: g,
                    via_xf: xf,
                };
            }
        }
        for nb in &ctx.adjacency[g as usize] {
            let xf2 = xf.compose(&nb.xf);
            if seen.contains(&(nb.elem, xf2)) {
                continue;
            }
            let f = &ctx.elements[nb.elem as usize];
            let (lo, hi) = xf2.apply_box(f.lo, f.hi);
            let d2 = dist_inf(lo, hi, e);
            if d2 < STOP_FACTOR * f.max_extent().max(ext_e) {
                seen.insert((nb.elem, xf2));
                heap.push(Reverse((d2, hops + 1, nb.elem, xf2)));
            }
        }
    }
    // Per node: every distinct map with its best path, active ones only.
    let mut per_node: Vec<(u32, Xform, Candidate)> =
        cands.into_iter().map(|((n, x), c)| (n, x, c)).collect();
    per_node.sort_unstable_by_key(|&(n, x, c)| (n, c.key, x));
    let mut ien = Vec::new();
    let mut flags = Vec::new();
    let mut i = 0;
    while i < per_node.len() {
        let node = per_node[i].0;
        let mut kept: Option<IenEntry> = None;
        while i < per_node.len() && per_node[i].0 == node {
            let (_, node_xf, c) = per_node[i];
            i += 1;
            let knots = function_knots(node, node_xf, &c, ctx);
            if !is_active(&knots, e) {
                continue;
            }
            match &kept {
                None => {
                    kept = Some(IenEntry {
                        node,
                        knots,
                        xform: node_xf,
                    })
                }
                Some(k) => flags.push(HolonomyFlag {
                    element: target as u32,
                    node,
                    xforms: [k.xform, node_xf],
                }),
            }
        }
        ien.extend(kept);
    }
    (ien, flags)
}

fn function_knots(node: u32, node_xf: Xform, c: &Candidate, ctx: &IenCtx<'_>) -> [[i64; 5]; 3] {
    let nd: &Node = &ctx.nodes.nodes[node as usize];
    let t = node_xf.apply(nd.position);
    let iv = if nd.kind.is_irregular() {
        let own = ctx
            .irregular
            .get(&(node, c.via))
            .expect("invariant: EN/PEN intervals exist for every corner element");
        c.via_xf.map_intervals(*own)
    } else {
        node_xf.map_intervals(ctx.intervals[node as usize])
    };
    std::array::from_fn(|k| knots_from_intervals(t[k], iv[k]))
}
