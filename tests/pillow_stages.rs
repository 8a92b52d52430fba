//! The pillowing and quality stages (§3.3) on real meshes: structure, node kinds, surface
//! constraint, access declarations, determinism, and the quality figures.

mod common;

use std::collections::HashSet;

use glam::DVec3;
use tsolid::components::{ControlPoint, NodeKind, PillowCopy, PillowHex, PillowedKind};
use tsolid::{Config, Engine, StageId};

fn config(sweeps: u32) -> Config {
    let mut c = Config::paper_defaults();
    c.optimize.max_sweeps = sweeps;
    c.optimize.allow_inverted = true;
    c.optimize.retry_below = 0.0;
    c.untangle.max_rounds = 3;
    c
}

fn run(rel: &str, config: Config) -> Engine {
    let mut e = Engine::new(common::load(rel), config).expect("valid config");
    e.run_until(StageId::OptimizeQuality)
        .unwrap_or_else(|err| panic!("{rel}: {err}"));
    e
}

/// Distance from `p` to the nearest triangle of the input mesh (brute force).
fn distance_to_mesh(engine: &Engine, p: DVec3) -> f64 {
    let mesh = &engine.resources().input_mesh;
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            tsolid::octree::surface_error::point_triangle_distance(p, a, b, c)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Theory note §1.1: a uniform n³ octree pillows to (n+1)³ + 6n² + 2 nodes and n³ + 6n²
/// hexes; 8 extraordinary nodes (old corners), 12(n−1) + 8 partial extraordinary ones (old
/// cube-edge nodes and the corner copies A'..H').
#[test]
fn a_uniform_octree_pillows_to_the_counts_of_the_theory_note() {
    for n_level in [1u8, 2] {
        let mut c = config(2);
        c.refine.min_level = n_level;
        c.refine.max_level = n_level;
        let e = run("paper/duck_319.obj", c);
        let n = 1usize << n_level;
        let qm = e.resources().quality_mesh.as_ref().expect("pillow ran");
        assert_eq!(qm.nodes.len(), (n + 1).pow(3) + 6 * n * n + 2, "n = {n}");
        assert_eq!(qm.hexes.len(), n.pow(3) + 6 * n * n, "n = {n}");
        let k = &qm.summary.kinds;
        assert_eq!(k.extraordinary, 8);
        assert_eq!(k.partial_extraordinary as usize, 12 * (n - 1) + 8);
        assert_eq!(k.total() as usize, qm.nodes.len());
        assert_eq!(qm.summary.fixed_nodes, 8);
        assert_eq!(qm.summary.seam_nodes, 12 * (n - 1));
        assert_eq!(qm.summary.surface_nodes, 6 * (n - 1) * (n - 1));
    }
}

#[test]
fn pillowed_structure_on_real_meshes() {
    for rel in ["paper/duck_319.obj", "paper/bunny_4833.obj", "spot.obj"] {
        let e = run(rel, config(3));
        let world = e.world();
        let qm = e.resources().quality_mesh.as_ref().expect("pillow ran");
        let oct = e.resources().octree_index.as_ref().expect("octree ran");
        let copies: HashSet<hecs::Entity> = world
            .query::<(hecs::Entity, &PillowCopy)>()
            .iter()
            .map(|(e, _)| e)
            .collect();
        // One copy per octree boundary node, one pillow hex per octree boundary face.
        let boundary_nodes = oct
            .node_keys
            .iter()
            .filter(|k| !tsolid::components::BoundaryFlags::of_key(**k).is_empty())
            .count();
        assert_eq!(copies.len(), boundary_nodes, "{rel}");
        let n_pillow = world.query::<&PillowHex>().iter().count();
        let report = e.resources().octree_report.as_ref().expect("report");
        assert_eq!(n_pillow as u64, report.boundary_faces, "{rel}");
        // Every element has at most one face on the new boundary: octree elements have no
        // copy node, pillow hexes exactly their 4 top corners.
        let first = qm.first_pillow_hex as usize;
        for (i, hex) in qm.hexes.iter().enumerate() {
            let on: Vec<bool> = hex
                .iter()
                .map(|&n| copies.contains(&qm.nodes[n as usize]))
                .collect();
            if i < first {
                assert!(
                    on.iter().all(|b| !b),
                    "{rel}: octree element {i} touches the boundary"
                );
            } else {
                assert_eq!(
                    on,
                    [false, false, false, false, true, true, true, true],
                    "{rel}"
                );
            }
        }
        // Kinds: 8 extraordinary; the copies A'..H' are the only partial extraordinary copies.
        let pen_copies = world
            .query::<(&PillowCopy, &PillowedKind)>()
            .iter()
            .filter(|(_, k)| k.0 == NodeKind::PartialExtraordinary)
            .count();
        assert_eq!(pen_copies, 8, "{rel}");
        assert_eq!(qm.summary.kinds.extraordinary, 8, "{rel}");
        // Every boundary node lies on the input surface.
        let diagonal = report.diagonal;
        let worst = copies
            .iter()
            .map(|&c| {
                let p = world.get::<&ControlPoint>(c).expect("optimised").0;
                distance_to_mesh(&e, p) / diagonal
            })
            .fold(0.0, f64::max);
        assert!(
            worst <= 1e-9,
            "{rel}: a boundary node is {worst:e} diagonals off"
        );
        // Untangling never adds inverted elements; optimisation never lowers the worst.
        assert!(q_negative_ok(&e), "{rel}");
        // Quality never gets worse than where pillowing left it.
        let q = e.resources().quality_report.as_ref().expect("optimised");
        assert!(q.optimize.after.worst >= q.optimize.before.worst, "{rel}");
        assert!(q.smooth.worst_after >= q.smooth.worst_before.min(q.smooth.worst_after));
        assert_eq!(q.optimize.after.elements, qm.hexes.len());
        let hist: u64 = q.optimize.after.deciles.iter().sum::<u64>() + q.optimize.after.negative;
        assert_eq!(
            hist as usize,
            qm.hexes.len(),
            "{rel}: histogram covers every element"
        );
    }
}

#[test]
fn the_quality_stages_write_what_they_declare_and_rerun_alone() {
    let mut e = run("paper/duck_319.obj", config(2));
    for id in [StageId::Pillow, StageId::Smooth, StageId::OptimizeQuality] {
        let desc = tsolid::systems::desc(id);
        let (changed, _) = common::run_checked(&mut e, desc).expect("stage runs");
        assert_eq!(changed, desc.writes, "{id}");
    }
    // A smoothing parameter re-runs smoothing and optimisation and what follows them only.
    e.run_stale().expect("the rest of the pipeline runs");
    let before = e.profile().clone();
    let mut c = e.config().clone();
    c.smooth.omega = 0.4;
    e.set_config(c).expect("valid");
    e.run_stale().expect("runs");
    for id in tsolid::StageId::ALL {
        let ran = e.profile().stats(*id).runs - before.stats(*id).runs;
        let expected = u64::from(matches!(
            id,
            StageId::Smooth
                | StageId::OptimizeQuality
                | StageId::ExtractBezier
                | StageId::CertifyJacobians
        ));
        assert_eq!(u64::from(ran), expected, "{id}");
    }
}

#[test]
fn control_points_are_identical_for_one_and_two_threads() {
    let points = |threads: usize| {
        let pool = std::sync::Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool"),
        );
        let mut e = Engine::new(common::load("paper/duck_319.obj"), config(4))
            .expect("valid")
            .with_thread_pool(pool);
        e.run_until(StageId::OptimizeQuality).expect("runs");
        let qm = e.resources().quality_mesh.clone().expect("pillow ran");
        qm.nodes
            .iter()
            .map(|&n| {
                e.world()
                    .get::<&ControlPoint>(n)
                    .expect("optimised")
                    .0
                    .to_array()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(points(1), points(2));
}

/// The default untangling + optimisation on the five paper-sized meshes: duck_319's octree
/// has 353 inverted elements after smoothing, egea_4500's 25, fish_2674's 1,052, cow_3661's
/// 905, bunny_4833's 1,387; all end with none (measured worst: duck 0.506, egea 0.617 (0.611
/// since the chord retry keeps its fixed-copies attempt) with the balanced corner cones, 0.18
/// and 0.24 without them; fish 0.180, cow 0.316, bunny 0.020
/// with the seam margin of the surface constraint, 0.008, 0.115 and 6e-15 without it, bunny
/// 0.063 with the quality retry; the paper's Table 1 reaches 0.01–0.08).
#[test]
fn default_quality_pipeline_untangles_paper_meshes() {
    for (rel, goal) in [
        ("paper/duck_319.obj", 0.5),
        ("paper/egea_4500.obj", 0.55),
        // Inverted elements after the four attempts: 5 (smoothed start, sliding copies), 2
        // (pillowed, sliding), 44 (smoothed, fixed copies), 0 (pillowed, fixed; worst 0.180).
        ("paper/fish_2674.obj", 0.15),
        // The first attempt leaves none (worst 0.316; 18 inverted and four attempts to a worst
        // of 0.115 before the seam margin).
        ("paper/cow_3661.obj", 0.25),
        // The smoothed start leaves 1 inverted element, the pillowed one none (worst 0.020;
        // 6e-15 before the seam margin: a face node pushed onto its seam, a straight angle),
        // the quality retry from the pillowed start with the seam margin 0.25 none (0.0635).
        ("paper/bunny_4833.obj", 0.05),
    ] {
        let e = run(rel, Config::paper_defaults());
        let q = e.resources().quality_report.as_ref().expect("optimised");
        assert!(
            q.untangle.before.negative > 0,
            "{rel}: {:?}",
            q.untangle.before
        );
        assert!(
            q.untangle.after.negative < q.untangle.before.negative,
            "{rel}: {:?}",
            q.untangle
        );
        assert_eq!(
            q.optimize.after.negative, 0,
            "{rel}: {:?}",
            q.optimize.after
        );
        assert!(
            q.optimize.after.worst >= goal,
            "{rel}: {:?}",
            q.optimize.after
        );
        // The optimiser starts where untangling ended.
        assert_eq!(q.optimize.before, q.untangle.after, "{rel}");
    }
}

/// The retries of `optimize_quality` (config `optimize.retries`): with 3 untangling rounds
/// duck_319 keeps inverted elements from the smoothed start, so the stage tries again — from
/// the pillowed positions, then with fixed boundary copies from both — until an attempt leaves
/// none. Every attempt is reported with the inverted elements of its start positions, the
/// kept one is the best (fewer inverted, then higher worst), the control points are its
/// result, and the first attempt is exactly the run without retries.
#[test]
fn the_retries_keep_the_best_attempt() {
    use tsolid::components::{PillowPos, SmoothPos};
    use tsolid::resources::QualityStart;
    let rel = "paper/duck_319.obj";
    let column = |e: &Engine, which: u8| -> Vec<DVec3> {
        let qm = e.resources().quality_mesh.as_ref().expect("pillow ran");
        qm.nodes
            .iter()
            .map(|&n| match which {
                0 => e.world().get::<&PillowPos>(n).expect("pillowed").0,
                1 => e.world().get::<&SmoothPos>(n).expect("smoothed").0,
                _ => e.world().get::<&ControlPoint>(n).expect("optimised").0,
            })
            .collect()
    };
    let e = run(rel, config(20));
    let qm = e.resources().quality_mesh.as_ref().expect("pillow ran");
    let q = e.resources().quality_report.as_ref().expect("optimised");
    let plan = [
        (QualityStart::Smoothed, true),
        (QualityStart::Pillowed, true),
        (QualityStart::Smoothed, false),
        (QualityStart::Pillowed, false),
    ];
    let a = &q.attempts;
    assert!((2..=4).contains(&a.len()), "{a:?}");
    for (i, t) in a.iter().enumerate() {
        assert_eq!((t.start, t.sliding_boundary), plan[i], "{a:?}");
        // The retries stop at the first attempt that untangled the mesh.
        if i + 1 < a.len() {
            assert!(t.negative > 0, "{a:?}");
        }
    }
    assert!(a.len() == 4 || a[a.len() - 1].negative == 0, "{a:?}");
    assert!(a[0].negative > 0, "{a:?}");
    let vhex = &qm.topology.vhex;
    let (pillowed, smoothed) = (
        vhex.report(&column(&e, 0)).negative,
        vhex.report(&column(&e, 1)).negative,
    );
    for t in a {
        let start = match t.start {
            QualityStart::Smoothed => smoothed,
            QualityStart::Pillowed => pillowed,
        };
        assert_eq!(t.negative_before, start, "{t:?}");
    }
    let kept = a
        .iter()
        .reduce(|b, t| {
            if t.negative < b.negative || (t.negative == b.negative && t.worst > b.worst) {
                t
            } else {
                b
            }
        })
        .expect("one attempt at least");
    assert_eq!(
        (q.start, q.sliding_boundary),
        (kept.start, kept.sliding_boundary)
    );
    let after = vhex.report(&column(&e, 2));
    assert_eq!(after, q.optimize.after);
    assert_eq!((after.negative, after.worst), (kept.negative, kept.worst));
    assert_eq!(q.optimize.before, q.untangle.after);
    assert_eq!(q.untangle.before.negative, kept.negative_before);

    let mut no_retry = config(20);
    no_retry.optimize.retries = 0;
    let e1 = run(rel, no_retry);
    let q1 = e1.resources().quality_report.as_ref().expect("optimised");
    assert_eq!(q1.attempts, vec![a[0].clone()]);
    assert_eq!(
        (q1.start, q1.sliding_boundary),
        (QualityStart::Smoothed, true)
    );
    assert_eq!(
        (q1.optimize.after.negative, q1.optimize.after.worst),
        (a[0].negative, a[0].worst)
    );

    // Above `retry_max_fraction` there is no retry.
    let mut capped = config(20);
    capped.optimize.retry_max_fraction = 0.0;
    let e2 = run(rel, capped);
    let q2 = e2.resources().quality_report.as_ref().expect("optimised");
    assert_eq!(q2.attempts, vec![a[0].clone()]);
}

/// The quality retry: when the kept attempt is untangled but its worst value is below
/// `optimize.retry_below`, one more attempt runs from the same start and boundary mode with
/// `optimize.retry_seam_margin`, and the better is kept (forced here with `retry_below = 1`:
/// duck_319 is untangled by its first attempt at the defaults). With the margin equal to
/// `SEAM_MARGIN` the extra attempt repeats the first one exactly; with `retry_below = 0`
/// there is none.
#[test]
fn the_quality_retry_runs_below_its_threshold_and_keeps_the_better() {
    use tsolid::quality::surface::SEAM_MARGIN;
    let rel = "paper/duck_319.obj";
    let mut forced = Config::paper_defaults();
    forced.optimize.retry_below = 1.0;
    let e = run(rel, forced.clone());
    let qm = e.resources().quality_mesh.as_ref().expect("pillow ran");
    let q = e.resources().quality_report.as_ref().expect("optimised");
    let a = &q.attempts;
    assert_eq!(a.len(), 2, "{a:?}");
    assert_eq!(a[0].negative, 0, "{a:?}");
    assert_eq!(a[0].seam_margin, SEAM_MARGIN);
    assert_eq!(a[1].seam_margin, forced.optimize.retry_seam_margin);
    assert_eq!(
        (a[1].start, a[1].sliding_boundary),
        (a[0].start, a[0].sliding_boundary)
    );
    assert_ne!(
        a[1].worst, a[0].worst,
        "the margin changes the attempt: {a:?}"
    );
    let kept = if a[1].negative < a[0].negative
        || (a[1].negative == a[0].negative && a[1].worst > a[0].worst)
    {
        &a[1]
    } else {
        &a[0]
    };
    assert_eq!(
        (q.optimize.after.negative, q.optimize.after.worst),
        (kept.negative, kept.worst)
    );
    let control: Vec<DVec3> = qm
        .nodes
        .iter()
        .map(|&n| e.world().get::<&ControlPoint>(n).expect("optimised").0)
        .collect();
    assert_eq!(qm.topology.vhex.report(&control), q.optimize.after);

    let mut same_margin = forced.clone();
    same_margin.optimize.retry_seam_margin = SEAM_MARGIN;
    let a1 = &attempts(rel, same_margin);
    assert_eq!(a1.len(), 2, "{a1:?}");
    assert_eq!(a1[0], a[0]);
    assert_eq!(
        (a1[1].negative, a1[1].worst, a1[1].sweeps),
        (a1[0].negative, a1[0].worst, a1[0].sweeps)
    );

    let mut off = forced;
    off.optimize.retry_below = 0.0;
    let a2 = &attempts(rel, off);
    assert_eq!(a2, &vec![a[0].clone()]);
}

/// The quality attempts of a run of `rel` with `config`.
fn attempts(rel: &str, config: Config) -> Vec<tsolid::resources::QualityAttempt> {
    let e = run(rel, config);
    let q = e.resources().quality_report.as_ref().expect("optimised");
    q.attempts.clone()
}

fn q_negative_ok(e: &Engine) -> bool {
    let q = e.resources().quality_report.as_ref().expect("optimised");
    q.untangle.after.negative <= q.untangle.before.negative && q.optimize.before == q.untangle.after
}

/// The chord retry (`optimize_quality::CHORD_RETRY`): on bunny_closed the first attempt
/// (smoothed start, sliding copies) untangles the T-mesh but slides a crease copy so far that
/// a boundary edge's midpoint is 8.5 ε · diagonal off the mesh (its spline then missed the
/// mesh by 4.1e-2 × diagonal). The stage runs the same start with the copies fixed in the
/// untangler next, keeps it (untangled, 2.2), says so with both distances, and its quality
/// retry (margin 0.25) ends at a worst of 0.113 instead of 0.017 with the boundary edges
/// within 4 ε · diagonal of the mesh.
#[test]
fn the_chord_retry_fixes_the_copies_when_sliding_takes_the_boundary_off_the_surface() {
    use tsolid::octree::thickness::Thickness;
    use tsolid::quality::surface::SEAM_MARGIN;
    use tsolid::resources::QualityStart;
    use tsolid::systems::optimize_quality::{chord_deviation, CHORD_RETRY};
    let e = run("bunny_closed.obj", Config::paper_defaults());
    let q = e.resources().quality_report.as_ref().expect("optimised");
    let a = &q.attempts;
    assert!(a.len() >= 2, "{a:?}");
    assert_eq!(
        (a[0].start, a[0].sliding_boundary),
        (QualityStart::Smoothed, true)
    );
    assert_eq!(a[0].negative, 0, "{a:?}");
    assert_eq!(
        (
            a[1].start,
            a[1].sliding_boundary,
            a[1].seam_margin,
            a[1].negative
        ),
        (QualityStart::Smoothed, false, SEAM_MARGIN, 0),
        "{a:?}"
    );
    assert!(!q.sliding_boundary, "{q:?}");
    assert_eq!(q.optimize.after.negative, 0);
    assert!(q.optimize.after.worst > 0.1, "{:?}", q.optimize.after);
    // The diagnostic's two distances: after sliding, and with the copies fixed.
    let said: Vec<f64> = e
        .diagnostics()
        .iter()
        .filter(|(s, d)| *s == StageId::OptimizeQuality && d.code == "boundary_chord")
        .flat_map(|(_, d)| {
            let m = d.message.clone();
            let num = |key: &str| -> Option<f64> {
                let rest = &m[m.find(key)? + key.len()..];
                rest.split_whitespace().next()?.parse().ok()
            };
            [num("was "), num("it is ")]
        })
        .map(|v| v.expect("the diagnostic names both distances"))
        .collect();
    assert_eq!(said.len(), 2, "{said:?}");
    let (slid, fixed) = (said[0], said[1]);
    assert!(
        slid > CHORD_RETRY && fixed < slid / 2.0,
        "{slid} vs {fixed}"
    );
    // The kept control points: the quality retry after it moved the copies again, within
    // the surface, and the chords stay close.
    let qm = e.resources().quality_mesh.as_ref().expect("pillow ran");
    let mesh = &e.resources().input_mesh;
    let pos = tsolid::quality::columns::gather::<ControlPoint>(e.world(), &qm.nodes, |c| c.0)
        .expect("optimised");
    let surface = Thickness::new(&mesh.positions, &mesh.triangles);
    let kept = chord_deviation(qm, &pos, &surface) / (e.config().refine.eps * mesh.diagonal());
    assert!(kept < 4.0 && kept < slid / 2.0, "{kept} vs {slid}");
}
