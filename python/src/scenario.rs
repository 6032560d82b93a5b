//! `agritrain.Scenario`: a scenario file read and checked as the command line reads it,
//! its numbers set by the keys of sweep files (`unit.hopper.mass`), checked again after
//! every change.

use crate::py_err;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::path::{Path, PathBuf};

/// A checked scenario (`agritrain.Scenario`).
#[pyclass(module = "agritrain._native", from_py_object)]
#[derive(Clone)]
pub struct Scenario {
    pub inner: ::scenario::Scenario,
}

impl Scenario {
    fn checked(text: &str, path: &Path) -> PyResult<Scenario> {
        ::scenario::Scenario::parse(text, path)
            .map(|inner| Scenario { inner })
            .map_err(|e| py_err(e.into()))
    }
}

#[pymethods]
impl Scenario {
    /// Read and check a scenario file (TOML).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Scenario> {
        ::scenario::Scenario::load(&path)
            .map(|inner| Scenario { inner })
            .map_err(|e| py_err(e.into()))
    }

    /// Check a scenario given as TOML text; `path` names it in errors and is where its
    /// relative files (a grid) are found.
    #[staticmethod]
    #[pyo3(signature = (text, path = None))]
    fn from_toml(text: &str, path: Option<PathBuf>) -> PyResult<Scenario> {
        Self::checked(
            text,
            &path.unwrap_or_else(|| PathBuf::from("scenario.toml")),
        )
    }

    /// Set the number at `key` (`unit.<name or index>.<key>…` or `<section>.<key>…`, the
    /// keys of sweep files) and check the scenario again; the text keeps its comments.
    fn set(&mut self, key: &str, value: f64) -> PyResult<()> {
        let at = |why: String| {
            let e = ::scenario::ScenarioError::of_file(
                &self.inner.path.display().to_string(),
                format!("{key}: {why}"),
            );
            py_err(e.into())
        };
        let mut doc: toml_edit::DocumentMut =
            self.inner.text.parse().map_err(|e| at(format!("{e}")))?;
        ::scenario::set_number(&mut doc, key, value).map_err(at)?;
        let mut next = Self::checked(&doc.to_string(), &self.inner.path)?;
        next.inner.name = self.inner.name.clone();
        *self = next;
        Ok(())
    }

    /// The scenario's TOML text, as it would be written to the run folder.
    #[getter]
    fn text(&self) -> &str {
        &self.inner.text
    }

    /// The scenario's name (the run folder's and the outputs').
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// Where the scenario was read from (or the path it was given).
    #[getter]
    fn path(&self) -> PathBuf {
        self.inner.path.clone()
    }

    /// The simulated time of a run [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.schedule.duration
    }

    /// The units' names, front to back.
    #[getter]
    fn units(&self) -> Vec<String> {
        self.inner.units.iter().map(|u| u.name.clone()).collect()
    }

    /// The coupling of the units: exact, or macro with its H.
    #[getter]
    fn coupling(&self) -> String {
        self.inner.schedule.coupling.to_string()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, {} units, {} s, {})",
            self.inner.name,
            self.inner.units.len(),
            self.inner.schedule.duration,
            self.inner.schedule.coupling
        )
    }

    /// Pickled as its text and path (for Dask and multiprocessing): read again on the
    /// other side, so its relative files must be there too.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let rebuild = py.get_type::<Scenario>().getattr("_rebuild")?;
        let args = (
            self.inner.text.clone(),
            self.inner.path.clone(),
            self.inner.name.clone(),
        );
        (rebuild, args).into_pyobject(py)
    }

    #[staticmethod]
    fn _rebuild(text: &str, path: PathBuf, name: String) -> PyResult<Scenario> {
        let mut s = Self::checked(text, &path)?;
        s.inner.name = name;
        Ok(s)
    }
}
