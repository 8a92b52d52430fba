//! Procedural closed genus-zero meshes for tests, doctests and benchmarks.

use glam::DVec3;

use super::InputMesh;
use crate::io::RawMesh;

fn validated(raw: RawMesh) -> InputMesh {
    // The fixtures are closed genus-zero manifolds by construction.
    InputMesh::from_raw(raw)
        .map(|(mesh, _)| mesh)
        .expect("invariant: procedural fixtures are valid meshes")
}

/// The regular octahedron with vertices at ±1 on the axes (6 vertices, 8 triangles).
pub fn octahedron() -> InputMesh {
    validated(octahedron_raw())
}

fn octahedron_raw() -> RawMesh {
    RawMesh::new(
        vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ],
        vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ],
    )
}

/// The octahedron subdivided `level` times (each triangle into 4) and pushed onto the unit
/// sphere: 4^level · 8 triangles.
pub fn icosphere(level: u32) -> InputMesh {
    let raw = octahedron_raw();
    let mut positions = raw.positions;
    let mut triangles: Vec<[u32; 3]> = raw.triangles.iter().map(|t| t.map(|v| v as u32)).collect();
    for _ in 0..level {
        let mut midpoint = std::collections::HashMap::new();
        let mut next = Vec::with_capacity(triangles.len() * 4);
        let mut mid = |a: u32, b: u32, positions: &mut Vec<DVec3>| -> u32 {
            *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let p = ((positions[a as usize] + positions[b as usize]) * 0.5).normalize();
                positions.push(p);
                positions.len() as u32 - 1
            })
        };
        for &[a, b, c] in &triangles {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        triangles = next;
    }
    validated(RawMesh {
        positions,
        triangles: triangles.into_iter().map(|t| t.map(u64::from)).collect(),
    })
}
