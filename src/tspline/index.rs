//! Point location over integer boxes: a multi-level hash grid (one level per power-of-two box
//! size), and the per-chart "views" of the T-mesh used for ray casting and adjacency.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use super::placement::{crease_xform, Chart, Placement};
use super::xform::Xform;
use crate::math::cube::CubeFace;

/// A small deterministic hasher for integer keys (splitmix64 mixing).
#[derive(Default, Clone, Copy)]
pub(crate) struct IntHasher(u64);

impl Hasher for IntHasher {
    fn finish(&self) -> u64 {
        let mut z = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(21) ^ v).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
    fn write_i64(&mut self, v: i64) {
        self.write_u64(v as u64);
    }
    fn write_u32(&mut self, v: u32) {
        self.write_u64(u64::from(v));
    }
    fn write_u8(&mut self, v: u8) {
        self.write_u64(u64::from(v));
    }
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
}

/// Deterministic hash map for integer keys.
pub(crate) type IntMap<K, V> = HashMap<K, V, BuildHasherDefault<IntHasher>>;
/// Deterministic hash set for integer keys.
pub(crate) type IntSet<K> = std::collections::HashSet<K, BuildHasherDefault<IntHasher>>;

/// A closed integer box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Aabb {
    pub lo: [i64; 3],
    pub hi: [i64; 3],
}

struct Level {
    shift: u32,
    cells: IntMap<[i64; 3], Vec<u32>>,
    /// Every box of the level, ascending (scanned instead of the cells when a query box
    /// covers more cells than the level has boxes: a coarse query in a fine level).
    ids: Vec<u32>,
}

/// Boxes bucketed by size: a box of largest extent ≤ 2^g sits in the level-g grid cells its
/// closed box meets (at most 8).
pub(crate) struct BoxIndex {
    boxes: Vec<Aabb>,
    levels: Vec<Level>,
}

fn cell_of(p: [i64; 3], shift: u32) -> [i64; 3] {
    p.map(|v| v >> shift)
}

impl BoxIndex {
    pub fn new(boxes: Vec<Aabb>) -> BoxIndex {
        let mut levels: Vec<Level> = Vec::new();
        for (i, b) in boxes.iter().enumerate() {
            let ext = (0..3).map(|k| b.hi[k] - b.lo[k]).max().unwrap_or(0).max(1);
            let shift = 64 - (ext as u64 - 1).leading_zeros();
            let level = match levels.iter_mut().position(|l| l.shift == shift) {
                Some(j) => &mut levels[j],
                None => {
                    levels.push(Level {
                        shift,
                        cells: IntMap::default(),
                        ids: Vec::new(),
                    });
                    levels.last_mut().expect("invariant: just pushed")
                }
            };
            level.ids.push(i as u32);
            let (a, z) = (cell_of(b.lo, shift), cell_of(b.hi, shift));
            for x in a[0]..=z[0] {
                for y in a[1]..=z[1] {
                    for w in a[2]..=z[2] {
                        level.cells.entry([x, y, w]).or_default().push(i as u32);
                    }
                }
            }
        }
        levels.sort_by_key(|l| l.shift);
        BoxIndex { boxes, levels }
    }

    pub fn get(&self, i: u32) -> Aabb {
        self.boxes[i as usize]
    }

    /// Boxes whose closed box contains `p`, ascending.
    pub fn point_candidates(&self, p: [i64; 3], out: &mut Vec<u32>) {
        out.clear();
        for level in &self.levels {
            if let Some(list) = level.cells.get(&cell_of(p, level.shift)) {
                for &i in list {
                    let b = self.boxes[i as usize];
                    if (0..3).all(|k| b.lo[k] <= p[k] && p[k] <= b.hi[k]) {
                        out.push(i);
                    }
                }
            }
        }
        out.sort_unstable();
    }

    /// Boxes whose closed box meets the closed box `[lo, hi]`, ascending, without repeats.
    pub fn box_candidates(&self, lo: [i64; 3], hi: [i64; 3], out: &mut Vec<u32>) {
        out.clear();
        for level in &self.levels {
            let (a, z) = (cell_of(lo, level.shift), cell_of(hi, level.shift));
            let n_cells = (0..3).fold(1u128, |m, k| m * (z[k] - a[k] + 1) as u128);
            if n_cells > level.ids.len() as u128 {
                for &i in &level.ids {
                    let b = self.boxes[i as usize];
                    if (0..3).all(|k| b.lo[k] <= hi[k] && lo[k] <= b.hi[k]) {
                        out.push(i);
                    }
                }
                continue;
            }
            for x in a[0]..=z[0] {
                for y in a[1]..=z[1] {
                    for w in a[2]..=z[2] {
                        if let Some(list) = level.cells.get(&[x, y, w]) {
                            for &i in list {
                                let b = self.boxes[i as usize];
                                if (0..3).all(|k| b.lo[k] <= hi[k] && lo[k] <= b.hi[k]) {
                                    out.push(i);
                                }
                            }
                        }
                    }
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }
}

/// One element as drawn in a view: its box in the view frame and the map from the element's
/// own chart to the view frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Image {
    pub elem: u32,
    pub xf: Xform,
}

/// The T-mesh as seen from one chart: every element in the global frame, plus (for a slab)
/// the four neighbouring slabs rotated across its four creases. Images never overlap.
pub(crate) struct View {
    pub images: Vec<Image>,
    pub index: BoxIndex,
}

impl View {
    fn new(placement: &Placement, chart: Chart) -> View {
        let n = placement.side();
        let els = placement.elements();
        let mut images: Vec<Image> = (0..els.len())
            .map(|i| Image {
                elem: i as u32,
                xf: Xform::IDENTITY,
            })
            .collect();
        if let Chart::Slab(face) = chart {
            for other in CubeFace::ALL {
                if other.axis() == face.axis() {
                    continue;
                }
                let xf = crease_xform(other, face, n);
                for (i, e) in els.iter().enumerate() {
                    if e.chart == Chart::Slab(other) {
                        images.push(Image { elem: i as u32, xf });
                    }
                }
            }
        }
        let boxes = images
            .iter()
            .map(|im| {
                let e = &els[im.elem as usize];
                let (lo, hi) = im.xf.apply_box(e.lo, e.hi);
                Aabb { lo, hi }
            })
            .collect();
        View {
            images,
            index: BoxIndex::new(boxes),
        }
    }

    /// Images whose closed box contains the open segment `(p, p + ε·dir·e_axis)`.
    pub fn segment_images(&self, p: [i64; 3], axis: usize, dir: i64, out: &mut Vec<u32>) {
        self.index.point_candidates(p, out);
        out.retain(|&i| {
            let b = self.index.get(i);
            if dir > 0 {
                p[axis] < b.hi[axis]
            } else {
                b.lo[axis] < p[axis]
            }
        });
    }
}

/// The seven views, indexed by [`Chart::index`].
pub(crate) struct Views {
    pub views: Vec<View>,
}

impl Views {
    pub fn new(placement: &Placement) -> Views {
        Views {
            views: crate::par::map(&Chart::ALL, |&c| View::new(placement, c)),
        }
    }

    pub fn of(&self, chart: Chart) -> &View {
        &self.views[chart.index()]
    }
}
