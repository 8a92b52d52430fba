//! The T-spline stages (§3.4, §4) on a real mesh: topology tied to the pillowed T-mesh,
//! Bézier entities consistent with their operators, certificate bookkeeping, `.iga` round
//! trip, access declarations.

mod common;

use std::collections::BTreeMap;

use glam::DVec3;
use tsolid::bezier::fidelity::{boundary_samples, FIDELITY_SAMPLES};
use tsolid::bezier::CertificateClass;
use tsolid::components::{BezierCell, BezierGeometry, BezierOperator, BezierQuality, ControlPoint};
use tsolid::octree::surface_error::point_triangle_distance;
use tsolid::{Config, Engine, StageId};

/// The coarse duck without the boundary fitting: the control points start as the T-mesh
/// nodes, no Bézier sample is negative, so the tests below see the LP guard alone and fold
/// the spline themselves.
fn engine() -> Engine {
    engine_with(|c| c.spline.fit_iterations = 0)
}

/// Control points of boundary copies (nodes not free in the T-mesh optimisation) that differ
/// from their T-mesh node.
fn moved_boundary_copies(e: &Engine) -> usize {
    fitted_functions(e).iter().filter(|&&m| m).count()
}

/// Per spline function: whether it is a boundary copy whose control point differs from its
/// T-mesh node (the boundary fitting moved it and no retreat put it back).
fn fitted_functions(e: &Engine) -> Vec<bool> {
    let res = e.resources();
    let model = res.tspline.as_ref().expect("tspline");
    let qm = res.quality_mesh.as_ref().expect("quality mesh");
    let fit = res.spline_fit.as_ref().expect("extract_bezier ran");
    model
        .control_index
        .iter()
        .enumerate()
        .map(|(a, &i)| {
            qm.charts[i as usize].motion != tsolid::quality::NodeMotion::Free
                && e.world()
                    .get::<&ControlPoint>(qm.nodes[i as usize])
                    .map(|p| p.0 != fit.control[a])
                    .unwrap_or(true)
        })
        .collect()
}

fn engine_with(edit: impl FnOnce(&mut Config)) -> Engine {
    let mut c = Config::paper_defaults();
    c.optimize.max_sweeps = 3;
    c.optimize.allow_inverted = true;
    c.untangle.max_rounds = 3;
    c.jacobians.certificate_depth = 0;
    c.spline.enabled = true;
    // A coarse adaptive octree (levels 2–3, with T-junctions) keeps the test short: the spline
    // stages are slow at the default ε (README "Status").
    c.refine.min_level = 2;
    c.refine.max_level = 3;
    edit(&mut c);
    let mut e = Engine::new(common::load("paper/duck_319.obj"), c).expect("valid config");
    e.run().expect("pipeline runs");
    e
}

#[test]
fn spline_stages_agree_with_the_tmesh_and_with_each_other() {
    let e = engine();
    let res = e.resources();
    let model = res.tspline.as_ref().expect("build_tspline ran");
    let qm = res.quality_mesh.as_ref().expect("pillow ran");
    // One T-spline node per pillowed T-mesh node, each tied to a distinct one.
    assert_eq!(model.topology.nodes.len(), qm.nodes.len());
    let mut seen = model.control_index.clone();
    seen.sort_unstable();
    seen.dedup();
    assert_eq!(seen.len(), qm.nodes.len(), "control_index is a bijection");
    let k = &model.summary.kinds;
    assert_eq!(k.extraordinary, 8);
    assert_eq!(k.partial_extraordinary_boundary, 8, "A'..H'");
    assert_eq!(
        model.summary.n_elements,
        qm.hexes.len(),
        "octree leaves + pillow hexes"
    );

    // Bézier entities: every T-mesh element has at least one; counts agree with the report.
    let world = e.world();
    let report = res.bezier_report.as_ref().expect("certify_jacobians ran");
    let mut per_element: BTreeMap<u32, usize> = BTreeMap::new();
    let mut n = 0;
    let (mut zone_cells, mut zone_elements) = (0usize, std::collections::BTreeSet::new());
    let tmesh: Vec<DVec3> = model
        .control_index
        .iter()
        .map(|&i| {
            world
                .get::<&ControlPoint>(qm.nodes[i as usize])
                .expect("cp")
                .0
        })
        .collect();
    // The spline's control points: the T-mesh nodes, interior ones moved by the control-point
    // optimisation, boundary copies (and A'..H') by the boundary fitting only.
    let fit = res.spline_fit.as_ref().expect("extract_bezier ran");
    let control = fit.control.clone();
    assert_eq!(control.len(), tmesh.len());
    let b = fit.boundary;
    eprintln!("boundary fitting: {b:?}");
    assert_eq!(
        (moved_boundary_copies(&e), b.fitted_points),
        (0, 0),
        "{b:?}"
    );
    let r = &fit.report;
    eprintln!("control-point optimisation: {r:?}");
    assert!(r.worst_after >= r.worst_before, "{r:?}");
    assert!(r.negative_after <= r.negative_before, "{r:?}");
    assert!(r.moves == 0 || r.moved_nodes > 0, "{r:?}");
    let moved = control.iter().zip(&tmesh).filter(|(a, b)| a != b).count();
    assert_eq!(moved as u64, r.moved_nodes + b.fitted_points, "{r:?}");
    // Without the global untangling (no negative sample here: it does not run), the LP
    // guard keeps the control net's worst corner at or above min(the T-mesh's worst, net
    // floor).
    let tmesh_worst = res.quality_report.as_ref().expect("quality").after().worst;
    let floor = e.config().spline.optimize_net_floor;
    assert_eq!(r.untangle_rounds, 0, "{r:?}");
    assert_eq!(r.untangle_negative_after, r.negative_before, "{r:?}");
    assert!(r.net_worst_after >= tmesh_worst.min(floor), "{r:?}");
    for (cell, op, geo, q) in world
        .query::<(
            &BezierCell,
            &BezierOperator,
            &BezierGeometry,
            &BezierQuality,
        )>()
        .iter()
    {
        n += 1;
        *per_element.entry(cell.element).or_default() += 1;
        assert_eq!(op.operator.len(), 64 * op.functions.len());
        assert!(
            (0..3).all(|a| cell.lo[a] < cell.hi[a]),
            "{cell:?}: empty box"
        );
        assert!(
            op.functions.windows(2).all(|w| w[0] < w[1]),
            "sorted, unique"
        );
        // B-spline → Bernstein coefficients are non-negative (kept by averaging).
        assert!(op.operator.iter().all(|&v| v >= -1e-12), "{cell:?}");
        // The stored rational form is the operator applied to the control points (w ≡ 1).
        for j in 0..64 {
            let (mut w, mut p) = (0.0, DVec3::ZERO);
            for (r, &f) in op.functions.iter().enumerate() {
                let m = op.operator[64 * r + j];
                w += m;
                p += m * control[f as usize];
            }
            assert!((w - geo.weights[j]).abs() <= 1e-12 * w.abs().max(1.0));
            let scale = p.length().max(1.0);
            assert!((p - geo.weighted_points[j]).length() <= 1e-10 * scale);
        }
        assert!((0..=2).contains(&q.certificate));
        // All Bézier weights > 0 inside the element: the body weights, and every weight once
        // the whole zero faces of the boundary convention are cancelled (what bezier.vtu
        // writes); every function vanishes on the boundary, so no face is zero only in part.
        let bez = geo.to_rational();
        for j in (0..64).filter(|j| {
            [j % 4, (j / 4) % 4, j / 16]
                .iter()
                .all(|&c| c == 1 || c == 2)
        }) {
            assert!(geo.weights[j] > 0.0, "{cell:?}: body weight {j}");
        }
        let (cancelled, _) = bez
            .cancel_zero_faces()
            .unwrap_or_else(|err| panic!("{cell:?}: {err}"));
        assert!(cancelled.weights.iter().all(|&w| w > 0.0), "{cell:?}");
        zone_cells += usize::from(cell.reconciled);
        if cell.reconciled {
            zone_elements.insert(cell.element);
        }
    }
    // The reconciled zone is local: it follows the supports that wrap around the 12 cube
    // edges (every zone element lies within one support width of a cube edge) and covers a
    // minority of the Bézier cells.
    let t = &model.topology;
    let side = t.placement.side();
    for &el in &zone_elements {
        let pe = &t.placement.elements()[el as usize];
        let reach = t.ien[el as usize]
            .iter()
            .flat_map(|a| (0..3).map(|k| a.knots[k][4] - a.knots[k][0]))
            .max()
            .unwrap_or(0);
        let d = tsolid::tspline::cube_edge_distance(pe.lo, pe.hi, side);
        assert!(
            d <= reach,
            "zone element {el} at {d} from the cube edges, support {reach}"
        );
    }
    eprintln!(
        "zone: {} of {} T-mesh elements, {zone_cells} of {n} Bézier cells",
        zone_elements.len(),
        qm.hexes.len()
    );
    // Measured 488 of 790 elements, 1096 of 1504 cells on this coarse octree (every element
    // is within two of the cube edges' supports here); with the zone grown over the whole
    // closure of the conflicting faces and wound-around images in the IENs it was larger.
    assert!(
        zone_cells * 4 <= n * 3,
        "{zone_cells} of {n} Bézier cells in the zone"
    );
    assert_eq!(n, report.elements);
    assert_eq!(
        per_element.len(),
        qm.hexes.len(),
        "every T-mesh element has Bézier cells"
    );
    assert_eq!(
        report.certified_positive + report.not_certified + report.proven_inverted,
        report.elements
    );
    let hist: u64 = report.deciles.iter().sum::<u64>() + report.negative as u64;
    assert_eq!(hist as usize, report.elements);

    // The .iga file reads back with the same elements and control points.
    let out = tsolid::io::spline_outputs(&e)
        .expect("outputs")
        .expect("spline ran");
    let iga_text = tsolid::io::spline_iga(&e).expect("spline ran");
    let iga = tsolid::io::iga::parse_iga(&iga_text).expect("parses");
    assert_eq!(iga.elements.len(), report.elements);
    assert_eq!(iga.nodes, control);
    let vtu = out.bezier_vtu.as_ref().expect("bezier.vtu is written");
    assert!(vtu.contains("RationalWeights") && vtu.contains("HigherOrderDegrees"));

    // Access declarations (same engine: one pipeline run per test binary). A re-run of a
    // deterministic stage on unchanged input may leave its data identical.
    let mut e = e;
    for id in [
        StageId::BuildTspline,
        StageId::ExtractBezier,
        StageId::CertifyJacobians,
    ] {
        let desc = tsolid::systems::desc(id);
        let (changed, _) = common::run_checked(&mut e, desc).expect("stage runs");
        assert!(desc.writes.contains(changed), "{id} changed {changed:?}");
        if id == StageId::ExtractBezier {
            // Re-spawned entities: its data and the cleared qualities change.
            assert_eq!(changed, desc.writes, "{id}");
        }
    }

    // The control-point optimisation at work: with a target above this octree's worst Bézier
    // element (0.48) it moves interior control points and fewer elements stay below it (the
    // worst element itself does not improve here, measured); a re-run of the spline stages
    // only.
    let before = e.resources().bezier_report.clone().expect("certified");
    let mut config = e.config().clone();
    config.spline.optimize_target = 0.7;
    e.set_config(config).expect("valid");
    e.run_stale().expect("re-runs");
    let res = e.resources();
    let r = res.spline_fit.as_ref().expect("fit").report;
    eprintln!("control-point optimisation, target 0.7: {r:?}");
    assert!(r.moves > 0, "{r:?}");
    assert!(r.worst_after >= r.worst_before, "{r:?}");
    assert!(r.below_target_after < r.below_target_before, "{r:?}");
    assert!(r.net_worst_after >= floor.min(tmesh_worst), "{r:?}");
    let after = res.bezier_report.as_ref().expect("certified");
    // The Gauss points are among the optimiser's samples, and a non-negative sample never
    // falls below min(its value, target) by more than the floor slack 1e-3.
    assert!(
        after.worst >= before.worst.min(0.7) - 1e-3,
        "{} → {}",
        before.worst,
        after.worst
    );
    assert_eq!(after.elements, before.elements);
    // The stored rational form is the operator applied to the moved control points.
    let control = &res.spline_fit.as_ref().expect("fit").control;
    for (op, geo) in e
        .world()
        .query::<(&BezierOperator, &BezierGeometry)>()
        .iter()
    {
        for j in 0..64 {
            let mut p = DVec3::ZERO;
            for (r, &f) in op.functions.iter().enumerate() {
                p += op.operator[64 * r + j] * control[f as usize];
            }
            assert!((p - geo.weighted_points[j]).length() <= 1e-10 * p.length().max(1.0));
        }
    }
}

/// The global untangling of the spline's control points on a real mesh's extraction: fold the
/// spline by pushing every 5th interior control point through its neighbours, then untangle.
/// Only interior points move, the negative samples go, and the Gauss-point Jacobians of the
/// moved spline (a subset of the untangler's samples) are positive.
#[test]
fn the_spline_untangling_repairs_folded_interior_control_points() {
    use tsolid::bezier::optimize::ControlNet;
    use tsolid::bezier::untangle::{untangle_control_points, SplineUntangle};
    let e = engine();
    let res = e.resources();
    let model = res.tspline.as_ref().expect("build_tspline ran");
    let qm = res.quality_mesh.as_ref().expect("pillow ran");
    let cells = tsolid::bezier::optimize::operators_in_order(e.world());
    let views = tsolid::bezier::optimize::operator_cells(&cells);
    let incident = tsolid::bezier::optimize::incidence(&views, model.control_index.len());
    let movable: Vec<bool> = model
        .control_index
        .iter()
        .map(|&i| qm.charts[i as usize].motion == tsolid::quality::NodeMotion::Free)
        .collect();
    let start = res.spline_fit.as_ref().expect("fit").control.clone();
    let net = ControlNet {
        topology: &qm.topology,
        net_index: &model.control_index,
        floor: 0.1,
    };
    let step = net.shortest_edges(&start);
    let mut control = start.clone();
    let dir = DVec3::new(1.0, 0.5, -0.3).normalize();
    let mut pushed = 0;
    for (a, c) in control.iter_mut().enumerate() {
        if movable[a] && a % 5 == 0 {
            *c += 3.0 * step[a] * dir;
            pushed += 1;
        }
    }
    assert!(pushed > 10);
    let folded = control.clone();
    let weights = vec![1.0; control.len()];
    let gauss_negative = |control: &[DVec3]| {
        cells
            .iter()
            .filter(|op| {
                let rows: Vec<DVec3> = op.functions.iter().map(|&f| control[f as usize]).collect();
                let w = vec![1.0; rows.len()];
                let b = tsolid::bezier::RationalBezier::from_extraction(&op.operator, &w, &rows)
                    .expect("valid element");
                tsolid::bezier::jacobian::gauss_scaled_jacobians(&b)
                    .iter()
                    .any(|&v| v < 0.0 || v.is_nan())
            })
            .count()
    };
    let before = gauss_negative(&control);
    let settings = SplineUntangle {
        max_rounds: 50,
        iterations: 10,
        theta: 0.1,
        target: 0.2,
        patience: 10,
        net_weight: 0.0,
    };
    let out = untangle_control_points(
        &views,
        &weights,
        &mut control,
        &movable,
        &incident,
        Some(net),
        &settings,
    );
    eprintln!("untangling a folded duck spline: {out:?}, Gauss-negative before {before}");
    assert!(
        before > 0 && out.negative_before as usize >= before,
        "{out:?}"
    );
    assert_eq!(out.negative_after, 0, "{out:?}");
    assert!(out.rounds > 0 && out.moving > 0, "{out:?}");
    assert_eq!(gauss_negative(&control), 0);
    for a in 0..control.len() {
        if !movable[a] {
            assert_eq!(control[a], folded[a], "fixed control point {a} moved");
        }
    }
    // Same input, same result (the energy is summed in element order).
    let mut again = folded.clone();
    let out2 = untangle_control_points(
        &views,
        &weights,
        &mut again,
        &movable,
        &incident,
        Some(net),
        &settings,
    );
    assert_eq!(out, out2);
    assert_eq!(again, control);
}

/// The paper's Egea at the defaults with the spline on: the control-point optimisation
/// (global untangling, then the LP) leaves every Bézier element certified positive with a
/// Gauss-point worst of at least 0.2 (the goal of issue #7; the T-mesh nodes as control
/// points give 14 elements not certified and −0.56 at a sample), and the stored Bézier
/// geometry is the operator applied to the moved control points (it once kept the T-mesh's
/// when only the untangler had moved them).
#[test]
fn egea_spline_is_certified_positive_at_the_defaults() {
    let mut c = Config::paper_defaults();
    c.spline.enabled = true;
    let mut e = Engine::new(common::load("paper/egea_4500.obj"), c).expect("valid config");
    e.run().expect("pipeline runs");
    let res = e.resources();
    let fit = res.spline_fit.as_ref().expect("extract_bezier ran");
    let r = fit.report;
    eprintln!("egea_4500 control-point optimisation: {r:?}");
    assert!(r.negative_before > 0, "{r:?}");
    assert!(r.untangle_rounds >= 1 && r.moved_nodes > 0, "{r:?}");
    assert_eq!(r.untangle_negative_after, 0, "{r:?}");
    let report = res.bezier_report.as_ref().expect("certified");
    assert_eq!(report.negative, 0, "{report:?}");
    assert_eq!(report.certified_positive, report.elements, "{report:?}");
    assert!(report.worst >= 0.2, "{}", report.worst);
    // The boundary fitting ran and brought the boundary within ε = 0.005 × diagonal, both
    // ways (without it: Hausdorff 1.2e-2, volume −1.75 %; the fit's samples start at 9.6e-3
    // from the mesh, the mesh's vertices at 1.1e-2 from them; plain least squares without the
    // growing pulls: Hausdorff 5.19e-3, at the nose's tip).
    let b = fit.boundary;
    let f = report.fidelity;
    eprintln!("egea_4500 boundary fitting: {b:?}\nfidelity: {f:?}");
    assert!(b.fitted_points > 0 && b.iterations > 0, "{b:?}");
    assert!(b.max_after < 0.5 * b.max_before, "{b:?}");
    assert!(b.mean_after < 0.5 * b.mean_before, "{b:?}");
    assert!(b.mesh_max_after < 0.5 * b.mesh_max_before, "{b:?}");
    assert!(b.reweighted > 0, "{b:?}");
    assert!(f.hausdorff <= e.config().refine.eps, "{f:?}");
    assert!(f.solid_to_mesh_max <= b.max_after * 1.2, "{f:?} {b:?}");
    assert!(f.mesh_to_solid_max <= b.mesh_max_after * 1.2, "{f:?} {b:?}");
    assert!(f.volume_error.abs() < 2e-3, "{f:?}");
    // The report says where each maximum is: the boundary point farthest from the mesh (in
    // the hull of its element's Bézier points) and the mesh vertex farthest from the
    // sampled boundary, each at the reported distance (brute force over all triangles).
    let mesh = &res.input_mesh;
    let diagonal = mesh.diagonal();
    let tri =
        |ps: &[DVec3], t: &[u32; 3]| [ps[t[0] as usize], ps[t[1] as usize], ps[t[2] as usize]];
    let nearest = |q: DVec3, ps: &[DVec3], ts: &[[u32; 3]]| {
        ts.iter()
            .map(|t| {
                let [a, b, c] = tri(ps, t);
                point_triangle_distance(q, a, b, c)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let far = DVec3::from_array(f.solid_to_mesh_point);
    let d = nearest(far, &mesh.positions, &mesh.triangles) / diagonal;
    assert!((d - f.solid_to_mesh_max).abs() <= 1e-12, "{d} {f:?}");
    let mut elements: Vec<(u32, tsolid::bezier::RationalBezier)> = e
        .world()
        .query::<(&BezierCell, &BezierGeometry)>()
        .iter()
        .map(|(c, g)| (c.order, g.to_rational()))
        .collect();
    elements.sort_unstable_by_key(|c| c.0);
    let elements: Vec<_> = elements.into_iter().map(|c| c.1).collect();
    let host = &elements[f.solid_to_mesh_element];
    // The boundary point is the limit at the element's zero-weight face, a convex
    // combination of the points of positive weight (those of the zero face are 0/0).
    let points: Vec<DVec3> = host
        .weighted_points
        .iter()
        .zip(&host.weights)
        .filter(|(_, w)| **w > 0.0)
        .map(|(p, w)| *p / *w)
        .collect();
    let (lo, hi) = points.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let slack = 1e-12 * diagonal;
    assert!(
        far.cmpge(lo - slack).all() && far.cmple(hi + slack).all(),
        "{far} outside element {} [{lo}, {hi}]",
        f.solid_to_mesh_element
    );
    let samples = boundary_samples(&elements, FIDELITY_SAMPLES).expect("finite boundary");
    let vertex = mesh.positions[f.mesh_to_solid_vertex];
    let d = nearest(vertex, &samples.points, &samples.triangles) / diagonal;
    assert!((d - f.mesh_to_solid_max).abs() <= 1e-12, "{d} {f:?}");
    // The Gauss points are among the optimiser's samples.
    assert!(
        report.worst >= r.worst_after - 1e-12,
        "{} {r:?}",
        report.worst
    );
    let mut n = 0;
    for (op, geo) in e
        .world()
        .query::<(&BezierOperator, &BezierGeometry)>()
        .iter()
    {
        n += 1;
        for j in 0..64 {
            let mut p = DVec3::ZERO;
            for (row, &f) in op.functions.iter().enumerate() {
                p += op.operator[64 * row + j] * fit.control[f as usize];
            }
            assert!((p - geo.weighted_points[j]).length() <= 1e-10 * p.length().max(1.0));
        }
    }
    assert_eq!(n, report.elements);
}

/// The boundary fitting's sparse rows are the solid's boundary surface: at every sample of
/// every boundary face, Σ c_A C_A (normalised, non-negative c) equals the cancelled rational
/// Bézier element evaluated on that face, for the fitted control points.
#[test]
fn the_boundary_rows_evaluate_the_cancelled_boundary_faces() {
    use tsolid::bezier::fit_boundary::boundary_rows;
    use tsolid::bezier::optimize::SplineCell;
    // The defaults: the fitting runs (the coarse duck's boundary starts 5.5 % of the
    // diagonal from the mesh).
    let e = engine_with(|_| {});
    let res = e.resources();
    let fit = res.spline_fit.as_ref().expect("extract_bezier ran");
    let b = fit.boundary;
    assert!(
        b.fitted_points > 0 && b.max_after < 0.5 * b.max_before,
        "{b:?}"
    );
    // Only the boundary fitting moves boundary copies: exactly its fitted points.
    assert_eq!(moved_boundary_copies(&e) as u64, b.fitted_points, "{b:?}");
    // The passes stop before their limits (retreats, passes) only when no element that
    // keeps a fitted point is not certified positive (such an element gains witness points
    // or, failing again, retreats).
    let fitted = fitted_functions(&e);
    let mut failing_with_fitted = 0;
    for (op, q) in e
        .world()
        .query::<(&BezierOperator, &BezierQuality)>()
        .iter()
    {
        let certified =
            CertificateClass::from_code(q.certificate) == CertificateClass::CertifiedPositive;
        if !certified && op.functions.iter().any(|&f| fitted[f as usize]) {
            failing_with_fitted += 1;
        }
    }
    let passes = fit.report.passes;
    eprintln!(
        "coarse duck boundary fitting: {b:?}; passes {passes}, witnessed elements {}; \
         failing elements with fitted points: {failing_with_fitted}",
        fit.report.witnessed_elements
    );
    assert!(
        (1..=tsolid::systems::extract_bezier::MAX_PASSES).contains(&passes),
        "{:?}",
        fit.report
    );
    assert!(
        failing_with_fitted == 0
            || b.retreats == tsolid::bezier::fit_boundary::MAX_RETREATS
            || passes == tsolid::systems::extract_bezier::MAX_PASSES,
        "{failing_with_fitted} {b:?} {:?}",
        fit.report
    );
    let diagonal = res.input_mesh.diagonal();
    let weights = vec![1.0; fit.control.len()];
    let n = 3;
    let (mut faces, mut samples) = (0, 0);
    for (op, geo) in e
        .world()
        .query::<(&BezierOperator, &BezierGeometry)>()
        .iter()
    {
        let cell = SplineCell {
            functions: &op.functions,
            operator: &op.operator,
        };
        let rows = boundary_rows(&[cell], &weights, n);
        let (cancelled, zero) = geo
            .to_rational()
            .cancel_zero_faces()
            .expect("finite on its boundary faces");
        let mut k = 0;
        for (dir, sides) in zero.iter().enumerate() {
            for (side, &on) in sides.iter().enumerate() {
                if !on {
                    continue;
                }
                faces += 1;
                let (u, v) = ((dir + 1) % 3, (dir + 2) % 3);
                for j in 0..n {
                    for i in 0..n {
                        let mut s = DVec3::ZERO;
                        s[dir] = side as f64;
                        s[u] = (i as f64 + 0.5) / n as f64;
                        s[v] = (j as f64 + 0.5) / n as f64;
                        let (a, b) = (rows.offsets[k], rows.offsets[k + 1]);
                        let c = &rows.coeffs[a..b];
                        assert!(c.iter().all(|&c| c > 0.0));
                        assert!((c.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                        let p = rows.point(k, &fit.control);
                        let q = cancelled.eval(s);
                        assert!((p - q).length() <= 1e-12 * diagonal, "{p} {q}");
                        k += 1;
                    }
                }
            }
        }
        assert_eq!(k, rows.len(), "every sample is on a cancelled face");
        samples += k;
    }
    assert!(faces > 0 && samples == faces * n * n);
    eprintln!("{faces} boundary faces, {samples} samples checked");
}

/// The spline stages and `optimize_quality` time their parts (`Profile::phases`, report.json
/// `stages[].phases`, `--profile`): every phase in the order it first ran, together within
/// the stage's wall time; stages that time no parts have none.
#[test]
fn the_spline_stages_time_their_phases() {
    let e = engine_with(|_| {});
    let p = e.profile();
    let names = |id: StageId| p.phases(id).iter().map(|ph| ph.name).collect::<Vec<_>>();
    let extract = names(StageId::ExtractBezier);
    assert_eq!(
        extract[..5],
        [
            "extraction",
            "boundary fit",
            "samples",
            "optimisation",
            "certificate"
        ],
        "{extract:?}"
    );
    assert_eq!(extract[extract.len() - 2..], ["rational form", "entities"]);
    let mut unique = extract.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(
        unique.len(),
        extract.len(),
        "one entry per phase: {extract:?}"
    );
    assert_eq!(
        names(StageId::CertifyJacobians),
        ["certificate", "fidelity"]
    );
    assert_eq!(
        names(StageId::OptimizeQuality),
        [
            "start positions",
            "untangling",
            "optimisation",
            "write-back"
        ]
    );
    assert!(names(StageId::Smooth).is_empty());
    for id in [
        StageId::OptimizeQuality,
        StageId::ExtractBezier,
        StageId::CertifyJacobians,
    ] {
        let sum: std::time::Duration = p.phases(id).iter().map(|ph| ph.wall).sum();
        assert!(
            sum <= p.stats(id).last,
            "{id:?}: {sum:?} > {:?}",
            p.stats(id).last
        );
    }
    let info = tsolid::report::InputInfo {
        file: "paper/duck_319.obj".into(),
        mesh_report: tsolid::MeshReport::default(),
    };
    let report = tsolid::report::build(&e, &info);
    let rows = report["stages"].as_array().expect("stages");
    let row = rows
        .iter()
        .find(|r| r["stage"] == "extract_bezier")
        .expect("extract_bezier row");
    let json: Vec<&str> = row["phases"]
        .as_array()
        .expect("phases")
        .iter()
        .map(|ph| ph["phase"].as_str().expect("name"))
        .collect();
    assert_eq!(json, extract);
    assert!(row["phases"][0]["seconds"]
        .as_f64()
        .is_some_and(|s| s >= 0.0));
}

/// `advance_retreated` on the coarse duck with the boundary fit: every fitted boundary point
/// is put back on its T-mesh node (a full retreat of all of them), then advanced towards its
/// fit. Points move, none is moved past its fit, no element the certificate proves positive
/// loses that, and no element falls below the smaller of its Gauss-point worst and the
/// target; the only other points that move are movable ones (the interior neighbours a point
/// carries with it).
#[test]
fn retreated_boundary_points_advance_without_losing_a_certificate() {
    advance_from_full_retreat(1.0);
}

/// The same with every fit's displacement tripled: a point that cannot go alone carries its
/// interior neighbours (the nodes it was pillowed from), under the same rule.
#[test]
fn a_boundary_point_that_cannot_advance_alone_carries_its_interior_neighbours() {
    let a = advance_from_full_retreat(3.0);
    assert!(a.carried > 0, "{a:?}");
}

/// Runs [`advance_retreated`] on the coarse duck after a full retreat of every fitted
/// boundary point, towards the fit's displacement × `scale`, and checks the invariants.
fn advance_from_full_retreat(scale: f64) -> tsolid::systems::extract_bezier::AdvanceOutcome {
    use tsolid::bezier::jacobian::classify;
    use tsolid::bezier::optimize::operator_cells;
    use tsolid::systems::extract_bezier::{advance_retreated, movable_functions, PassProblem};
    let e = engine_with(|_| {});
    let res = e.resources();
    let model = res.tspline.as_ref().expect("build_tspline ran");
    let qm = res.quality_mesh.as_ref().expect("pillow ran");
    let fit = res.spline_fit.as_ref().expect("extract_bezier ran");
    let ops = tsolid::bezier::optimize::operators_in_order(e.world());
    let cells = operator_cells(&ops);
    let tmesh = model.control_points(e.world(), qm).expect("control points");
    let movable = movable_functions(model, qm);
    let weights = vec![1.0; tmesh.len()];
    let config = e.config().clone();
    let problem = PassProblem {
        qm,
        model,
        cells: &cells,
        movable: &movable,
        weights: &weights,
        tmesh_control: &tmesh,
        diagonal: res.input_mesh.diagonal(),
        config: &config,
        max_passes: 1,
    };
    let fitted: Vec<DVec3> = fit
        .control
        .iter()
        .zip(&tmesh)
        .enumerate()
        .map(|(f, (&c, &t))| if movable[f] { c } else { t + scale * (c - t) })
        .collect();
    let retreated: Vec<usize> = (0..fitted.len())
        .filter(|&f| !movable[f] && fitted[f] != tmesh[f])
        .collect();
    assert!(retreated.len() > 20, "{} fitted points", retreated.len());
    let mut control = fitted.clone();
    for &f in &retreated {
        control[f] = tmesh[f];
    }
    let depth = config.jacobians.certificate_depth;
    let quality = |control: &[DVec3]| -> Vec<(f64, CertificateClass)> {
        cells
            .iter()
            .map(|c| {
                classify(
                    &c.rational(&weights, control, None).expect("element"),
                    depth,
                )
            })
            .collect()
    };
    let before = quality(&control);
    let start = control.clone();
    let a = advance_retreated(&problem, &mut control, &fitted, &retreated);
    eprintln!("{a:?} of {} retreated points", retreated.len());
    let (advanced, full) = (a.advanced, a.full);
    assert!(advanced > 0 && full <= advanced, "{a:?}");
    assert!(a.carried <= advanced, "{a:?}");
    let after = quality(&control);
    let target = config.spline.optimize_target;
    for (e, (b, a)) in before.iter().zip(&after).enumerate() {
        if b.1 == CertificateClass::CertifiedPositive {
            assert_eq!(
                a.1,
                CertificateClass::CertifiedPositive,
                "element {e} lost it"
            );
        }
        assert!(a.0 >= b.0.min(target), "element {e}: {} -> {}", b.0, a.0);
    }
    let (mut moved, mut carried) = (0, 0);
    for f in 0..control.len() {
        if !retreated.contains(&f) {
            if control[f] != start[f] {
                assert!(movable[f], "point {f} is neither retreated nor movable");
                carried += 1;
            }
            continue;
        }
        // On the segment from the retreated position to the fit, at one of the steps.
        let (d, s) = (fitted[f] - start[f], control[f] - start[f]);
        let t = s.dot(d) / d.length_squared();
        assert!(
            (s - t * d).length() <= 1e-12 * d.length(),
            "point {f} left its segment"
        );
        assert!(
            t.abs() < 1e-12
                || (t - 1.0).abs() < 1e-12
                || (t - 0.5).abs() < 1e-12
                || (t - 0.25).abs() < 1e-12,
            "point {f} at t = {t}"
        );
        moved += usize::from(control[f] != start[f]);
    }
    assert_eq!(moved as u64, advanced);
    assert_eq!(
        carried > 0,
        a.carried > 0,
        "{carried} carried points, {a:?}"
    );
    a
}
