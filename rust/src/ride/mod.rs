//! Ride comfort on random roads: RMS body acceleration, exactly (spectral) and by Monte Carlo.
//!
//! Output y = acceleration of the body point (x, y): rows n_q + [0, 1, 2] of A x + B u combined
//! as z̈_s + x θ̈ + y φ̈, optionally weighted by ISO 2631-1 Wk or Wd (ISO 8041 analog form).
//!
//! Spectral (exact for the linear model): with h_L = H_A + H_C e^{−jωτ}, h_R = H_B + H_D e^{−jωτ}
//! (τ = (a + b)/v, the rear wheel's delay) and the one-sided temporal PSD G_t(f) = G_d(f/v)/v of
//! each track, S_y = |W|² G_t (|h_L|² + |h_R|² + 2 γ Re(h_L h_R*)), integrated over the band
//! [v n_lo, v n_hi] by Gauss–Legendre on log-spaced panels. H(jω) = d + Σ_k r_k/(jω − λ_k)
//! comes from one eigen-decomposition of A (residues r_k = (c v_k)(w_k B)), so a frequency costs
//! O(n); when the eigenvectors are ill-conditioned (κ₁(V) > 1e5) or the sum disagrees with a
//! balanced Hessenberg solve (O(n²) a frequency), the solve is used.
//!
//! Monte Carlo: the weighting filter's states are appended to the vehicle's (driven by the
//! continuous output), and the whole system is discretized exactly with a first-order hold
//! (`linear::Discretized`): the only approximation left is the piecewise-linear road between
//! samples. Each seed's tracks lie on the FFT grid of the run (`road::grid_tracks`) and are
//! sampled by inverse FFT (one plan of twiddles per run), the rear wheels exactly delayed. Each
//! seed starts at equilibrium and a warm-up is discarded. The step runs in modal coordinates, one
//! per conjugate pair, with the input folded into the state (4 complex multiply-adds a mode).
//!
//! Files: `weighting` (ISO 2631-1 filters), `system` (the output, its frequency response),
//! `spectral` (the integral), `stepper` (the exact discrete step, dense and modal),
//! `monte_carlo` (wheel inputs, one seed, the parallel driver).

mod monte_carlo;
mod spectral;
mod stepper;
mod system;
mod weighting;

pub use monte_carlo::{
    monte_carlo_mean_square, monte_carlo_rms, wheel_inputs_fft, MonteCarlo, DEFAULT_DT,
    DEFAULT_DURATION, DEFAULT_WARMUP, MAX_SAMPLES,
};
pub use spectral::{output_psd, spectral_rms, DEFAULT_PANELS};
pub use stepper::{ModalStepper, RideStepper, Stepper};
pub use system::{slowest_decay_time, FrequencyResponse, Responses, RideSystem};
pub use weighting::Weighting;
