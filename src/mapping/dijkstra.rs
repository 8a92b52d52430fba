//! Single-source shortest paths (Dijkstra 1959) on a weighted graph in CSR form.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A graph in compressed-row form: the neighbours of `v` are
/// `targets[offsets[v]..offsets[v + 1]]` with edge lengths `lengths[..]` (non-negative).
#[derive(Debug, Clone, Copy)]
pub struct CsrGraph<'a> {
    /// Row offsets, length = vertices + 1.
    pub offsets: &'a [u32],
    /// Neighbour of each entry.
    pub targets: &'a [u32],
    /// Length of each entry's edge.
    pub lengths: &'a [f64],
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    dist: f64,
    vertex: u32,
}
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on (distance, vertex): deterministic tie-breaking.
        other
            .dist
            .total_cmp(&self.dist)
            .then_with(|| other.vertex.cmp(&self.vertex))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Reusable Dijkstra buffers (distances and predecessors for every vertex).
#[derive(Debug, Clone, Default)]
pub struct Dijkstra {
    dist: Vec<f64>,
    pred: Vec<u32>,
    touched: Vec<u32>,
    heap: BinaryHeap<Entry>,
}

impl Dijkstra {
    /// Buffers for a graph of `n` vertices.
    pub fn new(n: usize) -> Self {
        Dijkstra {
            dist: vec![f64::INFINITY; n],
            pred: vec![u32::MAX; n],
            touched: Vec::new(),
            heap: BinaryHeap::new(),
        }
    }

    /// The shortest path from `source` to `target` using only steps `u → w` for which
    /// `allow(u, w)` holds, as the vertex list from `source` to `target` and its length, or
    /// `None` when `target` is unreachable. Stops as soon as `target` is settled.
    pub fn shortest_path(
        &mut self,
        graph: CsrGraph<'_>,
        source: u32,
        target: u32,
        mut allow: impl FnMut(u32, u32) -> bool,
    ) -> Option<(Vec<u32>, f64)> {
        let n = graph.offsets.len() - 1;
        if self.dist.len() != n {
            *self = Dijkstra::new(n);
        }
        for &v in &self.touched {
            self.dist[v as usize] = f64::INFINITY;
            self.pred[v as usize] = u32::MAX;
        }
        self.touched.clear();
        self.heap.clear();
        self.dist[source as usize] = 0.0;
        self.touched.push(source);
        self.heap.push(Entry {
            dist: 0.0,
            vertex: source,
        });
        while let Some(Entry { dist, vertex: u }) = self.heap.pop() {
            if dist > self.dist[u as usize] {
                continue;
            }
            if u == target {
                let mut path = vec![target];
                let mut v = target;
                while v != source {
                    v = self.pred[v as usize];
                    path.push(v);
                }
                path.reverse();
                return Some((path, dist));
            }
            let range = graph.offsets[u as usize] as usize..graph.offsets[u as usize + 1] as usize;
            for k in range {
                let w = graph.targets[k];
                let d = dist + graph.lengths[k];
                if d < self.dist[w as usize] && allow(u, w) {
                    if self.dist[w as usize] == f64::INFINITY {
                        self.touched.push(w);
                    }
                    self.dist[w as usize] = d;
                    self.pred[w as usize] = u;
                    self.heap.push(Entry { dist: d, vertex: w });
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csr(n: usize, edges: &[(u32, u32, f64)]) -> (Vec<u32>, Vec<u32>, Vec<f64>) {
        let mut adj = vec![Vec::new(); n];
        for &(a, b, l) in edges {
            adj[a as usize].push((b, l));
            adj[b as usize].push((a, l));
        }
        let mut offsets = vec![0u32];
        let (mut targets, mut lengths) = (Vec::new(), Vec::new());
        for list in adj {
            for (b, l) in list {
                targets.push(b);
                lengths.push(l);
            }
            offsets.push(targets.len() as u32);
        }
        (offsets, targets, lengths)
    }

    #[test]
    fn finds_the_shortest_route_and_respects_the_filter() {
        // 0 -1- 1 -1- 2 -1- 3, plus a long shortcut 0 -2.5- 3 and a detour 1 -0.5- 4 -0.5- 2.
        let (o, t, l) = csr(
            5,
            &[
                (0, 1, 1.0),
                (1, 2, 1.0),
                (2, 3, 1.0),
                (0, 3, 2.5),
                (1, 4, 0.4),
                (4, 2, 0.4),
            ],
        );
        let g = CsrGraph {
            offsets: &o,
            targets: &t,
            lengths: &l,
        };
        let mut d = Dijkstra::new(5);
        let (path, len) = d.shortest_path(g, 0, 3, |_, _| true).unwrap();
        assert_eq!(path, vec![0, 3]);
        assert_eq!(len, 2.5);
        // Forbid the shortcut: the detour through 4 wins (0.8 < 1).
        let (path, len) = d
            .shortest_path(g, 0, 3, |u, w| !(u == 0 && w == 3))
            .unwrap();
        assert_eq!(path, vec![0, 1, 4, 2, 3]);
        assert!((len - 2.8).abs() < 1e-15);
        // Forbid vertex 2 entirely: only the shortcut is left.
        let (path, _) = d.shortest_path(g, 1, 3, |_, w| w != 2).unwrap();
        assert_eq!(path, vec![1, 0, 3]);
        // Unreachable.
        assert!(d.shortest_path(g, 0, 3, |_, w| w != 3).is_none());
    }
}
