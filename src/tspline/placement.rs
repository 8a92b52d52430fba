//! The parametric placement of the pillowed octree T-mesh: one global integer frame with the
//! 12 crease seams made explicit (theory note §1.2b).

use crate::math::cube::CubeFace;

use super::error::TSplineError;
use super::index::{Aabb, BoxIndex};
use super::xform::Xform;

/// Largest supported octree depth (coordinates stay far inside `i64`).
pub const MAX_LMAX: u32 = 20;

/// The chart an element or node lives in.
///
/// All charts share the global integer frame (octree cells in cube coordinates, the slab of the
/// cube face with outward normal n placed outside that face); they differ only in how the
/// 12 crease seams are crossed (see [`crease_xform`]).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub enum Chart {
    /// The octree cube `[0, N]³`.
    Cube,
    /// The pillow slab outside one cube face.
    Slab(CubeFace),
}

impl Chart {
    /// The cube chart and the six slabs, in [`Chart::index`] order.
    pub const ALL: [Chart; 7] = [
        Chart::Cube,
        Chart::Slab(CubeFace::XMin),
        Chart::Slab(CubeFace::XMax),
        Chart::Slab(CubeFace::YMin),
        Chart::Slab(CubeFace::YMax),
        Chart::Slab(CubeFace::ZMin),
        Chart::Slab(CubeFace::ZMax),
    ];

    /// 0 for the cube, 1 + face index for slabs.
    pub fn index(self) -> usize {
        match self {
            Chart::Cube => 0,
            Chart::Slab(f) => 1 + f.index(),
        }
    }
}

/// One T-mesh element: a closed axis-aligned box in its chart, in units of 2^-lmax.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PlacedElement {
    /// Lower corner.
    pub lo: [i64; 3],
    /// Upper corner.
    pub hi: [i64; 3],
    /// Chart of the element (its frame).
    pub chart: Chart,
}

impl PlacedElement {
    /// Largest edge length in units.
    pub fn max_extent(&self) -> i64 {
        (0..3).map(|k| self.hi[k] - self.lo[k]).max().unwrap_or(0)
    }

    /// Corner `i` in VTK hexahedron order ([`crate::math::cube::CORNERS`]).
    pub fn corner(&self, i: usize) -> [i64; 3] {
        let c = crate::math::cube::CORNERS[i];
        std::array::from_fn(|k| if c[k] == 0 { self.lo[k] } else { self.hi[k] })
    }
}

/// The pillowed octree placed in one global frame (theory note §1.2b).
///
/// Build it with [`Placement::from_octree_leaves`]; elements `0..n_octree` are the leaves in
/// input order, followed by one pillow element per boundary leaf face, slab by slab in
/// [`CubeFace::ALL`] order.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Placement {
    lmax: u32,
    c_units: i64,
    n_octree: usize,
    elements: Vec<PlacedElement>,
}

impl Placement {
    /// Places a strongly balanced octree and its pillow layer — the documented entry point.
    ///
    /// `leaves[i] = (level, index)` is the octree leaf covering
    /// `[index·s, (index+1)·s]` with `s = 2^(lmax−level)` units (unit = 2^-lmax of the cube
    /// edge), so the cube is `[0, N]³`, `N = 2^lmax`. `c_units` is the constant pillow knot
    /// interval along the pillowing direction (the seed's "constant"; default 1 unit).
    ///
    /// For every leaf face on cube face F (outward normal n) one pillow element is added:
    /// that face square × `[N, N + c]` (or `[−c, 0]`) along n, in chart `Slab(F)`.
    ///
    /// Errors: depth or thickness out of range, leaves outside the cube, overlapping, not
    /// covering the cube, or violating the strong 2:1 balance (26-neighbourhood).
    pub fn from_octree_leaves(
        lmax: u32,
        leaves: &[(u32, [u32; 3])],
        c_units: i64,
    ) -> Result<Placement, TSplineError> {
        if lmax > MAX_LMAX {
            return Err(TSplineError::LmaxTooLarge {
                lmax,
                max: MAX_LMAX,
            });
        }
        let max_c = 1i64 << MAX_LMAX;
        if !(1..=max_c).contains(&c_units) {
            return Err(TSplineError::PillowThickness {
                c_units,
                max: max_c,
            });
        }
        let n = 1i64 << lmax;
        let mut elements = Vec::with_capacity(leaves.len() * 2);
        for (leaf, &(level, index)) in leaves.iter().enumerate() {
            if level > lmax || index.iter().any(|&i| u64::from(i) >= (1u64 << level)) {
                return Err(TSplineError::LeafOutOfRange {
                    leaf,
                    level,
                    index,
                    lmax,
                });
            }
            let s = 1i64 << (lmax - level);
            elements.push(PlacedElement {
                lo: index.map(|i| i64::from(i) * s),
                hi: index.map(|i| (i64::from(i) + 1) * s),
                chart: Chart::Cube,
            });
        }
        let covered: u128 = elements
            .iter()
            .map(|e| {
                (0..3)
                    .map(|k| (e.hi[k] - e.lo[k]) as u128)
                    .product::<u128>()
            })
            .sum();
        let expected = (n as u128).pow(3);
        let index = BoxIndex::new(
            elements
                .iter()
                .map(|e| Aabb { lo: e.lo, hi: e.hi })
                .collect(),
        );
        let mut cand = Vec::new();
        for (a, e) in elements.iter().enumerate() {
            index.box_candidates(e.lo, e.hi, &mut cand);
            for &b in &cand {
                let (b, f) = (b as usize, &elements[b as usize]);
                if b == a {
                    continue;
                }
                if (0..3).all(|k| e.lo[k] < f.hi[k] && f.lo[k] < e.hi[k]) {
                    return Err(TSplineError::Overlap {
                        a: a.min(b),
                        b: a.max(b),
                    });
                }
                let (la, lb) = (leaves[a].0, leaves[b].0);
                if la.abs_diff(lb) > 1 {
                    return Err(TSplineError::NotBalanced {
                        a,
                        level_a: la,
                        b,
                        level_b: lb,
                    });
                }
            }
        }
        if covered != expected {
            return Err(TSplineError::NotATiling { covered, expected });
        }
        let n_octree = elements.len();
        for face in CubeFace::ALL {
            let (a, side) = (face.axis(), face.side());
            let plane = if side == 1 { n } else { 0 };
            for i in 0..n_octree {
                let e = elements[i];
                let touches = if side == 1 {
                    e.hi[a] == n
                } else {
                    e.lo[a] == 0
                };
                if touches {
                    let (mut lo, mut hi) = (e.lo, e.hi);
                    if side == 1 {
                        lo[a] = plane;
                        hi[a] = plane + c_units;
                    } else {
                        lo[a] = plane - c_units;
                        hi[a] = plane;
                    }
                    elements.push(PlacedElement {
                        lo,
                        hi,
                        chart: Chart::Slab(face),
                    });
                }
            }
        }
        Ok(Placement {
            lmax,
            c_units,
            n_octree,
            elements,
        })
    }

    /// The placement [`Placement::from_octree_leaves`] makes of this one's own octree leaves
    /// (elements `0..n_octree`) and pillow interval: equal to `self` for every placement
    /// that function built. Used to check a placement read from a state file; `Err` names
    /// the first element that is not an octree leaf of the cube, or the error of
    /// `from_octree_leaves`.
    pub fn rebuilt(&self) -> Result<Placement, String> {
        if self.lmax > MAX_LMAX {
            return Err(format!("depth {} above {MAX_LMAX}", self.lmax));
        }
        if self.n_octree > self.elements.len() {
            return Err(format!(
                "{} octree elements of {}",
                self.n_octree,
                self.elements.len()
            ));
        }
        let side = 1i64 << self.lmax;
        let mut leaves = Vec::with_capacity(self.n_octree);
        for (i, e) in self.elements.iter().take(self.n_octree).enumerate() {
            let s = e.hi[0].wrapping_sub(e.lo[0]);
            let is_leaf = s > 0
                && s <= side
                && (s as u64).is_power_of_two()
                && (0..3).all(|k| {
                    e.lo[k] >= 0
                        && e.lo[k] % s == 0
                        && e.hi[k].wrapping_sub(e.lo[k]) == s
                        && e.hi[k] <= side
                });
            if !is_leaf {
                return Err(format!(
                    "element {i} [{:?}, {:?}] is not an octree cell of a cube of side {side}",
                    e.lo, e.hi
                ));
            }
            let level = self.lmax - (s as u64).trailing_zeros();
            leaves.push((level, e.lo.map(|x| (x / s) as u32)));
        }
        Placement::from_octree_leaves(self.lmax, &leaves, self.c_units).map_err(|e| e.to_string())
    }

    /// Finest octree level; the unit is 2^-lmax of the cube edge.
    pub fn lmax(&self) -> u32 {
        self.lmax
    }

    /// Cube edge length N = 2^lmax in units.
    pub fn side(&self) -> i64 {
        1i64 << self.lmax
    }

    /// Pillow knot interval c in units.
    pub fn c_units(&self) -> i64 {
        self.c_units
    }

    /// Number of octree elements (they come first).
    pub fn n_octree(&self) -> usize {
        self.n_octree
    }

    /// All elements: octree leaves, then pillow elements.
    pub fn elements(&self) -> &[PlacedElement] {
        &self.elements
    }
}

/// Plane coordinate of a cube face (0 or N) and its outward sign.
fn face_plane(face: CubeFace, n: i64) -> (i64, i64) {
    if face.side() == 1 {
        (n, 1)
    } else {
        (0, -1)
    }
}

/// The crease rotation taking slab `from`'s chart to slab `to`'s chart (faces on different
/// axes): the 90° rotation about their common cube edge that maps `from`'s outward normal to
/// `to`'s (theory §1.2b; for +x → +z with N = 1: (x, y, z) ↦ (2 − z, y, x)).
pub fn crease_xform(from: CubeFace, to: CubeFace, n: i64) -> Xform {
    let (a, b) = (from.axis(), to.axis());
    debug_assert_ne!(a, b, "crease between parallel faces");
    let (pa, sa) = face_plane(from, n);
    let (pb, sb) = face_plane(to, n);
    let s = sa * sb;
    let mut xf = Xform::IDENTITY;
    // Outward offsets (o_a, o_b) ↦ (−o_b, o_a).
    xf.perm[a] = b as u8;
    xf.sign[a] = (-s) as i8;
    xf.t[a] = pa + s * pb;
    xf.perm[b] = a as u8;
    xf.sign[b] = s as i8;
    xf.t[b] = pb - s * pa;
    xf
}

/// Canonical chart of a point given in chart `chart`: points on the cube surface belong to the
/// cube chart; slab points on a crease belong to the lowest-index slab sharing them. Returns the
/// canonical chart, the position there, and the map from `chart` to it.
pub(crate) fn canonical(chart: Chart, p: [i64; 3], n: i64) -> (Chart, [i64; 3], Xform) {
    let Chart::Slab(face) = chart else {
        return (chart, p, Xform::IDENTITY);
    };
    let a = face.axis();
    if p[a] == 0 || p[a] == n {
        return (Chart::Cube, p, Xform::IDENTITY);
    }
    let mut best = face;
    for b in (0..3).filter(|&b| b != a) {
        if p[b] == 0 || p[b] == n {
            let g = CubeFace::from_axis_side(b, u8::from(p[b] == n));
            if g.index() < best.index() {
                best = g;
            }
        }
    }
    if best == face {
        (chart, p, Xform::IDENTITY)
    } else {
        let xf = crease_xform(face, best, n);
        (Chart::Slab(best), xf.apply(p), xf)
    }
}
