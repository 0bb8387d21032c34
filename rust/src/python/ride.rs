//! Bindings of `road` and `ride`: road synthesis, wheel inputs, spectral and Monte-Carlo RMS.
//! Validation and conversion only; long work runs with the GIL released.

use super::{slice_of, to_pyerr, PyModel};
use crate::error::KdsError;
use crate::ride::{
    monte_carlo_rms, output_psd, slowest_decay_time, spectral_rms, MonteCarlo, RideSystem,
    RoadInput, Weighting,
};
use crate::road::{grid_tracks, tracks, CoherenceTable, Sampler, SpatialPsd, Synthesis, Track};
use num_complex::Complex64;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;

fn psd_of(gd0: f64, n0: f64, waviness: f64) -> PyResult<SpatialPsd> {
    SpatialPsd::new(gd0, n0, waviness).map_err(to_pyerr)
}

fn coherence_of(
    table: Option<(PyReadonlyArray1<'_, f64>, PyReadonlyArray1<'_, f64>)>,
) -> PyResult<Option<CoherenceTable>> {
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

/// Sum-of-cosines tracks of one seed: (freq (cycles/m), amplitudes (m, complex) of the left and
/// right tracks) — the right track shares the left's frequencies only with a coherence.
#[pyfunction]
#[pyo3(signature = (gd0, n0, waviness, band_lo, band_hi, components, seed, coherence=None, period=None))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn road_tracks<'py>(
    py: Python<'py>,
    gd0: f64,
    n0: f64,
    waviness: f64,
    band_lo: f64,
    band_hi: f64,
    components: usize,
    seed: u64,
    coherence: Option<(PyReadonlyArray1<'py, f64>, PyReadonlyArray1<'py, f64>)>,
    period: Option<f64>,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<Complex64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<Complex64>>,
)> {
    let psd = psd_of(gd0, n0, waviness)?;
    let syn = Synthesis::new((band_lo, band_hi), components).map_err(to_pyerr)?;
    let coh = coherence_of(coherence)?;
    if let Some(p) = period {
        if !(p.is_finite() && p > 0.0 && p * band_hi < 1e8) {
            return Err(to_pyerr(KdsError::invalid_input(
                "period",
                format!("must be finite, > 0 m and below 1e8 / n_hi, got {p}"),
            )));
        }
    }
    let [l, r] = py.detach(|| {
        let f = coh.as_ref().map(|t| move |n: f64| t.at(n));
        let g = f.as_ref().map(|g| g as &dyn Fn(f64) -> f64);
        match period {
            Some(p) => grid_tracks(&psd, syn.band, p, seed, g),
            None => tracks(&psd, &syn, seed, g),
        }
    });
    Ok((
        PyArray1::from_vec(py, l.freq),
        PyArray1::from_vec(py, l.amp),
        PyArray1::from_vec(py, r.freq),
        PyArray1::from_vec(py, r.amp),
    ))
}

fn track_of(
    freq: &PyReadonlyArray1<'_, f64>,
    amp: &PyReadonlyArray1<'_, Complex64>,
) -> PyResult<Track> {
    let freq = slice_of(freq, "track frequencies")?.to_vec();
    let amp = amp
        .as_slice()
        .map_err(|_| {
            to_pyerr(KdsError::invalid_input(
                "track amplitudes",
                "must be a contiguous complex128 array",
            ))
        })?
        .to_vec();
    if freq.len() != amp.len() {
        return Err(to_pyerr(KdsError::invalid_input(
            "track",
            "frequencies and amplitudes differ in length",
        )));
    }
    Ok(Track { freq, amp })
}

/// Evaluate sum-of-cosines tracks at x_j = x0 + j dx − offsets[i] for output i: returns an
/// (n_samples, len(offsets)) array; output i uses track i mod (number of tracks).
#[pyfunction]
#[pyo3(signature = (tracks, offsets, x0, dx, n_samples))]
fn sample_tracks<'py>(
    py: Python<'py>,
    tracks: Vec<(PyReadonlyArray1<'py, f64>, PyReadonlyArray1<'py, Complex64>)>,
    offsets: Vec<f64>,
    x0: f64,
    dx: f64,
    n_samples: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let x0 = finite("x0", x0, "m")?;
    let dx = finite("dx", dx, "m")?;
    if tracks.is_empty() || offsets.is_empty() {
        return Err(to_pyerr(KdsError::invalid_input(
            "tracks",
            "need at least one track and one offset",
        )));
    }
    for &o in &offsets {
        finite("offset", o, "m")?;
    }
    let owned: Vec<Track> = tracks
        .iter()
        .map(|(f, a)| track_of(f, a))
        .collect::<PyResult<_>>()?;
    let m = offsets.len();
    let data = py.detach(|| {
        let mut s = Sampler::new(&owned, &offsets, x0, dx);
        let mut out = vec![0.0; n_samples * m];
        for row in out.chunks_exact_mut(m) {
            s.next(row);
        }
        out
    });
    PyArray1::from_vec(py, data).reshape([n_samples, m])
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
    let f = slice_of(&f, "f")?;
    Ok(PyArray1::from_vec(
        py,
        f.iter().map(|&fi| w.response(fi)).collect(),
    ))
}

/// The analog sections of a weighting: list of ([b2, b1, b0], [1, a1, a0]) in s (rad/s).
#[pyfunction]
fn weighting_sections(name: &str) -> PyResult<Vec<([f64; 3], [f64; 3])>> {
    Ok(Weighting::parse(name).map_err(to_pyerr)?.sections())
}

struct RoadArgs {
    psd: SpatialPsd,
    band: (f64, f64),
    speed: f64,
    coherence: Option<CoherenceTable>,
}

impl RoadArgs {
    fn with<R>(&self, f: impl FnOnce(&RoadInput) -> R) -> R {
        let g = self.coherence.as_ref().map(|t| move |n: f64| t.at(n));
        let road = RoadInput {
            psd: self.psd,
            band: self.band,
            speed: self.speed,
            coherence: g.as_ref().map(|g| g as &(dyn Fn(f64) -> f64 + Sync)),
        };
        f(&road)
    }
}

#[allow(clippy::too_many_arguments)]
fn road_args(
    gd0: f64,
    n0: f64,
    waviness: f64,
    band: (f64, f64),
    speed: f64,
    coherence: Option<(PyReadonlyArray1<'_, f64>, PyReadonlyArray1<'_, f64>)>,
) -> PyResult<RoadArgs> {
    Ok(RoadArgs {
        psd: psd_of(gd0, n0, waviness)?,
        band,
        speed,
        coherence: coherence_of(coherence)?,
    })
}

/// Exact RMS (m/s²) of the (weighted) body-point acceleration on the road at `speed` (m/s).
#[pyfunction]
#[pyo3(signature = (model, gd0, n0, waviness, band, speed, weighting=None, point=None, coherence=None, panels=crate::ride::DEFAULT_PANELS))]
#[allow(clippy::too_many_arguments)]
fn ride_spectral_rms(
    py: Python<'_>,
    model: &PyModel,
    gd0: f64,
    n0: f64,
    waviness: f64,
    band: (f64, f64),
    speed: f64,
    weighting: Option<&str>,
    point: Option<(f64, f64)>,
    coherence: Option<(PyReadonlyArray1<'_, f64>, PyReadonlyArray1<'_, f64>)>,
    panels: usize,
) -> PyResult<f64> {
    let w = weighting_of(weighting)?;
    let args = road_args(gd0, n0, waviness, band, speed, coherence)?;
    let sys = RideSystem::new(&model.inner, point).map_err(to_pyerr)?;
    py.detach(|| args.with(|road| spectral_rms(&sys, road, w, panels)))
        .map_err(to_pyerr)
}

/// One-sided PSD (m²/s⁴/Hz) of the (weighted) body-point acceleration at frequencies f (Hz).
#[pyfunction]
#[pyo3(signature = (model, gd0, n0, waviness, band, speed, f, weighting=None, point=None, coherence=None))]
#[allow(clippy::too_many_arguments)]
fn ride_output_psd<'py>(
    py: Python<'py>,
    model: &PyModel,
    gd0: f64,
    n0: f64,
    waviness: f64,
    band: (f64, f64),
    speed: f64,
    f: PyReadonlyArray1<'py, f64>,
    weighting: Option<&str>,
    point: Option<(f64, f64)>,
    coherence: Option<(PyReadonlyArray1<'py, f64>, PyReadonlyArray1<'py, f64>)>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let w = weighting_of(weighting)?;
    let args = road_args(gd0, n0, waviness, band, speed, coherence)?;
    let sys = RideSystem::new(&model.inner, point).map_err(to_pyerr)?;
    let f = slice_of(&f, "f")?.to_vec();
    let psd = py
        .detach(|| args.with(|road| output_psd(&sys, road, w, &f)))
        .map_err(to_pyerr)?;
    Ok(PyArray1::from_vec(py, psd))
}

/// Per-seed RMS (m/s²) by Monte Carlo: exact FOH discretization at dt, seeds in parallel.
#[pyfunction]
#[pyo3(signature = (model, gd0, n0, waviness, band, speed, seeds, dt, duration, warmup, weighting=None, point=None, coherence=None))]
#[allow(clippy::too_many_arguments)]
fn ride_monte_carlo<'py>(
    py: Python<'py>,
    model: &PyModel,
    gd0: f64,
    n0: f64,
    waviness: f64,
    band: (f64, f64),
    speed: f64,
    seeds: Vec<u64>,
    dt: f64,
    duration: f64,
    warmup: f64,
    weighting: Option<&str>,
    point: Option<(f64, f64)>,
    coherence: Option<(PyReadonlyArray1<'py, f64>, PyReadonlyArray1<'py, f64>)>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let w = weighting_of(weighting)?;
    let args = road_args(gd0, n0, waviness, band, speed, coherence)?;
    let sys = RideSystem::new(&model.inner, point).map_err(to_pyerr)?;
    let opts = MonteCarlo {
        dt,
        duration,
        warmup,
    };
    let rms = py
        .detach(|| args.with(|road| monte_carlo_rms(&sys, road, w, &opts, &seeds)))
        .map_err(to_pyerr)?;
    Ok(PyArray1::from_vec(py, rms))
}

/// The slowest decay time (s) of the vehicle's modes (the warm-up must outlast it).
#[pyfunction]
fn ride_slowest_decay_time(model: &PyModel) -> PyResult<f64> {
    let sys = RideSystem::new(&model.inner, None).map_err(to_pyerr)?;
    Ok(slowest_decay_time(&sys))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(road_tracks, m)?)?;
    m.add_function(wrap_pyfunction!(sample_tracks, m)?)?;
    m.add_function(wrap_pyfunction!(weighting_response, m)?)?;
    m.add_function(wrap_pyfunction!(weighting_sections, m)?)?;
    m.add_function(wrap_pyfunction!(ride_spectral_rms, m)?)?;
    m.add_function(wrap_pyfunction!(ride_output_psd, m)?)?;
    m.add_function(wrap_pyfunction!(ride_monte_carlo, m)?)?;
    m.add_function(wrap_pyfunction!(ride_slowest_decay_time, m)?)?;
    Ok(())
}
