//! Mass-centre smoothing (paper §3.3 "each node is moved towards the mass center using its
//! neighboring elements"), Jacobi style with a quality guard.
//!
//! One iteration:
//! 1. For every node (in parallel, reading the current array only): the target is the mean of
//!    the centroids of the elements having the node as a corner; the proposal is
//!    `x + ω (target − x)`. `Surface`/`Curve` nodes keep only the tangential part of the move
//!    (in [`NodeConstraint::frame`]) and are mapped back by [`NodeConstraint::project`];
//!    `Fixed` nodes stay.
//! 2. A proposal is accepted iff the worst corner scaled Jacobian over the corners of the
//!    adjacent (virtual) hexes that depend on the node does not drop below
//!    `min(current value, floor)`: moves may trade quality above [`SmoothConfig::floor`]
//!    for smoothness, never below it, and never make an already-bad neighbourhood worse.
//! 3. The accepted moves are written into a next-array; since they were tested one at a time,
//!    every moved node is re-checked with all moves applied and failing ones are reverted
//!    until none fails. Every corner that changed depends on a moved node that passed, so the
//!    global worst never falls below `min(previous worst, floor)`. Then the arrays swap.
//!
//! Deterministic and thread-count independent: every decision reads a fixed array.

use glam::DVec3;

use super::{check, hex_centre, NodeConstraint, NodeMotion, QualityError, QualityTopology};
use crate::par;

/// Smoothing parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmoothConfig {
    /// Jacobi iterations. Default 10 (smoothing only prepares the optimiser).
    pub iterations: u32,
    /// Relaxation: fraction of the way to the mass centre per iteration. Default 0.5
    /// (damped Jacobi; 1.0 oscillates on graded meshes). Range (0, 1].
    pub omega: f64,
    /// Quality floor of the acceptance rule (module docs). Default 0.3 (the goal for
    /// the worst scaled Jacobian). Range [0, 1].
    pub floor: f64,
}

impl SmoothConfig {
    /// The defaults (see the field docs).
    pub fn paper_defaults() -> Self {
        SmoothConfig {
            iterations: 10,
            omega: 0.5,
            floor: 0.3,
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), QualityError> {
        check(
            "smooth.omega",
            self.omega,
            self.omega > 0.0 && self.omega <= 1.0,
            "0 < omega <= 1",
        )?;
        check(
            "smooth.floor",
            self.floor,
            (0.0..=1.0).contains(&self.floor),
            "0 <= floor <= 1",
        )?;
        check(
            "smooth.iterations",
            f64::from(self.iterations),
            self.iterations <= 100_000,
            "at most 100000",
        )
    }
}

/// What smoothing did.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SmoothReport {
    /// Iterations run.
    pub iterations: u32,
    /// Node moves kept, summed over iterations.
    pub moved: u64,
    /// Proposals rejected by the per-node test, summed over iterations.
    pub rejected: u64,
    /// Moves reverted by the joint re-check, summed over iterations.
    pub reverted: u64,
    /// Worst element quality before.
    pub worst_before: f64,
    /// Worst element quality after.
    pub worst_after: f64,
}

/// Removes the non-tangential part of `d` for a constrained node.
pub(crate) fn tangential<C: NodeConstraint + ?Sized>(
    constraint: &C,
    motion: NodeMotion,
    node: u32,
    x: DVec3,
    d: DVec3,
) -> DVec3 {
    match motion {
        NodeMotion::Free => d,
        NodeMotion::Fixed => DVec3::ZERO,
        NodeMotion::Surface | NodeMotion::Curve => {
            let m = constraint.frame(node, x);
            let mut out = d.dot(m.x_axis) * m.x_axis;
            if motion == NodeMotion::Surface {
                out += d.dot(m.y_axis) * m.y_axis;
            }
            out
        }
    }
}

/// Smooths `pos` in place (module docs).
pub fn smooth<C: NodeConstraint + ?Sized>(
    topo: &QualityTopology,
    pos: &mut [DVec3],
    constraint: &C,
    cfg: &SmoothConfig,
) -> Result<SmoothReport, QualityError> {
    cfg.validate()?;
    topo.check_positions(pos)?;
    let worst_before = topo.worst(pos);
    let mut report = SmoothReport {
        iterations: 0,
        moved: 0,
        rejected: 0,
        reverted: 0,
        worst_before,
        worst_after: worst_before,
    };
    let mut next = pos.to_vec();
    for _ in 0..cfg.iterations {
        let cur: &[DVec3] = pos;
        let proposals = par::map_range(topo.n_nodes, |i| {
            let node = i as u32;
            let motion = constraint.motion(node);
            let elems = topo.node_elements(node);
            if motion == NodeMotion::Fixed || elems.is_empty() {
                return None;
            }
            let x = cur[i];
            let mut target = DVec3::ZERO;
            for &e in elems {
                target += hex_centre(&topo.hexes[e as usize], cur);
            }
            target /= elems.len() as f64;
            let d = tangential(constraint, motion, node, x, cfg.omega * (target - x));
            if d == DVec3::ZERO {
                return None;
            }
            let y = if motion == NodeMotion::Free {
                x + d
            } else {
                constraint.project(node, x, x + d)?
            };
            if !y.is_finite() || y == x {
                return None;
            }
            let before = topo.local_worst(cur, node, x);
            let after = topo.local_worst(cur, node, y);
            Some((y, before.min(cfg.floor), after >= before.min(cfg.floor)))
        });
        next.copy_from_slice(pos);
        let mut moved: Vec<(u32, f64)> = Vec::new();
        for (i, p) in proposals.iter().enumerate() {
            if let Some((y, bound, ok)) = *p {
                if ok {
                    next[i] = y;
                    moved.push((i as u32, bound));
                } else {
                    report.rejected += 1;
                }
            }
        }
        loop {
            let nx: &[DVec3] = &next;
            let fails = par::map(&moved, |&(node, bound)| {
                topo.local_worst(nx, node, nx[node as usize]) < bound
            });
            if !fails.iter().any(|&f| f) {
                break;
            }
            let mut kept = Vec::with_capacity(moved.len());
            for (&(node, bound), &f) in moved.iter().zip(&fails) {
                if f {
                    next[node as usize] = pos[node as usize];
                    report.reverted += 1;
                } else {
                    kept.push((node, bound));
                }
            }
            moved = kept;
        }
        report.moved += moved.len() as u64;
        report.iterations += 1;
        pos.copy_from_slice(&next);
        if moved.is_empty() {
            break;
        }
    }
    report.worst_after = topo.worst(pos);
    Ok(report)
}
