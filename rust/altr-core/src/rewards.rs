//! Per-step distance rewards of the paper (Eq. 14, after RCM): for the states
//! `s_0 .. s_T` of a trajectory and goal `g`,
//! `r_t = d(s_t, g) - d(s_{t+1}, g)` for `t < T` and `r_T = 1[d(s_T, g) < d_th]`,
//! with geodesic distances. The paper writes `<=` for the final indicator; the reward uses the
//! official SR's strict `<`, so an episode is rewarded exactly when it counts as a success;
//! `d_th` defaults to 3 m. The step rewards before the last telescope to
//! `d(s_0, g) - d(s_T, g)`.
//!
//! ```
//! use altr_core::graph::ScanGraph;
//! use altr_core::rewards::step_rewards;
//! let g = ScanGraph::from_parts(
//!     "line",
//!     (0..3).map(|i| format!("v{i}")).collect(),
//!     (0..3).map(|i| [0.0, 2.0 * i as f64, 0.0]).collect(),
//!     &[(0, 1), (1, 2)],
//! ).unwrap();
//! // v0 -> v1 -> v1 -> v2 with goal v2: two 2 m steps closer, one pause, then success
//! assert_eq!(step_rewards(&g, &[0, 1, 1, 2], 2, 3.0).unwrap(), vec![2.0, 0.0, 2.0, 1.0]);
//! ```

use crate::error::{first_error, CoreError, Result};
use crate::graph::ScanGraph;
use crate::world::World;
use rayon::prelude::*;

/// One trajectory of a reward batch, by viewpoint ids.
#[derive(Debug, Clone)]
pub struct RewardQuery {
    pub scan: String,
    pub trajectory: Vec<String>,
    pub goal: String,
}

/// Rewards `r_0 .. r_T` (one per state) of a trajectory of viewpoint indices.
/// The trajectory must be a non-empty walk (repeats allowed) from which the goal is reachable.
pub fn step_rewards(
    graph: &ScanGraph,
    trajectory: &[usize],
    goal: usize,
    success_distance: f64,
) -> Result<Vec<f64>> {
    if !(success_distance.is_finite() && success_distance >= 0.0) {
        return Err(CoreError::InvalidInput(format!(
            "success_distance must be a non-negative number, got {success_distance}"
        )));
    }
    let Some(&last) = trajectory.last() else {
        return Err(CoreError::InvalidInput("empty trajectory".into()));
    };
    // Validates every move (a jump would make the distance differences meaningless).
    graph.path_length(trajectory)?;
    if graph.distance(trajectory[0], goal).is_infinite() {
        return Err(graph.no_path(trajectory[0], goal));
    }
    let mut rewards: Vec<f64> = trajectory
        .windows(2)
        .map(|p| graph.distance(p[0], goal) - graph.distance(p[1], goal))
        .collect();
    rewards.push(if graph.distance(last, goal) < success_distance {
        1.0
    } else {
        0.0
    });
    Ok(rewards)
}

/// Rewards of a batch of trajectories (in parallel, in batch order); errors are labelled with
/// the trajectory's position in the batch.
pub fn batch_step_rewards(
    world: &World,
    queries: &[RewardQuery],
    success_distance: f64,
) -> Result<Vec<Vec<f64>>> {
    let results: Vec<Result<Vec<f64>>> = queries
        .par_iter()
        .enumerate()
        .map(|(i, q)| {
            let run = || {
                let graph = world.scan(&q.scan)?;
                let trajectory = graph.indices_of(&q.trajectory)?;
                step_rewards(
                    graph,
                    &trajectory,
                    graph.index_of(&q.goal)?,
                    success_distance,
                )
            };
            run().map_err(|err| err.in_item(format!("trajectory {i}")))
        })
        .collect();
    first_error(results)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::ChaCha8Rng;
    use rand_core::{Rng, SeedableRng};

    fn grid(side: usize) -> ScanGraph {
        let mut positions = Vec::new();
        let mut edges = Vec::new();
        for i in 0..side * side {
            let (x, y) = (i % side, i / side);
            positions.push([x as f64 * 1.5, y as f64 * 2.0, (x * y) as f64 * 0.1]);
            if x + 1 < side {
                edges.push((i, i + 1));
            }
            if y + 1 < side {
                edges.push((i, i + side));
            }
        }
        let ids = (0..side * side).map(|i| format!("v{i}")).collect();
        ScanGraph::from_parts("grid", ids, positions, &edges).unwrap()
    }

    #[test]
    fn step_rewards_telescope_on_random_walks() {
        let g = grid(5);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let mut walk = vec![(rng.next_u32() as usize) % g.len()];
            for _ in 0..(rng.next_u32() % 12) {
                let here = *walk.last().unwrap();
                let options = &g.adjacency()[here];
                let k = (rng.next_u32() as usize) % (options.len() + 1);
                walk.push(if k == options.len() {
                    here
                } else {
                    options[k].0
                });
            }
            let goal = (rng.next_u32() as usize) % g.len();
            let r = step_rewards(&g, &walk, goal, 3.0).unwrap();
            assert_eq!(r.len(), walk.len());
            let shaped: f64 = r[..r.len() - 1].iter().sum();
            let want = g.distance(walk[0], goal) - g.distance(*walk.last().unwrap(), goal);
            assert!((shaped - want).abs() < 1e-9, "{shaped} vs {want}");
            let done = g.distance(*walk.last().unwrap(), goal) < 3.0;
            assert_eq!(*r.last().unwrap(), if done { 1.0 } else { 0.0 });
        }
    }

    #[test]
    fn final_reward_uses_the_official_strict_threshold() {
        let g = grid(3); // v0 -> v1 is 1.5 m
        assert_eq!(step_rewards(&g, &[0], 1, 1.6).unwrap(), vec![1.0]);
        assert_eq!(step_rewards(&g, &[0], 1, 1.5).unwrap(), vec![0.0]);
    }

    #[test]
    fn bad_trajectories_are_errors() {
        let g = grid(3);
        assert!(matches!(
            step_rewards(&g, &[0, 8], 1, 3.0),
            Err(CoreError::NotAnEdge { .. })
        ));
        assert!(step_rewards(&g, &[], 1, 3.0).is_err());
        assert!(step_rewards(&g, &[0], 1, -1.0).is_err());
        let world = World::from_scans(vec![g]).unwrap();
        let query = |goal: &str| RewardQuery {
            scan: "grid".into(),
            trajectory: vec!["v0".into(), "v1".into()],
            goal: goal.into(),
        };
        let err = batch_step_rewards(&world, &[query("v2"), query("v99")], 3.0).unwrap_err();
        assert!(err.to_string().starts_with("trajectory 1: "), "{err}");
        assert!(matches!(err.root(), CoreError::UnknownViewpoint { .. }));
    }
}
