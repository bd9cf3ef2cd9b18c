//! `ridelab.RunResult`: one run's recording, metrics and solver statistics.

use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A finished run. `result.t` and `result["body.heave_acc"]` are NumPy arrays (each
/// channel's samples are moved into its array, not copied); `channels` lists the names in
/// recording order, `units` maps them to SI units, `metrics` is the `metrics` object of
/// metrics.json and `run_info` its `run` block (steps, rejected_steps, rhs_evals,
/// wall_time_s, real_time_factor).
#[pyclass(module = "ridelab", frozen)]
pub struct RunResult {
    t: Py<PyArray1<f64>>,
    names: Vec<String>,
    units: Vec<String>,
    descriptions: Vec<String>,
    arrays: Vec<Py<PyArray1<f64>>>,
    metrics: Vec<(String, String, f64)>,
    info: Vec<(&'static str, f64)>,
    seed: u64,
    samples: usize,
}

impl RunResult {
    pub fn new(py: Python<'_>, r: ridelab::study::RunResult, seed: u64) -> PyResult<Self> {
        let rtf = r.real_time_factor();
        let rec = r.recording;
        let samples = rec.t.len();
        let info = vec![
            ("steps", rec.stats.steps as f64),
            ("rejected_steps", rec.stats.rejected_steps as f64),
            ("rhs_evals", rec.stats.rhs_evals as f64),
            ("events", rec.stats.events as f64),
            ("duration_s", rec.duration),
            ("wall_time_s", r.wall_time_s),
            ("real_time_factor", rtf),
        ];
        let (names, units, descriptions) = rec.channels.into_iter().fold(
            (Vec::new(), Vec::new(), Vec::new()),
            |(mut n, mut u, mut d), c| {
                n.push(c.name);
                u.push(c.unit);
                d.push(c.description);
                (n, u, d)
            },
        );
        Ok(Self {
            t: rec.t.into_pyarray(py).unbind(),
            names,
            units,
            descriptions,
            arrays: rec
                .data
                .into_iter()
                .map(|v| v.into_pyarray(py).unbind())
                .collect(),
            metrics: r
                .metrics
                .iter()
                .map(|m| (m.name, m.unit, m.value))
                .collect(),
            info,
            seed,
            samples,
        })
    }
}

#[pymethods]
impl RunResult {
    /// Sample times in s.
    #[getter]
    fn t(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.t.clone_ref(py)
    }

    /// Channel names, in recording order (the columns of timeseries.csv after `t`).
    #[getter]
    fn channels(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Channel name → SI unit (channels.json).
    #[getter]
    fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("t", "s")?;
        for (n, u) in self.names.iter().zip(&self.units) {
            d.set_item(n, u)?;
        }
        Ok(d)
    }

    /// Channel name → what it is (channels.json).
    #[getter]
    fn descriptions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, u) in self.names.iter().zip(&self.descriptions) {
            d.set_item(n, u)?;
        }
        Ok(d)
    }

    /// Metric name → value (metrics.json `metrics`), ordered by name.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, _, v) in &self.metrics {
            d.set_item(n, v)?;
        }
        Ok(d)
    }

    /// Metric name → SI unit.
    #[getter]
    fn metric_units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, u, _) in &self.metrics {
            d.set_item(n, u)?;
        }
        Ok(d)
    }

    /// Solver statistics and timing: steps, rejected_steps, rhs_evals, events (ints),
    /// duration_s, wall_time_s, real_time_factor, and the seed.
    #[getter]
    fn run_info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.info {
            if matches!(*k, "steps" | "rejected_steps" | "rhs_evals" | "events") {
                d.set_item(k, *v as u64)?;
            } else {
                d.set_item(k, v)?;
            }
        }
        d.set_item("seed", self.seed)?;
        Ok(d)
    }

    /// The samples of one channel (KeyError naming the channels if there is none).
    fn __getitem__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyArray1<f64>>> {
        if name == "t" {
            return Ok(self.t.clone_ref(py));
        }
        match self.names.iter().position(|n| n == name) {
            Some(j) => Ok(self.arrays[j].clone_ref(py)),
            None => Err(PyKeyError::new_err(format!(
                "no channel `{name}`; this run has: {}",
                self.names.join(", ")
            ))),
        }
    }

    fn __contains__(&self, name: &str) -> bool {
        name == "t" || self.names.iter().any(|n| n == name)
    }

    fn __len__(&self) -> usize {
        self.names.len()
    }

    /// A pandas DataFrame: column `t` then every channel; the units in `df.attrs["units"]`.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py.import("pandas")?;
        let cols = self.columns(py)?;
        let df = pd.call_method1("DataFrame", (cols,))?;
        df.getattr("attrs")?.set_item("units", self.units(py)?)?;
        Ok(df)
    }

    /// A polars DataFrame: column `t` then every channel (units in `result.units`).
    fn to_polars<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pl = py.import("polars")?;
        pl.call_method1("DataFrame", (self.columns(py)?,))
    }

    fn __repr__(&self) -> String {
        format!(
            "RunResult({} channels, {} samples, real-time factor {:.0})",
            self.names.len(),
            self.samples,
            self.info
                .iter()
                .find(|(k, _)| *k == "real_time_factor")
                .map_or(0.0, |(_, v)| *v)
        )
    }
}

impl RunResult {
    /// {"t": array, channel: array, ...} in recording order.
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("t", self.t.clone_ref(py))?;
        for (n, a) in self.names.iter().zip(&self.arrays) {
            d.set_item(n, a.clone_ref(py))?;
        }
        Ok(d)
    }
}
