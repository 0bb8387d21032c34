//! The cosines of a track: jittered on equal bins of the band (`Track::synthesize`) or on the
//! FFT grid of a period (`Track::synthesize_on_grid`), and the two tracks of one seed.

use super::rng::Rng;
use super::spectrum::{CoherenceTable, SpatialPsd};
use crate::error::{KdsError, Result};
use num_complex::Complex64;
use std::f64::consts::PI;

/// Cosines per track unless the caller asks otherwise. A fixed number, not one that grows with
/// the profile's length, so that lengthening a road leaves its beginning unchanged (the bins,
/// and so every random draw, are those of the band alone). The bins are (n_hi − n_lo) / 16384
/// wide: 1.7e-4 cycles/m, 1 / (5.8 km), on the default band. That is the spectral resolution,
/// not a period: each frequency is jittered within its bin, so no length repeats.
pub const DEFAULT_COMPONENTS: usize = 16384;
/// The most cosines a track may have (a bound on memory, far above the default).
pub const COMPONENT_LIMIT: usize = 1 << 22;

/// Refuse a band unless 0 < n_lo < n_hi, both finite (cycles/m).
pub fn check_band(band: (f64, f64)) -> Result<()> {
    let (lo, hi) = band;
    if lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo {
        Ok(())
    } else {
        Err(KdsError::invalid_input(
            "band",
            format!("must satisfy 0 < n_lo < n_hi (cycles/m), got ({lo}, {hi})"),
        ))
    }
}

/// Options of the synthesis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Synthesis {
    /// Spatial band [n_lo, n_hi] (cycles/m).
    pub band: (f64, f64),
    /// Number of cosines per track.
    pub components: usize,
}

impl Synthesis {
    /// Checked options: a valid band and 1..=[`COMPONENT_LIMIT`] components.
    pub fn new(band: (f64, f64), components: usize) -> Result<Self> {
        check_band(band)?;
        if !(1..=COMPONENT_LIMIT).contains(&components) {
            return Err(KdsError::invalid_input(
                "n_components",
                format!("must be in 1..={COMPONENT_LIMIT}, got {components}"),
            ));
        }
        Ok(Synthesis { band, components })
    }
}

/// One track z(x) = Re Σ c_k e^{j 2π n_k x}.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Track {
    /// Spatial frequencies n_k (cycles/m).
    pub freq: Vec<f64>,
    /// Complex amplitudes c_k (m).
    pub amp: Vec<Complex64>,
}

impl Track {
    /// A track of spectrum `psd` on stream `rng`.
    pub fn synthesize(psd: &SpatialPsd, syn: &Synthesis, rng: &mut Rng) -> Track {
        let (lo, hi) = syn.band;
        let dn = (hi - lo) / syn.components as f64;
        let mut freq = Vec::with_capacity(syn.components);
        let mut amp = Vec::with_capacity(syn.components);
        for k in 0..syn.components {
            let n = lo + (k as f64 + rng.uniform()) * dn;
            let phase = 2.0 * PI * rng.uniform();
            freq.push(n);
            amp.push(Complex64::from_polar((2.0 * psd.at(n) * dn).sqrt(), phase));
        }
        Track { freq, amp }
    }

    /// A track on the same frequencies as `left`, with coherence γ(n_k) to it: per component
    /// c_R = γ c_L + √(1 − γ²) c_indep, c_indep of the same magnitude and an independent phase.
    pub fn coherent_with(left: &Track, gamma: &[f64], rng: &mut Rng) -> Track {
        let amp = left
            .amp
            .iter()
            .zip(gamma)
            .map(|(c, &g)| {
                let indep = Complex64::from_polar(c.norm(), 2.0 * PI * rng.uniform());
                c * g + indep * (1.0 - g * g).max(0.0).sqrt()
            })
            .collect();
        Track {
            freq: left.freq.clone(),
            amp,
        }
    }

    /// z(x), directly (O(N)).
    pub fn eval(&self, x: f64) -> f64 {
        self.freq
            .iter()
            .zip(&self.amp)
            .map(|(n, c)| (c * Complex64::from_polar(1.0, 2.0 * PI * n * x)).re)
            .sum()
    }
}

impl Track {
    /// A track on the frequency grid n_m = m / period (cycles/m) of the band, so that the
    /// profile has period `period` (m) and can be sampled by one inverse FFT (see
    /// `sample_fft`). Amplitude |c_m|² = 2 ∫ G_d dn over the grid cell [n_m ± Δn/2] ∩ band
    /// (so the displacement variance is exact); uniform random phase.
    pub fn synthesize_on_grid(
        psd: &SpatialPsd,
        band: (f64, f64),
        period: f64,
        rng: &mut Rng,
    ) -> Track {
        let dn = 1.0 / period;
        let (lo, hi) = band;
        let m_lo = (lo * period).round().max(1.0) as usize;
        let m_hi = (hi * period).round().max(m_lo as f64) as usize;
        let mut freq = Vec::with_capacity(m_hi - m_lo + 1);
        let mut amp = Vec::with_capacity(m_hi - m_lo + 1);
        for m in m_lo..=m_hi {
            let n = m as f64 * dn;
            let (a, b) = ((n - 0.5 * dn).max(lo), (n + 0.5 * dn).min(hi));
            let phase = 2.0 * PI * rng.uniform();
            if b > a {
                freq.push(n);
                amp.push(Complex64::from_polar(
                    (2.0 * psd.integral(a, b)).sqrt(),
                    phase,
                ));
            }
        }
        Track { freq, amp }
    }
}

/// The right track of a seed: independent (stream 1) or coherent with `left` through γ(n).
fn right_track(
    left: &Track,
    coherence: Option<&CoherenceTable>,
    rng_r: &mut Rng,
    independent: impl FnOnce(&mut Rng) -> Track,
) -> Track {
    match coherence {
        None => independent(rng_r),
        Some(g) => {
            let gamma: Vec<f64> = left.freq.iter().map(|&n| g.at(n).clamp(0.0, 1.0)).collect();
            Track::coherent_with(left, &gamma, rng_r)
        }
    }
}

/// The two tracks of one seed: left on stream 0, right on stream 1 (independent), or right
/// coherent with left through γ(n) (then on the left's frequencies).
pub fn tracks(
    psd: &SpatialPsd,
    syn: &Synthesis,
    seed: u64,
    coherence: Option<&CoherenceTable>,
) -> [Track; 2] {
    let left = Track::synthesize(psd, syn, &mut Rng::stream(seed, 0));
    let right = right_track(&left, coherence, &mut Rng::stream(seed, 1), |r| {
        Track::synthesize(psd, syn, r)
    });
    [left, right]
}

/// The two grid tracks of one seed (left stream 0, right stream 1 or coherent with left).
pub fn grid_tracks(
    psd: &SpatialPsd,
    band: (f64, f64),
    period: f64,
    seed: u64,
    coherence: Option<&CoherenceTable>,
) -> [Track; 2] {
    let left = Track::synthesize_on_grid(psd, band, period, &mut Rng::stream(seed, 0));
    let right = right_track(&left, coherence, &mut Rng::stream(seed, 1), |r| {
        Track::synthesize_on_grid(psd, band, period, r)
    });
    [left, right]
}

#[cfg(test)]
mod tests {
    use super::super::spectrum::{BAND, N0};
    use super::*;

    #[test]
    fn variance_equals_the_band_integral_of_the_psd() {
        // Σ|c|²/2 over the band vs ∫ G_d dn = G0 n0² (1/lo − 1/hi) for w = 2: for every seed of
        // the default synthesis (the jitter only moves each bin's sample point), so every
        // default road has its class's RMS.
        let psd = SpatialPsd::iso('C').unwrap();
        let syn = Synthesis::new(BAND, DEFAULT_COMPONENTS).unwrap();
        let exact = psd.gd0 * N0 * N0 * (1.0 / BAND.0 - 1.0 / BAND.1);
        for seed in 0..20 {
            let t = Track::synthesize(&psd, &syn, &mut Rng::new(seed));
            let var = t.amp.iter().map(|c| c.norm_sqr() / 2.0).sum::<f64>();
            assert!(
                (var / exact - 1.0).abs() < 0.01,
                "seed {seed}: {var} vs {exact}"
            );
        }
    }

    #[test]
    fn full_coherence_gives_identical_tracks() {
        let psd = SpatialPsd::iso('B').unwrap();
        let syn = Synthesis::new(BAND, 200).unwrap();
        let one = CoherenceTable::new(vec![0.0, 1.0], vec![1.0, 1.0]).unwrap();
        let [l, r] = tracks(&psd, &syn, 11, Some(&one));
        for x in [0.0, 1.7, 33.3] {
            assert!((l.eval(x) - r.eval(x)).abs() < 1e-15);
        }
    }
}
