//! Key → entity lookups of the T-mesh (owned and rebuilt by `subdivide_octree`).

use hecs::Entity;
use serde::Serialize;

use crate::access::{Fingerprint, Fingerprinter};
use crate::components::{EdgeCell, FaceCell, NodeKind, OctreeCell};
use crate::octree::key::morton3;
use crate::octree::topology::NodeLookup;
use crate::octree::CellKey;

/// The T-mesh's lookups beside the world: every node, element, face and edge in stable
/// order (the spawn order) with its entity. Written by `subdivide_octree` under
/// [`crate::Data::TMESH`].
#[derive(Debug, Clone, Default)]
pub struct OctreeIndex {
    /// Integer node keys, by Morton code.
    pub node_keys: Vec<[u32; 3]>,
    /// Node entities, parallel to `node_keys`.
    pub node_entities: Vec<Entity>,
    lookup: NodeLookup,
    /// Leaves, by [`CellKey::sort_key`].
    pub leaves: Vec<CellKey>,
    /// Element entities, parallel to `leaves`.
    pub element_entities: Vec<Entity>,
    /// Faces, by (Morton code of the origin, axis, level).
    pub face_cells: Vec<FaceCell>,
    /// Face entities, parallel to `face_cells`.
    pub face_entities: Vec<Entity>,
    /// Edges, by (Morton code of the origin, axis, length).
    pub edge_cells: Vec<EdgeCell>,
    /// Edge entities, parallel to `edge_cells`.
    pub edge_entities: Vec<Entity>,
    /// How the refinement ended.
    pub refinement: RefinementSummary,
}

/// How `subdivide_octree` ended.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct RefinementSummary {
    /// Refinement passes run (marking, splitting and balancing once each).
    pub passes: u32,
    /// Boundary faces still above ε because their element reached `refine.max_level`.
    pub capped_faces: u64,
    /// Finest level of any element.
    pub max_level_reached: u8,
    /// The bounding-box diagonal of the map's samples (the unit of ε).
    pub diagonal: f64,
}

impl OctreeIndex {
    /// An index over spawned entities (all lists in the orders documented on the fields).
    #[allow(clippy::too_many_arguments)] // One list per entity kind, each with its keys.
    pub fn new(
        node_keys: Vec<[u32; 3]>,
        node_entities: Vec<Entity>,
        leaves: Vec<CellKey>,
        element_entities: Vec<Entity>,
        face_cells: Vec<FaceCell>,
        face_entities: Vec<Entity>,
        edge_cells: Vec<EdgeCell>,
        edge_entities: Vec<Entity>,
        refinement: RefinementSummary,
    ) -> OctreeIndex {
        let lookup = NodeLookup::new(&node_keys);
        OctreeIndex {
            node_keys,
            node_entities,
            lookup,
            leaves,
            element_entities,
            face_cells,
            face_entities,
            edge_cells,
            edge_entities,
            refinement,
        }
    }

    /// Position of node `key` in `node_keys`.
    pub fn node_index(&self, key: [u32; 3]) -> Option<usize> {
        self.lookup.index(key).map(|i| i as usize)
    }

    /// The node at integer parametric position `key`.
    pub fn node(&self, key: [u32; 3]) -> Option<Entity> {
        self.node_index(key).map(|i| self.node_entities[i])
    }

    /// The binary-search lookup over `node_keys`.
    pub fn node_lookup(&self) -> &NodeLookup {
        &self.lookup
    }

    /// The element of leaf `key`.
    pub fn element(&self, key: CellKey) -> Option<Entity> {
        self.leaves
            .binary_search_by_key(&key.sort_key(), |l| l.sort_key())
            .ok()
            .map(|i| self.element_entities[i])
    }

    /// The element of an [`OctreeCell`].
    pub fn element_of_cell(&self, cell: OctreeCell) -> Option<Entity> {
        self.element(CellKey::of_cell(cell))
    }

    /// The leaf containing cell `key` (the cell itself or an ancestor), with its element.
    pub fn covering_element(&self, key: CellKey) -> Option<(CellKey, Entity)> {
        (0..=key.level)
            .rev()
            .map(|l| key.ancestor(l))
            .find_map(|k| self.element(k).map(|e| (k, e)))
    }

    /// The face with this geometry.
    pub fn face(&self, cell: FaceCell) -> Option<Entity> {
        self.face_cells
            .binary_search_by_key(&(morton3(cell.origin), cell.axis, cell.level), |c| {
                (morton3(c.origin), c.axis, c.level)
            })
            .ok()
            .map(|i| self.face_entities[i])
    }

    /// The edge with this geometry.
    pub fn edge(&self, cell: EdgeCell) -> Option<Entity> {
        self.edge_cells
            .binary_search_by_key(&(morton3(cell.origin), cell.axis, cell.length), |c| {
                (morton3(c.origin), c.axis, c.length)
            })
            .ok()
            .map(|i| self.edge_entities[i])
    }

    /// Number of elements per level (index = level).
    pub fn elements_by_level(&self) -> Vec<u64> {
        let max = self.leaves.iter().map(|k| k.level).max().unwrap_or(0);
        let mut out = vec![0u64; usize::from(max) + 1];
        for k in &self.leaves {
            out[usize::from(k.level)] += 1;
        }
        out
    }
}

impl Fingerprint for OctreeIndex {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.node_keys.fingerprint(h);
        self.node_entities.fingerprint(h);
        h.u64(self.leaves.len() as u64);
        for k in &self.leaves {
            h.u64(u64::from(k.level));
            k.ijk.fingerprint(h);
        }
        self.element_entities.fingerprint(h);
        self.face_cells.fingerprint(h);
        self.face_entities.fingerprint(h);
        self.edge_cells.fingerprint(h);
        self.edge_entities.fingerprint(h);
        h.u64(u64::from(self.refinement.passes));
        h.u64(self.refinement.capped_faces);
        h.u64(u64::from(self.refinement.max_level_reached));
        self.refinement.diagonal.fingerprint(h);
    }
}

/// Node counts per kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct NodesByKind {
    /// [`NodeKind::Regular`].
    pub regular: u64,
    /// [`NodeKind::EdgeTJunction`].
    pub edge_t_junction: u64,
    /// [`NodeKind::FaceTJunction`].
    pub face_t_junction: u64,
    /// [`NodeKind::PartialExtraordinary`].
    pub partial_extraordinary: u64,
    /// [`NodeKind::Extraordinary`].
    pub extraordinary: u64,
}

impl NodesByKind {
    /// Adds one node.
    pub fn add(&mut self, kind: NodeKind) {
        match kind {
            NodeKind::Regular => self.regular += 1,
            NodeKind::EdgeTJunction => self.edge_t_junction += 1,
            NodeKind::FaceTJunction => self.face_t_junction += 1,
            NodeKind::PartialExtraordinary => self.partial_extraordinary += 1,
            NodeKind::Extraordinary => self.extraordinary += 1,
        }
    }

    /// Total.
    pub fn total(&self) -> u64 {
        self.regular
            + self.edge_t_junction
            + self.face_t_junction
            + self.partial_extraordinary
            + self.extraordinary
    }
}

/// The report of the octree stages (written by `measure_error` under
/// [`crate::Data::APPROX_ERROR`]): sizes, node kinds, levels and the surface error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OctreeReport {
    /// Nodes.
    pub nodes: u64,
    /// Nodes per kind.
    pub nodes_by_kind: NodesByKind,
    /// Nodes on ∂\[0,1\]³.
    pub boundary_nodes: u64,
    /// Elements.
    pub elements: u64,
    /// Elements per level (index = level).
    pub elements_by_level: Vec<u64>,
    /// Faces.
    pub faces: u64,
    /// Faces on ∂\[0,1\]³.
    pub boundary_faces: u64,
    /// Edges.
    pub edges: u64,
    /// ε, relative to the bounding-box diagonal.
    pub eps: f64,
    /// The bounding-box diagonal (model units).
    pub diagonal: f64,
    /// Largest boundary-face error, relative to the diagonal.
    pub max_error: f64,
    /// Mean boundary-face error, relative to the diagonal.
    pub mean_error: f64,
    /// Boundary faces whose error exceeds ε (0 unless the level cap stopped refinement).
    pub faces_above_eps: u64,
    /// How refinement ended.
    pub refinement: RefinementSummary,
}

impl Fingerprint for OctreeReport {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        let k = &self.nodes_by_kind;
        for v in [
            self.nodes,
            k.regular,
            k.edge_t_junction,
            k.face_t_junction,
            k.partial_extraordinary,
            k.extraordinary,
            self.boundary_nodes,
            self.elements,
            self.faces,
            self.boundary_faces,
            self.edges,
            self.faces_above_eps,
        ] {
            h.u64(v);
        }
        self.elements_by_level.fingerprint(h);
        for v in [self.eps, self.diagonal, self.max_error, self.mean_error] {
            v.fingerprint(h);
        }
    }
}
