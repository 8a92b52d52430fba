//! Where the Bézier elements that the certificate does not prove positive fold.
//!
//! `cargo run --release --example fold_sites -- STATE_FILE [GRID]`: loads a state saved after
//! a run with the spline stages (`tsolid build MESH --set spline.enabled=true --save-state
//! S`), certifies every Bézier element at `jacobians.certificate_depth` and, for each one
//! not certified positive, prints its Gauss-point worst, its class, the smallest scaled
//! Jacobian on a dense (GRID+1)³ lattice of its parameter box (default GRID 40, points 1e-4
//! inside the faces) with where it is, the fraction of lattice points that are negative, the
//! certificate's first witness point and the smallest Bernstein coefficient of det J's
//! numerator; then its active functions: how many, how many the optimisation may move
//! (interior nodes), how many are boundary copies still moved by the boundary fitting, and
//! which of its faces are boundary faces (all weights zero there); then its parametric box's
//! extent, its class at the next three certificate depths, and the smallest ratio
//! det(GᵀG) / (tr(GᵀG)/3)³ over a 13³ lattice of its basis gradients G (one row ∇R_A per
//! active function, independent of the control points; 0 where no control points give a
//! positive Jacobian, 1 where the gradients are isotropic).

use anyhow::Context;
use glam::DVec3;
use tsolid::bezier::jacobian::{
    cancelled_or_as_is, classify, det_numerator, scaled_jacobian, witnesses,
};
use tsolid::bezier::CertificateClass;
use tsolid::components::{BezierCell, BezierGeometry, BezierOperator};
use tsolid::Engine;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().context("usage: fold_sites STATE_FILE [GRID]")?;
    let grid: usize = args.next().map_or(Ok(40), |g| g.parse())?;
    let engine = Engine::load_state(std::fs::File::open(&path).context(path)?)?;
    #[allow(clippy::type_complexity)]
    let mut cells: Vec<(u32, u32, bool, BezierGeometry, BezierOperator, [i64; 3])> = engine
        .world()
        .query::<(&BezierCell, &BezierGeometry, &BezierOperator)>()
        .iter()
        .map(|(c, g, o)| {
            (
                c.order,
                c.element,
                c.reconciled,
                g.clone(),
                o.clone(),
                std::array::from_fn(|k| c.hi[k] - c.lo[k]),
            )
        })
        .collect();
    let res = engine.resources();
    let model = res.tspline.as_ref().context("no T-spline in the state")?;
    let qm = res
        .quality_mesh
        .as_ref()
        .context("no quality mesh in the state")?;
    let fit = res
        .spline_fit
        .as_ref()
        .context("no spline fit in the state")?;
    let tmesh = model
        .control_points(engine.world(), qm)
        .context("a control point is missing")?;
    let free = tsolid::systems::extract_bezier::movable_functions(model, qm);
    let movable = |f: u32| free[f as usize];
    cells.sort_by_key(|c| c.0);
    let depth = engine.config().jacobians.certificate_depth;
    let inset = DVec3::splat(1e-4);
    let weights = vec![1.0; tmesh.len()];
    let lattice = tsolid::bezier::lattice::lattice(13);
    for (order, element, zone, g, op, extent) in &cells {
        let functions = &op.functions;
        let b = g.to_rational();
        let (gauss, class) = classify(&b, depth);
        if class == CertificateClass::CertifiedPositive {
            continue;
        }
        let bc = cancelled_or_as_is(&b);
        let mut worst = (f64::INFINITY, DVec3::ZERO);
        let mut negative = 0usize;
        for k in 0..=grid {
            for j in 0..=grid {
                for i in 0..=grid {
                    let s = (DVec3::new(i as f64, j as f64, k as f64) / grid as f64)
                        .clamp(inset, DVec3::ONE - inset);
                    let v = scaled_jacobian(bc.eval_with_jacobian(s).1);
                    negative += usize::from(v < 0.0);
                    if v < worst.0 {
                        worst = (v, s);
                    }
                }
            }
        }
        let witness = witnesses(&b, depth, 1).first().copied();
        let free = functions.iter().filter(|&&f| movable(f)).count();
        let fitted = functions
            .iter()
            .filter(|&&f| !movable(f) && fit.control[f as usize] != tmesh[f as usize])
            .count();
        let (_, faces) = b.cancelled_homogeneous();
        println!(
            "bezier {order} element {element} zone {zone} gauss {gauss:.4} {class:?} \
             dense min {:.4} at {:.3} negative {:.5} witness {witness:?} min coefficient {:.3e} \
             functions {} free {free} fitted {fitted} boundary faces {faces:?}",
            worst.0,
            worst.1,
            negative as f64 / ((grid + 1).pow(3)) as f64,
            det_numerator(&bc).min_coeff(),
            functions.len()
        );
        let deeper: Vec<_> = (depth + 1..=depth + 3).map(|d| classify(&b, d).1).collect();
        let cell = tsolid::bezier::optimize::SplineCell {
            functions: &op.functions,
            operator: &op.operator,
        };
        let (grads, _) =
            tsolid::bezier::lattice::basis_gradients(&cell, &weights, &fit.control, &lattice);
        let mut rank = (f64::INFINITY, DVec3::ZERO);
        for (q, s) in lattice.iter().enumerate() {
            let m = grads.iter().fold(glam::DMat3::ZERO, |m, g| {
                let v = g[q];
                m + glam::DMat3::from_cols(v * v.x, v * v.y, v * v.z)
            });
            let tr = (m.x_axis.x + m.y_axis.y + m.z_axis.z) / 3.0;
            let ratio = m.determinant() / (tr * tr * tr);
            if ratio < rank.0 {
                rank = (ratio, *s);
            }
        }
        println!(
            "  box extent {extent:?} (units of 2^-20); at depths {}..{}: {deeper:?}; basis \
             gradient rank ratio min {:.3e} at {:.3}",
            depth + 1,
            depth + 3,
            rank.0,
            rank.1
        );
    }
    Ok(())
}
