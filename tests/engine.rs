//! Engine core: staleness, incremental re-runs, access declarations, profile, errors.

mod common;

use tsolid::config::SelfIntersectionPolicy;
use tsolid::systems::{self, STAGES};
use tsolid::{Config, Data, Engine, Error, StageDesc, StageId, StageKind};

/// The default config with a short optimiser run (the engine tests are about staleness and
/// access, not quality).
fn test_config() -> Config {
    let mut config = Config::paper_defaults();
    config.optimize.max_sweeps = 4;
    config.optimize.allow_inverted = true;
    config.untangle.max_rounds = 3;
    config
}

fn engine_for(rel: &str) -> Engine {
    Engine::new(common::load(rel), test_config()).expect("default config is valid")
}

#[test]
fn every_stage_writes_exactly_what_it_declares() {
    let mut engine = engine_for("paper/duck_319.obj");
    for desc in STAGES {
        let (changed, _) = common::run_checked(&mut engine, desc).expect("stage runs");
        // `pillow` and `extract_bezier` also declare the later data they clear on a re-run;
        // on a first run it is still empty.
        let first_run_writes = match desc.id {
            StageId::Pillow => desc.writes - Data::SMOOTH_POS - Data::CONTROL_POINTS,
            // Off by default: they only clear their (still empty) data.
            StageId::BuildTspline | StageId::ExtractBezier | StageId::CertifyJacobians => {
                Data::empty()
            }
            _ => desc.writes,
        };
        assert_eq!(
            changed, first_run_writes,
            "{} changed {:?} but declares writes {:?}",
            desc.id, changed, desc.writes
        );
    }
}

#[test]
fn an_undeclared_write_is_caught() {
    let mut engine = engine_for("paper/duck_319.obj");
    let honest = systems::desc(StageId::ScreenMesh);
    let liar = StageDesc {
        writes: Data::empty(),
        ..*honest
    };
    let (changed, _) = common::run_checked(&mut engine, &liar).expect("stage runs");
    assert!(
        !liar.writes.contains(changed),
        "the checker must see the undeclared write of {changed:?}"
    );
    assert_eq!(changed, Data::SURFACE_STATS);
}

#[test]
fn run_stale_reruns_only_what_a_config_change_invalidates() {
    let mut engine = engine_for("paper/duck_319.obj");
    engine.run().expect("pipeline runs");
    for desc in STAGES {
        assert_eq!(engine.profile().stats(desc.id).runs, 1, "{}", desc.id);
        assert!(!engine.is_stale(desc.id));
    }
    // Nothing changed: nothing runs.
    engine.run_stale().expect("stale run");
    for desc in STAGES {
        assert_eq!(engine.profile().stats(desc.id).runs, 1, "{}", desc.id);
    }
    // Change the `mesh` section: screen_mesh and everything reading what it writes re-run.
    let mut config = engine.config().clone();
    config.mesh.self_intersections = SelfIntersectionPolicy::Warn;
    engine.set_config(config.clone()).expect("valid config");
    assert!(engine.is_stale(StageId::ScreenMesh));
    engine.run_stale().expect("stale run");
    assert_eq!(engine.profile().stats(StageId::ScreenMesh).runs, 2);

    // The result equals a fresh full run with the new config.
    let mut fresh = engine_for("paper/duck_319.obj");
    fresh.set_config(config).expect("valid config");
    fresh.run().expect("pipeline runs");
    assert_eq!(
        tsolid::access::fingerprints(engine.world(), engine.resources()),
        tsolid::access::fingerprints(fresh.world(), fresh.resources())
    );
}

#[test]
fn an_edit_makes_the_readers_stale() {
    let mut engine = engine_for("paper/duck_319.obj");
    engine.run().expect("pipeline runs");
    engine.edit(Data::INPUT_MESH, |_, res| {
        for p in &mut res.input_mesh.positions {
            *p *= 2.0;
        }
    });
    for desc in STAGES {
        if desc.reads.contains(Data::INPUT_MESH) {
            assert!(engine.is_stale(desc.id), "{}", desc.id);
        }
    }
    engine.run_stale().expect("stale run");
    let stats = engine
        .resources()
        .surface_stats
        .as_ref()
        .expect("screen_mesh ran");
    let area_before = {
        let mut e = engine_for("paper/duck_319.obj");
        e.run().expect("pipeline runs");
        e.resources().surface_stats.as_ref().expect("ran").area
    };
    assert_near!(stats.area / area_before, 4.0, 1e-12);
}

#[test]
fn run_stage_before_its_inputs_exist_is_a_named_error() {
    // Every stage that reads more than the input mesh must refuse to run on a fresh engine.
    for desc in STAGES {
        let mut engine = engine_for("paper/duck_319.obj");
        let result = engine.run_stage(desc.id);
        if desc.reads == Data::INPUT_MESH || desc.reads.is_empty() {
            assert!(result.is_ok(), "{}: {result:?}", desc.id);
        } else {
            match result {
                Err(Error::NotComputed { stage, missing }) => {
                    assert_eq!(stage, desc.id);
                    assert!(!missing.is_empty());
                }
                other => panic!("{}: expected NotComputed, got {other:?}", desc.id),
            }
        }
    }
}

#[test]
fn profile_counts_runs_items_and_threads() {
    let pool = tsolid::par::thread_pool(2).expect("pool");
    let mut engine = engine_for("paper/duck_319.obj").with_thread_pool(pool);
    engine.run().expect("pipeline runs");
    engine.run_stage(StageId::ScreenMesh).expect("runs again");
    let stats = engine.profile().stats(StageId::ScreenMesh);
    assert_eq!(stats.runs, 2);
    assert_eq!(stats.n_items, 634);
    assert_eq!(stats.threads, 2);
    let table = engine.profile().to_string();
    assert!(table.contains("screen_mesh"), "{table}");
    let json = serde_json::to_value(engine.profile()).expect("serialisable");
    assert_eq!(json[0]["stage"], "screen_mesh");
    assert_eq!(json[0]["runs"], 2);
    engine.reset_profile();
    assert_eq!(engine.profile().stats(StageId::ScreenMesh).runs, 0);
}

#[test]
fn stage_descriptors_are_consistent() {
    for desc in STAGES {
        assert_eq!(StageId::from_name(desc.id.name()), Some(desc.id));
        assert!(!desc.writes.is_empty(), "{} writes nothing", desc.id);
        assert!(
            !desc.writes.contains(Data::INPUT_MESH),
            "{}: only the caller writes the input mesh",
            desc.id
        );
        let _ = matches!(desc.kind, StageKind::Numeric | StageKind::Structural);
    }
}

#[test]
fn invalid_config_is_rejected_at_construction() {
    let mut config = Config::paper_defaults();
    assert!(config.set("nope.key", "1").is_err());
    assert!(config.set("mesh", "1").is_err());
    assert!(Engine::new(common::load("paper/duck_319.obj"), config).is_ok());
}
