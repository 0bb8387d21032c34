//! Bindings of the integrators: one run, a parallel batch, the RK4 stability limit.
//! NumPy data is copied into owned buffers before the GIL is released.

use super::{to_pyerr, PyModel};
use crate::error::KdsError;
use crate::integrate::{
    rk4_stability_limit, simulate, simulate_many, Dynamics, Method, SimOptions, StabilityLimit,
    Trajectory,
};
use crate::model::{Model, N_INPUTS};
use crate::signal::InputSignal;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

fn rows<'py>(py: Python<'py>, data: &[f64], cols: usize) -> PyResult<Bound<'py, PyAny>> {
    let n = data.len().checked_div(cols).unwrap_or(0);
    Ok(PyArray1::from_slice(py, data)
        .reshape([n, cols])?
        .into_any())
}

fn limit_dict<'py>(py: Python<'py>, l: &StabilityLimit) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("dt_max", l.dt_max)?;
    d.set_item("fastest_hz", l.fastest_hz)?;
    d.set_item("eigenvalue_re", l.eigenvalue.0)?;
    d.set_item("eigenvalue_im", l.eigenvalue.1)?;
    Ok(d)
}

fn trajectory_dict<'py>(py: Python<'py>, tr: &Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let ns = tr.n_states;
    d.set_item("t", PyArray1::from_slice(py, &tr.t))?;
    d.set_item("states", rows(py, &tr.states, ns)?)?;
    d.set_item("derivatives", rows(py, &tr.derivatives, ns)?)?;
    d.set_item("inputs", rows(py, &tr.inputs, N_INPUTS)?)?;
    d.set_item("input_rates", rows(py, &tr.input_rates, N_INPUTS)?)?;
    if let Some(e) = &tr.energy {
        let ed = PyDict::new(py);
        ed.set_item("stored", PyArray1::from_slice(py, &e.stored))?;
        ed.set_item("work_input", PyArray1::from_slice(py, &e.work_input))?;
        ed.set_item(
            "work_dissipated",
            PyArray1::from_slice(py, &e.work_dissipated),
        )?;
        ed.set_item(
            "work_compressibility",
            PyArray1::from_slice(py, &e.work_compressibility),
        )?;
        d.set_item("energy", ed)?;
    } else {
        d.set_item("energy", py.None())?;
    }
    let warnings = PyList::empty(py);
    for w in &tr.warnings {
        warnings.append((w.t, w.message.clone()))?;
    }
    d.set_item("warnings", warnings)?;
    let s = PyDict::new(py);
    s.set_item("steps", tr.stats.steps)?;
    s.set_item("rejected", tr.stats.rejected)?;
    s.set_item("rhs_evaluations", tr.stats.rhs_evaluations)?;
    s.set_item("dt_min", tr.stats.dt_min)?;
    s.set_item("dt_max", tr.stats.dt_max)?;
    d.set_item("stats", s)?;
    match &tr.stability {
        Some(l) => d.set_item("stability", limit_dict(py, l)?)?,
        None => d.set_item("stability", py.None())?,
    }
    Ok(d)
}

fn signal_of(
    times: &PyReadonlyArray1<'_, f64>,
    values: &PyReadonlyArray2<'_, f64>,
) -> PyResult<InputSignal> {
    let shape = values.shape();
    if shape.len() != 2 || shape[1] != N_INPUTS {
        return Err(to_pyerr(KdsError::invalid_input(
            "input values",
            format!("must have shape (n, {N_INPUTS}), got {shape:?}"),
        )));
    }
    let t = times.as_slice().map_err(|_| {
        to_pyerr(KdsError::invalid_input(
            "input times",
            "must be a contiguous float64 array",
        ))
    })?;
    let v = values.as_slice().map_err(|_| {
        to_pyerr(KdsError::invalid_input(
            "input values",
            "must be a C-contiguous float64 array",
        ))
    })?;
    InputSignal::new(t.to_vec(), v.to_vec()).map_err(to_pyerr)
}

#[allow(clippy::too_many_arguments)]
fn options(
    method: &str,
    model: &str,
    t_end: f64,
    dt: Option<f64>,
    sample_dt: f64,
    rtol: f64,
    atol: Option<PyReadonlyArray1<'_, f64>>,
    max_steps: usize,
    energy: bool,
    x0: Option<PyReadonlyArray1<'_, f64>>,
) -> PyResult<SimOptions> {
    let method = Method::parse(method).map_err(to_pyerr)?;
    let dynamics = Dynamics::parse(model).map_err(to_pyerr)?;
    let mut o = SimOptions::new(method, dynamics, t_end, sample_dt);
    o.dt = dt;
    o.rtol = rtol;
    o.max_steps = max_steps;
    o.track_energy = energy;
    if let Some(a) = atol {
        o.atol = super::slice_of(&a, "atol")?.to_vec();
    }
    if let Some(x) = x0 {
        o.x0 = Some(super::slice_of(&x, "x0")?.to_vec());
    }
    Ok(o)
}

/// Simulate one vehicle; returns a dict of arrays (t, states, derivatives, inputs,
/// input_rates, energy, warnings, stats, stability). The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (model, times, values, *, method, dynamics, t_end, dt, sample_dt, rtol, atol, max_steps, energy, x0))]
#[allow(clippy::too_many_arguments)]
fn simulate_one<'py>(
    py: Python<'py>,
    model: &PyModel,
    times: PyReadonlyArray1<'py, f64>,
    values: PyReadonlyArray2<'py, f64>,
    method: &str,
    dynamics: &str,
    t_end: f64,
    dt: Option<f64>,
    sample_dt: f64,
    rtol: f64,
    atol: Option<PyReadonlyArray1<'py, f64>>,
    max_steps: usize,
    energy: bool,
    x0: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let signal = signal_of(&times, &values)?;
    let opts = options(
        method, dynamics, t_end, dt, sample_dt, rtol, atol, max_steps, energy, x0,
    )?;
    let inner = &model.inner;
    let result = py.detach(|| simulate(inner, &signal, &opts));
    trajectory_dict(py, &result.map_err(to_pyerr)?)
}

/// One batch job as Python passes it: (model, times, values (n × 5), t_end).
type Job<'py> = (
    PyRef<'py, PyModel>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray2<'py, f64>,
    f64,
);

/// Simulate many (model, times, values, t_end) jobs with shared options in parallel (rayon,
/// GIL released; `RAYON_NUM_THREADS` applies). Returns a list of dicts, or of
/// `(index, exception)` tuples for the jobs that failed.
#[pyfunction]
#[pyo3(signature = (jobs, *, method, dynamics, dt, sample_dt, rtol, atol, max_steps, energy))]
#[allow(clippy::too_many_arguments)]
fn simulate_batch<'py>(
    py: Python<'py>,
    jobs: Vec<Job<'py>>,
    method: &str,
    dynamics: &str,
    dt: Option<f64>,
    sample_dt: f64,
    rtol: f64,
    atol: Option<PyReadonlyArray1<'py, f64>>,
    max_steps: usize,
    energy: bool,
) -> PyResult<Bound<'py, PyList>> {
    let atol: Option<Vec<f64>> = match &atol {
        Some(a) => Some(super::slice_of(a, "atol")?.to_vec()),
        None => None,
    };
    let mut owned: Vec<(Model, InputSignal, SimOptions)> = Vec::with_capacity(jobs.len());
    for (model, times, values, t_end) in &jobs {
        let signal = signal_of(times, values)?;
        let mut o = options(
            method, dynamics, *t_end, dt, sample_dt, rtol, None, max_steps, energy, None,
        )?;
        if let Some(a) = &atol {
            o.atol = a.clone();
        }
        owned.push((model.inner.clone(), signal, o));
    }
    let results = py.detach(|| simulate_many(&owned));
    let out = PyList::empty(py);
    for (i, r) in results.into_iter().enumerate() {
        match r {
            Ok(tr) => out.append(trajectory_dict(py, &tr)?)?,
            Err(e) => out.append((i, to_pyerr(e).into_value(py)))?,
        }
    }
    Ok(out)
}

/// The largest stable RK4 step of the vehicle's linear model (dict: dt_max s, fastest_hz Hz,
/// eigenvalue_re, eigenvalue_im 1/s).
#[pyfunction]
fn rk4_limit<'py>(py: Python<'py>, model: &PyModel) -> PyResult<Bound<'py, PyDict>> {
    let (a, _) = model.inner.linearize();
    let l = rk4_stability_limit(&a).map_err(to_pyerr)?;
    limit_dict(py, &l)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_one, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(rk4_limit, m)?)?;
    Ok(())
}
