//! The RK4 stability limit of a linear system: the largest step with |R(dt λ)| ≤ 1 for every
//! eigenvalue λ, found on the exact boundary of RK4's stability region along each λ's ray.

use crate::error::{KdsError, Result};
use crate::linear::balance;
use crate::model::Model;
use nalgebra::DMatrix;
use std::sync::Mutex;

/// Distinct linearizations whose limit is remembered.
const MEMO: usize = 16;

/// Shared by all threads: a run's work goes to a per-call thread pool, so a thread-local memo
/// would start empty every call.
static LIMITS: Mutex<Vec<(Vec<f64>, StabilityLimit)>> = Mutex::new(Vec::new());

/// [`rk4_stability_limit`] of `model`'s linearization, remembered for the last few distinct
/// matrices, keyed by their entries (so a changed model is never served a stale limit): it
/// costs an eigen-decomposition (~0.4 ms), and a run asks for it twice — its default step and
/// the check of the step — as a study does for every manoeuvre of a design.
pub fn model_stability_limit(model: &Model) -> Result<StabilityLimit> {
    let a = model.linearize().0;
    let remembered = |memo: &[(Vec<f64>, StabilityLimit)]| {
        memo.iter()
            .find(|(key, _)| key[..] == a.as_slice()[..])
            .map(|(_, limit)| *limit)
    };
    // A poisoned lock only means another thread panicked while holding it: the entries are
    // whole (pushed after their computation), so they are still right.
    if let Some(limit) = remembered(&LIMITS.lock().unwrap_or_else(|e| e.into_inner())) {
        return Ok(limit);
    }
    let limit = rk4_stability_limit(&a)?;
    let mut memo = LIMITS.lock().unwrap_or_else(|e| e.into_inner());
    if remembered(&memo).is_none() {
        if memo.len() == MEMO {
            memo.remove(0);
        }
        memo.push((a.as_slice().to_vec(), limit));
    }
    Ok(limit)
}

/// The largest stable RK4 step of a linear system and the mode that sets it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityLimit {
    /// Largest dt (s) with |R(dt λ)| ≤ 1 for every eigenvalue λ.
    pub dt_max: f64,
    /// |λ| / 2π of the limiting eigenvalue (Hz).
    pub fastest_hz: f64,
    /// The limiting eigenvalue (re, im), 1/s.
    pub eigenvalue: (f64, f64),
}

/// |R(z)| of RK4, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24.
fn rk4_amplification(re: f64, im: f64) -> f64 {
    // Horner in complex arithmetic.
    let c = [1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0];
    let (mut pr, mut pi) = (c[0], 0.0);
    for &ck in &c[1..] {
        let (nr, ni) = (pr * re - pi * im + ck, pr * im + pi * re);
        pr = nr;
        pi = ni;
    }
    (pr * pr + pi * pi).sqrt()
}

/// The radius where the ray from 0 with direction (cos, sin) leaves RK4's stability region.
fn rk4_ray_radius(cos: f64, sin: f64) -> f64 {
    // The region lies inside |z| < 3; scan for the first exit, then bisect.
    const SCAN: usize = 600;
    let r_max = 3.0;
    let outside = |r: f64| rk4_amplification(r * cos, r * sin) > 1.0;
    let mut lo = 0.0;
    let mut hi = r_max;
    for k in 1..=SCAN {
        let r = r_max * k as f64 / SCAN as f64;
        if outside(r) {
            hi = r;
            break;
        }
        lo = r;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if outside(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// The RK4 step limit of ẋ = A x from the eigenvalues of A (balanced first: the VKDS matrix
/// mixes Pa, m and m³/s), on the exact boundary |R(hλ)| = 1 along each eigenvalue's ray.
pub fn rk4_stability_limit(a: &DMatrix<f64>) -> Result<StabilityLimit> {
    let n = a.nrows();
    let d = balance(a);
    let m = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
    let eig = m.eigenvalues().map_err(|e| KdsError::Convergence {
        region: "RK4 stability limit".into(),
        reason: format!("eigenvalues of the linear model failed: {e:?}"),
    })?;
    let mut best = StabilityLimit {
        dt_max: f64::INFINITY,
        fastest_hz: 0.0,
        eigenvalue: (0.0, 0.0),
    };
    let scale = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
    for l in &eig {
        let modulus = l.norm();
        if modulus <= 1e-12 * scale.max(1.0) {
            continue;
        }
        let mut re = l.re;
        // An undamped mode (re = 0 up to rounding) sits on the imaginary axis.
        if re.abs() <= 1e-10 * modulus {
            re = 0.0;
        }
        if re > 0.0 {
            // A growing mode grows under any step; it does not bound dt.
            continue;
        }
        let h = rk4_ray_radius(re / modulus, l.im.abs() / modulus) / modulus;
        if h < best.dt_max {
            best = StabilityLimit {
                dt_max: h,
                fastest_hz: modulus / (2.0 * std::f64::consts::PI),
                eigenvalue: (l.re, l.im),
            };
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Params, Suspension};
    use crate::Model;

    #[test]
    fn stability_limit_of_the_paper_vkds() {
        let m = Model::new(Suspension::Kds, Params::paper()).unwrap();
        let (a, _) = m.linearize();
        let lim = rk4_stability_limit(&a).unwrap();
        assert!((lim.dt_max - 2.6e-4).abs() < 0.15e-4, "{lim:?}");
        assert!((lim.fastest_hz - 1700.0).abs() < 30.0, "{lim:?}");
        // On the exact boundary, not the 2.83 approximation.
        let (re, im) = lim.eigenvalue;
        let g = rk4_amplification(lim.dt_max * re, lim.dt_max * im);
        assert!((g - 1.0).abs() < 1e-9, "|R| = {g}");
    }

    #[test]
    fn a_remembered_limit_follows_the_model() {
        let mut m = Model::new(Suspension::Kds, Params::paper()).unwrap();
        let direct = rk4_stability_limit(&m.linearize().0).unwrap();
        assert_eq!(model_stability_limit(&m).unwrap(), direct);
        assert_eq!(model_stability_limit(&m).unwrap(), direct);
        // A stiffer hydraulic system after the first ask: the limit moves with it.
        m.hydraulics.bulk_modulus *= 4.0;
        let stiffer = model_stability_limit(&m).unwrap();
        assert_eq!(stiffer, rk4_stability_limit(&m.linearize().0).unwrap());
        assert!(
            stiffer.dt_max < 0.9 * direct.dt_max,
            "{stiffer:?} vs {direct:?}"
        );
    }

    #[test]
    fn ray_radius_matches_known_boundary_points() {
        // Imaginary axis: |R(iy)| = 1 at y = 2√2; real axis: z ≈ −2.785293563.
        assert!((rk4_ray_radius(0.0, 1.0) - 8f64.sqrt()).abs() < 1e-9);
        assert!((rk4_ray_radius(-1.0, 0.0) - 2.785293563405282).abs() < 1e-9);
    }
}
