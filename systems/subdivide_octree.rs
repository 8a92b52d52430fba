//! Adaptive strongly balanced octree subdivision of the unit cube (paper §3.2, Fig. 6;
//! tspline-theory.md A.1) and the T-mesh entities.
//!
//! Reads: `SURFACE_MAP`, `INPUT_MESH` (for the optional thickness criterion), config `refine`. Writes: `TMESH` (all node, element, face and edge
//! entities and resource `octree_index`), `NODE_PHYS` (initialised to the parametric
//! coordinates; `project_boundary` and `relocate_interior` set them), `NODE_KIND`.
//!
//! Starting from the uniform octree at `refine.min_level`, every boundary element is split
//! while one of its boundary faces is farther than ε · diagonal from the surface (two-sided
//! measure of `octree::surface_error`; the face's corners are projected through the map, so
//! the decision needs no relocated interior nodes and the paper's subdivide/project/relocate
//! loop collapses into this stage followed by one projection and one relocation pass).
//! With `refine.thickness_ratio` > 0 a boundary element is also split while a boundary face
//! is larger than that ratio × the solid's local thickness under it (`octree::thickness`)
//! and than 2 ε · diagonal. With `refine.placement_ratio` > 0 a boundary element is also
//! split while the boundary surface the paper's placement gives at a corner of one of its
//! boundary faces (`octree::refine::placement_error`) is farther than that ratio × ε ·
//! diagonal from the input mesh, and the face is larger than 2 ε · diagonal.
//! Strong 2:1 balance over the 26-neighbourhood is restored after every pass. Guards: no
//! element beyond `refine.max_level` (faces still above ε become a `refine_level_cap`
//! diagnostic) and no more than `refine.max_elements` elements (`OctreeError::TooManyElements`).
//!
//! The stage is the first structural one and owns the whole world: it clears it, then spawns
//! nodes, elements, faces and edges in batches, each in Morton order of its integer key.
//! Node kinds: regular, edge or face T-junction (with `HangingOn` naming the coarse elements).
//! Invariants: leaves tile \[0,1\]³; strong balance; ≤ 1 hanging node per element edge and
//! face; every boundary face within ε unless capped. Cost: O(passes · boundary faces · (samples
//! per face + 81 map evaluations)), parallel per face; O(n log n) topology.

use glam::DVec3;
use hecs::Entity;
use smallvec::SmallVec;

use crate::access::Data;
use crate::components::{
    BoundaryFace, BoundaryFlags, EdgeNodes, ElementHanging, ElementNodes, FaceElements,
    FaceHanging, FaceNodes, HangingOn, KnotInterval, NodeKey, ParamCoord, PhysCoord, UNIT,
};
use crate::config::Config;
use crate::error::StageError;
use crate::octree::refine::refine_with;
use crate::octree::surface_error::SampleIndex;
use crate::octree::thickness::Thickness;
use crate::octree::{OctreeError, Topology};
use crate::resources::{CubeSurfaceMap, OctreeIndex, RefinementSummary};
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::SubdivideOctree,
    kind: StageKind::Structural,
    reads: Data::SURFACE_MAP.union(Data::INPUT_MESH),
    writes: Data::TMESH.union(Data::NODE_PHYS).union(Data::NODE_KIND),
    summary: "adaptive strongly balanced octree of the unit cube; T-mesh entities",
    config_changed: |a: &Config, b: &Config| a.refine != b.refine,
    run,
};

/// The bounding-box diagonal of the map's surface samples (for the real map they include
/// every input vertex, so this is the input mesh's diagonal).
pub fn sample_diagonal(map: &dyn CubeSurfaceMap) -> Result<f64, OctreeError> {
    let samples = map.samples();
    if samples.len() < 4 {
        return Err(OctreeError::TooFewSamples {
            n_samples: samples.len(),
        });
    }
    let (lo, hi) = samples.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), s| (lo.min(s.surface), hi.max(s.surface)),
    );
    Ok((hi - lo).length())
}

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let config = &ctx.config.refine;
    let map = ctx
        .res
        .surface_map
        .clone()
        .ok_or(OctreeError::NoSurfaceMap)?;
    let diagonal = sample_diagonal(map.as_ref())?;
    let samples = SampleIndex::new(map.samples());
    let mesh = &ctx.res.input_mesh;
    // The input surface for the thickness and placement criteria (distance queries).
    let thickness = (config.thickness_ratio > 0.0 || config.placement_ratio > 0.0)
        .then(|| Thickness::new(&mesh.positions, &mesh.triangles));
    let outcome = refine_with(
        map.as_ref(),
        &samples,
        thickness.as_ref(),
        config,
        diagonal,
        ctx.progress,
    )?;
    let topo = Topology::build(&outcome.tree);

    let world = &mut *ctx.world;
    world.clear();
    let unit = f64::from(UNIT);
    let nodes: Vec<Entity> = world
        .spawn_batch(topo.nodes.iter().zip(&topo.node_kind).map(|(&k, &kind)| {
            let param = DVec3::from_array(k.map(|v| f64::from(v) / unit));
            (
                NodeKey(k),
                ParamCoord(param),
                PhysCoord(param),
                kind,
                BoundaryFlags::of_key(k),
                HangingOn::default(),
            )
        }))
        .collect();
    let node = |i: u32| nodes[i as usize];
    let opt = |i: Option<u32>| i.map(node);
    let elements: Vec<Entity> = world
        .spawn_batch(topo.leaves.iter().zip(&topo.elements).map(|(leaf, e)| {
            (
                leaf.cell(),
                ElementNodes(e.corners.map(node)),
                ElementHanging {
                    edges: e.edge_hanging.map(opt),
                    faces: e.face_hanging.map(opt),
                },
            )
        }))
        .collect();
    for (n, on) in topo.hanging_on.iter().enumerate() {
        if on.is_empty() {
            continue;
        }
        let mut hanging = world
            .get::<&mut HangingOn>(nodes[n])
            .expect("invariant: every node entity has HangingOn");
        hanging.0 = on
            .iter()
            .map(|&e| elements[e as usize])
            .collect::<SmallVec<_>>();
    }
    let face_bundle = |f: &crate::octree::topology::FaceTopo| {
        (
            f.cell,
            FaceNodes(f.nodes.map(node)),
            FaceElements(f.elements.map(|e| e.map(|e| elements[e as usize]))),
            FaceHanging(f.hanging.map(opt)),
            KnotInterval(f64::from(UNIT >> f.cell.level) / unit),
        )
    };
    let boundary: Vec<Entity> = world
        .spawn_batch(topo.faces.iter().filter_map(|f| {
            f.boundary.map(|cube_face| {
                let (a, b, c, d, e) = face_bundle(f);
                (a, b, c, d, e, BoundaryFace(cube_face))
            })
        }))
        .collect();
    let interior: Vec<Entity> = world
        .spawn_batch(
            topo.faces
                .iter()
                .filter(|f| f.boundary.is_none())
                .map(face_bundle),
        )
        .collect();
    let (mut bi, mut ii) = (boundary.into_iter(), interior.into_iter());
    let faces: Vec<Entity> = topo
        .faces
        .iter()
        .filter_map(|f| {
            if f.boundary.is_some() {
                bi.next()
            } else {
                ii.next()
            }
        })
        .collect();
    let edges: Vec<Entity> = world
        .spawn_batch(topo.edges.iter().map(|e| {
            (
                e.cell,
                EdgeNodes(e.nodes.map(node)),
                KnotInterval(f64::from(e.cell.length) / unit),
            )
        }))
        .collect();

    let mut diagnostics = Vec::new();
    if outcome.capped_faces > 0 {
        diagnostics.push(Diagnostic::new(
            "refine_level_cap",
            format!(
                "{} boundary faces still exceed eps = {} x diagonal at max_level {}; {}",
                outcome.capped_faces,
                config.eps,
                config.max_level,
                if config.max_level < crate::components::MAX_LEVEL {
                    "raise refine.max_level (--max-level) for the full resolution".to_string()
                } else {
                    format!(
                        "{} is the deepest level the octree holds: the surface map compresses these faces below its resolution (raise refine.eps, --eps, or choose other corners, --corners)",
                        crate::components::MAX_LEVEL
                    )
                }
            ),
        ));
    }
    let n_items = topo.leaves.len() as u64;
    ctx.res.octree_index = Some(OctreeIndex::new(
        topo.nodes,
        nodes,
        topo.leaves,
        elements,
        topo.faces.iter().map(|f| f.cell).collect(),
        faces,
        topo.edges.iter().map(|e| e.cell).collect(),
        edges,
        RefinementSummary {
            passes: outcome.passes,
            capped_faces: outcome.capped_faces,
            max_level_reached: outcome.max_level_reached,
            diagonal,
        },
    ));
    Ok(StageReport {
        n_items,
        diagnostics,
        phases: Vec::new(),
    })
}
