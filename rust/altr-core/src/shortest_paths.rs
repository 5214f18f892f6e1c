//! All-pairs geodesic distances: one Dijkstra per source (the graphs are sparse, degree ~4),
//! sources in parallel. Unreachable pairs are `f64::INFINITY`.

use rayon::prelude::*;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

#[derive(Copy, Clone, PartialEq)]
struct Frontier {
    distance: f64,
    node: usize,
}

impl Eq for Frontier {}

impl Ord for Frontier {
    // BinaryHeap is a max-heap: reverse so the nearest node pops first.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .distance
            .total_cmp(&self.distance)
            .then_with(|| other.node.cmp(&self.node))
    }
}

impl PartialOrd for Frontier {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Geodesic distances from `source` to every node (written into `out`, length n).
pub fn dijkstra_into(adjacency: &[Vec<(usize, f64)>], source: usize, out: &mut [f64]) {
    out.fill(f64::INFINITY);
    out[source] = 0.0;
    let mut heap = BinaryHeap::with_capacity(adjacency.len());
    heap.push(Frontier {
        distance: 0.0,
        node: source,
    });
    while let Some(Frontier { distance, node }) = heap.pop() {
        if distance > out[node] {
            continue;
        }
        for &(next, weight) in &adjacency[node] {
            let candidate = distance + weight;
            if candidate < out[next] {
                out[next] = candidate;
                heap.push(Frontier {
                    distance: candidate,
                    node: next,
                });
            }
        }
    }
}

/// Row-major n x n matrix of geodesic distances.
pub fn all_pairs(adjacency: &[Vec<(usize, f64)>]) -> Vec<f64> {
    let n = adjacency.len();
    let mut matrix = vec![0.0; n * n];
    if n == 0 {
        return matrix;
    }
    matrix
        .par_chunks_mut(n)
        .enumerate()
        .for_each(|(source, row)| dijkstra_into(adjacency, source, row));
    matrix
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disconnected_nodes_are_infinitely_far() {
        let adjacency = vec![vec![(1, 2.0)], vec![(0, 2.0)], vec![]];
        let d = all_pairs(&adjacency);
        assert_eq!(d[1], 2.0);
        assert!(d[2].is_infinite());
        assert!(d[2 * 3].is_infinite());
        assert_eq!(d[2 * 3 + 2], 0.0);
    }

    #[test]
    fn takes_the_shorter_of_two_routes() {
        // 0-1-2 costs 1+1, 0-2 directly costs 3
        let adjacency = vec![
            vec![(1, 1.0), (2, 3.0)],
            vec![(0, 1.0), (2, 1.0)],
            vec![(1, 1.0), (0, 3.0)],
        ];
        assert_eq!(all_pairs(&adjacency)[2], 2.0);
    }
}
