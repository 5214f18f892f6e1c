//! One scan's navigation graph: included viewpoints, undirected weighted edges and the
//! all-pairs geodesic distance matrix.
//!
//! The fields are private and read through accessors: the distance matrix is computed once
//! from the adjacency, so a graph that could be edited in place would answer with stale
//! distances.

use crate::error::{CoreError, Result};
use crate::shortest_paths;
use std::collections::HashMap;

#[derive(Debug, Clone)]
pub struct ScanGraph {
    name: String,
    viewpoints: Vec<String>,
    positions: Vec<[f64; 3]>,
    adjacency: Vec<Vec<(usize, f64)>>,
    index: HashMap<String, usize>,
    /// Row-major n x n geodesic distances, `inf` when unreachable.
    distances: Vec<f64>,
}

pub fn euclidean(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl ScanGraph {
    /// Builds a graph from viewpoint ids, positions and undirected index pairs; edge weights
    /// are the 3-D distances between positions. Duplicate pairs are merged.
    pub fn from_parts(
        name: &str,
        viewpoints: Vec<String>,
        positions: Vec<[f64; 3]>,
        edges: &[(usize, usize)],
    ) -> Result<Self> {
        let n = viewpoints.len();
        if positions.len() != n {
            return Err(CoreError::InvalidInput(format!(
                "scan '{name}': {n} viewpoints but {} positions",
                positions.len()
            )));
        }
        let mut index = HashMap::with_capacity(n);
        for (i, id) in viewpoints.iter().enumerate() {
            if index.insert(id.clone(), i).is_some() {
                return Err(CoreError::InvalidInput(format!(
                    "scan '{name}': viewpoint '{id}' appears twice"
                )));
            }
        }
        if let Some(i) = positions
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(CoreError::InvalidInput(format!(
                "scan '{name}': viewpoint '{}' has a non-finite position {:?}",
                viewpoints[i], positions[i]
            )));
        }
        let mut adjacency: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for &(a, b) in edges {
            if a >= n || b >= n {
                return Err(CoreError::InvalidInput(format!(
                    "scan '{name}': edge ({a}, {b}) refers past the {n} viewpoints"
                )));
            }
            if a == b {
                continue;
            }
            let w = euclidean(&positions[a], &positions[b]);
            adjacency[a].push((b, w));
            adjacency[b].push((a, w));
        }
        for list in &mut adjacency {
            list.sort_by_key(|&(j, _)| j);
            list.dedup_by_key(|&mut (j, _)| j);
        }
        // Finite positions can still be so far apart that an edge, or a path of edges, is
        // longer than an f64 holds: its distance would be `inf`, read as "unreachable" across
        // an edge. Every path is at most the sum of all edges, so a finite sum rules it out.
        let total: f64 = adjacency.iter().flatten().map(|&(_, w)| w).sum();
        if !total.is_finite() {
            return Err(CoreError::InvalidInput(format!(
                "scan '{name}': viewpoints too far apart, the edge lengths overflow ({total} m)"
            )));
        }
        let distances = shortest_paths::all_pairs(&adjacency);
        Ok(ScanGraph {
            name: name.to_string(),
            viewpoints,
            positions,
            adjacency,
            index,
            distances,
        })
    }

    /// The scan id.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Viewpoint ids in index order (the order of the connectivity file, included only).
    pub fn viewpoints(&self) -> &[String] {
        &self.viewpoints
    }

    /// Pose translations (x, y, z) in metres, z up, in index order.
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    /// Neighbours of each viewpoint with the edge length, sorted by neighbour index.
    pub fn adjacency(&self) -> &[Vec<(usize, f64)>] {
        &self.adjacency
    }

    /// `NotAnEdge` for the move `from` -> `to`, naming the scan and both viewpoints.
    pub fn not_an_edge(&self, from: usize, to: usize) -> CoreError {
        CoreError::NotAnEdge {
            scan: self.name.clone(),
            from: self.viewpoints[from].clone(),
            to: self.viewpoints[to].clone(),
        }
    }

    /// `NoPath` from `from` to `to`, naming the scan and both viewpoints.
    pub fn no_path(&self, from: usize, to: usize) -> CoreError {
        CoreError::NoPath {
            scan: self.name.clone(),
            from: self.viewpoints[from].clone(),
            to: self.viewpoints[to].clone(),
        }
    }

    pub fn len(&self) -> usize {
        self.viewpoints.len()
    }

    pub fn is_empty(&self) -> bool {
        self.viewpoints.is_empty()
    }

    /// Index of a viewpoint id, or `UnknownViewpoint` naming scan and id.
    pub fn index_of(&self, viewpoint: &str) -> Result<usize> {
        self.index
            .get(viewpoint)
            .copied()
            .ok_or_else(|| CoreError::UnknownViewpoint {
                scan: self.name.clone(),
                viewpoint: viewpoint.to_string(),
            })
    }

    /// Indices of a sequence of viewpoint ids.
    pub fn indices_of<S: AsRef<str>>(&self, viewpoints: &[S]) -> Result<Vec<usize>> {
        viewpoints
            .iter()
            .map(|v| self.index_of(v.as_ref()))
            .collect()
    }

    #[inline]
    pub fn distance(&self, a: usize, b: usize) -> f64 {
        self.distances[a * self.len() + b]
    }

    /// The full row-major distance matrix.
    pub fn distance_matrix(&self) -> &[f64] {
        &self.distances
    }

    /// Length of the edge a-b, `None` if they are not neighbours.
    pub fn edge_length(&self, a: usize, b: usize) -> Option<f64> {
        self.adjacency[a]
            .binary_search_by_key(&b, |&(j, _)| j)
            .ok()
            .map(|k| self.adjacency[a][k].1)
    }

    pub fn is_edge(&self, a: usize, b: usize) -> bool {
        self.edge_length(a, b).is_some()
    }

    /// The first move of a shortest path from `from` towards `goal`: the neighbour u that
    /// minimises w(from, u) + d(u, goal), then d(u, goal) (so that a zero-length edge is not
    /// taken sideways), lowest index on ties; `from` itself at the goal.
    /// `None` if the goal is unreachable.
    pub fn next_hop(&self, from: usize, goal: usize) -> Option<usize> {
        if from == goal {
            return Some(goal);
        }
        if self.distance(from, goal).is_infinite() {
            return None;
        }
        let mut best: Option<(f64, f64, usize)> = None;
        for &(u, w) in &self.adjacency[from] {
            let rest = self.distance(u, goal);
            let through = w + rest;
            if best.is_none_or(|(b, r, _)| through < b || (through == b && rest < r)) {
                best = Some((through, rest, u));
            }
        }
        best.map(|(_, _, u)| u)
    }

    /// A shortest path as viewpoint indices, both ends included; `None` if unreachable.
    /// Follows [`ScanGraph::next_hop`]; should that ever circle (a plateau of zero-length
    /// edges), a Dijkstra search with predecessors gives the path instead.
    pub fn shortest_path(&self, start: usize, goal: usize) -> Option<Vec<usize>> {
        let mut path = vec![start];
        let mut here = start;
        while here != goal {
            here = self.next_hop(here, goal)?;
            path.push(here);
            if path.len() > self.len() {
                return shortest_paths::path_by_dijkstra(&self.adjacency, start, goal);
            }
        }
        Some(path)
    }

    /// Undirected edges as index pairs `(i, j)` with `i < j`, sorted.
    pub fn edges(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for (i, list) in self.adjacency.iter().enumerate() {
            out.extend(list.iter().filter(|&&(j, _)| j > i).map(|&(j, _)| (i, j)));
        }
        out
    }

    /// Whether every consecutive pair of `path` is either the same viewpoint or an edge.
    /// An empty path is not a walk.
    pub fn is_walk(&self, path: &[usize]) -> bool {
        !path.is_empty()
            && path
                .windows(2)
                .all(|p| p[0] == p[1] || self.is_edge(p[0], p[1]))
    }

    /// Sum of edge lengths along `path` (repeated entries add 0); `NotAnEdge` for a jump.
    pub fn path_length(&self, path: &[usize]) -> Result<f64> {
        let mut total = 0.0;
        for pair in path.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if a == b {
                continue;
            }
            total += self
                .edge_length(a, b)
                .ok_or_else(|| self.not_an_edge(a, b))?;
        }
        Ok(total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square a-b-c-d-a with 1 m sides plus a diagonal a-c of sqrt(2) m.
    fn square() -> ScanGraph {
        ScanGraph::from_parts(
            "sq",
            ["a", "b", "c", "d"].map(String::from).to_vec(),
            vec![[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
            &[(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 0)],
        )
        .unwrap()
    }

    #[test]
    fn edges_are_undirected_deduplicated_and_sorted() {
        let g = square();
        assert_eq!(g.edges(), vec![(0, 1), (0, 2), (0, 3), (1, 2), (2, 3)]);
        assert_eq!(g.edge_length(1, 0), Some(1.0));
        assert_eq!(g.edge_length(1, 3), None);
    }

    #[test]
    fn shortest_paths_take_the_diagonal_and_are_walks() {
        let g = square();
        assert_eq!(g.shortest_path(1, 3).unwrap().len(), 3);
        assert_eq!(g.shortest_path(0, 2).unwrap(), vec![0, 2]);
        assert!((g.distance(0, 2) - 2f64.sqrt()).abs() < 1e-15);
        for s in 0..4 {
            for t in 0..4 {
                let p = g.shortest_path(s, t).unwrap();
                assert!(g.is_walk(&p));
                assert!((g.path_length(&p).unwrap() - g.distance(s, t)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn bad_parts_and_jumps_are_errors() {
        let g = square();
        let err = g.path_length(&[1, 3]).unwrap_err().to_string();
        assert_eq!(
            err,
            "scan 'sq': 'b' -> 'd' is not an edge of the navigation graph"
        );
        assert!(matches!(
            g.index_of("z"),
            Err(CoreError::UnknownViewpoint { .. })
        ));
        let ids = vec!["a".to_string(), "b".to_string()];
        assert!(ScanGraph::from_parts("x", ids.clone(), vec![[0.0; 3]], &[]).is_err());
        assert!(ScanGraph::from_parts("x", ids.clone(), vec![[0.0; 3]; 2], &[(0, 5)]).is_err());
        let nan = vec![[0.0; 3], [f64::NAN, 0.0, 0.0]];
        let err = ScanGraph::from_parts("x", ids.clone(), nan, &[]).unwrap_err();
        assert!(
            err.to_string().contains("'b' has a non-finite position"),
            "{err}"
        );
        // finite positions, but an edge longer than an f64: refused, not "unreachable"
        let far = vec![[0.0; 3], [1e200, 0.0, 0.0]];
        let err = ScanGraph::from_parts("x", ids.clone(), far.clone(), &[(0, 1)]).unwrap_err();
        assert!(err.to_string().contains("too far apart"), "{err}");
        assert!(ScanGraph::from_parts("x", ids, far, &[]).is_ok()); // no edge, no length
    }
}
