//! Same input and config give bitwise-identical data for any thread count.

mod common;

use tsolid::access::fingerprints;
use tsolid::{Config, Data, Engine};

fn fingerprints_with_threads(rel: &str, threads: usize) -> Vec<u64> {
    let pool = tsolid::par::thread_pool(threads).expect("thread pool");
    // A few optimiser sweeps exercise every parallel kernel; all 100 only cost time.
    let mut config = Config::paper_defaults();
    config.optimize.max_sweeps = 6;
    config.optimize.allow_inverted = true;
    config.untangle.max_rounds = 7; // two local rounds after the five global ones
    let mut engine = Engine::new(common::load(rel), config)
        .expect("valid config")
        .with_thread_pool(pool);
    engine.run().expect("pipeline runs");
    fingerprints(engine.world(), engine.resources())
}

#[test]
fn one_two_and_four_threads_agree_bit_for_bit() {
    for rel in ["paper/duck_319.obj", "paper/bunny_4833.obj"] {
        let one = fingerprints_with_threads(rel, 1);
        for threads in [2, 4] {
            let other = fingerprints_with_threads(rel, threads);
            let differing: Vec<&str> = Data::all()
                .iter()
                .zip(one.iter().zip(&other))
                .filter(|(_, (a, b))| a != b)
                .flat_map(|(bit, _)| bit.names())
                .collect();
            assert!(
                differing.is_empty(),
                "{rel}: {threads} threads differ from 1 thread in {differing:?}"
            );
        }
    }
}
