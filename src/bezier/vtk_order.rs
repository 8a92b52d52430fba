//! The VTK 9 point order of a Bézier (higher-order) hexahedron of degrees (p0,p1,p2), after
//! `vtkHigherOrderHexahedron::PointIndexFromIJK` (docs/formats.md §1): corners, edge interiors
//! (each in increasing parameter order), face interiors (faces i=0, i=p0, j=0, j=p1, k=0, k=p2),
//! then the body, first index fastest.

/// Position in the VTK file order of lattice point (i,j,k) of a hexahedron of degrees `p`
/// (every degree ≥ 1).
pub fn vtk_index(p: [usize; 3], ijk: [usize; 3]) -> usize {
    let [i, j, k] = ijk;
    let ib = i == 0 || i == p[0];
    let jb = j == 0 || j == p[1];
    let kb = k == 0 || k == p[2];
    let n_bdy = usize::from(ib) + usize::from(jb) + usize::from(kb);
    let (e0, e1, e2) = (p[0] - 1, p[1] - 1, p[2] - 1);
    if n_bdy == 3 {
        let base = match (i != 0, j != 0) {
            (false, false) => 0,
            (true, false) => 1,
            (true, true) => 2,
            (false, true) => 3,
        };
        return base + if k != 0 { 4 } else { 0 };
    }
    let mut offset = 8;
    if n_bdy == 2 {
        let layer = if k != 0 { 2 * (e0 + e1) } else { 0 };
        if !ib {
            // i-axis edge: (0→1) at j=0, (3→2) at j=p1.
            return offset + layer + (i - 1) + if j != 0 { e0 + e1 } else { 0 };
        }
        if !jb {
            // j-axis edge: (1→2) at i=p0, (0→3) at i=0.
            return offset + layer + (j - 1) + if i != 0 { e0 } else { 2 * e0 + e1 };
        }
        // k-axis edges at corners 0, 1, 2, 3.
        offset += 4 * (e0 + e1);
        let corner = match (i != 0, j != 0) {
            (false, false) => 0,
            (true, false) => 1,
            (true, true) => 2,
            (false, true) => 3,
        };
        return offset + (k - 1) + e2 * corner;
    }
    offset += 4 * (e0 + e1 + e2);
    if n_bdy == 1 {
        if ib {
            return offset + (j - 1) + e1 * (k - 1) + if i != 0 { e1 * e2 } else { 0 };
        }
        offset += 2 * e1 * e2;
        if jb {
            return offset + (i - 1) + e0 * (k - 1) + if j != 0 { e0 * e2 } else { 0 };
        }
        offset += 2 * e0 * e2;
        return offset + (i - 1) + e0 * (j - 1) + if k != 0 { e0 * e1 } else { 0 };
    }
    offset += 2 * (e1 * e2 + e0 * e2 + e0 * e1);
    offset + (i - 1) + e0 * ((j - 1) + e1 * (k - 1))
}

/// Lattice indices (i,j,k) of all (p0+1)(p1+1)(p2+1) points in VTK file order.
pub fn vtk_point_order(p: [usize; 3]) -> Vec<[usize; 3]> {
    let n = (p[0] + 1) * (p[1] + 1) * (p[2] + 1);
    let mut out = vec![[0; 3]; n];
    for k in 0..=p[2] {
        for j in 0..=p[1] {
            for i in 0..=p[0] {
                out[vtk_index(p, [i, j, k])] = [i, j, k];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/formats.md §1, the cubic vector.
    #[rustfmt::skip]
    const CUBIC: [[usize; 3]; 64] = [
        [0, 0, 0], [3, 0, 0], [3, 3, 0], [0, 3, 0], [0, 0, 3], [3, 0, 3], [3, 3, 3], [0, 3, 3],
        [1, 0, 0], [2, 0, 0], [3, 1, 0], [3, 2, 0], [1, 3, 0], [2, 3, 0], [0, 1, 0], [0, 2, 0],
        [1, 0, 3], [2, 0, 3], [3, 1, 3], [3, 2, 3], [1, 3, 3], [2, 3, 3], [0, 1, 3], [0, 2, 3],
        [0, 0, 1], [0, 0, 2], [3, 0, 1], [3, 0, 2], [3, 3, 1], [3, 3, 2], [0, 3, 1], [0, 3, 2],
        [0, 1, 1], [0, 2, 1], [0, 1, 2], [0, 2, 2], [3, 1, 1], [3, 2, 1], [3, 1, 2], [3, 2, 2],
        [1, 0, 1], [2, 0, 1], [1, 0, 2], [2, 0, 2], [1, 3, 1], [2, 3, 1], [1, 3, 2], [2, 3, 2],
        [1, 1, 0], [2, 1, 0], [1, 2, 0], [2, 2, 0], [1, 1, 3], [2, 1, 3], [1, 2, 3], [2, 2, 3],
        [1, 1, 1], [2, 1, 1], [1, 2, 1], [2, 2, 1], [1, 1, 2], [2, 1, 2], [1, 2, 2], [2, 2, 2],
    ];

    #[test]
    fn cubic_order_matches_the_formats_vector() {
        assert_eq!(vtk_point_order([3, 3, 3]), CUBIC.to_vec());
    }

    #[test]
    fn every_degree_gives_a_permutation() {
        for p in [
            [1, 1, 1],
            [3, 3, 2],
            [2, 3, 3],
            [3, 2, 2],
            [2, 2, 2],
            [1, 2, 3],
        ] {
            let order = vtk_point_order(p);
            let mut seen = vec![false; order.len()];
            for [i, j, k] in &order {
                let flat = i + (p[0] + 1) * (j + (p[1] + 1) * k);
                assert!(!seen[flat], "{p:?}: ({i},{j},{k}) twice");
                seen[flat] = true;
            }
            assert!(seen.iter().all(|&s| s));
            assert_eq!(
                order[..8],
                [
                    [0, 0, 0],
                    [p[0], 0, 0],
                    [p[0], p[1], 0],
                    [0, p[1], 0],
                    [0, 0, p[2]],
                    [p[0], 0, p[2]],
                    [p[0], p[1], p[2]],
                    [0, p[1], p[2]]
                ]
            );
        }
    }
}
