//! Bindings of `road` and `ride`: the typed road objects (`RoadSpectrum`, `Road`, `Tracks`,
//! `MonteCarloOptions`), road synthesis, weightings, spectral and Monte-Carlo RMS, and the
//! constants the Python layer reads. Validation and conversion only; long work runs with the
//! GIL released, the Monte Carlo in a pool of its own (`threads=`).

use super::{
    count_arg, interruptible, seeds_arg, slice_of, threads_arg, to_pyerr, usize_arg, PyModel,
};
use crate::error::KdsError;
use crate::ride::{
    monte_carlo_rms, output_psd, slowest_decay_time, spectral_rms, MonteCarlo, RideSystem,
    Weighting, DEFAULT_DT, DEFAULT_DURATION, DEFAULT_PANELS, DEFAULT_WARMUP, MAX_SAMPLES,
};
use crate::road::{
    class_gd0, grid_tracks, tracks, CoherenceTable, Road, Sampler, SpatialPsd, Synthesis, Track,
    BAND, CLASSES, COMPONENT_LIMIT, DEFAULT_COMPONENTS, ISO_WAVINESS, N0,
};
use num_complex::Complex64;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyType};

/// Borrowed (n, gamma) arrays of a coherence table, as Python passes them.
type CoherenceArg<'py> = Option<(PyReadonlyArray1<'py, f64>, PyReadonlyArray1<'py, f64>)>;
/// Owned (n, gamma) arrays, as the getters and `__reduce__` return them.
type CoherenceArrays<'py> = Option<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)>;

fn coherence_of(table: CoherenceArg<'_>) -> PyResult<Option<CoherenceTable>> {
    match table {
        None => Ok(None),
        Some((n, g)) => CoherenceTable::new(
            slice_of(&n, "coherence n")?.to_vec(),
            slice_of(&g, "coherence gamma")?.to_vec(),
        )
        .map(Some)
        .map_err(to_pyerr),
    }
}

fn coherence_arrays<'py>(py: Python<'py>, t: Option<&CoherenceTable>) -> CoherenceArrays<'py> {
    t.map(|t| {
        (
            PyArray1::from_slice(py, &t.n),
            PyArray1::from_slice(py, &t.gamma),
        )
    })
}

fn finite(name: &str, v: f64, unit: &str) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(to_pyerr(KdsError::invalid_input(
            name,
            format!("must be finite ({unit}), got {v}"),
        )))
    }
}

fn owned_f64(a: &PyReadonlyArray1<'_, f64>) -> Vec<f64> {
    a.as_array().iter().copied().collect()
}

/// A one-sided spatial displacement PSD G_d(n) = gd0 (n / n0)^(−waviness) (m³), n in cycles/m.
#[pyclass(frozen, module = "kds._core", name = "RoadSpectrum")]
pub struct PyRoadSpectrum {
    inner: SpatialPsd,
}

#[pymethods]
impl PyRoadSpectrum {
    #[new]
    #[pyo3(signature = (gd0, n0=N0, waviness=ISO_WAVINESS))]
    fn new(gd0: f64, n0: f64, waviness: f64) -> PyResult<Self> {
        let inner = SpatialPsd::new(gd0, n0, waviness).map_err(to_pyerr)?;
        Ok(PyRoadSpectrum { inner })
    }

    /// The spectrum of ISO 8608 class A..H.
    #[staticmethod]
    fn iso(road_class: char) -> PyResult<Self> {
        let inner = SpatialPsd::iso(road_class).map_err(to_pyerr)?;
        Ok(PyRoadSpectrum { inner })
    }

    /// G_d(n_0), m³.
    #[getter]
    fn gd0(&self) -> f64 {
        self.inner.gd0
    }
    /// Reference spatial frequency n_0, cycles/m.
    #[getter]
    fn n0(&self) -> f64 {
        self.inner.n0
    }
    /// Waviness w.
    #[getter]
    fn waviness(&self) -> f64 {
        self.inner.waviness
    }

    /// G_d(n) (m³) at spatial frequencies n (cycles/m).
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        n: PyReadonlyArray1<'py, f64>,
    ) -> Bound<'py, PyArray1<f64>> {
        let out: Vec<f64> = n.as_array().iter().map(|&v| self.inner.at(v)).collect();
        PyArray1::from_vec(py, out)
    }

    /// One-sided temporal PSD G_d(f / v) / v (m²/Hz) at frequencies f (Hz), speed v (m/s).
    fn temporal<'py>(
        &self,
        py: Python<'py>,
        f: PyReadonlyArray1<'py, f64>,
        speed: f64,
    ) -> Bound<'py, PyArray1<f64>> {
        let out: Vec<f64> = f
            .as_array()
            .iter()
            .map(|&fi| self.inner.at(fi / speed) / speed)
            .collect();
        PyArray1::from_vec(py, out)
    }

    /// ∫ G_d dn over [a, b] (m²): the displacement variance of that band.
    fn integral(&self, a: f64, b: f64) -> f64 {
        self.inner.integral(a, b)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyType>, (f64, f64, f64))> {
        let s = slf.get().inner;
        Ok((slf.get_type(), (s.gd0, s.n0, s.waviness)))
    }

    fn __repr__(&self) -> String {
        let s = self.inner;
        format!(
            "RoadSpectrum(gd0={:e}, n0={}, waviness={})",
            s.gd0, s.n0, s.waviness
        )
    }
}

/// The road the four wheels meet: spectrum, speed (m/s), spatial band (cycles/m) and the
/// left/right coherence table (n, gamma) (None: independent tracks).
#[pyclass(frozen, module = "kds._core", name = "Road")]
pub struct PyRoad {
    inner: Road,
}

#[pymethods]
impl PyRoad {
    #[new]
    #[pyo3(signature = (spectrum, speed, band=BAND, coherence=None))]
    fn new(
        spectrum: &PyRoadSpectrum,
        speed: f64,
        band: (f64, f64),
        coherence: CoherenceArg<'_>,
    ) -> PyResult<Self> {
        let coherence = coherence_of(coherence)?;
        let inner = Road::new(spectrum.inner, band, speed, coherence).map_err(to_pyerr)?;
        Ok(PyRoad { inner })
    }

    #[getter]
    fn spectrum(&self) -> PyRoadSpectrum {
        PyRoadSpectrum {
            inner: self.inner.psd,
        }
    }
    /// Speed, m/s.
    #[getter]
    fn speed(&self) -> f64 {
        self.inner.speed
    }
    /// Spatial band (n_lo, n_hi), cycles/m.
    #[getter]
    fn band(&self) -> (f64, f64) {
        self.inner.band
    }
    /// The coherence table (n in cycles/m, gamma), or None for independent tracks.
    #[getter]
    fn coherence<'py>(&self, py: Python<'py>) -> CoherenceArrays<'py> {
        coherence_arrays(py, self.inner.coherence.as_ref())
    }

    #[expect(
        clippy::type_complexity,
        reason = "the constructor's arguments, spelled out"
    )]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(
        Bound<'py, PyType>,
        (PyRoadSpectrum, f64, (f64, f64), CoherenceArrays<'py>),
    )> {
        let py = slf.py();
        let r = &slf.get().inner;
        Ok((
            slf.get_type(),
            (
                PyRoadSpectrum { inner: r.psd },
                r.speed,
                r.band,
                coherence_arrays(py, r.coherence.as_ref()),
            ),
        ))
    }

    fn __repr__(&self) -> String {
        let r = &self.inner;
        format!(
            "Road(gd0={:e} m^3, speed={} m/s, band=({}, {}) cycles/m, coherence={})",
            r.psd.gd0,
            r.speed,
            r.band.0,
            r.band.1,
            if r.coherence.is_some() {
                "table"
            } else {
                "None"
            }
        )
    }
}

/// Options of the Monte-Carlo ride method: time step, recorded duration and discarded
/// warm-up, all in s.
#[pyclass(frozen, module = "kds._core", name = "MonteCarloOptions")]
pub struct PyMonteCarloOptions {
    inner: MonteCarlo,
}

#[pymethods]
impl PyMonteCarloOptions {
    #[new]
    #[pyo3(signature = (dt=DEFAULT_DT, duration=DEFAULT_DURATION, warmup=DEFAULT_WARMUP))]
    fn new(dt: f64, duration: f64, warmup: f64) -> PyResult<Self> {
        let inner = MonteCarlo::new(dt, duration, warmup).map_err(to_pyerr)?;
        Ok(PyMonteCarloOptions { inner })
    }
    /// Time step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt
    }
    /// Recorded time per seed, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }
    /// Discarded start, s.
    #[getter]
    fn warmup(&self) -> f64 {
        self.inner.warmup
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyType>, (f64, f64, f64))> {
        let o = slf.get().inner;
        Ok((slf.get_type(), (o.dt, o.duration, o.warmup)))
    }
    fn __repr__(&self) -> String {
        let o = self.inner;
        format!(
            "MonteCarloOptions(dt={}, duration={}, warmup={})",
            o.dt, o.duration, o.warmup
        )
    }
}

fn n_samples_arg(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    usize_arg("n_samples", obj, 0)
}

fn seed_arg(obj: &Bound<'_, PyAny>) -> PyResult<u64> {
    count_arg("seed", obj, 0, u64::MAX)
}

fn components_arg(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    usize_arg("components", obj, 0)
}

fn panels_arg(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    usize_arg("panels", obj, 0)
}

/// The left and right sum-of-cosines tracks of one seed: z(x) = Re Σ c_k exp(j 2π n_k x), with
/// spatial frequencies n_k (cycles/m) and complex amplitudes c_k (m).
#[pyclass(frozen, module = "kds._core", name = "Tracks")]
pub struct PyTracks {
    left: Track,
    right: Track,
}

fn track_of(
    freq: &PyReadonlyArray1<'_, f64>,
    amp: &PyReadonlyArray1<'_, Complex64>,
    side: &str,
) -> PyResult<Track> {
    let freq = owned_f64(freq);
    let amp: Vec<Complex64> = amp.as_array().iter().copied().collect();
    if freq.len() != amp.len() {
        return Err(to_pyerr(KdsError::invalid_input(
            format!("{side} track"),
            format!(
                "needs as many frequencies as amplitudes, got {} and {}",
                freq.len(),
                amp.len()
            ),
        )));
    }
    if let Some(bad) = freq.iter().find(|n| !n.is_finite()) {
        return Err(to_pyerr(KdsError::invalid_input(
            format!("{side} track"),
            format!("frequencies must be finite (cycles/m), got {bad}"),
        )));
    }
    Ok(Track { freq, amp })
}

#[pymethods]
impl PyTracks {
    #[new]
    fn new(
        freq_left: PyReadonlyArray1<'_, f64>,
        amp_left: PyReadonlyArray1<'_, Complex64>,
        freq_right: PyReadonlyArray1<'_, f64>,
        amp_right: PyReadonlyArray1<'_, Complex64>,
    ) -> PyResult<Self> {
        Ok(PyTracks {
            left: track_of(&freq_left, &amp_left, "left")?,
            right: track_of(&freq_right, &amp_right, "right")?,
        })
    }
    /// Spatial frequencies of the left track, cycles/m.
    #[getter]
    fn freq_left<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.left.freq)
    }
    /// Complex amplitudes of the left track, m.
    #[getter]
    fn amp_left<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        PyArray1::from_slice(py, &self.left.amp)
    }
    /// Spatial frequencies of the right track, cycles/m.
    #[getter]
    fn freq_right<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.right.freq)
    }
    /// Complex amplitudes of the right track, m.
    #[getter]
    fn amp_right<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        PyArray1::from_slice(py, &self.right.amp)
    }

    /// Heights (m) at x_j = x0 + j dx − offsets[i] (m) for output i, output i from track
    /// [left, right][i % 2], by the three-term recurrence: shape (n_samples, len(offsets)).
    fn sample<'py>(
        &self,
        py: Python<'py>,
        offsets: Vec<f64>,
        x0: f64,
        dx: f64,
        #[pyo3(from_py_with = n_samples_arg)] n_samples: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x0 = finite("x0", x0, "m")?;
        let dx = finite("dx", dx, "m")?;
        if offsets.is_empty() {
            return Err(to_pyerr(KdsError::invalid_input(
                "offsets",
                "need at least one offset (m)",
            )));
        }
        for &o in &offsets {
            finite("offset", o, "m")?;
        }
        let m = offsets.len();
        let cells = n_samples as f64 * m as f64;
        let cells = crate::limits::reserve("road samples", cells, 8).map_err(to_pyerr)?;
        let pair = [self.left.clone(), self.right.clone()];
        let data = interruptible(py, || {
            let mut s = Sampler::new(&pair, &offsets, x0, dx);
            let mut out = vec![0.0; cells];
            for (k, row) in out.chunks_exact_mut(m).enumerate() {
                // A row costs a few ns per component: 16 rows are ~1 ms at the most components.
                if k % 16 == 0 {
                    crate::interrupt::check()?;
                }
                s.next(row);
            }
            Ok(out)
        })?;
        PyArray1::from_vec(py, data).reshape([n_samples, m])
    }

    /// Direct evaluation (no recurrence) of the "left" or "right" track at positions x (m).
    #[pyo3(signature = (x, side="left"))]
    fn at<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
        side: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let track = match side {
            "left" => &self.left,
            "right" => &self.right,
            _ => {
                return Err(to_pyerr(KdsError::invalid_input(
                    "side",
                    format!("must be \"left\" or \"right\", got {side:?}"),
                )))
            }
        };
        let out: Vec<f64> = x.as_array().iter().map(|&xi| track.eval(xi)).collect();
        Ok(PyArray1::from_vec(py, out))
    }

    #[expect(
        clippy::type_complexity,
        reason = "the constructor's four arrays, spelled out"
    )]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(
        Bound<'py, PyType>,
        (
            Bound<'py, PyArray1<f64>>,
            Bound<'py, PyArray1<Complex64>>,
            Bound<'py, PyArray1<f64>>,
            Bound<'py, PyArray1<Complex64>>,
        ),
    )> {
        let py = slf.py();
        let t = slf.get();
        Ok((
            slf.get_type(),
            (
                t.freq_left(py),
                t.amp_left(py),
                t.freq_right(py),
                t.amp_right(py),
            ),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Tracks({} left and {} right components)",
            self.left.freq.len(),
            self.right.freq.len()
        )
    }
}

/// The two sum-of-cosines tracks of one seed. Without `period`: `components` cosines jittered
/// on equal bins of the band; with it, the grid m / period (cycles/m) of the band (the tracks
/// of the Monte Carlo). The right track shares the left's frequencies only with a coherence.
#[pyfunction]
#[pyo3(signature = (spectrum, band, seed, *, components=DEFAULT_COMPONENTS, coherence=None, period=None))]
fn road_tracks(
    py: Python<'_>,
    spectrum: &PyRoadSpectrum,
    band: (f64, f64),
    #[pyo3(from_py_with = seed_arg)] seed: u64,
    #[pyo3(from_py_with = components_arg)] components: usize,
    coherence: CoherenceArg<'_>,
    period: Option<f64>,
) -> PyResult<PyTracks> {
    let psd = spectrum.inner;
    let syn = Synthesis::new(band, components).map_err(to_pyerr)?;
    let coh = coherence_of(coherence)?;
    if let Some(p) = period {
        if !(p.is_finite() && p > 0.0 && p * band.1 < 1e8) {
            return Err(to_pyerr(KdsError::invalid_input(
                "period",
                format!("must be finite, > 0 m and below 1e8 / n_hi, got {p} m"),
            )));
        }
    }
    // Two tracks of a frequency and a complex amplitude per component (one per 1/period of
    // band on a grid), each copied once more to NumPy when read.
    let per_track = match period {
        Some(p) => p * (syn.band.1 - syn.band.0) + 1.0,
        None => components as f64,
    };
    let bytes_each = 2 * (8 + std::mem::size_of::<Complex64>());
    crate::limits::reserve("road components", 2.0 * per_track, bytes_each).map_err(to_pyerr)?;
    let [left, right] = interruptible(py, || {
        Ok(match period {
            Some(p) => grid_tracks(&psd, syn.band, p, seed, coh.as_ref()),
            None => tracks(&psd, &syn, seed, coh.as_ref()),
        })
    })?;
    Ok(PyTracks { left, right })
}

fn weighting_of(name: Option<&str>) -> PyResult<Weighting> {
    Weighting::parse(name.unwrap_or("none")).map_err(to_pyerr)
}

/// ISO 2631-1 weighting W(j 2π f) (complex) at frequencies f (Hz).
#[pyfunction]
fn weighting_response<'py>(
    py: Python<'py>,
    name: &str,
    f: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let w = Weighting::parse(name).map_err(to_pyerr)?;
    let out: Vec<Complex64> = f.as_array().iter().map(|&fi| w.response(fi)).collect();
    Ok(PyArray1::from_vec(py, out))
}

/// The analog sections of a weighting: list of ([b2, b1, b0], [1, a1, a0]) in s (rad/s).
#[pyfunction]
fn weighting_sections(name: &str) -> PyResult<Vec<([f64; 3], [f64; 3])>> {
    Ok(Weighting::parse(name).map_err(to_pyerr)?.sections())
}

/// Exact RMS (m/s²) of the (weighted) acceleration of the body point (x, y) (m from the CG;
/// None: the CG) on `road`.
#[pyfunction]
#[pyo3(signature = (model, road, *, weighting=None, point=None, panels=DEFAULT_PANELS))]
fn ride_spectral_rms(
    py: Python<'_>,
    model: &PyModel,
    road: &PyRoad,
    weighting: Option<&str>,
    point: Option<(f64, f64)>,
    #[pyo3(from_py_with = panels_arg)] panels: usize,
) -> PyResult<f64> {
    let w = weighting_of(weighting)?;
    let sys = RideSystem::new(&model.inner, point).map_err(to_pyerr)?;
    if panels <= DEFAULT_PANELS {
        // Half a millisecond of work: a call thread (what lets a long call answer Ctrl-C) costs
        // a tenth of that to start, and more when it waits for a core of a busy machine.
        return py
            .detach(|| spectral_rms(&sys, &road.inner, w, panels))
            .map_err(to_pyerr);
    }
    interruptible(py, || spectral_rms(&sys, &road.inner, w, panels))
}

/// One-sided PSD (m²/s⁴/Hz) of the (weighted) body-point acceleration at frequencies f (Hz).
#[pyfunction]
#[pyo3(signature = (model, road, f, *, weighting=None, point=None))]
fn ride_output_psd<'py>(
    py: Python<'py>,
    model: &PyModel,
    road: &PyRoad,
    f: PyReadonlyArray1<'py, f64>,
    weighting: Option<&str>,
    point: Option<(f64, f64)>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let w = weighting_of(weighting)?;
    let sys = RideSystem::new(&model.inner, point).map_err(to_pyerr)?;
    // The frequencies copied, and the PSD.
    crate::limits::reserve("frequencies", f.len()? as f64, 16).map_err(to_pyerr)?;
    let f = owned_f64(&f);
    let psd = interruptible(py, || output_psd(&sys, &road.inner, w, &f))?;
    Ok(PyArray1::from_vec(py, psd))
}

/// Per-seed RMS (m/s²) by Monte Carlo: exact FOH discretization at `options.dt`, seeds in
/// parallel in a pool of `threads` threads (None: `RAYON_NUM_THREADS` or all cores); the
/// results do not depend on the thread count.
#[pyfunction]
#[pyo3(signature = (model, road, seeds, options=None, *, weighting=None, point=None, threads=None))]
#[expect(
    clippy::too_many_arguments,
    reason = "a Python signature: the optional ones are keyword-only"
)]
fn ride_monte_carlo<'py>(
    py: Python<'py>,
    model: &PyModel,
    road: &PyRoad,
    #[pyo3(from_py_with = seeds_arg)] seeds: Vec<u64>,
    options: Option<&PyMonteCarloOptions>,
    weighting: Option<&str>,
    point: Option<(f64, f64)>,
    #[pyo3(from_py_with = threads_arg)] threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let w = weighting_of(weighting)?;
    let sys = RideSystem::new(&model.inner, point).map_err(to_pyerr)?;
    let opts = options.map_or_else(MonteCarlo::default, |o| o.inner);
    let rms = interruptible(py, || {
        monte_carlo_rms(&sys, &road.inner, w, &opts, &seeds, threads)
    })?;
    Ok(PyArray1::from_vec(py, rms))
}

/// The slowest decay time (s) of the vehicle's modes (the warm-up must outlast it).
#[pyfunction]
fn ride_slowest_decay_time(model: &PyModel) -> PyResult<f64> {
    let sys = RideSystem::new(&model.inner, None).map_err(to_pyerr)?;
    Ok(slowest_decay_time(&sys))
}

/// The constants of `road` and `ride` the Python layer reads (it restates none of them).
fn add_constants(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let classes = PyDict::new(py);
    for c in CLASSES {
        classes.set_item(c.to_string(), class_gd0(c).map_err(to_pyerr)?)?;
    }
    m.add("ROAD_CLASSES", classes)?;
    m.add("ROAD_N0", N0)?;
    m.add("ROAD_BAND", BAND)?;
    m.add("ROAD_WAVINESS", ISO_WAVINESS)?;
    m.add("ROAD_DEFAULT_COMPONENTS", DEFAULT_COMPONENTS)?;
    m.add("ROAD_COMPONENT_LIMIT", COMPONENT_LIMIT)?;
    m.add("RIDE_DEFAULT_DT", DEFAULT_DT)?;
    m.add("RIDE_DEFAULT_DURATION", DEFAULT_DURATION)?;
    m.add("RIDE_DEFAULT_WARMUP", DEFAULT_WARMUP)?;
    m.add("RIDE_SPECTRAL_PANELS", DEFAULT_PANELS)?;
    m.add("RIDE_MAX_SAMPLES", MAX_SAMPLES)?;
    m.add("RIDE_WEIGHTINGS", Weighting::NAMES)?;
    Ok(())
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRoadSpectrum>()?;
    m.add_class::<PyRoad>()?;
    m.add_class::<PyMonteCarloOptions>()?;
    m.add_class::<PyTracks>()?;
    m.add_function(wrap_pyfunction!(road_tracks, m)?)?;
    m.add_function(wrap_pyfunction!(weighting_response, m)?)?;
    m.add_function(wrap_pyfunction!(weighting_sections, m)?)?;
    m.add_function(wrap_pyfunction!(ride_spectral_rms, m)?)?;
    m.add_function(wrap_pyfunction!(ride_output_psd, m)?)?;
    m.add_function(wrap_pyfunction!(ride_monte_carlo, m)?)?;
    m.add_function(wrap_pyfunction!(ride_slowest_decay_time, m)?)?;
    add_constants(m)
}
