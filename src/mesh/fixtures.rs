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

/// The raw (unvalidated) octahedron of [`octahedron`], outward oriented.
pub fn octahedron_raw() -> RawMesh {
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
    validated(icosphere_raw(level))
}

/// The raw (unvalidated) mesh of [`icosphere`].
pub fn icosphere_raw(level: u32) -> RawMesh {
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
    RawMesh {
        positions,
        triangles: triangles.into_iter().map(|t| t.map(u64::from)).collect(),
    }
}

/// A regular tetrahedron, outward oriented (4 vertices, 4 triangles).
pub fn tetrahedron_raw() -> RawMesh {
    RawMesh::new(
        vec![
            [1.0, 1.0, 1.0],
            [1.0, -1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-1.0, -1.0, 1.0],
        ],
        vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
    )
}

/// A torus of revolution (radii 2 and 0.5) with `major × minor` quads split into triangles:
/// a closed genus-1 manifold, `major · minor` vertices, `2 · major · minor` triangles.
pub fn torus_raw(major: u32, minor: u32) -> RawMesh {
    let (major, minor) = (major.max(3), minor.max(3));
    let mut positions = Vec::new();
    for i in 0..major {
        let u = f64::from(i) / f64::from(major) * std::f64::consts::TAU;
        for j in 0..minor {
            let v = f64::from(j) / f64::from(minor) * std::f64::consts::TAU;
            let r = 2.0 + 0.5 * v.cos();
            positions.push([r * u.cos(), r * u.sin(), 0.5 * v.sin()]);
        }
    }
    let id = |i: u32, j: u32| (i % major) * minor + (j % minor);
    let mut triangles = Vec::new();
    for i in 0..major {
        for j in 0..minor {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    RawMesh::new(positions, triangles)
}
