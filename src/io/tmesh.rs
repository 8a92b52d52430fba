//! The T-mesh as a VTK unstructured grid (`tmesh.vtu`, formats.md §5).

use std::collections::HashMap;

use glam::DVec3;
use hecs::{Entity, World};

use super::vtu::{DataArray, UnstructuredGrid};
use crate::components::{BoundaryFlags, ElementNodes, NodeKey, NodeKind, OctreeCell, PhysCoord};
use crate::math::cube::CORNERS;
use crate::octree::key::morton3;
use crate::octree::CellKey;

/// VTK cell type of a linear hexahedron.
pub const VTK_HEXAHEDRON: u8 = 12;

/// The T-mesh of `world` as linear hexahedra: one point per node (Morton order of the integer
/// key, hanging nodes included as points some cells do not reference) with point data
/// `node_kind` (0 regular, 1 edge T-junction, 2 face T-junction, 3 partial extraordinary,
/// 4 extraordinary) and `boundary` (the [`BoundaryFlags`] bits, 0 inside), one cell per
/// element (octree order) with cell data `scaled_jacobian_min` (corner scaled Jacobian of the
/// trilinear hex, formats.md §4), `level` and `pillowed` (0: the octree has no pillow layer).
pub fn tmesh_grid(world: &World) -> UnstructuredGrid {
    let mut nodes: Vec<(u64, Entity, DVec3, NodeKind, BoundaryFlags)> = world
        .query::<(Entity, &NodeKey, &PhysCoord, &NodeKind, &BoundaryFlags)>()
        .iter()
        .map(|(e, k, p, kind, flags)| (morton3(k.0), e, p.0, *kind, *flags))
        .collect();
    nodes.sort_unstable_by_key(|n| n.0);
    let point_of: HashMap<Entity, u32> = nodes
        .iter()
        .enumerate()
        .map(|(i, n)| (n.1, i as u32))
        .collect();
    let mut elements: Vec<(OctreeCell, [Entity; 8])> = world
        .query::<(&OctreeCell, &ElementNodes)>()
        .iter()
        .map(|(c, n)| (*c, n.0))
        .collect();
    elements.sort_unstable_by_key(|(c, _)| CellKey::of_cell(*c).sort_key());

    let mut grid = UnstructuredGrid {
        points: nodes.iter().map(|n| n.2).collect(),
        ..UnstructuredGrid::default()
    };
    let mut jacobian = Vec::with_capacity(elements.len());
    for (_, corners) in &elements {
        let ids = corners.map(|e| point_of[&e]);
        grid.push_cell(VTK_HEXAHEDRON, &ids);
        jacobian.push(min_scaled_jacobian(&ids.map(|i| grid.points[i as usize])));
    }
    grid.point_data = vec![
        DataArray::u8("node_kind", nodes.iter().map(|n| n.3.code()).collect()),
        DataArray::u8("boundary", nodes.iter().map(|n| n.4.bits()).collect()),
    ];
    grid.cell_data = vec![
        DataArray::f64("scaled_jacobian_min", jacobian),
        DataArray::i32(
            "level",
            elements.iter().map(|(c, _)| i32::from(c.level)).collect(),
        ),
        DataArray::u8("pillowed", vec![0; elements.len()]),
    ];
    grid
}

/// Minimum over the 8 corners of det\[e1,e2,e3\] / (|e1||e2||e3|) with e_i the edges leaving
/// the corner along +x, +y, +z of the element frame (right-handed): 1 for a unit cube,
/// negative for an inverted corner, 0 for a degenerate one.
pub fn min_scaled_jacobian(p: &[DVec3; 8]) -> f64 {
    let index = |c: [u8; 3]| {
        CORNERS
            .iter()
            .position(|&x| x == c)
            .expect("invariant: CORNERS holds all 8 corners")
    };
    let mut worst = f64::INFINITY;
    for (i, c) in CORNERS.iter().enumerate() {
        let step = |axis: usize| {
            let mut n = *c;
            n[axis] = 1 - n[axis];
            let sign = if c[axis] == 0 { 1.0 } else { -1.0 };
            sign * (p[index(n)] - p[i])
        };
        let (e1, e2, e3) = (step(0), step(1), step(2));
        let den = e1.length() * e2.length() * e3.length();
        let j = if den > 0.0 {
            e1.cross(e2).dot(e3) / den
        } else {
            0.0
        };
        worst = worst.min(j);
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::cube::corner_position;

    #[test]
    fn unit_and_mirrored_cubes() {
        let cube = [0u8, 1, 2, 3, 4, 5, 6, 7].map(corner_position);
        assert_eq!(min_scaled_jacobian(&cube), 1.0);
        let mirrored = cube.map(|p| DVec3::new(-p.x, p.y, p.z));
        assert_eq!(min_scaled_jacobian(&mirrored), -1.0);
    }
}
