//! Ride comfort on random roads: RMS body acceleration, exactly (spectral) and by Monte Carlo.
//!
//! Output y = acceleration of the body point (x, y): rows n_q + [0, 1, 2] of A x + B u combined
//! as z̈_s + x θ̈ + y φ̈, optionally weighted by ISO 2631-1 Wk or Wd (ISO 8041 analog form).
//!
//! Spectral (exact for the linear model): with h_L = H_A + H_C e^{−jωτ}, h_R = H_B + H_D e^{−jωτ}
//! (τ = (a + b)/v, the rear wheel's delay) and the one-sided temporal PSD G_t(f) = G_d(f/v)/v of
//! each track, S_y = |W|² G_t (|h_L|² + |h_R|² + 2 γ Re(h_L h_R*)), integrated over the band
//! [v n_lo, v n_hi] by Gauss–Legendre on log-spaced panels. H(jω) comes from one balanced
//! Hessenberg reduction of A, so a frequency costs O(n²), not O(n³).
//!
//! Monte Carlo: the weighting filter's states are appended to the vehicle's (driven by the
//! continuous output), and the whole system is discretized exactly with a first-order hold
//! (`linear::Discretized`): the only approximation left is the piecewise-linear road between
//! samples. Each seed's tracks lie on the FFT grid of the run (`road::grid_tracks`) and are
//! sampled by inverse FFT, the rear wheels exactly delayed. Each seed starts at equilibrium
//! and a warm-up is discarded.

use crate::error::{KdsError, Result};
use crate::linear::{balance, Discretized, Hold};
use crate::road::{grid_tracks, sample_fft_pair, SpatialPsd, Synthesis};
use crate::Model;
use nalgebra::DMatrix;
use num_complex::Complex64;
use rayon::prelude::*;
use std::f64::consts::PI;

/// ISO 2631-1 frequency weighting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Weighting {
    None,
    /// Vertical, seated/standing/lying (z-axis).
    Wk,
    /// Horizontal (x, y axes).
    Wd,
}

impl Weighting {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "" | "none" | "None" => Ok(Weighting::None),
            "Wk" | "wk" => Ok(Weighting::Wk),
            "Wd" | "wd" => Ok(Weighting::Wd),
            _ => Err(KdsError::invalid_input(
                "weighting",
                format!("unknown weighting {name:?}; use None, \"Wk\" or \"Wd\""),
            )),
        }
    }

    /// The analog sections b(s)/a(s), each [b2, b1, b0] / [1, a1, a0] (s in rad/s).
    pub fn sections(self) -> Vec<([f64; 3], [f64; 3])> {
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
        let s = Complex64::new(0.0, 2.0 * PI * f);
        self.sections()
            .iter()
            .map(|(b, a)| (b[0] * s * s + b[1] * s + b[2]) / (a[0] * s * s + a[1] * s + a[2]))
            .product()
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

/// The acceleration output of a body point and its road-input matrix.
#[derive(Clone, Debug)]
pub struct RideSystem {
    pub a: DMatrix<f64>,
    /// The four road columns of B (n × 4).
    pub b: DMatrix<f64>,
    /// y = c·x + d·u (m/s² per state, per m of road).
    pub c: Vec<f64>,
    pub d: [f64; 4],
    /// Wheelbase a + b (m): the rear delay is wheelbase / v.
    pub wheelbase: f64,
}

impl RideSystem {
    /// Vertical acceleration of the body point (x, y) (m, from the CG; None = the CG).
    pub fn new(model: &Model, point: Option<(f64, f64)>) -> Result<Self> {
        let (px, py) = point.unwrap_or((0.0, 0.0));
        if !(px.is_finite() && py.is_finite()) {
            return Err(KdsError::invalid_input(
                "point",
                format!("must be finite (x, y) in m, got ({px}, {py})"),
            ));
        }
        let (a, b_full) = model.linearize();
        let nq = model.n_q();
        let n = a.nrows();
        let w = [1.0, px, py];
        let c = (0..n)
            .map(|j| (0..3).map(|r| w[r] * a[(nq + r, j)]).sum())
            .collect();
        let mut d = [0.0; 4];
        for (i, di) in d.iter_mut().enumerate() {
            *di = (0..3).map(|r| w[r] * b_full[(nq + r, i)]).sum();
        }
        let b = b_full.columns(0, 4).into_owned();
        Ok(RideSystem {
            a,
            b,
            c,
            d,
            wheelbase: model.params.a + model.params.b,
        })
    }
}

/// H(jω) of the output to each wheel input, from a balanced Hessenberg form of A.
pub struct FrequencyResponse {
    n: usize,
    /// Upper Hessenberg H = Qᵀ D⁻¹ A D Q, row-major.
    h: Vec<f64>,
    /// Qᵀ D⁻¹ B, row-major n × 4.
    qb: Vec<f64>,
    /// c D Q.
    cq: Vec<f64>,
    d: [f64; 4],
}

impl FrequencyResponse {
    pub fn new(sys: &RideSystem) -> Self {
        let n = sys.a.nrows();
        let scale = balance(&sys.a);
        let mut ab = sys.a.clone();
        for i in 0..n {
            for j in 0..n {
                ab[(i, j)] *= scale[j] / scale[i];
            }
        }
        let (q, h) = ab.hessenberg().unpack();
        let mut db = sys.b.clone();
        for i in 0..n {
            for k in 0..4 {
                db[(i, k)] /= scale[i];
            }
        }
        let qb = q.transpose() * db;
        let cd = DMatrix::from_fn(1, n, |_, j| sys.c[j] * scale[j]);
        let cq = cd * &q;
        FrequencyResponse {
            n,
            h: (0..n * n).map(|k| h[(k / n, k % n)]).collect(),
            qb: (0..n * 4).map(|k| qb[(k / 4, k % 4)]).collect(),
            cq: cq.iter().copied().collect(),
            d: sys.d,
        }
    }

    /// [H_A, H_B, H_C, H_D](j 2π f). `work` is scratch of length ≥ n (n + 4) (reused).
    pub fn at(&self, f: f64, work: &mut Vec<Complex64>) -> Result<[Complex64; 4]> {
        let n = self.n;
        let s = Complex64::new(0.0, 2.0 * PI * f);
        work.clear();
        work.resize(n * (n + 4), Complex64::new(0.0, 0.0));
        let (t, x) = work.split_at_mut(n * n);
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                t[i * n + j] = Complex64::new(-self.h[i * n + j], 0.0);
            }
            t[i * n + i] += s;
            for k in 0..4 {
                x[i * 4 + k] = Complex64::new(self.qb[i * 4 + k], 0.0);
            }
        }
        // Gaussian elimination of the one subdiagonal entry per column, with row pivoting.
        for k in 0..n.saturating_sub(1) {
            if t[(k + 1) * n + k].norm_sqr() > t[k * n + k].norm_sqr() {
                for j in k..n {
                    t.swap(k * n + j, (k + 1) * n + j);
                }
                for c in 0..4 {
                    x.swap(k * 4 + c, (k + 1) * 4 + c);
                }
            }
            let pivot = t[k * n + k];
            if pivot.norm_sqr() == 0.0 {
                return Err(singular(f));
            }
            let m = t[(k + 1) * n + k] / pivot;
            for j in k + 1..n {
                let v = t[k * n + j];
                t[(k + 1) * n + j] -= m * v;
            }
            for c in 0..4 {
                let v = x[k * 4 + c];
                x[(k + 1) * 4 + c] -= m * v;
            }
        }
        for i in (0..n).rev() {
            let pivot = t[i * n + i];
            if pivot.norm_sqr() == 0.0 {
                return Err(singular(f));
            }
            for c in 0..4 {
                let mut acc = x[i * 4 + c];
                for j in i + 1..n {
                    acc -= t[i * n + j] * x[j * 4 + c];
                }
                x[i * 4 + c] = acc / pivot;
            }
        }
        let mut out = [Complex64::new(0.0, 0.0); 4];
        for (c, o) in out.iter_mut().enumerate() {
            *o = Complex64::new(self.d[c], 0.0)
                + (0..n).map(|i| self.cq[i] * x[i * 4 + c]).sum::<Complex64>();
        }
        Ok(out)
    }
}

fn singular(f: f64) -> KdsError {
    KdsError::invalid_input(
        "frequency response",
        format!("jωI − A is singular at f = {f} Hz (an undamped mode on the band)"),
    )
}

/// The road seen by the four wheels: spectrum, band, speed and left/right coherence.
#[derive(Clone, Copy)]
pub struct RoadInput<'a> {
    pub psd: SpatialPsd,
    /// Spatial band (cycles/m).
    pub band: (f64, f64),
    /// Speed (m/s).
    pub speed: f64,
    /// γ(n) between left and right tracks; None = independent.
    pub coherence: Option<&'a (dyn Fn(f64) -> f64 + Sync)>,
}

impl RoadInput<'_> {
    fn check(&self) -> Result<()> {
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return Err(KdsError::invalid_input(
                "speed",
                format!("must be finite and > 0 m/s, got {}", self.speed),
            ));
        }
        Synthesis::new(self.band, 1).map(|_| ())
    }
}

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
    road: &RoadInput,
    weighting: Weighting,
    f: &[f64],
) -> Result<Vec<f64>> {
    road.check()?;
    let fr = FrequencyResponse::new(sys);
    let mut work = Vec::new();
    f.iter()
        .map(|&fi| psd_at(&fr, sys, road, weighting, fi, &mut work))
        .collect()
}

fn psd_at(
    fr: &FrequencyResponse,
    sys: &RideSystem,
    road: &RoadInput,
    weighting: Weighting,
    f: f64,
    work: &mut Vec<Complex64>,
) -> Result<f64> {
    if !(f.is_finite() && f > 0.0) {
        return Err(KdsError::invalid_input(
            "frequency",
            format!("must be finite and > 0 Hz, got {f}"),
        ));
    }
    let h = fr.at(f, work)?;
    let delay = Complex64::from_polar(1.0, -2.0 * PI * f * sys.wheelbase / road.speed);
    let (hl, hr) = (h[0] + h[2] * delay, h[1] + h[3] * delay);
    let gamma = road.coherence.map_or(0.0, |g| g(f / road.speed));
    let gt = road.psd.at(f / road.speed) / road.speed;
    let w2 = weighting.response(f).norm_sqr();
    Ok(w2 * gt * (hl.norm_sqr() + hr.norm_sqr() + 2.0 * gamma * (hl * hr.conj()).re))
}

/// RMS of the output over the band, exact for the linear model (m/s²).
pub fn spectral_rms(
    sys: &RideSystem,
    road: &RoadInput,
    weighting: Weighting,
    panels: usize,
) -> Result<f64> {
    road.check()?;
    if panels == 0 {
        return Err(KdsError::invalid_input("panels", "must be > 0"));
    }
    let fr = FrequencyResponse::new(sys);
    let (f_lo, f_hi) = (road.band.0 * road.speed, road.band.1 * road.speed);
    let (u_lo, u_hi) = (f_lo.ln(), f_hi.ln());
    let du = (u_hi - u_lo) / panels as f64;
    let mut work = Vec::new();
    let mut total = 0.0;
    // ∫ S(f) df = ∫ S(e^u) e^u du: log panels follow the resonances' constant relative width.
    for p in 0..panels {
        let mid = u_lo + (p as f64 + 0.5) * du;
        for (xi, wi) in GL8 {
            let f = (mid + 0.5 * du * xi).exp();
            total += wi * 0.5 * du * f * psd_at(&fr, sys, road, weighting, f, &mut work)?;
        }
    }
    Ok(total.sqrt())
}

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

/// The discretized vehicle (+ weighting filter) with its output, in flat column-major form for
/// an allocation-free step x' = Φ x + G₀ u_k + G₁ u_{k+1} (G₀ = Γ₀ − Γ₁, G₁ = Γ₁).
pub struct Stepper {
    n: usize,
    phi: Vec<f64>,
    g: Vec<f64>,
    c: Vec<f64>,
    d: [f64; 4],
}

impl Stepper {
    pub fn new(sys: &RideSystem, weighting: Weighting, dt: f64) -> Result<Self> {
        let (af, bf, cf, df) = weighting.state_space();
        let (nv, nf) = (sys.a.nrows(), af.nrows());
        let n = nv + nf;
        // Vehicle states then filter states; the filter is driven by y = c x + d u.
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 4);
        a.view_mut((0, 0), (nv, nv)).copy_from(&sys.a);
        b.view_mut((0, 0), (nv, 4)).copy_from(&sys.b);
        a.view_mut((nv, nv), (nf, nf)).copy_from(&af);
        for i in 0..nf {
            for j in 0..nv {
                a[(nv + i, j)] = bf[i] * sys.c[j];
            }
            for k in 0..4 {
                b[(nv + i, k)] = bf[i] * sys.d[k];
            }
        }
        // Output of the cascade: C_f x_f + D_f (c x + d u).
        let mut c: Vec<f64> = sys.c.iter().map(|v| df * v).collect();
        c.extend_from_slice(&cf);
        let d = sys.d.map(|v| df * v);
        let disc = Discretized::new(&a, &b, dt, Hold::FirstOrder)?;
        // Column-major: nalgebra's own storage order.
        let phi = disc.phi.as_slice().to_vec();
        let g0 = &disc.gamma0 - &disc.gamma1;
        let mut g = g0.as_slice().to_vec();
        g.extend_from_slice(disc.gamma1.as_slice());
        Ok(Stepper { n, phi, g, c, d })
    }

    pub fn n_states(&self) -> usize {
        self.n
    }

    /// y = c·x + d·u.
    #[inline]
    pub fn output(&self, x: &[f64], u: &[f64; 4]) -> f64 {
        let y: f64 = self.c.iter().zip(x).map(|(c, x)| c * x).sum();
        y + self.d.iter().zip(u).map(|(d, u)| d * u).sum::<f64>()
    }

    /// `out` = Φ x + G₀ u0 + G₁ u1; `uu` = [u0, u1].
    ///
    /// Column (axpy) order: out += Φ[:, j] x_j. The inner loop runs down a contiguous column,
    /// so it vectorizes without reassociating any sum (results are bit-reproducible).
    #[inline]
    pub fn step(&self, x: &[f64], uu: &[f64; 8], out: &mut [f64]) {
        let n = self.n;
        let out = &mut out[..n];
        out.fill(0.0);
        for (col, &ul) in self.g.chunks_exact(n).zip(uu.iter()) {
            for (o, gl) in out.iter_mut().zip(col) {
                *o += gl * ul;
            }
        }
        for (col, &xj) in self.phi.chunks_exact(n).zip(x.iter()) {
            for (o, p) in out.iter_mut().zip(col) {
                *o += p * xj;
            }
        }
    }
}

/// The same step in modal coordinates: Φ = (D V) Λ (D V)⁻¹ (D the balancing of Φ), so a step
/// costs O(n) complex operations instead of an n × n matvec (≈ 4× fewer flops at n = 40).
/// Built only when the decomposition reproduces the dense step (checked on a test run);
/// otherwise `None` and the dense `Stepper` is used. Output y = Re(c̃ · z) + d u.
pub struct ModalStepper {
    n: usize,
    lam_re: Vec<f64>,
    lam_im: Vec<f64>,
    /// Modal input columns, 8 × n each (u_k then u_{k+1}).
    g_re: Vec<f64>,
    g_im: Vec<f64>,
    c_re: Vec<f64>,
    c_im: Vec<f64>,
    d: [f64; 4],
}

impl ModalStepper {
    pub fn new(dense: &Stepper) -> Option<Self> {
        let n = dense.n;
        let phi = DMatrix::from_column_slice(n, n, &dense.phi);
        let scale = balance(&phi);
        let pb = faer::Mat::<f64>::from_fn(n, n, |i, j| phi[(i, j)] * scale[j] / scale[i]);
        let evd = faer::linalg::solvers::Eigen::new_from_real(pb.as_ref()).ok()?;
        let (u, s) = (evd.U(), evd.S());
        let v = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
            let e = u[(i, j)];
            Complex64::new(e.re * scale[i], e.im * scale[i])
        });
        let w = v.clone().lu().try_inverse()?;
        let lam: Vec<Complex64> = (0..n)
            .map(|k| {
                let e = s.column_vector()[k];
                Complex64::new(e.re, e.im)
            })
            .collect();
        let mut g_re = vec![0.0; 8 * n];
        let mut g_im = vec![0.0; 8 * n];
        for l in 0..8 {
            let col = &dense.g[l * n..(l + 1) * n];
            for k in 0..n {
                let gk: Complex64 = (0..n).map(|i| w[(k, i)] * col[i]).sum();
                g_re[l * n + k] = gk.re;
                g_im[l * n + k] = gk.im;
            }
        }
        let cv: Vec<Complex64> = (0..n)
            .map(|k| (0..n).map(|i| v[(i, k)] * dense.c[i]).sum())
            .collect();
        let modal = ModalStepper {
            n,
            lam_re: lam.iter().map(|l| l.re).collect(),
            lam_im: lam.iter().map(|l| l.im).collect(),
            g_re,
            g_im,
            c_re: cv.iter().map(|c| c.re).collect(),
            c_im: cv.iter().map(|c| c.im).collect(),
            d: dense.d,
        };
        modal.agrees_with(dense).then_some(modal)
    }

    /// Run both forms on a deterministic multi-frequency input; accept the modal one if the
    /// outputs agree to 1e-7 of their RMS (Monte-Carlo statistics are good to ~1e-3).
    fn agrees_with(&self, dense: &Stepper) -> bool {
        let n = self.n;
        let (mut x, mut nx) = (vec![0.0; n], vec![0.0; n]);
        let (mut zr, mut zi) = (vec![0.0; n], vec![0.0; n]);
        let road = |k: usize| -> [f64; 4] {
            let t = k as f64;
            [
                (0.05 * t).sin(),
                (0.31 * t).cos(),
                (0.011 * t).sin(),
                (1.3 * t).cos(),
            ]
            .map(|v| 1e-2 * v)
        };
        let (mut err, mut norm) = (0.0, 0.0);
        for k in 0..2000 {
            let (u0, u1) = (road(k), road(k + 1));
            let y_dense = dense.output(&x, &u0);
            let y_modal = self.output(&zr, &zi, &u0);
            err += (y_dense - y_modal).powi(2);
            norm += y_dense * y_dense;
            let mut uu = [0.0; 8];
            uu[..4].copy_from_slice(&u0);
            uu[4..].copy_from_slice(&u1);
            dense.step(&x, &uu, &mut nx);
            std::mem::swap(&mut x, &mut nx);
            self.step(&mut zr, &mut zi, &uu);
        }
        if std::env::var_os("KDS_DEBUG_MODAL").is_some() {
            eprintln!("modal check: relative RMS error {:e}", (err / norm).sqrt());
        }
        norm > 0.0 && err.is_finite() && err <= 1e-14 * norm
    }

    #[inline]
    pub fn output(&self, zr: &[f64], zi: &[f64], u: &[f64; 4]) -> f64 {
        let mut lanes = [0.0; 4];
        let n4 = self.n / 4 * 4;
        for (((a, b), c), e) in zr[..n4]
            .chunks_exact(4)
            .zip(zi[..n4].chunks_exact(4))
            .zip(self.c_re[..n4].chunks_exact(4))
            .zip(self.c_im[..n4].chunks_exact(4))
        {
            for l in 0..4 {
                lanes[l] += c[l] * a[l] - e[l] * b[l];
            }
        }
        let mut y = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
        for k in n4..self.n {
            y += self.c_re[k] * zr[k] - self.c_im[k] * zi[k];
        }
        y + self.d.iter().zip(u).map(|(d, u)| d * u).sum::<f64>()
    }

    /// z ← Λ z + G̃ [u_k, u_{k+1}], in place.
    #[inline]
    pub fn step(&self, zr: &mut [f64], zi: &mut [f64], uu: &[f64; 8]) {
        let n = self.n;
        for (((r, i), lr), li) in zr
            .iter_mut()
            .zip(zi.iter_mut())
            .zip(&self.lam_re)
            .zip(&self.lam_im)
        {
            let (a, b) = (*r, *i);
            *r = lr * a - li * b;
            *i = lr * b + li * a;
        }
        for (l, &ul) in uu.iter().enumerate() {
            let (gr, gi) = (
                &self.g_re[l * n..(l + 1) * n],
                &self.g_im[l * n..(l + 1) * n],
            );
            for (((r, i), a), b) in zr.iter_mut().zip(zi.iter_mut()).zip(gr).zip(gi) {
                *r += a * ul;
                *i += b * ul;
            }
        }
    }
}

/// The four wheel inputs of one seed at samples t_k = k dt, k < M (a power of two ≥ `samples`):
/// grid tracks of period M v dt (so nothing repeats within the run), sampled by two inverse
/// FFTs; the rear inputs are the front tracks at x − (a + b), exact (a phase per component).
/// Returns [z_A, z_B, z_C, z_D], each of length M.
pub fn wheel_inputs_fft(
    sys: &RideSystem,
    road: &RoadInput,
    dt: f64,
    samples: usize,
    seed: u64,
) -> Result<[Vec<f64>; 4]> {
    let m = samples.max(2).next_power_of_two();
    let dx = road.speed * dt;
    let period = m as f64 * dx;
    let coherence = road.coherence.map(|g| g as &dyn Fn(f64) -> f64);
    let [l, r] = grid_tracks(&road.psd, road.band, period, seed, coherence);
    let mut buf = vec![Complex64::new(0.0, 0.0); m];
    let mut z: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; m]);
    let [za, zb, zc, zd] = &mut z;
    let wb = sys.wheelbase;
    sample_fft_pair(&l, 0.0, &l, wb, period, &mut buf, za, zc)?;
    sample_fft_pair(&r, 0.0, &r, wb, period, &mut buf, zb, zd)?;
    Ok(z)
}

/// Mean square of the output over `duration` after `warmup`, for one seed.
pub fn monte_carlo_mean_square(
    stepper: &Stepper,
    modal: Option<&ModalStepper>,
    sys: &RideSystem,
    road: &RoadInput,
    opts: &MonteCarlo,
    seed: u64,
) -> Result<f64> {
    let n_warm = (opts.warmup / opts.dt).round() as usize;
    let n_rec = (opts.duration / opts.dt).round() as usize;
    let [za, zb, zc, zd] = wheel_inputs_fft(sys, road, opts.dt, n_warm + n_rec + 1, seed)?;
    let mut uu = [0.0; 8];
    let mut sum = 0.0;
    let n = stepper.n_states();
    if let Some(modal) = modal {
        let (mut zr, mut zi) = (vec![0.0; n], vec![0.0; n]);
        for k in 0..n_warm + n_rec {
            let u = [za[k], zb[k], zc[k], zd[k]];
            if k >= n_warm {
                let y = modal.output(&zr, &zi, &u);
                sum += y * y;
            }
            uu[..4].copy_from_slice(&u);
            uu[4..].copy_from_slice(&[za[k + 1], zb[k + 1], zc[k + 1], zd[k + 1]]);
            modal.step(&mut zr, &mut zi, &uu);
        }
    } else {
        let mut x = vec![0.0; n];
        let mut next = vec![0.0; n];
        for k in 0..n_warm + n_rec {
            let u = [za[k], zb[k], zc[k], zd[k]];
            if k >= n_warm {
                let y = stepper.output(&x, &u);
                sum += y * y;
            }
            uu[..4].copy_from_slice(&u);
            uu[4..].copy_from_slice(&[za[k + 1], zb[k + 1], zc[k + 1], zd[k + 1]]);
            stepper.step(&x, &uu, &mut next);
            std::mem::swap(&mut x, &mut next);
        }
    }
    let ms = sum / n_rec as f64;
    if !ms.is_finite() {
        return Err(KdsError::Integration {
            t: (n_warm + n_rec) as f64 * opts.dt,
            dt: opts.dt,
            reason: "the response became NaN or Inf".into(),
        });
    }
    Ok(ms)
}

impl MonteCarlo {
    pub fn check(&self) -> Result<()> {
        for (name, v) in [("dt", self.dt), ("duration", self.duration)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(KdsError::invalid_input(
                    name,
                    format!("must be finite and > 0 s, got {v}"),
                ));
            }
        }
        if !(self.warmup.is_finite() && self.warmup >= 0.0) {
            return Err(KdsError::invalid_input(
                "warmup",
                format!("must be finite and >= 0 s, got {}", self.warmup),
            ));
        }
        if self.duration < 10.0 * self.dt {
            return Err(KdsError::invalid_input(
                "duration",
                format!(
                    "must span at least 10 steps of dt = {} s, got {} s",
                    self.dt, self.duration
                ),
            ));
        }
        Ok(())
    }
}

/// Most samples per Monte-Carlo seed (2^24: 9.3 h at 2 ms).
pub const MAX_SAMPLES: usize = 1 << 24;

/// RMS (m/s²) of each seed, seeds in parallel (rayon; respects RAYON_NUM_THREADS).
pub fn monte_carlo_rms(
    sys: &RideSystem,
    road: &RoadInput,
    weighting: Weighting,
    opts: &MonteCarlo,
    seeds: &[u64],
) -> Result<Vec<f64>> {
    road.check()?;
    opts.check()?;
    let dx = road.speed * opts.dt;
    if dx * road.band.1 >= 0.5 {
        return Err(KdsError::invalid_input(
            "dt",
            format!(
                "{} s samples the road every {dx:.4} m at {} m/s, too coarse for the band's \
                 upper limit {} cycles/m (needs v dt < 1/(2 n_hi))",
                opts.dt, road.speed, road.band.1
            ),
        ));
    }
    let samples = (opts.warmup + opts.duration) / opts.dt;
    if samples > MAX_SAMPLES as f64 {
        return Err(KdsError::invalid_input(
            "duration",
            format!(
                "warm-up + duration = {} s at dt = {} s is {samples:.3e} samples per seed, over \
                 the limit {MAX_SAMPLES} (each seed's road is held in memory)",
                opts.warmup + opts.duration,
                opts.dt
            ),
        ));
    }
    let stepper = Stepper::new(sys, weighting, opts.dt)?;
    let modal = ModalStepper::new(&stepper);
    seeds
        .par_iter()
        .map(|&s| {
            monte_carlo_mean_square(&stepper, modal.as_ref(), sys, road, opts, s).map(f64::sqrt)
        })
        .collect()
}

/// The slowest decay time 1/|Re λ| (s) among the modes of A that are not (numerically) at
/// zero — what a warm-up must outlast. The exact zero root (conserved fluid volume) is not
/// excited by the road.
pub fn slowest_decay_time(sys: &RideSystem) -> f64 {
    let lam = sys.a.complex_eigenvalues();
    let scale = lam.iter().map(|l| l.norm()).fold(0.0, f64::max);
    lam.iter()
        .filter(|l| l.norm() > 1e-9 * scale)
        .map(|l| 1.0 / l.re.abs().max(1e-300))
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Params, Suspension};

    fn vkds() -> Model {
        Model::new(Suspension::Kds, Params::paper()).unwrap()
    }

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

    #[test]
    fn hessenberg_response_equals_a_dense_solve() {
        let sys = RideSystem::new(&vkds(), Some((0.8, 0.4))).unwrap();
        let fr = FrequencyResponse::new(&sys);
        let n = sys.a.nrows();
        let mut work = Vec::new();
        for f in [0.2, 1.3, 11.0, 70.0] {
            let s = Complex64::new(0.0, 2.0 * PI * f);
            let m = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
                (if i == j { s } else { Complex64::new(0.0, 0.0) }) - sys.a[(i, j)]
            });
            let b = DMatrix::<Complex64>::from_fn(n, 4, |i, k| sys.b[(i, k)].into());
            let x = m.lu().solve(&b).unwrap();
            let h = fr.at(f, &mut work).unwrap();
            for k in 0..4 {
                let dense: Complex64 =
                    (0..n).map(|i| sys.c[i] * x[(i, k)]).sum::<Complex64>() + sys.d[k];
                assert!(
                    (h[k] - dense).norm() < 1e-8 * dense.norm().max(1e-12),
                    "{f} {k}"
                );
            }
        }
    }

    #[test]
    fn spectral_integral_has_converged() {
        let sys = RideSystem::new(&vkds(), None).unwrap();
        let road = RoadInput {
            psd: SpatialPsd::iso('C').unwrap(),
            band: crate::road::BAND,
            speed: 25.0,
            coherence: None,
        };
        let r1 = spectral_rms(&sys, &road, Weighting::Wk, DEFAULT_PANELS).unwrap();
        let r2 = spectral_rms(&sys, &road, Weighting::Wk, 4 * DEFAULT_PANELS).unwrap();
        assert!((r1 / r2 - 1.0).abs() < 1e-9, "{r1} {r2}");
    }

    #[test]
    fn monte_carlo_agrees_with_the_spectral_value() {
        let model = Model::new(Suspension::Conventional, Params::paper()).unwrap();
        let sys = RideSystem::new(&model, None).unwrap();
        let road = RoadInput {
            psd: SpatialPsd::iso('C').unwrap(),
            band: crate::road::BAND,
            speed: 20.0,
            coherence: None,
        };
        let exact = spectral_rms(&sys, &road, Weighting::None, DEFAULT_PANELS).unwrap();
        let opts = MonteCarlo {
            dt: 0.002,
            duration: 20.0,
            warmup: 3.0,
        };
        let seeds: Vec<u64> = (0..24).collect();
        let ms: Vec<f64> = monte_carlo_rms(&sys, &road, Weighting::None, &opts, &seeds)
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
    fn modal_form_is_accepted_and_matches_the_dense_step() {
        for susp in [Suspension::Kds, Suspension::Conventional] {
            let model = Model::new(susp, Params::paper()).unwrap();
            let sys = RideSystem::new(&model, Some((1.0, -0.5))).unwrap();
            for w in [Weighting::None, Weighting::Wk, Weighting::Wd] {
                let dense = Stepper::new(&sys, w, 0.002).unwrap();
                // `new` itself checks agreement over 2000 steps to 1e-7 of the output RMS.
                assert!(ModalStepper::new(&dense).is_some(), "{susp:?} {w:?}");
            }
        }
    }

    #[test]
    fn bad_speed_is_refused() {
        let sys = RideSystem::new(&vkds(), None).unwrap();
        let road = RoadInput {
            psd: SpatialPsd::iso('A').unwrap(),
            band: crate::road::BAND,
            speed: -1.0,
            coherence: None,
        };
        assert!(spectral_rms(&sys, &road, Weighting::None, 10).is_err());
    }
}
