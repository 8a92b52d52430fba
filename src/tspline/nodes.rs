//! T-mesh nodes of a placement and their kinds (paper §2, theory §1.1 and §1.3).

use super::index::{IntMap, Views};
use super::placement::{canonical, Chart, Placement};
use super::xform::Xform;
pub use crate::components::NodeKind;

/// One node: identity = canonical (chart, integer position).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Node {
    /// Canonical chart: the cube for every octree node (including the cube surface), the
    /// lowest-index slab for pillow nodes on a crease.
    pub chart: Chart,
    /// Position in that chart, in units of 2^-lmax.
    pub position: [i64; 3],
    /// Node kind.
    pub kind: NodeKind,
    /// Whether the node lies on the boundary of the solid (the slabs' outer faces).
    pub on_boundary: bool,
}

/// Number of coordinates of an own-chart point equal to 0 or N.
pub(crate) fn n_extreme(p: [i64; 3], n: i64) -> usize {
    p.iter().filter(|&&v| v == 0 || v == n).count()
}

/// Whether an own-chart point lies on an extraordinary edge (one of the 12 closed cube edges
/// or one of the 8 corner columns A–A'), and if so the axis along which it is regular (the
/// cube-edge direction for interior cube-edge points, none at corners and on columns).
pub(crate) fn irregular_point(p: [i64; 3], n: i64) -> Option<Option<usize>> {
    if n_extreme(p, n) < 2 {
        return None;
    }
    let inside = p.iter().all(|&v| (0..=n).contains(&v));
    if inside && n_extreme(p, n) == 2 {
        Some((0..3).find(|&k| p[k] != 0 && p[k] != n))
    } else {
        Some(None)
    }
}

/// Nodes and the element → node incidence.
pub(crate) struct NodeTable {
    pub nodes: Vec<Node>,
    /// Per element, per VTK corner: node id and the map node chart → element chart.
    pub corners: Vec<[(u32, Xform); 8]>,
}

pub(crate) fn build_nodes(placement: &Placement, views: &Views) -> NodeTable {
    let n = placement.side();
    let els = placement.elements();
    let canon: Vec<[(Chart, [i64; 3], Xform); 8]> = crate::par::map(els, |e| {
        std::array::from_fn(|i| canonical(e.chart, e.corner(i), n))
    });
    let mut keys: Vec<(Chart, [i64; 3])> = canon
        .iter()
        .flat_map(|c| c.iter().map(|&(ch, p, _)| (ch, p)))
        .collect();
    keys.sort_unstable();
    keys.dedup();
    let id: IntMap<(usize, [i64; 3]), u32> = keys
        .iter()
        .enumerate()
        .map(|(i, &(ch, p))| ((ch.index(), p), i as u32))
        .collect();
    let corners = canon
        .iter()
        .map(|c| {
            c.map(|(ch, p, xf)| {
                (
                    *id.get(&(ch.index(), p))
                        .expect("invariant: every corner key was collected"),
                    xf.inverse(),
                )
            })
        })
        .collect();
    let nodes = crate::par::map(&keys, |&(chart, p)| classify(chart, p, placement, views));
    NodeTable { nodes, corners }
}

fn classify(chart: Chart, p: [i64; 3], placement: &Placement, views: &Views) -> Node {
    let n = placement.side();
    let on_boundary = chart != Chart::Cube;
    let ext = n_extreme(p, n);
    let kind = match chart {
        Chart::Cube if ext == 3 => NodeKind::Extraordinary,
        Chart::Cube if ext == 2 => NodeKind::PartialExtraordinary,
        Chart::Slab(_) if ext == 2 => NodeKind::PartialExtraordinary,
        _ => t_junction_kind(chart, p, placement, views),
    };
    Node {
        chart,
        position: p,
        kind,
        on_boundary,
    }
}

fn t_junction_kind(chart: Chart, p: [i64; 3], placement: &Placement, views: &Views) -> NodeKind {
    let view = views.of(chart);
    let mut cand = Vec::new();
    view.index.point_candidates(p, &mut cand);
    let _ = placement;
    let mut kind = NodeKind::Regular;
    for &i in &cand {
        let b = view.index.get(i);
        let at_bound = (0..3)
            .filter(|&k| p[k] == b.lo[k] || p[k] == b.hi[k])
            .count();
        match at_bound {
            1 => return NodeKind::FaceTJunction,
            2 => kind = NodeKind::EdgeTJunction,
            _ => {}
        }
    }
    kind
}
