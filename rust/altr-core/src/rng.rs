//! Seeded random streams and the few sampling primitives the core needs.
//!
//! Every random function of the core takes a `seed` and draws from ChaCha8 streams derived
//! from `(seed, item)` only, so results never depend on the number of threads or on the order
//! in which work items run.
//!
//! Derivation (stable, part of the reproducibility contract): the 32-byte ChaCha key is the
//! seed as 8 little-endian bytes followed by 24 zero bytes, and the 64-bit ChaCha stream id is
//! the item number. Items are numbered by the caller (negative mining uses
//! `4 * positive_index + kind`).
//!
//! ```
//! use altr_core::rng::{below, stream};
//! let mut a = stream(7, 3);
//! let mut b = stream(7, 3);
//! let draws: Vec<usize> = (0..5).map(|_| below(&mut a, 10)).collect();
//! assert_eq!(draws, (0..5).map(|_| below(&mut b, 10)).collect::<Vec<_>>());
//! assert!(draws.iter().all(|&d| d < 10));
//! ```

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use std::collections::HashSet;

/// The ChaCha8 stream number `item` under key `seed` (see the module docs for the layout).
pub fn stream(seed: u64, item: u64) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    let mut rng = ChaCha8Rng::from_seed(key);
    rng.set_stream(item);
    rng
}

/// A uniform integer in `0..n` (`n > 0`), without modulo bias (Lemire's multiply-and-reject
/// on 64-bit draws).
pub fn below<R: Rng + ?Sized>(rng: &mut R, n: usize) -> usize {
    assert!(n > 0, "below(0) has no value to return");
    let n = n as u64;
    let mut product = u128::from(rng.next_u64()) * u128::from(n);
    // Products whose low word falls under 2^64 mod n are the biased ones. That bound is below
    // n, so the (slow) division computing it is only needed when the low word is under n.
    if (product as u64) < n {
        let threshold = n.wrapping_neg() % n;
        while (product as u64) < threshold {
            product = u128::from(rng.next_u64()) * u128::from(n);
        }
    }
    (product >> 64) as usize
}

/// Fisher-Yates shuffle in place.
pub fn shuffle<R: Rng + ?Sized, T>(rng: &mut R, items: &mut [T]) {
    for i in (1..items.len()).rev() {
        let j = below(rng, i + 1);
        items.swap(i, j);
    }
}

/// Up to this many draws, `sample_distinct` checks membership by scanning what it has chosen.
const SCAN_CHOSEN_UP_TO: usize = 32;

/// `k` distinct integers from `0..n` (`k <= n`), uniformly over k-subsets (Floyd's
/// algorithm: O(k) draws whatever `n` is), then shuffled so the order is uniform too.
/// Membership is checked by scanning the chosen values up to `SCAN_CHOSEN_UP_TO` draws and in
/// a hash set beyond (the same answers, so the same output, without O(k^2) work).
pub fn sample_distinct<R: Rng + ?Sized>(rng: &mut R, n: usize, k: usize) -> Vec<usize> {
    assert!(k <= n, "cannot draw {k} distinct values from {n}");
    let mut chosen: Vec<usize> = Vec::with_capacity(k);
    let mut members: HashSet<usize> = HashSet::new();
    let hashed = k > SCAN_CHOSEN_UP_TO;
    for j in (n - k)..n {
        let t = below(rng, j + 1);
        let taken = if hashed {
            !members.insert(t)
        } else {
            chosen.contains(&t)
        };
        let pick = if taken { j } else { t };
        if hashed && taken {
            members.insert(j);
        }
        chosen.push(pick);
    }
    shuffle(rng, &mut chosen);
    chosen
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_seed_and_item() {
        let first = |seed, item| stream(seed, item).next_u64();
        assert_ne!(first(0, 0), first(1, 0));
        assert_ne!(first(0, 0), first(0, 1));
        assert_eq!(first(5, 9), first(5, 9));
    }

    #[test]
    fn stream_output_is_pinned() {
        // Guards the derivation: changing key layout or generator changes these numbers.
        let mut rng = stream(0, 0);
        let draws: Vec<usize> = (0..6).map(|_| below(&mut rng, 1000)).collect();
        let mut again = stream(0, 0);
        assert_eq!(
            draws,
            (0..6).map(|_| below(&mut again, 1000)).collect::<Vec<_>>()
        );
        // ChaCha8 with an all-zero key, counter 0 and stream 0: words 0 and 1 of the first
        // block (checked against an independent implementation of the ChaCha block function).
        assert_eq!(stream(0, 0).next_u64(), PINNED_FIRST_WORD);
    }

    const PINNED_FIRST_WORD: u64 = 0xd640_5f89_2fef_003e;

    #[test]
    fn below_is_roughly_uniform() {
        let mut rng = stream(42, 0);
        let mut counts = [0usize; 6];
        for _ in 0..60_000 {
            counts[below(&mut rng, 6)] += 1;
        }
        // each bucket expects 10,000 (sd ~91); 5 sd either side
        assert!(
            counts.iter().all(|&c| (9_550..=10_450).contains(&c)),
            "{counts:?}"
        );
    }

    #[test]
    fn sample_distinct_returns_distinct_values_in_range() {
        let mut rng = stream(1, 1);
        for n in 0..12 {
            for k in 0..=n {
                let s = sample_distinct(&mut rng, n, k);
                assert_eq!(s.len(), k);
                let mut sorted = s.clone();
                sorted.sort_unstable();
                sorted.dedup();
                assert_eq!(sorted.len(), k);
                assert!(s.iter().all(|&x| x < n));
            }
        }
    }

    #[test]
    fn sample_distinct_draws_the_same_with_hashed_membership() {
        // Floyd's algorithm with a scan of the chosen values, as used up to SCAN_CHOSEN_UP_TO:
        // the hash set beyond it must give exactly the same draws.
        let scanned = |rng: &mut ChaCha8Rng, n: usize, k: usize| {
            let mut chosen: Vec<usize> = Vec::new();
            for j in (n - k)..n {
                let t = below(rng, j + 1);
                chosen.push(if chosen.contains(&t) { j } else { t });
            }
            shuffle(rng, &mut chosen);
            chosen
        };
        for (n, k) in [(40, 33), (100, 100), (5039, 1000), (1 << 40, 64)] {
            let (mut a, mut b) = (stream(9, n as u64), stream(9, n as u64));
            assert_eq!(
                sample_distinct(&mut a, n, k),
                scanned(&mut b, n, k),
                "{n} {k}"
            );
        }
    }

    #[test]
    fn sample_distinct_covers_every_subset() {
        // 2-subsets of 0..4: all six must show up, each near 1/6 of the time.
        let mut rng = stream(3, 0);
        let mut counts = std::collections::HashMap::new();
        for _ in 0..6_000 {
            let mut s = sample_distinct(&mut rng, 4, 2);
            s.sort_unstable();
            *counts.entry(s).or_insert(0usize) += 1;
        }
        assert_eq!(counts.len(), 6);
        assert!(
            counts.values().all(|&c| (850..=1_150).contains(&c)),
            "{counts:?}"
        );
    }
}
