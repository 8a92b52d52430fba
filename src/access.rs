//! Data access declarations and revision counters.
//!
//! Every component type and every resource has one bit in [`Data`]. A stage declares the bits
//! it reads and writes; the engine bumps a revision counter per written bit after each run and
//! re-runs a stage when any bit it reads is newer than its last run (see [`Revisions`]).
//! [`fingerprint`] hashes the data behind one bit so that tests can catch a stage that writes
//! what it did not declare.

use bitflags::bitflags;
use glam::{DVec2, DVec3};
use hecs::World;

use crate::resources::Resources;
use crate::stage::StageId;

bitflags! {
    /// One bit per component type or resource that stages read or write.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
    pub struct Data: u64 {
        /// Resource `InputMesh`: the validated input triangulation. Written only by the caller
        /// (`Engine::new`, `Engine::edit`). // => every stage
        const INPUT_MESH = 1 << 0;
        /// Resource `SurfaceStats`: area, volume, quality, self-intersection screen. // => report
        const SURFACE_STATS = 1 << 1;
        /// Resource `surface_map`: ∂[0,1]³ → input surface. // => subdivide_octree and later
        const SURFACE_MAP = 1 << 2;
        /// Resource `Corners`: input vertices of the 8 cube corners. // => trace_cube_edges
        const CORNERS = 1 << 3;
        /// Resource `CubeEdgePaths`: the 12 curves on the working mesh. // => partition_patches
        const CUBE_EDGE_PATHS = 1 << 4;
        /// Resource `Patches`: the 6 disk patches. // => map_patches
        const PATCHES = 1 << 5;
        /// Resource `PatchMap`: the harmonic map and its report. // => report, outputs
        const PATCH_MAP = 1 << 6;
        /// T-mesh structure (node keys, parametric coordinates, boundary flags, hanging
        /// nodes; elements, faces, edges) and resource `octree_index`. // => every later stage
        const TMESH = 1 << 7;
        /// Component `PhysCoord` of the nodes. // => relocate_interior, measure_error, pillow
        const NODE_PHYS = 1 << 8;
        /// Component `NodeKind`. // => pillow, classify_nodes, infer_knots
        const NODE_KIND = 1 << 9;
        /// Resource `octree_report`: boundary-face surface error and T-mesh sizes. // => report
        const APPROX_ERROR = 1 << 10;
        /// The pillow layer: copy nodes (`PillowCopy`), pillow hexes (`PillowHex`), the
        /// pillowed node kinds (`PillowedKind`) and resource `quality_mesh`. // => smooth,
        /// optimize_quality, T-spline stages
        const PILLOW = 1 << 11;
        /// Component `PillowPos`: every node's position after pillowing. // => smooth
        const PILLOW_POS = 1 << 12;
        /// Component `SmoothPos`: every node's position after smoothing. // => optimize_quality
        const SMOOTH_POS = 1 << 13;
        /// Component `ControlPoint` (the optimised T-mesh node positions) and resource
        /// `quality_report`. // => T-spline stages, report
        const CONTROL_POINTS = 1 << 14;
        /// Resource `tspline`: the T-spline topology and the node → control point map.
        /// // => extract_bezier, outputs
        const TSPLINE = 1 << 15;
        /// Bézier element entities (`BezierCell`, `BezierOperator`, `BezierGeometry`) and
        /// resources `extraction_stats`, `spline_fit`. // => certify_jacobians, outputs
        const BEZIER = 1 << 16;
        /// Component `BezierQuality` and resource `bezier_report`. // => outputs, report
        const JACOBIANS = 1 << 17;
    }
}

impl Data {
    /// Number of bits in use.
    pub const COUNT: usize = Data::all().bits().count_ones() as usize;

    /// Index of a single-bit value (0-based), `None` for empty or multi-bit values.
    pub fn index(self) -> Option<usize> {
        (self.bits().count_ones() == 1).then(|| self.bits().trailing_zeros() as usize)
    }

    /// Names of the bits, in bit order, for tables and error messages.
    pub fn names(self) -> Vec<&'static str> {
        self.iter_names().map(|(name, _)| name).collect()
    }
}

/// Revision counters (hecs has no change ticks).
///
/// After stage `s` succeeds at epoch `t`: `written_at[b] = t` for every bit `b` in `s.writes`,
/// `ran_at[s] = t`, then `epoch += 1`. A stage is stale when it never ran, its config section
/// changed, or a bit it reads was written after it ran.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Revisions {
    /// The next epoch to hand out; starts at 1 so that 0 means "never".
    pub epoch: u64,
    /// Per data bit: the epoch of the last write (0 = never written).
    pub written_at: Vec<u64>,
    /// Per stage: the epoch of its last successful run (0 = never).
    pub ran_at: Vec<u64>,
    /// Per stage: its config section changed since its last run.
    pub config_dirty: Vec<bool>,
}

impl Revisions {
    /// Fresh counters: nothing ran, only the caller-provided input mesh exists.
    pub fn new() -> Self {
        let mut revisions = Revisions {
            epoch: 1,
            written_at: vec![0; Data::COUNT],
            ran_at: vec![0; StageId::ALL.len()],
            config_dirty: vec![false; StageId::ALL.len()],
        };
        revisions.mark_written(Data::INPUT_MESH);
        revisions
    }

    /// Records that `data` was written now.
    pub fn mark_written(&mut self, data: Data) {
        for bit in data.iter() {
            if let Some(i) = bit.index() {
                self.written_at[i] = self.epoch;
            }
        }
        self.epoch += 1;
    }

    /// Records a successful run of `stage` that wrote `writes`.
    pub fn mark_ran(&mut self, stage: StageId, writes: Data) {
        let t = self.epoch;
        for bit in writes.iter() {
            if let Some(i) = bit.index() {
                self.written_at[i] = t;
            }
        }
        self.ran_at[stage.index()] = t;
        self.config_dirty[stage.index()] = false;
        self.epoch += 1;
    }

    /// Whether any bit of `data` was ever written.
    pub fn is_available(&self, data: Data) -> bool {
        data.iter()
            .all(|bit| bit.index().is_some_and(|i| self.written_at[i] > 0))
    }

    /// Bits of `data` never written so far.
    pub fn missing(&self, data: Data) -> Data {
        data.iter()
            .filter(|bit| bit.index().is_some_and(|i| self.written_at[i] == 0))
            .fold(Data::empty(), |acc, bit| acc | bit)
    }

    /// Whether `stage` (reading `reads`) must run again.
    pub fn is_stale(&self, stage: StageId, reads: Data) -> bool {
        let ran = self.ran_at[stage.index()];
        ran == 0
            || self.config_dirty[stage.index()]
            || reads
                .iter()
                .any(|bit| bit.index().is_some_and(|i| self.written_at[i] > ran))
    }
}

impl Default for Revisions {
    fn default() -> Self {
        Self::new()
    }
}

/// A 64-bit FNV-1a hasher fed with exact bit patterns (stable across runs and platforms).
#[derive(Debug, Clone)]
pub struct Fingerprinter(u64);

impl Fingerprinter {
    /// A fresh hasher.
    pub fn new() -> Self {
        Fingerprinter(0xcbf2_9ce4_8422_2325)
    }
    /// Feeds raw bytes.
    pub fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    /// Feeds one `u64`.
    pub fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Fingerprinter {
    fn default() -> Self {
        Self::new()
    }
}

/// Data that can be hashed bit-exactly for access checks and determinism tests.
pub trait Fingerprint {
    /// Feeds `self` into `h`.
    fn fingerprint(&self, h: &mut Fingerprinter);
}

macro_rules! fingerprint_int {
    ($($t:ty),*) => {$(
        impl Fingerprint for $t {
            fn fingerprint(&self, h: &mut Fingerprinter) { h.u64(*self as u64) }
        }
    )*};
}
fingerprint_int!(u8, u16, u32, u64, usize, i32, i64, bool);

impl Fingerprint for f64 {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(self.to_bits());
    }
}
impl Fingerprint for DVec3 {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.to_array().fingerprint(h);
    }
}
impl Fingerprint for DVec2 {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.to_array().fingerprint(h);
    }
}
impl<T: Fingerprint, const N: usize> Fingerprint for [T; N] {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.as_slice().fingerprint(h);
    }
}
impl<T: Fingerprint> Fingerprint for [T] {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(self.len() as u64);
        for v in self {
            v.fingerprint(h);
        }
    }
}
impl<T: Fingerprint> Fingerprint for Vec<T> {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.as_slice().fingerprint(h);
    }
}
impl<T: Fingerprint> Fingerprint for Option<T> {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        match self {
            None => h.u64(0),
            Some(v) => {
                h.u64(1);
                v.fingerprint(h);
            }
        }
    }
}
impl<A: Fingerprint, B: Fingerprint> Fingerprint for (A, B) {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.0.fingerprint(h);
        self.1.fingerprint(h);
    }
}

/// Hashes every `(entity, value)` pair of component `T`, in world iteration order.
pub fn fingerprint_component<T>(world: &World, h: &mut Fingerprinter)
where
    T: hecs::Component + Fingerprint,
{
    let mut query = world.query::<(hecs::Entity, &T)>();
    for (entity, value) in query.iter() {
        h.u64(entity.to_bits().get());
        value.fingerprint(h);
    }
}

/// Hash of the data behind one bit of [`Data`] (0x0 for data not computed yet).
///
/// Tests call it before and after each stage; a changed hash for a bit the stage did not
/// declare in `writes` is an access violation.
pub fn fingerprint(world: &World, res: &Resources, bit: Data) -> u64 {
    use crate::components as c;
    let mut h = Fingerprinter::new();
    match bit {
        b if b == Data::INPUT_MESH => res.input_mesh.fingerprint(&mut h),
        b if b == Data::SURFACE_STATS => res.surface_stats.fingerprint(&mut h),
        b if b == Data::SURFACE_MAP => {
            h.u64(res.surface_map.as_ref().map_or(0, |m| m.fingerprint()))
        }
        b if b == Data::CORNERS => res.corners.fingerprint(&mut h),
        b if b == Data::CUBE_EDGE_PATHS => res.cube_edge_paths.fingerprint(&mut h),
        b if b == Data::PATCHES => res.patches.fingerprint(&mut h),
        b if b == Data::PATCH_MAP => res.patch_map.fingerprint(&mut h),
        b if b == Data::TMESH => {
            res.octree_index.fingerprint(&mut h);
            fingerprint_component::<c::NodeKey>(world, &mut h);
            fingerprint_component::<c::ParamCoord>(world, &mut h);
            fingerprint_component::<c::BoundaryFlags>(world, &mut h);
            fingerprint_component::<c::HangingOn>(world, &mut h);
            fingerprint_component::<c::OctreeCell>(world, &mut h);
            fingerprint_component::<c::ElementNodes>(world, &mut h);
            fingerprint_component::<c::ElementHanging>(world, &mut h);
            fingerprint_component::<c::FaceCell>(world, &mut h);
            fingerprint_component::<c::FaceNodes>(world, &mut h);
            fingerprint_component::<c::FaceElements>(world, &mut h);
            fingerprint_component::<c::FaceHanging>(world, &mut h);
            fingerprint_component::<c::BoundaryFace>(world, &mut h);
            fingerprint_component::<c::EdgeCell>(world, &mut h);
            fingerprint_component::<c::EdgeNodes>(world, &mut h);
            fingerprint_component::<c::KnotInterval>(world, &mut h);
        }
        b if b == Data::NODE_PHYS => fingerprint_component::<c::PhysCoord>(world, &mut h),
        b if b == Data::NODE_KIND => fingerprint_component::<c::NodeKind>(world, &mut h),
        b if b == Data::APPROX_ERROR => res.octree_report.fingerprint(&mut h),
        b if b == Data::PILLOW => {
            res.quality_mesh.fingerprint(&mut h);
            fingerprint_component::<c::PillowCopy>(world, &mut h);
            fingerprint_component::<c::PillowHex>(world, &mut h);
            fingerprint_component::<c::PillowedKind>(world, &mut h);
        }
        b if b == Data::TSPLINE => res.tspline.fingerprint(&mut h),
        b if b == Data::BEZIER => {
            fingerprint_component::<c::BezierCell>(world, &mut h);
            fingerprint_component::<c::BezierOperator>(world, &mut h);
            fingerprint_component::<c::BezierGeometry>(world, &mut h);
            res.spline_fit.fingerprint(&mut h);
        }
        b if b == Data::JACOBIANS => {
            fingerprint_component::<c::BezierQuality>(world, &mut h);
            res.bezier_report.fingerprint(&mut h);
        }
        b if b == Data::PILLOW_POS => fingerprint_component::<c::PillowPos>(world, &mut h),
        b if b == Data::SMOOTH_POS => fingerprint_component::<c::SmoothPos>(world, &mut h),
        b if b == Data::CONTROL_POINTS => {
            res.quality_report.fingerprint(&mut h);
            fingerprint_component::<c::ControlPoint>(world, &mut h);
        }
        _ => h.u64(u64::MAX),
    }
    h.finish()
}

/// Fingerprints of every bit of [`Data`], in bit order.
pub fn fingerprints(world: &World, res: &Resources) -> Vec<u64> {
    Data::all()
        .iter()
        .map(|bit| fingerprint(world, res, bit))
        .collect()
}

/// The bits whose fingerprints differ between two [`fingerprints`] snapshots.
pub fn changed(before: &[u64], after: &[u64]) -> Data {
    Data::all()
        .iter()
        .zip(before.iter().zip(after))
        .filter(|(_, (b, a))| b != a)
        .fold(Data::empty(), |acc, (bit, _)| acc | bit)
}
