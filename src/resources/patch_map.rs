//! Resources of the mapping stages (paper §3.1): corners, curves, patches and the map.

use std::sync::Arc;

use glam::{DVec2, DVec3};

use super::{CubeSurfaceMap, SurfaceSample};
use crate::access::{Fingerprint, Fingerprinter};
use crate::mapping::curves::TracedCurves;
use crate::mapping::harmonic::{PatchSolution, WeightKind};
use crate::mapping::locate::TriangleGrid;
use crate::mapping::patches::PatchLayout;
use crate::mapping::{SurfacePoint, WorkingMesh};
use crate::math::cube::{corner_position, CubeFace, EDGES};

/// [`crate::Data::CORNERS`]: the input vertices V0..V7 of cube corners C0..C7 (written by
/// `select_corners`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Corners {
    /// Input-vertex index per cube corner, in `math::cube::CORNERS` order.
    pub vertices: [u32; 8],
    /// Whether they were selected automatically (false: the user's override).
    pub automatic: bool,
}

impl Fingerprint for Corners {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.vertices.fingerprint(h);
        self.automatic.fingerprint(h);
    }
}

/// [`crate::Data::CUBE_EDGE_PATHS`]: the 12 curves on the (locally refined) working mesh
/// (written by `trace_cube_edges`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CubeEdgePaths {
    /// Curves, working mesh, refinement rounds.
    pub traced: TracedCurves,
    /// Length of each curve, in `math::cube::EDGES` order.
    pub lengths: [f64; 12],
}

impl Fingerprint for CubeEdgePaths {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.traced.mesh.fingerprint(h);
        for c in &self.traced.curves {
            c.fingerprint(h);
        }
        self.lengths.fingerprint(h);
    }
}

/// [`crate::Data::PATCHES`]: the six disk patches (written by `partition_patches`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Patches {
    /// Labels, curves and the split working mesh.
    pub layout: PatchLayout,
}

impl Fingerprint for Patches {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.layout.mesh.fingerprint(h);
        self.layout.triangle_face.fingerprint(h);
        for c in &self.layout.curves {
            c.fingerprint(h);
        }
    }
}

/// Per patch numbers of the mapping report.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PatchReport {
    /// The cube face.
    pub face: CubeFace,
    /// Working-mesh triangles in the patch.
    pub triangles: usize,
    /// Vertices solved for.
    pub interior_vertices: usize,
    /// Vertices on its 4 curves.
    pub boundary_vertices: usize,
    /// Flipped or degenerate triangles with cotangent weights.
    pub flips_cot: usize,
    /// Flipped or degenerate triangles in the final map (always 0: more is an error).
    pub flips_final: usize,
    /// The weights of the final map.
    pub weights: WeightKind,
    /// Smallest mapped/original area ratio (each normalised by the patch total).
    pub min_area_ratio: f64,
    /// Largest mapped/original area ratio.
    pub max_area_ratio: f64,
    /// Mean |angle in square − angle on surface| over all triangle corners, degrees.
    pub mean_angle_distortion_deg: f64,
    /// Largest such difference, degrees.
    pub max_angle_distortion_deg: f64,
    /// Total mapped area (1 up to rounding).
    pub mapped_area: f64,
}

/// What the mapping stages did (serialisable for the build report).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MappingReport {
    /// Input vertex of each cube corner C0..C7.
    pub corners: [u32; 8],
    /// Whether the corners were chosen automatically.
    pub automatic_corners: bool,
    /// Length of each curve (`math::cube::EDGES` order).
    pub curve_lengths: [f64; 12],
    /// Edges of each curve.
    pub curve_edges: [usize; 12],
    /// Refinement rounds the curve tracer needed.
    pub refinement_rounds: u32,
    /// Per cube corner, the three sector angles between its curves in degrees
    /// (`mapping::curves::corner_sectors`; balanced = 120° each).
    pub corner_sectors_deg: [[f64; 3]; 8],
    /// Smallest and largest of those angles.
    pub corner_sector_range_deg: [f64; 2],
    /// Curve ends whose departure cone was widened or dropped.
    pub relaxed_cones: u32,
    /// Whether the cones blocked a curve, so all curves were traced without them.
    pub cones_dropped: bool,
    /// Interior edges split before solving.
    pub split_edges: usize,
    /// All-boundary triangles split before solving.
    pub split_triangles: usize,
    /// Input vertices.
    pub input_vertices: usize,
    /// Working-mesh vertices (input plus added).
    pub working_vertices: usize,
    /// Working-mesh triangles.
    pub working_triangles: usize,
    /// Per cube face, in `CubeFace::ALL` order.
    pub patches: Vec<PatchReport>,
}

/// One patch of the map: its triangulation in square coordinates and a point locator.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FacePatch {
    /// The solution (vertices, uv, triangles, flip counts).
    pub solution: PatchSolution,
    /// Locator over the mapped triangles (uniform grid, box trees in crowded cells).
    pub grid: TriangleGrid,
}

/// A curve with the chord-length parameter of each vertex.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CurveParams {
    /// Working-mesh vertices from the edge's first corner to its second.
    pub vertices: Vec<u32>,
    /// Quantised chord-length parameter per vertex (0 … 1, non-decreasing).
    pub params: Vec<f64>,
}

/// [`crate::Data::PATCH_MAP`]: the piecewise-linear bijection between the working mesh and
/// ∂[0,1]³ (written by `map_patches`; also installed as `Resources::surface_map`).
///
/// Every working vertex has one exact cube position ([`PatchMap::cube`]): on a cube edge it is
/// the curve's chord-length parameter, inside a face the quantised harmonic solution, so a
/// point on a cube edge or corner has the same representation from both faces.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PatchMap {
    /// The working mesh the map is built on.
    pub mesh: WorkingMesh,
    /// Cube face index of each working triangle.
    pub triangle_face: Vec<u8>,
    /// Cube position of each working vertex.
    pub cube: Vec<DVec3>,
    /// Working (= input) vertex of each cube corner.
    pub corners: [u32; 8],
    /// The 12 curves with their parameters.
    pub curves: Vec<CurveParams>,
    /// The 6 patches in `CubeFace::ALL` order.
    pub faces: Vec<FacePatch>,
    /// Report numbers.
    pub report: MappingReport,
    /// The input triangles (parents of the working triangles).
    pub input_triangles: Vec<[u32; 3]>,
    samples: Vec<SurfaceSample>,
    hash: u64,
}

impl PatchMap {
    /// Assembles the map from its parts (computes samples and the fingerprint).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        input_triangles: Vec<[u32; 3]>,
        mesh: WorkingMesh,
        triangle_face: Vec<u8>,
        cube: Vec<DVec3>,
        corners: [u32; 8],
        curves: Vec<CurveParams>,
        faces: Vec<FacePatch>,
        report: MappingReport,
    ) -> PatchMap {
        let mut samples: Vec<SurfaceSample> = (0..mesh.n_vertices())
            .map(|v| SurfaceSample {
                cube: cube[v],
                surface: mesh.positions[v],
            })
            .collect();
        let mut h = Fingerprinter::new();
        mesh.fingerprint(&mut h);
        triangle_face.fingerprint(&mut h);
        cube.fingerprint(&mut h);
        for fp in &faces {
            fp.solution.uv.fingerprint(&mut h);
        }
        let hash = h.finish();
        let mut map = PatchMap {
            mesh,
            triangle_face,
            cube,
            corners,
            curves,
            faces,
            report,
            input_triangles,
            samples: Vec::new(),
            hash,
        };
        // One sample inside each mapped triangle: its quantised uv centroid, evaluated by the
        // map itself (so samples and map agree exactly).
        let third = 1.0 / 3.0;
        for fp in &map.faces {
            let s = &fp.solution;
            let centres: Vec<DVec2> = s
                .local_triangles
                .iter()
                .map(|tri| {
                    let c = tri.map(|v| s.uv[v as usize]);
                    let m = (c[0] + c[1] + c[2]) * third;
                    DVec2::new(crate::mapping::quantize(m.x), crate::mapping::quantize(m.y))
                })
                .collect();
            let surface = map.surface_points_on_face(s.face, &centres);
            samples.extend(
                centres
                    .iter()
                    .zip(surface)
                    .map(|(&uv, surface)| SurfaceSample {
                        cube: s.face.embed(uv),
                        surface,
                    }),
            );
        }
        map.samples = samples;
        map
    }

    /// The patch of `face`.
    pub fn face(&self, face: CubeFace) -> &FacePatch {
        &self.faces[face.index()]
    }

    /// Square coordinates of working vertex `v` on `face` (exact: `face.project(cube[v])`).
    pub fn vertex_uv(&self, face: CubeFace, v: u32) -> DVec2 {
        face.project(self.cube[v as usize])
    }

    /// The faces whose patch contains working vertex `v` (1 inside a patch, 2 on a curve, 3
    /// at a corner).
    pub fn faces_of_vertex(&self, v: u32) -> Vec<CubeFace> {
        let p = self.cube[v as usize];
        CubeFace::ALL
            .into_iter()
            .filter(|f| p[f.axis()] == f64::from(f.side()))
            .collect()
    }

    /// The surface point of cube edge `k` at parameter `t` (1-D interpolation along the
    /// curve; both faces of the edge call this, so seams are bit-identical).
    pub fn edge_point(&self, k: usize, t: f64) -> DVec3 {
        let c = &self.curves[k];
        let t = t.clamp(0.0, 1.0);
        let i = c.params.partition_point(|&x| x <= t).saturating_sub(1);
        if i + 1 >= c.params.len() {
            return self.mesh.positions[c.vertices[c.vertices.len() - 1] as usize];
        }
        let (t0, t1) = (c.params[i], c.params[i + 1]);
        let (p0, p1) = (
            self.mesh.positions[c.vertices[i] as usize],
            self.mesh.positions[c.vertices[i + 1] as usize],
        );
        if t == t0 || t1 <= t0 {
            return p0;
        }
        p0 + (p1 - p0) * ((t - t0) / (t1 - t0))
    }

    /// Working triangle and barycentric coordinates of square point `uv` of `face`'s patch.
    pub fn locate_working(&self, face: CubeFace, uv: DVec2) -> (u32, [f64; 3]) {
        let fp = self.face(face);
        let s = &fp.solution;
        let (t, b) = fp
            .grid
            .locate(&s.uv, &s.local_triangles, uv)
            .expect("invariant: every patch has triangles");
        (s.triangles[t as usize], b)
    }

    /// `(cube face, u, v) → (input triangle, barycentric)`: the point of the input surface
    /// at square point `uv` of `face`.
    pub fn locate_on_face(&self, face: CubeFace, uv: DVec2) -> SurfacePoint {
        let (t, b) = self.locate_working(face, uv);
        let parent = self.mesh.parent[t as usize];
        let tri = self.mesh.triangles[t as usize];
        let mut bary = [0.0; 3];
        for k in 0..3 {
            let bk = self.mesh.bary_in(&self.input_triangles, tri[k], parent);
            for j in 0..3 {
                bary[j] += b[k] * bk[j];
            }
        }
        SurfacePoint {
            triangle: parent,
            bary,
        }
    }

    /// The surface point at square point `uv` ∈ [0,1]² of `face`. Points on the square's
    /// boundary are evaluated along the shared curve, so the two faces of a cube edge agree.
    pub fn surface_point_on_face(&self, face: CubeFace, uv: DVec2) -> DVec3 {
        let uv = uv.clamp(DVec2::ZERO, DVec2::ONE);
        if uv.x == 0.0 || uv.x == 1.0 || uv.y == 0.0 || uv.y == 1.0 {
            return self.surface_point_3d(face.embed(uv));
        }
        self.interior_point(face, uv)
    }

    fn interior_point(&self, face: CubeFace, uv: DVec2) -> DVec3 {
        let (t, b) = self.locate_working(face, uv);
        let tri = self.mesh.triangles[t as usize];
        let p = tri.map(|v| self.mesh.positions[v as usize]);
        if let Some(k) = b.iter().position(|&x| x == 1.0) {
            return p[k];
        }
        p[0] * b[0] + p[1] * b[1] + p[2] * b[2]
    }

    fn surface_point_3d(&self, cube_point: DVec3) -> DVec3 {
        let p = cube_point.clamp(DVec3::ZERO, DVec3::ONE);
        let on = [0, 1, 2].map(|a| p[a] == 0.0 || p[a] == 1.0);
        match on.iter().filter(|&&x| x).count() {
            3 => {
                let c = (0..8u8)
                    .find(|&c| corner_position(c) == p)
                    .expect("invariant: a point with three 0/1 coordinates is a corner");
                self.mesh.positions[self.corners[c as usize] as usize]
            }
            2 => {
                let axis = (0..3).find(|&a| !on[a]).expect("invariant: one free axis");
                let k = EDGES
                    .iter()
                    .position(|&[a, b]| {
                        let (pa, pb) = (corner_position(a), corner_position(b));
                        pa[axis] != pb[axis] && (0..3).all(|x| x == axis || pa[x] == p[x])
                    })
                    .expect("invariant: two fixed 0/1 coordinates name a cube edge");
                self.edge_point(k, p[axis])
            }
            1 => {
                let axis = (0..3).find(|&a| on[a]).expect("invariant: one fixed axis");
                let face = CubeFace::from_axis_side(axis, p[axis] as u8);
                self.interior_point(face, face.project(p))
            }
            _ => {
                // Not on the boundary: use the nearest face.
                let (axis, side) = (0..3)
                    .flat_map(|a| [(a, 0u8), (a, 1u8)])
                    .min_by(|x, y| {
                        let dx = (p[x.0] - f64::from(x.1)).abs();
                        let dy = (p[y.0] - f64::from(y.1)).abs();
                        dx.total_cmp(&dy)
                    })
                    .expect("invariant: six candidates");
                let mut q = p;
                q[axis] = f64::from(side);
                self.surface_point_3d(q)
            }
        }
    }

    /// [`CubeSurfaceMap::surface_point`] for many points, in parallel (order preserved).
    pub fn surface_points(&self, cube_points: &[DVec3]) -> Vec<DVec3> {
        crate::par::map(cube_points, |&p| self.surface_point_3d(p))
    }

    /// [`PatchMap::surface_point_on_face`] for many points of one face, in parallel.
    pub fn surface_points_on_face(&self, face: CubeFace, uvs: &[DVec2]) -> Vec<DVec3> {
        crate::par::map(uvs, |&uv| self.surface_point_on_face(face, uv))
    }
}

impl CubeSurfaceMap for PatchMap {
    fn surface_point(&self, cube_point: DVec3) -> DVec3 {
        self.surface_point_3d(cube_point)
    }

    fn samples(&self) -> &[SurfaceSample] {
        &self.samples
    }

    fn fingerprint(&self) -> u64 {
        self.hash
    }
}

impl Fingerprint for PatchMap {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(self.hash);
    }
}

impl Fingerprint for Arc<PatchMap> {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        h.u64(self.hash);
    }
}
