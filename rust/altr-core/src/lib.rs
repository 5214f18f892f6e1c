//! `altr-core`: the graph work of the ALTR reproduction, in plain Rust.
//!
//! Matterport3D navigation graphs are small (at most a few hundred viewpoints) and static,
//! so every scan keeps its full geodesic distance matrix; everything else (shortest paths,
//! teacher actions, negative mining, rewards, metrics) reads from it.
//!
//! ```
//! use altr_core::graph::ScanGraph;
//! // a three-viewpoint corridor, 1 m between neighbours
//! let g = ScanGraph::from_parts(
//!     "toy",
//!     vec!["a".into(), "b".into(), "c".into()],
//!     vec![[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 2.0, 0.0]],
//!     &[(0, 1), (1, 2)],
//! ).unwrap();
//! assert_eq!(g.distance(0, 2), 2.0);
//! assert_eq!(g.shortest_path(0, 2).unwrap(), vec![0, 1, 2]);
//! ```

pub mod candidates;
pub mod error;
pub mod graph;
pub mod metrics;
pub mod mining;
pub mod navigation;
pub mod rewards;
pub mod rng;
pub mod shortest_paths;
pub mod world;

pub use error::{CoreError, Result};
pub use graph::ScanGraph;
pub use world::World;
