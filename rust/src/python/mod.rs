//! The PyO3 layer: converts, validates and calls the core. No physics here.
//!
//! Errors become the exception classes of `kds.errors` (defined, with docstrings, in Python),
//! carrying the core's fields as attributes. Nothing here unwraps user input.

use crate::error::KdsError;
use crate::model::{Model, INPUT_NAMES};
use crate::params::{Params, Suspension, PARAMETERS};
use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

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
    let errors = py.import("kds.errors")?;
    let message = err.to_string();
    let (class, attrs): (&str, Vec<(&str, Py<PyAny>)>) = match err {
        KdsError::InvalidParameter {
            name,
            value,
            reason,
        } => (
            "InvalidParameterError",
            vec![
                ("name", name.clone().into_pyobject(py)?.into_any().unbind()),
                ("value", value.into_pyobject(py)?.into_any().unbind()),
                (
                    "reason",
                    reason.clone().into_pyobject(py)?.into_any().unbind(),
                ),
            ],
        ),
        KdsError::InvalidInput { what, reason } => (
            "InvalidInputError",
            vec![
                ("what", what.clone().into_pyobject(py)?.into_any().unbind()),
                (
                    "reason",
                    reason.clone().into_pyobject(py)?.into_any().unbind(),
                ),
            ],
        ),
        KdsError::Integration { t, dt, reason } => (
            "IntegrationError",
            vec![
                ("t", t.into_pyobject(py)?.into_any().unbind()),
                ("dt", dt.into_pyobject(py)?.into_any().unbind()),
                (
                    "reason",
                    reason.clone().into_pyobject(py)?.into_any().unbind(),
                ),
            ],
        ),
        KdsError::Convergence { region, reason } => (
            "ConvergenceError",
            vec![
                (
                    "region",
                    region.clone().into_pyobject(py)?.into_any().unbind(),
                ),
                (
                    "reason",
                    reason.clone().into_pyobject(py)?.into_any().unbind(),
                ),
            ],
        ),
    };
    let instance = errors.getattr(class)?.call1((message,))?;
    for (key, value) in attrs {
        instance.setattr(key, value)?;
    }
    Ok(PyErr::from_value(instance))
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

/// One validated vehicle model (the Python `kds.Vehicle` builds and caches it).
#[pyclass(name = "Model", module = "kds._core", frozen)]
pub struct PyModel {
    pub(crate) inner: Model,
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
                to_pyerr(KdsError::InvalidParameter {
                    name: name.clone(),
                    value: f64::NAN,
                    reason: "must be a real number".into(),
                })
            })?;
            if !value.is_finite() {
                return Err(to_pyerr(KdsError::InvalidParameter {
                    name,
                    value,
                    reason: "must be finite".into(),
                }));
            }
            values.set(&name, value).map_err(to_pyerr)?;
        }
        let inner = Model::new(suspension, values).map_err(to_pyerr)?;
        Ok(PyModel { inner })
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
        self.inner.rhs(x, u, &mut dx);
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

/// The parameter table: one dict per parameter (name, unit, section, used_by, bound,
/// provenance, paper_value, description).
#[pyfunction]
fn parameter_specs(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    PARAMETERS
        .iter()
        .map(|s| {
            let d = PyDict::new(py);
            d.set_item("name", s.name)?;
            d.set_item("unit", s.unit)?;
            d.set_item("section", s.section)?;
            d.set_item("used_by", s.used_by.name())?;
            d.set_item("bound", s.bound.describe())?;
            d.set_item("provenance", s.provenance.name())?;
            d.set_item("paper_value", s.paper_value)?;
            d.set_item("description", s.description)?;
            Ok(d)
        })
        .collect()
}

#[pymodule]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    m.add_function(wrap_pyfunction!(parameter_specs, m)?)?;
    modal::register(m)?;
    ride::register(m)?;
    simulate::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
