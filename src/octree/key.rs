//! Dyadic cell keys and Morton codes.

use crate::components::{OctreeCell, MAX_LEVEL, UNIT};

/// An octree cell: `level` and integer position `ijk` in units of its own size 2^-level
/// (each coordinate in `0..2^level`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CellKey {
    /// Octree level (0 = the unit cube).
    pub level: u8,
    /// Position in units of 2^-level.
    pub ijk: [u32; 3],
}

/// Interleaves the low 21 bits of three coordinates (x lowest): a 63-bit Morton code.
pub fn morton3(p: [u32; 3]) -> u64 {
    fn spread(v: u32) -> u64 {
        let mut x = u64::from(v) & 0x1f_ffff;
        x = (x | x << 32) & 0x1f_0000_0000_ffff;
        x = (x | x << 16) & 0x1f_0000_ff00_00ff;
        x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
        x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
        x = (x | x << 2) & 0x1249_2492_4924_9249;
        x
    }
    spread(p[0]) | spread(p[1]) << 1 | spread(p[2]) << 2
}

impl CellKey {
    /// The unit cube.
    pub const ROOT: CellKey = CellKey {
        level: 0,
        ijk: [0; 3],
    };

    /// Edge length in integer units of 2^-MAX_LEVEL.
    pub fn size(self) -> u32 {
        UNIT >> self.level
    }

    /// Minimum corner in integer units of 2^-MAX_LEVEL.
    pub fn origin(self) -> [u32; 3] {
        let s = self.size();
        self.ijk.map(|v| v * s)
    }

    /// The eight children, in the corner order of `math::cube::CORNERS`.
    pub fn children(self) -> [CellKey; 8] {
        crate::math::cube::CORNERS.map(|c| CellKey {
            level: self.level + 1,
            ijk: [
                2 * self.ijk[0] + u32::from(c[0]),
                2 * self.ijk[1] + u32::from(c[1]),
                2 * self.ijk[2] + u32::from(c[2]),
            ],
        })
    }

    /// The parent (the root is its own parent).
    pub fn parent(self) -> CellKey {
        if self.level == 0 {
            return self;
        }
        CellKey {
            level: self.level - 1,
            ijk: self.ijk.map(|v| v >> 1),
        }
    }

    /// The ancestor at `level` (≤ self.level).
    pub fn ancestor(self, level: u8) -> CellKey {
        let shift = self.level - level;
        CellKey {
            level,
            ijk: self.ijk.map(|v| v >> shift),
        }
    }

    /// The same-level neighbour at offset `d` ∈ {-1,0,1}³, if inside the unit cube.
    pub fn neighbour(self, d: [i32; 3]) -> Option<CellKey> {
        let n = 1i64 << self.level;
        let mut ijk = [0u32; 3];
        for a in 0..3 {
            let v = i64::from(self.ijk[a]) + i64::from(d[a]);
            if v < 0 || v >= n {
                return None;
            }
            ijk[a] = v as u32;
        }
        Some(CellKey {
            level: self.level,
            ijk,
        })
    }

    /// The stable sort key: Morton code of the origin at full resolution, then the level
    /// (a depth-first Z-order traversal of the octree).
    pub fn sort_key(self) -> (u64, u8) {
        (morton3(self.origin()), self.level)
    }

    /// The element component of this cell.
    pub fn cell(self) -> OctreeCell {
        OctreeCell {
            level: self.level,
            origin: self.origin(),
        }
    }

    /// The key of an element component.
    pub fn of_cell(cell: OctreeCell) -> CellKey {
        let shift = MAX_LEVEL - cell.level;
        CellKey {
            level: cell.level,
            ijk: cell.origin.map(|v| v >> shift),
        }
    }
}

/// The 26 offsets of the face, edge and vertex neighbours, in lexicographic order.
pub const NEIGHBOUR_OFFSETS: [[i32; 3]; 26] = {
    let mut out = [[0i32; 3]; 26];
    let mut n = 0;
    let mut i: i32 = 0;
    while i < 27 {
        let d = [i % 3 - 1, (i / 3) % 3 - 1, i / 9 - 1];
        if !(d[0] == 0 && d[1] == 0 && d[2] == 0) {
            out[n] = d;
            n += 1;
        }
        i += 1;
    }
    out
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_interleaves_bits() {
        assert_eq!(morton3([1, 0, 0]), 1);
        assert_eq!(morton3([0, 1, 0]), 2);
        assert_eq!(morton3([0, 0, 1]), 4);
        assert_eq!(morton3([3, 0, 0]), 0b1001);
        assert_eq!(morton3([UNIT, UNIT, UNIT]), 0b111 << 60);
    }

    #[test]
    fn keys_round_trip_through_cells() {
        let k = CellKey {
            level: 3,
            ijk: [5, 0, 7],
        };
        assert_eq!(CellKey::of_cell(k.cell()), k);
        assert_eq!(k.origin(), [5 * (UNIT >> 3), 0, 7 * (UNIT >> 3)]);
        for c in k.children() {
            assert_eq!(c.parent(), k);
            assert_eq!(c.ancestor(1), k.ancestor(1));
        }
        assert_eq!(NEIGHBOUR_OFFSETS.len(), 26);
        assert!(k.neighbour([0, -1, 0]).is_none());
        assert_eq!(k.neighbour([1, 0, 0]).map(|n| n.ijk), Some([6, 0, 7]));
    }
}
