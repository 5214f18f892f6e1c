//! Batched negative path mining (`altr_core.mining`) for Python: argument checks, the GIL
//! released while mining, viewpoint ids shared between output lists.

use crate::errors::to_py;
use crate::world::World;
use altr_core::mining::{self as core, MinedNegatives, MiningConfig, NegativeKind};
use altr_core::ScanGraph;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyList, PySequence, PyString, PyTuple};
use std::collections::HashMap;

/// The strings of a batch of positives, one reference held to each while mining borrows their
/// UTF-8 text (no copies), with the GIL released.
struct PositiveStrings<'py> {
    scans: Vec<Bound<'py, PyString>>,
    /// Every positive's viewpoint ids, back to back; positive `i` ends at `ends[i]`.
    ids: Vec<Bound<'py, PyString>>,
    ends: Vec<usize>,
}

/// Reads `positives` as a list of (scan, [viewpoint, ...]) pairs (tuples or lists).
fn read_positives<'py>(positives: &Bound<'py, PyAny>) -> PyResult<PositiveStrings<'py>> {
    let mut out = PositiveStrings {
        scans: Vec::new(),
        ids: Vec::new(),
        ends: Vec::new(),
    };
    for (i, item) in positives.try_iter()?.enumerate() {
        let item = item?;
        let read = (|| -> PyResult<()> {
            if item.is_instance_of::<PyString>() || item.len()? != 2 {
                return Err(PyTypeError::new_err("not a pair"));
            }
            let scan = item.get_item(0)?.cast_into::<PyString>()?;
            scan.to_str()?; // a str without UTF-8 form fails here, not while mining
            let ids = item.get_item(1)?;
            if ids.is_instance_of::<PyString>() {
                return Err(PyTypeError::new_err(
                    "the viewpoints are one str, not a sequence",
                ));
            }
            for id in ids.cast::<PySequence>()?.try_iter()? {
                let id = id?.cast_into::<PyString>()?;
                id.to_str()?;
                out.ids.push(id);
            }
            out.scans.push(scan);
            out.ends.push(out.ids.len());
            Ok(())
        })();
        read.map_err(|e| {
            PyTypeError::new_err(format!(
                "positives[{i}] must be a (scan, [viewpoint, ...]) pair of str and a sequence of str: {e}"
            ))
        })?;
        // a failed pair may have pushed some ids; they are never read (the call fails)
    }
    Ok(out)
}

fn count(name: &str, value: i64) -> PyResult<usize> {
    usize::try_from(value)
        .map_err(|_| PyValueError::new_err(format!("{name} must be >= 0, got {value}")))
}

fn config(ps: i64, rw: i64, pr: i64, min_distance: f64, seed: i128) -> PyResult<MiningConfig> {
    let seed = u64::try_from(seed)
        .map_err(|_| PyValueError::new_err(format!("seed must be in [0, 2**64), got {seed}")))?;
    Ok(MiningConfig {
        ps: count("ps", ps)?,
        rw: count("rw", rw)?,
        pr: count("pr", pr)?,
        min_distance,
        seed,
    })
}

fn threads(value: Option<i64>) -> PyResult<Option<usize>> {
    match value {
        None => Ok(None),
        Some(n) if n >= 1 => Ok(Some(n as usize)),
        Some(n) => Err(PyValueError::new_err(format!(
            "threads must be >= 1 or None, got {n}"
        ))),
    }
}

/// Validates and mines with the GIL released; the result borrows `world`.
fn run<'w>(
    py: Python<'_>,
    world: &'w altr_core::World,
    positives: &Bound<'_, PyAny>,
    config: MiningConfig,
    threads: Option<usize>,
) -> PyResult<MinedNegatives<'w>> {
    let strings = read_positives(positives)?;
    // to_str cannot fail here: read_positives checked every string
    let scans = strings
        .scans
        .iter()
        .map(|s| s.to_str())
        .collect::<PyResult<Vec<_>>>()?;
    let ids = strings
        .ids
        .iter()
        .map(|s| s.to_str())
        .collect::<PyResult<Vec<_>>>()?;
    let starts = std::iter::once(0).chain(strings.ends.iter().copied());
    let batch: Vec<(&str, &[&str])> = scans
        .iter()
        .zip(starts.zip(&strings.ends))
        .map(|(&scan, (start, &end))| (scan, &ids[start..end]))
        .collect();
    py.detach(|| core::mine_negatives(world, &batch, &config, threads))
        .map_err(to_py)
}

/// Pauses Python's cyclic garbage collector while the output (tens of thousands of lists and
/// tuples, none of them in a cycle) is built: otherwise every 700 new containers trigger a
/// collection that scans them all again, about a third of the call's time. The caller's
/// setting is restored on drop, also when building fails.
struct GcPause {
    was_enabled: bool,
}

impl GcPause {
    fn new(_py: Python<'_>) -> Self {
        // SAFETY: the GIL is held (a `Python` token exists); PyGC_Disable returns the previous
        // state (1 enabled, 0 disabled).
        let was_enabled = unsafe { pyo3::ffi::PyGC_Disable() } == 1;
        GcPause { was_enabled }
    }
}

impl Drop for GcPause {
    fn drop(&mut self) {
        if self.was_enabled {
            // SAFETY: dropped inside the binding function, with the GIL still held.
            unsafe { pyo3::ffi::PyGC_Enable() };
        }
    }
}

/// Python lists of viewpoint ids that share one str object per viewpoint.
struct Ids<'py> {
    py: Python<'py>,
    tables: Vec<Vec<Bound<'py, PyString>>>,
    slot_of_graph: HashMap<*const ScanGraph, usize>,
    /// The last graph looked up (negatives come grouped by positive, so mostly a hit).
    last: Option<(*const ScanGraph, usize)>,
}

impl<'py> Ids<'py> {
    fn new(py: Python<'py>) -> Self {
        Ids {
            py,
            tables: Vec::new(),
            slot_of_graph: HashMap::new(),
            last: None,
        }
    }

    fn path(&mut self, graph: &ScanGraph, path: &[usize]) -> PyResult<Bound<'py, PyList>> {
        let key = graph as *const ScanGraph;
        let slot = match self.last {
            Some((k, slot)) if k == key => slot,
            _ => {
                let (py, tables) = (self.py, &mut self.tables);
                let slot = *self.slot_of_graph.entry(key).or_insert_with(|| {
                    tables.push(
                        graph
                            .viewpoints()
                            .iter()
                            .map(|v| PyString::new(py, v))
                            .collect(),
                    );
                    tables.len() - 1
                });
                self.last = Some((key, slot));
                slot
            }
        };
        let strings = &self.tables[slot];
        PyList::new(self.py, path.iter().map(|&v| &strings[v]))
    }
}

/// Negative paths for every reference path of a batch (paper, "Mining Negative Paths").
///
/// `positives` is a list of `(scan, [viewpoint, ...])` reference paths. For each, up to
/// `ps + rw + pr` negatives come back as `(positive_index, kind, path)`, ordered by positive
/// index, then kind "ps", "rw", "pr":
///
/// - "ps" (path substitution): another path of the batch from the same scan whose viewpoint
///   sequence differs from the positive's;
/// - "rw" (random walk): a walk along edges that visits no viewpoint twice, with as many edges
///   as the reference, that starts at the reference start and ends at least `min_distance`
///   metres (geodesic) from every reference viewpoint, or ends at the reference goal and
///   starts that far away;
/// - "pr" (partial reordering): the same first and last viewpoint with the interior in a
///   different order (paths of 4 or more viewpoints); not necessarily a walk.
///
/// Negatives of one kind for one positive are distinct. Where a guarantee cannot be met
/// (a tiny scan, no other path in the batch) fewer come back, and never more than 1000 of one
/// kind per positive; see `mine_negatives_arrays` for per-positive counts. Deterministic in
/// `seed` whatever `threads` (None: all cores; at most 8 per core or 256, whichever is more).
///
/// Raises KeyError for an unknown scan or viewpoint, ValueError for an empty path, a move
/// that is not an edge, or a bad parameter, TypeError for a malformed positive; the message
/// names the positive.
#[pyfunction]
#[pyo3(signature = (world, positives, *, ps=4, rw=3, pr=3, min_distance=5.0, seed=0, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn mine_negatives<'py>(
    py: Python<'py>,
    world: &World,
    positives: &Bound<'py, PyAny>,
    ps: i64,
    rw: i64,
    pr: i64,
    min_distance: f64,
    seed: i128,
    threads: Option<i64>,
) -> PyResult<Bound<'py, PyList>> {
    let config = config(ps, rw, pr, min_distance, seed)?;
    let inner = world.inner.clone();
    let mined = run(py, &inner, positives, config, self::threads(threads)?)?;
    let kinds = NegativeKind::ALL.map(|k| PyString::intern(py, k.as_str()));
    let _gc = GcPause::new(py);
    let mut ids = Ids::new(py);
    // one int object per positive, shared by its negatives (they come grouped by positive)
    let mut current: Option<(usize, Bound<'py, PyAny>)> = None;
    let rows = mined
        .negatives
        .iter()
        .map(|n| {
            let index = match &current {
                Some((i, obj)) if *i == n.positive => obj.clone(),
                _ => {
                    let obj = n.positive.into_pyobject(py)?.into_any();
                    current = Some((n.positive, obj.clone()));
                    obj
                }
            };
            let path = ids.path(mined.graphs[n.positive], mined.path(n))?;
            PyTuple::new(
                py,
                [
                    index,
                    kinds[n.kind.code()].clone().into_any(),
                    path.into_any(),
                ],
            )
        })
        .collect::<PyResult<Vec<_>>>()?;
    PyList::new(py, rows)
}

/// Mined negatives as arrays, for training loops that batch by positive.
#[pyclass(module = "altr_core", frozen)]
pub struct MinedNegativeArrays {
    /// (P, 3) int64: negatives of each kind ("ps", "rw", "pr" columns) per positive.
    #[pyo3(get)]
    counts: Py<PyArray2<i64>>,
    /// (N,) int64: the positive of each negative (non-decreasing).
    #[pyo3(get)]
    positive_index: Py<PyArray1<i64>>,
    /// (N,) int8: the kind of each negative, 0 = "ps", 1 = "rw", 2 = "pr".
    #[pyo3(get)]
    kind: Py<PyArray1<i8>>,
    /// N viewpoint-id lists, in the order of the arrays.
    #[pyo3(get)]
    paths: Py<PyList>,
}

#[pymethods]
impl MinedNegativeArrays {
    /// Kind names in code order.
    #[classattr]
    const KINDS: (&'static str, &'static str, &'static str) = ("ps", "rw", "pr");

    fn __len__(&self, py: Python<'_>) -> usize {
        self.paths.bind(py).len()
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "MinedNegativeArrays({} positives, {} negatives)",
            self.counts.bind(py).shape()[0],
            self.paths.bind(py).len()
        )
    }
}

/// `mine_negatives` with the same arguments and the same negatives, returned as
/// `MinedNegativeArrays` (per-positive counts, int arrays of positive index and kind code,
/// and the paths).
#[pyfunction]
#[pyo3(signature = (world, positives, *, ps=4, rw=3, pr=3, min_distance=5.0, seed=0, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn mine_negatives_arrays(
    py: Python<'_>,
    world: &World,
    positives: &Bound<'_, PyAny>,
    ps: i64,
    rw: i64,
    pr: i64,
    min_distance: f64,
    seed: i128,
    threads: Option<i64>,
) -> PyResult<MinedNegativeArrays> {
    let config = config(ps, rw, pr, min_distance, seed)?;
    let inner = world.inner.clone();
    let mined = run(py, &inner, positives, config, self::threads(threads)?)?;
    let flat_counts: Vec<i64> = mined.counts.iter().flatten().map(|&c| c as i64).collect();
    let counts = PyArray1::from_vec(py, flat_counts).reshape([mined.counts.len(), 3])?;
    let positive_index: Vec<i64> = mined.negatives.iter().map(|n| n.positive as i64).collect();
    let kind: Vec<i8> = mined
        .negatives
        .iter()
        .map(|n| n.kind.code() as i8)
        .collect();
    let mut ids = Ids::new(py);
    let paths = mined
        .negatives
        .iter()
        .map(|n| ids.path(mined.graphs[n.positive], mined.path(n)))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(MinedNegativeArrays {
        counts: counts.unbind(),
        positive_index: positive_index.into_pyarray(py).unbind(),
        kind: kind.into_pyarray(py).unbind(),
        paths: PyList::new(py, paths)?.unbind(),
    })
}
