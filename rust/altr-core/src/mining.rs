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
//! says how many. No positive gets more than `MAX_NEGATIVES_PER_KIND` of one kind, so that a
//! huge request (`rw = 10^12`) returns what can feasibly be mined instead of exhausting memory
//! or enumerating every walk of a scan. Work is bounded on every graph: the random-walk search is a randomised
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
use crate::rng::{sample_distinct, stream};
use crate::world::World;
use rayon::prelude::*;
use std::collections::HashMap;
#[cfg(test)]
use std::collections::HashSet; // for the tests, which glob-import this module

#[path = "mining_reorder.rs"]
mod reorder;
#[path = "mining_walks.rs"]
mod walks;
pub use reorder::partial_reorderings;
#[cfg(test)]
use reorder::{distinct_permutations, lexicographic_rank, order_of_rank};
pub use walks::{random_walks, WalkScratch, WalkTables, WALK_SEARCH_BUDGET};

/// The most negatives of one kind one positive can get (asking for more returns this many at
/// most). Far above any training setting (the paper uses 3 or 4), low enough that the output
/// of a whole batch fits in memory and the random-walk searches end in reasonable time.
pub const MAX_NEGATIVES_PER_KIND: usize = 1000;

/// The most threads `mine_negatives` starts on a local pool: 8 per available core, and at least
/// 256. Far more buys nothing and starting them takes minutes (100,000 threads).
pub fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    cores.saturating_mul(8).max(256)
}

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
    /// Which of `MinedNegatives::buffers` holds the path, and where.
    buffer: u32,
    start: usize,
    end: usize,
}

/// All negatives of a batch. Paths live in a few flat buffers (not one allocation per path):
/// the first holds the batch's reference paths (path substitutions point into it), the others
/// the walks and reorderings mined by each parallel chunk of work.
#[derive(Debug)]
pub struct MinedNegatives<'w> {
    /// The scan graph of each positive.
    pub graphs: Vec<&'w ScanGraph>,
    /// Ordered by positive, then kind (PS, RW, PR).
    pub negatives: Vec<Negative>,
    /// Per positive, how many negatives of each kind came back (columns in `NegativeKind` order).
    pub counts: Vec<[usize; 3]>,
    /// Expansions spent by all random-walk searches (see [`WalkScratch::expansions`]); the same
    /// for any thread count, and at most `(min(rw, MAX_NEGATIVES_PER_KIND) + 2) *
    /// WALK_SEARCH_BUDGET` per positive (one search per walk found, one failed search per
    /// direction).
    pub walk_expansions: u64,
    buffers: Vec<Vec<usize>>,
}

impl MinedNegatives<'_> {
    /// Viewpoint indices (in the positive's scan) of a negative's path.
    pub fn path(&self, negative: &Negative) -> &[usize] {
        &self.buffers[negative.buffer as usize][negative.start..negative.end]
    }

    /// The viewpoint ids of a negative's path.
    pub fn viewpoint_ids(&self, negative: &Negative) -> Vec<&str> {
        let graph = self.graphs[negative.positive];
        self.path(negative)
            .iter()
            .map(|&v| graph.viewpoints()[v].as_str())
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

/// Positives mined per parallel work item: small enough to balance two threads, large enough
/// that each item's buffers are reused many times.
const POSITIVES_PER_CHUNK: usize = 64;

/// What one chunk of positives yields, in the chunk's order.
#[derive(Default)]
struct ChunkOutput {
    /// Per positive: its index, its counts per kind, and where its path-substitution sources
    /// start in `substitutes` and its walks then reorderings in `paths`.
    positives: Vec<(usize, [usize; 3], usize, usize)>,
    /// Positive indices whose reference path is a path-substitution negative.
    substitutes: Vec<usize>,
    /// Walks and reorderings, each as long as its positive's reference, back to back.
    paths: Vec<usize>,
    /// Random-walk search expansions spent on this chunk.
    walk_expansions: u64,
}

/// Mines negatives for every positive `(scan, [viewpoint, ...])` (ids as `String` or `&str`,
/// sequences as `Vec` or slices), in parallel over positives:
/// on a local pool of `threads` threads when given, else on rayon's global pool.
///
/// Errors (before any mining): `UnknownScan`, `UnknownViewpoint`, `NotAnEdge` (a path with a
/// jump or a repeated viewpoint in a row) and `InvalidInput` (an empty path), each wrapped in
/// `InItem` labelled "positive {i}" for the first bad positive in batch order; `InvalidInput`
/// for a negative or NaN `min_distance` and for zero threads or more than `max_threads()`.
pub fn mine_negatives<'w, S, P>(
    world: &'w World,
    positives: &[(S, P)],
    config: &MiningConfig,
    threads: Option<usize>,
) -> Result<MinedNegatives<'w>>
where
    S: AsRef<str> + Sync,
    P: AsRef<[S]> + Sync,
{
    if !(config.min_distance.is_finite() && config.min_distance >= 0.0) {
        return Err(CoreError::InvalidInput(format!(
            "min_distance must be a finite number of metres >= 0, got {}",
            config.min_distance
        )));
    }
    let work = || -> Result<MinedNegatives<'w>> {
        let (resolved, groups) = resolve(world, positives)?;
        let chunks = mine_all(&resolved, &groups, config);
        Ok(assemble(&resolved, chunks))
    };
    match threads {
        None => work(),
        Some(0) => Err(CoreError::InvalidInput(
            "threads must be at least 1 (or None for the default pool), got 0".into(),
        )),
        Some(n) if n > max_threads() => Err(CoreError::InvalidInput(format!(
            "threads must be at most {} (8 per available core, at least 256), got {n}",
            max_threads()
        ))),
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
) -> Vec<ChunkOutput> {
    // Bitset tables of each scan for the random walks (built once, shared by its positives).
    let tables: Vec<WalkTables> = if config.rw == 0 {
        Vec::new()
    } else {
        groups
            .par_iter()
            .map(|group| {
                let paths = group.iter().map(|&i| resolved[i].path.as_slice());
                WalkTables::new(resolved[group[0]].graph, config.min_distance, paths)
            })
            .collect()
    };
    // Work in scan order so that consecutive positives share tables in cache; each result
    // depends on its positive only, so the order of work never changes the output.
    let mut order: Vec<usize> = (0..resolved.len()).collect();
    order.sort_by_key(|&i| (resolved[i].group, resolved[i].path[0]));
    order
        .par_chunks(POSITIVES_PER_CHUNK)
        .map_init(WalkScratch::default, |scratch, chunk| {
            let mut output = ChunkOutput::default();
            let expansions_before = scratch.expansions();
            for &i in chunk {
                let p = &resolved[i];
                let walk_tables = tables.get(p.group);
                mine_one(
                    i,
                    p,
                    &groups[p.group],
                    config,
                    walk_tables,
                    scratch,
                    &mut output,
                );
            }
            output.walk_expansions = scratch.expansions() - expansions_before;
            output
        })
        .collect()
}

/// Lays the chunks' negatives out in positive order; the paths stay where they were mined.
fn assemble<'w>(resolved: &[Resolved<'w>], chunks: Vec<ChunkOutput>) -> MinedNegatives<'w> {
    let mut references = Vec::with_capacity(resolved.iter().map(|p| p.path.len()).sum());
    let reference_at: Vec<usize> = resolved
        .iter()
        .map(|p| {
            references.extend_from_slice(&p.path);
            references.len() - p.path.len()
        })
        .collect();
    let mut located = vec![(0, 0); resolved.len()];
    for (c, chunk) in chunks.iter().enumerate() {
        for (k, record) in chunk.positives.iter().enumerate() {
            located[record.0] = (c, k);
        }
    }
    let total: usize = chunks
        .iter()
        .flat_map(|c| &c.positives)
        .map(|(_, counts, _, _)| counts.iter().sum::<usize>())
        .sum();
    let mut negatives = Vec::with_capacity(total);
    let mut counts = Vec::with_capacity(resolved.len());
    for (i, &(c, k)) in located.iter().enumerate() {
        let chunk = &chunks[c];
        let (_, mined, substitutes_at, paths_at) = chunk.positives[k];
        counts.push(mined);
        for &source in &chunk.substitutes[substitutes_at..substitutes_at + mined[0]] {
            negatives.push(Negative {
                positive: i,
                kind: NegativeKind::PathSubstitution,
                buffer: 0,
                start: reference_at[source],
                end: reference_at[source] + resolved[source].path.len(),
            });
        }
        let length = resolved[i].path.len();
        for k in 0..mined[1] + mined[2] {
            let kind = if k < mined[1] {
                NegativeKind::RandomWalk
            } else {
                NegativeKind::PartialReordering
            };
            let start = paths_at + k * length;
            negatives.push(Negative {
                positive: i,
                kind,
                buffer: u32::try_from(c + 1).expect("fewer than 2^32 chunks"),
                start,
                end: start + length,
            });
        }
    }
    let walk_expansions = chunks.iter().map(|c| c.walk_expansions).sum();
    let mut buffers = Vec::with_capacity(chunks.len() + 1);
    buffers.push(references);
    buffers.extend(chunks.into_iter().map(|c| c.paths));
    MinedNegatives {
        graphs: resolved.iter().map(|p| p.graph).collect(),
        negatives,
        counts,
        walk_expansions,
        buffers,
    }
}

/// Validates every positive (in parallel; the error is the first bad positive in batch order)
/// and groups the distinct sequences of each scan for path substitution. Group members are
/// positive indices of first occurrences, in batch order.
fn resolve<'w, S, P>(
    world: &'w World,
    positives: &[(S, P)],
) -> Result<(Vec<Resolved<'w>>, Vec<Vec<usize>>)>
where
    S: AsRef<str> + Sync,
    P: AsRef<[S]> + Sync,
{
    let checked: Vec<Result<(&ScanGraph, Vec<usize>)>> = positives
        .par_iter()
        .enumerate()
        .map(|(i, (scan, ids))| {
            resolve_one(world, scan.as_ref(), ids.as_ref())
                .map_err(|e| e.in_item(format!("positive {i}")))
        })
        .collect();
    let checked: Vec<(&ScanGraph, Vec<usize>)> = checked.into_iter().collect::<Result<_>>()?;
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut group_of_scan: HashMap<&str, usize> = HashMap::new();
    let mut slot_of_sequence: HashMap<(usize, &[usize]), usize> = HashMap::new();
    let mut placement = Vec::with_capacity(checked.len());
    for (i, ((scan, _), (_, path))) in positives.iter().zip(&checked).enumerate() {
        let group = *group_of_scan.entry(scan.as_ref()).or_insert_with(|| {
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

fn resolve_one<'w, S: AsRef<str>>(
    world: &'w World,
    scan: &str,
    ids: &[S],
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
            return Err(graph.not_an_edge(pair[0], pair[1]));
        }
    }
    Ok((graph, path))
}

/// Mines one positive into `output` (`tables`: its scan's, `None` when no walks are wanted).
fn mine_one(
    index: usize,
    positive: &Resolved<'_>,
    group: &[usize],
    config: &MiningConfig,
    tables: Option<&WalkTables>,
    scratch: &mut WalkScratch,
    output: &mut ChunkOutput,
) {
    let rng_for = |kind: NegativeKind| stream(config.seed, 4 * index as u64 + kind.code() as u64);
    let substitutes_at = output.substitutes.len();
    let paths_at = output.paths.len();
    // Every other distinct sequence of the scan is a candidate: draw without replacement from
    // the group with the positive's own slot skipped.
    let others = group.len() - 1;
    let picks = sample_distinct(
        &mut rng_for(NegativeKind::PathSubstitution),
        others,
        config.ps.min(others).min(MAX_NEGATIVES_PER_KIND),
    );
    output.substitutes.extend(
        picks
            .iter()
            .map(|&k| group[if k >= positive.own { k + 1 } else { k }]),
    );
    let walks = match tables {
        Some(tables) => random_walks(
            tables,
            &positive.path,
            config.rw,
            &mut rng_for(NegativeKind::RandomWalk),
            scratch,
            &mut output.paths,
        ),
        None => 0,
    };
    let orders = partial_reorderings(
        &positive.path,
        config.pr,
        &mut rng_for(NegativeKind::PartialReordering),
        &mut output.paths,
    );
    output.positives.push((
        index,
        [picks.len(), walks, orders],
        substitutes_at,
        paths_at,
    ));
}

#[cfg(test)]
#[path = "mining_tests.rs"]
mod tests;
