//! R2R navigation metrics with the semantics of the official Matterport3DSimulator evaluation
//! (`tasks/R2R/eval.py`), plus the path-fidelity metrics of later work (google-research r4r).
//!
//! Per episode, with trajectory `P` (the agent's viewpoints, repeats allowed: turning in place
//! repeats a viewpoint) and reference path `R` whose last viewpoint is the goal:
//! - PL: sum of edge lengths along `P` (repeats add 0); a move that is not an edge is an error.
//! - NE: geodesic distance from the last viewpoint of `P` to the goal.
//! - success: NE **<** `success_distance` (strict, 3 m); oracle success: the smallest
//!   geodesic distance of any visited viewpoint to the goal is < `success_distance`.
//! - SPL: success * sp / max(PL, sp) with sp the geodesic start-goal distance (when sp is 0,
//!   1 if PL is 0 else 0, as the official code does).
//! - nDTW = exp(-DTW(P, R) / (|R| * success_distance)) with geodesic point costs, where `P` has
//!   its consecutive repeats collapsed (turning in place is not a step of the path).
//! - SDTW = nDTW * success, with the same strict `<` success as SR (r4r uses `<=`; the two
//!   differ only when NE is exactly 3 m).
//! - CLS = PC * LS (Jain et al. 2019 and the r4r code): PC = mean over r in R of
//!   exp(-d(r, P) / success_distance), EPL = PC * PL(R), LS = EPL / (EPL + |EPL - PL(P)|)
//!   (LS is 1 when EPL and PL(P) are both 0).
//!
//! The trajectory must start at the reference start (the official evaluation asserts it).
//!
//! ```
//! use altr_core::graph::ScanGraph;
//! use altr_core::metrics::score;
//! let g = ScanGraph::from_parts(
//!     "line",
//!     (0..4).map(|i| format!("v{i}")).collect(),
//!     (0..4).map(|i| [0.0, 2.0 * i as f64, 0.0]).collect(),
//!     &[(0, 1), (1, 2), (2, 3)],
//! ).unwrap();
//! // the agent stops one edge (2 m) short of the goal: a success
//! let m = score(&g, &[0, 0, 1, 2], &[0, 1, 2, 3], 3.0).unwrap();
//! assert_eq!((m.path_length, m.nav_error, m.success), (4.0, 2.0, true));
//! assert_eq!(m.spl, 1.0); // sp / max(PL, sp) = 6 / 6
//! ```

use crate::error::{first_error, CoreError, Result};
use crate::graph::ScanGraph;
use crate::world::World;
use rayon::prelude::*;

/// The official success radius in metres.
pub const SUCCESS_DISTANCE: f64 = 3.0;

/// One episode to score, by viewpoint ids. `id` labels errors (an instruction id, an index).
#[derive(Debug, Clone)]
pub struct Episode {
    pub id: String,
    pub scan: String,
    pub trajectory: Vec<String>,
    pub reference: Vec<String>,
}

/// Metrics of one episode (distances in metres, scores in [0, 1]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeMetrics {
    pub path_length: f64,
    pub nav_error: f64,
    pub oracle_error: f64,
    /// Geodesic distance from the start to the goal (`sp` of SPL).
    pub shortest_distance: f64,
    pub success: bool,
    pub oracle_success: bool,
    pub spl: f64,
    pub ndtw: f64,
    pub sdtw: f64,
    pub cls: f64,
}

/// Means over episodes: PL and NE in metres, the rest as fractions in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Summary {
    pub episodes: usize,
    pub path_length: f64,
    pub nav_error: f64,
    pub success_rate: f64,
    pub oracle_success_rate: f64,
    pub spl: f64,
    pub ndtw: f64,
    pub sdtw: f64,
    pub cls: f64,
}

/// Dynamic time warping cost of `prediction` against `reference` with geodesic point costs.
pub fn dtw(graph: &ScanGraph, prediction: &[usize], reference: &[usize]) -> f64 {
    // One row of the (|P|+1) x (|R|+1) table at a time; row 0 is [0, inf, inf, ...].
    let m = reference.len();
    let mut previous = vec![f64::INFINITY; m + 1];
    previous[0] = 0.0;
    let mut current = vec![f64::INFINITY; m + 1];
    for &p in prediction {
        current[0] = f64::INFINITY;
        for (j, &r) in reference.iter().enumerate() {
            let best = previous[j].min(previous[j + 1]).min(current[j]);
            current[j + 1] = graph.distance(p, r) + best;
        }
        std::mem::swap(&mut previous, &mut current);
    }
    previous[m]
}

/// The viewpoints of `path` with consecutive repeats collapsed.
fn collapse_repeats(path: &[usize]) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::with_capacity(path.len());
    for &v in path {
        if out.last() != Some(&v) {
            out.push(v);
        }
    }
    out
}

/// Scores one episode given by viewpoint indices of `graph`.
pub fn score(
    graph: &ScanGraph,
    trajectory: &[usize],
    reference: &[usize],
    success_distance: f64,
) -> Result<EpisodeMetrics> {
    if !(success_distance.is_finite() && success_distance > 0.0) {
        return Err(CoreError::InvalidInput(format!(
            "success_distance must be a positive number, got {success_distance}"
        )));
    }
    let (Some(&start), Some(&last)) = (trajectory.first(), trajectory.last()) else {
        return Err(CoreError::InvalidInput("empty trajectory".into()));
    };
    let (Some(&ref_start), Some(&goal)) = (reference.first(), reference.last()) else {
        return Err(CoreError::InvalidInput("empty reference path".into()));
    };
    if start != ref_start {
        return Err(CoreError::InvalidInput(format!(
            "scan '{}': the trajectory starts at '{}' but the reference path starts at '{}'",
            graph.name(),
            graph.viewpoints()[start],
            graph.viewpoints()[ref_start]
        )));
    }
    let path_length = graph.path_length(trajectory)?;
    let reference_length = graph
        .path_length(reference)
        .map_err(|e| e.in_item("reference path"))?;
    let shortest_distance = graph.distance(start, goal);
    if shortest_distance.is_infinite() {
        return Err(graph.no_path(start, goal));
    }
    let nav_error = graph.distance(last, goal);
    let oracle_error = trajectory
        .iter()
        .map(|&v| graph.distance(v, goal))
        .fold(f64::INFINITY, f64::min);
    let success = nav_error < success_distance;
    let oracle_success = oracle_error < success_distance;
    let spl = if !success {
        0.0
    } else if shortest_distance > 0.0 {
        shortest_distance / path_length.max(shortest_distance)
    } else if path_length == 0.0 {
        1.0
    } else {
        0.0
    };

    let path = collapse_repeats(trajectory);
    let ndtw = (-dtw(graph, &path, reference) / (reference.len() as f64 * success_distance)).exp();
    let sdtw = if success { ndtw } else { 0.0 };

    let coverage = reference
        .iter()
        .map(|&r| {
            let nearest = path
                .iter()
                .map(|&p| graph.distance(r, p))
                .fold(f64::INFINITY, f64::min);
            (-nearest / success_distance).exp()
        })
        .sum::<f64>()
        / reference.len() as f64;
    let expected = coverage * reference_length;
    let denominator = expected + (expected - path_length).abs();
    let length_score = if denominator > 0.0 {
        expected / denominator
    } else {
        1.0
    };
    Ok(EpisodeMetrics {
        path_length,
        nav_error,
        oracle_error,
        shortest_distance,
        success,
        oracle_success,
        spl,
        ndtw,
        sdtw,
        cls: coverage * length_score,
    })
}

/// Scores episodes given by viewpoint ids, in parallel, results in episode order; errors are
/// labelled with the episode id (the first failing episode in order wins).
pub fn score_episodes(
    world: &World,
    episodes: &[Episode],
    success_distance: f64,
) -> Result<Vec<EpisodeMetrics>> {
    let results: Vec<Result<EpisodeMetrics>> = episodes
        .par_iter()
        .map(|e| {
            let run = || {
                let graph = world.scan(&e.scan)?;
                let trajectory = graph.indices_of(&e.trajectory)?;
                let reference = graph.indices_of(&e.reference)?;
                score(graph, &trajectory, &reference, success_distance)
            };
            run().map_err(|err| err.in_item(format!("episode '{}'", e.id)))
        })
        .collect();
    first_error(results)
}

/// Means over episodes (all zero for none).
pub fn summarize(metrics: &[EpisodeMetrics]) -> Summary {
    let n = metrics.len();
    if n == 0 {
        return Summary::default();
    }
    let mean = |f: &dyn Fn(&EpisodeMetrics) -> f64| metrics.iter().map(f).sum::<f64>() / n as f64;
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    Summary {
        episodes: n,
        path_length: mean(&|m| m.path_length),
        nav_error: mean(&|m| m.nav_error),
        success_rate: mean(&|m| flag(m.success)),
        oracle_success_rate: mean(&|m| flag(m.oracle_success)),
        spl: mean(&|m| m.spl),
        ndtw: mean(&|m| m.ndtw),
        sdtw: mean(&|m| m.sdtw),
        cls: mean(&|m| m.cls),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// v0 - v1 - v2 - v3 on a line, 2 m apart, plus v4 hanging off v1 by 5 m (towards +x).
    fn graph() -> ScanGraph {
        let mut positions: Vec<[f64; 3]> = (0..4).map(|i| [0.0, 2.0 * i as f64, 0.0]).collect();
        positions.push([5.0, 2.0, 0.0]);
        ScanGraph::from_parts(
            "g",
            (0..5).map(|i| format!("v{i}")).collect(),
            positions,
            &[(0, 1), (1, 2), (2, 3), (1, 4)],
        )
        .unwrap()
    }

    #[test]
    fn following_the_reference_scores_perfectly() {
        let m = score(&graph(), &[0, 1, 1, 2, 3], &[0, 1, 2, 3], 3.0).unwrap();
        assert_eq!(m.path_length, 6.0);
        assert_eq!(m.nav_error, 0.0);
        assert!(m.success && m.oracle_success);
        assert_eq!((m.spl, m.ndtw, m.sdtw, m.cls), (1.0, 1.0, 1.0, 1.0));
    }

    #[test]
    fn stopping_at_the_start_fails_and_covers_little() {
        let m = score(&graph(), &[0], &[0, 1, 2, 3], 3.0).unwrap();
        assert_eq!((m.path_length, m.nav_error, m.success), (0.0, 6.0, false));
        assert_eq!((m.spl, m.sdtw), (0.0, 0.0));
        // DTW: distances 0, 2, 4, 6 from v0 to the reference points
        assert!((m.ndtw - (-12.0f64 / 12.0).exp()).abs() < 1e-12);
        // PL(P) = 0 so LS = EPL / (2 EPL) = 1/2
        let pc = [0.0, 2.0, 4.0, 6.0]
            .iter()
            .map(|d: &f64| (-d / 3.0).exp())
            .sum::<f64>()
            / 4.0;
        assert!((m.cls - pc * 0.5).abs() < 1e-12);
    }

    #[test]
    fn success_is_strict_at_three_metres() {
        // v4 is 5 m from v1; goal v1 from v4 is the NE. Use a success radius equal to NE.
        let m = score(&graph(), &[0, 1, 4], &[0, 1], 5.0).unwrap();
        assert_eq!(m.nav_error, 5.0);
        assert!(!m.success);
        assert!(m.oracle_success);
        assert_eq!(m.sdtw, 0.0);
    }

    #[test]
    fn a_detour_lowers_spl_but_not_success() {
        let m = score(&graph(), &[0, 1, 4, 1, 2, 3], &[0, 1, 2, 3], 3.0).unwrap();
        assert_eq!(m.path_length, 16.0);
        assert!(m.success);
        assert!((m.spl - 6.0 / 16.0).abs() < 1e-12);
        assert!(m.ndtw < 1.0 && m.cls < 1.0);
    }

    #[test]
    fn jumps_and_wrong_starts_are_errors() {
        let g = graph();
        let err = score(&g, &[0, 2], &[0, 1, 2], 3.0).unwrap_err();
        assert!(matches!(err, CoreError::NotAnEdge { .. }), "{err}");
        assert!(err.to_string().contains("'v0' -> 'v2'"));
        let err = score(&g, &[1, 2], &[0, 1, 2], 3.0).unwrap_err().to_string();
        assert!(err.contains("starts at 'v1'"), "{err}");
        assert!(score(&g, &[], &[0], 3.0).is_err());
        assert!(score(&g, &[0], &[], 3.0).is_err());
        assert!(score(&g, &[0], &[0], f64::NAN).is_err());
    }

    #[test]
    fn summary_averages_over_episodes() {
        let g = graph();
        let a = score(&g, &[0, 1, 2, 3], &[0, 1, 2, 3], 3.0).unwrap();
        let b = score(&g, &[0], &[0, 1, 2, 3], 3.0).unwrap();
        let s = summarize(&[a, b]);
        assert_eq!(s.episodes, 2);
        assert_eq!(s.success_rate, 0.5);
        assert_eq!(s.path_length, 3.0);
        assert_eq!(s.nav_error, 3.0);
    }

    #[test]
    fn batch_errors_name_the_episode_and_keep_their_kind() {
        let world = World::from_scans(vec![graph()]).unwrap();
        let episode = |id: &str, traj: &[&str]| Episode {
            id: id.into(),
            scan: "g".into(),
            trajectory: traj.iter().map(|s| s.to_string()).collect(),
            reference: vec!["v0".into(), "v1".into()],
        };
        let ok = score_episodes(&world, &[episode("a", &["v0", "v1"])], 3.0).unwrap();
        assert!(ok[0].success);
        let err = score_episodes(
            &world,
            &[
                episode("a", &["v0"]),
                episode("b", &["v0", "nowhere"]),
                episode("c", &["v0", "v3"]),
            ],
            3.0,
        )
        .unwrap_err();
        assert!(matches!(err.root(), CoreError::UnknownViewpoint { .. }));
        assert!(err.to_string().starts_with("episode 'b': "), "{err}");
    }
}
