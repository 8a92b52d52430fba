//! Bézier cells of one element from the knot rectangles of its active functions
//! (theory §5.1): fine grid + union-find; a class that is not a box (a knot plane of one
//! function that ends inside the element leaves an L-shaped class) is split into boxes.

use super::ien::IenEntry;
use super::placement::PlacedElement;

/// A Bézier element: a closed sub-box of a T-mesh element, in the element frame, in units.
///
/// All knots are integers in units of 2^-lmax (the mirror and boundary rules only copy or
/// zero existing intervals), so the boxes are exact integer boxes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BezierBox {
    /// Lower corner.
    pub lo: [i64; 3],
    /// Upper corner.
    pub hi: [i64; 3],
}

/// Index-space bounding box of a union-find class and its cell count.
type ClassBox = ([usize; 3], [usize; 3], usize);

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

/// The box partition of `e` on which every function of `ien` is polynomial: the classes of
/// fine cells not separated by any function's knot rectangle, each class that is a box as
/// one box (the coarsest partition), a class that is not a box split greedily into boxes
/// (x runs, then y, then z), in order of their lowest fine cell.
pub(crate) fn bezier_cells(e: &PlacedElement, ien: &[IenEntry]) -> Vec<BezierBox> {
    let grid: [Vec<i64>; 3] = std::array::from_fn(|k| {
        let mut v = vec![e.lo[k], e.hi[k]];
        for a in ien {
            v.extend(
                a.knots[k]
                    .iter()
                    .copied()
                    .filter(|&x| e.lo[k] < x && x < e.hi[k]),
            );
        }
        v.sort_unstable();
        v.dedup();
        v
    });
    let dims: [usize; 3] = std::array::from_fn(|k| grid[k].len() - 1);
    let cell = |i: [usize; 3]| (i[0] + dims[0] * (i[1] + dims[1] * i[2])) as u32;
    let n_cells = dims[0] * dims[1] * dims[2];
    let mut parent: Vec<u32> = (0..n_cells as u32).collect();
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for plane in 1..dims[axis] {
            let x = grid[axis][plane];
            let rects: Vec<&IenEntry> = ien.iter().filter(|a| a.knots[axis].contains(&x)).collect();
            for j in 0..dims[u] {
                for l in 0..dims[v] {
                    let (u0, u1) = (grid[u][j], grid[u][j + 1]);
                    let (v0, v1) = (grid[v][l], grid[v][l + 1]);
                    let covered = rects.iter().any(|a| {
                        a.knots[u][0] <= u0
                            && u1 <= a.knots[u][4]
                            && a.knots[v][0] <= v0
                            && v1 <= a.knots[v][4]
                    });
                    if !covered {
                        let mut i0 = [0; 3];
                        i0[axis] = plane - 1;
                        i0[u] = j;
                        i0[v] = l;
                        let mut i1 = i0;
                        i1[axis] = plane;
                        let (a, b) = (find(&mut parent, cell(i0)), find(&mut parent, cell(i1)));
                        if a != b {
                            parent[a.max(b) as usize] = a.min(b);
                        }
                    }
                }
            }
        }
    }
    // Classes in order of their first cell; bounding boxes in index space.
    let mut bbox: Vec<Option<ClassBox>> = vec![None; n_cells];
    let mut order = Vec::new();
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                let i = [x, y, z];
                let r = find(&mut parent, cell(i)) as usize;
                match &mut bbox[r] {
                    None => {
                        bbox[r] = Some((i, i, 1));
                        order.push(r);
                    }
                    Some((lo, hi, count)) => {
                        for k in 0..3 {
                            lo[k] = lo[k].min(i[k]);
                            hi[k] = hi[k].max(i[k]);
                        }
                        *count += 1;
                    }
                }
            }
        }
    }
    let mut out = Vec::with_capacity(order.len());
    let mut done = vec![false; n_cells];
    for r in order {
        let (lo, hi, count) = bbox[r].expect("invariant: class recorded");
        let volume: usize = (0..3).map(|k| hi[k] - lo[k] + 1).product();
        if volume == count {
            out.push(BezierBox {
                lo: std::array::from_fn(|k| grid[k][lo[k]]),
                hi: std::array::from_fn(|k| grid[k][hi[k] + 1]),
            });
            continue;
        }
        // Greedy boxes of the class: from each free cell, extend along x, then whole rows
        // along y, then whole slabs along z, while the cells are free and in the class.
        let free = |i: [usize; 3], parent: &mut [u32], done: &[bool]| {
            !done[cell(i) as usize] && find(parent, cell(i)) as usize == r
        };
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    if !free([x, y, z], &mut parent, &done) {
                        continue;
                    }
                    let mut x1 = x;
                    while x1 < hi[0] && free([x1 + 1, y, z], &mut parent, &done) {
                        x1 += 1;
                    }
                    let mut y1 = y;
                    while y1 < hi[1] && (x..=x1).all(|xi| free([xi, y1 + 1, z], &mut parent, &done))
                    {
                        y1 += 1;
                    }
                    let mut z1 = z;
                    while z1 < hi[2]
                        && (y..=y1)
                            .all(|yi| (x..=x1).all(|xi| free([xi, yi, z1 + 1], &mut parent, &done)))
                    {
                        z1 += 1;
                    }
                    for zi in z..=z1 {
                        for yi in y..=y1 {
                            for xi in x..=x1 {
                                done[cell([xi, yi, zi]) as usize] = true;
                            }
                        }
                    }
                    out.push(BezierBox {
                        lo: [grid[0][x], grid[1][y], grid[2][z]],
                        hi: [grid[0][x1 + 1], grid[1][y1 + 1], grid[2][z1 + 1]],
                    });
                }
            }
        }
    }
    out
}
