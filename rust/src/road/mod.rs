//! Random road profiles (ISO 8608) by a sum of cosines, with seeded, reproducible streams, and
//! the road as a vehicle meets it ([`Road`]: spectrum, band, speed, left/right coherence).
//!
//! A track is z(x) = Re Σ_k c_k e^{j 2π n_k x} (m, x in m, n_k in cycles/m). The band
//! [n_lo, n_hi] is cut into N equal bins of width Δn; component k has its frequency drawn
//! uniformly inside bin k (stratified jitter), amplitude |c_k| = √(2 G_d(n_k) Δn) and a uniform
//! random phase. Why the jitter: with n_k uniform in its bin, E[F(n_k) G_d(n_k) Δn] = ∫_bin F G_d
//! dn for any F, so every second-order statistic of a response (mean square of a filtered
//! track) is an unbiased estimate of the exact spectral integral, and the profile never repeats.
//!
//! Prefix-stable: N (default [`DEFAULT_COMPONENTS`]) and so the bins and the random draws
//! depend on the band and the seed only, never on how long a profile is sampled, so a road of
//! 5 km begins with the road of 1 km of the same seed, sample for sample. Δn = (n_hi − n_lo) / N
//! is the spectral resolution (5.8 km on the default band); it is not a period, thanks to the
//! jitter, so any length is allowed.
//!
//! A sum of cosines can be evaluated at any x, so the rear wheel's input is the front track at
//! x − (a + b) exactly (a phase factor per component), not a shifted sample sequence.
//!
//! For long Monte-Carlo runs, `grid_tracks` puts the cosines on the grid n_m = m / period
//! instead (cell-integrated amplitudes, no jitter, period ≥ the run so nothing repeats), and
//! `sample_fft_pair` samples two such tracks at any offsets with one inverse FFT — exact at the
//! samples, ~10× cheaper than the recurrence of `Sampler`. Those roads are the run's own: their
//! grid, so their values, follow the run's length (they are not prefix-stable).
//!
//! Random numbers: xoshiro256++ (Blackman & Vigna 2019) seeded by SplitMix64 from the user's
//! seed, hand-written (30 lines) so that a seed gives the same road on every platform and every
//! future version of the dependencies. Independent streams (left track, right track) are the
//! generator's `jump()` sub-sequences, 2^128 draws apart.
//!
//! Files: `spectrum` (ISO 8608 classes, G_d(n), coherence table), `rng` (the generator),
//! `synthesis` (the cosines of a track), `sampling` (recurrence and FFT evaluation).

mod rng;
mod sampling;
mod spectrum;
mod synthesis;

pub use rng::Rng;
pub use sampling::{sample_fft_pair, InverseFft, Sampler};
pub use spectrum::{
    class_gd0, CoherenceTable, SpatialPsd, BAND, CLASSES, CLASS_A_GD0, CLASS_RATIO, ISO_WAVINESS,
    N0,
};
pub use synthesis::{
    check_band, grid_tracks, tracks, Synthesis, Track, COMPONENT_LIMIT, DEFAULT_COMPONENTS,
};

use crate::error::{KdsError, Result};

/// The road the four wheels meet: its spectrum, spatial band, the speed it is driven at and
/// the left/right coherence γ(n) (None: independent tracks).
#[derive(Clone, Debug, PartialEq)]
pub struct Road {
    pub psd: SpatialPsd,
    /// Spatial band [n_lo, n_hi] (cycles/m).
    pub band: (f64, f64),
    /// Speed (m/s).
    pub speed: f64,
    /// γ(n) between the left and right tracks; None = independent.
    pub coherence: Option<CoherenceTable>,
}

impl Road {
    /// A checked road (speed finite and > 0, 0 < n_lo < n_hi).
    pub fn new(
        psd: SpatialPsd,
        band: (f64, f64),
        speed: f64,
        coherence: Option<CoherenceTable>,
    ) -> Result<Self> {
        let road = Road {
            psd,
            band,
            speed,
            coherence,
        };
        road.check()?;
        Ok(road)
    }

    /// Refuse a speed or band no method can use (the fields are public, so every method asks).
    pub fn check(&self) -> Result<()> {
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return Err(KdsError::invalid_input(
                "speed",
                format!("must be finite and > 0 m/s, got {}", self.speed),
            ));
        }
        check_band(self.band)
    }

    /// γ at spatial frequency n (cycles/m); 0 for independent tracks.
    #[inline]
    pub fn gamma(&self, n: f64) -> f64 {
        self.coherence.as_ref().map_or(0.0, |t| t.at(n))
    }
}
