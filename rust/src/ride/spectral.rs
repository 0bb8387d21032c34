//! The spectral (exact) ride RMS: S_y = |W|² G_t (|h_L|² + |h_R|² + 2 γ Re(h_L h_R*)) over the
//! band, by Gauss–Legendre on log-spaced panels.

use super::system::{FrequencyResponse, RideSystem, BATCH};
use super::weighting::{gain_squared_many, gain_squared_of, Section, Weighting};
use crate::error::{KdsError, Result};
use crate::road::Road;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Gauss–Legendre nodes and weights on [−1, 1] (8 points).
const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

/// Default number of log-spaced panels for the spectral integral (8 nodes each). Doubling it
/// changes the preset's results by < 1e-9 relative (see the tests).
pub const DEFAULT_PANELS: usize = 256;

/// One-sided PSD of the output (m²/s⁴/Hz) at temporal frequencies `f` (Hz).
pub fn output_psd(
    sys: &RideSystem,
    road: &Road,
    weighting: Weighting,
    f: &[f64],
) -> Result<Vec<f64>> {
    road.check()?;
    let mut integrand = Integrand::new(sys, road, weighting, FrequencyResponse::new(sys));
    f.iter()
        .enumerate()
        .map(|(k, &fi)| {
            if k % 256 == 0 {
                crate::interrupt::check()?;
            }
            integrand.psd(fi)
        })
        .collect()
}

/// Refuse a frequency that is not finite and > 0 Hz.
fn check_frequency(f: f64) -> Result<()> {
    if f.is_finite() && f > 0.0 {
        Ok(())
    } else {
        Err(KdsError::invalid_input(
            "frequency",
            format!("must be finite and > 0 Hz, got {f}"),
        ))
    }
}

/// S_y(f), with everything that does not depend on f built once.
struct Integrand<'a> {
    response: FrequencyResponse,
    sections: Vec<Section>,
    road: &'a Road,
    /// The rear wheels' delay τ = (a + b)/v (s).
    delay: f64,
    work: Vec<Complex64>,
}

impl<'a> Integrand<'a> {
    fn new(
        sys: &RideSystem,
        road: &'a Road,
        weighting: Weighting,
        response: FrequencyResponse,
    ) -> Self {
        Integrand {
            response,
            sections: weighting.sections(),
            road,
            delay: sys.wheelbase / road.speed,
            work: Vec::new(),
        }
    }

    fn psd(&mut self, f: f64) -> Result<f64> {
        check_frequency(f)?;
        let h = self.response.at(f, &mut self.work)?;
        let w2 = gain_squared_of(&self.sections, f);
        let psd = self.combine(f, &h, w2, self.temporal_road_psd(f));
        self.finite(f, psd)
    }

    /// The one-sided temporal PSD of each track G_t(f) = G_d(f / v) / v (m²/Hz).
    #[inline(always)]
    fn temporal_road_psd(&self, f: f64) -> f64 {
        self.road.psd.at(f / self.road.speed) / self.road.speed
    }

    /// S_y at the [`BATCH`] frequencies `f` of a panel, where the road's PSD is `gt`: the
    /// arithmetic in lanes over the frequencies, as [`Integrand::combine`] does it for one.
    #[inline(always)]
    fn psd_batch(&mut self, f: &[f64; BATCH], gt: &[f64; BATCH]) -> Result<[f64; BATCH]> {
        for &fk in f {
            check_frequency(fk)?;
        }
        let h = self.response.at_batch(f, &mut self.work)?;
        let w2 = gain_squared_many(&self.sections, f);
        let (mut delay_re, mut delay_im) = ([0.0; BATCH], [0.0; BATCH]);
        let mut gamma = [0.0; BATCH];
        for k in 0..BATCH {
            let delay = Complex64::from_polar(1.0, -2.0 * PI * f[k] * self.delay);
            (delay_re[k], delay_im[k]) = (delay.re, delay.im);
            gamma[k] = self.road.gamma(f[k] / self.road.speed);
        }
        let mut out = [0.0; BATCH];
        for k in 0..BATCH {
            // h_L = H_A + H_C e^{−jωτ}, h_R = H_B + H_D e^{−jωτ}.
            let (dr, di) = (delay_re[k], delay_im[k]);
            let hl_re = h.re[0][k] + (h.re[2][k] * dr - h.im[2][k] * di);
            let hl_im = h.im[0][k] + (h.re[2][k] * di + h.im[2][k] * dr);
            let hr_re = h.re[1][k] + (h.re[3][k] * dr - h.im[3][k] * di);
            let hr_im = h.im[1][k] + (h.re[3][k] * di + h.im[3][k] * dr);
            let cross = hl_re * hr_re - hl_im * -hr_im;
            let tracks = (hl_re * hl_re + hl_im * hl_im) + (hr_re * hr_re + hr_im * hr_im);
            out[k] = w2[k] * gt[k] * (tracks + 2.0 * gamma[k] * cross);
        }
        for (&o, &fk) in out.iter().zip(f) {
            self.finite(fk, o)?;
        }
        Ok(out)
    }

    /// S_y at f from the responses h, the weighting's |W|² and the road's PSD `gt` there.
    #[inline(always)]
    fn combine(&self, f: f64, h: &[Complex64; 4], w2: f64, gt: f64) -> f64 {
        let delay = Complex64::from_polar(1.0, -2.0 * PI * f * self.delay);
        let (hl, hr) = (h[0] + h[2] * delay, h[1] + h[3] * delay);
        let gamma = self.road.gamma(f / self.road.speed);
        w2 * gt * (hl.norm_sqr() + hr.norm_sqr() + 2.0 * gamma * (hl * hr.conj()).re)
    }

    /// `psd` (at f) if finite, else the error that says why it may not be.
    #[inline(always)]
    fn finite(&self, f: f64, psd: f64) -> Result<f64> {
        if psd.is_finite() {
            return Ok(psd);
        }
        // Far outside the road band G_d(n) ~ n^-2 or the weighting overflows a float.
        Err(KdsError::invalid_input(
            "frequency",
            format!(
                "the output PSD at {f:e} Hz (speed {:e} m/s) is not finite ({psd}): \
                 evaluate within the road band, at a plausible speed",
                self.road.speed
            ),
        ))
    }
}

/// RMS of the output over the band, exact for the linear model (m/s²).
pub fn spectral_rms(
    sys: &RideSystem,
    road: &Road,
    weighting: Weighting,
    panels: usize,
) -> Result<f64> {
    road.check()?;
    let integrand = Integrand::new(sys, road, weighting, FrequencyResponse::new(sys));
    integrate(integrand, panels)
}

/// ∫ S_y df over the road's temporal band, Gauss–Legendre on `panels` log-spaced panels, √.
fn integrate(mut integrand: Integrand<'_>, panels: usize) -> Result<f64> {
    let road = integrand.road;
    if panels == 0 {
        return Err(KdsError::invalid_input("panels", "must be > 0"));
    }
    let (f_lo, f_hi) = (road.band.0 * road.speed, road.band.1 * road.speed);
    if !(f_lo > 0.0 && f_hi.is_finite() && f_lo < f_hi) {
        return Err(KdsError::invalid_input(
            "band",
            format!(
                "{:e}..{:e} cycles/m at {:e} m/s is the temporal band {f_lo:e}..{f_hi:e} Hz, \
                 which a float cannot integrate over",
                road.band.0, road.band.1, road.speed
            ),
        ));
    }
    let (u_lo, u_hi) = (f_lo.ln(), f_hi.ln());
    let du = (u_hi - u_lo) / panels as f64;
    let total = panel_sum(&mut integrand, u_lo, du, panels)?;
    // Each term is finite (`Integrand::psd` checks), but their sum may still overflow.
    if !total.is_finite() {
        return Err(KdsError::invalid_input(
            "band",
            format!("the output variance over the band overflows ({total})"),
        ));
    }
    Ok(total.sqrt())
}

/// Σ over the panels of the Gauss–Legendre sums, compiled for AVX2 where the processor has it
/// (the modal sum's lanes fill its registers; the same IEEE operations either way: no fused
/// multiply–add, so the result does not depend on the processor).
fn panel_sum(integrand: &mut Integrand<'_>, u_lo: f64, du: f64, panels: usize) -> Result<f64> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2 (checked just above).
            return unsafe { panel_sum_avx2(integrand, u_lo, du, panels) };
        }
    }
    panel_sum_of(integrand, u_lo, du, panels)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn panel_sum_avx2(
    integrand: &mut Integrand<'_>,
    u_lo: f64,
    du: f64,
    panels: usize,
) -> Result<f64> {
    panel_sum_of(integrand, u_lo, du, panels)
}

#[inline(always)]
fn panel_sum_of(integrand: &mut Integrand<'_>, u_lo: f64, du: f64, panels: usize) -> Result<f64> {
    let mut total = 0.0;
    // G_d is a power law, G_d(n r) = r^(−w) G_d(n): at the nodes f_mid e^{x_k du / 2} of every
    // panel the road's PSD is its value at the middle times the same 8 factors (one power a
    // panel, not one a node).
    let waviness = integrand.road.psd.waviness;
    let mut road_ratio = [0.0; BATCH];
    for (r, &(xk, _)) in road_ratio.iter_mut().zip(&GL8) {
        *r = (-waviness * 0.5 * du * xk).exp();
    }
    // ∫ S(f) df = ∫ S(e^u) e^u du: log panels follow the resonances' constant relative width.
    for p in 0..panels {
        // A panel is 8 frequency responses (~1 µs): check every few dozen.
        if p % 32 == 0 {
            crate::interrupt::check()?;
        }
        let mid = u_lo + (p as f64 + 0.5) * du;
        let mut f = [0.0; BATCH];
        for (fk, &(xk, _)) in f.iter_mut().zip(&GL8) {
            *fk = (mid + 0.5 * du * xk).exp();
        }
        let gt_mid = integrand.temporal_road_psd(mid.exp());
        let mut gt = [0.0; BATCH];
        for (g, r) in gt.iter_mut().zip(road_ratio) {
            *g = gt_mid * r;
        }
        let psd = integrand.psd_batch(&f, &gt)?;
        for ((&(_, wi), fk), sk) in GL8.iter().zip(f).zip(psd) {
            total += wi * 0.5 * du * fk * sk;
        }
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::{SpatialPsd, BAND};
    use crate::{Model, Params, Suspension};

    fn vkds() -> Model {
        Model::new(Suspension::Kds, Params::paper()).unwrap()
    }

    #[test]
    fn spectral_integral_has_converged() {
        let sys = RideSystem::new(&vkds(), None).unwrap();
        let road = Road::new(SpatialPsd::iso('C').unwrap(), BAND, 25.0, None).unwrap();
        let r1 = spectral_rms(&sys, &road, Weighting::Wk, DEFAULT_PANELS).unwrap();
        let r2 = spectral_rms(&sys, &road, Weighting::Wk, 4 * DEFAULT_PANELS).unwrap();
        assert!((r1 / r2 - 1.0).abs() < 1e-9, "{r1} {r2}");
    }

    #[test]
    fn modal_sum_equals_the_hessenberg_solve() {
        let model_kds = vkds();
        let model_vcs = Model::new(Suspension::Conventional, Params::paper()).unwrap();
        for (model, point) in [(&model_kds, None), (&model_vcs, Some((1.1, -0.6)))] {
            let sys = RideSystem::new(model, point).unwrap();
            assert!(FrequencyResponse::new(&sys).is_modal());
            for (class, speed, w) in [('C', 25.0, Weighting::Wk), ('A', 3.0, Weighting::None)] {
                let road = Road::new(SpatialPsd::iso(class).unwrap(), BAND, speed, None).unwrap();
                let modal = spectral_rms(&sys, &road, w, DEFAULT_PANELS).unwrap();
                let by_solve = Integrand::new(&sys, &road, w, FrequencyResponse::by_solve(&sys));
                let solved = integrate(by_solve, DEFAULT_PANELS).unwrap();
                assert!((modal / solved - 1.0).abs() < 1e-12, "{modal} vs {solved}");
            }
        }
    }

    #[test]
    fn non_finite_spectra_are_errors_not_nan() {
        let sys = RideSystem::new(&vkds(), None).unwrap();
        let road = Road::new(SpatialPsd::iso('C').unwrap(), BAND, 25.0, None).unwrap();
        // G_d(n) ~ n^-2 overflows at 1e-300 Hz.
        let err = output_psd(&sys, &road, Weighting::None, &[1e-300]).unwrap_err();
        assert!(err.to_string().contains("not finite"), "{err}");
        // At 1e308 m/s the band's top, 2.83 cycles/m, is beyond the largest float in Hz.
        let fast = Road::new(SpatialPsd::iso('C').unwrap(), BAND, 1e308, None).unwrap();
        let err = spectral_rms(&sys, &fast, Weighting::Wk, 16).unwrap_err();
        assert!(err.to_string().starts_with("band: "), "{err}");
        // At 1e300 m/s the band is finite, but the weighting overflows within it.
        let faster = Road::new(SpatialPsd::iso('C').unwrap(), BAND, 1e300, None).unwrap();
        let err = spectral_rms(&sys, &faster, Weighting::Wk, 16).unwrap_err();
        assert!(err.to_string().contains("not finite"), "{err}");
    }

    #[test]
    fn bad_speed_is_refused() {
        let sys = RideSystem::new(&vkds(), None).unwrap();
        let mut road = Road::new(SpatialPsd::iso('A').unwrap(), BAND, 1.0, None).unwrap();
        road.speed = -1.0;
        assert!(spectral_rms(&sys, &road, Weighting::None, 10).is_err());
        assert!(Road::new(SpatialPsd::iso('A').unwrap(), BAND, -1.0, None).is_err());
    }
}
