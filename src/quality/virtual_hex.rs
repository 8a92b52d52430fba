//! Virtual hexes (paper Fig. 10) and the node-level view the smoother and optimiser use.
//!
//! # Splitting rule
//! An element with hanging nodes (an edge T-junction at an edge midpoint, a face T-junction
//! at a face centre) is split into virtual hexes:
//!
//! * the set `S` of split axes is the union of the axis of every edge carrying a hanging node
//!   and the two tangent axes of every face carrying one; the element becomes `2^|S|`
//!   virtual hexes on the lattice `{0, ½, 1}` (split axes) × `{0, 1}` (other axes) of its
//!   parameter cube. One edge T-junction gives 2 hexes and one face T-junction 4 (Fig. 10);
//!   several give up to 8.
//! * a lattice point is the real node there if one exists (corner, hanging edge midpoint,
//!   hanging face centre); otherwise a missing edge midpoint is the mean of the edge's two
//!   ends, a missing face centre the mean of the face's four (resolved) edge midpoints, and
//!   the body centre the mean of the six (resolved) face centres. Every virtual corner is
//!   therefore a fixed sparse linear combination `Σ w_i P_i` (weights dyadic, summing to 1)
//!   of real nodes, and the optimiser moves real nodes only.
//!
//! # Why the node LP stays exact
//! Let corner `v` of a virtual hex have right-handed neighbours `n1, n2, n3`. Column `i` of
//! the corner matrix is `e_i = P(n_i) − P(v)`; as a function of one real node `x` (all
//! others fixed) it is `e_i(x) = E_i + β_i (x − x0)` with the scalar
//! `β_i = w_{n_i}(x) − w_v(x)` (difference of the weights of `x` in the two combinations).
//! The determinant is multilinear in its columns, so
//! `det[e1, e2, e3] = det E + Σ_i β_i det(E with column i replaced by u) + (terms with u in two
//! or three columns)`, `u = x − x0`; every term with `u` in two columns is
//! `β_i β_j det[…, u, …, u, …] = 0` (two equal columns), and likewise the `u,u,u` term.
//! Hence the corner determinant is *affine* in `x`:
//! `J(x) = det E + u · (β1 E2×E3 + β2 E3×E1 + β3 E1×E2)`, for real and virtual hexes alike
//! ([`corner_affine`]); the LP of [`crate::math::lp`] on these constraints is exact.

use std::ops::Range;

use glam::DVec3;

use super::{HexMesh, QualityError, QualityReport};
use crate::math::hex::{CORNERS, CORNER_NEIGHBOURS, EDGES, EDGE_AXIS, FACES, FACE_AXIS};
use crate::math::jacobian::{det3, scaled_from_edges};
use crate::par;

/// Hanging nodes of one element: the T-junction node at the midpoint of each of its 12 edges
/// ([`EDGES`] order) and at the centre of each of its 6 faces ([`FACES`] order), if any.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ElementHanging {
    /// Edge T-junctions, indexed like [`EDGES`].
    pub edges: [Option<u32>; 12],
    /// Face T-junctions, indexed like [`FACES`].
    pub faces: [Option<u32>; 6],
}

impl ElementHanging {
    /// No hanging node at all.
    pub fn is_empty(&self) -> bool {
        self.edges
            .iter()
            .chain(self.faces.iter())
            .all(Option::is_none)
    }

    /// The split axes `S` of the module docs.
    pub fn split_axes(&self) -> [bool; 3] {
        let mut s = [false; 3];
        for (e, h) in self.edges.iter().enumerate() {
            if h.is_some() {
                s[EDGE_AXIS[e]] = true;
            }
        }
        for (f, h) in self.faces.iter().enumerate() {
            if h.is_some() {
                for (a, slot) in s.iter_mut().enumerate() {
                    if a != FACE_AXIS[f] {
                        *slot = true;
                    }
                }
            }
        }
        s
    }

    /// Every hanging node, edges first.
    pub fn nodes(&self) -> impl Iterator<Item = u32> + '_ {
        self.edges
            .iter()
            .chain(self.faces.iter())
            .flatten()
            .copied()
    }
}

/// A sparse linear combination of real nodes: `(node, weight)` sorted by node.
pub type Combination = Vec<(u32, f64)>;

/// Lattice point in half units, `q ∈ {0,1,2}³`.
type Q = [u8; 3];

fn q_index(q: Q) -> usize {
    usize::from(q[0]) + 3 * usize::from(q[1]) + 9 * usize::from(q[2])
}

fn corner_q(c: u8) -> Q {
    CORNERS[c as usize].map(|v| 2 * v)
}

fn add_scaled(out: &mut Vec<(u32, f64)>, src: &[(u32, f64)], w: f64) {
    for &(n, v) in src {
        match out.iter_mut().find(|(m, _)| *m == n) {
            Some(slot) => slot.1 += w * v,
            None => out.push((n, w * v)),
        }
    }
}

fn resolve(q: Q, real: &[Option<u32>; 27], memo: &mut [Option<Combination>; 27]) -> Combination {
    if let Some(c) = &memo[q_index(q)] {
        return c.clone();
    }
    let out = if let Some(n) = real[q_index(q)] {
        vec![(n, 1.0)]
    } else {
        // Mean of the neighbours obtained by moving one half-coordinate to 0 and to 2.
        let halves: Vec<usize> = (0..3).filter(|&a| q[a] == 1).collect();
        assert!(
            !halves.is_empty(),
            "invariant: every corner lattice point is a real node"
        );
        let w = 1.0 / (2 * halves.len()) as f64;
        let mut acc = Vec::new();
        for &a in &halves {
            for v in [0u8, 2] {
                let mut p = q;
                p[a] = v;
                let sub = resolve(p, real, memo);
                add_scaled(&mut acc, &sub, w);
            }
        }
        acc.retain(|&(_, v)| v != 0.0);
        acc.sort_by_key(|&(n, _)| n);
        acc
    };
    memo[q_index(q)] = Some(out.clone());
    out
}

/// Splits one element into its virtual hexes (module docs): `2^|S|` hexes, each with its 8
/// corners (VTK order) as combinations of real nodes; ordered by lattice cell, x fastest.
/// An element without hanging nodes gives itself.
pub fn split_element(corners: &[u32; 8], hanging: &ElementHanging) -> Vec<[Combination; 8]> {
    let mut real: [Option<u32>; 27] = [None; 27];
    for c in 0..8u8 {
        real[q_index(corner_q(c))] = Some(corners[c as usize]);
    }
    for (e, h) in hanging.edges.iter().enumerate() {
        if let Some(n) = *h {
            let [a, b] = EDGES[e];
            let (qa, qb) = (corner_q(a), corner_q(b));
            real[q_index(std::array::from_fn(|i| (qa[i] + qb[i]) / 2))] = Some(n);
        }
    }
    for (f, h) in hanging.faces.iter().enumerate() {
        if let Some(n) = *h {
            let qs = FACES[f].map(corner_q);
            real[q_index(std::array::from_fn(|i| {
                (qs[0][i] + qs[1][i] + qs[2][i] + qs[3][i]) / 4
            }))] = Some(n);
        }
    }
    let split = hanging.split_axes();
    let intervals = |a: usize| -> Vec<(u8, u8)> {
        if split[a] {
            vec![(0, 1), (1, 2)]
        } else {
            vec![(0, 2)]
        }
    };
    let mut memo: [Option<Combination>; 27] = std::array::from_fn(|_| None);
    let mut out = Vec::new();
    for &(z0, z1) in &intervals(2) {
        for &(y0, y1) in &intervals(1) {
            for &(x0, x1) in &intervals(0) {
                let lo = [x0, y0, z0];
                let hi = [x1, y1, z1];
                out.push(std::array::from_fn(|c| {
                    let q: Q =
                        std::array::from_fn(|a| if CORNERS[c][a] == 0 { lo[a] } else { hi[a] });
                    resolve(q, &real, &mut memo)
                }));
            }
        }
    }
    out
}

/// The gradient and value of the corner determinant as an affine function of one node's
/// displacement `u` (module docs): `J(x0 + u) = g · u + h`, from the current corner edges
/// `e = [E1, E2, E3]` and the weight differences `beta`.
pub fn corner_affine(e: [DVec3; 3], beta: [f64; 3]) -> (DVec3, f64) {
    let [e1, e2, e3] = e;
    let g = beta[0] * e2.cross(e3) + beta[1] * e3.cross(e1) + beta[2] * e1.cross(e2);
    (g, det3(e1, e2, e3))
}

/// All virtual hexes of a mesh, in element order, with corners as combinations (CSR).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VirtualHexes {
    element_offsets: Vec<u32>,
    element_of: Vec<u32>,
    corner_offsets: Vec<u32>,
    terms: Vec<(u32, f64)>,
}

impl VirtualHexes {
    /// Splits every element (see [`split_element`]).
    pub fn build(
        n_nodes: usize,
        hexes: &[[u32; 8]],
        hanging: &[ElementHanging],
    ) -> Result<VirtualHexes, QualityError> {
        if !hanging.is_empty() && hanging.len() != hexes.len() {
            return Err(QualityError::HangingLength {
                hanging: hanging.len(),
                elements: hexes.len(),
            });
        }
        let mut vh = VirtualHexes {
            element_offsets: vec![0],
            corner_offsets: vec![0],
            ..VirtualHexes::default()
        };
        let empty = ElementHanging::default();
        for (e, corners) in hexes.iter().enumerate() {
            let h = hanging.get(e).unwrap_or(&empty);
            for node in corners.iter().copied().chain(h.nodes()) {
                if node as usize >= n_nodes {
                    return Err(QualityError::NodeOutOfRange {
                        element: e,
                        node,
                        n_nodes,
                    });
                }
            }
            if h.is_empty() {
                vh.element_of.push(e as u32);
                for &n in corners {
                    vh.terms.push((n, 1.0));
                    vh.corner_offsets.push(vh.terms.len() as u32);
                }
            } else {
                for sub in split_element(corners, h) {
                    vh.element_of.push(e as u32);
                    for comb in sub {
                        vh.terms.extend(comb);
                        vh.corner_offsets.push(vh.terms.len() as u32);
                    }
                }
            }
            vh.element_offsets.push(vh.element_of.len() as u32);
        }
        Ok(vh)
    }

    /// Number of virtual hexes.
    pub fn len(&self) -> usize {
        self.element_of.len()
    }

    /// No virtual hex.
    pub fn is_empty(&self) -> bool {
        self.element_of.is_empty()
    }

    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.element_offsets.len() - 1
    }

    /// The virtual hexes of element `e`.
    pub fn of_element(&self, e: usize) -> Range<usize> {
        self.element_offsets[e] as usize..self.element_offsets[e + 1] as usize
    }

    /// The element virtual hex `v` belongs to.
    pub fn element(&self, v: usize) -> usize {
        self.element_of[v] as usize
    }

    /// Corner `c` of virtual hex `v` as a combination of real nodes.
    pub fn corner(&self, v: usize, c: usize) -> &[(u32, f64)] {
        let i = 8 * v + c;
        &self.terms[self.corner_offsets[i] as usize..self.corner_offsets[i + 1] as usize]
    }

    /// Every real node referenced by virtual hex `v` (with repetitions).
    pub fn nodes(&self, v: usize) -> impl Iterator<Item = u32> + '_ {
        self.terms[self.corner_offsets[8 * v] as usize..self.corner_offsets[8 * v + 8] as usize]
            .iter()
            .map(|&(n, _)| n)
    }

    /// Corner positions of virtual hex `v`.
    pub fn positions(&self, v: usize, pos: &[DVec3]) -> [DVec3; 8] {
        std::array::from_fn(|c| {
            self.corner(v, c)
                .iter()
                .fold(DVec3::ZERO, |s, &(n, w)| s + w * pos[n as usize])
        })
    }

    /// Corner positions of virtual hex `v` with node `node` moved to `x`.
    pub fn positions_with(&self, v: usize, pos: &[DVec3], node: u32, x: DVec3) -> [DVec3; 8] {
        std::array::from_fn(|c| {
            self.corner(v, c).iter().fold(DVec3::ZERO, |s, &(n, w)| {
                s + w * if n == node { x } else { pos[n as usize] }
            })
        })
    }

    /// Weights of `node` in the 8 corners of virtual hex `v`.
    pub fn weights(&self, v: usize, node: u32) -> [f64; 8] {
        std::array::from_fn(|c| {
            self.corner(v, c)
                .iter()
                .find(|&&(n, _)| n == node)
                .map_or(0.0, |&(_, w)| w)
        })
    }

    /// Worst corner scaled Jacobian of virtual hex `v`.
    pub fn min_scaled_jacobian(&self, v: usize, pos: &[DVec3]) -> f64 {
        crate::math::jacobian::min_scaled_jacobian(&self.positions(v, pos))
    }

    /// Quality of element `e`: the worst corner scaled Jacobian over its virtual hexes.
    pub fn element_quality(&self, e: usize, pos: &[DVec3]) -> f64 {
        self.of_element(e)
            .map(|v| self.min_scaled_jacobian(v, pos))
            .fold(f64::INFINITY, f64::min)
    }

    /// [`VirtualHexes::element_quality`] of every element (parallel).
    pub fn element_qualities(&self, pos: &[DVec3]) -> Vec<f64> {
        par::map_range(self.n_elements(), |e| self.element_quality(e, pos))
    }

    /// Table 1 statistics of the mesh at `pos`.
    pub fn report(&self, pos: &[DVec3]) -> QualityReport {
        QualityReport::from_qualities(&self.element_qualities(pos))
    }
}

/// Everything the smoother and optimiser need about the (fixed) topology: virtual hexes,
/// node → virtual hexes, node → elements, and a deterministic colouring. Build once per
/// stage; it does not depend on positions.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct QualityTopology {
    /// Number of nodes.
    pub n_nodes: usize,
    /// The elements (VTK order).
    pub hexes: Vec<[u32; 8]>,
    /// Their virtual hexes.
    pub vhex: VirtualHexes,
    node_vhex_offsets: Vec<u32>,
    node_vhex: Vec<u32>,
    node_elem_offsets: Vec<u32>,
    node_elem: Vec<u32>,
    /// Colour classes: nodes sharing a virtual hex have different colours; each class is
    /// sorted by node index. Greedy by node index (deterministic).
    pub colours: Vec<Vec<u32>>,
}

fn csr(n: usize, pairs: &mut [(u32, u32)]) -> (Vec<u32>, Vec<u32>) {
    pairs.sort_unstable();
    let mut offsets = vec![0u32; n + 1];
    let mut list = Vec::with_capacity(pairs.len());
    let mut last = None;
    for &(a, b) in pairs.iter() {
        if last == Some((a, b)) {
            continue;
        }
        last = Some((a, b));
        offsets[a as usize + 1] += 1;
        list.push(b);
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    (offsets, list)
}

impl QualityTopology {
    /// Builds the topology of `n_nodes` nodes, `hexes` and their hanging nodes.
    pub fn build(
        n_nodes: usize,
        hexes: &[[u32; 8]],
        hanging: &[ElementHanging],
    ) -> Result<QualityTopology, QualityError> {
        let vhex = VirtualHexes::build(n_nodes, hexes, hanging)?;
        let mut pairs: Vec<(u32, u32)> = (0..vhex.len())
            .flat_map(|v| vhex.nodes(v).map(move |n| (n, v as u32)))
            .collect();
        let (node_vhex_offsets, node_vhex) = csr(n_nodes, &mut pairs);
        let mut pairs: Vec<(u32, u32)> = hexes
            .iter()
            .enumerate()
            .flat_map(|(e, h)| h.iter().map(move |&n| (n, e as u32)))
            .collect();
        let (node_elem_offsets, node_elem) = csr(n_nodes, &mut pairs);
        let mut topo = QualityTopology {
            n_nodes,
            hexes: hexes.to_vec(),
            vhex,
            node_vhex_offsets,
            node_vhex,
            node_elem_offsets,
            node_elem,
            colours: Vec::new(),
        };
        topo.colours = topo.colour();
        Ok(topo)
    }

    /// [`QualityTopology::build`] from a mesh.
    pub fn from_mesh(mesh: &HexMesh) -> Result<QualityTopology, QualityError> {
        QualityTopology::build(mesh.positions.len(), &mesh.hexes, &mesh.hanging)
    }

    /// Virtual hexes that reference `node`, ascending.
    pub fn node_vhexes(&self, node: u32) -> &[u32] {
        let n = node as usize;
        &self.node_vhex[self.node_vhex_offsets[n] as usize..self.node_vhex_offsets[n + 1] as usize]
    }

    /// Elements that have `node` as a corner, ascending.
    pub fn node_elements(&self, node: u32) -> &[u32] {
        let n = node as usize;
        &self.node_elem[self.node_elem_offsets[n] as usize..self.node_elem_offsets[n + 1] as usize]
    }

    fn colour(&self) -> Vec<Vec<u32>> {
        let mut colour = vec![u32::MAX; self.n_nodes];
        let mut stamp: Vec<u32> = Vec::new();
        let mut classes: Vec<Vec<u32>> = Vec::new();
        for node in 0..self.n_nodes as u32 {
            if self.node_vhexes(node).is_empty() {
                continue;
            }
            for &v in self.node_vhexes(node) {
                for other in self.vhex.nodes(v as usize) {
                    let c = colour[other as usize];
                    if c != u32::MAX {
                        stamp[c as usize] = node + 1;
                    }
                }
            }
            let c = (0..stamp.len())
                .find(|&c| stamp[c] != node + 1)
                .unwrap_or(stamp.len());
            if c == stamp.len() {
                stamp.push(0);
                classes.push(Vec::new());
            }
            colour[node as usize] = c as u32;
            classes[c].push(node);
        }
        classes
    }

    /// Checks that `pos` has one entry per node.
    pub fn check_positions(&self, pos: &[DVec3]) -> Result<(), QualityError> {
        if pos.len() == self.n_nodes {
            Ok(())
        } else {
            Err(QualityError::PositionsLength {
                positions: pos.len(),
                nodes: self.n_nodes,
            })
        }
    }

    /// Worst corner scaled Jacobian over the corners of the virtual hexes around `node` that
    /// depend on it (β ≠ 0), with `node` at `x`; `+∞` when no corner depends on it.
    pub fn local_worst(&self, pos: &[DVec3], node: u32, x: DVec3) -> f64 {
        let mut worst = f64::INFINITY;
        for &v in self.node_vhexes(node) {
            let v = v as usize;
            let p = self.vhex.positions_with(v, pos, node, x);
            let w = self.vhex.weights(v, node);
            for c in 0..8 {
                let nb = CORNER_NEIGHBOURS[c];
                if nb.iter().all(|&n| w[n as usize] == w[c]) {
                    continue;
                }
                let [a, b, d] = nb.map(|n| p[n as usize] - p[c]);
                worst = worst.min(scaled_from_edges(a, b, d));
            }
        }
        worst
    }

    /// Visits every corner of the virtual hexes around `node` that depends on it, with `node`
    /// at `x`: the three edge vectors and `β` (module docs).
    pub fn for_each_dependent_corner(
        &self,
        pos: &[DVec3],
        node: u32,
        x: DVec3,
        mut f: impl FnMut([DVec3; 3], [f64; 3]),
    ) {
        for &v in self.node_vhexes(node) {
            let v = v as usize;
            let p = self.vhex.positions_with(v, pos, node, x);
            let w = self.vhex.weights(v, node);
            for c in 0..8 {
                let nb = CORNER_NEIGHBOURS[c];
                let beta = nb.map(|n| w[n as usize] - w[c]);
                if beta.iter().all(|&b| b == 0.0) {
                    continue;
                }
                f(nb.map(|n| p[n as usize] - p[c]), beta);
            }
        }
    }

    /// Worst corner scaled Jacobian of every virtual hex (parallel).
    pub fn vhex_minima(&self, pos: &[DVec3]) -> Vec<f64> {
        par::map_range(self.vhex.len(), |v| self.vhex.min_scaled_jacobian(v, pos))
    }

    /// Worst element quality at `pos` (min over [`VirtualHexes::element_qualities`]).
    pub fn worst(&self, pos: &[DVec3]) -> f64 {
        self.vhex
            .element_qualities(pos)
            .into_iter()
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::cube::corner_position;
    use crate::math::jacobian::{corner_jacobian, scaled_jacobians};

    fn eval(comb: &[(u32, f64)], pos: &[DVec3]) -> DVec3 {
        comb.iter()
            .fold(DVec3::ZERO, |s, &(n, w)| s + w * pos[n as usize])
    }

    #[test]
    fn plain_element_is_itself() {
        let subs = split_element(&[0, 1, 2, 3, 4, 5, 6, 7], &ElementHanging::default());
        assert_eq!(subs.len(), 1);
        for (c, comb) in subs[0].iter().enumerate() {
            assert_eq!(comb, &vec![(c as u32, 1.0)]);
        }
    }

    #[test]
    fn edge_t_junction_gives_two_hexes() {
        let mut pos: Vec<DVec3> = (0..8).map(|c| corner_position(c as u8)).collect();
        pos.push(DVec3::new(0.5, 0.0, 0.0));
        let mut h = ElementHanging::default();
        h.edges[0] = Some(8);
        let subs = split_element(&[0, 1, 2, 3, 4, 5, 6, 7], &h);
        assert_eq!(subs.len(), 2);
        // The real node is used, the other three x-midpoints are edge means.
        assert_eq!(subs[0][1], vec![(8, 1.0)]);
        assert_eq!(subs[0][2], vec![(2, 0.5), (3, 0.5)]);
        for sub in &subs {
            let p: [DVec3; 8] = std::array::from_fn(|c| eval(&sub[c], &pos));
            assert_eq!(scaled_jacobians(&p), [1.0; 8]);
            assert_eq!(corner_jacobian(&p, 0), 0.5);
        }
    }

    #[test]
    fn face_t_junction_gives_four_hexes() {
        let mut pos: Vec<DVec3> = (0..8).map(|c| corner_position(c as u8)).collect();
        pos.push(DVec3::new(0.5, 0.5, 1.0));
        let mut h = ElementHanging::default();
        h.faces[5] = Some(8);
        assert_eq!(h.split_axes(), [true, true, false]);
        let subs = split_element(&[0, 1, 2, 3, 4, 5, 6, 7], &h);
        assert_eq!(subs.len(), 4);
        let mut volume = 0.0;
        for sub in &subs {
            let p: [DVec3; 8] = std::array::from_fn(|c| eval(&sub[c], &pos));
            assert_eq!(scaled_jacobians(&p), [1.0; 8]);
            volume += corner_jacobian(&p, 0);
        }
        assert_eq!(volume, 1.0);
        // The bottom face centre is virtual: the mean of the 4 bottom corners.
        assert_eq!(subs[0][2], vec![(0, 0.25), (1, 0.25), (2, 0.25), (3, 0.25)]);
        assert_eq!(subs[0][6], vec![(8, 1.0)]);
    }

    #[test]
    fn several_hanging_nodes_split_every_axis() {
        let mut h = ElementHanging::default();
        h.edges[0] = Some(8); // x
        h.edges[1] = Some(9); // y
        h.edges[8] = Some(10); // z
        let subs = split_element(&[0, 1, 2, 3, 4, 5, 6, 7], &h);
        assert_eq!(subs.len(), 8);
        // Body centre: mean of the 8 corners and the hanging nodes through the face means.
        let centre = &subs[0][6];
        let total: f64 = centre.iter().map(|&(_, w)| w).sum();
        assert_eq!(total, 1.0);
    }

    #[test]
    fn corner_determinant_is_affine_in_each_node() {
        // A distorted element with an edge and a face T-junction, all nodes perturbed.
        let mut pos: Vec<DVec3> = (0..8).map(|c| corner_position(c as u8)).collect();
        pos.push(DVec3::new(0.5, 0.0, 0.0));
        pos.push(DVec3::new(0.5, 0.5, 1.0));
        for (i, p) in pos.iter_mut().enumerate() {
            let f = i as f64;
            *p += 0.07 * DVec3::new((1.3 * f).sin(), (2.1 * f).cos(), (0.7 * f + 1.0).sin());
        }
        let mut h = ElementHanging::default();
        h.edges[0] = Some(8);
        h.faces[5] = Some(9);
        let topo = QualityTopology::build(10, &[[0, 1, 2, 3, 4, 5, 6, 7]], &[h]).expect("valid");
        assert_eq!(topo.vhex.len(), 4);
        for node in 0..10u32 {
            let x0 = pos[node as usize];
            let mut checked = 0;
            for &v in topo.node_vhexes(node) {
                let v = v as usize;
                let w = topo.vhex.weights(v, node);
                let p0 = topo.vhex.positions(v, &pos);
                for c in 0..8 {
                    let nb = CORNER_NEIGHBOURS[c];
                    let beta = nb.map(|n| w[n as usize] - w[c]);
                    let e = nb.map(|n| p0[n as usize] - p0[c]);
                    let (g, h0) = corner_affine(e, beta);
                    for u in [
                        DVec3::new(0.3, -0.2, 0.1),
                        DVec3::new(-0.4, 0.5, 0.2),
                        DVec3::new(0.0, 0.0, -0.6),
                    ] {
                        let p = topo.vhex.positions_with(v, &pos, node, x0 + u);
                        let exact = corner_jacobian(&p, c);
                        assert!(
                            (exact - (g.dot(u) + h0)).abs() < 1e-13,
                            "node {node} v {v} c {c}"
                        );
                    }
                    checked += 1;
                }
            }
            assert!(checked > 0);
        }
    }

    #[test]
    fn colouring_separates_neighbours() {
        let mesh = HexMesh::grid(3, 1.0);
        let topo = QualityTopology::from_mesh(&mesh).expect("valid");
        assert_eq!(topo.colours.len(), 8);
        let mut colour = vec![usize::MAX; topo.n_nodes];
        for (c, class) in topo.colours.iter().enumerate() {
            for &n in class {
                colour[n as usize] = c;
            }
        }
        for v in 0..topo.vhex.len() {
            let nodes: Vec<u32> = topo.vhex.nodes(v).collect();
            for (i, &a) in nodes.iter().enumerate() {
                for &b in &nodes[i + 1..] {
                    assert_ne!(colour[a as usize], colour[b as usize]);
                }
            }
        }
    }
}
