//! Tests of `mining`: every guarantee, checked against brute-force counts on random graphs.

use super::*;
use proptest::prelude::*;

/// Advances to the next lexicographic order (duplicates handled); false after the last.
fn next_permutation(items: &mut [usize]) -> bool {
    let n = items.len();
    if n < 2 {
        return false;
    }
    let mut i = n - 1;
    while i > 0 && items[i - 1] >= items[i] {
        i -= 1;
    }
    if i == 0 {
        return false;
    }
    let mut j = n - 1;
    while items[j] <= items[i - 1] {
        j -= 1;
    }
    items.swap(i - 1, j);
    items[i..].reverse();
    true
}

fn ids(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// A world with one scan built from positions and edges; viewpoints are "v0", "v1", ...
fn world_of(scan: &str, positions: Vec<[f64; 3]>, edges: &[(usize, usize)]) -> World {
    let names = (0..positions.len()).map(|i| format!("v{i}")).collect();
    World::from_scans(vec![
        ScanGraph::from_parts(scan, names, positions, edges).unwrap()
    ])
    .unwrap()
}

/// A w x h grid with `spacing` metres between 4-neighbours, scan "grid".
fn grid(w: usize, h: usize, spacing: f64) -> World {
    let mut positions = Vec::new();
    let mut edges = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            positions.push([x as f64 * spacing, y as f64 * spacing, 0.0]);
            if x + 1 < w {
                edges.push((i, i + 1));
            }
            if y + 1 < h {
                edges.push((i, i + w));
            }
        }
    }
    world_of("grid", positions, &edges)
}

fn positive(scan: &str, path: &[usize]) -> (String, Vec<String>) {
    (
        scan.to_string(),
        path.iter().map(|i| format!("v{i}")).collect(),
    )
}

/// `(positive, kind, path)` of every negative, owned, in output order.
fn owned(mined: &MinedNegatives<'_>) -> Vec<(usize, NegativeKind, Vec<usize>)> {
    mined.iter().map(|(i, k, p)| (i, k, p.to_vec())).collect()
}

/// Every guarantee of the module docs; returns one message per violation.
fn violations(
    world: &World,
    positives: &[(String, Vec<String>)],
    config: &MiningConfig,
    mined: &MinedNegatives<'_>,
) -> Vec<String> {
    let mut problems = Vec::new();
    let mut previous: Option<(usize, NegativeKind)> = None;
    let mut seen: HashSet<(usize, NegativeKind, Vec<usize>)> = HashSet::new();
    let mut counted = vec![[0usize; 3]; positives.len()];
    for neg in owned(mined) {
        let key = (neg.0, neg.1);
        if previous.is_some_and(|p| p > key) {
            problems.push(format!("out of order: {key:?} after {previous:?}"));
        }
        previous = Some(key);
        counted[neg.0][neg.1.code()] += 1;
        if !seen.insert(neg.clone()) {
            problems.push(format!("duplicate {neg:?}"));
        }
        let (scan, _) = &positives[neg.0];
        let g = world.scan(scan).unwrap();
        let reference = g.indices_of(&positives[neg.0].1).unwrap();
        let path = &neg.2;
        match neg.1 {
            NegativeKind::PathSubstitution => {
                let is_batch_path = positives
                    .iter()
                    .any(|(s, p)| s == scan && g.indices_of(p).unwrap() == *path);
                if !is_batch_path || *path == reference {
                    problems.push(format!("bad PS {neg:?}"));
                }
            }
            NegativeKind::RandomWalk => {
                let walk_ok = path.len() == reference.len()
                    && path.windows(2).all(|w| g.is_edge(w[0], w[1]))
                    && path.iter().collect::<HashSet<_>>().len() == path.len();
                let far = |v: usize| {
                    reference
                        .iter()
                        .all(|&u| g.distance(u, v) >= config.min_distance)
                };
                let anchored = (path[0] == reference[0] && far(*path.last().unwrap()))
                    || (path.last() == reference.last() && far(path[0]));
                if !walk_ok || !anchored {
                    problems.push(format!("bad RW {neg:?} for {reference:?}"));
                }
            }
            NegativeKind::PartialReordering => {
                let mut a = path.clone();
                let mut b = reference.clone();
                a.sort_unstable();
                b.sort_unstable();
                let ok = reference.len() >= 4
                    && path.len() == reference.len()
                    && path[0] == reference[0]
                    && path.last() == reference.last()
                    && a == b
                    && *path != reference;
                if !ok {
                    problems.push(format!("bad PR {neg:?} for {reference:?}"));
                }
            }
        }
    }
    if counted != mined.counts {
        problems.push("counts do not match the negatives".into());
    }
    for c in &mined.counts {
        if c[0] > config.ps || c[1] > config.rw || c[2] > config.pr {
            problems.push(format!("more than asked: {c:?}"));
        }
    }
    problems
}

/// How many negatives of each kind exist at all for positive `i` (brute force).
fn available(
    world: &World,
    positives: &[(String, Vec<String>)],
    i: usize,
    min_distance: f64,
) -> [usize; 3] {
    let (scan, names) = &positives[i];
    let g = world.scan(scan).unwrap();
    let reference = g.indices_of(names).unwrap();
    let ps: HashSet<Vec<usize>> = positives
        .iter()
        .filter(|(s, _)| s == scan)
        .map(|(_, p)| g.indices_of(p).unwrap())
        .filter(|p| *p != reference)
        .collect();
    // every self-avoiding walk with the reference's edge count, anchored as required
    let far = |v: usize| reference.iter().all(|&u| g.distance(u, v) >= min_distance);
    let mut walks = HashSet::new();
    let mut stack: Vec<Vec<usize>> = (0..g.len()).map(|v| vec![v]).collect();
    while let Some(w) = stack.pop() {
        if w.len() == reference.len() {
            let anchored = (w[0] == reference[0] && far(*w.last().unwrap()))
                || (w.last() == reference.last() && far(w[0]));
            if anchored && w != reference {
                walks.insert(w);
            }
            continue;
        }
        for &(n, _) in &g.adjacency()[*w.last().unwrap()] {
            if !w.contains(&n) {
                let mut longer = w.clone();
                longer.push(n);
                stack.push(longer);
            }
        }
    }
    let pr = if reference.len() >= 4 {
        distinct_permutations(&reference[1..reference.len() - 1]) as usize - 1
    } else {
        0
    };
    [ps.len(), walks.len(), pr]
}

#[test]
fn seeded_output_is_pinned() {
    // 4 x 2 grid, 3 m spacing; changing any random choice changes this list.
    let world = grid(4, 2, 3.0);
    let positives = vec![
        positive("grid", &[0, 1, 2, 3]),
        positive("grid", &[4, 5, 6]),
        positive("grid", &[7, 3, 2, 6, 5]),
    ];
    let config = MiningConfig {
        seed: 11,
        ..MiningConfig::default()
    };
    let mined = mine_negatives(&world, &positives, &config, Some(1)).unwrap();
    let got: Vec<(usize, &str, Vec<usize>)> = mined
        .negatives
        .iter()
        .map(|n| (n.positive, n.kind.as_str(), mined.path(n).to_vec()))
        .collect();
    assert!(violations(&world, &positives, &config, &mined).is_empty());
    let pinned: Vec<(usize, &str, Vec<usize>)> = PINNED
        .to_vec()
        .into_iter()
        .map(|(p, k, v)| (p, k, v.to_vec()))
        .collect();
    assert_eq!(got, pinned);
}

const PINNED: &[(usize, &str, &[usize])] = &[
    (0, "ps", &[4, 5, 6]),
    (0, "ps", &[7, 3, 2, 6, 5]),
    (0, "pr", &[0, 2, 1, 3]),
    (1, "ps", &[7, 3, 2, 6, 5]),
    (1, "ps", &[0, 1, 2, 3]),
    (1, "rw", &[3, 7, 6]),
    (1, "rw", &[3, 2, 6]),
    (2, "ps", &[4, 5, 6]),
    (2, "ps", &[0, 1, 2, 3]),
    (2, "rw", &[7, 6, 2, 1, 0]),
    (2, "rw", &[0, 1, 2, 6, 5]),
    (2, "rw", &[7, 3, 2, 1, 0]),
    (2, "pr", &[7, 3, 6, 2, 5]),
    (2, "pr", &[7, 2, 3, 6, 5]),
    (2, "pr", &[7, 2, 6, 3, 5]),
];

#[test]
fn thread_count_does_not_change_the_output() {
    let world = grid(6, 5, 2.0);
    let positives: Vec<_> = (0..40)
        .map(|i| {
            let row = i % 5;
            let start = row * 6 + (i % 3);
            positive("grid", &[start, start + 1, start + 2, start + 3])
        })
        .collect();
    let config = MiningConfig {
        seed: 3,
        ..MiningConfig::default()
    };
    let runs: Vec<_> = [1, 2, 4]
        .iter()
        .map(|&t| owned(&mine_negatives(&world, &positives, &config, Some(t)).unwrap()))
        .collect();
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0], runs[2]);
    let global = mine_negatives(&world, &positives, &config, None).unwrap();
    assert_eq!(runs[0], owned(&global));
}

#[test]
fn different_seeds_give_different_negatives() {
    let world = grid(6, 5, 2.0);
    let positives = vec![
        positive("grid", &[0, 1, 2, 3, 9]),
        positive("grid", &[14, 15, 16]),
    ];
    let mine = |seed| {
        let config = MiningConfig {
            seed,
            ..MiningConfig::default()
        };
        owned(&mine_negatives(&world, &positives, &config, None).unwrap())
    };
    assert_ne!(mine(0), mine(1));
    assert_eq!(mine(5), mine(5));
}

#[test]
fn a_generous_graph_gives_full_counts() {
    let world = grid(8, 8, 2.0);
    let positives: Vec<_> = (0..6)
        .map(|r| positive("grid", &[8 * r, 8 * r + 1, 8 * r + 2, 8 * r + 3, 8 * r + 4]))
        .collect();
    let config = MiningConfig::default();
    let mined = mine_negatives(&world, &positives, &config, None).unwrap();
    assert!(violations(&world, &positives, &config, &mined).is_empty());
    assert!(
        mined.counts.iter().all(|c| *c == [4, 3, 3]),
        "{:?}",
        mined.counts
    );
}

#[test]
fn counts_of_one_kind_leave_the_other_kinds_unchanged() {
    let world = grid(6, 6, 2.0);
    let positives: Vec<_> = (0..5)
        .map(|r| positive("grid", &[6 * r, 6 * r + 1, 6 * r + 2, 6 * r + 3]))
        .collect();
    let kinds_only = |config: MiningConfig, kind: NegativeKind| {
        owned(&mine_negatives(&world, &positives, &config, None).unwrap())
            .into_iter()
            .filter(|n| n.1 == kind)
            .collect::<Vec<_>>()
    };
    let base = MiningConfig::default();
    let no_ps = MiningConfig {
        ps: 0,
        ..base.clone()
    };
    assert_eq!(
        kinds_only(base.clone(), NegativeKind::RandomWalk),
        kinds_only(no_ps, NegativeKind::RandomWalk)
    );
}

#[test]
fn tiny_scans_give_fewer_negatives_not_violations() {
    // a two-viewpoint scan: nothing is 5 m away, no interior, one path
    let world = world_of("pair", vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], &[(0, 1)]);
    let positives = vec![positive("pair", &[0, 1]), positive("pair", &[0])];
    let config = MiningConfig::default();
    let mined = mine_negatives(&world, &positives, &config, None).unwrap();
    assert!(violations(&world, &positives, &config, &mined).is_empty());
    // each may substitute the other, nothing else is possible
    assert_eq!(mined.counts, vec![[1, 0, 0], [1, 0, 0]]);
}

#[test]
fn impossible_walks_are_pruned_before_any_expansion() {
    // A complete graph of 40 viewpoints all within 2 m: no viewpoint is ever 5 m away.
    let n = 40;
    let positions: Vec<[f64; 3]> = (0..n)
        .map(|i| [(i as f64 * 0.7).cos(), (i as f64 * 0.7).sin(), 0.0])
        .collect();
    let edges: Vec<(usize, usize)> = (0..n)
        .flat_map(|a| ((a + 1)..n).map(move |b| (a, b)))
        .collect();
    let world = world_of("dense", positions, &edges);
    let positives: Vec<_> = (0..20)
        .map(|i| positive("dense", &(i..i + 12).collect::<Vec<_>>()))
        .collect();
    let mined = mine_negatives(&world, &positives, &MiningConfig::default(), None).unwrap();
    assert!(mined.counts.iter().all(|c| c[1] == 0));
    // The hop-count pruning sees that no far viewpoint exists: not one viewpoint is ever
    // pushed, so the work is independent of the millions of walks the graph has.
    assert_eq!(mined.walk_expansions, 0);
}

#[test]
fn search_budget_bounds_hard_instances() {
    // A complete bipartite graph (sides A and B) near the origin plus two far viewpoints on
    // side B. The reference has an even number of edges, so every walk from either of its
    // ends stops on side A and can never end far away -- but the hop-count pruning cannot see
    // parity, so only the expansion budget stops an enumeration of millions of walks.
    let side = 8;
    let mut positions: Vec<[f64; 3]> = (0..2 * side)
        .map(|i| [(i as f64).cos() * 0.5, (i as f64).sin() * 0.5, 0.0])
        .collect();
    positions.push([20.0, 0.0, 0.0]);
    positions.push([0.0, 20.0, 0.0]);
    let b_side: Vec<usize> = (side..2 * side + 2).collect();
    let edges: Vec<(usize, usize)> = (0..side)
        .flat_map(|a| b_side.iter().map(move |&b| (a, b)))
        .collect();
    let world = world_of("bipartite", positions, &edges);
    let positives = vec![positive("bipartite", &[0, 8, 1, 9, 2, 10, 3, 11, 4]); 10];
    let config = MiningConfig::default();
    let mined = mine_negatives(&world, &positives, &config, Some(1)).unwrap();
    assert!(mined.counts.iter().all(|c| c[1] == 0));
    // Each positive searches both directions once, and each search stops exactly when the
    // budget is spent (not earlier, which would mean the instance is not hard; not later,
    // which would mean the budget does not bound it).
    let budget = WALK_SEARCH_BUDGET as u64;
    assert_eq!(mined.walk_expansions, 2 * budget * positives.len() as u64);
    // The documented bound holds, and the count does not depend on the thread count.
    assert!(mined.walk_expansions <= (config.rw as u64 + 2) * budget * positives.len() as u64);
    let threaded = mine_negatives(&world, &positives, &config, Some(3)).unwrap();
    assert_eq!(threaded.walk_expansions, mined.walk_expansions);
}

/// A path through every viewpoint of the w-wide grid, row by row, alternating direction.
fn snake(w: usize, length: usize) -> Vec<usize> {
    (0..length)
        .map(|k| {
            let (row, col) = (k / w, k % w);
            row * w + if row % 2 == 0 { col } else { w - 1 - col }
        })
        .collect()
}

#[test]
fn huge_counts_return_at_most_the_cap_without_exhausting_memory() {
    // Reorderings of a 14-viewpoint interior (8.7e10 orders) used to be drawn exactly into one
    // allocation of `pr` slots, and 28 interior viewpoints ran `8 * pr` shuffles.
    let world = grid(8, 8, 2.0);
    let positives = vec![
        positive("grid", &snake(8, 16)),
        positive("grid", &snake(8, 30)),
        positive("grid", &[0, 1, 2, 3, 11]),
        positive("grid", &[9, 10]),
    ];
    let config = MiningConfig {
        ps: usize::MAX,
        rw: usize::MAX,
        pr: usize::MAX,
        ..MiningConfig::default()
    };
    let mined = mine_negatives(&world, &positives, &config, None).unwrap();
    let cap = MAX_NEGATIVES_PER_KIND;
    assert_eq!(mined.counts[0][0], 3, "every other path substitutes");
    assert_eq!(mined.counts[0][2], cap, "more orders than the cap");
    assert_eq!(mined.counts[1][2], cap);
    assert_eq!(mined.counts[2][2], 5, "3! - 1 orders");
    assert!(mined.counts.iter().all(|c| c.iter().all(|&k| k <= cap)));
    // 15 edges from a grid corner: far more self-avoiding walks than the cap
    assert_eq!(mined.counts[0][1], cap);
    assert!(violations(&world, &positives, &config, &mined).is_empty());
}

#[test]
fn many_walks_are_the_first_few_walks_extended() {
    // Asking for more walks than are compared linearly (they are then deduplicated by hash
    // sets) keeps the walks a smaller request gets, so the switch changes no output.
    let world = grid(8, 8, 2.0);
    let positives = vec![
        positive("grid", &snake(8, 9)),
        positive("grid", &[0, 1, 2, 10]),
    ];
    let walks = |rw: usize| {
        let config = MiningConfig {
            ps: 0,
            rw,
            pr: 0,
            seed: 3,
            ..MiningConfig::default()
        };
        let mined = mine_negatives(&world, &positives, &config, Some(1)).unwrap();
        assert!(violations(&world, &positives, &config, &mined).is_empty());
        owned(&mined)
    };
    let many = walks(200);
    for rw in [1, 5, 16] {
        let few = walks(rw);
        let prefix: Vec<_> = (0..positives.len())
            .flat_map(|i| many.iter().filter(move |n| n.0 == i).take(rw))
            .cloned()
            .collect();
        assert_eq!(few, prefix, "rw = {rw}");
    }
    assert!(many.iter().filter(|n| n.0 == 0).count() > 100);
}

#[test]
fn absurd_thread_counts_are_rejected_naming_the_value() {
    // 100,000 threads used to be started (minutes); zero is rejected too
    let world = grid(3, 3, 3.0);
    let positives = [positive("grid", &[0, 1])];
    let config = MiningConfig::default();
    for threads in [0, 100_000, max_threads() + 1] {
        let message = mine_negatives(&world, &positives, &config, Some(threads))
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("threads") && message.contains(&threads.to_string()),
            "{message}"
        );
    }
    assert!(mine_negatives(&world, &positives, &config, Some(max_threads().min(64))).is_ok());
}

#[test]
fn bad_inputs_name_the_culprit() {
    let world = grid(3, 3, 3.0);
    let cfg = MiningConfig::default();
    let err = |positives: Vec<(String, Vec<String>)>| {
        mine_negatives(&world, &positives, &cfg, None)
            .unwrap_err()
            .to_string()
    };
    assert!(err(vec![("nope".into(), ids(&["v0"]))]).contains("'nope'"));
    assert!(err(vec![("grid".into(), ids(&["v0", "zz"]))]).contains("'zz'"));
    assert!(err(vec![positive("grid", &[0, 1]), ("grid".into(), vec![])]).contains("positive 1"));
    let jump = err(vec![positive("grid", &[0, 2])]);
    assert!(jump.contains("'v0' -> 'v2'"), "{jump}");
    let stay = err(vec![positive("grid", &[0, 0, 1])]);
    assert!(stay.contains("'v0' -> 'v0'"), "{stay}");
    let nan = MiningConfig {
        min_distance: f64::NAN,
        ..MiningConfig::default()
    };
    assert!(
        mine_negatives(&world, &[positive("grid", &[0])], &nan, None)
            .unwrap_err()
            .to_string()
            .contains("min_distance")
    );
    assert!(
        mine_negatives(&world, &[positive("grid", &[0])], &cfg, Some(0))
            .unwrap_err()
            .to_string()
            .contains("threads")
    );
}

#[test]
fn multiset_permutations_are_counted_and_enumerated() {
    assert_eq!(distinct_permutations(&[1, 2, 3]), 6);
    assert_eq!(distinct_permutations(&[1, 2, 1]), 3);
    assert_eq!(distinct_permutations(&[4, 4, 4, 4]), 1);
    assert_eq!(
        distinct_permutations(&(0..40).collect::<Vec<_>>()),
        u128::MAX
    );
    let mut items = vec![1, 1, 2, 3];
    let mut all = vec![items.clone()];
    while next_permutation(&mut items) {
        all.push(items.clone());
    }
    assert_eq!(all.len(), 12);
    assert_eq!(all.iter().collect::<HashSet<_>>().len(), 12);
}

#[test]
fn ranks_and_orders_are_inverse_in_lexicographic_order() {
    for items in [
        vec![1, 2, 3, 4],
        vec![1, 1, 2, 3],
        vec![2, 2, 2],
        vec![5, 1, 5, 1, 3],
    ] {
        let mut order = items.clone();
        order.sort_unstable();
        let sorted = order.clone();
        let mut rank = 0u128;
        loop {
            assert_eq!(lexicographic_rank(&order), rank);
            let mut built = vec![0; order.len()];
            order_of_rank(&sorted, rank, &mut built);
            assert_eq!(built, order);
            rank += 1;
            if !next_permutation(&mut order) {
                break;
            }
        }
        assert_eq!(rank, distinct_permutations(&items));
    }
}

#[test]
fn long_interiors_are_rejection_sampled_distinct() {
    let reference: Vec<usize> = (0..12).collect();
    let mut rng = stream(0, 0);
    let mut flat = Vec::new();
    assert_eq!(partial_reorderings(&reference, 50, &mut rng, &mut flat), 50);
    let found: Vec<&[usize]> = flat.chunks(12).collect();
    assert_eq!(found.len(), 50);
    assert_eq!(found.iter().collect::<HashSet<_>>().len(), 50);
    assert!(found
        .iter()
        .all(|p| p[0] == 0 && p[11] == 11 && *p != reference.as_slice()));
}

/// Random graphs of up to 8 viewpoints in a 12 m square and a batch of walks on them.
fn graph_and_batch() -> impl Strategy<Value = (World, Vec<(String, Vec<String>)>)> {
    (2usize..9)
        .prop_flat_map(|n| {
            (
                proptest::collection::vec((0.0f64..12.0, 0.0f64..12.0), n),
                proptest::collection::vec(proptest::bool::weighted(0.45), n * (n - 1) / 2),
                proptest::collection::vec(
                    (0..n, 1usize..7, proptest::collection::vec(0usize..8, 6)),
                    1..7,
                ),
            )
        })
        .prop_map(|(xy, flags, walks)| {
            let n = xy.len();
            let positions: Vec<[f64; 3]> = xy.iter().map(|&(x, y)| [x, y, 0.0]).collect();
            let pairs: Vec<(usize, usize)> = (0..n)
                .flat_map(|a| ((a + 1)..n).map(move |b| (a, b)))
                .collect();
            let edges: Vec<(usize, usize)> = pairs
                .into_iter()
                .zip(flags)
                .filter(|(_, keep)| *keep)
                .map(|(e, _)| e)
                .collect();
            let world = world_of("s", positions, &edges);
            let g = world.scan("s").unwrap();
            let positives = walks
                .iter()
                .map(|(start, len, choices)| {
                    let mut path = vec![*start];
                    for &c in choices.iter().take(len - 1) {
                        let here = *path.last().unwrap();
                        let nbrs = &g.adjacency()[here];
                        if nbrs.is_empty() {
                            break;
                        }
                        path.push(nbrs[c % nbrs.len()].0);
                    }
                    positive("s", &path)
                })
                .collect();
            (world, positives)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn every_guarantee_holds_and_counts_fall_short_only_when_impossible(
        (world, positives) in graph_and_batch(),
        seed in any::<u64>(),
        min_distance in prop_oneof![Just(5.0), 0.0f64..8.0],
    ) {
        let config = MiningConfig { ps: 3, rw: 3, pr: 3, min_distance, seed };
        let mined = mine_negatives(&world, &positives, &config, None).unwrap();
        let problems = violations(&world, &positives, &config, &mined);
        prop_assert!(problems.is_empty(), "{:?}", problems);
        for i in 0..positives.len() {
            let exists = available(&world, &positives, i, min_distance);
            let expected = [exists[0].min(3), exists[1].min(3), exists[2].min(3)];
            prop_assert_eq!(mined.counts[i], expected, "positive {}: {:?}", i, positives[i]);
        }
    }
}
