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
    pub scans: Vec<ScanGraph>,
    by_name: HashMap<String, usize>,
}

const SUFFIX: &str = "_connectivity.json";

impl World {
    pub fn from_scans(scans: Vec<ScanGraph>) -> Result<Self> {
        let mut by_name = HashMap::with_capacity(scans.len());
        for (i, s) in scans.iter().enumerate() {
            if by_name.insert(s.name.clone(), i).is_some() {
                return Err(CoreError::InvalidInput(format!("scan '{}' given twice", s.name)));
            }
        }
        Ok(World { scans, by_name })
    }

    /// Loads `scans` (all `*_connectivity.json` files of the directory when `None`), sorted by
    /// name, parsing files in parallel.
    pub fn load(dir: &Path, scans: Option<&[String]>) -> Result<Self> {
        let names: Vec<String> = match scans {
            Some(list) => list.to_vec(),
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

    pub fn scan_names(&self) -> Vec<String> {
        self.scans.iter().map(|s| s.name.clone()).collect()
    }
}

/// Parses one connectivity file with the official graph rule: nodes are the included
/// viewpoints, and i-j is an edge when either endpoint lists the other as unobstructed.
pub fn load_scan(path: &Path, scan: &str) -> Result<ScanGraph> {
    let malformed = |message: String| CoreError::Malformed {
        path: PathBuf::from(path),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|source| CoreError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let records: Vec<ConnectivityRecord> =
        serde_json::from_str(&text).map_err(|e| malformed(e.to_string()))?;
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
