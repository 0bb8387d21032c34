//! The PyO3 layer: converts, validates and calls the core. No physics here.
//!
//! Errors become the exception classes of `kds.errors` (defined, with docstrings, in Python),
//! carrying the core's fields as attributes. Nothing here unwraps user input.

use crate::error::KdsError;
use crate::model::{Evaluator, Model, INPUT_NAMES};
use crate::params::{invalid_parameter, ParamSpec, Params, Suspension, PARAMETERS};
use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pyo3::IntoPyObjectExt;

mod modal;
mod ride;
mod simulate;

/// Raise `err` as the matching `kds.errors` exception.
pub(crate) fn to_pyerr(err: KdsError) -> PyErr {
    Python::attach(|py| match build_exception(py, &err) {
        Ok(e) => e,
        Err(import_failure) => import_failure,
    })
}

fn build_exception(py: Python<'_>, err: &KdsError) -> PyResult<PyErr> {
    fn attr<'py, T: IntoPyObject<'py>>(
        py: Python<'py>,
        key: &'static str,
        value: T,
    ) -> PyResult<(&'static str, Bound<'py, PyAny>)> {
        Ok((key, value.into_bound_py_any(py)?))
    }
    let errors = py.import("kds.errors")?;
    let (class, attrs) = match err {
        KdsError::InvalidParameter {
            name,
            value,
            unit,
            reason,
        } => (
            "InvalidParameterError",
            vec![
                attr(py, "name", name)?,
                attr(py, "value", *value)?,
                attr(py, "unit", unit)?,
                attr(py, "reason", reason)?,
            ],
        ),
        KdsError::InvalidInput { what, reason } => (
            "InvalidInputError",
            vec![attr(py, "what", what)?, attr(py, "reason", reason)?],
        ),
        KdsError::UnknownChannel { name, reason } => (
            "UnknownChannelError",
            vec![
                attr(py, "what", format!("channel {name:?}"))?,
                attr(py, "reason", reason)?,
                attr(py, "channel", name)?,
            ],
        ),
        KdsError::Integration { t, dt, reason } => (
            "IntegrationError",
            vec![
                attr(py, "t", *t)?,
                attr(py, "dt", *dt)?,
                attr(py, "reason", reason)?,
            ],
        ),
        KdsError::Convergence { region, reason } => (
            "ConvergenceError",
            vec![attr(py, "region", region)?, attr(py, "reason", reason)?],
        ),
        KdsError::TooLarge { what, bytes, limit } => (
            "MemoryLimitError",
            vec![
                attr(py, "what", what)?,
                attr(py, "reason", err.to_string())?,
                attr(py, "bytes", *bytes)?,
                attr(py, "limit", *limit)?,
            ],
        ),
        // Only reached when the work stopped without the binding having seen the signal.
        KdsError::Interrupted => {
            return Ok(pyo3::exceptions::PyKeyboardInterrupt::new_err(
                "kds: the call was interrupted",
            ))
        }
    };
    let instance = errors.getattr(class)?.call1((err.to_string(),))?;
    for (key, value) in attrs {
        instance.setattr(key, value)?;
    }
    Ok(PyErr::from_value(instance))
}

/// How often the calling thread looks for signals while a long call runs.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// The stack of the thread a call runs on: as large as a main thread's, so that moving work off
/// the calling thread changes nothing for it.
const CALL_STACK_BYTES: usize = 8 << 20;

/// Run `work` with the GIL released, on a thread of its own, while the calling thread looks for
/// signals every [`SIGNAL_POLL`]. On Ctrl-C (or any signal whose Python handler raises) the
/// work's interrupt token is set, the work stops at its next [`crate::interrupt::check`], and
/// the handler's exception (`KeyboardInterrupt`) is raised: a long call answers Ctrl-C within a
/// fraction of a second instead of when it finishes. Costs a thread start (~20 µs), so calls
/// that always take under a millisecond should not use it.
pub(crate) fn interruptible<R: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> Result<R, KdsError> + Send,
) -> PyResult<R> {
    use crate::interrupt::{with_token, Token};
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::mpsc::{sync_channel, RecvTimeoutError};
    let token: Token = std::sync::Arc::new(AtomicBool::new(false));
    let (outcome, signal) = py.detach(|| {
        std::thread::scope(|scope| {
            let (sender, receiver) = sync_channel(1);
            let worker_token = token.clone();
            let spawned = std::thread::Builder::new()
                .name("kds-call".into())
                .stack_size(CALL_STACK_BYTES)
                .spawn_scoped(scope, move || {
                    // The receiver outlives the worker inside the scope, so send cannot fail.
                    let _ = sender.send(with_token(worker_token, work));
                });
            let worker = match spawned {
                Ok(worker) => worker,
                Err(e) => {
                    let reason = format!("cannot start a thread for the call: {e}");
                    return (Err(KdsError::invalid_input("threads", reason)), None);
                }
            };
            let mut signal: Option<PyErr> = None;
            loop {
                match receiver.recv_timeout(SIGNAL_POLL) {
                    Ok(outcome) => return (outcome, signal),
                    Err(RecvTimeoutError::Timeout) => {
                        if signal.is_none() {
                            if let Err(raised) = Python::attach(|py| py.check_signals()) {
                                token.store(true, Ordering::Relaxed);
                                signal = Some(raised);
                            }
                        }
                    }
                    Err(RecvTimeoutError::Disconnected) => match worker.join() {
                        Err(panic) => std::panic::resume_unwind(panic),
                        Ok(()) => return (Err(KdsError::Interrupted), signal),
                    },
                }
            }
        })
    });
    match (signal, outcome) {
        (Some(raised), _) => Err(raised),
        (None, outcome) => outcome.map_err(to_pyerr),
    }
}

/// An integer argument in [lo, hi], or the `InvalidInputError` naming it: a bool, a float or
/// an int that does not fit (`max_steps=10**400`) is refused by name, never with PyO3's bare
/// `TypeError`/`OverflowError`. Python and NumPy integers are accepted (`__index__`).
pub(crate) fn count_arg(what: &str, obj: &Bound<'_, PyAny>, lo: u64, hi: u64) -> PyResult<u64> {
    let shown = || {
        obj.repr()
            .map_or_else(|_| "?".to_string(), |r| r.to_string())
    };
    let not_integer = || {
        to_pyerr(KdsError::invalid_input(
            what,
            format!("must be an integer, got {}", shown()),
        ))
    };
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(not_integer());
    }
    match obj.extract::<i128>() {
        Ok(v) if (lo as i128..=hi as i128).contains(&v) => Ok(v as u64),
        Ok(_) => Err(out_of_range(what, lo, hi, shown())),
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) => {
            Err(out_of_range(what, lo, hi, shown()))
        }
        Err(_) => Err(not_integer()),
    }
}

fn out_of_range(what: &str, lo: u64, hi: u64, shown: String) -> PyErr {
    to_pyerr(KdsError::invalid_input(
        what,
        format!("must be an integer in [{lo}, {hi}], got {shown}"),
    ))
}

/// `count_arg` for a size or count that indexes memory.
pub(crate) fn usize_arg(what: &str, obj: &Bound<'_, PyAny>, lo: usize) -> PyResult<usize> {
    count_arg(what, obj, lo as u64, usize::MAX as u64).map(|v| v as usize)
}

/// The `threads=` argument of a parallel call: None, or an integer in [1, MAX_THREADS].
pub(crate) fn threads_arg(obj: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if obj.is_none() {
        return Ok(None);
    }
    let max = crate::parallel::MAX_THREADS as u64;
    count_arg("threads", obj, 1, max).map(|v| Some(v as usize))
}

/// A list of seeds, each an integer in [0, 2**64).
pub(crate) fn seeds_arg(obj: &Bound<'_, PyAny>) -> PyResult<Vec<u64>> {
    let mut seeds = Vec::new();
    for item in obj.try_iter().map_err(|_| {
        to_pyerr(KdsError::invalid_input(
            "seeds",
            "must be a list of integers",
        ))
    })? {
        seeds.push(count_arg("seeds", &item?, 0, u64::MAX)?);
    }
    Ok(seeds)
}

pub(crate) fn matrix_to_numpy<'py>(
    py: Python<'py>,
    m: &DMatrix<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (rows, cols) = m.shape();
    let mut data = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        data.extend(m.row(r).iter());
    }
    PyArray1::from_vec(py, data).reshape([rows, cols])
}

pub(crate) fn slice_of<'a>(
    array: &'a PyReadonlyArray1<'_, f64>,
    what: &str,
) -> PyResult<&'a [f64]> {
    array.as_slice().map_err(|_| {
        to_pyerr(KdsError::invalid_input(
            what,
            "must be a contiguous float64 array",
        ))
    })
}

/// What `Model.__reduce__` returns: the class and its constructor's arguments.
type ModelReduction<'py> = (Bound<'py, PyAny>, (&'static str, Bound<'py, PyDict>));

/// One validated vehicle model (the Python `kds.Vehicle` builds and caches it).
#[pyclass(name = "Model", module = "kds._core", frozen)]
pub struct PyModel {
    pub(crate) inner: Model,
    /// The RHS with its constants built once: their gas-law tables cost more than an
    /// evaluation (`inner` is never changed after construction).
    evaluator: Evaluator,
}

impl PyModel {
    pub(crate) fn of(inner: Model) -> Self {
        let evaluator = inner.evaluator();
        PyModel { inner, evaluator }
    }
}

#[pymethods]
impl PyModel {
    /// Build from a suspension name and a dict of parameter values (SI). Parameters the
    /// suspension does not read may be missing.
    #[new]
    fn new(suspension: &str, params: &Bound<'_, PyDict>) -> PyResult<Self> {
        let suspension = Suspension::parse(suspension).map_err(to_pyerr)?;
        let mut values = Params::unset();
        for (key, value) in params.iter() {
            let name: String = key.extract()?;
            let value: f64 = value.extract().map_err(|_| {
                to_pyerr(invalid_parameter(&name, f64::NAN, "must be a real number"))
            })?;
            if !value.is_finite() {
                return Err(to_pyerr(invalid_parameter(&name, value, "must be finite")));
            }
            values.set(&name, value).map_err(to_pyerr)?;
        }
        let inner = Model::new(suspension, values).map_err(to_pyerr)?;
        Ok(PyModel::of(inner))
    }

    /// Pickle (and `copy.deepcopy`) as the constructor's arguments: the parameters set.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<ModelReduction<'py>> {
        let py = slf.py();
        let this = slf.get();
        Ok((
            py.get_type::<PyModel>().into_any(),
            (this.inner.suspension.name(), this.parameters(py)?),
        ))
    }

    /// The parameters this model was built from (SI), by name; unset ones are left out.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        for spec in PARAMETERS {
            if let Some(v) = self.inner.params.get(spec.name).filter(|v| !v.is_nan()) {
                out.set_item(spec.name, v)?;
            }
        }
        Ok(out)
    }

    #[getter]
    fn suspension(&self) -> &'static str {
        self.inner.suspension.name()
    }
    #[getter]
    fn n_states(&self) -> usize {
        self.inner.n_states()
    }
    #[getter]
    fn n_dof(&self) -> usize {
        self.inner.n_q()
    }
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names()
    }
    #[getter]
    fn input_names(&self) -> Vec<&'static str> {
        INPUT_NAMES.to_vec()
    }

    /// The wheelbase a + b (m).
    #[getter]
    fn wheelbase(&self) -> f64 {
        self.inner.wheelbase()
    }

    /// The roll moment M_x = m_s h a_y (N m) of lateral accelerations `a_y` (m/s²).
    fn roll_moment<'py>(
        &self,
        py: Python<'py>,
        a_y: PyReadonlyArray1<'py, f64>,
    ) -> Bound<'py, PyArray1<f64>> {
        let out: Vec<f64> = a_y
            .as_array()
            .iter()
            .map(|&a| self.inner.roll_moment(a))
            .collect();
        PyArray1::from_vec(py, out)
    }

    fn equilibrium<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.equilibrium())
    }

    /// Nonlinear ẋ = f(x, u).
    fn rhs<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
        u: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (x, u) = (slice_of(&x, "state")?, slice_of(&u, "input")?);
        self.inner.check_state(x).map_err(to_pyerr)?;
        self.inner.check_input(u).map_err(to_pyerr)?;
        let mut dx = vec![0.0; x.len()];
        self.evaluator.rhs(x, u, &mut dx);
        Ok(PyArray1::from_vec(py, dx))
    }

    /// The linear model and its building blocks, as a dict of arrays.
    fn linearize<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.inner;
        let (a, b) = m.linearize();
        let out = PyDict::new(py);
        out.set_item("A", matrix_to_numpy(py, &a)?)?;
        out.set_item("B", matrix_to_numpy(py, &b)?)?;
        out.set_item("M", matrix_to_numpy(py, &m.mass_matrix())?)?;
        out.set_item("C", matrix_to_numpy(py, &m.damping_matrix())?)?;
        out.set_item("K", matrix_to_numpy(py, &m.stiffness_matrix())?)?;
        out.set_item("G", matrix_to_numpy(py, &m.pressure_force_matrix())?)?;
        out.set_item("S", matrix_to_numpy(py, &m.volume_rate_matrix())?)?;
        out.set_item("H_l", matrix_to_numpy(py, &m.leakage_matrix())?)?;
        out.set_item("x_eq", PyArray1::from_vec(py, m.equilibrium()))?;
        Ok(out)
    }

    /// Derived hydraulic constants (areas, inertance, resistances, compliance ...), SI.
    fn hydraulic_constants<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let h = &self.inner.hydraulics;
        let out = PyDict::new(py);
        for (k, v) in [
            ("area_top", h.area_top),
            ("area_bottom", h.area_bottom),
            ("inertance", h.inertance),
            ("resistance", h.resistance),
            ("pipe_resistance", h.pipe_resistance),
            ("gas_volume", h.gas_volume),
            ("compliance", h.compliance),
            ("leak_conductance", h.leak_conductance),
        ] {
            out.set_item(k, v)?;
        }
        Ok(out)
    }

    /// Stored energy by store (J) at state x with road heights u[0..4].
    fn energy<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
        u: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (x, u) = (slice_of(&x, "state")?, slice_of(&u, "input")?);
        self.inner.check_state(x).map_err(to_pyerr)?;
        self.inner.check_input(u).map_err(to_pyerr)?;
        let e = self.inner.energy(x, u);
        let out = PyDict::new(py);
        for (k, v) in [
            ("kinetic", e.kinetic),
            ("springs", e.springs),
            ("tyres", e.tyres),
            ("bars", e.bars),
            ("line_kinetic", e.line_kinetic),
            ("fluid", e.fluid),
            ("gas", e.gas),
            ("total", e.total()),
        ] {
            out.set_item(k, v)?;
        }
        Ok(out)
    }

    /// dE/dt = input − dissipation − compressibility_flux, the three terms (W).
    fn power_balance<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
        u: PyReadonlyArray1<'py, f64>,
        u_rate: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (x, u, ur) = (
            slice_of(&x, "state")?,
            slice_of(&u, "input")?,
            slice_of(&u_rate, "input rate")?,
        );
        self.inner.check_state(x).map_err(to_pyerr)?;
        self.inner.check_input(u).map_err(to_pyerr)?;
        self.inner.check_input(ur).map_err(to_pyerr)?;
        let p = self.inner.power_balance(x, u, ur);
        let out = PyDict::new(py);
        out.set_item("input", p.input)?;
        out.set_item("dissipation", p.dissipation)?;
        out.set_item("compressibility_flux", p.compressibility_flux)?;
        Ok(out)
    }
}

/// One parameter of the catalogue (`crate::params::PARAMETERS`): symbol, SI unit, TOML
/// section, which vehicle reads it, admissible range, preset value and its provenance.
#[pyclass(name = "ParameterSpec", module = "kds._core", frozen)]
pub struct PyParameterSpec {
    spec: &'static ParamSpec,
}

#[pymethods]
impl PyParameterSpec {
    #[getter]
    fn name(&self) -> &'static str {
        self.spec.name
    }
    #[getter]
    fn unit(&self) -> &'static str {
        self.spec.unit
    }
    #[getter]
    fn section(&self) -> &'static str {
        self.spec.section
    }
    /// "both", "conventional" or "kds".
    #[getter]
    fn used_by(&self) -> &'static str {
        self.spec.used_by.name()
    }
    /// The admissible range in words, e.g. "> 0".
    #[getter]
    fn bound(&self) -> String {
        self.spec.bound.describe()
    }
    /// The physically plausible range (lo, hi), SI: values outside it are refused.
    #[getter]
    fn plausible(&self) -> (f64, f64) {
        self.spec.plausible
    }
    /// "paper" (the paper's list) or "identified" (chosen to reproduce its published modes).
    #[getter]
    fn provenance(&self) -> &'static str {
        self.spec.provenance.name()
    }
    /// The value in the paper preset (MODEL.md §5), SI.
    #[getter]
    fn paper_value(&self) -> f64 {
        self.spec.paper_value
    }
    #[getter]
    fn description(&self) -> &'static str {
        self.spec.description
    }
    /// Whether a vehicle with `suspension` ("kds" or "conventional") reads this parameter.
    fn used_for(&self, suspension: &str) -> PyResult<bool> {
        let s = Suspension::parse(suspension).map_err(to_pyerr)?;
        Ok(self.spec.used_by.includes(s))
    }
    fn __repr__(&self) -> String {
        format!(
            "ParameterSpec({} [{}], {}, {} = {:e})",
            self.spec.name,
            self.spec.unit,
            self.spec.section,
            self.spec.provenance.name(),
            self.spec.paper_value
        )
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (&'static str,))> {
        let module = py.import("kds._core")?;
        Ok((module.getattr("parameter_spec")?, (self.spec.name,)))
    }
}

/// The parameter catalogue, in its order (TOML sections follow it).
#[pyfunction]
fn parameter_specs() -> Vec<PyParameterSpec> {
    PARAMETERS
        .iter()
        .map(|spec| PyParameterSpec { spec })
        .collect()
}

/// One parameter's specification by name.
#[pyfunction]
fn parameter_spec(name: &str) -> PyResult<PyParameterSpec> {
    crate::params::spec(name)
        .map(|spec| PyParameterSpec { spec })
        .ok_or_else(|| {
            to_pyerr(invalid_parameter(
                name,
                f64::NAN,
                "is not a parameter of the catalogue",
            ))
        })
}

/// The memory limit of one request, in bytes (see `kds.set_memory_limit`).
#[pyfunction]
fn memory_limit() -> u64 {
    crate::limits::memory_limit()
}

/// Set the memory limit of one request: bytes as an int, a string such as "16G", or None for
/// the environment's `KDS_MEMORY_LIMIT` or the default.
#[pyfunction]
#[pyo3(signature = (limit))]
fn set_memory_limit(limit: &Bound<'_, PyAny>) -> PyResult<()> {
    let bytes = if limit.is_none() {
        None
    } else if let Ok(text) = limit.extract::<String>() {
        let parsed = crate::limits::parse_bytes(&text).ok_or_else(|| {
            to_pyerr(KdsError::invalid_input(
                "memory limit",
                format!("must be a byte count such as 4294967296, '512M' or '16G', got {text:?}"),
            ))
        })?;
        Some(parsed)
    } else if limit.is_instance_of::<pyo3::types::PyBool>() {
        return Err(to_pyerr(KdsError::invalid_input(
            "memory limit",
            "must be a byte count, got a bool",
        )));
    } else {
        let parsed = limit.extract::<u64>().map_err(|_| {
            to_pyerr(KdsError::invalid_input(
                "memory limit",
                format!("must be a positive integer byte count, got {limit}"),
            ))
        })?;
        Some(parsed)
    };
    crate::limits::set_memory_limit(bytes).map_err(to_pyerr)
}

/// Check that `count` items of `bytes_each` bytes fit the memory limit; returns `count` rounded
/// up. For Python code that allocates in proportion to a request.
#[pyfunction]
fn reserve(what: &str, count: f64, bytes_each: &Bound<'_, PyAny>) -> PyResult<usize> {
    let bytes_each = usize_arg("bytes_each", bytes_each, 0)?;
    crate::limits::reserve(what, count, bytes_each).map_err(to_pyerr)
}

#[pymodule]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // Load NumPy's C API now, where a failure is an ImportError: loaded lazily, at the first
    // array a call returns, an exception there (a Ctrl-C during the import) is a Rust panic.
    m.py().import("numpy")?;
    drop(PyArray1::<f64>::zeros(m.py(), 0, false));
    m.add_function(wrap_pyfunction!(memory_limit, m)?)?;
    m.add_function(wrap_pyfunction!(set_memory_limit, m)?)?;
    m.add_function(wrap_pyfunction!(reserve, m)?)?;
    m.add("DEFAULT_MEMORY_LIMIT", crate::limits::DEFAULT_MEMORY_LIMIT)?;
    m.add_class::<PyModel>()?;
    m.add_class::<PyParameterSpec>()?;
    m.add_function(wrap_pyfunction!(parameter_specs, m)?)?;
    m.add_function(wrap_pyfunction!(parameter_spec, m)?)?;
    m.add("SUSPENSIONS", Suspension::NAMES)?;
    m.add("INPUT_NAMES", INPUT_NAMES)?;
    modal::register(m)?;
    ride::register(m)?;
    simulate::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
