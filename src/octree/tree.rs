//! The leaf set of an octree of the unit cube, refinement and strong 2:1 balance.

use std::collections::HashSet;

use super::key::{CellKey, NEIGHBOUR_OFFSETS};

/// The leaves of an octree of \[0,1\]³ (a dyadic tiling). Lookup only; [`Octree::sorted_leaves`]
/// gives the stable order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Octree {
    leaves: HashSet<CellKey>,
}

impl Octree {
    /// The uniform octree with 8^level leaves.
    pub fn uniform(level: u8) -> Octree {
        let mut tree = Octree {
            leaves: HashSet::from([CellKey::ROOT]),
        };
        for _ in 0..level {
            for leaf in tree.sorted_leaves() {
                tree.split(leaf);
            }
        }
        tree
    }

    /// The octree in which every cell of `leaves` is a leaf or subdivided: each cell's
    /// ancestors are split (cells of a tiling give exactly that tiling).
    pub fn from_leaves(leaves: impl IntoIterator<Item = CellKey>) -> Octree {
        let mut tree = Octree::uniform(0);
        for key in leaves {
            for level in 0..key.level {
                tree.split(key.ancestor(level));
            }
        }
        tree
    }

    /// Number of leaves.
    pub fn len(&self) -> usize {
        self.leaves.len()
    }

    /// Never true (an octree has at least the root).
    pub fn is_empty(&self) -> bool {
        self.leaves.is_empty()
    }

    /// Whether `key` is a leaf.
    pub fn is_leaf(&self, key: CellKey) -> bool {
        self.leaves.contains(&key)
    }

    /// Replaces leaf `key` by its eight children; false (and no change) if it is not a leaf.
    pub fn split(&mut self, key: CellKey) -> bool {
        if !self.leaves.remove(&key) {
            return false;
        }
        self.leaves.extend(key.children());
        true
    }

    /// The leaf that contains cell `key` (the cell itself or an ancestor), if `key` is not
    /// subdivided further.
    pub fn covering_leaf(&self, key: CellKey) -> Option<CellKey> {
        (0..=key.level)
            .rev()
            .map(|level| key.ancestor(level))
            .find(|k| self.leaves.contains(k))
    }

    /// The leaves in stable order (see [`CellKey::sort_key`]).
    pub fn sorted_leaves(&self) -> Vec<CellKey> {
        let mut out: Vec<CellKey> = self.leaves.iter().copied().collect();
        out.sort_unstable_by_key(|k| k.sort_key());
        out
    }

    /// Splits every leaf of `marks` (those that are still leaves), then restores strong
    /// balance. Returns the number of leaves split in total (marks plus balance splits).
    pub fn refine(&mut self, marks: &[CellKey]) -> usize {
        let mut queue = Vec::new();
        let mut n_split = 0;
        for &m in marks {
            if self.split(m) {
                n_split += 1;
                queue.extend(m.children());
            }
        }
        n_split + self.balance_from(queue)
    }

    /// Restores strong 2:1 balance (face, edge and vertex neighbours, tspline-theory.md A.1)
    /// starting from the leaves in `queue`: every leaf whose 26-neighbourhood meets a leaf
    /// two or more levels coarser splits that leaf, and the children are checked in turn.
    /// The result is the unique coarsest balanced refinement. Returns the number of splits.
    pub fn balance_from(&mut self, mut queue: Vec<CellKey>) -> usize {
        let mut n_split = 0;
        while let Some(leaf) = queue.pop() {
            if leaf.level < 2 || !self.leaves.contains(&leaf) {
                continue;
            }
            for d in NEIGHBOUR_OFFSETS {
                let Some(n) = leaf.neighbour(d) else { continue };
                // Only leaves at least two levels coarser violate balance.
                let mut coarse = n.ancestor(leaf.level - 2);
                loop {
                    if self.leaves.contains(&coarse) {
                        self.split(coarse);
                        n_split += 1;
                        queue.extend(coarse.children());
                        // The children may still be too coarse for `leaf`.
                        coarse = n.ancestor(coarse.level + 1);
                        if coarse.level + 1 >= leaf.level {
                            break;
                        }
                    } else if coarse.level == 0 {
                        break;
                    } else {
                        coarse = coarse.parent();
                    }
                }
            }
        }
        n_split
    }

    /// Restores strong balance over the whole tree.
    pub fn balance(&mut self) -> usize {
        let all = self.sorted_leaves();
        self.balance_from(all)
    }

    /// Whether every leaf's 26 neighbours are covered by leaves at most one level coarser.
    pub fn is_strongly_balanced(&self) -> bool {
        self.leaves.iter().all(|&leaf| {
            NEIGHBOUR_OFFSETS.iter().all(|&d| {
                leaf.neighbour(d)
                    .and_then(|n| self.covering_leaf(n))
                    .is_none_or(|c| c.level + 1 >= leaf.level)
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn histogram(tree: &Octree) -> Vec<usize> {
        let leaves = tree.sorted_leaves();
        let max = leaves.iter().map(|k| k.level).max().unwrap_or(0);
        (0..=max)
            .map(|l| leaves.iter().filter(|k| k.level == l).count())
            .collect()
    }

    fn key(level: u8, ijk: [u32; 3]) -> CellKey {
        CellKey { level, ijk }
    }

    #[test]
    fn uniform_has_eight_to_the_level_leaves() {
        assert_eq!(Octree::uniform(0).len(), 1);
        assert_eq!(Octree::uniform(3).len(), 512);
        assert!(Octree::uniform(3).is_strongly_balanced());
    }

    #[test]
    fn corner_refinement_needs_no_balance_splits_until_two_levels_meet() {
        let mut tree = Octree::uniform(1);
        assert_eq!(tree.refine(&[key(1, [0, 0, 0])]), 1);
        assert_eq!(tree.len(), 15);
        // The corner cell of the corner cell: its neighbours are all level 2, fine.
        assert_eq!(tree.refine(&[key(2, [0, 0, 0])]), 1);
        assert_eq!(tree.len(), 22);
        assert_eq!(histogram(&tree), vec![0, 7, 7, 8]);
        assert!(tree.is_strongly_balanced());
    }

    #[test]
    fn a_vertex_neighbour_two_levels_finer_forces_splits() {
        // Refining cell (3,[1,1,1]) puts level-4 cells at the corner point (¼,¼,¼), which
        // touches all 7 level-2 siblings only through faces, edges and that vertex; they
        // split, and the new level-3 cells at (½,½,½) split all 7 level-1 cells. Face balance
        // alone would split only the 3 face neighbours of each.
        let mut tree = Octree::uniform(1);
        tree.refine(&[key(1, [0, 0, 0])]);
        tree.refine(&[key(2, [0, 0, 0])]);
        let n_split = tree.refine(&[key(3, [1, 1, 1])]);
        assert_eq!(n_split, 1 + 7 + 7);
        assert_eq!(histogram(&tree), vec![0, 0, 56, 63, 8]);
        assert_eq!(tree.len(), 127);
        assert!(tree.is_strongly_balanced());
    }

    #[test]
    fn an_unbalanced_tree_is_detected_and_repaired() {
        let mut tree = Octree::uniform(1);
        tree.split(key(1, [1, 1, 1]));
        tree.split(key(2, [2, 2, 2]));
        // Level 3 next to the level-1 cell (1,[0,0,0]) across the vertex (½,½,½).
        assert!(!tree.is_strongly_balanced());
        assert_eq!(tree.balance(), 7);
        assert!(tree.is_strongly_balanced());
        assert_eq!(histogram(&tree), vec![0, 0, 7 * 8 + 7, 8]);
    }
}
