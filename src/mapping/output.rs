//! Files for a look: `patches.vtu` (triangles with their patch id plus the 12 curves as line
//! cells) and `cube_map.obj` (the working triangulation laid on the cube, Fig. 5(c)).

use std::fmt::Write as _;

use crate::io::vtu::{DataArray, UnstructuredGrid};
use crate::resources::PatchMap;

/// VTK cell type of a triangle.
const VTK_TRIANGLE: u8 = 5;
/// VTK cell type of a line segment.
const VTK_LINE: u8 = 3;

/// The contents of `patches.vtu`: the working mesh's triangles with cell data `patch` (cube
/// face index, `CubeFace::ALL` order; −1 on curve cells) and `curve` (cube edge index, −1 on
/// triangles), followed by one line cell per curve segment.
pub fn patches_vtu(map: &PatchMap) -> String {
    let mut grid = UnstructuredGrid {
        points: map.mesh.positions.clone(),
        ..UnstructuredGrid::default()
    };
    let (mut patch, mut curve) = (Vec::new(), Vec::new());
    for (t, tri) in map.mesh.triangles.iter().enumerate() {
        grid.push_cell(VTK_TRIANGLE, tri);
        patch.push(i32::from(map.triangle_face[t]));
        curve.push(-1);
    }
    for (k, c) in map.curves.iter().enumerate() {
        for w in c.vertices.windows(2) {
            grid.push_cell(VTK_LINE, w);
            patch.push(-1);
            curve.push(k as i32);
        }
    }
    grid.cell_data.push(DataArray::i32("patch", patch));
    grid.cell_data.push(DataArray::i32("curve", curve));
    grid.to_xml()
}

/// The contents of `cube_map.obj`: every working vertex at its cube position, the working
/// triangles (1-based), one group per cube face.
pub fn cube_map_obj(map: &PatchMap) -> String {
    let mut s = String::with_capacity(48 * (map.cube.len() + map.mesh.n_triangles()));
    s.push_str("# tsolid cube map: the working triangulation on the boundary of [0,1]^3\n");
    for p in &map.cube {
        let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
    }
    for fp in &map.faces {
        let _ = writeln!(s, "g {:?}", fp.solution.face);
        for &t in &fp.solution.triangles {
            let [a, b, c] = map.mesh.triangles[t as usize];
            let _ = writeln!(s, "f {} {} {}", a + 1, b + 1, c + 1);
        }
    }
    s
}
