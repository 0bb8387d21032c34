//! Bindings of the modal analysis (`kds.modal` calls these; see `crate::modal`).

use super::{to_pyerr, PyModel};
use crate::error::KdsError;
use crate::modal::{self, Lines, ModalSystem, Mode, SearchOptions};
use numpy::{Complex64, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyDict};
use rayon::prelude::*;

fn mode_dict<'py>(py: Python<'py>, m: &Mode) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "eigenvalue",
        PyComplex::from_doubles(py, m.eigenvalue.re, m.eigenvalue.im),
    )?;
    d.set_item("frequency_hz", m.frequency_hz)?;
    d.set_item("damping_ratio", m.damping_ratio)?;
    d.set_item("shape", PyArray1::from_slice(py, &m.shape))?;
    d.set_item("label", m.label.name())?;
    let e = PyDict::new(py);
    e.set_item("body", m.energy.body)?;
    e.set_item("wheels", m.energy.wheels)?;
    e.set_item("bars", m.energy.bars)?;
    e.set_item("fluid", m.energy.fluid)?;
    d.set_item("energy", e)?;
    Ok(d)
}

/// Every mode of the linear model (faer eigen-decomposition), sorted by |λ|.
#[pyfunction]
fn modal_eig<'py>(py: Python<'py>, model: &PyModel) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let modes = modal::eig_modes(&model.inner).map_err(to_pyerr)?;
    modes.iter().map(|m| mode_dict(py, m)).collect()
}

/// log|det(sI − Â(s))| for a 1-D complex array `s` (evaluated in parallel, GIL released).
#[pyfunction]
fn modal_log_abs_det<'py>(
    py: Python<'py>,
    model: &PyModel,
    s: PyReadonlyArray1<'py, Complex64>,
    lines: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let lines = Lines::parse(lines).map_err(to_pyerr)?;
    // Own the input before the GIL goes: NumPy may be mutated by another thread meanwhile.
    let points: Vec<Complex64> = s.as_array().iter().copied().collect();
    if let Some(bad) = points
        .iter()
        .find(|z| !(z.re.is_finite() && z.im.is_finite()))
    {
        return Err(to_pyerr(KdsError::invalid_input(
            "s",
            format!("every point must be finite, got {bad}"),
        )));
    }
    let sys = ModalSystem::new(&model.inner, lines);
    let out: Vec<f64> = py.detach(|| points.par_iter().map(|z| sys.log_abs_det(*z)).collect());
    Ok(PyArray1::from_vec(py, out))
}

/// d/ds log det(sI − Â(s)) (Jacobi's formula) for a 1-D complex array `s`.
#[pyfunction]
fn modal_dlog_det<'py>(
    py: Python<'py>,
    model: &PyModel,
    s: PyReadonlyArray1<'py, Complex64>,
    lines: &str,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let lines = Lines::parse(lines).map_err(to_pyerr)?;
    let points: Vec<Complex64> = s.as_array().iter().copied().collect();
    let sys = ModalSystem::new(&model.inner, lines);
    let out: Vec<Complex64> = py.detach(|| points.par_iter().map(|z| sys.eval(*z).dlog).collect());
    Ok(PyArray1::from_vec(py, out))
}

/// The certified root search in the band [f_lo, f_hi] Hz.
#[pyfunction]
#[pyo3(signature = (model, f_lo, f_hi, lines, grid=48))]
fn modal_search<'py>(
    py: Python<'py>,
    model: &PyModel,
    f_lo: f64,
    f_hi: f64,
    lines: &str,
    grid: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let lines = Lines::parse(lines).map_err(to_pyerr)?;
    let opts = SearchOptions { f_lo, f_hi, grid };
    let inner = &model.inner;
    let res = py
        .detach(|| modal::det_search(inner, lines, &opts))
        .map_err(to_pyerr)?;
    let d = PyDict::new(py);
    let modes: PyResult<Vec<_>> = res.modes.iter().map(|m| mode_dict(py, m)).collect();
    d.set_item("modes", modes?)?;
    d.set_item("roots", PyArray1::from_slice(py, &res.roots))?;
    d.set_item("winding", res.winding)?;
    d.set_item("poles", res.poles)?;
    d.set_item("radii", res.radii)?;
    d.set_item("newton_iterations", res.newton_iterations)?;
    Ok(d)
}

/// Closed-form poles of det(sI − Â(s)) for lumped lines (empty for the VCS).
#[pyfunction]
fn modal_lumped_poles<'py>(py: Python<'py>, model: &PyModel) -> Bound<'py, PyArray1<Complex64>> {
    PyArray1::from_vec(py, modal::lumped_poles(&model.inner))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(modal_eig, m)?)?;
    m.add_function(wrap_pyfunction!(modal_log_abs_det, m)?)?;
    m.add_function(wrap_pyfunction!(modal_dlog_det, m)?)?;
    m.add_function(wrap_pyfunction!(modal_search, m)?)?;
    m.add_function(wrap_pyfunction!(modal_lumped_poles, m)?)?;
    Ok(())
}
