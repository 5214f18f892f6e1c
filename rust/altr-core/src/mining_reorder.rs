//! Partial-reordering negatives: the interior of a reference path permuted into a different
//! order, drawn exactly (by lexicographic rank, without replacement) when there are few
//! distinct orders and rejection-sampled when there are many.

use super::MAX_NEGATIVES_PER_KIND;
use crate::rng::{sample_distinct, shuffle};
use rand_chacha::ChaCha8Rng;
use std::collections::HashSet;

/// Reorderings are enumerated exactly when there are at most this many distinct ones (always
/// the case for R2R's paths of at most 7 viewpoints); beyond it they are rejection-sampled.
const ENUMERATE_REORDERINGS_UP_TO: u128 = 5040;

/// Appends up to `wanted` (at most `MAX_NEGATIVES_PER_KIND`) distinct reorderings of the
/// reference's interior (ends kept), none equal to the reference order, to `out`; returns how
/// many.
pub fn partial_reorderings(
    reference: &[usize],
    wanted: usize,
    rng: &mut ChaCha8Rng,
    out: &mut Vec<usize>,
) -> usize {
    let wanted = wanted.min(MAX_NEGATIVES_PER_KIND);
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
        let picks = sample_distinct(rng, others, wanted.min(others));
        for &pick in &picks {
            let rank = if (pick as u128) < own { pick } else { pick + 1 };
            let at = out.len();
            out.extend_from_slice(reference);
            order_of_rank(interior, rank as u128, &mut out[at + 1..at + last]);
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

/// Slices of up to this many items (every R2R interior) are copied to the stack, not the heap.
const STACK_ITEMS: usize = 16;

/// Runs `f` on a sorted copy of `items`.
fn with_sorted_copy<R>(items: &[usize], f: impl FnOnce(&mut [usize]) -> R) -> R {
    let mut stack = [0usize; STACK_ITEMS];
    let mut heap = Vec::new();
    let copy = if items.len() <= STACK_ITEMS {
        &mut stack[..items.len()]
    } else {
        heap.resize(items.len(), 0);
        &mut heap[..]
    };
    copy.copy_from_slice(items);
    copy.sort_unstable();
    f(copy)
}

/// `value * numerator / denominator`, `None` when the product overflows 128 bits. Done in 64
/// bits when the product fits there: 128-bit division is a slow library call.
fn mul_div(value: u128, numerator: usize, denominator: usize) -> Option<u128> {
    let (numerator, denominator) = (numerator as u64, denominator as u64);
    match u64::try_from(value).map(|v| v.checked_mul(numerator)) {
        Ok(Some(product)) => Some(u128::from(product / denominator)),
        _ => value
            .checked_mul(u128::from(numerator))
            .map(|product| product / u128::from(denominator)),
    }
}

/// Number of distinct orders of a multiset (saturating at `u128::MAX`).
pub(super) fn distinct_permutations(items: &[usize]) -> u128 {
    with_sorted_copy(items, |sorted| distinct_permutations_of_sorted(sorted))
}

fn distinct_permutations_of_sorted(sorted: &[usize]) -> u128 {
    // multinomial coefficient built as a product of binomials, each step exact in u128
    let mut total: u128 = 1;
    let mut run = 0;
    for (k, &x) in sorted.iter().enumerate() {
        run = if k > 0 && sorted[k - 1] == x {
            run + 1
        } else {
            1
        };
        total = match mul_div(total, k + 1, run) {
            Some(t) => t,
            None => return u128::MAX,
        };
    }
    total
}

/// Orders of the multiset `remaining` (sorted) that start with the run of `copies` equal
/// values at some position: `orders * copies / remaining.len()`.
fn starting_with(orders: u128, copies: usize, remaining: usize) -> u128 {
    mul_div(orders, copies, remaining).expect("ranks are only taken of at most 2^66 orders")
}

/// Rank of `items` among the distinct orders of its multiset, in lexicographic order.
pub(super) fn lexicographic_rank(items: &[usize]) -> u128 {
    with_sorted_copy(items, |remaining| {
        let mut orders = distinct_permutations_of_sorted(remaining);
        let mut len = remaining.len();
        let mut rank = 0;
        for &x in items {
            // every order that puts a smaller distinct value here comes first
            let mut k = 0;
            loop {
                let (value, copies) = run_at(&remaining[..len], k);
                let with_value_first = starting_with(orders, copies, len);
                if value == x {
                    orders = with_value_first;
                    break;
                }
                rank += with_value_first;
                k += copies;
            }
            // remove remaining[k], keeping the rest sorted
            remaining[k..len].rotate_left(1);
            len -= 1;
        }
        rank
    })
}

/// Writes the order of lexicographic rank `rank` of the multiset `items` (in any order) into
/// `order` (same length).
pub(super) fn order_of_rank(items: &[usize], mut rank: u128, order: &mut [usize]) {
    with_sorted_copy(items, |remaining| {
        let mut orders = distinct_permutations_of_sorted(remaining);
        let mut len = remaining.len();
        for slot in order.iter_mut() {
            let mut k = 0;
            loop {
                let (_, copies) = run_at(&remaining[..len], k);
                // orders that start with this value: n! / prod(m!) scaled by m / n
                let with_value_first = starting_with(orders, copies, len);
                if rank < with_value_first {
                    orders = with_value_first;
                    break;
                }
                rank -= with_value_first;
                k += copies;
            }
            *slot = remaining[k];
            remaining[k..len].rotate_left(1);
            len -= 1;
        }
    })
}

/// The value at `k` of a sorted slice and how many copies of it start there.
fn run_at(sorted: &[usize], k: usize) -> (usize, usize) {
    let value = sorted[k];
    let copies = sorted[k..].iter().take_while(|&&v| v == value).count();
    (value, copies)
}
