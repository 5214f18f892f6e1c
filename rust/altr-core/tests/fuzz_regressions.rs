//! Hostile connectivity files kept from fuzzing (`make fuzz`, targets in `rust/fuzz/`): each
//! must be refused with an error that names the file, never a panic and never a graph.
//! `edge_longer_than_f64.json` broke the connectivity target's property (an edge whose ends
//! were "unreachable" from each other) before `ScanGraph::from_parts` refused overflowing
//! edge lengths.

use altr_core::world::parse_scan;
use std::path::Path;

#[test]
fn every_kept_input_is_an_error_naming_the_file() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let err = match parse_scan(&path, "regression", &text) {
            Ok(graph) => panic!("{}: parsed into {} viewpoints", path.display(), graph.len()),
            Err(err) => err.to_string(),
        };
        assert!(err.contains(&path.display().to_string()), "{err}");
        seen += 1;
    }
    assert_eq!(seen, 4, "kept inputs in {}", dir.display());
}
