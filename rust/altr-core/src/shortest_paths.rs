//! All-pairs geodesic distances: repeated vertex elimination, then Dijkstra per source on
//! what is left (see [`all_pairs`]; about 4.5x plain Dijkstra per source on the 90 real
//! scans). Unreachable pairs are `f64::INFINITY`.
//! One scan is computed on one thread: a scan is small (at most a few hundred viewpoints) and
//! there are many, so callers parallelise over scans, which keeps tasks coarse.

/// Compressed adjacency (CSR): the neighbours of `v` are `targets[offsets[v]..offsets[v + 1]]`.
/// Contiguous arrays keep the inner loop of Dijkstra in cache.
struct Csr {
    offsets: Vec<u32>,
    targets: Vec<u32>,
    weights: Vec<f64>,
}

impl Csr {
    fn new(adjacency: &[Vec<(usize, f64)>]) -> Self {
        let mut offsets = Vec::with_capacity(adjacency.len() + 1);
        let mut targets = Vec::new();
        let mut weights = Vec::new();
        offsets.push(0);
        for list in adjacency {
            for &(j, w) in list {
                targets.push(j as u32);
                weights.push(w);
            }
            offsets.push(targets.len() as u32);
        }
        Csr {
            offsets,
            targets,
            weights,
        }
    }
}

/// A 4-ary min-heap of node ids keyed by their tentative distance, with decrease-key: no
/// duplicate entries, so it stays as small as the Dijkstra frontier (a few dozen nodes here).
struct Frontier {
    heap: Vec<u32>,
    /// Position of each node in `heap` (meaningful only while the node is in it).
    position: Vec<u32>,
}

impl Frontier {
    fn new(n: usize) -> Self {
        Frontier {
            heap: Vec::with_capacity(n),
            position: vec![0; n],
        }
    }

    #[inline]
    fn sift_up(&mut self, mut at: usize, dist: &[f64]) {
        let node = self.heap[at];
        let key = dist[node as usize];
        while at > 0 {
            let parent = (at - 1) / 4;
            let p = self.heap[parent];
            if dist[p as usize] <= key {
                break;
            }
            self.heap[at] = p;
            self.position[p as usize] = at as u32;
            at = parent;
        }
        self.heap[at] = node;
        self.position[node as usize] = at as u32;
    }

    #[inline]
    fn sift_down(&mut self, mut at: usize, dist: &[f64]) {
        let len = self.heap.len();
        let node = self.heap[at];
        let key = dist[node as usize];
        loop {
            let first = 4 * at + 1;
            if first >= len {
                break;
            }
            let mut best = first;
            let mut best_key = dist[self.heap[first] as usize];
            for c in first + 1..(first + 4).min(len) {
                let k = dist[self.heap[c] as usize];
                if k < best_key {
                    best = c;
                    best_key = k;
                }
            }
            if best_key >= key {
                break;
            }
            let b = self.heap[best];
            self.heap[at] = b;
            self.position[b as usize] = at as u32;
            at = best;
        }
        self.heap[at] = node;
        self.position[node as usize] = at as u32;
    }

    #[inline]
    fn push(&mut self, node: u32, dist: &[f64]) {
        self.heap.push(node);
        self.sift_up(self.heap.len() - 1, dist);
    }

    #[inline]
    fn decrease(&mut self, node: u32, dist: &[f64]) {
        self.sift_up(self.position[node as usize] as usize, dist);
    }

    #[inline]
    fn pop(&mut self, dist: &[f64]) -> Option<u32> {
        let top = *self.heap.first()?;
        let last = self.heap.pop()?;
        if !self.heap.is_empty() {
            self.heap[0] = last;
            self.sift_down(0, dist);
        }
        Some(top)
    }
}

fn dijkstra_csr(graph: &Csr, source: usize, dist: &mut [f64], frontier: &mut Frontier) {
    dist.fill(f64::INFINITY);
    dist[source] = 0.0;
    frontier.heap.clear();
    frontier.push(source as u32, dist);
    while let Some(node) = frontier.pop(dist) {
        let node = node as usize;
        let here = dist[node];
        let (lo, hi) = (
            graph.offsets[node] as usize,
            graph.offsets[node + 1] as usize,
        );
        for (&next, &weight) in graph.targets[lo..hi].iter().zip(&graph.weights[lo..hi]) {
            let candidate = here + weight;
            let old = dist[next as usize];
            // Settled nodes never pass this test: their distance is <= `here` <= candidate.
            if candidate < old {
                dist[next as usize] = candidate;
                if old == f64::INFINITY {
                    frontier.push(next, dist);
                } else {
                    frontier.decrease(next, dist);
                }
            }
        }
    }
}

/// Geodesic distances from `source` to every node (written into `out`, length n).
/// Edge weights must be non-negative.
pub fn dijkstra_into(adjacency: &[Vec<(usize, f64)>], source: usize, out: &mut [f64]) {
    let mut frontier = Frontier::new(adjacency.len());
    dijkstra_csr(&Csr::new(adjacency), source, out, &mut frontier);
}

/// One shortest path from `start` to `goal` (both included) by Dijkstra with predecessors;
/// `None` if unreachable. Ties go to the first settled predecessor.
pub fn path_by_dijkstra(
    adjacency: &[Vec<(usize, f64)>],
    start: usize,
    goal: usize,
) -> Option<Vec<usize>> {
    let n = adjacency.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut previous = vec![usize::MAX; n];
    let mut done = vec![false; n];
    let mut heap = std::collections::BinaryHeap::new();
    dist[start] = 0.0;
    heap.push(std::cmp::Reverse((0u64, start)));
    while let Some(std::cmp::Reverse((_, node))) = heap.pop() {
        if std::mem::replace(&mut done[node], true) {
            continue;
        }
        if node == goal {
            break;
        }
        for &(next, w) in &adjacency[node] {
            let candidate = dist[node] + w;
            if !done[next] && candidate < dist[next] {
                dist[next] = candidate;
                previous[next] = node;
                // non-negative doubles order like their bit patterns
                heap.push(std::cmp::Reverse((candidate.to_bits(), next)));
            }
        }
    }
    if !done[goal] {
        return None;
    }
    let mut path = vec![goal];
    while *path.last()? != start {
        path.push(previous[*path.last()?]);
    }
    path.reverse();
    Some(path)
}

/// Row-major n x n matrix of geodesic distances. Edge weights must be non-negative.
///
/// Plain "one Dijkstra per source" spends nearly all its time in the priority queue, so the
/// graph is shrunk first by vertex elimination, level by level: an independent set `I` of
/// low-degree nodes is contracted away (each pair of neighbours of an eliminated node gets a
/// shortcut edge through it, which keeps every distance between the remaining nodes), and
/// Dijkstra runs only on the last, much smaller graph (about 2% of the pairs on the real
/// scans). The levels are then undone from the deepest: for an eliminated node `x`, whose
/// neighbours `u` are all kept since `I` is independent,
/// `d(x, t) = min_u w(x, u) + d(u, t)` over the kept `t` (an element-wise minimum of rows,
/// which vectorises), `d(t, x) = d(x, t)`, and then the same minimum for `t` in `I`.
/// Nodes are numbered so that every level is a leading block of one matrix (kept nodes
/// first, each level's eliminated nodes after them), which is put back into the caller's
/// order at the end.
pub fn all_pairs(adjacency: &[Vec<(usize, f64)>]) -> Vec<f64> {
    let n = adjacency.len();
    if n == 0 {
        return Vec::new();
    }
    // Eliminate level by level. `levels[l]` holds, in the labels of graph l, the eliminated
    // nodes with their edges and the label map into graph l + 1.
    struct Level {
        eliminated: Vec<usize>,
        edges: Vec<Vec<(usize, f64)>>,
        local: Vec<u32>,
    }
    let mut levels: Vec<Level> = Vec::new();
    let mut graph: Vec<Vec<(usize, f64)>> = adjacency.to_vec();
    loop {
        let m = graph.len();
        let chosen = independent_low_degree_set(&graph);
        let eliminated: Vec<usize> = (0..m).filter(|&v| chosen[v]).collect();
        // Too little to gain: solve this level directly.
        if m < 16 || 8 * eliminated.len() < m {
            break;
        }
        let (contracted, local) = contract(&graph, &chosen);
        let edges = eliminated.iter().map(|&x| graph[x].clone()).collect();
        levels.push(Level {
            eliminated,
            edges,
            local,
        });
        graph = contracted;
    }

    // Position of every node of graph l in the shared numbering, from the bottom up.
    let bottom = graph.len();
    let mut positions: Vec<Vec<usize>> = vec![Vec::new(); levels.len() + 1];
    positions[levels.len()] = (0..bottom).collect();
    for l in (0..levels.len()).rev() {
        let level = &levels[l];
        let kept = level.local.len() - level.eliminated.len();
        let below = &positions[l + 1];
        let mut rank = 0;
        let here: Vec<usize> = level
            .local
            .iter()
            .map(|&k| {
                if k == u32::MAX {
                    rank += 1;
                    kept + rank - 1
                } else {
                    below[k as usize]
                }
            })
            .collect();
        positions[l] = here;
    }

    let mut matrix = vec![f64::INFINITY; n * n];
    {
        let csr = Csr::new(&graph);
        let mut frontier = Frontier::new(bottom);
        let mut row = vec![0.0; bottom];
        for v in 0..bottom {
            dijkstra_csr(&csr, v, &mut row, &mut frontier);
            matrix[v * n..v * n + bottom].copy_from_slice(&row);
        }
    }
    let mut row = vec![0.0; n];
    for (l, level) in levels.iter().enumerate().rev() {
        let pos = &positions[l];
        let kept = level.local.len() - level.eliminated.len();
        // rows of the eliminated nodes over the kept columns
        for (rank, edges) in level.edges.iter().enumerate() {
            let out = &mut row[..kept];
            out.fill(f64::INFINITY);
            for &(u, w) in edges {
                let start = pos[u] * n;
                for (o, &d) in out.iter_mut().zip(&matrix[start..start + kept]) {
                    *o = o.min(w + d);
                }
            }
            let px = kept + rank;
            matrix[px * n..px * n + kept].copy_from_slice(out);
        }
        // the kept rows' entries for the eliminated columns, by symmetry
        for rank in 0..level.eliminated.len() {
            let px = kept + rank;
            for t in 0..kept {
                matrix[t * n + px] = matrix[px * n + t];
            }
        }
        // distances among the eliminated nodes
        let count = level.eliminated.len();
        for (ra, edges) in level.edges.iter().enumerate() {
            let px = kept + ra;
            for rb in 0..count {
                let py = kept + rb;
                matrix[px * n + py] = if ra == rb {
                    0.0
                } else {
                    edges
                        .iter()
                        .map(|&(u, w)| w + matrix[pos[u] * n + py])
                        .fold(f64::INFINITY, f64::min)
                };
            }
        }
    }
    if levels.is_empty() {
        return matrix;
    }
    // Back to the caller's numbering.
    let pos = &positions[0];
    let mut out = vec![0.0; n * n];
    for (i, out_row) in out.chunks_mut(n).enumerate() {
        let source = &matrix[pos[i] * n..pos[i] * n + n];
        for (o, &pj) in out_row.iter_mut().zip(pos) {
            *o = source[pj];
        }
    }
    out
}

/// The graph over the nodes not `eliminated` (relabelled in order) with a shortcut
/// `a - b` of weight `w(a, x) + w(x, b)` for every eliminated `x` between them, parallel
/// edges reduced to the shortest; and the label map (`u32::MAX` for eliminated nodes).
fn contract(
    graph: &[Vec<(usize, f64)>],
    eliminated: &[bool],
) -> (Vec<Vec<(usize, f64)>>, Vec<u32>) {
    let mut local = vec![u32::MAX; graph.len()];
    let mut kept = Vec::new();
    for (v, &e) in eliminated.iter().enumerate() {
        if !e {
            local[v] = kept.len() as u32;
            kept.push(v);
        }
    }
    let mut best = vec![f64::INFINITY; kept.len()];
    let mut touched: Vec<usize> = Vec::new();
    let mut contracted = Vec::with_capacity(kept.len());
    for &v in &kept {
        let mut relax = |b: usize, w: f64| {
            let k = local[b] as usize;
            if best[k] == f64::INFINITY {
                touched.push(k);
            }
            if w < best[k] {
                best[k] = w;
            }
        };
        for &(u, w) in &graph[v] {
            if !eliminated[u] {
                relax(u, w);
            } else {
                for &(b, w2) in &graph[u] {
                    if b != v {
                        relax(b, w + w2);
                    }
                }
            }
        }
        let list: Vec<(usize, f64)> = touched.iter().map(|&k| (k, best[k])).collect();
        for &k in &touched {
            best[k] = f64::INFINITY;
        }
        touched.clear();
        contracted.push(list);
    }
    (contracted, local)
}

/// One Dijkstra per source (the baseline `all_pairs` is timed against).
#[cfg(test)]
fn dijkstra_all_sources(adjacency: &[Vec<(usize, f64)>]) -> Vec<f64> {
    let n = adjacency.len();
    let mut matrix = vec![0.0; n * n];
    let graph = Csr::new(adjacency);
    let mut frontier = Frontier::new(n);
    for (s, row) in matrix.chunks_mut(n.max(1)).enumerate() {
        dijkstra_csr(&graph, s, row, &mut frontier);
    }
    matrix
}

/// Eliminating a node of degree k adds up to k (k - 1) / 2 shortcuts; on the Matterport3D
/// graphs a cap of 8 was fastest (measured with an earlier version of the level undoing:
/// 4.4x plain Dijkstra; 3.9x with 6, 1.7x with 3, 4.1x with 12).
const MAX_ELIMINATED_DEGREE: usize = 8;

/// Nodes of degree at most `MAX_ELIMINATED_DEGREE` chosen greedily (lowest degree, then
/// lowest index, first) so that no two are neighbours.
fn independent_low_degree_set(adjacency: &[Vec<(usize, f64)>]) -> Vec<bool> {
    let n = adjacency.len();
    let mut order: Vec<usize> = (0..n)
        .filter(|&v| adjacency[v].len() <= MAX_ELIMINATED_DEGREE)
        .collect();
    order.sort_by_key(|&v| (adjacency[v].len(), v));
    let mut chosen = vec![false; n];
    let mut blocked = vec![false; n];
    for v in order {
        if !blocked[v] {
            chosen[v] = true;
            blocked[v] = true;
            for &(u, _) in &adjacency[v] {
                blocked[u] = true;
            }
        }
    }
    chosen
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

    /// Random sparse graphs (some isolated nodes, some dense hubs, duplicate weights): the
    /// contracted all-pairs computation must match one plain Dijkstra per source.
    #[test]
    fn all_pairs_matches_plain_dijkstra_on_random_graphs() {
        use rand_chacha::ChaCha8Rng;
        use rand_core::{Rng, SeedableRng};
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for case in 0..300 {
            // up to 150 nodes so that several elimination levels occur
            let n = 1 + (rng.next_u32() as usize) % if case % 3 == 0 { 150 } else { 40 };
            let extra = (rng.next_u32() as usize) % (3 * n + 1);
            let mut adjacency: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
            for _ in 0..extra {
                let (a, b) = ((rng.next_u32() as usize) % n, (rng.next_u32() as usize) % n);
                if a == b || adjacency[a].iter().any(|&(j, _)| j == b) {
                    continue;
                }
                // integer weights make equal-length routes common; 0 is allowed
                let w = if case % 2 == 0 {
                    (rng.next_u32() % 4) as f64
                } else {
                    (rng.next_u32() % 1000) as f64 / 100.0
                };
                adjacency[a].push((b, w));
                adjacency[b].push((a, w));
            }
            let fast = all_pairs(&adjacency);
            let mut row = vec![0.0; n];
            for s in 0..n {
                dijkstra_into(&adjacency, s, &mut row);
                for t in 0..n {
                    let (got, want) = (fast[s * n + t], row[t]);
                    assert!(
                        got == want || (got - want).abs() <= 1e-9 * want.max(1.0),
                        "case {case}: d({s}, {t}) = {got}, want {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn zero_length_edges_do_not_trap_shortest_paths() {
        // 0 and 1 share a position; 1 - 2 - 3 leads to the goal, 0 - 3 directly too
        let positions = vec![[0.0; 3], [0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let ids = (0..4).map(|i| format!("v{i}")).collect();
        let g =
            crate::ScanGraph::from_parts("z", ids, positions, &[(0, 1), (1, 2), (2, 3), (0, 2)])
                .unwrap();
        for s in 0..4 {
            for t in 0..4 {
                let p = g.shortest_path(s, t).unwrap();
                assert!(g.is_walk(&p) && p.len() <= 4);
                assert!((g.path_length(&p).unwrap() - g.distance(s, t)).abs() < 1e-12);
                let q = path_by_dijkstra(g.adjacency(), s, t).unwrap();
                assert!((g.path_length(&q).unwrap() - g.distance(s, t)).abs() < 1e-12);
            }
        }
        assert_eq!(path_by_dijkstra(&[vec![], vec![]], 0, 1), None);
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

#[cfg(test)]
mod timing {
    /// `ALTR_DATA=/path/to/data cargo test --release -p altr-core timing -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn time_real_world() {
        let Ok(root) = std::env::var("ALTR_DATA") else {
            return;
        };
        let world =
            crate::World::load(&std::path::Path::new(&root).join("connectivity"), None).unwrap();
        type Solver = fn(&[Vec<(usize, f64)>]) -> Vec<f64>;
        let solvers: [(&str, Solver); 2] = [
            ("plain Dijkstra", super::dijkstra_all_sources),
            ("all_pairs", super::all_pairs),
        ];
        let only = std::env::var("ALTR_TIMING_SOLVER").ok();
        for (name, solve) in solvers {
            if only.as_deref().is_some_and(|o| o != name) {
                continue;
            }
            let mut best = std::time::Duration::MAX;
            for _ in 0..30 {
                let t = std::time::Instant::now();
                let total: usize = world
                    .scans()
                    .iter()
                    .map(|g| solve(g.adjacency()).len())
                    .sum();
                assert_eq!(total, 1_703_207);
                best = best.min(t.elapsed());
            }
            println!("{name}, 90 scans on one thread: best of 30 {best:?}");
        }
    }
}
