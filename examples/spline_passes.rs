//! More optimisation passes, or the certificate repair, on a saved spline (diagnostics of
//! `extract_bezier`).
//!
//! `cargo run --release --example spline_passes -- STATE_FILE [PASSES] [all]`: loads a state
//! saved after `extract_bezier` (`tsolid build --save-state`) and starts from its optimised
//! control points. PASSES > 0 (default 6): fresh samples, witnesses and retreat budget, up to
//! PASSES passes of [`tsolid::systems::extract_bezier::optimize_passes`], printing after each
//! the elements the certificate does not prove positive and the time. PASSES = 0: what the
//! stage runs after its passes instead ([`tsolid::systems::extract_bezier::certificate_repair`]:
//! the lattice untangling, then the certificate repair), then each element still failing with
//! its Gauss worst and class, and the sampled Hausdorff distance before and after. `all`:
//! every control point may move (the stage moves the interior ones only; its boundary
//! copies slide). With PASSES = 0, `KEY=VALUE` arguments change the stage's
//! [`tsolid::systems::extract_bezier::CERTIFICATE_REPAIR`]: `tau`, `p` (exponent), `base`,
//! `fail` (lattice points per axis), `outer`, `rounds`, `iters`, `sw` (surface weight),
//! `tol` (its tolerance).

use std::time::Instant;

use anyhow::Context;
use tsolid::bezier::optimize::SampleData;
use tsolid::systems::extract_bezier::{
    certificate_repair, failing_elements, movable_functions, optimize_passes, PassProblem,
    CERTIFICATE_REPAIR,
};
use tsolid::{Engine, PhaseClock};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .context("usage: spline_passes STATE_FILE [PASSES] [all] [KEY=VALUE ...]")?;
    let passes: u32 = args.next().map_or(Ok(6), |g| g.parse())?;
    let mut all_movable = false;
    let mut settings = CERTIFICATE_REPAIR;
    for a in args {
        let (key, value) = match a.split_once('=') {
            Some((k, v)) => (k.to_string(), v.parse::<f64>().context(a.clone())?),
            None => (a.clone(), 0.0),
        };
        let l = &mut settings.lattice;
        match key.as_str() {
            "all" => all_movable = true,
            "tau" => l.penalty = value,
            "p" => l.exponent = value as i32,
            "base" => l.per_axis = value as usize,
            "fail" => l.per_axis_failing = value as usize,
            "outer" => l.outer_rounds = value as u32,
            "rounds" => l.max_rounds = value as u32,
            "iters" => l.iterations = value as u32,
            "sw" => settings.slide_weight = value,
            "tol" => settings.slide_tolerance = value,
            _ => anyhow::bail!("unknown argument {a}"),
        }
    }
    let engine = Engine::load_state(std::fs::File::open(&path).context(path)?)?;
    let ops = tsolid::bezier::optimize::operators_in_order(engine.world());
    let cells = tsolid::bezier::optimize::operator_cells(&ops);
    let res = engine.resources();
    let model = res.tspline.as_ref().context("no T-spline in the state")?;
    let qm = res.quality_mesh.as_ref().context("no quality mesh")?;
    let fit = res.spline_fit.as_ref().context("no spline fit")?;
    let tmesh = model
        .control_points(engine.world(), qm)
        .context("a control point is missing")?;
    let movable = movable_functions(model, qm);
    let movable = if all_movable {
        vec![true; movable.len()]
    } else {
        movable
    };
    let weights = vec![1.0; tmesh.len()];
    let config = engine.config().clone();
    let depth = config.jacobians.certificate_depth;
    let mut control = fit.control.clone();
    let problem = PassProblem {
        qm,
        model,
        cells: &cells,
        movable: &movable,
        weights: &weights,
        tmesh_control: &tmesh,
        diagonal: res.input_mesh.diagonal(),
        config: &config,
        max_passes: passes,
    };
    if passes == 0 {
        let t = Instant::now();
        let start = control.clone();
        let failing: Vec<usize> = failing_elements(&cells, &weights, &control, depth)
            .into_iter()
            .map(|f| f.0)
            .collect();
        let target = tsolid::bezier::fit_boundary::TargetMesh::of(&res.input_mesh);
        println!("{settings:?}");
        let mut clock = PhaseClock::start();
        let (lattice, repaired) = certificate_repair(
            &problem,
            &mut control,
            &failing,
            &target,
            &settings,
            &mut clock,
        );
        for phase in clock.into_phases() {
            println!("{}: {:.1} s", phase.name, phase.wall.as_secs_f64());
        }
        let failing = failing_elements(&cells, &weights, &control, depth);
        println!(
            "{} elements: {lattice:?}; {repaired:?}; {} not certified ({:.1} s)",
            cells.len(),
            failing.len(),
            t.elapsed().as_secs_f64()
        );
        for (e, _) in &failing {
            let b = cells[*e].rational(&weights, &control, None)?;
            let (gauss, class) = tsolid::bezier::jacobian::classify(&b, depth);
            println!("  element {e}: gauss {gauss:.4} {class:?}");
        }
        for (name, c) in [("before", &start), ("after", &control)] {
            let elements: Vec<_> = cells
                .iter()
                .map(|cell| cell.rational(&weights, c, None))
                .collect::<Result<_, _>>()?;
            let f = tsolid::bezier::fidelity::fidelity(
                &elements,
                &res.input_mesh.positions,
                &res.input_mesh.triangles,
                res.input_mesh.diagonal(),
                1.0,
            )?;
            println!(
                "hausdorff {name}: {:.4e} (spline to mesh {:.4e}, mesh to spline {:.4e}) x diagonal",
                f.hausdorff, f.solid_to_mesh_max, f.mesh_to_solid_max
            );
        }
        return Ok(());
    }
    let t = Instant::now();
    let failing = failing_elements(&cells, &weights, &control, depth);
    println!(
        "start: {} of {} elements not certified ({:.1} s)",
        failing.len(),
        cells.len(),
        t.elapsed().as_secs_f64()
    );
    let mut boundary = fit.boundary;
    boundary.retreats = 0;
    let mut samples = SampleData::new(&cells, &weights, &control);
    let t = Instant::now();
    let mut clock = PhaseClock::start();
    let (report, n, _) = optimize_passes(
        &problem,
        &mut control,
        &mut boundary,
        &mut samples,
        |pass, failing| {
            println!(
                "pass {pass}: {failing} not certified ({:.1} s)",
                t.elapsed().as_secs_f64()
            )
        },
        &mut clock,
    );
    for phase in clock.into_phases() {
        println!("{}: {:.1} s", phase.name, phase.wall.as_secs_f64());
    }
    let failing = failing_elements(&cells, &weights, &control, depth);
    println!(
        "after {n} passes: {} not certified ({:.1} s); last pass {report:?}; retreats {} reverted {}",
        failing.len(),
        t.elapsed().as_secs_f64(),
        boundary.retreats,
        boundary.reverted_points
    );
    Ok(())
}
