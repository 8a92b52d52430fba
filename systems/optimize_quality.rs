//! Worst-scaled-Jacobian optimisation of the pillowed T-mesh (paper §3.3, Eq. 3–4, Fig. 10).
//!
//! Reads: `INPUT_MESH` (the chord retry's distances), `PILLOW`, `PILLOW_POS`, `SMOOTH_POS`,
//! `SURFACE_MAP`, config `untangle`, `optimize`.
//! Writes: `CONTROL_POINTS` (component `ControlPoint` on every node, resource
//! `quality_report`). For each node the position maximising the worst corner scaled
//! Jacobian over its adjacent virtual hexes (an element with an edge T-junction counts as 2,
//! with a face T-junction as 4), after a global untangling phase (`quality::untangle`:
//! regularised shape energy over all interior nodes at once, L-BFGS, which the per-node LP
//! cannot replace on regionally folded octrees), by an exact small LP per node
//! (`quality::optimize`: the corner determinants are affine in the node position), over the
//! colour classes of a deterministic graph colouring (parallel within a class, Gauss–Seidel
//! between classes), until the worst value stops improving. Boundary copies are optimised
//! within the surface as in `smooth`.
//!
//! Retries: when the attempt from the smoothed positions leaves inverted elements (at most
//! `optimize.retry_max_fraction` of them), untangling and optimisation run again, up to
//! `optimize.retries` times, until one attempt leaves none: from the pillowed (unsmoothed)
//! positions, then from the smoothed and the pillowed positions with the other
//! `untangle.boundary` mode (copies fixed instead of sliding). The best attempt is kept
//! (fewer inverted elements, then the higher worst value); `quality.attempts` in the report
//! lists all. When the kept attempt is untangled with sliding copies but the midpoint of a
//! boundary edge lies farther than [`CHORD_RETRY`] × ε · diagonal from the mesh, one more
//! attempt runs from its start with the copies fixed in the untangler, kept when it is
//! untangled and its chords are closer (diagnostic `boundary_chord`). When the kept attempt
//! is untangled but its worst value is below
//! `optimize.retry_below`, one more attempt runs from its start with the boundary copies
//! allowed nearer their seams (`optimize.retry_seam_margin`), and the better is kept.
//! Where the untangler ends depends on where it starts and on which nodes move, and no
//! single start is best on every mesh. Every attempt is deterministic, so the kept
//! one is too. Cost: O(sweeps · virtual hexes · LP) per attempt.
//!
//! Errors: when the kept attempt still has inverted elements the stage fails with
//! `QualityError::TmeshInverted` (count, worst value, centre of the worst element), unless
//! `optimize.allow_inverted`, which keeps the result with the `tmesh_inverted` diagnostic.

use crate::access::Data;
use crate::components::{ControlPoint, PillowPos, SmoothPos};
use crate::config::Config;
use crate::error::StageError;
use crate::octree::thickness::Thickness;
use crate::profile::PhaseClock;
use crate::quality::columns::{gather, scatter};
use crate::quality::surface::{SurfaceConstraint, SEAM_MARGIN};
use crate::quality::{self, QualityError, QualityReport, QualityTopology};
use crate::resources::{QualityAttempt, QualityStart, QualityStats};
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};
use glam::DVec3;

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::OptimizeQuality,
    kind: StageKind::Numeric,
    reads: Data::INPUT_MESH
        .union(Data::PILLOW)
        .union(Data::PILLOW_POS)
        .union(Data::SMOOTH_POS)
        .union(Data::SURFACE_MAP),
    writes: Data::CONTROL_POINTS,
    summary: "global untangling (L-BFGS), then per-node LP maximising the worst scaled Jacobian over virtual hexes",
    config_changed: |a: &Config, b: &Config| a.optimize != b.optimize || a.untangle != b.untangle,
    run,
};

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let qm = ctx.res.quality_mesh.as_ref().ok_or(StageError::Missing {
        what: "quality_mesh",
    })?;
    let map = ctx.res.surface_map.clone().ok_or(StageError::Missing {
        what: "surface_map",
    })?;
    let smooth = ctx.res.smooth_report.clone().ok_or(StageError::Missing {
        what: "smooth_report",
    })?;
    // The phases add up over the attempts.
    let mut clock = PhaseClock::start();
    let mut attempt = |start: QualityStart, sliding: bool, margin: f64| -> Result<_, StageError> {
        let constraint = SurfaceConstraint::new(map.as_ref(), &qm.charts).with_margin(margin);
        let mut pos = match start {
            QualityStart::Smoothed => gather::<SmoothPos>(ctx.world, &qm.nodes, |p| p.0)?,
            QualityStart::Pillowed => gather::<PillowPos>(ctx.world, &qm.nodes, |p| p.0)?,
        };
        clock.lap("start positions");
        let mut untangle_cfg = ctx.config.untangle.clone();
        untangle_cfg.boundary = sliding;
        let untangle = quality::untangle_with_progress(
            &qm.topology,
            &mut pos,
            &constraint,
            &untangle_cfg,
            ctx.progress,
        )?;
        clock.lap("untangling");
        let optimize = quality::optimize_with_progress(
            &qm.topology,
            &mut pos,
            &constraint,
            &ctx.config.optimize,
            ctx.progress,
        )?;
        clock.lap("optimisation");
        let summary = QualityAttempt {
            start,
            sliding_boundary: sliding,
            seam_margin: margin,
            negative_before: untangle.before.negative,
            untangle_rounds: untangle.rounds,
            sweeps: optimize.sweeps,
            negative: optimize.after.negative,
            worst: optimize.after.worst,
        };
        Ok((pos, untangle, optimize, summary))
    };
    let sliding = ctx.config.untangle.boundary;
    let plan = [
        (QualityStart::Smoothed, sliding),
        (QualityStart::Pillowed, sliding),
        (QualityStart::Smoothed, !sliding),
        (QualityStart::Pillowed, !sliding),
    ];
    let mut best = attempt(plan[0].0, plan[0].1, SEAM_MARGIN)?;
    let mut attempts = vec![best.3.clone()];
    let retry = best.2.after.negative as f64
        <= ctx.config.optimize.retry_max_fraction * best.2.after.elements as f64;
    let n_retries = if retry {
        ctx.config.optimize.retries as usize
    } else {
        0
    };
    for &(start, sliding) in plan.iter().skip(1).take(n_retries) {
        if best.3.negative == 0 {
            break;
        }
        let other = attempt(start, sliding, SEAM_MARGIN)?;
        attempts.push(other.3.clone());
        if better(&other.3, &best.3) {
            best = other;
        }
    }
    // The chord retry: untangled with sliding copies, but a boundary edge has left the
    // surface.
    // The surface's triangle grid is built only when the retry can apply.
    let mut diagnostics = Vec::new();
    if best.3.negative == 0 && best.3.sliding_boundary && ctx.config.optimize.retries > 0 {
        let mesh = &ctx.res.input_mesh;
        let tol = ctx.config.refine.eps * mesh.diagonal();
        let surface = Thickness::new(&mesh.positions, &mesh.triangles);
        let chord = |pos: &[DVec3]| chord_deviation(qm, pos, &surface) / tol;
        let before = chord(&best.0);
        if before > CHORD_RETRY {
            let other = attempt(best.3.start, false, SEAM_MARGIN)?;
            attempts.push(other.3.clone());
            let after = chord(&other.0);
            let keep = other.3.negative == 0 && after < before;
            diagnostics.push(Diagnostic::new(
                "boundary_chord",
                format!(
                    "a boundary edge's midpoint was {before:.2} ε·diagonal from the mesh after \
                     the untangler slid the boundary copies; with the copies fixed it is \
                     {after:.2} ({} inverted, worst {:.3e}): {}",
                    other.3.negative,
                    other.3.worst,
                    if keep { "kept" } else { "not kept" }
                ),
            ));
            if keep {
                best = other;
            }
        }
    }
    // The quality retry: untangled, but poor.
    let cfg = &ctx.config.optimize;
    if best.3.negative == 0 && best.3.worst < cfg.retry_below {
        let other = attempt(best.3.start, best.3.sliding_boundary, cfg.retry_seam_margin)?;
        attempts.push(other.3.clone());
        if better(&other.3, &best.3) {
            best = other;
        }
    }
    let (pos, untangle, report, kept) = best;
    if report.after.negative > 0 && !ctx.config.optimize.allow_inverted {
        return Err(inverted_error(&qm.topology, &pos, &report.after, attempts.len()).into());
    }
    if report.after.negative > 0 {
        diagnostics.push(Diagnostic::new(
            "tmesh_inverted",
            format!(
                "{} of {} T-mesh elements keep a negative scaled Jacobian after {} sweeps \
                 (worst {:.3e})",
                report.after.negative, report.after.elements, report.sweeps, report.after.worst
            ),
        ));
    }
    let nodes = qm.nodes.clone();
    let n_items = u64::from(report.sweeps) * nodes.len() as u64;
    let stats = QualityStats {
        pillow: qm.summary.clone(),
        smooth,
        untangle,
        optimize: report,
        start: kept.start,
        sliding_boundary: kept.sliding_boundary,
        attempts,
    };
    scatter(ctx.world, &nodes, &pos, ControlPoint)?;
    ctx.res.quality_report = Some(stats);
    clock.lap("write-back");
    Ok(StageReport {
        n_items,
        diagnostics,
        phases: clock.into_phases(),
    })
}

/// Whether attempt `a` beats `b`: fewer inverted elements, then a higher worst value.
fn better(a: &QualityAttempt, b: &QualityAttempt) -> bool {
    a.negative < b.negative || (a.negative == b.negative && a.worst > b.worst)
}

/// [`QualityError::TmeshInverted`] for the kept positions: where the worst element is.
fn inverted_error(
    topo: &QualityTopology,
    pos: &[DVec3],
    after: &QualityReport,
    attempts: usize,
) -> QualityError {
    // The first element of lowest quality (`min_by` keeps the first of equal ones).
    let at = topo
        .vhex
        .element_qualities(pos)
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .and_then(|(e, _)| topo.hexes.get(e))
        .map_or(DVec3::NAN, |hex| quality::hex_centre(hex, pos));
    QualityError::TmeshInverted {
        negative: after.negative,
        elements: after.elements,
        worst: after.worst,
        attempts,
        at: at.to_array(),
    }
}

/// The chord retry's threshold, in ε · diagonal: when the kept attempt slid the boundary
/// copies (`untangle.boundary`) and the midpoint of one of the boundary quads' edges lies
/// farther than this from the input mesh, one more attempt runs from the same start with the
/// copies fixed in the untangler (the per-node LP still slides them), and it is kept when it
/// leaves no inverted element and a smaller such distance. The spline's boundary runs close
/// to those chords (the bicubic through the copies), so this bounds how far the sliding
/// alone takes it off the surface: on bunny_closed the untangler slid a crease copy 24.9
/// ε · diagonal from its home, the edge it ends grew from 10.9 to 29.5 ε · diagonal and its
/// midpoint 8.5 off the mesh, and the spline's boundary missed the mesh by 4.1e-2 × diagonal
/// there; with the copies fixed 3.7 and 4.8e-3 (ARCHITECTURE.md "A retry when sliding takes
/// the boundary off the surface"). At the defaults the paper-sized meshes stay below 2
/// (duck_319 1.91, cow_3661 1.87, bunny_4833's kept attempt has fixed copies).
pub const CHORD_RETRY: f64 = 2.0;

/// The largest distance from the input surface (`surface`) of the midpoint of an edge of a
/// pillow hex's outer quad (its corners 4..8, the copies) at positions `pos`. Deterministic:
/// a maximum, in any order.
pub fn chord_deviation(
    qm: &crate::resources::QualityMesh,
    pos: &[DVec3],
    surface: &Thickness<'_>,
) -> f64 {
    let pillow = qm.hexes.get(qm.first_pillow_hex as usize..).unwrap_or(&[]);
    crate::par::map(pillow, |h| {
        (0..4)
            .map(|i| {
                let (a, b) = (h[4 + i] as usize, h[4 + (i + 1) % 4] as usize);
                match (pos.get(a), pos.get(b)) {
                    (Some(&p), Some(&q)) => surface.distance(0.5 * (p + q)),
                    _ => 0.0,
                }
            })
            .fold(0.0f64, f64::max)
    })
    .into_iter()
    .fold(0.0f64, f64::max)
}
