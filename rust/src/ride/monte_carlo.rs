//! The Monte-Carlo ride RMS: per seed, grid tracks sampled by inverse FFT drive the exact
//! discrete step (`stepper`) from equilibrium; a warm-up is discarded; seeds run in parallel in
//! a pool of their own.

use super::stepper::RideStepper;
use super::system::RideSystem;
use super::weighting::Weighting;
use crate::error::{KdsError, Result};
use crate::parallel::in_pool;
use crate::road::{grid_tracks, sample_fft_pair, InverseFft, Road};
use num_complex::Complex64;
use rayon::prelude::*;

/// Default time step (s): samples the band's top (2.83 cycles/m = 70 Hz at 90 km/h) 7 times a
/// period; halving it changes the Wk RMS of the VKDS at 90 km/h by +0.08 % (400 seeds).
pub const DEFAULT_DT: f64 = 0.002;
/// Default recorded time per seed (s).
pub const DEFAULT_DURATION: f64 = 10.0;
/// Default discarded warm-up (s): > 4.5 times the slowest body/wheel decay time (0.43 s).
pub const DEFAULT_WARMUP: f64 = 2.0;
/// Most samples per Monte-Carlo seed (2^24: 9.3 h at 2 ms): each seed's road is in memory.
pub const MAX_SAMPLES: usize = 1 << 24;

/// Options of the Monte-Carlo method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MonteCarlo {
    /// Time step (s) of the exact discretization (and of the road samples).
    pub dt: f64,
    /// Length (s) of the record each RMS is taken over.
    pub duration: f64,
    /// Discarded start (s), so the transient from the equilibrium start has died out.
    pub warmup: f64,
}

impl Default for MonteCarlo {
    fn default() -> Self {
        MonteCarlo {
            dt: DEFAULT_DT,
            duration: DEFAULT_DURATION,
            warmup: DEFAULT_WARMUP,
        }
    }
}

impl MonteCarlo {
    /// A checked set of options (see [`MonteCarlo::check`]).
    pub fn new(dt: f64, duration: f64, warmup: f64) -> Result<Self> {
        let opts = MonteCarlo {
            dt,
            duration,
            warmup,
        };
        opts.check()?;
        Ok(opts)
    }

    /// dt and duration finite and > 0, warm-up finite and ≥ 0, at least 10 recorded steps, and
    /// at most [`MAX_SAMPLES`] samples per seed.
    pub fn check(&self) -> Result<()> {
        for (name, v) in [("dt", self.dt), ("duration", self.duration)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(KdsError::invalid_input(
                    name,
                    format!("must be finite and > 0 s, got {v:?}"),
                ));
            }
        }
        if !(self.warmup.is_finite() && self.warmup >= 0.0) {
            return Err(KdsError::invalid_input(
                "warmup",
                format!("must be finite and >= 0 s, got {:?}", self.warmup),
            ));
        }
        if self.duration < 10.0 * self.dt {
            return Err(KdsError::invalid_input(
                "duration",
                format!(
                    "must span at least 10 steps of dt = {:?} s, got {:?} s",
                    self.dt, self.duration
                ),
            ));
        }
        let samples = (self.warmup + self.duration) / self.dt;
        if samples > MAX_SAMPLES as f64 {
            return Err(KdsError::invalid_input(
                "duration",
                format!(
                    "warm-up + duration = {:?} s at dt = {:?} s is {samples:.3e} samples per seed, \
                     over the limit {MAX_SAMPLES} (each seed's road is held in memory)",
                    self.warmup + self.duration,
                    self.dt
                ),
            ));
        }
        Ok(())
    }

    /// The discarded and the recorded steps (warm-up / dt, duration / dt, rounded).
    pub fn steps(&self) -> (usize, usize) {
        (
            (self.warmup / self.dt).round() as usize,
            (self.duration / self.dt).round() as usize,
        )
    }

    /// The inverse FFT of the seeds' roads: the power of two ≥ the samples a run reads (its
    /// steps + 1).
    pub fn fft_plan(&self) -> InverseFft {
        InverseFft::new(self.fft_plan_length())
    }

    fn fft_plan_length(&self) -> usize {
        let (n_warm, n_rec) = self.steps();
        (n_warm + n_rec + 1).max(2).next_power_of_two()
    }

    /// Refuse a step that samples the road too coarsely for the band at this speed.
    fn check_resolves(&self, road: &Road) -> Result<()> {
        let dx = road.speed * self.dt;
        if dx * road.band.1 >= 0.5 {
            return Err(KdsError::invalid_input(
                "dt",
                format!(
                    "{} s samples the road every {dx:.4} m at {} m/s, too coarse for the band's \
                     upper limit {} cycles/m (needs v dt < 1/(2 n_hi))",
                    self.dt, road.speed, road.band.1
                ),
            ));
        }
        Ok(())
    }
}

/// The four wheel inputs of one seed at samples t_k = k dt, k < M = `fft.len()` (a power of
/// two): grid tracks of period M v dt (so nothing repeats within the run), sampled by two
/// inverse FFTs; the rear inputs are the front tracks at x − (a + b), exact (a phase per
/// component). Returns [z_A, z_B, z_C, z_D], each of length M.
pub fn wheel_inputs_fft(
    sys: &RideSystem,
    road: &Road,
    dt: f64,
    fft: &InverseFft,
    seed: u64,
) -> Result<[Vec<f64>; 4]> {
    let m = fft.len();
    let period = m as f64 * road.speed * dt;
    let [l, r] = grid_tracks(&road.psd, road.band, period, seed, road.coherence.as_ref());
    let mut buf = vec![Complex64::new(0.0, 0.0); m];
    let mut z: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; m]);
    let [za, zb, zc, zd] = &mut z;
    let wb = sys.wheelbase;
    sample_fft_pair((&l, 0.0), (&l, wb), period, fft, &mut buf, za, zc)?;
    sample_fft_pair((&r, 0.0), (&r, wb), period, fft, &mut buf, zb, zd)?;
    Ok(z)
}

/// Mean square of the output over `duration` after `warmup`, for one seed; `fft` is
/// [`MonteCarlo::fft_plan`] (shared by the seeds).
pub fn monte_carlo_mean_square(
    stepper: &RideStepper,
    sys: &RideSystem,
    road: &Road,
    opts: &MonteCarlo,
    fft: &InverseFft,
    seed: u64,
) -> Result<f64> {
    let (n_warm, n_rec) = opts.steps();
    let z = wheel_inputs_fft(sys, road, opts.dt, fft, seed)?;
    let ms = stepper.mean_square(&z, n_warm, n_rec)?;
    if !ms.is_finite() {
        return Err(KdsError::Integration {
            t: (n_warm + n_rec) as f64 * opts.dt,
            dt: opts.dt,
            reason: "the response became NaN or Inf".into(),
        });
    }
    Ok(ms)
}

/// Bytes one seed holds while it runs: four wheel inputs and the FFT buffer of M samples
/// (M the power of two ≥ the samples), and its two grid tracks (a frequency and a complex
/// amplitude per component, one component per 1/period of band).
pub fn seed_bytes(road: &Road, opts: &MonteCarlo) -> f64 {
    let samples = ((opts.warmup + opts.duration) / opts.dt).round() + 1.0;
    let m = 2f64.powi(samples.max(2.0).log2().ceil() as i32);
    let period = m * road.speed * opts.dt;
    let components = period * (road.band.1 - road.band.0) + 1.0;
    m * (4.0 * 8.0 + 16.0) + 2.0 * components * (8.0 + 16.0)
}

/// Refuse a Monte Carlo whose seeds running at once (one per thread) exceed the memory limit.
fn reserve_seeds(
    road: &Road,
    opts: &MonteCarlo,
    seeds: usize,
    threads: Option<usize>,
) -> Result<()> {
    let at_once = crate::parallel::thread_count(threads)?.min(seeds.max(1));
    // Each seed in flight, the FFT's twiddles (one complex a sample, shared) and the results.
    let twiddles = 16.0 * opts.fft_plan_length() as f64;
    let bytes = at_once as f64 * seed_bytes(road, opts) + twiddles + 8.0 * seeds as f64;
    crate::limits::reserve("Monte-Carlo seeds running at once", bytes, 1)?;
    Ok(())
}

/// RMS (m/s²) of each seed, seeds in parallel in a pool of `threads` threads (None: the
/// `RAYON_NUM_THREADS` or all cores). Each seed's result depends on its seed only, so the
/// results are identical for any thread count.
pub fn monte_carlo_rms(
    sys: &RideSystem,
    road: &Road,
    weighting: Weighting,
    opts: &MonteCarlo,
    seeds: &[u64],
    threads: Option<usize>,
) -> Result<Vec<f64>> {
    road.check()?;
    opts.check()?;
    opts.check_resolves(road)?;
    reserve_seeds(road, opts, seeds.len(), threads)?;
    let stepper = RideStepper::new(sys, weighting, opts.dt)?;
    let fft = opts.fft_plan();
    in_pool(threads, || {
        seeds
            .par_iter()
            .map(|&s| monte_carlo_mean_square(&stepper, sys, road, opts, &fft, s).map(f64::sqrt))
            .collect()
    })?
}

#[cfg(test)]
mod tests {
    use super::super::spectral::{spectral_rms, DEFAULT_PANELS};
    use super::*;
    use crate::road::{SpatialPsd, BAND};
    use crate::{Model, Params, Suspension};

    #[test]
    fn monte_carlo_agrees_with_the_spectral_value() {
        let model = Model::new(Suspension::Conventional, Params::paper()).unwrap();
        let sys = RideSystem::new(&model, None).unwrap();
        let road = Road::new(SpatialPsd::iso('C').unwrap(), BAND, 20.0, None).unwrap();
        let exact = spectral_rms(&sys, &road, Weighting::None, DEFAULT_PANELS).unwrap();
        let opts = MonteCarlo::new(0.002, 20.0, 3.0).unwrap();
        let seeds: Vec<u64> = (0..24).collect();
        let ms: Vec<f64> = monte_carlo_rms(&sys, &road, Weighting::None, &opts, &seeds, Some(2))
            .unwrap()
            .iter()
            .map(|r| r * r)
            .collect();
        let mean = ms.iter().sum::<f64>() / ms.len() as f64;
        let var = ms.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (ms.len() - 1) as f64;
        let se = (var / ms.len() as f64).sqrt();
        assert!(
            (mean - exact * exact).abs() < 4.0 * se + 0.01 * exact * exact,
            "MC {mean} ± {se} vs {}",
            exact * exact
        );
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let model = Model::new(Suspension::Kds, Params::paper()).unwrap();
        let sys = RideSystem::new(&model, None).unwrap();
        let road = Road::new(SpatialPsd::iso('B').unwrap(), BAND, 15.0, None).unwrap();
        let opts = MonteCarlo::new(0.002, 1.0, 0.5).unwrap();
        let seeds = [5, 6, 7];
        let one = monte_carlo_rms(&sys, &road, Weighting::Wk, &opts, &seeds, Some(1)).unwrap();
        let two = monte_carlo_rms(&sys, &road, Weighting::Wk, &opts, &seeds, Some(2)).unwrap();
        assert_eq!(one, two);
    }

    #[test]
    fn bad_options_are_refused() {
        assert!(MonteCarlo::new(0.0, 1.0, 0.0).is_err());
        assert!(MonteCarlo::new(0.002, 0.01, 0.0).is_err());
        assert!(MonteCarlo::new(0.002, 1e6, 0.0).is_err());
        assert!(MonteCarlo::new(0.002, 1.0, -1.0).is_err());
        assert!(MonteCarlo::default().check().is_ok());
    }
}
