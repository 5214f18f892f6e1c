//! Negative path mining for the cross-modal alignment task (paper, "Mining Negative Paths").
//!
//! For every reference path of a batch (a *positive*) up to `ps + rw + pr` negatives come back:
//!
//! - **PS** (path substitution): another reference path of the batch from the same scan whose
//!   viewpoint sequence differs from the positive's; distinct sequences only.
//! - **RW** (random walk): a self-avoiding walk along graph edges with exactly as many edges as
//!   the reference, that either starts at the reference start and *ends* at least
//!   `min_distance` metres (geodesic) from every reference viewpoint, or ends at the reference
//!   goal and *starts* that far from every reference viewpoint.
//! - **PR** (partial reordering): first and last viewpoints kept, the interior permuted into an
//!   order different from the reference (paths with at least two interior viewpoints only).
//!
//! Negatives of one kind for one positive are distinct. Where a guarantee cannot be met (a tiny
//! scan, a one-viewpoint path) fewer come back, never a violation; `MinedNegatives::counts`
//! says how many. Work is bounded on every graph: the random-walk search is a randomised
//! depth-first search with backtracking and a fixed expansion budget.
//!
//! Randomness: the negatives of kind `k` (0 = PS, 1 = RW, 2 = PR) for positive `i` are drawn
//! from `rng::stream(seed, 4 * i + k)`, so the output is the same for any thread count, and
//! asking for more or fewer negatives of one kind leaves the other kinds unchanged.
//!
//! ```
//! use altr_core::graph::ScanGraph;
//! use altr_core::mining::{mine_negatives, MiningConfig, NegativeKind};
//! use altr_core::World;
//! // a corridor a-b-c-d-e-f-g, 3 m between neighbours
//! let ids: Vec<String> = "abcdefg".chars().map(|c| c.to_string()).collect();
//! let positions = (0..7).map(|i| [3.0 * i as f64, 0.0, 0.0]).collect();
//! let edges: Vec<(usize, usize)> = (0..6).map(|i| (i, i + 1)).collect();
//! let world = World::from_scans(vec![ScanGraph::from_parts("corridor", ids, positions, &edges).unwrap()]).unwrap();
//! let positives = vec![("corridor".to_string(), vec!["a".to_string(), "b".to_string(), "c".to_string()])];
//! let mined = mine_negatives(&world, &positives, &MiningConfig::default(), None).unwrap();
//! // the only way to end 5 m from a, b and c in two edges is to walk from the goal c to e
//! let rw: Vec<_> = mined.negatives.iter().filter(|n| n.kind == NegativeKind::RandomWalk).collect();
//! assert_eq!(rw.len(), 1);
//! assert_eq!(mined.path(rw[0]), &[4, 3, 2]);
//! assert_eq!(mined.viewpoint_ids(rw[0]), vec!["e", "d", "c"]);
//! assert_eq!(mined.counts[0], [0, 1, 0]); // no other path to substitute, no interior to reorder
//! ```

use crate::error::{CoreError, Result};
use crate::graph::ScanGraph;
use crate::rng::{sample_distinct, shuffle, stream};
use crate::world::World;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};

#[path = "mining_walks.rs"]
mod walks;
pub use walks::{random_walks, WalkScratch, WALK_SEARCH_BUDGET};

/// Reorderings are enumerated exactly when there are at most this many distinct ones (always
/// the case for R2R's paths of at most 7 viewpoints); beyond it they are rejection-sampled.
const ENUMERATE_REORDERINGS_UP_TO: u128 = 5040;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum NegativeKind {
    PathSubstitution,
    RandomWalk,
    PartialReordering,
}

impl NegativeKind {
    pub const ALL: [NegativeKind; 3] = [
        NegativeKind::PathSubstitution,
        NegativeKind::RandomWalk,
        NegativeKind::PartialReordering,
    ];

    /// "ps", "rw" or "pr".
    pub fn as_str(self) -> &'static str {
        match self {
            NegativeKind::PathSubstitution => "ps",
            NegativeKind::RandomWalk => "rw",
            NegativeKind::PartialReordering => "pr",
        }
    }

    /// 0, 1 or 2: the output order and the column of `MinedNegatives::counts`.
    pub fn code(self) -> usize {
        self as usize
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct MiningConfig {
    /// Path-substitution negatives per positive.
    pub ps: usize,
    /// Random-walk negatives per positive.
    pub rw: usize,
    /// Partial-reordering negatives per positive.
    pub pr: usize,
    /// Geodesic metres between a random walk's far end and every reference viewpoint.
    pub min_distance: f64,
    pub seed: u64,
}

impl Default for MiningConfig {
    /// The paper's setting: 10 negatives, 4 PS / 3 RW / 3 PR, 5 m.
    fn default() -> Self {
        MiningConfig {
            ps: 4,
            rw: 3,
            pr: 3,
            min_distance: 5.0,
            seed: 0,
        }
    }
}

/// One mined negative; its path is `MinedNegatives::path(&negative)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Negative {
    /// Index of the positive in the input batch.
    pub positive: usize,
    pub kind: NegativeKind,
    start: usize,
    end: usize,
}

/// All negatives of a batch, their paths in one flat buffer (one allocation, not one per path).
#[derive(Debug)]
pub struct MinedNegatives<'w> {
    /// The scan graph of each positive.
    pub graphs: Vec<&'w ScanGraph>,
    /// Ordered by positive, then kind (PS, RW, PR).
    pub negatives: Vec<Negative>,
    /// Per positive, how many negatives of each kind came back (columns in `NegativeKind` order).
    pub counts: Vec<[usize; 3]>,
    viewpoints: Vec<usize>,
}

impl MinedNegatives<'_> {
    /// Viewpoint indices (in the positive's scan) of a negative's path.
    pub fn path(&self, negative: &Negative) -> &[usize] {
        &self.viewpoints[negative.start..negative.end]
    }

    /// The viewpoint ids of a negative's path.
    pub fn viewpoint_ids(&self, negative: &Negative) -> Vec<&str> {
        let graph = self.graphs[negative.positive];
        self.path(negative)
            .iter()
            .map(|&v| graph.viewpoints[v].as_str())
            .collect()
    }

    /// `(positive, kind, path)` for every negative, in output order.
    pub fn iter(&self) -> impl Iterator<Item = (usize, NegativeKind, &[usize])> + '_ {
        self.negatives
            .iter()
            .map(|n| (n.positive, n.kind, self.path(n)))
    }
}

/// A positive resolved to its graph and viewpoint indices.
struct Resolved<'w> {
    graph: &'w ScanGraph,
    path: Vec<usize>,
    /// Distinct reference sequences of this scan in the batch (shared by the scan's positives).
    group: usize,
    /// Position of this positive's own sequence in its group.
    own: usize,
}

/// What one positive yields: path-substitution sources (positive indices whose path is the
/// negative) and the random walks then reorderings, each `reference.len()` long, back to back.
struct PerPositive {
    substitutes: Vec<usize>,
    walks: usize,
    orders: usize,
    same_length: Vec<usize>,
}

/// Mines negatives for every positive `(scan, [viewpoint, ...])`, in parallel over positives:
/// on a local pool of `threads` threads when given, else on rayon's global pool.
///
/// Errors (before any mining): `UnknownScan`, `UnknownViewpoint`, `NotAnEdge` (a path with a
/// jump or a repeated viewpoint in a row) and `InvalidInput` (an empty path), each wrapped in
/// `InItem` labelled "positive {i}" for the first bad positive in batch order; `InvalidInput`
/// for a negative or NaN `min_distance` and for zero threads.
pub fn mine_negatives<'w>(
    world: &'w World,
    positives: &[(String, Vec<String>)],
    config: &MiningConfig,
    threads: Option<usize>,
) -> Result<MinedNegatives<'w>> {
    if !(config.min_distance.is_finite() && config.min_distance >= 0.0) {
        return Err(CoreError::InvalidInput(format!(
            "min_distance must be a finite number of metres >= 0, got {}",
            config.min_distance
        )));
    }
    let work = || -> Result<MinedNegatives<'w>> {
        let (resolved, groups) = resolve(world, positives)?;
        let per_positive = mine_all(&resolved, &groups, config);
        Ok(assemble(&resolved, per_positive))
    };
    match threads {
        None => work(),
        Some(0) => Err(CoreError::InvalidInput(
            "threads must be at least 1 (or None for the default pool)".into(),
        )),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| CoreError::InvalidInput(format!("cannot start {n} threads: {e}")))?
            .install(work),
    }
}

fn mine_all(
    resolved: &[Resolved<'_>],
    groups: &[Vec<usize>],
    config: &MiningConfig,
) -> Vec<PerPositive> {
    // Work in scan order so that consecutive positives share distance rows in cache; each
    // result depends on its positive only, so the order of work never changes the output.
    let mut order: Vec<usize> = (0..resolved.len()).collect();
    order.sort_by_key(|&i| (resolved[i].group, resolved[i].path[0]));
    let mined: Vec<PerPositive> = order
        .par_iter()
        .map_init(WalkScratch::default, |scratch, &i| {
            let p = &resolved[i];
            mine_one(i, p, &groups[p.group], config, scratch)
        })
        .collect();
    let mut by_positive: Vec<Option<PerPositive>> = (0..mined.len()).map(|_| None).collect();
    for (&i, result) in order.iter().zip(mined) {
        by_positive[i] = Some(result);
    }
    by_positive
        .into_iter()
        .map(|r| r.expect("every positive is mined once"))
        .collect()
}

fn assemble<'w>(resolved: &[Resolved<'w>], per_positive: Vec<PerPositive>) -> MinedNegatives<'w> {
    let total: usize = per_positive
        .iter()
        .map(|p| p.substitutes.len() + p.walks + p.orders)
        .sum();
    let mut negatives = Vec::with_capacity(total);
    let mut viewpoints = Vec::with_capacity(total * 7);
    let mut counts = Vec::with_capacity(per_positive.len());
    let mut push = |positive: usize, kind: NegativeKind, path: &[usize]| {
        let start = viewpoints.len();
        viewpoints.extend_from_slice(path);
        negatives.push(Negative {
            positive,
            kind,
            start,
            end: viewpoints.len(),
        });
    };
    for (i, mined) in per_positive.iter().enumerate() {
        counts.push([mined.substitutes.len(), mined.walks, mined.orders]);
        for &source in &mined.substitutes {
            push(i, NegativeKind::PathSubstitution, &resolved[source].path);
        }
        let length = resolved[i].path.len();
        for (k, path) in mined.same_length.chunks(length).enumerate() {
            let kind = if k < mined.walks {
                NegativeKind::RandomWalk
            } else {
                NegativeKind::PartialReordering
            };
            push(i, kind, path);
        }
    }
    MinedNegatives {
        graphs: resolved.iter().map(|p| p.graph).collect(),
        negatives,
        counts,
        viewpoints,
    }
}

/// Validates every positive (in parallel; the error is the first bad positive in batch order)
/// and groups the distinct sequences of each scan for path substitution. Group members are
/// positive indices of first occurrences, in batch order.
fn resolve<'w>(
    world: &'w World,
    positives: &[(String, Vec<String>)],
) -> Result<(Vec<Resolved<'w>>, Vec<Vec<usize>>)> {
    let checked: Vec<Result<(&ScanGraph, Vec<usize>)>> = positives
        .par_iter()
        .enumerate()
        .map(|(i, (scan, ids))| {
            resolve_one(world, scan, ids).map_err(|e| e.in_item(format!("positive {i}")))
        })
        .collect();
    let checked: Vec<(&ScanGraph, Vec<usize>)> = checked.into_iter().collect::<Result<_>>()?;
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut group_of_scan: HashMap<&str, usize> = HashMap::new();
    let mut slot_of_sequence: HashMap<(usize, &[usize]), usize> = HashMap::new();
    let mut placement = Vec::with_capacity(checked.len());
    for (i, ((scan, _), (_, path))) in positives.iter().zip(&checked).enumerate() {
        let group = *group_of_scan.entry(scan.as_str()).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        let own = *slot_of_sequence
            .entry((group, path.as_slice()))
            .or_insert_with(|| {
                groups[group].push(i);
                groups[group].len() - 1
            });
        placement.push((group, own));
    }
    let resolved = checked
        .into_iter()
        .zip(placement)
        .map(|((graph, path), (group, own))| Resolved {
            graph,
            path,
            group,
            own,
        })
        .collect();
    Ok((resolved, groups))
}

fn resolve_one<'w>(
    world: &'w World,
    scan: &str,
    ids: &[String],
) -> Result<(&'w ScanGraph, Vec<usize>)> {
    let graph = world.scan(scan)?;
    if ids.is_empty() {
        return Err(CoreError::InvalidInput(format!(
            "scan '{scan}': empty path"
        )));
    }
    let path = graph.indices_of(ids)?;
    for pair in path.windows(2) {
        if !graph.is_edge(pair[0], pair[1]) {
            return Err(CoreError::NotAnEdge {
                scan: scan.to_string(),
                from: graph.viewpoints[pair[0]].clone(),
                to: graph.viewpoints[pair[1]].clone(),
            });
        }
    }
    Ok((graph, path))
}

fn mine_one(
    index: usize,
    positive: &Resolved<'_>,
    group: &[usize],
    config: &MiningConfig,
    scratch: &mut WalkScratch,
) -> PerPositive {
    let rng_for = |kind: NegativeKind| stream(config.seed, 4 * index as u64 + kind.code() as u64);
    // Every other distinct sequence of the scan is a candidate: draw without replacement from
    // the group with the positive's own slot skipped.
    let others = group.len() - 1;
    let substitutes = sample_distinct(
        &mut rng_for(NegativeKind::PathSubstitution),
        others,
        config.ps.min(others),
    )
    .into_iter()
    .map(|k| group[if k >= positive.own { k + 1 } else { k }])
    .collect();
    let mut same_length = Vec::with_capacity((config.rw + config.pr) * positive.path.len());
    let walks = random_walks(
        positive.graph,
        &positive.path,
        config.rw,
        config.min_distance,
        &mut rng_for(NegativeKind::RandomWalk),
        scratch,
        &mut same_length,
    );
    let orders = partial_reorderings(
        &positive.path,
        config.pr,
        &mut rng_for(NegativeKind::PartialReordering),
        &mut same_length,
    );
    PerPositive {
        substitutes,
        walks,
        orders,
        same_length,
    }
}

/// Appends up to `wanted` distinct reorderings of the reference's interior (ends kept), none
/// equal to the reference order, to `out`; returns how many.
pub fn partial_reorderings(
    reference: &[usize],
    wanted: usize,
    rng: &mut ChaCha8Rng,
    out: &mut Vec<usize>,
) -> usize {
    if wanted == 0 || reference.len() < 4 {
        return 0;
    }
    let last = reference.len() - 1;
    let interior = &reference[1..last];
    let push = |out: &mut Vec<usize>, middle: &[usize]| {
        out.push(reference[0]);
        out.extend_from_slice(middle);
        out.push(reference[last]);
    };
    let distinct = distinct_permutations(interior);
    if distinct <= ENUMERATE_REORDERINGS_UP_TO.max(2 * wanted as u128) {
        // Exact: draw ranks among the other orders (lexicographic ranks with the reference's
        // own rank skipped) without replacement, and build each order from its rank.
        let others = (distinct - 1) as usize;
        let own = lexicographic_rank(interior);
        let mut sorted = interior.to_vec();
        sorted.sort_unstable();
        let picks = sample_distinct(rng, others, wanted.min(others));
        for &pick in &picks {
            let rank = if (pick as u128) < own { pick } else { pick + 1 };
            let at = out.len();
            out.extend_from_slice(reference);
            order_of_rank(&sorted, rank as u128, &mut out[at + 1..at + last]);
        }
        return picks.len();
    }
    // More than twice as many orders as wanted: a shuffle is new with probability > 1/2, so a
    // bounded number of attempts fails only with negligible probability.
    let mut seen: HashSet<Vec<usize>> = HashSet::new();
    seen.insert(interior.to_vec());
    let mut found = 0;
    let mut order = interior.to_vec();
    for _ in 0..(64 + 8 * wanted) {
        if found == wanted {
            break;
        }
        shuffle(rng, &mut order);
        if seen.insert(order.clone()) {
            push(out, &order);
            found += 1;
        }
    }
    found
}

/// Number of distinct orders of a multiset (saturating at `u128::MAX`).
fn distinct_permutations(items: &[usize]) -> u128 {
    let mut sorted = items.to_vec();
    sorted.sort_unstable();
    // multinomial coefficient built as a product of binomials, each step exact in u128
    let mut total: u128 = 1;
    let mut placed: u128 = 0;
    let mut run: u128 = 0;
    for (k, &x) in sorted.iter().enumerate() {
        run = if k > 0 && sorted[k - 1] == x {
            run + 1
        } else {
            1
        };
        placed += 1;
        total = match total.checked_mul(placed) {
            Some(t) => t / run,
            None => return u128::MAX,
        };
    }
    total
}

/// Rank of `items` among the distinct orders of its multiset, in lexicographic order.
fn lexicographic_rank(items: &[usize]) -> u128 {
    let mut remaining = items.to_vec();
    remaining.sort_unstable();
    let mut orders = distinct_permutations(items);
    let mut rank = 0;
    for &x in items {
        // every order that puts a smaller distinct value here comes first
        let mut k = 0;
        loop {
            let (value, copies) = run_at(&remaining, k);
            let with_value_first = orders * copies as u128 / remaining.len() as u128;
            if value == x {
                orders = with_value_first;
                break;
            }
            rank += with_value_first;
            k += copies;
        }
        remaining.remove(k);
    }
    rank
}

/// Writes the order of lexicographic rank `rank` of the multiset `sorted` (ascending) into
/// `order` (same length).
fn order_of_rank(sorted: &[usize], mut rank: u128, order: &mut [usize]) {
    let mut remaining = sorted.to_vec();
    let mut orders = distinct_permutations(sorted);
    for slot in order.iter_mut() {
        let mut k = 0;
        loop {
            let (_, copies) = run_at(&remaining, k);
            // orders that start with this value: n! / prod(m!) scaled by m / n
            let with_value_first = orders * copies as u128 / remaining.len() as u128;
            if rank < with_value_first {
                orders = with_value_first;
                break;
            }
            rank -= with_value_first;
            k += copies;
        }
        *slot = remaining.remove(k);
    }
}

/// The value at `k` of a sorted slice and how many copies of it start there.
fn run_at(sorted: &[usize], k: usize) -> (usize, usize) {
    let value = sorted[k];
    let copies = sorted[k..].iter().take_while(|&&v| v == value).count();
    (value, copies)
}

#[cfg(test)]
#[path = "mining_tests.rs"]
mod tests;
