//! Physical coordinates of interior nodes (§3.2, Fig. 6), evaluated coarse to fine.
//!
//! Every node that is not a cube corner is created by splitting exactly one kind of cell
//! position of some octree cell at level l: with h = 2^-(l+1) and the node at
//! centre + h·o, o ∈ {-1,0,1}³, the node is an **edge node** (one zero in o; P in Fig. 6),
//! a **face node** (two zeros; Q) or the **body node** (o = 0; M). Cells are processed level
//! by level from the root, so all nodes of coarser grids are final when a cell is split:
//!
//! * interior edge node = (lower end + upper end) / 2;
//! * interior face node = mass centre of the face = mean of its four corners;
//! * interior body node M = weighted average of the mass centres of the 8 children around
//!   it, with equal weights (the children have equal parametric volume). Each child's mass
//!   centre is the mean of its 8 corners, M among them, and M is taken at the fixed point of
//!   that average: M = (Σ corners + 2 Σ edge nodes + 4 Σ face nodes) / 56 over the parent's
//!   8 corners, 12 edge nodes and 6 face nodes (each child holds 7 nodes besides M: 1 corner,
//!   3 edge nodes, 3 face nodes).
//!
//! Boundary nodes (on ∂\[0,1\]³) keep their projected positions and enter the averages. The
//! hanging nodes of the final T-mesh are edge and face nodes too, so an edge T-junction lies
//! on the straight line of its coarse edge and a face T-junction at its face's mass centre.

use std::collections::HashSet;

use glam::DVec3;

use super::key::CellKey;
use super::topology::NodeLookup;
use crate::components::BoundaryFlags;
use crate::par;

/// The internal (split) cells of an octree with these leaves, grouped by level and sorted.
pub fn internal_cells(leaves: &[CellKey]) -> Vec<Vec<CellKey>> {
    let mut seen: HashSet<CellKey> = HashSet::new();
    for leaf in leaves {
        let mut k = *leaf;
        while k.level > 0 {
            k = k.parent();
            if !seen.insert(k) {
                break;
            }
        }
    }
    let max = leaves.iter().map(|k| k.level).max().unwrap_or(0);
    let mut by_level: Vec<Vec<CellKey>> = vec![Vec::new(); usize::from(max)];
    for k in seen {
        by_level[usize::from(k.level)].push(k);
    }
    for level in &mut by_level {
        level.sort_unstable_by_key(|k| k.sort_key());
    }
    by_level
}

fn offset(centre: [u32; 3], h: u32, o: [i32; 3]) -> [u32; 3] {
    [0, 1, 2].map(|a| (i64::from(centre[a]) + i64::from(o[a]) * i64::from(h)) as u32)
}

const OFFSETS: [[i32; 3]; 27] = {
    let mut out = [[0i32; 3]; 27];
    let mut i = 0;
    while i < 27 {
        out[i] = [
            (i % 3) as i32 - 1,
            ((i / 3) % 3) as i32 - 1,
            (i / 9) as i32 - 1,
        ];
        i += 1;
    }
    out
};

fn zeros(o: [i32; 3]) -> usize {
    o.iter().filter(|&&x| x == 0).count()
}

/// Sets the physical coordinates of every interior node (see the module docs); boundary
/// nodes (non-empty flags) are read, never written. `positions` and `flags` are indexed like
/// `lookup`. Deterministic: each level computes in parallel, then applies in cell order.
pub fn relocate_interior(
    leaves: &[CellKey],
    lookup: &NodeLookup,
    flags: &[BoundaryFlags],
    positions: &mut [DVec3],
) {
    let index = |k: [u32; 3]| {
        lookup
            .index(k)
            .expect("invariant: every node of a split cell is a T-mesh node") as usize
    };
    for cells in internal_cells(leaves) {
        let h_of = |cell: &CellKey| cell.size() / 2;
        let centre_of = |cell: &CellKey| cell.origin().map(|v| v + cell.size() / 2);
        // Edge and face nodes: they read only the cell's (coarser) grid nodes.
        let current: &[DVec3] = positions;
        let updates = par::map(&cells, |cell| {
            let (h, centre) = (h_of(cell), centre_of(cell));
            let mut out: Vec<(usize, DVec3)> = Vec::with_capacity(18);
            for o in OFFSETS {
                let z = zeros(o);
                if z == 0 || z == 3 {
                    continue;
                }
                let node = offset(centre, h, o);
                let n = index(node);
                if !flags[n].is_empty() {
                    continue;
                }
                let mut zero_axes = (0..3).filter(|&a| o[a] == 0);
                let p = if z == 1 {
                    let a = zero_axes.next().unwrap_or(0);
                    let (mut lo, mut hi) = (node, node);
                    lo[a] -= h;
                    hi[a] += h;
                    (current[index(lo)] + current[index(hi)]) * 0.5
                } else {
                    let u = zero_axes.next().unwrap_or(0);
                    let v = zero_axes.next().unwrap_or(0);
                    let corner = |su: i64, sv: i64| {
                        let mut k = node;
                        k[u] = (i64::from(k[u]) + su * i64::from(h)) as u32;
                        k[v] = (i64::from(k[v]) + sv * i64::from(h)) as u32;
                        current[index(k)]
                    };
                    (corner(-1, -1) + corner(1, -1) + corner(1, 1) + corner(-1, 1)) * 0.25
                };
                out.push((n, p));
            }
            out
        });
        for (n, p) in updates.into_iter().flatten() {
            positions[n] = p;
        }
        // Body nodes: read the edge and face nodes just set.
        let current: &[DVec3] = positions;
        let bodies = par::map(&cells, |cell| {
            let (h, centre) = (h_of(cell), centre_of(cell));
            let n = index(centre);
            if !flags[n].is_empty() {
                return None;
            }
            let mut sums = [DVec3::ZERO; 3];
            for o in OFFSETS {
                let z = zeros(o);
                if z < 3 {
                    sums[z] += current[index(offset(centre, h, o))];
                }
            }
            Some((n, (sums[0] + 2.0 * sums[1] + 4.0 * sums[2]) / 56.0))
        });
        for (n, p) in bodies.into_iter().flatten() {
            positions[n] = p;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::octree::{Octree, Topology};

    #[test]
    fn an_affine_boundary_gives_an_affine_interior() {
        // Boundary nodes at an affine image of their parameters: every interior rule is
        // exact for affine maps, so interior nodes land at the same affine image.
        let affine = |p: DVec3| DVec3::new(2.0 * p.x + 0.5 * p.y, 3.0 * p.y, p.z - p.x) + 1.0;
        let mut tree = Octree::uniform(1);
        tree.refine(&[CellKey {
            level: 1,
            ijk: [1, 0, 1],
        }]);
        tree.refine(&[CellKey {
            level: 2,
            ijk: [2, 1, 2],
        }]);
        let topo = Topology::build(&tree);
        let param = |k: [u32; 3]| {
            DVec3::from_array(k.map(|v| f64::from(v) / f64::from(crate::components::UNIT)))
        };
        let flags: Vec<BoundaryFlags> = topo
            .nodes
            .iter()
            .map(|&k| BoundaryFlags::of_key(k))
            .collect();
        let mut positions: Vec<DVec3> = topo
            .nodes
            .iter()
            .zip(&flags)
            .map(|(&k, f)| {
                if f.is_empty() {
                    DVec3::splat(f64::NAN)
                } else {
                    affine(param(k))
                }
            })
            .collect();
        relocate_interior(&topo.leaves, &topo.lookup, &flags, &mut positions);
        for (k, p) in topo.nodes.iter().zip(&positions) {
            assert!((*p - affine(param(*k))).length() < 1e-14, "{k:?}: {p}");
        }
    }
}
