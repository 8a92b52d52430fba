//! Face adjacency with frame maps, and the active functions (IEN) of each element by a
//! Dijkstra-ordered search with a geometric stop (theory §2.6).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::index::{IntMap, IntSet, Views};
use super::knots::KnotIntervals;
use super::nodes::{Node, NodeTable};
use super::placement::{crease_xform, Chart, PlacedElement, Placement};
use super::xform::{knots_from_intervals, Xform};
use crate::math::cube::CubeFace;

/// Geometric stop of the IEN search: an element image is expanded (its face neighbours
/// queued) only if one of its corner nodes, seen through that image, is active on the target
/// element, or its L∞ distance to the target is below its reach (the largest support
/// half-width of its corner nodes, [`element_reach`]), or it is within `STOP_HOPS` face hops
/// of the target. Unlike a fixed ring count this follows supports of any size (theory §2.6:
/// the 2-ring misses nodes in 2:1 meshes); the brute-force tests confirm completeness.
pub const STOP_HOPS: u32 = 1;

/// Largest support half-width (two knot intervals, units) of the corner nodes of each
/// element, as seen from that element.
pub(crate) fn element_reach(
    corners: &[[(u32, Xform); 8]],
    nodes: &[Node],
    intervals: &[KnotIntervals],
    irregular: &IntMap<(u32, u32), KnotIntervals>,
) -> Vec<i64> {
    crate::par::map_range(corners.len(), |g| {
        corners[g]
            .iter()
            .map(|&(node, _)| {
                let iv = if nodes[node as usize].kind.is_irregular() {
                    irregular[&(node, g as u32)]
                } else {
                    intervals[node as usize]
                };
                iv.iter()
                    .map(|r| (r[0] + r[1]).max(r[2] + r[3]))
                    .max()
                    .unwrap_or(0)
            })
            .max()
            .unwrap_or(0)
    })
}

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
    /// Reach per element ([`element_reach`]).
    pub reach: &'a [i64],
    /// The per-chart views (for rejecting wrapped-around images).
    pub views: &'a Views,
    /// Cube side N in units.
    pub side: i64,
    /// Pillow thickness c in units.
    pub c: i64,
}

/// Whether the open box `(lo, hi)` (any view frame) meets the region where no unfolding of the
/// T-mesh has material: points whose outward offsets from the cube are, axis by axis, either 0
/// or larger than the pillow thickness c, at least one larger. Real elements lie in the cube or
/// in a slab (one offset in (0, c]); the unfolded neighbours across a crease (the "plates"
/// beside a slab) keep their thickness offset in (0, c]; the missing quadrant beyond an
/// extraordinary edge at offsets > c on both sides has nothing. An image there was reached by
/// a path winding around an extraordinary edge or corner (for instance cube → slab −y →
/// crease → slab −x → cube draws the cube rotated by 90° below slab −y, where it overlaps
/// nothing because the slab is thin).
fn beyond_pillow(lo: [i64; 3], hi: [i64; 3], n: i64, c: i64) -> bool {
    let mut any_big = false;
    for k in 0..3 {
        let zero = lo[k] < n && 0 < hi[k];
        let big = lo[k] < -c || hi[k] > n + c;
        if !(zero || big) {
            return false;
        }
        any_big |= big;
    }
    any_big
}

/// Whether `xf` (element chart → target frame) draws an element of `chart` where some
/// unfolding of the T-mesh puts it: where it is (identity), or, for a slab element, unfolded
/// once across one of the 4 creases of its slab (beside the neighbouring slab). Every view
/// draws the whole cube at the identity, so a cube element under any other map is the cube
/// drawn a second time, and a slab element under a composition of several creases went
/// around a cube corner: such a path wound around an extraordinary edge or corner. (With a
/// cube element as thin as c, a wound image can sit exactly where a crease plate would, so
/// the region tests of [`wrapped_image`] cannot see it.)
fn unfolding_map(chart: Chart, xf: &Xform, n: i64) -> bool {
    if xf.is_identity() {
        return true;
    }
    let Chart::Slab(face) = chart else {
        return false;
    };
    CubeFace::ALL
        .iter()
        .filter(|g| g.axis() != face.axis())
        .any(|&g| crease_xform(face, g, n) == *xf)
}

/// Whether the image `(g, xf)` of an element, drawn in the target chart's view, overlaps
/// (open interiors) any element image of that view other than itself: such an image was
/// reached by a path winding around an extraordinary edge and lies on top of the real mesh,
/// so it is not a valid placement; so was an image beyond the pillow layer
/// ([`beyond_pillow`]). Images in the "missing quadrants" (no real element) are the genuine
/// holonomy ambiguity and are kept.
fn wrapped_image(
    view: &super::index::View,
    g: u32,
    xf: &Xform,
    box_: (&[i64; 3], &[i64; 3]),
    (n, c): (i64, i64),
    cand: &mut Vec<u32>,
) -> bool {
    let (lo, hi) = xf.apply_box(*box_.0, *box_.1);
    if beyond_pillow(lo, hi, n, c) {
        return true;
    }
    view.index.box_candidates(lo, hi, cand);
    cand.iter().any(|&c| {
        let b = view.index.get(c);
        let overlaps = (0..3).all(|k| b.lo[k] < hi[k] && lo[k] < b.hi[k]);
        let im = view.images[c as usize];
        overlaps && !(im.elem == g && im.xf == *xf)
    })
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
    knots: [[i64; 5]; 3],
}

fn is_active(knots: &[[i64; 5]; 3], e: &PlacedElement) -> bool {
    (0..3).all(|k| knots[k][0] < e.hi[k] && e.lo[k] < knots[k][4])
}

/// Small per-search table of the distinct frame maps met (a handful per element).
#[derive(Default)]
struct XformTable(Vec<Xform>);

impl XformTable {
    fn id(&mut self, xf: Xform) -> u64 {
        match self.0.iter().position(|x| *x == xf) {
            Some(i) => i as u64,
            None => {
                self.0.push(xf);
                (self.0.len() - 1) as u64
            }
        }
    }
}

/// A candidate image of a node: node, distance of the image to the element, best path, map,
/// knots.
type NodeImage = (u32, i64, PathKey, Xform, [[i64; 5]; 3]);

/// IEN of element `target`, sorted by node id, and the holonomy flags found on the way.
pub(crate) fn element_ien(target: usize, ctx: &IenCtx<'_>) -> (Vec<IenEntry>, Vec<HolonomyFlag>) {
    let e = &ctx.elements[target];
    let mut xforms = XformTable::default();
    let key_of = |elem: u32, xid: u64| (u64::from(elem) << 16) | xid;
    let mut heap: BinaryHeap<Reverse<(i64, u32, u32, u64)>> = BinaryHeap::new();
    let mut seen: IntSet<u64> = IntSet::default();
    let mut cands: IntMap<u64, Candidate> = IntMap::default();
    let id0 = xforms.id(Xform::IDENTITY);
    heap.push(Reverse((0, 0, target as u32, id0)));
    seen.insert(key_of(target as u32, id0));
    let view = ctx.views.of(e.chart);
    let outer = outer_plane(e.chart, ctx.side, ctx.c);
    let mut cand = Vec::new();
    while let Some(Reverse((d, hops, g, xid))) = heap.pop() {
        let xf = xforms.0[xid as usize];
        let ge = &ctx.elements[g as usize];
        if !xf.is_identity() && !unfolding_map(ge.chart, &xf, ctx.side) {
            continue;
        }
        if !xf.is_identity()
            && wrapped_image(view, g, &xf, (&ge.lo, &ge.hi), (ctx.side, ctx.c), &mut cand)
        {
            continue;
        }
        let key: PathKey = (ge.chart != e.chart, d, hops, g);
        let mut any_active = false;
        for &(node, node_to_g) in &ctx.nodes.corners[g as usize] {
            let node_xf = xf.compose(&node_to_g);
            let knots = clamp_to_boundary(function_knots(node, node_xf, g, &xf, ctx), outer);
            if !is_active(&knots, e) {
                continue;
            }
            any_active = true;
            let nid = if node_to_g.is_identity() {
                xid
            } else {
                xforms.id(node_xf)
            };
            let c = cands
                .entry(key_of(node, nid))
                .or_insert(Candidate { key, knots });
            if key < c.key {
                *c = Candidate { key, knots };
            }
        }
        if !any_active && hops >= STOP_HOPS && d >= ctx.reach[g as usize] {
            continue;
        }
        for nb in &ctx.adjacency[g as usize] {
            let (xf2, xid2) = if nb.xf.is_identity() {
                (xf, xid)
            } else {
                let x = xf.compose(&nb.xf);
                (x, xforms.id(x))
            };
            let k2 = key_of(nb.elem, xid2);
            if seen.insert(k2) {
                let f = &ctx.elements[nb.elem as usize];
                let (lo, hi) = xf2.apply_box(f.lo, f.hi);
                heap.push(Reverse((dist_inf(lo, hi, e), hops + 1, nb.elem, xid2)));
            }
        }
    }
    // Per node: every distinct active map with its best path; keep the best path (own chart
    // first, then nearest, then fewest hops), then the map itself; flag the others.
    let mut per_node: Vec<NodeImage> = cands
        .into_iter()
        .map(|(k, c)| {
            let n = (k >> 16) as u32;
            let x = xforms.0[(k & 0xffff) as usize];
            let t = x.apply(ctx.nodes.nodes[n as usize].position);
            (n, dist_inf(t, t, e), c.key, x, c.knots)
        })
        .collect();
    per_node.sort_unstable_by_key(|&(n, dn, key, x, _)| (n, key, dn, x));
    let mut ien: Vec<IenEntry> = Vec::new();
    let mut flags = Vec::new();
    for (node, _, _, node_xf, knots) in per_node {
        match ien.last() {
            Some(k) if k.node == node => flags.push(HolonomyFlag {
                element: target as u32,
                node,
                xforms: [k.xform, node_xf],
            }),
            _ => ien.push(IenEntry {
                node,
                knots,
                xform: node_xf,
            }),
        }
    }
    (ien, flags)
}

/// The outer boundary plane of a slab chart: (normal axis, plane, whether the solid lies
/// below it); `None` for the cube chart.
fn outer_plane(chart: Chart, n: i64, c: i64) -> Option<(usize, i64, bool)> {
    match chart {
        Chart::Cube => None,
        Chart::Slab(face) if face.side() == 1 => Some((face.axis(), n + c, true)),
        Chart::Slab(face) => Some((face.axis(), -c, false)),
    }
}

/// The B0 boundary convention (theory §2.4) in a slab element: knots beyond the outer
/// boundary plane are set onto it (a ray leaving the domain gets zero intervals). The ray
/// rule already gives this for every support it builds inside the slab; the mirror rule at an
/// extraordinary edge builds supports in the missing quadrant beyond the edge, which reach
/// through the adjacent slab past its outer face when seen from there. Unclamped, such a
/// function would not vanish on the boundary, and neither would the Bézier weights of the
/// boundary face (no removable 0/0, no VTK form). Clamped, every active function of a slab
/// element vanishes on its outer face; the two sides of the slab's inner faces then see
/// different knots for that function, which the reconciliation measures like any conflict.
fn clamp_to_boundary(mut knots: [[i64; 5]; 3], outer: Option<(usize, i64, bool)>) -> [[i64; 5]; 3] {
    if let Some((a, b, below)) = outer {
        for v in &mut knots[a] {
            *v = if below { (*v).min(b) } else { (*v).max(b) };
        }
    }
    knots
}

fn function_knots(
    node: u32,
    node_xf: Xform,
    via: u32,
    via_xf: &Xform,
    ctx: &IenCtx<'_>,
) -> [[i64; 5]; 3] {
    let nd: &Node = &ctx.nodes.nodes[node as usize];
    let t = node_xf.apply(nd.position);
    let iv = if nd.kind.is_irregular() {
        let own = ctx
            .irregular
            .get(&(node, via))
            .expect("invariant: EN/PEN intervals exist for every corner element");
        via_xf.map_intervals(*own)
    } else {
        node_xf.map_intervals(ctx.intervals[node as usize])
    };
    std::array::from_fn(|k| knots_from_intervals(t[k], iv[k]))
}
