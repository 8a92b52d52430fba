//! Pillowing (paper §3.3, Fig. 8): one boundary layer on the octree T-mesh.
//!
//! Reads: `TMESH`, `NODE_PHYS`, config `pillow`. Writes: `PILLOW` (copy-node and pillow-hex
//! entities, `PillowedKind` on every node, resource `quality_mesh`), `PILLOW_POS`; a re-run
//! clears `SMOOTH_POS` and `CONTROL_POINTS` (the copies they lived on are replaced).
//! Every octree boundary node gets a copy that keeps its surface position; the original moves
//! inward along the averaged inward normal by κ · (shortest incident boundary edge), shrunk
//! locally until no virtual hex inverts (`quality::pillow`). One pillow hex per octree
//! boundary face. Knot interval of the edges along the pillowing direction: the one constant
//! `pillow.c` (theory note §2.4). Node kinds after pillowing: the 8 old cube corners
//! extraordinary, the old nodes inside the 12 cube edges partial extraordinary, the 8 corner
//! copies A'..H' (boundary) partial extraordinary, everything else its octree kind.
//! Invariant (theory §1.1, tested): a uniform n³ octree gives (n+1)³ + 6n² + 2 nodes and
//! n³ + 6n² hexes. Cost: O(boundary faces) plus one virtual-hex check per shrink round.

use std::collections::HashMap;
use std::sync::Arc;

use glam::DVec3;
use hecs::Entity;

use crate::access::Data;
use crate::components::{
    BoundaryFlags, ControlPoint, ElementHanging, ElementNodes, NodeKey, NodeKind, PhysCoord,
    PillowCopy, PillowHex, PillowPos, PillowedKind, SmoothPos, UNIT,
};
use crate::config::Config;
use crate::error::StageError;
use crate::math::cube::CubeFace;
use crate::quality::surface::NodeChart;
use crate::quality::{self, BoundaryFace, HexMesh, NodeMotion, QualityTopology};
use crate::resources::{NodesByKind, PillowSummary, QualityMesh};
use crate::stage::{Ctx, Diagnostic, StageDesc, StageId, StageKind, StageReport};

/// Descriptor.
pub const DESC: StageDesc = StageDesc {
    id: StageId::Pillow,
    kind: StageKind::Structural,
    reads: Data::TMESH.union(Data::NODE_PHYS),
    // A re-run replaces the copy entities, so it also clears the later position columns
    // (`SMOOTH_POS`, `CONTROL_POINTS`): they are written (emptied) here and recomputed by
    // `smooth` and `optimize_quality`, which go stale.
    writes: Data::PILLOW
        .union(Data::PILLOW_POS)
        .union(Data::SMOOTH_POS)
        .union(Data::CONTROL_POINTS),
    summary: "one boundary layer: a copy of every boundary node, one hex per boundary face",
    config_changed: |a: &Config, b: &Config| a.pillow != b.pillow,
    run,
};

/// Pillowed kind of an octree node (`flags` = its cube-boundary flags).
fn old_kind(kind: NodeKind, flags: BoundaryFlags) -> NodeKind {
    match flags.bits().count_ones() {
        3 => NodeKind::Extraordinary,
        2 => NodeKind::PartialExtraordinary,
        _ => kind,
    }
}

/// Pillowed kind of a copy of an octree boundary node.
fn copy_kind(kind: NodeKind, flags: BoundaryFlags) -> NodeKind {
    match flags.bits().count_ones() {
        3 => NodeKind::PartialExtraordinary,
        _ => match kind {
            NodeKind::Extraordinary | NodeKind::PartialExtraordinary => NodeKind::Regular,
            k => k,
        },
    }
}

/// Motion and home parameter of a copy of the octree boundary node at `key`.
fn copy_chart(key: [u32; 3], h: f64) -> NodeChart {
    let u0 = DVec3::from_array(key.map(|k| f64::from(k) / f64::from(UNIT)));
    let on: Vec<usize> = (0..3).filter(|&a| key[a] == 0 || key[a] == UNIT).collect();
    let free: Vec<usize> = (0..3).filter(|a| !on.contains(a)).collect();
    let motion = match free.len() {
        2 => NodeMotion::Surface,
        1 => NodeMotion::Curve,
        _ => NodeMotion::Fixed,
    };
    NodeChart {
        motion,
        u0,
        axes: [
            free.first().copied().unwrap_or(0),
            free.get(1).copied().unwrap_or(0),
        ],
        h,
    }
}

fn run(ctx: &mut Ctx<'_>) -> Result<StageReport, StageError> {
    let cfg = &ctx.config.pillow;
    let index = ctx
        .res
        .octree_index
        .as_ref()
        .ok_or(StageError::missing("octree_index"))?;
    let world = &mut *ctx.world;

    // A re-run replaces the previous layer.
    let old: Vec<Entity> = world
        .query::<(Entity, &PillowCopy)>()
        .iter()
        .map(|(e, _)| e)
        .chain(world.query::<(Entity, &PillowHex)>().iter().map(|(e, _)| e))
        .collect();
    let had_layer = !old.is_empty();
    for e in old {
        world
            .despawn(e)
            .map_err(|_| StageError::missing("pillow entity"))?;
    }
    if had_layer {
        for &e in &index.node_entities {
            let _ = world.remove::<(SmoothPos, ControlPoint)>(e);
        }
    }

    // Gather the octree T-mesh into dense arrays.
    let dense: HashMap<Entity, u32> = index
        .node_entities
        .iter()
        .enumerate()
        .map(|(i, &e)| (e, i as u32))
        .collect();
    let id = |e: Entity| {
        dense
            .get(&e)
            .copied()
            .ok_or(StageError::missing("octree node"))
    };
    let mut positions = Vec::with_capacity(index.node_entities.len());
    let mut keys = Vec::with_capacity(index.node_entities.len());
    let mut kinds = Vec::with_capacity(index.node_entities.len());
    for &e in &index.node_entities {
        let mut q = world.query_one::<(&PhysCoord, &NodeKey, &NodeKind)>(e);
        let (p, k, kind) = q
            .get()
            .map_err(|_| StageError::missing("node components"))?;
        positions.push(p.0);
        keys.push(k.0);
        kinds.push(*kind);
    }
    let mut hexes = Vec::with_capacity(index.element_entities.len());
    let mut hanging = Vec::with_capacity(index.element_entities.len());
    let mut boundary = Vec::new();
    let mut boundary_face_entities = Vec::new();
    for (e, (&entity, leaf)) in index.element_entities.iter().zip(&index.leaves).enumerate() {
        let mut q = world.query_one::<(&ElementNodes, &ElementHanging)>(entity);
        let (nodes, hang) = q
            .get()
            .map_err(|_| StageError::missing("element components"))?;
        let mut corners = [0u32; 8];
        for (c, &n) in corners.iter_mut().zip(&nodes.0) {
            *c = id(n)?;
        }
        hexes.push(corners);
        let mut h = quality::ElementHanging::default();
        for (slot, n) in h.edges.iter_mut().zip(&hang.edges) {
            *slot = n.map(id).transpose()?;
        }
        for (slot, n) in h.faces.iter_mut().zip(&hang.faces) {
            *slot = n.map(id).transpose()?;
        }
        hanging.push(h);
        let (origin, size) = (leaf.origin(), leaf.size());
        for f in CubeFace::ALL {
            let axis = f.axis();
            let side = u32::from(f.side());
            let on = if side == 0 {
                origin[axis] == 0
            } else {
                origin[axis] + size == UNIT
            };
            if !on {
                continue;
            }
            let mut face_origin = origin;
            face_origin[axis] += size * side;
            let cell = crate::components::FaceCell {
                axis: axis as u8,
                level: leaf.level,
                origin: face_origin,
            };
            boundary.push(BoundaryFace {
                hex: e as u32,
                face: f.index() as u8,
            });
            boundary_face_entities.push((
                index
                    .face(cell)
                    .ok_or(StageError::missing("boundary face"))?,
                size,
            ));
        }
    }
    let n_old = positions.len();
    let mesh = HexMesh {
        positions,
        hexes,
        hanging,
    };
    let result = quality::pillow(&mesh, &boundary, cfg)?;

    // Home parameters and finite-difference steps of the copies.
    let mut step = vec![f64::INFINITY; result.copy_of.len()];
    let first = result.first_pillow_hex as usize;
    for (i, &(_, size)) in boundary_face_entities.iter().enumerate() {
        let h = f64::from(size) / f64::from(UNIT) / 4.0;
        for &n in &result.mesh.hexes[first + i][4..] {
            if let Some(c) = (n as usize).checked_sub(n_old) {
                step[c] = step[c].min(h);
            }
        }
    }
    let mut charts = vec![NodeChart::FREE; n_old];
    for (c, &orig) in result.copy_of.iter().enumerate() {
        charts.push(copy_chart(keys[orig as usize], step[c]));
    }

    // Scatter: components on the octree nodes, new copy and pillow-hex entities.
    let mut by_kind = NodesByKind::default();
    for (i, &e) in index.node_entities.iter().enumerate() {
        let kind = old_kind(kinds[i], BoundaryFlags::of_key(keys[i]));
        by_kind.add(kind);
        world
            .insert(e, (PillowPos(result.mesh.positions[i]), PillowedKind(kind)))
            .map_err(|_| StageError::missing("octree node"))?;
    }
    let copy_kinds: Vec<NodeKind> = result
        .copy_of
        .iter()
        .map(|&o| copy_kind(kinds[o as usize], BoundaryFlags::of_key(keys[o as usize])))
        .collect();
    for &k in &copy_kinds {
        by_kind.add(k);
    }
    let copies: Vec<Entity> = world
        .spawn_batch(result.copy_of.iter().enumerate().map(|(c, &orig)| {
            (
                PillowCopy(index.node_entities[orig as usize]),
                PillowedKind(copy_kinds[c]),
                PillowPos(result.mesh.positions[n_old + c]),
            )
        }))
        .collect();
    let mut nodes = index.node_entities.clone();
    nodes.extend_from_slice(&copies);
    let pillow_hexes: Vec<PillowHex> = boundary_face_entities
        .iter()
        .enumerate()
        .map(|(i, &(face, _))| PillowHex {
            nodes: result.mesh.hexes[first + i].map(|n| nodes[n as usize]),
            face,
        })
        .collect();
    let n_pillow = pillow_hexes.len();
    world.spawn_batch(pillow_hexes.into_iter().map(|h| (h,)));

    let count = |m: NodeMotion| charts.iter().filter(|c| c.motion == m).count();
    let summary = PillowSummary {
        nodes: nodes.len(),
        elements: result.mesh.hexes.len(),
        copies: copies.len(),
        pillow_hexes: n_pillow,
        kinds: by_kind,
        surface_nodes: count(NodeMotion::Surface),
        seam_nodes: count(NodeMotion::Curve),
        fixed_nodes: count(NodeMotion::Fixed),
        min_offset_fraction: result.min_offset_fraction,
        shrink_rounds: result.shrink_rounds,
        inverted: result.inverted,
    };
    let mut diagnostics = Vec::new();
    if result.inverted > 0 {
        diagnostics.push(Diagnostic::new(
            "pillow_inverted",
            format!(
                "{} virtual hexes are inverted after pillowing ({} shrink rounds); the \
                 optimiser will try to untangle them",
                result.inverted, result.shrink_rounds
            ),
        ));
    }
    let topology = QualityTopology::from_mesh(&result.mesh)?;
    let levels: Vec<u8> = index
        .leaves
        .iter()
        .map(|l| l.level)
        .chain(boundary.iter().map(|b| index.leaves[b.hex as usize].level))
        .collect();
    ctx.res.smooth_report = None;
    ctx.res.quality_report = None;
    ctx.res.quality_mesh = Some(QualityMesh {
        nodes,
        n_octree_nodes: n_old,
        hexes: result.mesh.hexes,
        hanging: result.mesh.hanging,
        levels,
        first_pillow_hex: result.first_pillow_hex,
        copy_of: result.copy_of,
        charts,
        c: result.c,
        summary,
        topology: Arc::new(topology),
    });
    Ok(StageReport {
        n_items: (copies.len() + n_pillow) as u64,
        diagnostics,
        phases: Vec::new(),
    })
}
