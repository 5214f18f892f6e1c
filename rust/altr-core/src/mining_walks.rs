//! Random-walk negatives: a randomised depth-first search with backtracking for self-avoiding
//! walks whose far end is at least `min_distance` from every reference viewpoint.
//!
//! Pruning is exact: a viewpoint is only entered when a far viewpoint can still be reached in
//! the edges that remain (`hops`). Only viewpoints within `edges` hops of the reference start or
//! goal can ever be on a walk, and every shortest hop path the pruning needs stays inside that
//! ball, so all of the bookkeeping is restricted to it. Each search is capped at
//! `WALK_SEARCH_BUDGET` expansions, which bounds the work on any graph (self-avoiding walks of
//! a given length can be arbitrarily rare).

use crate::graph::ScanGraph;
use crate::rng::{below, shuffle};
use rand_chacha::ChaCha8Rng;

/// Expansions (viewpoints pushed onto the walk) one random-walk search may make before it
/// gives up; bounds the work per negative on any graph.
pub const WALK_SEARCH_BUDGET: usize = 1 << 15;

const OUTSIDE: u32 = u32::MAX;
pub static STATS: [std::sync::atomic::AtomicUsize; 8] = [const { std::sync::atomic::AtomicUsize::new(0) }; 8];
fn stat(i: usize, n: usize) { STATS[i].fetch_add(n, std::sync::atomic::Ordering::Relaxed); }

/// Per-thread buffers, sized to the largest scan seen; entries touched for one positive are
/// reset before the next, so reuse never changes a result.
#[derive(Debug, Default)]
pub struct WalkScratch {
    /// Hops from the nearer root; `OUTSIDE` beyond `edges` hops.
    ball_depth: Vec<u32>,
    /// Hops to the nearest far viewpoint; `OUTSIDE` when more than `edges` away.
    hops: Vec<u32>,
    on_walk: Vec<bool>,
    /// The ball, in BFS order.
    ball: Vec<usize>,
    queue: Vec<usize>,
    walk: Vec<usize>,
    /// Shuffled untried continuations per depth, consumed from the back.
    pending: Vec<Vec<usize>>,
}

impl WalkScratch {
    fn prepare(&mut self, n: usize, edges: usize) {
        if self.hops.len() < n {
            self.ball_depth.resize(n, OUTSIDE);
            self.hops.resize(n, OUTSIDE);
            self.on_walk.resize(n, false);
        }
        if self.pending.len() < edges {
            self.pending.resize(edges, Vec::new());
        }
    }

    /// Fills `ball`, `ball_depth` and `hops` for one reference path.
    fn mark_far(&mut self, graph: &ScanGraph, reference: &[usize], min_distance: f64) {
        let edges = (reference.len() - 1) as u32;
        self.ball.clear();
        for root in [reference[0], reference[reference.len() - 1]] {
            if self.ball_depth[root] == OUTSIDE {
                self.ball_depth[root] = 0;
                self.ball.push(root);
            }
        }
        let mut head = 0;
        while head < self.ball.len() {
            let v = self.ball[head];
            head += 1;
            let depth = self.ball_depth[v];
            if depth >= edges {
                continue;
            }
            for &(w, _) in &graph.adjacency[v] {
                if self.ball_depth[w] == OUTSIDE {
                    self.ball_depth[w] = depth + 1;
                    self.ball.push(w);
                }
            }
        }
        stat(0, self.ball.len()); stat(1, 1); stat(2, graph.len());
        self.queue.clear();
        for &v in &self.ball {
            if reference
                .iter()
                .all(|&u| graph.distance(u, v) >= min_distance)
            {
                self.hops[v] = 0;
                self.queue.push(v);
            }
        }
        let mut head = 0;
        while head < self.queue.len() {
            let v = self.queue[head];
            head += 1;
            let h = self.hops[v];
            if h >= edges {
                continue;
            }
            for &(w, _) in &graph.adjacency[v] {
                if self.ball_depth[w] != OUTSIDE && self.hops[w] == OUTSIDE {
                    self.hops[w] = h + 1;
                    self.queue.push(w);
                }
            }
        }
    }

    fn reset(&mut self) {
        for &v in &self.ball {
            self.ball_depth[v] = OUTSIDE;
            self.hops[v] = OUTSIDE;
        }
        self.ball.clear();
    }

    /// Looks for a self-avoiding walk of `edges` edges from `root` that ends on a far viewpoint
    /// and that `accept` takes; true when found (it is then `self.walk`), false when the search
    /// space is exhausted or the budget is spent.
    fn search(
        &mut self,
        graph: &ScanGraph,
        root: usize,
        edges: usize,
        rng: &mut ChaCha8Rng,
        accept: impl Fn(&[usize]) -> bool,
    ) -> bool {
        self.walk.clear();
        if self.hops[root] as usize > edges {
            return false;
        }
        if edges == 0 {
            self.walk.push(root);
            return accept(&self.walk);
        }
        self.walk.push(root);
        self.on_walk[root] = true;
        self.fill(graph, 0, edges, root, rng);
        stat(4, 1);
        let mut budget = WALK_SEARCH_BUDGET;
        let result = loop {
            let depth = self.walk.len() - 1;
            let Some(next) = self.pending[depth].pop() else {
                let back = self
                    .walk
                    .pop()
                    .expect("the walk holds at least its root here");
                self.on_walk[back] = false;
                if self.walk.is_empty() {
                    break false;
                }
                continue;
            };
            if budget == 0 {
                break false;
            }
            budget -= 1;
            stat(3, 1);
            self.walk.push(next);
            if depth + 1 == edges {
                stat(7, 1);
                if accept(&self.walk) {
                    break true;
                }
                self.walk.pop();
                continue;
            }
            self.on_walk[next] = true;
            self.fill(graph, depth + 1, edges, next, rng);
        };
        for &v in &self.walk {
            self.on_walk[v] = false;
        }
        result
    }

    /// Continuations of the walk at `depth` (ending at `here`): unvisited neighbours from
    /// which a far viewpoint is still reachable in the edges that remain, in random order.
    fn fill(
        &mut self,
        graph: &ScanGraph,
        depth: usize,
        edges: usize,
        here: usize,
        rng: &mut ChaCha8Rng,
    ) {
        let remaining_after = (edges - depth - 1) as u32;
        let list = &mut self.pending[depth];
        list.clear();
        list.extend(
            graph.adjacency[here]
                .iter()
                .map(|&(w, _)| w)
                .filter(|&w| !self.on_walk[w] && self.hops[w] <= remaining_after),
        );
        stat(5, list.len()); stat(6, 1);
        shuffle(rng, list);
    }
}

/// Appends up to `wanted` distinct random-walk negatives of the reference (see the `mining`
/// docs), none equal to the reference, to `out` (each `reference.len()` long); returns how
/// many. Each picks its direction (from the start, or towards the goal: searched from the
/// goal, then reversed) at random and falls back to the other direction when the first has no
/// new walk; a direction that failed once is not searched again.
pub fn random_walks(
    graph: &ScanGraph,
    reference: &[usize],
    wanted: usize,
    min_distance: f64,
    rng: &mut ChaCha8Rng,
    scratch: &mut WalkScratch,
    out: &mut Vec<usize>,
) -> usize {
    if wanted == 0 || reference.is_empty() {
        return 0;
    }
    let length = reference.len();
    let edges = length - 1;
    let base = out.len();
    scratch.prepare(graph.len(), edges);
    scratch.mark_far(graph, reference, min_distance);
    let mut found = 0;
    let mut alive = [true, true];
    while found < wanted && (alive[0] || alive[1]) {
        let first = below(rng, 2);
        let mut got = false;
        for direction in [first, 1 - first] {
            if !alive[direction] {
                continue;
            }
            let backward = direction == 1;
            let root = if backward {
                reference[edges]
            } else {
                reference[0]
            };
            // compares a walk as searched with a path in output orientation, without copying
            let same = |walk: &[usize], path: &[usize]| {
                if backward {
                    walk.iter().eq(path.iter().rev())
                } else {
                    walk == path
                }
            };
            let earlier = &out[base..];
            let is_new = |walk: &[usize]| {
                !same(walk, reference) && !earlier.chunks(length).any(|f| same(walk, f))
            };
            if scratch.search(graph, root, edges, rng, is_new) {
                let walk = scratch.walk.as_slice();
                if backward {
                    out.extend(walk.iter().rev());
                } else {
                    out.extend_from_slice(walk);
                }
                got = true;
                break;
            }
            alive[direction] = false;
        }
        if !got {
            break;
        }
        found += 1;
    }
    scratch.reset();
    found
}
