//! The pipeline stages in paper order: one file per stage, registered here.
//!
//! [`STAGES`] is the one greppable place that lists every stage and fixes the order; every
//! stage file starts with a `//!` header naming the paper section, what it reads and writes,
//! the invariants it establishes and its cost.

pub mod build_tspline;
pub mod certify_jacobians;
pub mod extract_bezier;
pub mod map_patches;
pub mod measure_error;
pub mod optimize_quality;
pub mod partition_patches;
pub mod pillow;
pub mod project_boundary;
pub mod relocate_interior;
pub mod screen_mesh;
pub mod select_corners;
pub mod smooth;
pub mod subdivide_octree;
pub mod trace_cube_edges;

use crate::stage::{StageDesc, StageId};

/// Every stage, in the order the engine runs them (a topological order of reads/writes).
pub static STAGES: &[StageDesc] = &[
    screen_mesh::DESC,
    select_corners::DESC,
    trace_cube_edges::DESC,
    partition_patches::DESC,
    map_patches::DESC,
    subdivide_octree::DESC,
    project_boundary::DESC,
    relocate_interior::DESC,
    measure_error::DESC,
    pillow::DESC,
    smooth::DESC,
    optimize_quality::DESC,
    build_tspline::DESC,
    extract_bezier::DESC,
    certify_jacobians::DESC,
];

/// The report of a T-spline stage while `spline.enabled` is false.
pub(crate) fn spline_disabled() -> crate::stage::StageReport {
    crate::stage::StageReport {
        n_items: 0,
        diagnostics: vec![crate::stage::Diagnostic::new(
            "spline_disabled",
            "the experimental T-spline stages are off (enable with --set spline.enabled=true)",
        )],
        phases: Vec::new(),
    }
}

/// The descriptor of `stage`.
pub fn desc(stage: StageId) -> &'static StageDesc {
    &STAGES[stage.index()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::access::Data;

    #[test]
    fn stages_are_listed_in_id_order() {
        assert_eq!(STAGES.len(), StageId::ALL.len());
        for (desc, id) in STAGES.iter().zip(StageId::ALL) {
            assert_eq!(desc.id, *id);
        }
    }

    #[test]
    fn every_read_is_written_by_an_earlier_stage_or_is_input() {
        let mut available = Data::INPUT_MESH;
        for desc in STAGES {
            assert!(
                available.contains(desc.reads),
                "{} reads {:?} before anything writes it",
                desc.id,
                desc.reads.difference(available)
            );
            available |= desc.writes;
        }
    }
}
