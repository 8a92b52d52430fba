//! From the leaves of a strongly balanced octree to the T-mesh: nodes, elements, faces,
//! edges, hanging nodes and node kinds (Definitions 3.1–3.2).

use smallvec::SmallVec;

use super::key::{morton3, CellKey};
use super::tree::Octree;
use crate::components::{EdgeCell, FaceCell, NodeKind};
use crate::math::cube::{CubeFace, CORNERS, EDGES};
use crate::par;

/// Sorted integer node keys with a binary-search lookup (Morton order).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NodeLookup {
    codes: Vec<u64>,
}

impl NodeLookup {
    /// A lookup over keys already sorted by Morton code and free of duplicates.
    pub fn new(sorted_keys: &[[u32; 3]]) -> NodeLookup {
        NodeLookup {
            codes: sorted_keys.iter().map(|&k| morton3(k)).collect(),
        }
    }

    /// Index of node `key`.
    pub fn index(&self, key: [u32; 3]) -> Option<u32> {
        self.codes
            .binary_search(&morton3(key))
            .ok()
            .map(|i| i as u32)
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.codes.len()
    }

    /// Whether there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }
}

/// An element (leaf) by node indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ElementTopo {
    /// Corner nodes in `CORNERS` order.
    pub corners: [u32; 8],
    /// Midpoint node per edge (`EDGES` order), where one exists.
    pub edge_hanging: [Option<u32>; 12],
    /// Centre node per face (`CubeFace::ALL` order), where one exists.
    pub face_hanging: [Option<u32>; 6],
}

/// An elementary face by node and element indices (see `components::face`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FaceTopo {
    /// Geometry.
    pub cell: FaceCell,
    /// Corners, counter-clockwise seen from +axis.
    pub nodes: [u32; 4],
    /// Element below and above along the axis.
    pub elements: [Option<u32>; 2],
    /// Midpoint node per side.
    pub hanging: [Option<u32>; 4],
    /// The cube face, for faces on ∂\[0,1\]³.
    pub boundary: Option<CubeFace>,
}

/// An elementary edge by node indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EdgeTopo {
    /// Geometry.
    pub cell: EdgeCell,
    /// Lower and upper end.
    pub nodes: [u32; 2],
}

/// The T-mesh of an octree, by indices (no entities yet). Every list is in stable order:
/// leaves by [`CellKey::sort_key`], nodes by Morton code, faces and edges by the Morton code
/// of their origin, then axis, then size.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// The leaves (one element each).
    pub leaves: Vec<CellKey>,
    /// Integer node keys.
    pub nodes: Vec<[u32; 3]>,
    /// Lookup into `nodes`.
    pub lookup: NodeLookup,
    /// Kind per node (`Regular`, `EdgeTJunction` or `FaceTJunction`).
    pub node_kind: Vec<NodeKind>,
    /// Per node: the elements (indices into `leaves`) in whose edge or face interior it lies.
    pub hanging_on: Vec<SmallVec<[u32; 3]>>,
    /// Per leaf.
    pub elements: Vec<ElementTopo>,
    /// Elementary faces.
    pub faces: Vec<FaceTopo>,
    /// Elementary edges.
    pub edges: Vec<EdgeTopo>,
}

/// The in-plane axes of a face with normal `axis`: (axis+1) % 3 and (axis+2) % 3.
pub fn plane_axes(axis: usize) -> [usize; 2] {
    [(axis + 1) % 3, (axis + 2) % 3]
}

/// Integer position of corner `c` of a cell.
fn corner_key(origin: [u32; 3], size: u32, c: [u8; 3]) -> [u32; 3] {
    [
        origin[0] + size * u32::from(c[0]),
        origin[1] + size * u32::from(c[1]),
        origin[2] + size * u32::from(c[2]),
    ]
}

fn midpoint(a: [u32; 3], b: [u32; 3]) -> [u32; 3] {
    [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2]
}

/// The four corners of a square with normal `axis`, side `size`, minimum corner `origin`,
/// counter-clockwise seen from +axis.
pub fn square_corners(axis: usize, origin: [u32; 3], size: u32) -> [[u32; 3]; 4] {
    let [u, v] = plane_axes(axis);
    let mut out = [origin; 4];
    out[1][u] += size;
    out[2][u] += size;
    out[2][v] += size;
    out[3][v] += size;
    out
}

impl Topology {
    /// Builds the T-mesh of a (strongly balanced) octree.
    pub fn build(tree: &Octree) -> Topology {
        let leaves = tree.sorted_leaves();
        let mut nodes: Vec<[u32; 3]> = leaves
            .iter()
            .flat_map(|leaf| {
                let (o, s) = (leaf.origin(), leaf.size());
                CORNERS.map(|c| corner_key(o, s, c))
            })
            .collect();
        nodes.sort_unstable_by_key(|&k| morton3(k));
        nodes.dedup();
        let lookup = NodeLookup::new(&nodes);
        let node = |k: [u32; 3]| lookup.index(k);
        let corner = |k: [u32; 3]| node(k).expect("invariant: leaf corners are nodes");

        let elements = par::map(&leaves, |leaf| {
            let (o, s) = (leaf.origin(), leaf.size());
            let keys = CORNERS.map(|c| corner_key(o, s, c));
            // A leaf of one unit (level MAX_LEVEL) has no midpoints: the integer "midpoint"
            // would be its own corner.
            let splittable = s > 1;
            let edge_hanging = EDGES.map(|[a, b]| {
                node(midpoint(keys[a as usize], keys[b as usize])).filter(|_| splittable)
            });
            let face_hanging = CubeFace::ALL.map(|f| {
                let c = f.corners();
                node(midpoint(keys[c[0] as usize], keys[c[2] as usize])).filter(|_| splittable)
            });
            ElementTopo {
                corners: keys.map(corner),
                edge_hanging,
                face_hanging,
            }
        });

        let mut node_kind = vec![NodeKind::Regular; nodes.len()];
        let mut hanging_on: Vec<SmallVec<[u32; 3]>> = vec![SmallVec::new(); nodes.len()];
        for (e, elem) in elements.iter().enumerate() {
            for n in elem.edge_hanging.iter().flatten() {
                node_kind[*n as usize] = NodeKind::EdgeTJunction;
                hanging_on[*n as usize].push(e as u32);
            }
            for n in elem.face_hanging.iter().flatten() {
                node_kind[*n as usize] = NodeKind::FaceTJunction;
                hanging_on[*n as usize].push(e as u32);
            }
        }

        let element_index = |k: CellKey| {
            leaves
                .binary_search_by_key(&k.sort_key(), |l| l.sort_key())
                .ok()
                .map(|i| i as u32)
        };
        let per_leaf_faces = par::map_range(leaves.len(), |e| {
            let leaf = leaves[e];
            let mut out: SmallVec<[FaceTopo; 6]> = SmallVec::new();
            for f in CubeFace::ALL {
                let (axis, side) = (f.axis(), f.side());
                let mut d = [0i32; 3];
                d[axis] = if side == 1 { 1 } else { -1 };
                let this = Some(e as u32);
                let (other, boundary) = match leaf.neighbour(d) {
                    None => (None, Some(f)),
                    Some(n) => match tree.covering_leaf(n) {
                        // A finer neighbour: its faces are the elementary ones.
                        None => continue,
                        Some(c) if c.level == leaf.level && side == 0 => continue,
                        Some(c) => (element_index(c), None),
                    },
                };
                let mut origin = leaf.origin();
                origin[axis] += leaf.size() * u32::from(side);
                let keys = square_corners(axis, origin, leaf.size());
                let elements = if side == 1 {
                    [this, other]
                } else {
                    [other, this]
                };
                out.push(FaceTopo {
                    cell: FaceCell {
                        axis: axis as u8,
                        level: leaf.level,
                        origin,
                    },
                    nodes: keys.map(corner),
                    elements,
                    hanging: [0, 1, 2, 3].map(|k| {
                        node(midpoint(keys[k], keys[(k + 1) % 4])).filter(|_| leaf.size() > 1)
                    }),
                    boundary,
                });
            }
            out
        });
        let mut faces: Vec<FaceTopo> = per_leaf_faces.into_iter().flatten().collect();
        faces.sort_unstable_by_key(|f| (morton3(f.cell.origin), f.cell.axis, f.cell.level));

        let per_leaf_edges = par::map(&elements, |elem| {
            let mut out: SmallVec<[EdgeCell; 24]> = SmallVec::new();
            for (k, [a, b]) in EDGES.iter().enumerate() {
                let (p, q) = (
                    nodes[elem.corners[*a as usize] as usize],
                    nodes[elem.corners[*b as usize] as usize],
                );
                let axis = (0..3).find(|&i| p[i] != q[i]).unwrap_or(0);
                let length = q[axis] - p[axis];
                if elem.edge_hanging[k].is_some() {
                    let m = midpoint(p, q);
                    out.push(EdgeCell {
                        axis: axis as u8,
                        origin: p,
                        length: length / 2,
                    });
                    out.push(EdgeCell {
                        axis: axis as u8,
                        origin: m,
                        length: length / 2,
                    });
                } else {
                    out.push(EdgeCell {
                        axis: axis as u8,
                        origin: p,
                        length,
                    });
                }
            }
            out
        });
        let mut edge_cells: Vec<EdgeCell> = per_leaf_edges.into_iter().flatten().collect();
        edge_cells.sort_unstable_by_key(|c| (morton3(c.origin), c.axis, c.length));
        edge_cells.dedup();
        let edges = par::map(&edge_cells, |&cell| {
            let mut end = cell.origin;
            end[cell.axis as usize] += cell.length;
            EdgeTopo {
                cell,
                nodes: [corner(cell.origin), corner(end)],
            }
        });

        Topology {
            leaves,
            nodes,
            lookup,
            node_kind,
            hanging_on,
            elements,
            faces,
            edges,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::components::UNIT;

    #[test]
    fn two_level_example_classifies_t_junctions() {
        // Level 1, then the corner cell [0,½]³ split: 27 + 19 nodes. Of the 12 edge midpoints
        // of [0,½]³, the 9 on edges shared with coarse leaves are edge T-junctions (the 3
        // along the cube edges through the origin are not); of the 6 face centres, the 3 on
        // the planes x,y,z = ½ are face T-junctions.
        let mut tree = Octree::uniform(1);
        tree.refine(&[CellKey {
            level: 1,
            ijk: [0, 0, 0],
        }]);
        let topo = Topology::build(&tree);
        assert_eq!(topo.leaves.len(), 15);
        assert_eq!(topo.nodes.len(), 46);
        let count = |k: NodeKind| topo.node_kind.iter().filter(|&&x| x == k).count();
        assert_eq!(count(NodeKind::EdgeTJunction), 9);
        assert_eq!(count(NodeKind::FaceTJunction), 3);
        assert_eq!(count(NodeKind::Regular), 34);
        let q = UNIT / 4;
        let h = UNIT / 2;
        // (¼,½,0): midpoint of the coarse edges of (1,[0,1,0]) ... shared by 2 coarse leaves
        // (z = 0 is the boundary), so it hangs on both.
        let n = topo.lookup.index([q, h, 0]).map(|i| i as usize);
        assert_eq!(n.map(|i| topo.node_kind[i]), Some(NodeKind::EdgeTJunction));
        assert_eq!(n.map(|i| topo.hanging_on[i].len()), Some(1));
        // (¼,½,¼): midpoint of an interior edge, around which 3 coarse leaves sit.
        let n = topo.lookup.index([q, h, q]).map(|i| i as usize);
        assert_eq!(n.map(|i| topo.node_kind[i]), Some(NodeKind::FaceTJunction));
        let n = topo.lookup.index([q, h, h]).map(|i| i as usize);
        assert_eq!(n.map(|i| topo.hanging_on[i].len()), Some(3));
        // (0,¼,0) lies on a cube edge, inside the refined cell only: regular.
        let n = topo.lookup.index([0, q, 0]).map(|i| i as usize);
        assert_eq!(n.map(|i| topo.node_kind[i]), Some(NodeKind::Regular));
        // Faces: 15 leaves · 6 = 90 leaf faces; the 3 coarse faces next to [0,½]³ become
        // 12 elementary ones, interior faces are shared.
        let boundary = topo.faces.iter().filter(|f| f.boundary.is_some()).count();
        assert_eq!(boundary, 6 * 4 - 3 + 3 * 4);
        for f in &topo.faces {
            assert_eq!(f.boundary.is_some(), f.elements.iter().any(Option::is_none));
        }
    }
}
