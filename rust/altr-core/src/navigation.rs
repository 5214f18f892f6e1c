//! What an agent standing at a viewpoint can do: the navigable directions (neighbour, heading,
//! elevation, distance, panoramic view index) and the teacher's next move towards a goal.
//!
//! Conventions (REFERENCE.md, Matterport3D simulator): heading is measured from +y clockwise
//! (towards +x), elevation from the horizontal plane, both in radians. The 36 panoramic views
//! are `12 * elevation_level + heading_index`, elevation levels -30, 0, +30 degrees and heading
//! index `k` looking at `k * 30` degrees.
//!
//! ```
//! use altr_core::graph::ScanGraph;
//! use altr_core::navigation::{navigable, view_index};
//! let g = ScanGraph::from_parts(
//!     "toy",
//!     vec!["a".into(), "b".into()],
//!     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], // b lies towards +x: heading 90 degrees
//!     &[(0, 1)],
//! ).unwrap();
//! let dirs = navigable(&g, 0);
//! assert_eq!(dirs[0].neighbour, 1);
//! assert!((dirs[0].heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
//! assert_eq!(dirs[0].view_index, 12 + 3); // horizon row, heading index 3
//! assert_eq!(view_index(0.0, -0.6), 0); // looking down, straight ahead
//! ```

use crate::error::Result;
use crate::graph::ScanGraph;
use crate::world::World;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// Angle between two neighbouring panoramic views, in radians.
pub const VIEW_STEP: f64 = PI / 6.0;
/// Number of panoramic views per viewpoint.
pub const N_VIEWS: usize = 36;

/// One navigable direction from a viewpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Navigable {
    /// Index of the neighbouring viewpoint in its scan.
    pub neighbour: usize,
    /// Absolute heading towards the neighbour in `[0, 2 pi)`, from +y clockwise.
    pub heading: f64,
    /// Elevation towards the neighbour in `[-pi/2, pi/2]`.
    pub elevation: f64,
    /// 3-D Euclidean distance (the edge length) in metres.
    pub distance: f64,
    /// The panoramic view (0-35) the direction falls in.
    pub view_index: usize,
}

/// Heading (`[0, 2 pi)`) and elevation of the direction from `from` to `to`.
pub fn direction(from: &[f64; 3], to: &[f64; 3]) -> (f64, f64) {
    let (dx, dy, dz) = (to[0] - from[0], to[1] - from[1], to[2] - from[2]);
    let mut heading = dx.atan2(dy);
    if heading < 0.0 {
        heading += TAU;
    }
    // atan2 of a tiny negative angle plus 2 pi can round up to exactly 2 pi.
    if heading >= TAU {
        heading -= TAU;
    }
    (heading, dz.atan2(dx.hypot(dy)))
}

/// The nearest of the 36 panoramic views to a direction: elevation level
/// `clip(round(elevation / 30 deg) + 1, 0, 2)`, heading index `round(heading / 30 deg) mod 12`
/// (halves round away from zero).
pub fn view_index(heading: f64, elevation: f64) -> usize {
    let level = ((elevation / VIEW_STEP).round() + 1.0).clamp(0.0, 2.0) as usize;
    let k = (heading / VIEW_STEP).round().rem_euclid(12.0) as usize;
    12 * level + k
}

/// Navigable directions from viewpoint `at`, ordered by neighbour index (the adjacency order).
pub fn navigable(graph: &ScanGraph, at: usize) -> Vec<Navigable> {
    let here = &graph.positions()[at];
    graph.adjacency()[at]
        .iter()
        .map(|&(j, w)| {
            let (heading, elevation) = direction(here, &graph.positions()[j]);
            Navigable {
                neighbour: j,
                heading,
                elevation,
                distance: w,
                view_index: view_index(heading, elevation),
            }
        })
        .collect()
}

/// One query of the batched teacher: where an agent stands and where it must go.
#[derive(Debug, Clone)]
pub struct TeacherQuery {
    pub scan: String,
    pub viewpoint: String,
    pub goal: String,
}

/// The teacher's move for one query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TeacherMove {
    /// Next viewpoint on a shortest path (the viewpoint itself at the goal).
    pub next: usize,
    /// Position of that neighbour in [`navigable`]'s list, `None` for "stop" (at the goal).
    pub action: Option<usize>,
}

/// The next hop of a shortest path for one (viewpoint, goal) pair of a graph.
pub fn teacher_move(graph: &ScanGraph, at: usize, goal: usize) -> Result<TeacherMove> {
    let next = graph
        .next_hop(at, goal)
        .ok_or_else(|| graph.no_path(at, goal))?;
    let action = if next == at {
        None
    } else {
        graph.adjacency()[at].iter().position(|&(j, _)| j == next)
    };
    Ok(TeacherMove { next, action })
}

/// The teacher's moves for a batch of queries (in parallel, results in query order). The
/// first failing query, in order, decides the error.
pub fn teacher_moves(world: &World, queries: &[TeacherQuery]) -> Result<Vec<TeacherMove>> {
    let results: Vec<Result<TeacherMove>> = queries
        .par_iter()
        .map(|q| {
            let graph = world.scan(&q.scan)?;
            teacher_move(
                graph,
                graph.index_of(&q.viewpoint)?,
                graph.index_of(&q.goal)?,
            )
        })
        .collect();
    results.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn star() -> ScanGraph {
        // centre 0 with neighbours along +y, +x, -y (and up), -x
        ScanGraph::from_parts(
            "star",
            (0..5).map(|i| format!("v{i}")).collect(),
            vec![
                [0.0, 0.0, 0.0],
                [0.0, 2.0, 0.0],
                [2.0, 0.0, 0.0],
                [0.0, -2.0, 2.0],
                [-2.0, 0.0, 0.0],
            ],
            &[(0, 1), (0, 2), (0, 3), (0, 4)],
        )
        .unwrap()
    }

    #[test]
    fn headings_go_clockwise_from_plus_y() {
        let dirs = navigable(&star(), 0);
        let headings: Vec<f64> = dirs.iter().map(|d| d.heading.to_degrees()).collect();
        for (got, want) in headings.iter().zip([0.0, 90.0, 180.0, 270.0]) {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
        assert_eq!(
            dirs.iter().map(|d| d.view_index).collect::<Vec<_>>(),
            vec![12, 15, 24 + 6, 21]
        );
        assert!((dirs[2].elevation - PI / 4.0).abs() < 1e-12);
        assert!((dirs[2].distance - 8f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn view_index_wraps_and_clips() {
        // 350 degrees is nearest to heading index 0
        assert_eq!(view_index(350f64.to_radians(), 0.0), 12);
        // steep up / down clip to the top / bottom rows
        assert_eq!(view_index(0.0, 1.5), 24);
        assert_eq!(view_index(0.0, -1.5), 0);
        assert_eq!(view_index(29f64.to_radians(), 14f64.to_radians()), 13);
        assert_eq!(view_index(29f64.to_radians(), 16f64.to_radians()), 25);
    }

    #[test]
    fn teacher_stops_at_the_goal_and_otherwise_moves_along_a_shortest_path() {
        let g = star();
        let at_goal = teacher_move(&g, 2, 2).unwrap();
        assert_eq!(
            at_goal,
            TeacherMove {
                next: 2,
                action: None
            }
        );
        let m = teacher_move(&g, 1, 3).unwrap();
        assert_eq!(m.next, 0);
        assert_eq!(m.action, Some(0));
        assert_eq!(teacher_move(&g, 0, 4).unwrap().action, Some(3));
    }

    #[test]
    fn teacher_reports_unreachable_goals() {
        let g = ScanGraph::from_parts(
            "split",
            vec!["a".into(), "b".into()],
            vec![[0.0; 3], [1.0, 0.0, 0.0]],
            &[],
        )
        .unwrap();
        let err = teacher_move(&g, 0, 1).unwrap_err();
        assert!(
            matches!(err, crate::CoreError::NoPath { .. }),
            "not NoPath: {err:?}"
        );
        assert_eq!(
            err.to_string(),
            "scan 'split': 'b' is not reachable from 'a'"
        );
    }
}
