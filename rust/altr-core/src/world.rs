//! A set of scans loaded from Matterport3D connectivity files
//! (`<scan>_connectivity.json`, format in the R2R data README).

use crate::error::{CoreError, Result};
use crate::graph::ScanGraph;
use rayon::prelude::*;
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

#[derive(Deserialize)]
struct ConnectivityRecord {
    image_id: String,
    pose: Vec<f64>,
    included: bool,
    unobstructed: Vec<bool>,
}

#[derive(Debug, Clone, Default)]
pub struct World {
    /// Private like `ScanGraph`'s fields, so that `by_name` always indexes it.
    scans: Vec<ScanGraph>,
    by_name: HashMap<String, usize>,
}

const SUFFIX: &str = "_connectivity.json";

impl World {
    pub fn from_scans(scans: Vec<ScanGraph>) -> Result<Self> {
        let mut by_name = HashMap::with_capacity(scans.len());
        for (i, s) in scans.iter().enumerate() {
            if by_name.insert(s.name().to_string(), i).is_some() {
                return Err(CoreError::InvalidInput(format!(
                    "scan '{}' given twice",
                    s.name()
                )));
            }
        }
        Ok(World { scans, by_name })
    }

    /// Loads `scans` (all `*_connectivity.json` files of the directory when `None`), sorted by
    /// name whatever the order asked for, parsing files in parallel.
    pub fn load(dir: &Path, scans: Option<&[String]>) -> Result<Self> {
        let names: Vec<String> = match scans {
            Some(list) => {
                let mut names = list.to_vec();
                names.sort();
                names
            }
            None => {
                let entries = std::fs::read_dir(dir).map_err(|source| CoreError::Io {
                    path: dir.to_path_buf(),
                    source,
                })?;
                let mut names = Vec::new();
                for entry in entries {
                    let entry = entry.map_err(|source| CoreError::Io {
                        path: dir.to_path_buf(),
                        source,
                    })?;
                    let file = entry.file_name().to_string_lossy().into_owned();
                    if let Some(scan) = file.strip_suffix(SUFFIX) {
                        names.push(scan.to_string());
                    }
                }
                if names.is_empty() {
                    return Err(CoreError::InvalidInput(format!(
                        "{}: no *{SUFFIX} files in this directory",
                        dir.display()
                    )));
                }
                names.sort();
                names
            }
        };
        if let Some(bad) = names
            .iter()
            .find(|s| s.is_empty() || s.contains(['/', '\\']) || s.as_str() == "..")
        {
            // A scan id is a file-name stem, never a path: refuse "../x" before it is joined.
            return Err(CoreError::InvalidInput(format!(
                "scan id '{bad}' is not a plain scan name (it looks like a path)"
            )));
        }
        let graphs: Result<Vec<ScanGraph>> = names
            .par_iter()
            .map(|scan| load_scan(&dir.join(format!("{scan}{SUFFIX}")), scan))
            .collect();
        World::from_scans(graphs?)
    }

    pub fn scan(&self, name: &str) -> Result<&ScanGraph> {
        self.by_name
            .get(name)
            .map(|&i| &self.scans[i])
            .ok_or_else(|| CoreError::UnknownScan(name.to_string()))
    }

    /// The scans, sorted by name when loaded from a directory.
    pub fn scans(&self) -> &[ScanGraph] {
        &self.scans
    }

    pub fn scan_names(&self) -> Vec<String> {
        self.scans.iter().map(|s| s.name().to_string()).collect()
    }

    /// Recomputes every scan's all-pairs distance matrix from its adjacency (scans and sources
    /// in parallel) without touching the stored ones. This is the shortest-path work of
    /// [`World::load`] on its own, for benchmarks and cross-checks.
    pub fn recompute_all_pairs(&self) -> Vec<Vec<f64>> {
        self.scans
            .par_iter()
            .map(|g| crate::shortest_paths::all_pairs(g.adjacency()))
            .collect()
    }

    /// Recomputes every scan's all-pairs distances like [`World::recompute_all_pairs`] but
    /// keeps only the sum of the finite entries (scan sums added in scan order, so the value
    /// does not depend on the thread count); each matrix is dropped as soon as it is summed.
    pub fn all_pairs_checksum(&self) -> f64 {
        let sums: Vec<f64> = self
            .scans
            .par_iter()
            .map(|g| {
                crate::shortest_paths::all_pairs(g.adjacency())
                    .iter()
                    .filter(|d| d.is_finite())
                    .sum::<f64>()
            })
            .collect();
        sums.iter().sum()
    }
}

/// Parses one connectivity file with the official graph rule: nodes are the included
/// viewpoints, and i-j is an edge when either endpoint lists the other as unobstructed.
pub fn load_scan(path: &Path, scan: &str) -> Result<ScanGraph> {
    let text = std::fs::read_to_string(path).map_err(|source| CoreError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_scan(path, scan, &text)
}

/// Parses the text of one connectivity file (see [`load_scan`]); `path` only names the file
/// in errors. Separate from the reading so that the parser can be fuzzed in memory.
pub fn parse_scan(path: &Path, scan: &str, text: &str) -> Result<ScanGraph> {
    let malformed = |message: String| CoreError::Malformed {
        path: PathBuf::from(path),
        message,
    };
    let records: Vec<ConnectivityRecord> =
        serde_json::from_str(text).map_err(|e| malformed(e.to_string()))?;
    let n_all = records.len();
    let mut new_index = vec![usize::MAX; n_all];
    let mut viewpoints = Vec::new();
    let mut positions = Vec::new();
    for (i, r) in records.iter().enumerate() {
        if r.pose.len() != 16 {
            return Err(malformed(format!(
                "viewpoint '{}' has a pose of {} numbers, expected 16",
                r.image_id,
                r.pose.len()
            )));
        }
        if r.unobstructed.len() != n_all {
            return Err(malformed(format!(
                "viewpoint '{}' has {} unobstructed flags for {} viewpoints",
                r.image_id,
                r.unobstructed.len(),
                n_all
            )));
        }
        if r.included {
            new_index[i] = viewpoints.len();
            viewpoints.push(r.image_id.clone());
            positions.push([r.pose[3], r.pose[7], r.pose[11]]);
        }
    }
    let mut edges = Vec::new();
    for (i, r) in records.iter().enumerate() {
        if !r.included {
            continue;
        }
        for (j, &open) in r.unobstructed.iter().enumerate() {
            if open && records[j].included && i != j {
                edges.push((new_index[i], new_index[j]));
            }
        }
    }
    ScanGraph::from_parts(scan, viewpoints, positions, &edges).map_err(|e| match e {
        CoreError::InvalidInput(m) => malformed(m),
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory under the system temp dir (removed by the caller's guard).
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(tag: &str) -> Self {
            let dir = std::env::temp_dir().join(format!(
                "altr-core-{tag}-{}-{:?}",
                std::process::id(),
                std::thread::current().id()
            ));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            TempDir(dir)
        }
        fn write(&self, scan: &str, text: &str) -> PathBuf {
            let path = self.0.join(format!("{scan}{SUFFIX}"));
            std::fs::write(&path, text).unwrap();
            path
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn record(id: &str, xyz: [f64; 3], included: bool, unobstructed: &[bool]) -> String {
        let mut pose = [0.0; 16];
        (pose[3], pose[7], pose[11]) = (xyz[0], xyz[1], xyz[2]);
        format!(
            r#"{{"image_id": "{id}", "pose": {pose:?}, "included": {included}, "visible": {unobstructed:?}, "unobstructed": {unobstructed:?}, "height": 1.5}}"#
        )
    }

    #[test]
    fn official_rule_one_sided_flags_make_an_edge_and_excluded_viewpoints_vanish() {
        let dir = TempDir::new("rule");
        let records = [
            record("a", [0.0, 0.0, 0.0], true, &[false, true, false, true]),
            record("x", [5.0, 0.0, 0.0], false, &[true, false, true, false]),
            record("b", [0.0, 3.0, 4.0], true, &[false, true, false, false]),
            // only d lists a: still an undirected edge
            record("d", [0.0, 1.0, 0.0], true, &[true, false, false, false]),
        ];
        dir.write("s", &format!("[{}]", records.join(",")));
        let world = World::load(&dir.0, None).unwrap();
        let g = world.scan("s").unwrap();
        assert_eq!(g.viewpoints(), vec!["a", "b", "d"]);
        assert_eq!(g.edges(), vec![(0, 2)]);
        assert_eq!(g.distance(0, 2), 1.0);
        assert!(g.distance(0, 1).is_infinite());
        assert!(g.is_walk(&[0, 2, 2, 0]));
        assert!(!g.is_walk(&[0, 1]));
        assert!(!g.is_walk(&[]));
    }

    #[test]
    fn explicit_scan_lists_load_sorted() {
        let dir = TempDir::new("sorted");
        for (scan, n) in [("b", 2), ("a", 1), ("c", 3)] {
            let flags = vec![false; n];
            let records: Vec<String> = (0..n)
                .map(|i| record(&format!("{scan}{i}"), [i as f64, 0.0, 0.0], true, &flags))
                .collect();
            dir.write(scan, &format!("[{}]", records.join(",")));
        }
        let asked = ["c", "a", "b"].map(String::from);
        let world = World::load(&dir.0, Some(&asked)).unwrap();
        assert_eq!(world.scan_names(), vec!["a", "b", "c"]);
        for (scan, n) in [("a", 1), ("b", 2), ("c", 3)] {
            assert_eq!(world.scan(scan).unwrap().len(), n);
        }
    }

    #[test]
    fn load_errors_name_the_culprit() {
        let dir = TempDir::new("errors");
        let err = World::load(&dir.0.join("absent"), None).unwrap_err();
        assert!(matches!(err, CoreError::Io { .. }), "{err}");
        let err = World::load(&dir.0, None).unwrap_err().to_string();
        assert!(err.contains("no *_connectivity.json files"), "{err}");

        let path = dir.write("bad", "[{");
        let err = World::load(&dir.0, None).unwrap_err().to_string();
        assert!(
            err.contains(&path.display().to_string()) && err.contains("malformed"),
            "{err}"
        );

        let short =
            r#"[{"image_id": "v", "pose": [1, 2], "included": true, "unobstructed": [false]}]"#;
        dir.write("bad", short);
        let err = World::load(&dir.0, None).unwrap_err().to_string();
        assert!(
            err.contains("viewpoint 'v' has a pose of 2 numbers"),
            "{err}"
        );

        let err = World::load(&dir.0, Some(&["missing".to_string()])).unwrap_err();
        assert!(
            err.to_string().contains("missing_connectivity.json"),
            "{err}"
        );
        assert!(matches!(
            World::new_empty().scan("x"),
            Err(CoreError::UnknownScan(_))
        ));
    }

    impl World {
        fn new_empty() -> Self {
            World::default()
        }
    }
}
