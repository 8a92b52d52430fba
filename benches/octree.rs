//! The octree stages (`subdivide_octree` … `measure_error`, paper §3.2) on analytic surface
//! maps at T-mesh sizes comparable to the paper's Table 1. `main` first prints the node and
//! element counts of every case, then divan times the four stages together.
//!
//! Run: `cargo bench --bench octree`.

use std::sync::Arc;

use glam::DVec3;
use tsolid::resources::{RadialMap, RadialShape};
use tsolid::{Config, Data, Engine, StageId};

/// (name, map, eps).
fn cases() -> Vec<(&'static str, RadialMap, f64)> {
    let ellipsoid = RadialMap::new(
        DVec3::ZERO,
        RadialShape::Ellipsoid {
            radii: DVec3::new(1.0, 0.7, 0.5),
        },
        64,
    );
    let bumpy = RadialMap::new(
        DVec3::ZERO,
        RadialShape::Bumpy {
            radius: 1.0,
            amplitude: 0.15,
            frequency: 5.0,
        },
        64,
    );
    vec![
        ("ellipsoid_eps2e-3", ellipsoid.clone(), 2e-3),
        ("bumpy_eps2e-3", bumpy.clone(), 2e-3),
        ("ellipsoid_eps1e-3", ellipsoid, 1e-3),
        ("bumpy_eps1e-3", bumpy, 1e-3),
    ]
}

fn engine(map: &RadialMap, eps: f64) -> Engine {
    let mut config = Config::paper_defaults();
    config.refine.eps = eps;
    let mut engine =
        Engine::new(tsolid::mesh::fixtures::icosphere(2), config).expect("valid config");
    let map = map.clone();
    engine.edit(Data::SURFACE_MAP, |_, res| {
        res.surface_map = Some(Arc::new(map))
    });
    engine.run_until(StageId::ScreenMesh).expect("screen");
    engine
}

fn run_octree(engine: &mut Engine) {
    for stage in [
        StageId::SubdivideOctree,
        StageId::ProjectBoundary,
        StageId::RelocateInterior,
        StageId::MeasureError,
    ] {
        engine.run_stage(stage).expect("octree stage");
    }
}

fn main() {
    for (name, map, eps) in cases() {
        let mut e = engine(&map, eps);
        run_octree(&mut e);
        if let Some(r) = &e.resources().octree_report {
            eprintln!(
                "{name}: {} nodes ({} boundary, ≈{} with the pillow layer), {} elements by level {:?}, max error {:.2e}",
                r.nodes,
                r.boundary_nodes,
                r.nodes + r.boundary_nodes,
                r.elements,
                r.elements_by_level,
                r.max_error
            );
        }
        for id in [
            StageId::SubdivideOctree,
            StageId::ProjectBoundary,
            StageId::RelocateInterior,
            StageId::MeasureError,
        ] {
            let s = e.profile().stats(id);
            eprintln!("    {id}: {:?}", s.last);
        }
    }
    divan::main();
}

#[divan::bench(args = ["ellipsoid_eps2e-3", "bumpy_eps2e-3", "ellipsoid_eps1e-3", "bumpy_eps1e-3"], sample_count = 5)]
fn octree_stages(bencher: divan::Bencher, case: &str) {
    let (_, map, eps) = cases()
        .into_iter()
        .find(|c| c.0 == case)
        .expect("known case");
    bencher
        .with_inputs(|| engine(&map, eps))
        .bench_local_values(|mut e| {
            run_octree(&mut e);
            e
        });
}
