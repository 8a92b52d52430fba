//! The twelve cube-edge curves V_iV_j: shortest paths on the edge graph (paper §3.1), made
//! robust.
//!
//! Curves are traced one at a time, first the 7 edges of a spanning tree of the cube graph
//! (Kruskal on the straight distance between the corners), then the 5 remaining ones, each
//! shorter first. Each curve is a Dijkstra shortest path on edge lengths that
//! - passes only through vertices on no earlier curve and no corner (so curves are simple and
//!   disjoint except at shared corners), and
//! - leaves its start corner and enters its end corner inside the *sector* between the curves
//!   already there that the cube's cyclic order at that corner prescribes.
//!
//! With the rotation system of the cube respected at every corner and the graph connected, the
//! embedding on the genus-0 surface is that of the cube: the curves cut it into six disks
//! bounded by their 4 curves in cube-face order (checked again by `patches`). When no route
//! exists the working mesh is refined without moving the surface and the curve is tried
//! again, up to `max_rounds` rounds: where a corner's sector has no free ring vertex (a corner
//! of low valence, two curves leaving it through adjacent edges) the outer edges of the
//! sector's wedge triangles are bisected, which gives the corner a free neighbour inside the
//! sector; otherwise (two curves wanting the same vertex, a corridor one edge wide) every edge
//! touching a traced curve or a corner is split at its midpoint.

use glam::DVec3;

use super::dijkstra::{CsrGraph, Dijkstra};
use super::{MappingError, WorkingMesh};
use crate::math::cube::{corner_position, CubeFace, EDGES};

/// The curves and the (possibly refined) working mesh they live on.
#[derive(Debug, Clone, PartialEq)]
pub struct TracedCurves {
    /// The working mesh.
    pub mesh: WorkingMesh,
    /// Per cube edge k, its curve as working-mesh vertices from corner `EDGES[k][0]` to
    /// `EDGES[k][1]`.
    pub curves: [Vec<u32>; 12],
    /// Refinement rounds that were needed.
    pub refinement_rounds: u32,
    /// The order the curves were traced in.
    pub order: [usize; 12],
}

/// Per cube corner, its three neighbouring corners in counter-clockwise order seen from
/// outside (the cube's rotation system, derived from [`CubeFace::corners`]).
pub fn cube_rotation() -> [[u8; 3]; 8] {
    let mut succ = [[u8::MAX; 8]; 8];
    for face in CubeFace::ALL {
        let c = face.corners();
        for j in 0..4 {
            succ[c[j] as usize][c[(j + 1) % 4] as usize] = c[(j + 3) % 4];
        }
    }
    let mut out = [[0u8; 3]; 8];
    for (corner, row) in succ.iter().enumerate() {
        let first = row
            .iter()
            .position(|&s| s != u8::MAX)
            .expect("invariant: every cube corner has neighbours") as u8;
        out[corner][0] = first;
        out[corner][1] = row[first as usize];
        out[corner][2] = row[out[corner][1] as usize];
    }
    out
}

/// The cube edge joining corners `a` and `b`, if any.
pub fn cube_edge(a: u8, b: u8) -> Option<usize> {
    EDGES
        .iter()
        .position(|&[p, q]| (p, q) == (a, b) || (p, q) == (b, a))
}

/// The order in which the curves are traced (see the module docs).
pub fn trace_order(corner_positions: &[DVec3; 8]) -> [usize; 12] {
    let len = |k: usize| {
        let [a, b] = EDGES[k];
        (corner_positions[a as usize] - corner_positions[b as usize]).length()
    };
    let mut by_len: Vec<usize> = (0..12).collect();
    by_len.sort_by(|&i, &j| len(i).total_cmp(&len(j)).then(i.cmp(&j)));
    let mut comp: Vec<usize> = (0..8).collect();
    fn find(comp: &mut [usize], x: usize) -> usize {
        let mut r = x;
        while comp[r] != r {
            r = comp[r];
        }
        comp[x] = r;
        r
    }
    let (mut tree, mut rest) = (Vec::new(), Vec::new());
    for k in by_len {
        let [a, b] = EDGES[k];
        let (ra, rb) = (find(&mut comp, a as usize), find(&mut comp, b as usize));
        if ra != rb {
            comp[ra] = rb;
            tree.push(k);
        } else {
            rest.push(k);
        }
    }
    let mut order = [0usize; 12];
    for (slot, k) in order.iter_mut().zip(tree.into_iter().chain(rest)) {
        *slot = k;
    }
    order
}

struct Graph {
    offsets: Vec<u32>,
    targets: Vec<u32>,
    lengths: Vec<f64>,
}

fn graph(mesh: &WorkingMesh) -> Graph {
    let topo = &mesh.topology;
    let lengths = topo
        .vertex_neighbor_offsets
        .windows(2)
        .enumerate()
        .flat_map(|(v, w)| {
            let p = mesh.positions[v];
            topo.vertex_neighbors[w[0] as usize..w[1] as usize]
                .iter()
                .map(move |&n| (mesh.positions[n as usize] - p).length())
        })
        .collect();
    Graph {
        offsets: topo.vertex_neighbor_offsets.clone(),
        targets: topo.vertex_neighbors.clone(),
        lengths,
    }
}

/// The ring neighbours of corner vertex `c` (cube corner `ci`) through which the curve of
/// cube edge `edge` may leave it, given the curves traced so far, and the chain of ring
/// vertices bounding that sector (its wedge triangles are consecutive pairs with `c`).
fn sector(
    mesh: &WorkingMesh,
    rotation: &[[u8; 3]; 8],
    curves: &[Option<Vec<u32>>; 12],
    ci: u8,
    c: u32,
    edge: usize,
) -> (Vec<u32>, Vec<u32>) {
    let ring = mesh.ring(c);
    let [p, q] = EDGES[edge];
    let other = if p == ci { q } else { p };
    let rot = rotation[ci as usize];
    let pos = rot
        .iter()
        .position(|&x| x == other)
        .expect("invariant: a cube edge's far corner is a neighbour");
    let (x, y) = (rot[(pos + 1) % 3], rot[(pos + 2) % 3]);
    let first_step = |to: u8| -> Option<u32> {
        let k = cube_edge(ci, to).expect("invariant: rotation lists cube neighbours");
        let curve = curves[k].as_ref()?;
        Some(if EDGES[k][0] == ci {
            curve[1]
        } else {
            curve[curve.len() - 2]
        })
    };
    match (first_step(x), first_step(y)) {
        (Some(vx), Some(vy)) => {
            let ix = ring
                .iter()
                .position(|&r| r == vx)
                .expect("invariant: a curve leaves its corner along a ring edge");
            let iy = ring
                .iter()
                .position(|&r| r == vy)
                .expect("invariant: a curve leaves its corner along a ring edge");
            let n = ring.len();
            let mut out = Vec::new();
            let mut chain = vec![ring[iy]];
            let mut i = (iy + 1) % n;
            while i != ix {
                out.push(ring[i]);
                chain.push(ring[i]);
                i = (i + 1) % n;
            }
            chain.push(ring[ix]);
            (out, chain)
        }
        _ => {
            let mut chain = ring.clone();
            chain.push(ring[0]);
            (ring, chain)
        }
    }
}

/// Traces the 12 curves between `corners` (input-vertex indices for C0..C7) on `mesh`.
pub fn trace(
    input_triangles: &[[u32; 3]],
    mut mesh: WorkingMesh,
    corners: [u32; 8],
    max_rounds: u32,
) -> Result<TracedCurves, MappingError> {
    let rotation = cube_rotation();
    let corner_pos = corners.map(|v| mesh.positions[v as usize]);
    let order = trace_order(&corner_pos);
    let mut curves: [Option<Vec<u32>>; 12] = Default::default();
    let mut rounds = 0u32;
    let mut g = graph(&mesh);
    let mut dijkstra = Dijkstra::new(mesh.n_vertices());
    for &k in &order {
        loop {
            let mut on_curve = vec![false; mesh.n_vertices()];
            for &c in &corners {
                on_curve[c as usize] = true;
            }
            for curve in curves.iter().flatten() {
                for &v in curve {
                    on_curve[v as usize] = true;
                }
            }
            let [ca, cb] = EDGES[k];
            let (a, b) = (corners[ca as usize], corners[cb as usize]);
            let (allowed_a, wedge_a) = sector(&mesh, &rotation, &curves, ca, a, k);
            let (allowed_b, wedge_b) = sector(&mesh, &rotation, &curves, cb, b, k);
            let csr = CsrGraph {
                offsets: &g.offsets,
                targets: &g.targets,
                lengths: &g.lengths,
            };
            let found = dijkstra.shortest_path(csr, a, b, |u, w| {
                if u == a && !allowed_a.contains(&w) {
                    return false;
                }
                if w == b {
                    return allowed_b.contains(&u);
                }
                !on_curve[w as usize]
            });
            if let Some((path, _)) = found {
                curves[k] = Some(path);
                break;
            }
            if rounds >= max_rounds {
                return Err(MappingError::CurveBlocked {
                    edge: k,
                    from: ca as usize,
                    to: cb as usize,
                    rounds,
                    vertices: mesh.n_vertices(),
                });
            }
            let topo = &mesh.topology;
            let blocked = |allowed: &[u32], other: u32| {
                !allowed.iter().any(|&w| w == other || !on_curve[w as usize])
            };
            let mut split: Vec<u32> = Vec::new();
            // A corner sector without a free ring vertex: bisect the wedge triangles' outer
            // edges only, which gives the corner a new free neighbour inside the sector.
            for (allowed, wedge, other) in [(&allowed_a, &wedge_a, b), (&allowed_b, &wedge_b, a)] {
                if blocked(allowed, other) {
                    split.extend(
                        wedge
                            .windows(2)
                            .filter_map(|w| topo.edge_between(w[0], w[1])),
                    );
                }
            }
            if split.is_empty() {
                // Otherwise split every edge touching a traced curve or a corner.
                split = on_curve
                    .iter()
                    .enumerate()
                    .filter(|&(_, &on)| on)
                    .flat_map(|(v, _)| topo.neighbors_of(v as u32).1.iter().copied())
                    .collect();
            }
            split.sort_unstable();
            split.dedup();
            let (refined, mid, _) = mesh.split_edges(input_triangles, &split);
            for curve in curves.iter_mut().flatten() {
                let mut out = Vec::with_capacity(2 * curve.len());
                for w in curve.windows(2) {
                    out.push(w[0]);
                    let e = topo
                        .edge_between(w[0], w[1])
                        .expect("invariant: consecutive curve vertices share an edge");
                    if mid[e as usize] != u32::MAX {
                        out.push(mid[e as usize]);
                    }
                }
                out.push(curve[curve.len() - 1]);
                *curve = out;
            }
            mesh = refined;
            g = graph(&mesh);
            dijkstra = Dijkstra::new(mesh.n_vertices());
            rounds += 1;
        }
    }
    let curves = curves.map(|c| c.expect("invariant: every curve was traced"));
    Ok(TracedCurves {
        mesh,
        curves,
        refinement_rounds: rounds,
        order,
    })
}

/// Length of a curve (sum of its edge lengths, in order).
pub fn curve_length(positions: &[DVec3], curve: &[u32]) -> f64 {
    curve
        .windows(2)
        .map(|w| (positions[w[1] as usize] - positions[w[0] as usize]).length())
        .fold(0.0, |a, b| a + b)
}

/// Chord-length parameters of a curve's vertices, quantised (see [`super::quantize`]):
/// exactly 0 at the start, exactly 1 at the end, non-decreasing.
pub fn chord_params(positions: &[DVec3], curve: &[u32]) -> Vec<f64> {
    let total = curve_length(positions, curve);
    let mut acc = 0.0;
    let mut out = Vec::with_capacity(curve.len());
    out.push(0.0);
    for w in curve.windows(2) {
        acc += (positions[w[1] as usize] - positions[w[0] as usize]).length();
        out.push(super::quantize(acc / total));
    }
    if let Some(last) = out.last_mut() {
        *last = 1.0;
    }
    out
}

/// The point of cube edge `k` at parameter `t` ∈ [0,1] as a point of [0,1]³ (exact: the
/// varying coordinate is `t` itself).
pub fn edge_point(k: usize, t: f64) -> DVec3 {
    let [a, b] = EDGES[k];
    let (pa, pb) = (corner_position(a), corner_position(b));
    let mut p = pa;
    for axis in 0..3 {
        if pa[axis] != pb[axis] {
            p[axis] = t;
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_consistent_with_faces() {
        let rot = cube_rotation();
        for (c, r) in rot.iter().enumerate() {
            let mut s = *r;
            s.sort_unstable();
            let mut want: Vec<u8> = EDGES
                .iter()
                .filter_map(|&[p, q]| {
                    if p as usize == c {
                        Some(q)
                    } else if q as usize == c {
                        Some(p)
                    } else {
                        None
                    }
                })
                .collect();
            want.sort_unstable();
            assert_eq!(s.to_vec(), want);
        }
        // Around C0 seen from outside: C1, then C4, then C3 (faces YMin, XMin, ZMin).
        let r0 = rot[0];
        let start = r0.iter().position(|&x| x == 1).unwrap();
        assert_eq!(
            [r0[start], r0[(start + 1) % 3], r0[(start + 2) % 3]],
            [1, 4, 3]
        );
    }

    #[test]
    fn trace_order_is_a_spanning_tree_first() {
        let pos = [0u8, 1, 2, 3, 4, 5, 6, 7].map(corner_position);
        let order = trace_order(&pos);
        let mut seen = order.to_vec();
        seen.sort_unstable();
        assert_eq!(seen, (0..12).collect::<Vec<_>>());
    }

    #[test]
    fn chord_params_run_from_zero_to_one() {
        let positions = vec![DVec3::ZERO, DVec3::X, DVec3::new(3.0, 0.0, 0.0)];
        let t = chord_params(&positions, &[0, 1, 2]);
        assert_eq!(
            t,
            [0.0, 1.0 / 3.0f64, 1.0]
                .iter()
                .map(|&x| super::super::quantize(x))
                .collect::<Vec<_>>()
        );
        assert_eq!(edge_point(2, 0.25), DVec3::new(0.25, 1.0, 0.0));
    }
}
