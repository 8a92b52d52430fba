//! Statistics of the input surface (written by `screen_mesh`).

use glam::DVec3;

use crate::access::{Fingerprint, Fingerprinter};

/// Area, volume and triangle quality of the input surface, and the self-intersection screen.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfaceStats {
    /// Vertices.
    pub vertices: usize,
    /// Undirected edges.
    pub edges: usize,
    /// Triangles.
    pub triangles: usize,
    /// Bounding box (min, max).
    pub bbox: [DVec3; 2],
    /// Bounding-box diagonal.
    pub diagonal: f64,
    /// Total area.
    pub area: f64,
    /// Enclosed volume (positive: outward orientation).
    pub volume: f64,
    /// Shortest and longest edge.
    pub edge_length: [f64; 2],
    /// Worst triangle quality 2√3·area / (longest edge · perimeter) (1 = equilateral).
    pub min_quality: f64,
    /// Intersecting pairs of non-adjacent triangles found by the screen.
    pub self_intersecting_pairs: usize,
    /// The first few such pairs.
    pub first_intersecting_pairs: Vec<(usize, usize)>,
}

impl Fingerprint for SurfaceStats {
    fn fingerprint(&self, h: &mut Fingerprinter) {
        self.vertices.fingerprint(h);
        self.edges.fingerprint(h);
        self.triangles.fingerprint(h);
        self.bbox.fingerprint(h);
        self.area.fingerprint(h);
        self.volume.fingerprint(h);
        self.edge_length.fingerprint(h);
        self.min_quality.fingerprint(h);
        self.self_intersecting_pairs.fingerprint(h);
        self.first_intersecting_pairs.fingerprint(h);
    }
}
