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
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// Per cube corner, the three sector angles (degrees) between consecutive curves in the
    /// cube's rotation order ([`corner_sectors`]); they sum to 360°.
    pub corner_sectors_deg: [[f64; 3]; 8],
    /// Curve ends whose departure cone had to be widened or dropped to find a route.
    pub relaxed_cones: u32,
    /// The departure cones blocked a curve altogether, so the curves were traced without them.
    pub cones_dropped: bool,
}

/// Fan refinements per curve before its departure cone is widened.
const CONE_SPLITS: u32 = 2;

/// Radius (fraction of the distance to the nearest cube-neighbour corner) at which
/// [`TracedCurves::corner_sectors_deg`] measures the curves' directions.
pub const SECTOR_RADIUS: f64 = 0.15;

/// The sector angles at every corner: for cube corner `ci` with rotation `[r0, r1, r2]`,
/// entry `j` is the counter-clockwise angle (seen from outside, in the corner's tangent
/// plane) from the curve towards `r_j` to the curve towards `r_{j+1}`, each curve's
/// direction taken at its first vertex at distance ≥ `radius[ci]` from the corner.
pub fn corner_sectors(
    mesh: &WorkingMesh,
    curves: &[Vec<u32>; 12],
    corners: &[u32; 8],
    radius: &[f64; 8],
) -> [[f64; 3]; 8] {
    let rotation = cube_rotation();
    let traced = curves.each_ref().map(|c| Some(c.as_slice()));
    std::array::from_fn(|ci| {
        let c = corners[ci];
        let Some(frame) = corner_frame(mesh, c, radius[ci]) else {
            return [f64::NAN; 3];
        };
        let dir: Vec<Option<f64>> = rotation[ci]
            .iter()
            .map(|&to| departure_angle(mesh, &traced, &frame, ci as u8, c, to, radius[ci]))
            .collect();
        std::array::from_fn(|j| match (dir[j], dir[(j + 1) % 3]) {
            (Some(a), Some(b)) => (b - a).rem_euclid(std::f64::consts::TAU).to_degrees(),
            _ => f64::NAN,
        })
    })
}

/// The angle in `frame` at which the curve from corner `ci` (vertex `c`) towards corner `to`
/// leaves, taken at its [`departure_vertex`]; `None` while that curve is not traced.
fn departure_angle(
    mesh: &WorkingMesh,
    curves: &[Option<&[u32]>; 12],
    frame: &[DVec3; 3],
    ci: u8,
    c: u32,
    to: u8,
    r: f64,
) -> Option<f64> {
    let k = cube_edge(ci, to)?;
    let pc = mesh.positions[c as usize];
    let v = departure_vertex(mesh, curves[k]?, EDGES[k][0] == ci, pc, r)?;
    Some(frame_angle(frame, pc, mesh.positions[v as usize]))
}

/// The vertex of `curve` that gives its departure direction at the corner at `pc`: the first
/// one at distance ≥ `r` (the curve's far end if none is); `forward` when the curve starts
/// at that corner.
fn departure_vertex(
    mesh: &WorkingMesh,
    curve: &[u32],
    forward: bool,
    pc: DVec3,
    r: f64,
) -> Option<u32> {
    let far = |v: &u32| (mesh.positions[*v as usize] - pc).length() >= r;
    if forward {
        curve.iter().copied().find(far).or(curve.last().copied())
    } else {
        curve
            .iter()
            .rev()
            .copied()
            .find(far)
            .or(curve.first().copied())
    }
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

/// Balanced departure directions at the corners (see [`trace`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerCones {
    /// Half-angle of the cone, in degrees; 0 switches the cones off.
    pub degrees: f64,
    /// Radius of the cone around a corner as a fraction of the distance to its nearest
    /// cube-neighbour corner.
    pub radius: f64,
}

impl CornerCones {
    /// No cones: plain shortest paths inside the corner sectors.
    pub const OFF: CornerCones = CornerCones {
        degrees: 0.0,
        radius: 0.0,
    };
}

/// The tangent frame of corner `c`: outward unit normal (area-weighted over the triangles with
/// a vertex within `r`, the ring at least) and two tangents `t1`, `t2 = n × t1`.
fn corner_frame(mesh: &WorkingMesh, c: u32, r: f64) -> Option<[DVec3; 3]> {
    let pc = mesh.positions[c as usize];
    let mut n = DVec3::ZERO;
    for t in &mesh.triangles {
        let near = t.contains(&c)
            || t.iter()
                .any(|&v| (mesh.positions[v as usize] - pc).length() < r);
        if near {
            let [a, b, d] = t.map(|v| mesh.positions[v as usize]);
            n += (b - a).cross(d - a);
        }
    }
    let n = n.try_normalize()?;
    let t1 = n.any_orthonormal_vector();
    Some([n, t1, n.cross(t1)])
}

/// Angle (radians, counter-clockwise seen from outside) of `p − o` in the tangent frame.
fn frame_angle(frame: &[DVec3; 3], o: DVec3, p: DVec3) -> f64 {
    let d = p - o;
    d.dot(frame[2]).atan2(d.dot(frame[1]))
}

/// |a − b| on the circle, in [0, π].
fn angle_gap(a: f64, b: f64) -> f64 {
    (a - b + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// The departure direction the curve of `edge` should take at corner `ci` (vertex `c`), given
/// the curves already there: the first curve at a corner is free; the second leaves 120° from
/// the first (on the side the cube's rotation prescribes), the third bisects the remaining
/// sector. A traced curve's direction is that of its first vertex at distance ≥ `r` from the
/// corner (its far end if none is).
#[allow(clippy::too_many_arguments)]
fn cone_target(
    mesh: &WorkingMesh,
    rotation: &[[u8; 3]; 8],
    curves: &[Option<Vec<u32>>; 12],
    frame: &[DVec3; 3],
    ci: u8,
    c: u32,
    edge: usize,
    r: f64,
) -> Option<f64> {
    let [p, q] = EDGES[edge];
    let other = if p == ci { q } else { p };
    let rot = rotation[ci as usize];
    let j_new = rot.iter().position(|&x| x == other)?;
    let traced = curves.each_ref().map(|c| c.as_deref());
    let direction = |to: u8| departure_angle(mesh, &traced, frame, ci, c, to, r);
    let before = direction(rot[(j_new + 2) % 3]);
    let after = direction(rot[(j_new + 1) % 3]);
    let third = std::f64::consts::TAU / 3.0;
    match (before, after) {
        (Some(b), Some(a)) => Some(b + (a - b).rem_euclid(std::f64::consts::TAU) / 2.0),
        (Some(b), None) => Some(b + third),
        (None, Some(a)) => Some(a - third),
        (None, None) => None,
    }
}

/// Traces the 12 curves between `corners` (input-vertex indices for C0..C7) on `mesh`.
///
/// With `cones` on, a curve leaving a corner that already has curves must stay, within
/// `cones.radius` of the corner, inside a cone of half-angle `cones.degrees` around its
/// balanced departure direction ([`cone_target`]), so the three sectors at every corner are
/// close to 120° and the corner copies A'..H' of the pillow layer get well-shaped hexes.
/// When no route exists inside the cone, the corner's fan is refined (twice at most), then the
/// cone is doubled, then dropped. When the cones block a later curve altogether, or grow the
/// working mesh by more than a quarter (a very coarse input), the whole tracing is repeated
/// without them ([`TracedCurves::cones_dropped`]).
pub fn trace(
    input_triangles: &[[u32; 3]],
    mesh: WorkingMesh,
    corners: [u32; 8],
    max_rounds: u32,
    cones: CornerCones,
) -> Result<TracedCurves, MappingError> {
    let off = cones.degrees <= 0.0 || cones.radius <= 0.0;
    if off {
        return trace_with(input_triangles, mesh, corners, max_rounds, cones);
    }
    let plain = || -> Result<TracedCurves, MappingError> {
        let mut traced = trace_with(
            input_triangles,
            mesh.clone(),
            corners,
            max_rounds,
            CornerCones::OFF,
        )?;
        traced.cones_dropped = true;
        Ok(traced)
    };
    match trace_with(input_triangles, mesh.clone(), corners, max_rounds, cones) {
        Err(MappingError::CurveBlocked { .. }) => plain(),
        Err(e) => Err(e),
        Ok(coned) => {
            // On a very coarse mesh the fan refinements the cones ask for cut the corner
            // fans into slivers that distort the harmonic map far more than a wide sector
            // costs (an 80-triangle icosphere: 36 → 568 working vertices, 2,324 → 114,301
            // elements): keep the plain curves when the cones grew the working mesh by more
            // than a quarter.
            let grown = coned.mesh.n_vertices() as f64;
            let reference = mesh.n_vertices() as f64;
            if grown > MAX_CONE_GROWTH * reference + 32.0 {
                plain()
            } else {
                Ok(coned)
            }
        }
    }
}

/// Largest working-mesh growth (factor over the untraced mesh, plus 32 vertices) the corner
/// cones may cause before the plain curves are kept instead.
const MAX_CONE_GROWTH: f64 = 1.25;

fn trace_with(
    input_triangles: &[[u32; 3]],
    mut mesh: WorkingMesh,
    corners: [u32; 8],
    max_rounds: u32,
    cones: CornerCones,
) -> Result<TracedCurves, MappingError> {
    let rotation = cube_rotation();
    let corner_pos = corners.map(|v| mesh.positions[v as usize]);
    let order = trace_order(&corner_pos);
    let nearest: [f64; 8] = std::array::from_fn(|ci| {
        rotation[ci]
            .iter()
            .map(|&o| (corner_pos[ci] - corner_pos[o as usize]).length())
            .fold(f64::INFINITY, f64::min)
    });
    let radius = nearest.map(|d| d * cones.radius);
    let mut curves: [Option<Vec<u32>>; 12] = Default::default();
    let mut rounds = 0u32;
    let mut relaxed_cones = 0u32;
    let mut g = graph(&mesh);
    let mut dijkstra = Dijkstra::new(mesh.n_vertices());
    for &k in &order {
        let mut cone_splits = 0u32;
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
            // Balanced departure cones at both ends (off when the target is free).
            let cone_at = |ci: u8, c: u32| -> Option<([DVec3; 3], f64, f64)> {
                let r = radius[ci as usize];
                if cones.degrees <= 0.0 || r <= 0.0 {
                    return None;
                }
                let frame = corner_frame(&mesh, c, r)?;
                let target = cone_target(&mesh, &rotation, &curves, &frame, ci, c, k, r)?;
                Some((frame, target, r))
            };
            let (cone_a, cone_b) = (cone_at(ca, a), cone_at(cb, b));
            let base = cones.degrees.to_radians();
            let mut found = None;
            let mut split_for_cone = false;
            for (tier, half) in [base, 2.0 * base, f64::INFINITY].into_iter().enumerate() {
                if tier > 0 {
                    if cone_splits < CONE_SPLITS {
                        // Too coarse a fan to leave inside the cone: refine it first.
                        split_for_cone = true;
                        break;
                    }
                    relaxed_cones += u32::from(cone_a.is_some()) + u32::from(cone_b.is_some());
                }
                // The edge `u → w` respects the cone of corner `c` if it stays outside the
                // cone's disc, or both its ends (but `c` itself) lie in the cone's directions:
                // so the first vertex at distance ≥ r, which gives the curve's measured
                // direction, is in the cone too.
                let inside =
                    |cone: &Option<([DVec3; 3], f64, f64)>, c: u32, u: u32, w: u32| match cone {
                        Some((frame, target, r)) if half.is_finite() => {
                            let pc = mesh.positions[c as usize];
                            let near = |x: u32| (mesh.positions[x as usize] - pc).length() < *r;
                            let aligned = |x: u32| {
                                x == c
                                    || angle_gap(
                                        frame_angle(frame, pc, mesh.positions[x as usize]),
                                        *target,
                                    )
                                    .abs()
                                        <= half
                            };
                            !(near(u) || near(w)) || (aligned(u) && aligned(w))
                        }
                        _ => true,
                    };
                found = dijkstra.shortest_path(csr, a, b, |u, w| {
                    if u == a && !allowed_a.contains(&w) {
                        return false;
                    }
                    if w == b && !allowed_b.contains(&u) {
                        return false;
                    }
                    (w == b || !on_curve[w as usize])
                        && inside(&cone_a, a, u, w)
                        && inside(&cone_b, b, u, w)
                });
                if found.is_some() || (cone_a.is_none() && cone_b.is_none()) {
                    break;
                }
            }
            if let Some((path, _)) = found {
                curves[k] = Some(path);
                break;
            }
            if !split_for_cone && rounds >= max_rounds {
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
            // A corner sector without a free ring vertex (or, for a cone, without one in the
            // cone's direction): bisect the wedge triangles' outer edges only, which gives
            // the corner new free neighbours inside the sector.
            for (allowed, wedge, other, cone) in [
                (&allowed_a, &wedge_a, b, cone_a.is_some()),
                (&allowed_b, &wedge_b, a, cone_b.is_some()),
            ] {
                if (split_for_cone && cone) || (!split_for_cone && blocked(allowed, other)) {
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
            if split_for_cone {
                cone_splits += 1;
            }
            rounds += 1;
        }
    }
    let curves = curves.map(|c| c.expect("invariant: every curve was traced"));
    let measure = nearest.map(|d| d * SECTOR_RADIUS);
    let corner_sectors_deg = corner_sectors(&mesh, &curves, &corners, &measure);
    Ok(TracedCurves {
        mesh,
        curves,
        refinement_rounds: rounds,
        order,
        corner_sectors_deg,
        relaxed_cones,
        cones_dropped: false,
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
