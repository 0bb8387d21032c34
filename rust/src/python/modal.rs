//! Bindings of the modal analysis (`kds.modal` calls these; see `crate::modal`): the typed
//! `Mode` and `SearchResult`, the evaluations of det(sI − Â(s)) (in a rayon pool of their own,
//! GIL released), the landscape, Â(s) and the constants Python reads.

use super::{interruptible, threads_arg, to_pyerr, usize_arg, PyModel};
use crate::error::KdsError;
use crate::modal::{
    self, landscape, EnergyShares, Landscape, Lines, ModalSystem, Mode, ModeLabel, SearchOptions,
    SearchResult, DEFAULT_BAND_HZ, DEFAULT_GRID, MIN_GRID, POLE_ZERO_MIN_POINTS, SHAPE_DOFS,
    SHAPE_SYMBOLS,
};
use crate::parallel::{in_pool, thread_count};
use numpy::{Complex64, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyDict, PyType};
use rayon::prelude::*;

/// Below this many points an evaluation runs on the calling thread: a pool costs more than it
/// saves (the paper method's Nelder–Mead asks for one point at a time).
const SERIAL_BELOW: usize = 256;

fn input_error(what: &str, reason: String) -> PyErr {
    to_pyerr(KdsError::invalid_input(what, reason))
}

/// A Python complex (or real) number as a finite `Complex64`.
fn complex_of(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<Complex64> {
    let z = if let Ok(c) = obj.cast::<PyComplex>() {
        Complex64::new(c.real(), c.imag())
    } else if let Ok(x) = obj.extract::<f64>() {
        Complex64::new(x, 0.0)
    } else {
        return Err(input_error(
            what,
            format!("must be a complex number, got {}", obj.repr()?),
        ));
    };
    if !(z.re.is_finite() && z.im.is_finite()) {
        return Err(input_error(what, format!("must be finite, got {z}")));
    }
    Ok(z)
}

fn py_complex(py: Python<'_>, z: Complex64) -> Bound<'_, PyComplex> {
    PyComplex::from_doubles(py, z.re, z.im)
}

/// Owned, finite points of the s-plane (copied before the GIL is released: NumPy may be mutated
/// by another thread meanwhile).
fn points_of(s: &PyReadonlyArray1<'_, Complex64>) -> PyResult<Vec<Complex64>> {
    let points: Vec<Complex64> = s.as_array().iter().copied().collect();
    if let Some(bad) = points
        .iter()
        .find(|z| !(z.re.is_finite() && z.im.is_finite()))
    {
        return Err(input_error(
            "s",
            format!("every point must be finite, got {bad}"),
        ));
    }
    Ok(points)
}

/// `f` at every point, in a pool of `threads` (serially for a few points); same values either
/// way. Many points run off the calling thread, the GIL released and Ctrl-C heard
/// ([`interruptible`]); a few (the paper method's Nelder–Mead asks for one at a time) run
/// directly, where a thread start would cost more than the work.
fn map_points<T: Send>(
    py: Python<'_>,
    points: &[Complex64],
    threads: Option<usize>,
    f: impl Fn(Complex64) -> T + Sync + Send,
) -> PyResult<Vec<T>> {
    if points.len() < SERIAL_BELOW {
        // Check a given count; the default needs no check (and finding it costs a system call).
        thread_count(threads.or(Some(1))).map_err(to_pyerr)?;
        return Ok(points.iter().map(|z| f(*z)).collect());
    }
    let each = |z: &Complex64| {
        crate::interrupt::check()?;
        Ok(f(*z))
    };
    interruptible(py, || {
        if threads == Some(1) {
            return points.iter().map(each).collect();
        }
        in_pool(threads, || points.par_iter().map(each).collect())?
    })
}

/// Refuse an evaluation whose points (in, and out as `bytes_out` each) exceed the memory limit.
fn reserve_points(points: usize, bytes_out: usize) -> PyResult<()> {
    let bytes_each = std::mem::size_of::<Complex64>() + bytes_out;
    crate::limits::reserve("s points", points as f64, bytes_each).map_err(to_pyerr)?;
    Ok(())
}

/// One mode: a complex pair (its upper member) or a real root, with its shape on `SHAPE_DOFS`,
/// label and stored-energy shares. `Mode(eigenvalue, shape, label, energy)` rebuilds one
/// (frequency and damping ratio follow from the eigenvalue).
#[pyclass(frozen, module = "kds._core", name = "Mode")]
pub struct PyMode {
    inner: Mode,
}

type ModeArgs<'py> = (
    Bound<'py, PyComplex>,
    Bound<'py, PyArray1<Complex64>>,
    &'static str,
    Bound<'py, PyDict>,
);

#[pymethods]
impl PyMode {
    #[new]
    fn new(
        eigenvalue: &Bound<'_, PyAny>,
        shape: Vec<Bound<'_, PyAny>>,
        label: &str,
        energy: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let eigenvalue = complex_of("eigenvalue", eigenvalue)?;
        if shape.len() != SHAPE_DOFS.len() {
            return Err(input_error(
                "shape",
                format!(
                    "must have {} entries ({}), got {}",
                    SHAPE_DOFS.len(),
                    SHAPE_DOFS.join(", "),
                    shape.len()
                ),
            ));
        }
        let mut values = [Complex64::new(0.0, 0.0); 7];
        for (v, obj) in values.iter_mut().zip(&shape) {
            *v = complex_of("shape", obj)?;
        }
        let label = ModeLabel::parse(label).map_err(to_pyerr)?;
        let energy = EnergyShares::from_values(shares_of(energy)?);
        Ok(PyMode {
            inner: Mode::new(eigenvalue, values, label, energy),
        })
    }

    /// λ (1/s), Im λ ≥ 0; exactly 0 for the fluid-volume root.
    #[getter]
    fn eigenvalue<'py>(&self, py: Python<'py>) -> Bound<'py, PyComplex> {
        py_complex(py, self.inner.eigenvalue)
    }
    /// Natural frequency |λ|/2π (Hz).
    #[getter]
    fn frequency_hz(&self) -> f64 {
        self.inner.frequency_hz
    }
    /// −Re λ/|λ| (1 for a decaying real root and for λ = 0).
    #[getter]
    fn damping_ratio(&self) -> f64 {
        self.inner.damping_ratio
    }
    /// The mode on `SHAPE_DOFS` (m, rad), 1 at the largest-magnitude entry (a copy).
    #[getter]
    fn shape<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        PyArray1::from_slice(py, &self.inner.shape)
    }
    /// One of `MODE_LABELS`.
    #[getter]
    fn label(&self) -> &'static str {
        self.inner.label.name()
    }
    /// Shares of the stored energy by `ENERGY_SHARES` name (sum 1).
    #[getter]
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, v) in EnergyShares::NAMES.iter().zip(self.inner.energy.values()) {
            d.set_item(name, v)?;
        }
        Ok(d)
    }
    /// True for a complex pair.
    #[getter]
    fn oscillatory(&self) -> bool {
        self.inner.is_oscillatory()
    }
    /// −1/Re λ (s): the 1/e decay time of a real root (or of a pair's envelope); inf for λ = 0.
    #[getter]
    fn time_constant_s(&self) -> f64 {
        self.inner.time_constant_s()
    }
    /// This mode's shape, label and energy shares at another eigenvalue (the paper method's
    /// Nelder–Mead roots carry the matching certified mode's).
    fn with_eigenvalue(&self, eigenvalue: &Bound<'_, PyAny>) -> PyResult<Self> {
        let z = complex_of("eigenvalue", eigenvalue)?;
        Ok(PyMode {
            inner: self.inner.with_eigenvalue(z),
        })
    }
    fn __repr__(&self) -> String {
        let m = &self.inner;
        format!(
            "Mode({}, {:.4} Hz, damping ratio {:.4}, eigenvalue {:.6e}{:+.6e}j)",
            m.label.name(),
            m.frequency_hz,
            m.damping_ratio,
            m.eigenvalue.re,
            m.eigenvalue.im
        )
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyType>, ModeArgs<'py>)> {
        let py = slf.py();
        let m = &slf.get().inner;
        Ok((
            py.get_type::<PyMode>(),
            (
                py_complex(py, m.eigenvalue),
                PyArray1::from_slice(py, &m.shape),
                m.label.name(),
                slf.get().energy(py)?,
            ),
        ))
    }
}

/// The four energy shares of a mapping keyed by `EnergyShares::NAMES`, nothing else.
fn shares_of(energy: &Bound<'_, PyAny>) -> PyResult<[f64; 4]> {
    let names = EnergyShares::NAMES;
    let bad = || {
        input_error(
            "energy",
            format!("must map exactly {} to numbers", names.join(", ")),
        )
    };
    if energy.len().map_err(|_| bad())? != names.len() {
        return Err(bad());
    }
    let mut out = [0.0; 4];
    for (v, name) in out.iter_mut().zip(names) {
        *v = energy
            .get_item(name)
            .and_then(|x| x.extract::<f64>())
            .map_err(|_| bad())?;
    }
    Ok(out)
}

/// A certified set of roots of det(sI − Â(s)) in a band: the roots (both members of each
/// pair, sorted by |s|), one `Mode` per pair or real root, and the certificate — the winding
/// number of det on the contour(s) (zeros minus poles) and the poles of Y(s) inside.
#[pyclass(frozen, module = "kds._core", name = "SearchResult")]
pub struct PySearchResult {
    inner: SearchResult,
}

type SearchArgs<'py> = (
    Vec<PyMode>,
    Bound<'py, PyArray1<Complex64>>,
    i64,
    i64,
    (f64, f64),
    usize,
);

#[pymethods]
impl PySearchResult {
    #[new]
    fn new(
        modes: Vec<Bound<'_, PyMode>>,
        roots: Vec<Bound<'_, PyAny>>,
        winding: i64,
        poles: i64,
        radii: (f64, f64),
        newton_iterations: usize,
    ) -> PyResult<Self> {
        let roots = roots
            .iter()
            .map(|z| complex_of("roots", z))
            .collect::<PyResult<Vec<_>>>()?;
        Ok(PySearchResult {
            inner: SearchResult {
                roots,
                modes: modes.iter().map(|m| m.get().inner.clone()).collect(),
                winding,
                poles,
                radii,
                newton_iterations,
            },
        })
    }
    /// One mode per pair or real root, sorted by |λ|.
    #[getter]
    fn modes(&self) -> Vec<PyMode> {
        self.inner
            .modes
            .iter()
            .map(|m| PyMode { inner: m.clone() })
            .collect()
    }
    /// Every root in the band, both members of each pair, sorted by |s| (1/s).
    #[getter]
    fn roots<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        PyArray1::from_slice(py, &self.inner.roots)
    }
    /// Winding number of det(sI − Â(s)) on the band's contour(s): zeros minus poles.
    #[getter]
    fn winding(&self) -> i64 {
        self.inner.winding
    }
    /// Poles of det(sI − Â(s)) inside the band (twice the zeros of the pole function).
    #[getter]
    fn poles(&self) -> i64 {
        self.inner.poles
    }
    /// Contour radii actually used (rad/s; inner 0 when the band starts at 0 Hz).
    #[getter]
    fn radii(&self) -> (f64, f64) {
        self.inner.radii
    }
    /// Newton iterations spent.
    #[getter]
    fn newton_iterations(&self) -> usize {
        self.inner.newton_iterations
    }
    fn __repr__(&self) -> String {
        let r = &self.inner;
        format!(
            "SearchResult({} roots, {} modes, winding {} + {} poles, radii ({:.6e}, {:.6e}) rad/s)",
            r.roots.len(),
            r.modes.len(),
            r.winding,
            r.poles,
            r.radii.0,
            r.radii.1
        )
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyType>, SearchArgs<'py>)> {
        let py = slf.py();
        let r = &slf.get().inner;
        Ok((
            py.get_type::<PySearchResult>(),
            (
                slf.get().modes(),
                PyArray1::from_slice(py, &r.roots),
                r.winding,
                r.poles,
                r.radii,
                r.newton_iterations,
            ),
        ))
    }
}

/// Every mode of the linear model (faer eigen-decomposition), sorted by |λ|.
#[pyfunction]
fn modal_eig(model: &PyModel) -> PyResult<Vec<PyMode>> {
    let modes = modal::eig_modes(&model.inner).map_err(to_pyerr)?;
    Ok(modes.into_iter().map(|inner| PyMode { inner }).collect())
}

/// log|det(sI − Â(s))| for a 1-D complex array `s`, in a pool of `threads` (GIL released).
#[pyfunction]
#[pyo3(signature = (model, s, lines, threads=None))]
fn modal_log_abs_det<'py>(
    py: Python<'py>,
    model: &PyModel,
    s: PyReadonlyArray1<'py, Complex64>,
    lines: &str,
    #[pyo3(from_py_with = threads_arg)] threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let lines = Lines::parse(lines).map_err(to_pyerr)?;
    reserve_points(s.len()?, 8)?;
    let points = points_of(&s)?;
    let mut sys = ModalSystem::new(&model.inner, lines);
    if points.len() >= POLE_ZERO_MIN_POINTS {
        sys = sys.with_pole_zero(&model.inner);
    }
    let out = map_points(py, &points, threads, |z| sys.log_abs_det(z))?;
    Ok(PyArray1::from_vec(py, out))
}

/// d/ds log det(sI − Â(s)) (Jacobi's formula) for a 1-D complex array `s`.
#[pyfunction]
#[pyo3(signature = (model, s, lines, threads=None))]
fn modal_dlog_det<'py>(
    py: Python<'py>,
    model: &PyModel,
    s: PyReadonlyArray1<'py, Complex64>,
    lines: &str,
    #[pyo3(from_py_with = threads_arg)] threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let lines = Lines::parse(lines).map_err(to_pyerr)?;
    reserve_points(s.len()?, 16)?;
    let points = points_of(&s)?;
    let sys = ModalSystem::new(&model.inner, lines);
    let out = map_points(py, &points, threads, |z| sys.eval(z).dlog)?;
    Ok(PyArray1::from_vec(py, out))
}

fn landscape_size_arg(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    usize_arg("n", obj, 0)
}

fn search_grid_arg(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    usize_arg("grid", obj, 0)
}

type LandscapeArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
);

/// The log|det| landscape up to `f_hi` Hz on an n × n grid: (Re axis, Im axis, values[i, j] at
/// Re[i] + i·Im[j]), in a pool of `threads` (GIL released).
#[pyfunction]
#[pyo3(signature = (model, f_hi, n, lines, threads=None))]
fn modal_landscape<'py>(
    py: Python<'py>,
    model: &PyModel,
    f_hi: f64,
    #[pyo3(from_py_with = landscape_size_arg)] n: usize,
    lines: &str,
    #[pyo3(from_py_with = threads_arg)] threads: Option<usize>,
) -> PyResult<LandscapeArrays<'py>> {
    let lines = Lines::parse(lines).map_err(to_pyerr)?;
    Landscape::check(f_hi, n).map_err(to_pyerr)?;
    crate::limits::reserve("landscape points", n as f64 * n as f64, 8).map_err(to_pyerr)?;
    let mut sys = ModalSystem::new(&model.inner, lines);
    if n * n >= POLE_ZERO_MIN_POINTS {
        sys = sys.with_pole_zero(&model.inner);
    }
    let land = interruptible(py, || {
        in_pool(threads, || Landscape::log_abs_det(&sys, f_hi, n))?
    })?;
    let (re, im) = land.axes();
    let values = PyArray1::from_vec(py, land.values).reshape([n, n])?;
    Ok((
        PyArray1::from_vec(py, re),
        PyArray1::from_vec(py, im),
        values,
    ))
}

/// The certified root search in the band [f_lo, f_hi] Hz.
#[pyfunction]
#[pyo3(signature = (model, f_lo, f_hi, lines, grid=DEFAULT_GRID))]
fn modal_search(
    py: Python<'_>,
    model: &PyModel,
    f_lo: f64,
    f_hi: f64,
    lines: &str,
    #[pyo3(from_py_with = search_grid_arg)] grid: usize,
) -> PyResult<PySearchResult> {
    let lines = Lines::parse(lines).map_err(to_pyerr)?;
    let opts = SearchOptions { f_lo, f_hi, grid };
    let inner = &model.inner;
    let mut res = interruptible(py, || modal::det_search(inner, lines, &opts))?;
    // The labels one-to-one over the band's modes, as eig_modes makes them over all.
    modal::assign_labels(inner, &mut res.modes);
    Ok(PySearchResult { inner: res })
}

/// The paper's Â(s) (26×26 for the VKDS with the chamber admittance of `lines`; the 14×14 A
/// for the VCS).
#[pyfunction]
#[pyo3(signature = (model, s, lines))]
fn modal_a_hat<'py>(
    py: Python<'py>,
    model: &PyModel,
    s: &Bound<'py, PyAny>,
    lines: &str,
) -> PyResult<Bound<'py, PyArray2<Complex64>>> {
    let lines = Lines::parse(lines).map_err(to_pyerr)?;
    let s = complex_of("s", s)?;
    let a = modal::a_hat(&model.inner, lines, s);
    let n = a.nrows();
    // nalgebra is column-major; NumPy wants rows.
    let rows: Vec<Complex64> = (0..n * n).map(|k| a[(k / n, k % n)]).collect();
    PyArray1::from_vec(py, rows).reshape([n, n])
}

/// Closed-form poles of det(sI − Â(s)) for lumped lines (empty for the VCS).
#[pyfunction]
fn modal_lumped_poles<'py>(py: Python<'py>, model: &PyModel) -> Bound<'py, PyArray1<Complex64>> {
    PyArray1::from_vec(py, modal::lumped_poles(&model.inner))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMode>()?;
    m.add_class::<PySearchResult>()?;
    m.add_function(wrap_pyfunction!(modal_eig, m)?)?;
    m.add_function(wrap_pyfunction!(modal_log_abs_det, m)?)?;
    m.add_function(wrap_pyfunction!(modal_dlog_det, m)?)?;
    m.add_function(wrap_pyfunction!(modal_landscape, m)?)?;
    m.add_function(wrap_pyfunction!(modal_search, m)?)?;
    m.add_function(wrap_pyfunction!(modal_a_hat, m)?)?;
    m.add_function(wrap_pyfunction!(modal_lumped_poles, m)?)?;
    m.add("MODE_LABELS", ModeLabel::NAMES)?;
    m.add("SHAPE_DOFS", SHAPE_DOFS)?;
    m.add("SHAPE_SYMBOLS", SHAPE_SYMBOLS)?;
    m.add("ENERGY_SHARES", EnergyShares::NAMES)?;
    m.add("LINE_MODELS", Lines::NAMES)?;
    m.add("SEARCH_GRID", DEFAULT_GRID)?;
    m.add("SEARCH_MIN_GRID", MIN_GRID)?;
    m.add("SEARCH_BAND_HZ", DEFAULT_BAND_HZ)?;
    m.add("LANDSCAPE_MAX_GRID", landscape::MAX_GRID)?;
    Ok(())
}
