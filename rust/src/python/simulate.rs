//! Bindings of the integrators: the typed options, trajectory and stability limit, one run, a
//! parallel batch (a rayon pool per call), the RK4 stability limit and the default step.
//! NumPy data is copied into owned buffers before the GIL is released.

use super::{interruptible, threads_arg, to_pyerr, usize_arg, PyModel};
use crate::error::KdsError;
use crate::integrate::{
    default_dt, model_stability_limit, simulate, simulate_many, Dynamics, EnergyTrack, Method,
    SimOptions, SimWarning, StabilityLimit, Stats, Trajectory, DEFAULT_MAX_STEPS, DEFAULT_RTOL,
    DEFAULT_SAMPLE_DT, RK4_STEPS,
};
use crate::model::{channel_names as names_of, Model, GRAVITY, N_INPUTS};
use crate::params::Suspension;
use crate::signal::InputSignal;
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyDict, PyList, PyTuple};

fn owned_1d(a: &PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<Vec<f64>> {
    Ok(super::slice_of(a, what)?.to_vec())
}

fn owned_2d(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<f64>> {
    a.as_slice().map(<[f64]>::to_vec).map_err(|_| {
        to_pyerr(KdsError::invalid_input(
            what,
            "must be a C-contiguous float64 array",
        ))
    })
}

// ---- options -------------------------------------------------------------------------------

fn max_steps_arg(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    usize_arg("max_steps", obj, 1)
}

/// The options of a run, checked at construction (each error names its option). Times in s.
/// `t_end` None: the end of the input series (a batch job's own t_end replaces it).
#[pyclass(
    frozen,
    eq,
    skip_from_py_object,
    module = "kds._core",
    name = "SimOptions"
)]
#[derive(Clone, PartialEq)]
pub struct PySimOptions {
    inner: SimOptions,
    t_end: Option<f64>,
}

/// What `SimOptions.__reduce__` hands back to the constructor.
type OptionArgs = (
    &'static str,
    &'static str,
    Option<f64>,
    Option<f64>,
    f64,
    f64,
    Option<Vec<f64>>,
    usize,
    bool,
    Option<Vec<f64>>,
    Option<f64>,
);

#[pymethods]
impl PySimOptions {
    #[new]
    #[pyo3(signature = (method = "rk4", dynamics = "nonlinear", t_end = None, dt = None,
        sample_dt = DEFAULT_SAMPLE_DT, rtol = DEFAULT_RTOL, atol = None,
        max_steps = DEFAULT_MAX_STEPS, energy = false, x0 = None, max_step = None))]
    #[expect(
        clippy::too_many_arguments,
        reason = "the Python keyword constructor of eleven options"
    )]
    fn new(
        method: &str,
        dynamics: &str,
        t_end: Option<f64>,
        dt: Option<f64>,
        sample_dt: f64,
        rtol: f64,
        atol: Option<Vec<f64>>,
        #[pyo3(from_py_with = max_steps_arg)] max_steps: usize,
        energy: bool,
        x0: Option<Vec<f64>>,
        max_step: Option<f64>,
    ) -> PyResult<Self> {
        let method = Method::parse(method).map_err(to_pyerr)?;
        let dynamics = Dynamics::parse(dynamics).map_err(to_pyerr)?;
        // A placeholder end until the run knows it; a given one is checked like the others.
        let mut inner = SimOptions::new(method, dynamics, t_end.unwrap_or(1.0), sample_dt);
        inner.dt = dt;
        inner.rtol = rtol;
        inner.atol = atol.unwrap_or_default();
        inner.max_steps = max_steps;
        inner.track_energy = energy;
        inner.x0 = x0;
        inner.max_step = max_step;
        inner.validate().map_err(to_pyerr)?;
        Ok(PySimOptions { inner, t_end })
    }

    #[getter]
    fn method(&self) -> &'static str {
        self.inner.method.name()
    }
    #[getter]
    fn dynamics(&self) -> &'static str {
        self.inner.dynamics.name()
    }
    #[getter]
    fn t_end(&self) -> Option<f64> {
        self.t_end
    }
    #[getter]
    fn dt(&self) -> Option<f64> {
        self.inner.dt
    }
    #[getter]
    fn sample_dt(&self) -> f64 {
        self.inner.sample_dt
    }
    #[getter]
    fn rtol(&self) -> f64 {
        self.inner.rtol
    }
    /// Absolute tolerances (one, or one per state), or None for the default per kind of state.
    #[getter]
    fn atol<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        (!self.inner.atol.is_empty()).then(|| PyArray1::from_slice(py, &self.inner.atol))
    }
    #[getter]
    fn max_steps(&self) -> usize {
        self.inner.max_steps
    }
    #[getter]
    fn energy(&self) -> bool {
        self.inner.track_energy
    }
    /// Largest adaptive step (s), or None: only the input's samples bound it.
    #[getter]
    fn max_step(&self) -> Option<f64> {
        self.inner.max_step
    }
    #[getter]
    fn x0<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.x0.as_ref().map(|x| PyArray1::from_slice(py, x))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> (Bound<'py, PyAny>, OptionArgs) {
        let o = &slf.get().inner;
        let args = (
            o.method.name(),
            o.dynamics.name(),
            slf.get().t_end,
            o.dt,
            o.sample_dt,
            o.rtol,
            (!o.atol.is_empty()).then(|| o.atol.clone()),
            o.max_steps,
            o.track_energy,
            o.x0.clone(),
            o.max_step,
        );
        (slf.get_type().into_any(), args)
    }

    fn __repr__(&self) -> String {
        let o = &self.inner;
        format!(
            "SimOptions(method='{}', dynamics='{}', t_end={:?}, dt={:?}, sample_dt={:e}, rtol={:e}, \
             max_steps={}, energy={})",
            o.method.name(),
            o.dynamics.name(),
            self.t_end,
            o.dt,
            o.sample_dt,
            o.rtol,
            o.max_steps,
            if o.track_energy { "True" } else { "False" }
        )
    }
}

impl PySimOptions {
    /// The core options of a run ending at `t_end`.
    fn with_end(&self, t_end: f64) -> SimOptions {
        SimOptions {
            t_end,
            ..self.inner.clone()
        }
    }
}

// ---- stability limit -------------------------------------------------------------------------

/// The largest stable RK4 step of a vehicle's linear model and the mode that sets it.
#[pyclass(
    frozen,
    eq,
    skip_from_py_object,
    module = "kds._core",
    name = "StabilityLimit"
)]
#[derive(Clone, PartialEq)]
pub struct PyStabilityLimit {
    inner: StabilityLimit,
}

#[pymethods]
impl PyStabilityLimit {
    #[new]
    fn new(dt_max: f64, fastest_hz: f64, eigenvalue: &Bound<'_, PyComplex>) -> Self {
        let eigenvalue = (eigenvalue.real(), eigenvalue.imag());
        PyStabilityLimit {
            inner: StabilityLimit {
                dt_max,
                fastest_hz,
                eigenvalue,
            },
        }
    }
    /// Largest stable step (s).
    #[getter]
    fn dt_max(&self) -> f64 {
        self.inner.dt_max
    }
    /// |λ| / 2π of the limiting eigenvalue (Hz).
    #[getter]
    fn fastest_hz(&self) -> f64 {
        self.inner.fastest_hz
    }
    /// The limiting eigenvalue λ (1/s).
    #[getter]
    fn eigenvalue<'py>(&self, py: Python<'py>) -> Bound<'py, PyComplex> {
        PyComplex::from_doubles(py, self.inner.eigenvalue.0, self.inner.eigenvalue.1)
    }
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> (Bound<'py, PyAny>, (f64, f64, Bound<'py, PyComplex>)) {
        let l = slf.get();
        let args = (l.inner.dt_max, l.inner.fastest_hz, l.eigenvalue(slf.py()));
        (slf.get_type().into_any(), args)
    }
    fn __repr__(&self) -> String {
        format!(
            "StabilityLimit(dt_max={:.4e} s, fastest_hz={:.1} Hz)",
            self.inner.dt_max, self.inner.fastest_hz
        )
    }
}

// ---- trajectory ------------------------------------------------------------------------------

/// A simulated history of one vehicle: samples, work counters, warnings, and its derived
/// channels (computed by the core on request).
///
/// The sampled arrays are moved, not copied, into NumPy when the run returns (`inner` keeps
/// the rest): Python reads the run's own memory, read-only, so a long run costs its data once.
#[pyclass(frozen, module = "kds._core", name = "Trajectory")]
pub struct PyTrajectory {
    model: Model,
    inner: Trajectory,
    samples: usize,
    t: Py<PyArray1<f64>>,
    states: Py<PyAny>,
    inputs: Py<PyAny>,
    input_rates: Py<PyAny>,
}

/// `data` as a read-only NumPy array of rows of `cols` that owns the Vec's memory (no copy).
fn into_rows(py: Python<'_>, data: Vec<f64>, cols: usize) -> PyResult<Py<PyAny>> {
    let n = data.len().checked_div(cols).unwrap_or(0);
    let array = PyArray1::from_vec(py, data).reshape([n, cols])?.into_any();
    read_only(&array)?;
    Ok(array.unbind())
}

fn read_only(array: &Bound<'_, PyAny>) -> PyResult<()> {
    let flags = PyDict::new(array.py());
    flags.set_item("write", false)?;
    array.call_method("setflags", (), Some(&flags))?;
    Ok(())
}

impl PyTrajectory {
    /// Wrap a finished run, moving its sampled arrays into NumPy.
    pub(super) fn wrap(py: Python<'_>, model: Model, mut inner: Trajectory) -> PyResult<Self> {
        let samples = inner.t.len();
        let n = inner.n_states;
        let t = PyArray1::from_vec(py, std::mem::take(&mut inner.t));
        read_only(t.as_any())?;
        Ok(PyTrajectory {
            states: into_rows(py, std::mem::take(&mut inner.states), n)?,
            inputs: into_rows(py, std::mem::take(&mut inner.inputs), N_INPUTS)?,
            input_rates: into_rows(py, std::mem::take(&mut inner.input_rates), N_INPUTS)?,
            t: t.unbind(),
            samples,
            model,
            inner,
        })
    }

    /// The states and inputs as slices (the arrays are C-contiguous: made by `wrap`).
    fn with_rows<R>(&self, py: Python<'_>, work: impl FnOnce(&[f64], &[f64]) -> R) -> PyResult<R> {
        let states = self.states.bind(py).cast::<PyArray2<f64>>()?.readonly();
        let inputs = self.inputs.bind(py).cast::<PyArray2<f64>>()?.readonly();
        Ok(work(states.as_slice()?, inputs.as_slice()?))
    }
}

type Energy4<'py> = (
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
);
type StatsTuple = (usize, usize, usize, f64, f64);

#[pymethods]
impl PyTrajectory {
    /// Rebuild a trajectory from its parts (what unpickling does).
    #[new]
    #[pyo3(signature = (model, t, states, inputs, input_rates, energy, warnings, stats,
        stability, dynamics))]
    #[expect(
        clippy::too_many_arguments,
        reason = "the parts of a trajectory, as __reduce__ hands them back"
    )]
    fn new(
        model: &PyModel,
        t: PyReadonlyArray1<'_, f64>,
        states: PyReadonlyArray2<'_, f64>,
        inputs: PyReadonlyArray2<'_, f64>,
        input_rates: PyReadonlyArray2<'_, f64>,
        energy: Option<Energy4<'_>>,
        warnings: Vec<(f64, String)>,
        stats: StatsTuple,
        stability: Option<PyRef<'_, PyStabilityLimit>>,
        dynamics: &str,
    ) -> PyResult<Self> {
        let py = states.py();
        let dynamics = Dynamics::parse(dynamics).map_err(to_pyerr)?;
        let n_states = model.inner.n_states();
        let t = owned_1d(&t, "t")?;
        for (what, a, cols) in [
            ("states", &states, n_states),
            ("inputs", &inputs, N_INPUTS),
            ("input_rates", &input_rates, N_INPUTS),
        ] {
            if a.shape() != [t.len(), cols] {
                return Err(to_pyerr(KdsError::invalid_input(
                    what,
                    format!("must have shape ({}, {cols}), got {:?}", t.len(), a.shape()),
                )));
            }
        }
        let energy = match energy {
            Some((s, wi, wd, wc)) => {
                let track = EnergyTrack {
                    stored: owned_1d(&s, "energy stored")?,
                    work_input: owned_1d(&wi, "work_input")?,
                    work_dissipated: owned_1d(&wd, "work_dissipated")?,
                    work_compressibility: owned_1d(&wc, "work_compressibility")?,
                };
                let lengths = [
                    track.stored.len(),
                    track.work_input.len(),
                    track.work_dissipated.len(),
                    track.work_compressibility.len(),
                ];
                if lengths.iter().any(|&n| n != t.len()) {
                    return Err(to_pyerr(KdsError::invalid_input(
                        "energy",
                        format!("needs {} samples per series, got {lengths:?}", t.len()),
                    )));
                }
                Some(track)
            }
            None => None,
        };
        let inner = Trajectory {
            n_states,
            states: owned_2d(&states, "states")?,
            inputs: owned_2d(&inputs, "inputs")?,
            input_rates: owned_2d(&input_rates, "input_rates")?,
            t,
            energy,
            warnings: warnings
                .into_iter()
                .map(|(t, message)| SimWarning { t, message })
                .collect(),
            stats: Stats {
                steps: stats.0,
                rejected: stats.1,
                rhs_evaluations: stats.2,
                dt_min: stats.3,
                dt_max: stats.4,
            },
            stability: stability.map(|s| s.inner),
            dynamics,
        };
        PyTrajectory::wrap(py, model.inner.clone(), inner)
    }

    /// Sample times (s), read-only.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.t.bind(py).clone()
    }
    /// Absolute states, one row per sample (pressures in Pa absolute), read-only.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.states.bind(py).clone()
    }
    /// ẋ at the samples: the integrated equations evaluated at each sample's state and input
    /// (computed on request; the run does not store them).
    #[getter]
    fn derivatives<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.n_states;
        crate::limits::reserve("trajectory derivatives", (self.samples * n) as f64, 8)
            .map_err(to_pyerr)?;
        let d = self.with_rows(py, |states, inputs| {
            crate::integrate::trajectory::derivatives_of(
                &self.model,
                self.inner.dynamics,
                states,
                inputs,
            )
        })?;
        Ok(PyArray1::from_vec(py, d)
            .reshape([self.samples, n])?
            .into_any())
    }
    /// u = [z_gA, z_gB, z_gC, z_gD, M_x] at the samples (m, N m), read-only.
    #[getter]
    fn inputs<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.inputs.bind(py).clone()
    }
    /// Derivative of the input interpolant at the samples (m/s, N m/s), read-only.
    #[getter]
    fn input_rates<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.input_rates.bind(py).clone()
    }
    /// The equations integrated: "nonlinear" or "linear".
    #[getter]
    fn dynamics(&self) -> &'static str {
        self.inner.dynamics.name()
    }
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.model.state_names()
    }
    /// The energy track (J) when it was integrated: stored, work_input, work_dissipated,
    /// work_compressibility.
    #[getter]
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(e) = &self.inner.energy else {
            return Ok(None);
        };
        crate::limits::reserve("energy series", 4.0 * e.stored.len() as f64, 8)
            .map_err(to_pyerr)?;
        let d = PyDict::new(py);
        d.set_item("stored", PyArray1::from_slice(py, &e.stored))?;
        d.set_item("work_input", PyArray1::from_slice(py, &e.work_input))?;
        d.set_item(
            "work_dissipated",
            PyArray1::from_slice(py, &e.work_dissipated),
        )?;
        let wc = PyArray1::from_slice(py, &e.work_compressibility);
        d.set_item("work_compressibility", wc)?;
        Ok(Some(d))
    }
    /// What did not stop the run but matters, as (t, message).
    #[getter]
    fn warnings(&self) -> Vec<(f64, String)> {
        self.inner
            .warnings
            .iter()
            .map(|w| (w.t, w.message.clone()))
            .collect()
    }
    /// steps, rejected, rhs_evaluations (counts), dt_min, dt_max (s).
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (s, d) = (&self.inner.stats, PyDict::new(py));
        d.set_item("steps", s.steps)?;
        d.set_item("rejected", s.rejected)?;
        d.set_item("rhs_evaluations", s.rhs_evaluations)?;
        d.set_item("dt_min", s.dt_min)?;
        d.set_item("dt_max", s.dt_max)?;
        Ok(d)
    }
    /// The RK4 stability limit checked before a fixed-step run.
    #[getter]
    fn stability(&self) -> Option<PyStabilityLimit> {
        self.inner.stability.map(|inner| PyStabilityLimit { inner })
    }
    /// Names of the channels, in the order of [`channels`].
    #[getter]
    fn channel_names(&self) -> Vec<String> {
        crate::integrate::trajectory::channel_names_of(&self.model, self.inner.energy.is_some())
    }
    /// The derived channels by name (SI; see `kds.simulation`), one array over the samples:
    /// every one when `names` is None, otherwise those named, in that order. Only what they
    /// need is computed (ẋ only for an acceleration); the memory limit counts those columns.
    #[pyo3(signature = (names=None))]
    fn channels<'py>(
        &self,
        py: Python<'py>,
        names: Option<Vec<String>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let wanted: Option<Vec<&str>> = names
            .as_ref()
            .map(|names| names.iter().map(String::as_str).collect());
        let ch = self
            .with_rows(py, |states, inputs| {
                crate::integrate::trajectory::channels_of(
                    &self.model,
                    self.inner.dynamics,
                    states,
                    inputs,
                    self.inner.energy.as_ref(),
                    wanted.as_deref(),
                )
            })?
            .map_err(to_pyerr)?;
        let d = PyDict::new(py);
        for (name, column) in ch.names.into_iter().zip(ch.columns) {
            d.set_item(name, PyArray1::from_vec(py, column))?;
        }
        Ok(d)
    }
    fn __len__(&self) -> usize {
        self.samples
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let t = self.t.bind(py).readonly();
        Ok(format!(
            "Trajectory({}, {} samples to {} s)",
            self.model.suspension.name(),
            self.samples,
            t.as_slice()?.last().copied().unwrap_or(0.0)
        ))
    }
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let this = slf.get();
        let tr = &this.inner;
        let model = Bound::new(py, PyModel::of(this.model.clone()))?;
        let energy = match &tr.energy {
            Some(e) => Some((
                PyArray1::from_slice(py, &e.stored),
                PyArray1::from_slice(py, &e.work_input),
                PyArray1::from_slice(py, &e.work_dissipated),
                PyArray1::from_slice(py, &e.work_compressibility),
            )),
            None => None,
        };
        let s = &tr.stats;
        let stats: StatsTuple = (s.steps, s.rejected, s.rhs_evaluations, s.dt_min, s.dt_max);
        let args = (
            model,
            this.t(py),
            this.states(py),
            this.inputs(py),
            this.input_rates(py),
            energy,
            this.warnings(),
            stats,
            this.stability(),
            this.dynamics(),
        )
            .into_pyobject(py)?;
        Ok((slf.get_type().into_any(), args))
    }
}

// ---- runs ------------------------------------------------------------------------------------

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
    let t = owned_1d(times, "input times")?;
    let v = owned_2d(values, "input values")?;
    InputSignal::new(t, v).map_err(to_pyerr)
}

/// Simulate one vehicle driven by the inputs `values` (n × 5) at `times` (s). The GIL is
/// released while it runs.
#[pyfunction]
fn simulate_one(
    py: Python<'_>,
    model: &PyModel,
    times: PyReadonlyArray1<'_, f64>,
    values: PyReadonlyArray2<'_, f64>,
    options: &PySimOptions,
) -> PyResult<PyTrajectory> {
    let signal = signal_of(&times, &values)?;
    let opts = options.with_end(options.t_end.unwrap_or_else(|| signal.end()));
    let inner = &model.inner;
    let inner = interruptible(py, || simulate(inner, &signal, &opts))?;
    PyTrajectory::wrap(py, model.inner.clone(), inner)
}

/// One batch job as Python passes it: (model, times, values (n × 5), t_end).
type Job<'py> = (
    PyRef<'py, PyModel>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray2<'py, f64>,
    f64,
);

/// Simulate many (model, times, values, t_end) jobs with shared options in parallel, in a
/// pool of `threads` threads of its own (None: `RAYON_NUM_THREADS` or every core), the GIL
/// released. Returns one Trajectory per job, or an `(index, exception)` tuple where it failed.
#[pyfunction]
#[pyo3(signature = (jobs, options, threads = None))]
fn simulate_batch<'py>(
    py: Python<'py>,
    jobs: Vec<Job<'py>>,
    options: &PySimOptions,
    #[pyo3(from_py_with = threads_arg)] threads: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let mut owned: Vec<(Model, InputSignal, SimOptions)> = Vec::with_capacity(jobs.len());
    for (model, times, values, t_end) in &jobs {
        let signal = signal_of(times, values)?;
        owned.push((model.inner.clone(), signal, options.with_end(*t_end)));
    }
    let results = interruptible(py, || simulate_many(&owned, threads))?;
    let out = PyList::empty(py);
    for (i, (r, (model, _, _))) in results.into_iter().zip(owned).enumerate() {
        match r {
            Ok(inner) => out.append(PyTrajectory::wrap(py, model, inner)?)?,
            Err(e) => out.append((i, to_pyerr(e).into_value(py)))?,
        }
    }
    Ok(out)
}

/// The peak bytes (a float: it may exceed any integer) of the trajectory of a run of `model`
/// with `options` to `t_end` (s; None: the options' own end), the core's copy and NumPy's:
/// what Python checks against the memory limit before it builds the run's inputs.
#[pyfunction]
#[pyo3(signature = (model, options, t_end = None))]
fn trajectory_bytes(model: &PyModel, options: &PySimOptions, t_end: Option<f64>) -> f64 {
    let end = t_end.or(options.t_end).unwrap_or(options.inner.t_end);
    crate::integrate::trajectory_bytes(&model.inner, &options.with_end(end))
}

/// The largest stable RK4 step of the vehicle's linear model.
#[pyfunction]
fn rk4_limit(model: &PyModel) -> PyResult<PyStabilityLimit> {
    let inner = model_stability_limit(&model.inner).map_err(to_pyerr)?;
    Ok(PyStabilityLimit { inner })
}

/// The RK4 step used when none is given: the largest of `RK4_STEPS` at most half the
/// stability limit that divides `sample_dt` (s).
#[pyfunction(name = "default_dt")]
#[pyo3(signature = (model, sample_dt = DEFAULT_SAMPLE_DT))]
fn default_step(model: &PyModel, sample_dt: f64) -> PyResult<f64> {
    default_dt(&model.inner, sample_dt).map_err(to_pyerr)
}

/// The channel names of a vehicle with `suspension` ("kds" or "conventional"), without the
/// energy channels.
#[pyfunction]
fn channel_names(suspension: &str) -> PyResult<Vec<String>> {
    let s = Suspension::parse(suspension).map_err(to_pyerr)?;
    names_of(s).map_err(to_pyerr)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySimOptions>()?;
    m.add_class::<PyStabilityLimit>()?;
    m.add_class::<PyTrajectory>()?;
    m.add_function(wrap_pyfunction!(simulate_one, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(rk4_limit, m)?)?;
    m.add_function(wrap_pyfunction!(default_step, m)?)?;
    m.add_function(wrap_pyfunction!(channel_names, m)?)?;
    m.add("METHODS", Method::NAMES)?;
    m.add("DYNAMICS", Dynamics::NAMES)?;
    m.add("DEFAULT_MAX_STEPS", DEFAULT_MAX_STEPS)?;
    m.add("DEFAULT_SAMPLE_DT", DEFAULT_SAMPLE_DT)?;
    m.add("DEFAULT_RTOL", DEFAULT_RTOL)?;
    m.add("RK4_STEPS", RK4_STEPS)?;
    m.add("GRAVITY", GRAVITY)?;
    m.add("ENERGY_CHANNELS", crate::integrate::ENERGY_CHANNELS)?;
    Ok(())
}
