//! The surface constraint of smoothing and optimisation (paper §3.3): boundary nodes move
//! only within the input surface, in the patch parameters, mapped back through the §3.1
//! inverse map.
//!
//! Every constrained node has a fixed home parameter `u0` on ∂[0,1]³ (its integer key) and
//! 2 (cube face), 1 (cube edge: the seam) or 0 (cube corner: A'..H') free parameter axes.
//! A move `from → to` is pulled back to parameters by Gauss–Newton from `u0` with
//! J = ∂S/∂u (finite differences of the map at the current iterate), the free parameters are
//! clamped to `[m·u0, 1 − m·(1 − u0)]` (`m` = [`SEAM_MARGIN`]), and the result is `S(u)` — a
//! point exactly on the surface map, on the node's own cube face (or seam). The pull-back is
//! stateless, so trial moves that the kernels reject leave nothing behind, and the result is
//! deterministic.
//!
//! The margin: with the plain clamp to \[0, 1\] a face node could be pushed onto its face's
//! seam, and its pillow hex's surface quad then had three nodes on the seam and a straight
//! angle (bunny_4833: the node one element from the seam at parameter 0.000000, the worst
//! scaled Jacobian of the whole mesh 6e-15 at that corner).

use glam::{DMat3, DVec3};

use super::{NodeConstraint, NodeMotion};
use crate::resources::CubeSurfaceMap;

/// Parametric data of one node for [`SurfaceConstraint`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NodeChart {
    /// How the node may move.
    pub motion: NodeMotion,
    /// Home parameter on ∂[0,1]³ (unused for free nodes).
    pub u0: DVec3,
    /// Free parameter axes (`motion.dofs()` of them are used; the rest are ignored).
    pub axes: [usize; 2],
    /// Finite-difference step in parameter units (a quarter of the smallest incident
    /// boundary element edge).
    pub h: f64,
}

impl NodeChart {
    /// A node that moves freely in space.
    pub const FREE: NodeChart = NodeChart {
        motion: NodeMotion::Free,
        u0: DVec3::ZERO,
        axes: [0, 1],
        h: 0.0,
    };
}

/// [`NodeConstraint`] of the pillowed T-mesh: free interior nodes, boundary copies within the
/// surface, seam copies along their seam, corner copies fixed.
pub struct SurfaceConstraint<'a> {
    map: &'a dyn CubeSurfaceMap,
    charts: &'a [NodeChart],
    margin: f64,
}

/// Gauss–Newton steps of the pull-back.
const PULL_BACK_STEPS: usize = 4;

/// A free parameter stays at least this fraction of its home distance away from either end
/// of \[0, 1\] (the seams of a cube face, the corners of a seam). 0.5: a node one element
/// from its seam keeps half an element. Measured on the 19 test meshes (README "Status"):
/// with 0.25, 5 meshes kept inverted elements (cheburashka 1, fish_blub_lowres 1, homer 2,
/// sword 251, armadillo 1,892); with 0.5, cheburashka, fish_blub_lowres and homer end with
/// none.
pub const SEAM_MARGIN: f64 = 0.5;

/// The interval a node's free parameter `axis` may take with margin `m` (see
/// [`SEAM_MARGIN`]).
fn bounds(c: &NodeChart, axis: usize, m: f64) -> (f64, f64) {
    let u0 = c.u0[axis].clamp(0.0, 1.0);
    (m * u0, 1.0 - m * (1.0 - u0))
}

impl<'a> SurfaceConstraint<'a> {
    /// The constraint of `charts` (one per node) on `map`.
    pub fn new(map: &'a dyn CubeSurfaceMap, charts: &'a [NodeChart]) -> Self {
        SurfaceConstraint {
            map,
            charts,
            margin: SEAM_MARGIN,
        }
    }

    /// The same constraint with seam margin `margin` instead of [`SEAM_MARGIN`] (a fraction
    /// in \[0, 0.5\]: a smaller one lets boundary copies nearer their seams).
    pub fn with_margin(self, margin: f64) -> Self {
        SurfaceConstraint { margin, ..self }
    }

    fn tangents(&self, c: &NodeChart) -> [DVec3; 2] {
        self.tangents_at(c, c.u0)
    }

    fn tangents_at(&self, c: &NodeChart, u: DVec3) -> [DVec3; 2] {
        let n = c.motion.dofs().min(2);
        let mut t = [DVec3::ZERO; 2];
        for (k, tk) in t.iter_mut().enumerate().take(n) {
            let axis = c.axes[k];
            let (mut lo, mut hi) = (u, u);
            lo[axis] = (u[axis] - c.h).max(0.0);
            hi[axis] = (u[axis] + c.h).min(1.0);
            let du = hi[axis] - lo[axis];
            if du > 0.0 {
                *tk = (self.map.surface_point(hi) - self.map.surface_point(lo)) / du;
            }
        }
        t
    }

    /// The parameter of the surface point nearest `to` in the linearisation at `u0`, and
    /// that surface point.
    pub fn pull_back(&self, node: u32, to: DVec3) -> Option<(DVec3, DVec3)> {
        let c = self.charts.get(node as usize)?;
        let n = c.motion.dofs();
        if n == 0 || n > 2 {
            return None;
        }
        let mut u = c.u0;
        let mut p = self.map.surface_point(u);
        for _ in 0..PULL_BACK_STEPS {
            // Gauss–Newton: normal equations JᵀJ Δu = Jᵀ r with J = ∂S/∂u at the current u.
            let t = self.tangents_at(c, u);
            let (g11, g12, g22) = (t[0].dot(t[0]), t[0].dot(t[1]), t[1].dot(t[1]));
            let r = to - p;
            let delta = if n == 1 {
                if g11 <= 0.0 {
                    return None;
                }
                [t[0].dot(r) / g11, 0.0]
            } else {
                let det = g11 * g22 - g12 * g12;
                // Relative test: the tangents are (nearly) parallel.
                if det.partial_cmp(&(1e-14 * g11 * g22)) != Some(std::cmp::Ordering::Greater) {
                    return None;
                }
                let (b1, b2) = (t[0].dot(r), t[1].dot(r));
                [(g22 * b1 - g12 * b2) / det, (g11 * b2 - g12 * b1) / det]
            };
            for (k, d) in delta.iter().enumerate().take(n) {
                let axis = c.axes[k];
                let (lo, hi) = bounds(c, axis, self.margin);
                u[axis] = (u[axis] + d).clamp(lo, hi);
            }
            p = self.map.surface_point(u);
        }
        p.is_finite().then_some((u, p))
    }
}

impl NodeConstraint for SurfaceConstraint<'_> {
    fn motion(&self, node: u32) -> NodeMotion {
        self.charts
            .get(node as usize)
            .map_or(NodeMotion::Fixed, |c| c.motion)
    }

    fn frame(&self, node: u32, _pos: DVec3) -> DMat3 {
        let Some(c) = self.charts.get(node as usize) else {
            return DMat3::IDENTITY;
        };
        let t = self.tangents(c);
        let e1 = t[0].normalize_or_zero();
        if e1 == DVec3::ZERO {
            return DMat3::IDENTITY;
        }
        let e2 = match c.motion {
            NodeMotion::Surface => (t[1] - t[1].dot(e1) * e1).normalize_or_zero(),
            _ => e1.any_orthonormal_vector(),
        };
        if e2 == DVec3::ZERO {
            return DMat3::IDENTITY;
        }
        DMat3::from_cols(e1, e2, e1.cross(e2))
    }

    fn project(&self, node: u32, _from: DVec3, to: DVec3) -> Option<DVec3> {
        match self.motion(node) {
            NodeMotion::Free => Some(to),
            NodeMotion::Fixed => None,
            NodeMotion::Surface | NodeMotion::Curve => self.pull_back(node, to).map(|(_, p)| p),
        }
    }

    fn param(&self, node: u32, pos: DVec3) -> Option<[f64; 2]> {
        let c = self.charts.get(node as usize)?;
        let (u, _) = self.pull_back(node, pos)?;
        let n = c.motion.dofs();
        Some([u[c.axes[0]], if n == 2 { u[c.axes[1]] } else { 0.0 }])
    }

    fn eval_param(&self, node: u32, t: [f64; 2]) -> Option<(DVec3, [DVec3; 2])> {
        let c = self.charts.get(node as usize)?;
        let n = c.motion.dofs();
        if n == 0 || n > 2 {
            return None;
        }
        let mut u = c.u0;
        for (k, &tk) in t.iter().enumerate().take(n) {
            let (lo, hi) = bounds(c, c.axes[k], self.margin);
            u[c.axes[k]] = tk.clamp(lo, hi);
        }
        let p = self.map.surface_point(u);
        p.is_finite().then(|| (p, self.tangents_at(c, u)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::resources::{RadialMap, RadialShape};

    fn sphere() -> RadialMap {
        RadialMap::new(DVec3::ZERO, RadialShape::Ellipsoid { radii: DVec3::ONE }, 8)
    }

    /// A face node pulled towards (and past) its seam stops at the margin; a seam node
    /// pulled past a cube corner likewise; a target inside the margin is reached exactly.
    #[test]
    fn boundary_nodes_keep_the_seam_margin() {
        let map = sphere();
        let charts = [
            NodeChart {
                motion: NodeMotion::Surface,
                u0: DVec3::new(0.5, 0.125, 1.0),
                axes: [0, 1],
                h: 0.01,
            },
            NodeChart {
                motion: NodeMotion::Curve,
                u0: DVec3::new(0.75, 0.0, 1.0),
                axes: [0, 1],
                h: 0.01,
            },
        ];
        let c = SurfaceConstraint::new(&map, &charts);
        // Past the seam y = 0 of the face z = 1: onto the neighbouring face y = 0.
        let beyond = map.surface_point(DVec3::new(0.5, 0.0, 0.8));
        let (u, p) = c.pull_back(0, beyond).unwrap_or_default();
        assert!((u.y - SEAM_MARGIN * 0.125).abs() < 1e-15, "{u:?}");
        assert!((p - map.surface_point(u)).length() < 1e-15);
        // The seam node past the corner x = 1.
        let beyond = map.surface_point(DVec3::new(1.0, 0.2, 1.0));
        let (u, _) = c.pull_back(1, beyond).unwrap_or_default();
        assert!((u.x - (1.0 - SEAM_MARGIN * 0.25)).abs() < 1e-15, "{u:?}");
        // Inside the margin the pull-back finds the point.
        let target = DVec3::new(0.4, 0.1, 1.0);
        let (u, _) = c
            .pull_back(0, map.surface_point(target))
            .unwrap_or_default();
        assert!((u - target).length() < 1e-9, "{u:?}");
        // eval_param clamps the same way.
        let (p, _) = c.eval_param(0, [0.5, -1.0]).unwrap_or_default();
        let expect = map.surface_point(DVec3::new(0.5, SEAM_MARGIN * 0.125, 1.0));
        assert!((p - expect).length() < 1e-15);
    }
}
