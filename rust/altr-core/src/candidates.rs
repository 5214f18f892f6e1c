//! Batched candidates: the navigable directions of B agents as padded, row-major arrays, with
//! headings relative to each agent's own heading, for environments that step many agents at
//! once without one object per neighbour.
//!
//! ```
//! use altr_core::candidates::{batch_candidates, CandidateQuery};
//! use altr_core::graph::ScanGraph;
//! use altr_core::World;
//! let g = ScanGraph::from_parts(
//!     "toy",
//!     vec!["a".into(), "b".into(), "c".into()],
//!     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], // b at +x (90 deg), c at +y (0 deg)
//!     &[(0, 1), (0, 2)],
//! ).unwrap();
//! let world = World::from_scans(vec![g]).unwrap();
//! let facing_b = CandidateQuery { scan: "toy".into(), viewpoint: "a".into(), heading: std::f64::consts::FRAC_PI_2 };
//! let c = batch_candidates(&world, &[facing_b]).unwrap();
//! assert_eq!((c.batch, c.width), (1, 2));
//! assert_eq!(c.index, vec![1, 2]);
//! assert!(c.heading[0].abs() < 1e-12); // b is straight ahead
//! assert!((c.heading[1] + std::f64::consts::FRAC_PI_2).abs() < 1e-12); // c is 90 deg to the left
//! ```

use crate::error::{CoreError, Result};
use crate::navigation::navigable;
use crate::world::World;
use std::f64::consts::{PI, TAU};

/// Where one agent stands and which way it faces (radians, from +y clockwise).
#[derive(Debug, Clone)]
pub struct CandidateQuery {
    pub scan: String,
    pub viewpoint: String,
    pub heading: f64,
}

/// The candidates of a batch as `batch x width` row-major arrays (`width` = the most
/// neighbours any agent of the batch has). Padded slots have `mask` false, `index` and
/// `view_index` -1 and zeros elsewhere. Row b lists agent b's neighbours in the order of
/// [`navigable`] (neighbour index order).
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateArrays {
    pub batch: usize,
    pub width: usize,
    /// Neighbour index in its scan's viewpoint order.
    pub index: Vec<i64>,
    /// Heading of the neighbour relative to the agent's heading, wrapped to (-pi, pi].
    pub heading: Vec<f64>,
    /// Absolute heading of the neighbour in [0, 2 pi) (the agent's heading after the move).
    pub absolute_heading: Vec<f64>,
    pub elevation: Vec<f64>,
    pub distance: Vec<f64>,
    pub view_index: Vec<i64>,
    pub mask: Vec<bool>,
}

/// `heading - reference` wrapped to (-pi, pi].
pub fn relative_heading(heading: f64, reference: f64) -> f64 {
    let mut d = (heading - reference).rem_euclid(TAU); // [0, 2 pi]
    if d > PI {
        d -= TAU;
    }
    if d <= -PI {
        d += TAU;
    }
    d
}

/// Candidates of every query; the first failing query in order (an unknown scan or viewpoint,
/// a non-finite heading) decides the error, labelled with its position in the batch. The work
/// per agent is a handful of neighbours, so the batch runs on the calling thread: waking a
/// thread pool costs more than the lookups (measured by `python -m altr.bench agents`).
pub fn batch_candidates(world: &World, queries: &[CandidateQuery]) -> Result<CandidateArrays> {
    let per_agent: Vec<Result<Vec<crate::navigation::Navigable>>> = queries
        .iter()
        .enumerate()
        .map(|(b, q)| {
            let inner = || -> Result<_> {
                if !q.heading.is_finite() {
                    return Err(CoreError::InvalidInput(format!(
                        "heading {} is not finite",
                        q.heading
                    )));
                }
                let graph = world.scan(&q.scan)?;
                Ok(navigable(graph, graph.index_of(&q.viewpoint)?))
            };
            inner().map_err(|e| e.in_item(format!("agent {b}")))
        })
        .collect();
    let per_agent: Vec<_> = per_agent.into_iter().collect::<Result<_>>()?;
    let batch = queries.len();
    let width = per_agent.iter().map(Vec::len).max().unwrap_or(0);
    let n = batch * width;
    let mut out = CandidateArrays {
        batch,
        width,
        index: vec![-1; n],
        heading: vec![0.0; n],
        absolute_heading: vec![0.0; n],
        elevation: vec![0.0; n],
        distance: vec![0.0; n],
        view_index: vec![-1; n],
        mask: vec![false; n],
    };
    for (b, (dirs, q)) in per_agent.iter().zip(queries).enumerate() {
        for (k, d) in dirs.iter().enumerate() {
            let i = b * width + k;
            out.index[i] = d.neighbour as i64;
            out.heading[i] = relative_heading(d.heading, q.heading);
            out.absolute_heading[i] = d.heading;
            out.elevation[i] = d.elevation;
            out.distance[i] = d.distance;
            out.view_index[i] = d.view_index as i64;
            out.mask[i] = true;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::ScanGraph;

    fn world() -> World {
        let star = ScanGraph::from_parts(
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
        .unwrap();
        World::from_scans(vec![star]).unwrap()
    }

    fn q(vp: &str, heading_deg: f64) -> CandidateQuery {
        CandidateQuery {
            scan: "star".into(),
            viewpoint: vp.into(),
            heading: heading_deg.to_radians(),
        }
    }

    #[test]
    fn relative_headings_wrap_into_half_open_interval() {
        assert!((relative_heading(0.0, PI) - PI).abs() < 1e-12); // behind is +pi, never -pi
        assert!((relative_heading(PI, 0.0) - PI).abs() < 1e-12);
        assert!((relative_heading(0.1, TAU - 0.1) - 0.2).abs() < 1e-12);
        assert!((relative_heading(TAU - 0.1, 0.1) + 0.2).abs() < 1e-12);
        assert!((relative_heading(1.0, 1.0 + 4.0 * TAU)).abs() < 1e-9);
    }

    #[test]
    fn padded_rows_and_relative_headings() {
        let c = batch_candidates(&world(), &[q("v0", 90.0), q("v2", 0.0)]).unwrap();
        assert_eq!((c.batch, c.width), (2, 4));
        assert_eq!(c.index, vec![1, 2, 3, 4, 0, -1, -1, -1]);
        assert_eq!(
            c.mask,
            vec![true, true, true, true, true, false, false, false]
        );
        let deg: Vec<f64> = c.heading.iter().map(|h| h.to_degrees()).collect();
        for (got, want) in deg
            .iter()
            .zip([-90.0, 0.0, 90.0, 180.0, -90.0, 0.0, 0.0, 0.0])
        {
            assert!((got - want).abs() < 1e-9, "{deg:?}");
        }
        assert_eq!(c.view_index[..5], [12, 15, 30, 21, 21]);
        assert_eq!(c.view_index[5..], [-1, -1, -1]);
        assert!((c.distance[2] - 8f64.sqrt()).abs() < 1e-12);
        assert!((c.absolute_heading[4] - 1.5 * PI).abs() < 1e-12);
    }

    #[test]
    fn empty_batch_and_errors_name_the_agent() {
        let c = batch_candidates(&world(), &[]).unwrap();
        assert_eq!((c.batch, c.width), (0, 0));
        let err = batch_candidates(&world(), &[q("v0", 0.0), q("nope", 0.0)]).unwrap_err();
        assert!(matches!(err.root(), CoreError::UnknownViewpoint { .. }));
        assert!(err.to_string().contains("agent 1"), "{err}");
        let mut bad = q("v0", 0.0);
        bad.heading = f64::NAN;
        let err = batch_candidates(&world(), &[bad]).unwrap_err().to_string();
        assert!(
            err.contains("agent 0") && err.contains("not finite"),
            "{err}"
        );
        let mut other = q("v0", 0.0);
        other.scan = "elsewhere".into();
        let err = batch_candidates(&world(), &[other]).unwrap_err();
        assert!(matches!(err.root(), CoreError::UnknownScan(_)));
    }
}
