//! Random-walk negatives: a randomised depth-first search with backtracking for self-avoiding
//! walks whose far end is at least `min_distance` from every reference viewpoint.
//!
//! Pruning is exact: a viewpoint is only entered when a far viewpoint can still be reached in
//! the edges that remain (its *hops*). Only viewpoints within `edges` hops of the reference
//! start or goal (the *ball*) can ever be on a walk, and every shortest hop path the pruning
//! needs stays inside the ball, so hops are counted inside it. Each search is capped at
//! `WALK_SEARCH_BUDGET` expansions, which bounds the work on any graph (self-avoiding walks of
//! a given length can be arbitrarily rare).
//!
//! Representation: sets of viewpoints are bitsets (`ceil(n / 256)` blocks of 4 words). `WalkTables` holds,
//! per scan and per mining call, every viewpoint's neighbours and the viewpoints at least
//! `min_distance` from it; a positive's far set is then the AND of its viewpoints' rows, the
//! ball and the hop levels are breadth-first searches done a whole frontier at a time, and the
//! continuations of a walk are `neighbours & !on_walk & level`, read in ascending index order.
//! That is the order of `ScanGraph::adjacency` (sorted, no duplicates, no loops), so the random
//! choices, and with them the output, are exactly those of a search over adjacency lists.

use super::MAX_NEGATIVES_PER_KIND;
use crate::graph::ScanGraph;
use crate::rng::{below, shuffle};
use rand_chacha::ChaCha8Rng;
use std::collections::HashSet;

/// Expansions (viewpoints pushed onto the walk) one random-walk search may make before it
/// gives up; bounds the work per negative on any graph.
pub const WALK_SEARCH_BUDGET: usize = 1 << 15;

/// Up to this many walks wanted, a new walk is checked against the earlier ones by a scan of
/// the output; beyond it by hash sets (the same answer, without quadratic work).
const COMPARE_LINEARLY_UP_TO: usize = 16;

/// Marks the viewpoints of no far row in `WalkTables::far_slot`.
const NO_ROW: u32 = u32::MAX;

/// Sets are stored in whole blocks of 4 words (256 viewpoints, the size of most scans), so
/// that the loops over a set have a fixed inner width, which the compiler unrolls.
const BLOCK: usize = 4;
type Block = [u64; BLOCK];

fn blocks_for(n: usize) -> usize {
    n.div_ceil(64 * BLOCK)
}

fn has(set: &[Block], v: usize) -> bool {
    set.as_flattened()[v / 64] >> (v % 64) & 1 == 1
}

fn insert(set: &mut [Block], v: usize) {
    set.as_flattened_mut()[v / 64] |= 1 << (v % 64);
}

fn remove(set: &mut [Block], v: usize) {
    set.as_flattened_mut()[v / 64] &= !(1 << (v % 64));
}

fn is_empty(set: &[Block]) -> bool {
    set.as_flattened().iter().all(|&w| w == 0)
}

/// Calls `f` on every member of `set`, in ascending order.
fn for_each_member(set: &[Block], mut f: impl FnMut(usize)) {
    for (w, &word) in set.as_flattened().iter().enumerate() {
        let mut bits = word;
        while bits != 0 {
            f(64 * w + bits.trailing_zeros() as usize);
            bits &= bits - 1;
        }
    }
}

/// `out[k] = op(out[k], a[k])` word by word.
fn combine(out: &mut [Block], a: &[Block], op: impl Fn(u64, u64) -> u64) {
    for (o, x) in out.iter_mut().zip(a) {
        for j in 0..BLOCK {
            o[j] = op(o[j], x[j]);
        }
    }
}

/// One breadth-first step: `next` = the neighbours of `frontier` that are in `within` and not
/// in `seen`.
fn expand(
    tables: &WalkTables,
    frontier: &[Block],
    within: &[Block],
    seen: &[Block],
    next: &mut [Block],
) {
    next.fill([0; BLOCK]);
    for_each_member(frontier, |v| {
        combine(next, tables.neighbours_of(v), |n, r| n | r)
    });
    combine(next, within, |n, w| n & w);
    combine(next, seen, |n, s| n & !s);
}

/// One scan's bitset rows for one mining call (one `min_distance`).
#[derive(Debug)]
pub struct WalkTables {
    blocks: usize,
    /// Row `v` (`blocks` long): the neighbours of `v`.
    neighbours: Vec<Block>,
    /// Every viewpoint of the scan.
    all: Vec<Block>,
    /// Row of viewpoint `u` in `far`, or `NO_ROW` (only reference viewpoints get one).
    far_slot: Vec<u32>,
    /// Rows: the viewpoints at least `min_distance` (geodesic) from one reference viewpoint.
    far: Vec<Block>,
}

impl WalkTables {
    /// Tables of `graph` for searches around `references` (the reference paths that will be
    /// passed to `random_walks`; far rows are built for their viewpoints only, so the cost
    /// grows with the viewpoints used, not with the square of the scan).
    pub fn new<'a>(
        graph: &ScanGraph,
        min_distance: f64,
        references: impl IntoIterator<Item = &'a [usize]>,
    ) -> Self {
        let n = graph.len();
        let blocks = blocks_for(n);
        let mut neighbours = vec![[0; BLOCK]; n * blocks];
        for (v, row) in neighbours.chunks_exact_mut(blocks.max(1)).enumerate() {
            for &(w, _) in &graph.adjacency()[v] {
                insert(row, w);
            }
        }
        let mut all = vec![[0; BLOCK]; blocks];
        (0..n).for_each(|v| insert(&mut all, v));
        let mut far_slot = vec![NO_ROW; n];
        let mut far: Vec<Block> = Vec::new();
        let distances = graph.distance_matrix();
        for &u in references.into_iter().flatten() {
            if far_slot[u] != NO_ROW {
                continue;
            }
            far_slot[u] = u32::try_from(far.len() / blocks).expect("fewer than 2^32 rows");
            let at = far.len();
            far.resize(at + blocks, [0; BLOCK]);
            let row = &distances[u * n..(u + 1) * n];
            // 64 comparisons packed into each word (inf, unreachable, counts as far)
            for (word, chunk) in far[at..].as_flattened_mut().iter_mut().zip(row.chunks(64)) {
                *word = chunk
                    .iter()
                    .enumerate()
                    .fold(0, |bits, (b, &d)| bits | u64::from(d >= min_distance) << b);
            }
        }
        WalkTables {
            blocks,
            neighbours,
            all,
            far_slot,
            far,
        }
    }

    fn neighbours_of(&self, v: usize) -> &[Block] {
        &self.neighbours[v * self.blocks..(v + 1) * self.blocks]
    }

    fn far_from(&self, u: usize) -> &[Block] {
        let slot = self.far_slot[u];
        assert!(
            slot != NO_ROW,
            "viewpoint {u} is on no reference of these tables"
        );
        let start = slot as usize * self.blocks;
        &self.far[start..start + self.blocks]
    }
}

/// Per-thread buffers, sized to the largest scan and path seen and overwritten for each
/// positive, so reuse never changes a result.
#[derive(Debug, Default)]
pub struct WalkScratch {
    blocks: usize,
    /// The ball: viewpoints within `edges` hops of the reference start or goal.
    ball: Vec<Block>,
    /// Level `k` (`blocks` each, `k = 0..=edges`): ball viewpoints with a far viewpoint within
    /// `k` hops (inside the ball).
    levels: Vec<Block>,
    frontier: Vec<Block>,
    next: Vec<Block>,
    on_walk: Vec<Block>,
    walk: Vec<usize>,
    /// Shuffled untried continuations per depth, consumed from the back.
    pending: Vec<Vec<usize>>,
    /// Expansions made by every search with this scratch so far (never reset by `prepare`).
    expansions: u64,
}

impl WalkScratch {
    fn prepare(&mut self, blocks: usize, edges: usize) {
        self.blocks = blocks;
        for set in [
            &mut self.ball,
            &mut self.frontier,
            &mut self.next,
            &mut self.on_walk,
        ] {
            set.clear();
            set.resize(blocks, [0; BLOCK]);
        }
        self.levels.clear();
        self.levels.resize((edges + 1) * blocks, [0; BLOCK]);
        if self.pending.len() < edges {
            self.pending.resize(edges, Vec::new());
        }
    }

    /// Viewpoints pushed onto a walk by all searches made with this scratch: the work count
    /// that `WALK_SEARCH_BUDGET` bounds (at most that many per search), a deterministic measure
    /// of the search work for tests, unlike a clock.
    pub fn expansions(&self) -> u64 {
        self.expansions
    }

    fn level(&self, k: usize) -> &[Block] {
        &self.levels[k * self.blocks..(k + 1) * self.blocks]
    }

    /// Fills `ball` and `levels` for one reference path.
    fn mark_far(&mut self, tables: &WalkTables, reference: &[usize]) {
        let edges = reference.len() - 1;
        let blocks = self.blocks;
        insert(&mut self.ball, reference[0]);
        insert(&mut self.ball, reference[edges]);
        self.frontier.copy_from_slice(&self.ball);
        for _ in 0..edges {
            expand(
                tables,
                &self.frontier,
                &tables.all,
                &self.ball,
                &mut self.next,
            );
            if is_empty(&self.next) {
                break;
            }
            combine(&mut self.ball, &self.next, |b, n| b | n);
            std::mem::swap(&mut self.frontier, &mut self.next);
        }
        // level 0: ball viewpoints far from every reference viewpoint
        let level0 = &mut self.levels[..blocks];
        level0.copy_from_slice(&self.ball);
        for &u in reference {
            combine(level0, tables.far_from(u), |l, f| l & f);
        }
        self.frontier.copy_from_slice(level0);
        for k in 1..=edges {
            let (done, rest) = self.levels.split_at_mut(k * blocks);
            let previous = &done[(k - 1) * blocks..];
            expand(tables, &self.frontier, &self.ball, previous, &mut self.next);
            let level = &mut rest[..blocks];
            level.copy_from_slice(previous);
            combine(level, &self.next, |l, n| l | n);
            std::mem::swap(&mut self.frontier, &mut self.next);
        }
    }

    /// Looks for a self-avoiding walk of `edges` edges from `root` that ends on a far viewpoint
    /// and that `accept` takes; true when found (it is then `self.walk`), false when the search
    /// space is exhausted or the budget is spent.
    fn search(
        &mut self,
        tables: &WalkTables,
        root: usize,
        edges: usize,
        rng: &mut ChaCha8Rng,
        accept: impl Fn(&[usize]) -> bool,
    ) -> bool {
        self.walk.clear();
        if !has(self.level(edges), root) {
            return false;
        }
        self.walk.push(root);
        if edges == 0 {
            return accept(&self.walk);
        }
        insert(&mut self.on_walk, root);
        self.fill(tables, 0, edges, root, rng);
        let mut budget = WALK_SEARCH_BUDGET;
        let result = loop {
            let depth = self.walk.len() - 1;
            let Some(next) = self.pending[depth].pop() else {
                let back = self
                    .walk
                    .pop()
                    .expect("the walk holds at least its root here");
                remove(&mut self.on_walk, back);
                if self.walk.is_empty() {
                    break false;
                }
                continue;
            };
            if budget == 0 {
                break false;
            }
            budget -= 1;
            self.walk.push(next);
            if depth + 1 == edges {
                if accept(&self.walk) {
                    break true;
                }
                self.walk.pop();
                continue;
            }
            insert(&mut self.on_walk, next);
            self.fill(tables, depth + 1, edges, next, rng);
        };
        for &v in &self.walk {
            remove(&mut self.on_walk, v);
        }
        self.expansions += (WALK_SEARCH_BUDGET - budget) as u64;
        result
    }

    /// Continuations of the walk at `depth` (ending at `here`): unvisited neighbours from
    /// which a far viewpoint is still reachable in the edges that remain, in random order.
    fn fill(
        &mut self,
        tables: &WalkTables,
        depth: usize,
        edges: usize,
        here: usize,
        rng: &mut ChaCha8Rng,
    ) {
        let remaining_after = edges - depth - 1;
        let level =
            &self.levels[remaining_after * self.blocks..(remaining_after + 1) * self.blocks];
        let list = &mut self.pending[depth];
        list.clear();
        let neighbours = tables.neighbours_of(here).as_flattened();
        for (w, ((&n, &l), &o)) in neighbours
            .iter()
            .zip(level.as_flattened())
            .zip(self.on_walk.as_flattened())
            .enumerate()
        {
            let mut bits = n & l & !o;
            while bits != 0 {
                list.push(64 * w + bits.trailing_zeros() as usize);
                bits &= bits - 1;
            }
        }
        shuffle(rng, list);
    }
}

/// Appends up to `wanted` (at most `MAX_NEGATIVES_PER_KIND`) distinct random-walk negatives of
/// the reference (see the `mining` docs), none equal to the reference, to `out` (each
/// `reference.len()` long); returns how many. `tables` must have been built with this
/// reference among its `references`. Each picks its direction (from the start, or towards the
/// goal: searched from the goal, then reversed) at random and falls back to the other
/// direction when the first has no new walk; a direction that failed once is not searched
/// again.
pub fn random_walks(
    tables: &WalkTables,
    reference: &[usize],
    wanted: usize,
    rng: &mut ChaCha8Rng,
    scratch: &mut WalkScratch,
    out: &mut Vec<usize>,
) -> usize {
    let wanted = wanted.min(MAX_NEGATIVES_PER_KIND);
    if wanted == 0 || reference.is_empty() {
        return 0;
    }
    let length = reference.len();
    let edges = length - 1;
    let base = out.len();
    scratch.prepare(tables.blocks, edges);
    scratch.mark_far(tables, reference);
    // For many walks: the earlier ones in output orientation (looked up by forward searches,
    // direction 0) and reversed (by backward searches, direction 1), so that a walk is looked
    // up as searched, without copying it.
    let hashed = wanted > COMPARE_LINEARLY_UP_TO;
    let mut earlier_sets: [HashSet<Vec<usize>>; 2] = Default::default();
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
            let earlier_set = &earlier_sets[direction];
            let is_new = |walk: &[usize]| {
                !same(walk, reference)
                    && if hashed {
                        !earlier_set.contains(walk)
                    } else {
                        !earlier.chunks(length).any(|f| same(walk, f))
                    }
            };
            if scratch.search(tables, root, edges, rng, is_new) {
                let walk = scratch.walk.as_slice();
                if backward {
                    out.extend(walk.iter().rev());
                } else {
                    out.extend_from_slice(walk);
                }
                if hashed {
                    let added = out[out.len() - length..].to_vec();
                    earlier_sets[1].insert(added.iter().rev().copied().collect());
                    earlier_sets[0].insert(added);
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
    found
}
