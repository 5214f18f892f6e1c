//! One scan's navigation graph: included viewpoints, undirected weighted edges and the
//! all-pairs geodesic distance matrix.

use crate::error::{CoreError, Result};
use crate::shortest_paths;
use std::collections::HashMap;

#[derive(Debug, Clone)]
pub struct ScanGraph {
    pub name: String,
    /// Viewpoint ids in index order (the order of the connectivity file, included only).
    pub viewpoints: Vec<String>,
    /// Pose translations (x, y, z) in metres, z up.
    pub positions: Vec<[f64; 3]>,
    /// Neighbours of each viewpoint with the edge length, sorted by neighbour index.
    pub adjacency: Vec<Vec<(usize, f64)>>,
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
    /// minimises w(from, u) + d(u, goal), lowest index on ties; `from` itself at the goal.
    /// `None` if the goal is unreachable.
    pub fn next_hop(&self, from: usize, goal: usize) -> Option<usize> {
        if from == goal {
            return Some(goal);
        }
        if self.distance(from, goal).is_infinite() {
            return None;
        }
        let mut best: Option<(f64, usize)> = None;
        for &(u, w) in &self.adjacency[from] {
            let through = w + self.distance(u, goal);
            if best.is_none_or(|(b, _)| through < b) {
                best = Some((through, u));
            }
        }
        best.map(|(_, u)| u)
    }

    /// A shortest path as viewpoint indices, both ends included; `None` if unreachable.
    pub fn shortest_path(&self, start: usize, goal: usize) -> Option<Vec<usize>> {
        let mut path = vec![start];
        let mut here = start;
        while here != goal {
            here = self.next_hop(here, goal)?;
            path.push(here);
        }
        Some(path)
    }

    /// Sum of edge lengths along `path` (repeated entries add 0); `NotAnEdge` for a jump.
    pub fn path_length(&self, path: &[usize]) -> Result<f64> {
        let mut total = 0.0;
        for pair in path.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if a == b {
                continue;
            }
            total += self.edge_length(a, b).ok_or_else(|| CoreError::NotAnEdge {
                scan: self.name.clone(),
                from: self.viewpoints[a].clone(),
                to: self.viewpoints[b].clone(),
            })?;
        }
        Ok(total)
    }
}
