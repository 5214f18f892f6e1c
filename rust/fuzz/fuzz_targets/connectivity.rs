//! A connectivity file's text, parsed in memory: it must give a graph or an error naming the
//! file, never a panic, a hang or a huge allocation; and a graph it gives must be usable by
//! everything downstream (shortest paths, walks, teacher moves, navigable directions).
#![no_main]

use altr_core::navigation::{navigable, teacher_move};
use altr_core::world::parse_scan;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

const PATH: &str = "/fuzz/scan_connectivity.json";

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return; // load_scan reads with read_to_string: invalid UTF-8 is an Io error there
    };
    let graph = match parse_scan(Path::new(PATH), "scan", text) {
        Ok(graph) => graph,
        Err(err) => {
            let message = err.to_string();
            assert!(message.contains(PATH), "error without the file: {message}");
            return;
        }
    };
    let n = graph.len();
    assert_eq!(graph.viewpoints().len(), n);
    // an edge makes its ends reachable, at a finite distance no longer than the edge
    for (a, b) in graph.edges() {
        let (d, w) = (graph.distance(a, b), graph.edge_length(a, b).unwrap());
        assert!(
            d.is_finite() && d <= w,
            "edge {a}-{b} of length {w}, distance {d}"
        );
    }
    for s in 0..n {
        for t in 0..n {
            let d = graph.distance(s, t);
            assert!(d >= 0.0 && !d.is_nan(), "distance {d}");
            match graph.shortest_path(s, t) {
                Some(path) => {
                    assert!(graph.is_walk(&path));
                    assert_eq!((path[0], path[path.len() - 1]), (s, t));
                    assert!(graph.path_length(&path).is_ok());
                    assert!(teacher_move(&graph, s, t).is_ok());
                }
                None => assert!(teacher_move(&graph, s, t).is_err()),
            }
        }
        for step in navigable(&graph, s) {
            assert!(step.view_index < 36);
        }
    }
});
