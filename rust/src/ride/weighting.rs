//! ISO 2631-1 frequency weightings Wk and Wd in the analog form of ISO 8041: the sections, the
//! complex response and a state-space realization (appended to the vehicle for Monte Carlo).

use crate::error::{KdsError, Result};
use nalgebra::DMatrix;
use num_complex::Complex64;
use std::f64::consts::PI;

/// ISO 2631-1 frequency weighting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Weighting {
    /// Unweighted.
    None,
    /// Vertical, seated/standing/lying (z-axis).
    Wk,
    /// Horizontal (x, y axes).
    Wd,
}

impl Weighting {
    /// The names of the weightings (besides "none").
    pub const NAMES: [&'static str; 2] = ["Wk", "Wd"];

    /// From a name: "Wk"/"wk", "Wd"/"wd", or ""/"none"/"None" for no weighting.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "" | "none" | "None" => Ok(Weighting::None),
            "Wk" | "wk" => Ok(Weighting::Wk),
            "Wd" | "wd" => Ok(Weighting::Wd),
            _ => Err(KdsError::invalid_input(
                "weighting",
                format!("unknown weighting {name:?}; use \"Wk\", \"Wd\" or \"none\""),
            )),
        }
    }

    /// The analog sections b(s)/a(s), each [b2, b1, b0] / [1, a1, a0] (s in rad/s).
    pub fn sections(self) -> Vec<Section> {
        let w = |f: f64| 2.0 * PI * f;
        let q = std::f64::consts::FRAC_1_SQRT_2;
        let (w1, w2) = (w(0.4), w(100.0));
        // Band limits: 2nd-order Butterworth high-pass at f_1 and low-pass at f_2.
        let high = ([1.0, 0.0, 0.0], [1.0, w1 / q, w1 * w1]);
        let low = ([0.0, 0.0, w2 * w2], [1.0, w2 / q, w2 * w2]);
        // H_t = (1 + s/ω3)/(1 + s/(ω4 Q4) + s²/ω4²), numerator and denominator times ω4².
        let transition = |f3: f64, f4: f64, q4: f64| {
            let (w3, w4) = (w(f3), w(f4));
            ([0.0, w4 * w4 / w3, w4 * w4], [1.0, w4 / q4, w4 * w4])
        };
        match self {
            Weighting::None => vec![],
            Weighting::Wk => {
                let (w5, q5, w6, q6) = (w(2.37), 0.91, w(3.35), 0.91);
                // H_s (f5/f6)²: the (ω6/ω5)² of the normalized form cancels it exactly.
                let step = ([1.0, w5 / q5, w5 * w5], [1.0, w6 / q6, w6 * w6]);
                vec![high, low, transition(12.5, 12.5, 0.63), step]
            }
            Weighting::Wd => vec![high, low, transition(2.0, 2.0, 0.63)],
        }
    }

    /// Complex response W(j 2π f).
    pub fn response(self, f: f64) -> Complex64 {
        response_of(&self.sections(), f)
    }

    /// A state-space realization (A_f, B_f, C_f, D_f) of the sections in series: each section
    /// in controllable canonical form, one after the other.
    pub fn state_space(self) -> (DMatrix<f64>, Vec<f64>, Vec<f64>, f64) {
        let secs = self.sections();
        let n = 2 * secs.len();
        let mut a = DMatrix::zeros(n, n);
        let mut b = vec![0.0; n];
        let mut c = vec![0.0; n];
        let mut d = 1.0;
        // Invariant: the signal entering section i is c·x_f + d·u (u the filter's input).
        for (i, (num, den)) in secs.iter().enumerate() {
            let k = 2 * i;
            let (a1, a0) = (den[1], den[2]);
            let (b2, b1, b0) = (num[0], num[1], num[2]);
            a[(k, k + 1)] = 1.0;
            a[(k + 1, k)] = -a0;
            a[(k + 1, k + 1)] = -a1;
            // Section input e = c·x + d·u feeds x_{k+1}'.
            for j in 0..n {
                a[(k + 1, j)] += c[j];
            }
            b[k + 1] += d;
            // Section output = (b0 − b2 a0) x_k + (b1 − b2 a1) x_{k+1} + b2 e.
            let mut c_new: Vec<f64> = c.iter().map(|v| b2 * v).collect();
            c_new[k] += b0 - b2 * a0;
            c_new[k + 1] += b1 - b2 * a1;
            c = c_new;
            d *= b2;
        }
        (a, b, c, d)
    }
}

/// One analog section b(s)/a(s), as [`Weighting::sections`] gives them.
pub type Section = ([f64; 3], [f64; 3]);

/// The response at j 2π f of `sections` in series (one Vec of sections for many frequencies).
#[inline]
pub fn response_of(sections: &[Section], f: f64) -> Complex64 {
    let s = Complex64::new(0.0, 2.0 * PI * f);
    sections
        .iter()
        .map(|(b, a)| (b[0] * s * s + b[1] * s + b[2]) / (a[0] * s * s + a[1] * s + a[2]))
        .product()
}

/// |W(j 2π f)|² of `sections` in series, in real arithmetic (the spectral integrand's factor).
#[inline]
pub fn gain_squared_of(sections: &[Section], f: f64) -> f64 {
    let w = 2.0 * PI * f;
    let w2 = w * w;
    sections
        .iter()
        .map(|(b, a)| {
            let (nr, ni) = (b[2] - b[0] * w2, b[1] * w);
            let (dr, di) = (a[2] - a[0] * w2, a[1] * w);
            (nr * nr + ni * ni) / (dr * dr + di * di)
        })
        .product()
}

/// [`gain_squared_of`] at `K` frequencies at once: the sections outside, the frequencies in
/// lanes (each frequency sees the same operations in the same order, so the same value).
#[inline(always)]
pub fn gain_squared_many<const K: usize>(sections: &[Section], f: &[f64; K]) -> [f64; K] {
    let mut w = [0.0; K];
    let mut w2 = [0.0; K];
    for k in 0..K {
        w[k] = 2.0 * PI * f[k];
        w2[k] = w[k] * w[k];
    }
    let mut gain = [1.0; K];
    for (b, a) in sections {
        for k in 0..K {
            let (nr, ni) = (b[2] - b[0] * w2[k], b[1] * w[k]);
            let (dr, di) = (a[2] - a[0] * w2[k], a[1] * w[k]);
            gain[k] *= (nr * nr + ni * ni) / (dr * dr + di * di);
        }
    }
    gain
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wk_at_6_31_hz_is_the_iso_value() {
        let g = Weighting::Wk.response(10f64.powf(0.8)).norm();
        assert!((g - 1.054).abs() < 0.005, "{g}");
        for f in [0.63, 1.0, 1.6] {
            let g = Weighting::Wk.response(f).norm();
            assert!((g - 0.5).abs() < 0.06, "{f}: {g}");
        }
    }

    #[test]
    fn real_gain_equals_the_complex_response() {
        for w in [Weighting::None, Weighting::Wk, Weighting::Wd] {
            let sections = w.sections();
            for f in [0.01, 0.4, 6.3, 100.0, 3e3] {
                let want = w.response(f).norm_sqr();
                let got = gain_squared_of(&sections, f);
                assert!(
                    (got / want - 1.0).abs() < 1e-14,
                    "{w:?} {f}: {got} vs {want}"
                );
                assert_eq!(gain_squared_many(&sections, &[f, 1.0])[0], got);
            }
        }
    }

    #[test]
    fn filter_state_space_reproduces_the_sections() {
        for w in [Weighting::Wk, Weighting::Wd] {
            let (a, b, c, d) = w.state_space();
            let n = a.nrows();
            for f in [0.3, 2.0, 9.0, 80.0] {
                let s = Complex64::new(0.0, 2.0 * PI * f);
                let m = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
                    (if i == j { s } else { Complex64::new(0.0, 0.0) }) - a[(i, j)]
                });
                let rhs = nalgebra::DVector::<Complex64>::from_fn(n, |i, _| b[i].into());
                let x = m.lu().solve(&rhs).unwrap();
                let h: Complex64 = (0..n).map(|i| c[i] * x[i]).sum::<Complex64>() + d;
                assert!((h - w.response(f)).norm() < 1e-9 * w.response(f).norm());
            }
        }
    }
}
