//! The adaptive refinement loop of §3.2: split boundary elements while a boundary face is
//! farther than ε from the surface, with strong balance after every pass.

use std::collections::HashMap;

use glam::DVec3;

use super::key::CellKey;
use super::surface_error::{face_error, BoundarySquare, SampleIndex};
use super::thickness::Thickness;
use super::tree::Octree;
use super::OctreeError;
use crate::components::UNIT;
use crate::config::RefineConfig;
use crate::math::cube::CubeFace;
use crate::par;
use crate::progress::{NoProgress, Progress};
use crate::resources::CubeSurfaceMap;

/// The result of [`adaptive_refine`].
#[derive(Debug, Clone)]
pub struct RefineOutcome {
    /// The strongly balanced octree.
    pub tree: Octree,
    /// Passes run.
    pub passes: u32,
    /// Boundary faces above ε whose element is at `max_level`.
    pub capped_faces: u64,
    /// Finest leaf level.
    pub max_level_reached: u8,
}

/// The boundary faces of a leaf (cube faces it touches).
pub fn leaf_boundary_faces(leaf: CellKey) -> impl Iterator<Item = CubeFace> {
    let last = (1u32 << leaf.level) - 1;
    CubeFace::ALL.into_iter().filter(move |f| {
        let i = leaf.ijk[f.axis()];
        if f.side() == 0 {
            i == 0
        } else {
            i == last
        }
    })
}

/// The square of boundary face `face` of `leaf`, in cube coordinates.
pub fn leaf_square(leaf: CellKey, face: CubeFace) -> BoundarySquare {
    let [u, v] = super::topology::plane_axes(face.axis());
    let o = leaf.origin();
    let unit = f64::from(UNIT);
    BoundarySquare {
        face,
        lo: [f64::from(o[u]) / unit, f64::from(o[v]) / unit],
        size: f64::from(leaf.size()) / unit,
    }
}

/// The projected corners of a boundary square, in `FaceNodes` order.
pub fn projected_corners(map: &dyn CubeSurfaceMap, square: BoundarySquare) -> [DVec3; 4] {
    [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
        .map(|(s, t)| map.surface_point(square.cube_point(s, t)))
}

/// Runs the refinement loop from the uniform octree at `config.min_level`: each pass
/// measures the boundary faces not measured yet (in parallel), marks every boundary leaf
/// below `max_level` with a face error above `eps · diagonal`, splits the marks and restores
/// strong balance. Stops when nothing is marked; fails when the element count would exceed
/// `max_elements`.
pub fn adaptive_refine(
    map: &dyn CubeSurfaceMap,
    samples: &SampleIndex,
    config: &RefineConfig,
    diagonal: f64,
) -> Result<RefineOutcome, OctreeError> {
    adaptive_refine_with_progress(map, samples, config, diagonal, &NoProgress)
}

/// [`adaptive_refine`], reporting each pass's face measurements to `progress` (one loop per
/// pass, one step per boundary face measured).
pub fn adaptive_refine_with_progress(
    map: &dyn CubeSurfaceMap,
    samples: &SampleIndex,
    config: &RefineConfig,
    diagonal: f64,
    progress: &dyn Progress,
) -> Result<RefineOutcome, OctreeError> {
    refine_with(map, samples, None, config, diagonal, progress)
}

/// The physical size of a boundary face: the longer diagonal of its projected corners.
fn face_size(c: &[DVec3; 4]) -> f64 {
    (c[0] - c[2]).length().max((c[1] - c[3]).length())
}

/// The placement criterion's measure of one boundary face (`RefineConfig::placement_ratio`):
/// the largest distance (`distance`: to the input surface) over the face's four corners of
/// the boundary surface the paper's placement gives there. With the boundary control points
/// on the surface at the nodes, a uniform bicubic B-spline passes through the (1,4,1)²/36
/// average of the 3 × 3 control points around a node; the stencil takes the surface points
/// at the face's own spacing (the octree is 2:1 balanced, so this is the neighbours' spacing
/// within a factor 2), clamped to the cube face at its edges.
pub fn placement_error(
    map: &dyn CubeSurfaceMap,
    distance: &dyn Fn(DVec3) -> f64,
    square: BoundarySquare,
) -> f64 {
    const W: [f64; 3] = [1.0, 4.0, 1.0];
    // Square coordinate x of an offset point, kept on the cube face ([0, 1] in face units).
    let on_face = |x: f64, lo: f64| x.clamp(-lo / square.size, (1.0 - lo) / square.size);
    let mut worst = 0.0f64;
    for (s0, t0) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
        let mut spline = DVec3::ZERO;
        for (i, wi) in W.iter().enumerate() {
            for (j, wj) in W.iter().enumerate() {
                let s = on_face(s0 + i as f64 - 1.0, square.lo[0]);
                let t = on_face(t0 + j as f64 - 1.0, square.lo[1]);
                spline += (wi * wj / 36.0) * map.surface_point(square.cube_point(s, t));
            }
        }
        worst = worst.max(distance(spline));
    }
    worst
}

/// The thickness criterion's measure of one boundary face (`RefineConfig::thickness_ratio`):
/// its physical size over the least local thickness at its projected corners and centre.
/// It is 0 (the face is never split for thickness) when the face is at most `2 tol` across,
/// or when that least thickness is below `tol`: a part thinner than the surface tolerance
/// is not resolved by faces of any size the floor allows, and refining it to the floor
/// multiplied the sword's elements by 20 (its blade is thinner than ε over 71 % of its area).
fn thickness_excess(
    map: &dyn CubeSurfaceMap,
    thickness: &Thickness<'_>,
    square: BoundarySquare,
    corners: &[DVec3; 4],
    tol: f64,
) -> f64 {
    let size = face_size(corners);
    if size <= 2.0 * tol {
        return 0.0;
    }
    let centre = map.surface_point(square.cube_point(0.5, 0.5));
    let least = corners
        .iter()
        .chain(std::iter::once(&centre))
        .map(|&p| thickness.at(p))
        .fold(f64::INFINITY, f64::min);
    if least >= tol && least > 0.0 {
        size / least
    } else {
        0.0
    }
}

/// [`adaptive_refine_with_progress`] with the thickness criterion: when `thickness` is given
/// and `config.thickness_ratio > 0`, a boundary leaf is also marked while one of its faces
/// is larger than `thickness_ratio` × the local thickness (and than 2 ε · diagonal), where
/// that thickness is at least ε · diagonal; when it is given and `config.placement_ratio > 0`,
/// also while the [`placement_error`] of one of its faces (distances to `thickness`'s
/// surface) is above `placement_ratio` × ε · diagonal (and the face above 2 ε · diagonal).
pub fn refine_with(
    map: &dyn CubeSurfaceMap,
    samples: &SampleIndex,
    thickness: Option<&Thickness<'_>>,
    config: &RefineConfig,
    diagonal: f64,
    progress: &dyn Progress,
) -> Result<RefineOutcome, OctreeError> {
    let tol = config.eps * diagonal;
    let surface = thickness;
    let thickness = surface.filter(|_| config.thickness_ratio > 0.0);
    let placement = surface.filter(|_| config.placement_ratio > 0.0);
    let mut tree = Octree::uniform(config.min_level);
    // Per boundary face: its surface error, its thickness excess (size / thickness) and its
    // placement excess (placement error / tol).
    let mut errors: HashMap<(CellKey, CubeFace), (f64, f64, f64)> = HashMap::new();
    let mut passes = 0;
    loop {
        passes += 1;
        let leaves = tree.sorted_leaves();
        let todo: Vec<(CellKey, CubeFace)> = leaves
            .iter()
            .flat_map(|&leaf| leaf_boundary_faces(leaf).map(move |f| (leaf, f)))
            .filter(|k| !errors.contains_key(k))
            .collect();
        progress.start("octree pass: boundary faces", todo.len() as u64);
        let measured = par::map(&todo, |&(leaf, f)| {
            let square = leaf_square(leaf, f);
            let corners = projected_corners(map, square);
            let e = face_error(map, samples, square, &corners);
            let excess = thickness.map_or(0.0, |t| thickness_excess(map, t, square, &corners, tol));
            let placed = placement
                .filter(|_| face_size(&corners) > 2.0 * tol)
                .map_or(0.0, |t| {
                    placement_error(map, &|p| t.distance(p), square) / tol
                });
            progress.inc(1);
            e.map(|e| (e, excess, placed))
        });
        progress.finish();
        for (k, e) in todo.into_iter().zip(measured) {
            errors.insert(k, e?);
        }
        let mut marks = Vec::new();
        let mut capped_faces = 0u64;
        for &leaf in &leaves {
            let face = |f: CubeFace| errors.get(&(leaf, f)).copied().unwrap_or((0.0, 0.0, 0.0));
            let above = leaf_boundary_faces(leaf)
                .filter(|&f| face(f).0 > tol)
                .count() as u64;
            let thin = thickness.is_some()
                && leaf_boundary_faces(leaf).any(|f| face(f).1 > config.thickness_ratio);
            let misplaced = placement.is_some()
                && leaf_boundary_faces(leaf).any(|f| face(f).2 > config.placement_ratio);
            if above == 0 && !thin && !misplaced {
                continue;
            }
            if leaf.level < config.max_level {
                marks.push(leaf);
            } else {
                capped_faces += above;
            }
        }
        let max_level_reached = leaves.iter().map(|k| k.level).max().unwrap_or(0);
        if marks.is_empty() {
            return Ok(RefineOutcome {
                tree,
                passes,
                capped_faces,
                max_level_reached,
            });
        }
        let level = marks.iter().map(|k| k.level + 1).max().unwrap_or(1);
        let guard = |needed: u64| OctreeError::TooManyElements {
            eps: config.eps,
            max_level: config.max_level,
            level,
            needed,
            max_elements: config.max_elements,
        };
        let lower_bound = tree.len() as u64 + 7 * marks.len() as u64;
        if lower_bound > config.max_elements {
            return Err(guard(lower_bound));
        }
        tree.refine(&marks);
        if tree.len() as u64 > config.max_elements {
            return Err(guard(tree.len() as u64));
        }
        errors.retain(|k, _| tree.is_leaf(k.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::resources::{RadialMap, RadialShape, SurfaceSample};

    /// The cube boundary itself, scaled: every face is flat.
    #[derive(Debug)]
    struct Scaled;

    impl CubeSurfaceMap for Scaled {
        fn surface_point(&self, p: DVec3) -> DVec3 {
            2.0 * p
        }
        fn samples(&self) -> &[SurfaceSample] {
            &[]
        }
        fn fingerprint(&self) -> u64 {
            0
        }
    }

    fn square(lo: [f64; 2], size: f64) -> BoundarySquare {
        BoundarySquare {
            face: CubeFace::ZMax,
            lo,
            size,
        }
    }

    #[test]
    fn placement_error_is_zero_on_a_flat_face_and_second_order_on_a_sphere() {
        // Flat: the averages of coplanar points stay in the plane, at the cube face's edges
        // (clamped stencil) too.
        let plane = |p: DVec3| (p.z - 2.0).abs();
        for (lo, size) in [([0.25, 0.5], 0.25), ([0.0, 0.0], 0.5), ([0.75, 0.75], 0.25)] {
            let e = placement_error(&Scaled, &plane, square(lo, size));
            assert!(e < 1e-15, "{lo:?} {size}: {e}");
        }
        // The unit sphere: the spline's corner points lie inside it by ~ h²; halving the
        // face spacing around the same corner divides the error by about 4.
        let sphere = RadialMap::new(
            DVec3::ZERO,
            RadialShape::Ellipsoid { radii: DVec3::ONE },
            16,
        );
        let distance = |p: DVec3| (p.length() - 1.0).abs();
        let coarse = placement_error(&sphere, &distance, square([0.375, 0.375], 0.125));
        let fine = placement_error(&sphere, &distance, square([0.4375, 0.4375], 0.0625));
        assert!(coarse > 0.0 && fine > 0.0, "{coarse} {fine}");
        let order = coarse / fine;
        assert!((3.0..5.0).contains(&order), "{coarse} / {fine} = {order}");
    }
}
