//! Modal analysis (MODEL.md §4): eigen-modes of the linear model, and the roots of the paper's
//! characteristic function det(sI − Â(s)) with lumped or distributed (transmission-line) lines.
//!
//! Evaluation. The 26×26 T(s) = sI − Â(s) (14×14 for the VCS) is never formed: the column
//! operation "velocity column += s · position column" removes the q̇ block exactly (T is
//! [[sI, −I, 0], [M⁻¹K, sI + M⁻¹C, −M⁻¹G], [0, −ẼS, sI + Ẽ(Y + H_l)]]), leaving
//!
//! ```text
//!   det T(s) = det(M⁻¹) det(Ẽ) det X(s),   X(s) = [[ s²M + sC + K,  −G              ],
//!                                                  [ −s S,          sV_c0/E + Y(s) + H_l ]]
//! ```
//!
//! (n_q + 4 = 15 unknowns, 7 for the VCS), LU-factorized on the stack. The pressure rows and
//! columns are scaled by σ = √(k_t R) so that pivots compare like with like; every constant factor
//! is added back, so `log_abs_det` is log|det T(s)| of the 26×26 matrix itself.
//!
//! Poles. Y(s) of one circuit is (d/b) I₂ − J₂ / u(s) with u = b (2a + b C_a s), where [a b; c d]
//! is the transmission matrix chamber → accumulator of one line (valve included). det T has a
//! simple pole (per circuit) at every zero of u; for lumped lines u = (Ls + R)(2 + (Ls + R) C_a s),
//! i.e. the poles 2 y_p + y_a = 0 and L s + R = 0. The root count in a disk is therefore
//! wind(det T) + 2·wind(u): zeros minus poles, plus poles (u is entire, so its winding counts its
//! zeros), and det T·u² = det(sI − A₃₂)·const is the 32×32 characteristic polynomial.

// Index loops mirror the matrix formulas (rows and columns of X(s) by block); iterator
// chains over two stack arrays at once would hide them.
#![allow(clippy::needless_range_loop)]

use crate::error::{KdsError, Result};
use crate::model::{Model, BETA, N_CHAMBERS, P_A1, Q_FT, WHEEL};
use crate::params::Suspension;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// Largest size of X(s): 11 mechanical coordinates + 4 chamber pressures.
pub const MAX_DIM: usize = 15;
type Mat = [[C64; MAX_DIM]; MAX_DIM];
const ZERO: C64 = C64 { re: 0.0, im: 0.0 };
const ONE: C64 = C64 { re: 1.0, im: 0.0 };

/// How the four lines chamber → accumulator are modelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lines {
    /// Inertance L and resistance R in series (the 32-state model).
    Lumped,
    /// Transmission lines (wave propagation and fluid compressibility in the line), with the
    /// damper valve R_v lumped at the chamber end of each line.
    Distributed,
}

impl Lines {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "lumped" => Ok(Lines::Lumped),
            "distributed" => Ok(Lines::Distributed),
            other => Err(KdsError::invalid_input(
                "lines",
                format!("must be 'lumped' or 'distributed', got '{other}'"),
            )),
        }
    }
}

/// Transmission matrix [P_c; Q_c] = [[a, b], [c, d]] [P_acc; Q_acc] of one line and its
/// derivatives in s.
#[derive(Clone, Copy, Debug)]
struct TwoPort {
    a: C64,
    b: C64,
    d: C64,
    da: C64,
    db: C64,
    dd: C64,
}

/// The matrices of X(s), copied out of the model once.
#[derive(Clone, Debug)]
pub struct ModalSystem {
    n_q: usize,
    n_p: usize,
    lines: Lines,
    mass: [f64; 11],
    damping: [[f64; 11]; 11],
    stiffness: [[f64; 11]; 11],
    /// G (n_q × 4) and S (4 × n_q) of the model.
    g: [[f64; 4]; 11],
    s: [[f64; 11]; 4],
    leak: [[f64; 4]; 4],
    chamber_compliance: f64,
    acc_compliance: f64,
    inertance: f64,
    resistance: f64,
    valve_resistance: f64,
    /// Per unit length: series inertance ρ/A_p, series resistance R_p/l_p, shunt compliance A_p/E.
    line_length: f64,
    unit_inertance: f64,
    unit_resistance: f64,
    unit_compliance: f64,
    /// Pressure scaling σ and log of the constant factor det(M⁻¹) det(Ẽ) σ^(−2 n_p).
    sigma: f64,
    log_scale: f64,
}

/// Value of log|det T(s)|, its phase and (optionally) d/ds log det T.
#[derive(Clone, Copy, Debug)]
pub struct Eval {
    pub log_abs: f64,
    /// det T / |det T| (1 when det T = 0).
    pub phase: C64,
    pub dlog: C64,
}

/// Partial-pivot LU of the leading n×n block, in place. Returns (log|det|, phase, permutation)
/// with log = −∞ for an exactly singular matrix.
fn lu(m: &mut Mat, n: usize, perm: &mut [usize; MAX_DIM]) -> (f64, C64) {
    let mut log_abs = 0.0;
    let mut phase = ONE;
    for (i, p) in perm.iter_mut().enumerate() {
        *p = i;
    }
    for k in 0..n {
        let mut piv = k;
        let mut best = m[k][k].norm_sqr();
        for (i, row) in m.iter().enumerate().take(n).skip(k + 1) {
            let v = row[k].norm_sqr();
            if v > best {
                best = v;
                piv = i;
            }
        }
        if best == 0.0 {
            return (f64::NEG_INFINITY, ONE);
        }
        if piv != k {
            m.swap(piv, k);
            perm.swap(piv, k);
            phase = -phase;
        }
        let pivot = m[k][k];
        let norm = best.sqrt();
        log_abs += norm.ln();
        phase *= pivot / norm;
        let inv = ONE / pivot;
        let (top, bottom) = m.split_at_mut(k + 1);
        let row_k = &top[k];
        for row in bottom.iter_mut().take(n - k - 1) {
            let f = row[k] * inv;
            row[k] = f;
            if f != ZERO {
                for j in k + 1..n {
                    row[j] -= f * row_k[j];
                }
            }
        }
    }
    (log_abs, phase)
}

/// Solve (LU) x = P b in place, for the factors of `lu`.
fn lu_solve(m: &Mat, n: usize, perm: &[usize; MAX_DIM], b: &[C64; MAX_DIM]) -> [C64; MAX_DIM] {
    let mut x = [ZERO; MAX_DIM];
    for i in 0..n {
        x[i] = b[perm[i]];
    }
    for i in 0..n {
        let mut acc = x[i];
        for j in 0..i {
            acc -= m[i][j] * x[j];
        }
        x[i] = acc;
    }
    for i in (0..n).rev() {
        let mut acc = x[i];
        for j in i + 1..n {
            acc -= m[i][j] * x[j];
        }
        // An exact zero pivot: return a huge but finite component (inverse iteration wants it).
        let piv = if m[i][i] == ZERO {
            C64::new(f64::MIN_POSITIVE, 0.0)
        } else {
            m[i][i]
        };
        x[i] = acc / piv;
    }
    x
}

/// sinh(Γ)/Γ and cosh Γ as functions of g = Γ² (both entire in g), and their g-derivatives.
fn line_functions(g: C64) -> (C64, C64, C64, C64) {
    if g.norm() < 1e-3 {
        let sh = ONE + g / 6.0 + g * g / 120.0 + g * g * g / 5040.0;
        let ch = ONE + g / 2.0 + g * g / 24.0 + g * g * g / 720.0;
        let dsh = C64::new(1.0 / 6.0, 0.0) + g / 60.0 + g * g / 1680.0;
        return (sh, ch, dsh, sh / 2.0);
    }
    let gamma = g.sqrt();
    let sh = gamma.sinh() / gamma;
    let ch = gamma.cosh();
    // d/dg (sinh Γ / Γ) = (cosh Γ − sinh Γ/Γ) / (2 Γ²),  d/dg cosh Γ = sinh Γ / (2 Γ).
    (sh, ch, (ch - sh) / (2.0 * g), sh / 2.0)
}

impl ModalSystem {
    pub fn new(model: &Model, lines: Lines) -> Self {
        let n_q = model.n_q();
        let n_p = if model.is_kds() { N_CHAMBERS } else { 0 };
        let (m, c, k) = (
            model.mass_matrix(),
            model.damping_matrix(),
            model.stiffness_matrix(),
        );
        let (g, s, h) = (
            model.pressure_force_matrix(),
            model.volume_rate_matrix(),
            model.leakage_matrix(),
        );
        let mut sys = ModalSystem {
            n_q,
            n_p,
            lines,
            mass: [0.0; 11],
            damping: [[0.0; 11]; 11],
            stiffness: [[0.0; 11]; 11],
            g: [[0.0; 4]; 11],
            s: [[0.0; 11]; 4],
            leak: [[0.0; 4]; 4],
            chamber_compliance: 0.0,
            acc_compliance: 0.0,
            inertance: 0.0,
            resistance: 0.0,
            valve_resistance: 0.0,
            line_length: 0.0,
            unit_inertance: 0.0,
            unit_resistance: 0.0,
            unit_compliance: 0.0,
            sigma: 1.0,
            log_scale: 0.0,
        };
        for i in 0..n_q {
            sys.mass[i] = m[(i, i)];
            sys.log_scale -= m[(i, i)].ln();
            for j in 0..n_q {
                sys.damping[i][j] = c[(i, j)];
                sys.stiffness[i][j] = k[(i, j)];
            }
        }
        if n_p > 0 {
            let hy = &model.hydraulics;
            let p = &model.params;
            for i in 0..n_q {
                for j in 0..n_p {
                    sys.g[i][j] = g[(i, j)];
                    sys.s[j][i] = s[(j, i)];
                }
            }
            for i in 0..n_p {
                for j in 0..n_p {
                    sys.leak[i][j] = h[(i, j)];
                }
            }
            sys.chamber_compliance = hy.chamber_volume / hy.bulk_modulus;
            sys.acc_compliance = hy.compliance;
            sys.inertance = hy.inertance;
            sys.resistance = hy.resistance;
            sys.valve_resistance = hy.resistance - hy.pipe_resistance;
            let area = PI * p.d_p * p.d_p / 4.0;
            sys.line_length = p.l_p;
            sys.unit_inertance = p.rho / area;
            sys.unit_resistance = hy.pipe_resistance / p.l_p;
            sys.unit_compliance = area / hy.bulk_modulus;
            sys.sigma = (model.tyre_rate * hy.resistance).sqrt();
            sys.log_scale +=
                n_p as f64 * (-sys.chamber_compliance.ln()) - 2.0 * n_p as f64 * sys.sigma.ln();
        }
        sys
    }

    pub fn dim(&self) -> usize {
        self.n_q + self.n_p
    }
    pub fn lines(&self) -> Lines {
        self.lines
    }
    pub fn has_hydraulics(&self) -> bool {
        self.n_p > 0
    }

    fn two_port(&self, s: C64) -> TwoPort {
        match self.lines {
            Lines::Lumped => TwoPort {
                a: ONE,
                b: self.inertance * s + self.resistance,
                d: ONE,
                da: ZERO,
                db: C64::new(self.inertance, 0.0),
                dd: ZERO,
            },
            Lines::Distributed => {
                let l = self.line_length;
                let z = self.unit_inertance * s + self.unit_resistance;
                let y = self.unit_compliance * s;
                let g = l * l * z * y;
                let dg = l * l * (self.unit_inertance * y + z * self.unit_compliance);
                let (sh, ch, dsh, dch) = line_functions(g);
                // Line alone: [[cosh Γ, l Z' sh], [l Y' sh, cosh Γ]]; the valve [[1, R_v], [0, 1]]
                // sits in front of it (chamber side).
                let zs = l * z * sh;
                let ys = l * y * sh;
                let dzs = l * (self.unit_inertance * sh + z * dsh * dg);
                let dys = l * (self.unit_compliance * sh + y * dsh * dg);
                let rv = self.valve_resistance;
                TwoPort {
                    a: ch + rv * ys,
                    b: zs + rv * ch,
                    d: ch,
                    da: dch * dg + rv * dys,
                    db: dzs + rv * dch * dg,
                    dd: dch * dg,
                }
            }
        }
    }

    /// u(s) = b (2a + b C_a s): its zeros are the poles of one circuit's admittance.
    pub fn pole_function(&self, s: C64) -> C64 {
        let t = self.two_port(s);
        t.b * (2.0 * t.a + t.b * self.acc_compliance * s)
    }

    /// u and du/ds.
    fn pole_function_and_derivative(&self, s: C64) -> (C64, C64) {
        let t = self.two_port(s);
        let ca = self.acc_compliance;
        let w = 2.0 * t.a + t.b * ca * s;
        let dw = 2.0 * t.da + t.db * ca * s + t.b * ca;
        (t.b * w, t.db * w + t.b * dw)
    }

    /// Zeros of u (poles of Y) near the band: Newton on u from the minima of log|u| on a grid.
    fn poles_near(&self, r: f64, n: usize) -> Vec<C64> {
        let mut found: Vec<C64> = Vec::new();
        let grid: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| self.pole_function(self.grid_point(i, j, n, r)).norm().ln())
                    .collect()
            })
            .collect();
        for i in 1..n - 1 {
            for j in 0..n - 1 {
                if !is_grid_minimum(&grid, i, j) {
                    continue;
                }
                let mut z = self.grid_point(i, j, n, r);
                for _ in 0..60 {
                    let (u, du) = self.pole_function_and_derivative(z);
                    if du == ZERO {
                        break;
                    }
                    let step = u / du;
                    z -= step;
                    if step.norm() <= 1e-12 * z.norm() + 1e-14 {
                        if !found
                            .iter()
                            .any(|p| (p - z).norm() <= 1e-8 * z.norm() + 1e-12)
                        {
                            found.push(z);
                        }
                        break;
                    }
                }
            }
        }
        found
    }

    /// The circuit admittance Y = α I₂ − β J₂ (and α', β'), and the accumulator transfer
    /// P_acc = γ (P_j + P_k), γ = 1 / (2a + b C_a s).
    fn admittance(&self, s: C64) -> (C64, C64, C64, C64, C64) {
        let t = self.two_port(s);
        let ca = self.acc_compliance;
        let w = 2.0 * t.a + t.b * ca * s;
        let dw = 2.0 * t.da + t.db * ca * s + t.b * ca;
        let u = t.b * w;
        let du = t.db * w + t.b * dw;
        let alpha = t.d / t.b;
        let dalpha = (t.dd * t.b - t.d * t.db) / (t.b * t.b);
        let beta = ONE / u;
        let dbeta = -du / (u * u);
        (alpha, beta, dalpha, dbeta, ONE / w)
    }

    /// Fill σ-scaled X(s) (and X'(s) when `deriv`) into the leading dim×dim blocks.
    fn fill(&self, s: C64, x: &mut Mat, dx: Option<&mut Mat>) {
        let (nq, np) = (self.n_q, self.n_p);
        let s2 = s * s;
        for i in 0..nq {
            for j in 0..nq {
                x[i][j] = s * self.damping[i][j] + self.stiffness[i][j];
            }
            x[i][i] += s2 * self.mass[i];
        }
        let mut adm = None;
        if np > 0 {
            let sig = self.sigma;
            let (alpha, beta, dalpha, dbeta, _) = self.admittance(s);
            adm = Some((alpha, beta, dalpha, dbeta));
            for i in 0..nq {
                for j in 0..np {
                    x[i][nq + j] = C64::new(-self.g[i][j] * sig, 0.0);
                    x[nq + j][i] = -s * (self.s[j][i] * sig);
                }
            }
            for i in 0..np {
                for j in 0..np {
                    // Chambers i, j share a circuit when both are top (even) or both bottom (odd).
                    let same = i % 2 == j % 2;
                    let mut v = C64::new(self.leak[i][j], 0.0);
                    if same {
                        v -= beta;
                    }
                    if i == j {
                        v += alpha + s * self.chamber_compliance;
                    }
                    x[nq + i][nq + j] = v * (sig * sig);
                }
            }
        }
        if let Some(d) = dx {
            for i in 0..nq {
                for j in 0..nq {
                    d[i][j] = C64::new(self.damping[i][j], 0.0);
                }
                d[i][i] += 2.0 * s * self.mass[i];
            }
            if let Some((_, _, dalpha, dbeta)) = adm {
                let sig = self.sigma;
                for i in 0..nq {
                    for j in 0..np {
                        d[i][nq + j] = ZERO;
                        d[nq + j][i] = C64::new(-self.s[j][i] * sig, 0.0);
                    }
                }
                for i in 0..np {
                    for j in 0..np {
                        let mut v = ZERO;
                        if i % 2 == j % 2 {
                            v -= dbeta;
                        }
                        if i == j {
                            v += dalpha + self.chamber_compliance;
                        }
                        d[nq + i][nq + j] = v * (sig * sig);
                    }
                }
            }
        }
    }

    /// log|det(sI − Â(s))| (−∞ at an exact singularity).
    pub fn log_abs_det(&self, s: C64) -> f64 {
        let mut x = [[ZERO; MAX_DIM]; MAX_DIM];
        let mut perm = [0usize; MAX_DIM];
        self.fill(s, &mut x, None);
        lu(&mut x, self.dim(), &mut perm).0 + self.log_scale
    }

    /// log|det T|, its phase and d/ds log det T = tr(T⁻¹ T') (Jacobi's formula, on X).
    pub fn eval(&self, s: C64) -> Eval {
        let n = self.dim();
        let mut x = [[ZERO; MAX_DIM]; MAX_DIM];
        let mut dx = [[ZERO; MAX_DIM]; MAX_DIM];
        let mut perm = [0usize; MAX_DIM];
        self.fill(s, &mut x, Some(&mut dx));
        let (log_abs, phase) = lu(&mut x, n, &mut perm);
        let mut trace = ZERO;
        if log_abs.is_finite() {
            for j in 0..n {
                let mut col = [ZERO; MAX_DIM];
                for i in 0..n {
                    col[i] = dx[i][j];
                }
                trace += lu_solve(&x, n, &perm, &col)[j];
            }
        }
        Eval {
            log_abs: log_abs + self.log_scale,
            phase,
            dlog: trace,
        }
    }

    /// Null vector [q; p] of X at a root s (one step of inverse iteration), p in Pa.
    fn null_vector(&self, s: C64) -> [C64; MAX_DIM] {
        let n = self.dim();
        let mut x = [[ZERO; MAX_DIM]; MAX_DIM];
        let mut perm = [0usize; MAX_DIM];
        self.fill(s, &mut x, None);
        lu(&mut x, n, &mut perm);
        // A fixed, "generic" right-hand side: the null direction dominates the solution.
        let mut rhs = [ZERO; MAX_DIM];
        for (i, r) in rhs.iter_mut().enumerate().take(n) {
            *r = C64::new(1.0 + 0.37 * i as f64, 0.11 * i as f64);
        }
        let mut v = lu_solve(&x, n, &perm, &rhs);
        let big = v.iter().take(n).map(|c| c.norm()).fold(0.0, f64::max);
        if big > 0.0 && big.is_finite() {
            for c in v.iter_mut().take(n) {
                *c /= big;
            }
        }
        for c in v.iter_mut().take(n).skip(self.n_q) {
            *c *= self.sigma;
        }
        v
    }
}

// ---- modes -----------------------------------------------------------------------------------

/// What a mode is (MODEL.md §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeLabel {
    Bounce,
    Pitch,
    Roll,
    HopSync,
    HopFrontRear,
    HopLeftRight,
    HopWarp,
    Hydraulic,
    NonOscillatory,
}

impl ModeLabel {
    pub fn name(self) -> &'static str {
        match self {
            ModeLabel::Bounce => "bounce",
            ModeLabel::Pitch => "pitch",
            ModeLabel::Roll => "roll",
            ModeLabel::HopSync => "hop-sync",
            ModeLabel::HopFrontRear => "hop-front-rear",
            ModeLabel::HopLeftRight => "hop-left-right",
            ModeLabel::HopWarp => "hop-warp",
            ModeLabel::Hydraulic => "hydraulic",
            ModeLabel::NonOscillatory => "non-oscillatory",
        }
    }
}

/// Shares of the mode's stored energy (sum 1): body (its kinetic energy and the suspension
/// springs), wheels (kinetic and tyres), bars (bar kinetic and torsion), fluid (chambers,
/// accumulator gas and line inertia).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyShares {
    pub body: f64,
    pub wheels: f64,
    pub bars: f64,
    pub fluid: f64,
}

#[derive(Clone, Debug)]
pub struct Mode {
    /// λ, with Im λ ≥ 0 (the upper member of a pair).
    pub eigenvalue: C64,
    pub frequency_hz: f64,
    /// −Re λ / |λ|; NaN for λ = 0.
    pub damping_ratio: f64,
    /// On [z_s, θ, φ, z_A, z_B, z_C, z_D], 1 at the largest-magnitude entry.
    pub shape: [C64; 7],
    pub label: ModeLabel,
    pub energy: EnergyShares,
}

/// The amplitudes of one mode: q (n_q), chamber gauge pressures, accumulator pressures, line flows.
struct ModeVector {
    q: [C64; 11],
    chambers: [C64; 4],
    accumulators: [C64; 2],
    flows: [C64; 4],
}

/// |λ| (1/s) below which a root is the exact zero of fluid-volume conservation.
pub const ZERO_ROOT: f64 = 1e-9;

/// A root is real when its imaginary part is at rounding level.
fn is_real(s: C64) -> bool {
    s.im.abs() <= 1e-9 * s.norm() || s.im == 0.0
}

fn build_mode(model: &Model, lam: C64, v: &ModeVector, hydraulic: &ModalSystem) -> Mode {
    let nq = model.n_q();
    let m = model.mass_matrix();
    let q = &v.q[..nq];
    let vel: Vec<C64> = q.iter().map(|x| lam * x).collect();
    let kin = |j: usize| 0.5 * m[(j, j)] * vel[j].norm_sqr();
    let delta: [C64; 4] = std::array::from_fn(|i| {
        q[WHEEL + i] - (q[0] + model.station_x[i] * q[1] + model.station_y[i] * q[2])
    });
    let mut e = EnergyShares {
        body: kin(0) + kin(1) + kin(2),
        ..EnergyShares::default()
    };
    for (i, d) in delta.iter().enumerate() {
        e.body += 0.5 * model.spring_rate[i] * d.norm_sqr();
        e.wheels += kin(WHEEL + i) + 0.5 * model.tyre_rate * q[WHEEL + i].norm_sqr();
    }
    match model.suspension {
        Suspension::Conventional => {
            for axle in 0..2 {
                e.bars +=
                    0.5 * model.bar_rate[axle] * (delta[2 * axle] - delta[2 * axle + 1]).norm_sqr();
            }
        }
        Suspension::Kds => {
            let l_1 = model.params.l_1;
            for (i, d) in delta.iter().enumerate() {
                e.bars += kin(BETA + i)
                    + 0.5 * model.half_bar_stiffness[i] * (d / l_1 - q[BETA + i]).norm_sqr();
            }
            e.fluid = 0.5
                * hydraulic.chamber_compliance
                * v.chambers.iter().map(|p| p.norm_sqr()).sum::<f64>()
                + 0.5
                    * hydraulic.acc_compliance
                    * v.accumulators.iter().map(|p| p.norm_sqr()).sum::<f64>()
                + 0.5 * hydraulic.inertance * v.flows.iter().map(|f| f.norm_sqr()).sum::<f64>();
        }
    }
    let total = e.body + e.wheels + e.bars + e.fluid;
    if total > 0.0 && total.is_finite() {
        e.body /= total;
        e.wheels /= total;
        e.bars /= total;
        e.fluid /= total;
    }
    let mut shape: [C64; 7] = std::array::from_fn(|j| q[j]);
    // Normalize on the first entry within 1e-6 of the largest: ties (z_C = −z_D ...) are common
    // and two methods must pick the same entry.
    let big = shape.iter().map(|c| c.norm()).fold(0.0, f64::max);
    if big > 0.0 {
        let k = shape
            .iter()
            .position(|c| c.norm() >= big * (1.0 - 1e-6))
            .unwrap_or(0);
        let pivot = shape[k];
        for c in shape.iter_mut() {
            *c /= pivot;
        }
    }
    let real = is_real(lam);
    // The fluid-volume root is exactly 0; eig and Newton return it at rounding level.
    let lam = if lam.norm() < ZERO_ROOT {
        ZERO
    } else if real {
        C64::new(lam.re, 0.0)
    } else {
        lam
    };
    let label = if real {
        ModeLabel::NonOscillatory
    } else if e.bars + e.fluid > 0.5 {
        ModeLabel::Hydraulic
    } else if kin(0) + kin(1) + kin(2) >= (0..4).map(|i| kin(WHEEL + i)).sum::<f64>() {
        // Body modes by the largest kinetic energy: θ, φ weighted by their inertia (lever arm).
        let k = [kin(0), kin(1), kin(2)];
        if k[0] >= k[1] && k[0] >= k[2] {
            ModeLabel::Bounce
        } else if k[1] >= k[2] {
            ModeLabel::Pitch
        } else {
            ModeLabel::Roll
        }
    } else {
        wheel_pattern(&q[WHEEL..WHEEL + 4])
    };
    let norm = lam.norm();
    Mode {
        eigenvalue: lam,
        frequency_hz: norm / (2.0 * PI),
        damping_ratio: if norm > 0.0 { -lam.re / norm } else { f64::NAN },
        shape,
        label,
        energy: e,
    }
}

/// The Hadamard pattern [A, B, C, D] the wheel motion projects on most.
fn wheel_pattern(w: &[C64]) -> ModeLabel {
    let k = (0..4)
        .max_by(|&i, &j| w[i].norm().total_cmp(&w[j].norm()))
        .unwrap_or(0);
    let rot = if w[k].norm() > 0.0 {
        w[k].conj() / w[k].norm()
    } else {
        ONE
    };
    let r: Vec<f64> = w.iter().map(|c| (c * rot).re).collect();
    let patterns = [
        ([1.0, 1.0, 1.0, 1.0], ModeLabel::HopSync),
        ([1.0, 1.0, -1.0, -1.0], ModeLabel::HopFrontRear),
        ([1.0, -1.0, 1.0, -1.0], ModeLabel::HopLeftRight),
        ([1.0, -1.0, -1.0, 1.0], ModeLabel::HopWarp),
    ];
    let mut best = (f64::NEG_INFINITY, ModeLabel::HopSync);
    for (p, label) in patterns {
        let proj: f64 = p.iter().zip(&r).map(|(a, b)| a * b).sum::<f64>().abs();
        if proj > best.0 {
            best = (proj, label);
        }
    }
    best.1
}

/// Diagonal similarity D (powers of 2) that equalizes row and column norms of `a`
/// (Parlett–Reinsch, as LAPACK's gebal without the permutation).
fn balance(a: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut d = vec![1.0f64; n];
    for _ in 0..100 {
        let mut done = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += (a[(j, i)] * d[i] / d[j]).abs();
                    r += (a[(i, j)] * d[j] / d[i]).abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let s = c + r;
            while c < r / 2.0 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if (c + r) < 0.95 * s {
                d[i] *= f;
                done = false;
            }
        }
        if done {
            break;
        }
    }
    d
}

/// Eigenvalues and eigenvectors (columns) of the linear A, from faer.
pub fn eigen(model: &Model) -> Result<(Vec<C64>, Vec<Vec<C64>>)> {
    let (a, _) = model.linearize();
    let n = a.nrows();
    // Pressures (Pa) against displacements (m) span 15 decades: balance first (D⁻¹ A D), or the
    // eigenvalue at 0 comes out at ‖A‖ ε ≈ 1e-4 instead of near rounding.
    let scale = balance(&a);
    let mat = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)] * scale[j] / scale[i]);
    let evd = mat.eigen().map_err(|e| KdsError::Convergence {
        region: "eigen-decomposition of the linear A".into(),
        reason: format!("{e:?}"),
    })?;
    let s = evd.S();
    let u = evd.U();
    let values: Vec<C64> = (0..n).map(|i| s.column_vector()[i]).collect();
    let vectors = (0..n)
        .map(|j| (0..n).map(|i| u[(i, j)] * scale[i]).collect())
        .collect();
    Ok((values, vectors))
}

/// Every mode of the linear model (one per complex pair, one per real root), sorted by |λ|.
pub fn eig_modes(model: &Model) -> Result<Vec<Mode>> {
    let (values, vectors) = eigen(model)?;
    let sys = ModalSystem::new(model, Lines::Lumped);
    let nq = model.n_q();
    let mut modes = Vec::new();
    for (lam, vec) in values.iter().zip(&vectors) {
        if lam.im < 0.0 && !is_real(*lam) {
            continue;
        }
        let mut mv = ModeVector {
            q: [ZERO; 11],
            chambers: [ZERO; 4],
            accumulators: [ZERO; 2],
            flows: [ZERO; 4],
        };
        mv.q[..nq].copy_from_slice(&vec[..nq]);
        if model.is_kds() {
            let h = model.hydraulic_offset();
            mv.chambers.copy_from_slice(&vec[h..h + 4]);
            mv.accumulators
                .copy_from_slice(&vec[h + P_A1..h + P_A1 + 2]);
            mv.flows.copy_from_slice(&vec[h + Q_FT..h + Q_FT + 4]);
        }
        modes.push(build_mode(model, *lam, &mv, &sys));
    }
    modes.sort_by(|a, b| a.eigenvalue.norm().total_cmp(&b.eigenvalue.norm()));
    Ok(modes)
}

// ---- root search -----------------------------------------------------------------------------

/// Band and tolerances of the root search.
#[derive(Clone, Copy, Debug)]
pub struct SearchOptions {
    /// Natural-frequency band [f_lo, f_hi] (Hz): the roots with f_lo ≤ |s|/2π ≤ f_hi.
    pub f_lo: f64,
    pub f_hi: f64,
    /// Landscape grid (points per side) for extra seeds.
    pub grid: usize,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            f_lo: 0.0,
            f_hi: 30.0,
            grid: 48,
        }
    }
}

/// A certified set of roots.
#[derive(Clone, Debug)]
pub struct SearchResult {
    /// Every root in the band (both members of each pair), sorted by |s|.
    pub roots: Vec<C64>,
    /// One mode per pair / real root.
    pub modes: Vec<Mode>,
    /// Winding number of det T on the band's contour(s): zeros minus poles.
    pub winding: i64,
    /// Poles of det T inside (2 × the zeros of u(s)).
    pub poles: i64,
    /// Contour radii (rad/s) actually used (inner 0 when f_lo = 0).
    pub radii: (f64, f64),
    pub newton_iterations: usize,
}

fn region_name(opts: &SearchOptions) -> String {
    format!("band {}–{} Hz", opts.f_lo, opts.f_hi)
}

/// Winding number of `phase(s)` (unit complex numbers) around the circle |s| = r, with adaptive
/// refinement wherever the phase turns by more than π/4 between samples.
fn winding<F: Fn(C64) -> Option<C64>>(phase: &F, r: f64, region: &str) -> Result<i64> {
    let point = |t: f64| C64::from_polar(r, t);
    let sample = |t: f64| -> Result<C64> {
        phase(point(t)).ok_or_else(|| KdsError::Convergence {
            region: region.to_string(),
            reason: format!("det T(s) is singular or undefined on the contour |s| = {r:.6e} rad/s"),
        })
    };
    let n0 = 128;
    let mut total = 0.0;
    let mut budget = 200_000usize;
    for k in 0..n0 {
        let (t0, t1) = (
            2.0 * PI * k as f64 / n0 as f64,
            2.0 * PI * (k + 1) as f64 / n0 as f64,
        );
        let mut stack = vec![(t0, sample(t0)?, t1, sample(t1)?, 0u32)];
        while let Some((a, pa, b, pb, depth)) = stack.pop() {
            let d = (pb / pa).arg();
            if d.abs() <= PI / 4.0 || depth >= 40 {
                if depth >= 40 {
                    return Err(KdsError::Convergence {
                        region: region.to_string(),
                        reason: format!("a root lies on the contour |s| = {r:.6e} rad/s"),
                    });
                }
                total += d;
                continue;
            }
            budget = budget.checked_sub(1).ok_or_else(|| KdsError::Convergence {
                region: region.to_string(),
                reason: "argument-principle refinement exceeded its evaluation budget".into(),
            })?;
            let m = 0.5 * (a + b);
            let pm = sample(m)?;
            stack.push((m, pm, b, pb, depth + 1));
            stack.push((a, pa, m, pm, depth + 1));
        }
    }
    let turns = total / (2.0 * PI);
    let n = turns.round();
    if (turns - n).abs() > 0.05 {
        return Err(KdsError::Convergence {
            region: region.to_string(),
            reason: format!("winding number {turns:.3} is not an integer"),
        });
    }
    Ok(n as i64)
}

impl ModalSystem {
    /// Newton on log det T with deflation of the roots already found. None if it diverges.
    fn newton(&self, seed: C64, known: &[C64], iters: &mut usize) -> Option<C64> {
        let mut s = seed;
        if is_real(s) {
            s.im = 0.0;
        }
        for _ in 0..80 {
            *iters += 1;
            let e = self.eval(s);
            if e.log_abs == f64::NEG_INFINITY {
                return Some(s);
            }
            let mut d = e.dlog;
            for r in known {
                d -= ONE / (s - r);
            }
            if !(d.re.is_finite() && d.im.is_finite()) || d == ZERO {
                return None;
            }
            let step = ONE / d;
            s -= step;
            if !(s.re.is_finite() && s.im.is_finite()) {
                return None;
            }
            if step.norm() <= 1e-13 * s.norm() + 1e-14 {
                return Some(s);
            }
        }
        None
    }

    /// Every root of det(sI − Â(s)) with natural frequency in the band, seeded from `seeds`
    /// (e.g. the lumped eigenvalues) and from the minima of log|det| on a grid, certified by
    /// the argument principle.
    pub fn search(
        &self,
        model: &Model,
        seeds: &[C64],
        opts: &SearchOptions,
    ) -> Result<SearchResult> {
        let region = region_name(opts);
        if !(opts.f_lo.is_finite() && opts.f_hi.is_finite())
            || opts.f_lo < 0.0
            || opts.f_hi <= opts.f_lo
        {
            return Err(KdsError::invalid_input(
                "band_hz",
                format!(
                    "must be finite with 0 <= f_lo < f_hi, got ({}, {})",
                    opts.f_lo, opts.f_hi
                ),
            ));
        }
        let (r_lo, r_hi) = (2.0 * PI * opts.f_lo, 2.0 * PI * opts.f_hi);
        let mut iters = 0usize;
        let mut upper: Vec<C64> = Vec::new();
        let same = |a: C64, b: C64| (a - b).norm() <= 1e-7 * (a.norm().max(b.norm())) + 1e-9;
        let add = |root: C64, upper: &mut Vec<C64>| {
            let root = if is_real(root) {
                C64::new(root.re, 0.0)
            } else if root.im < 0.0 {
                root.conj()
            } else {
                root
            };
            if !upper.iter().any(|r| same(*r, root)) {
                upper.push(root);
            }
        };
        // Seeds near the band only; roots well outside are not wanted.
        for &seed in seeds.iter().filter(|s| s.im >= 0.0 || is_real(**s)) {
            if seed.norm() > 1.5 * r_hi + 10.0 || seed.norm() < 0.5 * r_lo {
                continue;
            }
            if let Some(r) = self.newton(seed, &[], &mut iters) {
                add(r, &mut upper);
            }
        }
        let all = |upper: &[C64]| -> Vec<C64> {
            let mut v = Vec::new();
            for r in upper {
                v.push(*r);
                if r.im != 0.0 {
                    v.push(r.conj());
                }
            }
            v
        };
        let in_band = |r: &C64, lo: f64, hi: f64| r.norm() >= lo && r.norm() <= hi;
        let det_phase = |s: C64| {
            let e = self.eval_phase(s);
            e.log_abs.is_finite().then_some(e.phase)
        };
        let pole_phase = |s: C64| {
            let u = self.pole_function(s);
            (u.norm() > 0.0 && u.norm().is_finite()).then(|| u / u.norm())
        };
        // Landscape minima on the upper half of the band's square, deflated Newton from each,
        // then the count; a miss refines the landscape (2×, 4×) before giving up.
        let mut level = 0;
        let (roots, wind, poles, radii) = loop {
            let n = opts.grid.max(8) << level;
            // Lightly damped line modes of the distributed model sit next to poles of Y, where the
            // landscape's minimum hides beside the pole's spike: seed around each pole too.
            if level > 0 && self.has_hydraulics() {
                // ... and around every root found: roots of the two near-identical circuits
                // come in tight clusters, which deflated Newton separates.
                let mut centres = self.poles_near(r_hi, n);
                centres.extend(upper.iter().copied());
                for p in centres {
                    for (k, size) in [1e-5, 1e-3, 1e-2].iter().enumerate() {
                        for q in 0..4 {
                            let angle = PI * (q as f64 / 2.0 + k as f64 / 8.0);
                            let dir = C64::from_polar(size * p.norm().max(1.0), angle);
                            let known = all(&upper);
                            if let Some(r) = self.newton(p + dir, &known, &mut iters) {
                                add(r, &mut upper);
                            }
                        }
                    }
                }
            }
            let grid: Vec<Vec<f64>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| self.log_abs_det(self.grid_point(i, j, n, r_hi)))
                        .collect()
                })
                .collect();
            for i in 1..n - 1 {
                // Row j = 0 is the real axis: its neighbour below is the mirror of the one above
                // (log|det| is symmetric under s → s̄), so real roots get seeds too.
                for j in 0..n - 1 {
                    let minimum = is_grid_minimum(&grid, i, j);
                    if minimum {
                        let known = all(&upper);
                        let seed = self.grid_point(i, j, n, r_hi);
                        if let Some(r) = self.newton(seed, &known, &mut iters) {
                            add(r, &mut upper);
                        }
                    }
                }
            }
            // Radii that keep clear of every root found (a root on the contour breaks the count).
            let roots_all = all(&upper);
            let nudge = |r: f64| {
                let mut r = r;
                for _ in 0..20 {
                    if roots_all
                        .iter()
                        .all(|z| (z.norm() - r).abs() > 1e-6 * r.max(1.0))
                    {
                        break;
                    }
                    r *= 1.0 + 1e-5;
                }
                r
            };
            let (lo, hi) = (if r_lo > 0.0 { nudge(r_lo) } else { 0.0 }, nudge(r_hi));
            let mut wind = winding(&det_phase, hi, &region)?;
            let mut poles = 0;
            if self.has_hydraulics() {
                poles += 2 * winding(&pole_phase, hi, &region)?;
            }
            if lo > 0.0 {
                wind -= winding(&det_phase, lo, &region)?;
                if self.has_hydraulics() {
                    poles -= 2 * winding(&pole_phase, lo, &region)?;
                }
            }
            let mut roots: Vec<C64> = roots_all
                .into_iter()
                .filter(|r| in_band(r, lo, hi))
                .collect();
            roots.sort_by(|a, b| a.norm().total_cmp(&b.norm()).then(a.im.total_cmp(&b.im)));
            let count = wind + poles;
            if count == roots.len() as i64 {
                break (roots, wind, poles, (lo, hi));
            }
            if level == 2 {
                return Err(KdsError::Convergence {
                    region,
                    reason: format!(
                        "the argument principle counts {count} roots (winding {wind} + {poles} \
                         poles) but the search found {} (landscape grids up to {n}×{n})",
                        roots.len()
                    ),
                });
            }
            level += 1;
        };
        let mut modes: Vec<Mode> = roots
            .iter()
            .filter(|r| r.im >= 0.0)
            .map(|r| self.mode_at(model, *r))
            .collect();
        modes.sort_by(|a, b| a.eigenvalue.norm().total_cmp(&b.eigenvalue.norm()));
        Ok(SearchResult {
            roots,
            modes,
            winding: wind,
            poles,
            radii,
            newton_iterations: iters,
        })
    }

    /// Grid over Re ∈ [−r, 0.05 r], Im ∈ [0, r] (the upper half of the band's disk and a margin
    /// to the right, where an unstable root would sit).
    fn grid_point(&self, i: usize, j: usize, n: usize, r: f64) -> C64 {
        let t = |k: usize| k as f64 / (n - 1) as f64;
        C64::new(-r + 1.05 * r * t(i), r * t(j))
    }

    fn eval_phase(&self, s: C64) -> Eval {
        let mut x = [[ZERO; MAX_DIM]; MAX_DIM];
        let mut perm = [0usize; MAX_DIM];
        self.fill(s, &mut x, None);
        let (log_abs, phase) = lu(&mut x, self.dim(), &mut perm);
        Eval {
            log_abs,
            phase,
            dlog: ZERO,
        }
    }

    /// The mode at root s: null vector of X, then the line flows and accumulator pressures.
    pub fn mode_at(&self, model: &Model, s: C64) -> Mode {
        let v = self.null_vector(s);
        let mut mv = ModeVector {
            q: [ZERO; 11],
            chambers: [ZERO; 4],
            accumulators: [ZERO; 2],
            flows: [ZERO; 4],
        };
        mv.q[..self.n_q].copy_from_slice(&v[..self.n_q]);
        if self.has_hydraulics() {
            mv.chambers.copy_from_slice(&v[self.n_q..self.n_q + 4]);
            let (alpha, beta, _, _, gamma) = self.admittance(s);
            for c in 0..2 {
                let (j, k) = (c, c + 2);
                let sum = mv.chambers[j] + mv.chambers[k];
                mv.accumulators[c] = gamma * sum;
                mv.flows[j] = alpha * mv.chambers[j] - beta * sum;
                mv.flows[k] = alpha * mv.chambers[k] - beta * sum;
            }
        }
        build_mode(model, s, &mv, self)
    }
}

/// Lumped eigenvalues as seeds, then the certified search.
pub fn det_search(model: &Model, lines: Lines, opts: &SearchOptions) -> Result<SearchResult> {
    let (seeds, _) = eigen(model)?;
    ModalSystem::new(model, lines).search(model, &seeds, opts)
}

/// The poles of det T for lumped lines (per circuit: L s + R = 0 and C_a s (L s + R) + 2 = 0;
/// each appears twice, once per circuit).
pub fn lumped_poles(model: &Model) -> Vec<C64> {
    if !model.is_kds() {
        return Vec::new();
    }
    let hy = &model.hydraulics;
    let (l, r, ca) = (hy.inertance, hy.resistance, hy.compliance);
    let disc = C64::new(r * r / (l * l) - 8.0 / (l * ca), 0.0).sqrt();
    let mid = C64::new(-r / (2.0 * l), 0.0);
    let one = [C64::new(-r / l, 0.0), mid + disc / 2.0, mid - disc / 2.0];
    one.iter().chain(one.iter()).copied().collect()
}

/// Whether grid[i][j] is no larger than its eight neighbours. Column j = 0 is the real axis:
/// its neighbour below is the mirror of the one above (log|det| is symmetric under s → s̄).
fn is_grid_minimum(grid: &[Vec<f64>], i: usize, j: usize) -> bool {
    let v = grid[i][j];
    (-1i64..=1).all(|di| {
        (-1i64..=1).all(|dj| {
            let jj = (j as i64 + dj).unsigned_abs() as usize;
            (di == 0 && dj == 0) || v <= grid[(i as i64 + di) as usize][jj]
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    fn vkds() -> Model {
        Model::new(Suspension::Kds, Params::paper()).expect("paper preset")
    }
    fn vcs() -> Model {
        Model::new(Suspension::Conventional, Params::paper()).expect("paper preset")
    }

    /// log|det(sI − A₃₂)| by a dense LU of the full matrix, the independent reference.
    fn log_det_full(model: &Model, s: C64) -> f64 {
        let (a, _) = model.linearize();
        let n = a.nrows();
        let mut m = nalgebra::DMatrix::<C64>::from_fn(n, n, |i, j| C64::new(-a[(i, j)], 0.0));
        for i in 0..n {
            m[(i, i)] += s;
        }
        m.lu().determinant().norm().ln()
    }

    #[test]
    fn reduced_determinant_matches_the_full_one_times_the_pole_factor() {
        for model in [vkds(), vcs()] {
            let sys = ModalSystem::new(&model, Lines::Lumped);
            for s in [
                C64::new(-3.0, 40.0),
                C64::new(1.0, 5.0),
                C64::new(-50.0, 300.0),
            ] {
                let mut expect = log_det_full(&model, s);
                if model.is_kds() {
                    for p in lumped_poles(&model) {
                        expect -= (s - p).norm().ln();
                    }
                }
                let got = sys.log_abs_det(s);
                assert!(
                    (got - expect).abs() < 1e-8 * expect.abs().max(1.0),
                    "{got} vs {expect}"
                );
            }
        }
    }

    #[test]
    fn jacobi_derivative_matches_finite_differences() {
        for lines in [Lines::Lumped, Lines::Distributed] {
            let sys = ModalSystem::new(&vkds(), lines);
            let s = C64::new(-2.0, 30.0);
            let h = 1e-4;
            let e = sys.eval(s);
            // d/ds log det: real part from log|det|, along the real direction (Cauchy–Riemann).
            let fd = (sys.log_abs_det(s + h) - sys.log_abs_det(s - h)) / (2.0 * h);
            assert!(
                (e.dlog.re - fd).abs() < 1e-5 * fd.abs().max(1.0),
                "{} vs {fd}",
                e.dlog.re
            );
            let fd_im = (sys.log_abs_det(s + C64::new(0.0, h))
                - sys.log_abs_det(s - C64::new(0.0, h)))
                / (2.0 * h);
            assert!((-e.dlog.im - fd_im).abs() < 1e-5 * fd_im.abs().max(1.0));
        }
    }

    #[test]
    fn det_roots_equal_eigenvalues_and_are_certified() {
        for model in [vkds(), vcs()] {
            let res =
                det_search(&model, Lines::Lumped, &SearchOptions::default()).expect("certified");
            let (eig, _) = eigen(&model).expect("eig");
            let want: Vec<C64> = eig
                .into_iter()
                .filter(|l| l.norm() <= 2.0 * PI * 30.0)
                .collect();
            assert_eq!(res.roots.len(), want.len());
            for r in &res.roots {
                let best = want
                    .iter()
                    .map(|l| (l - r).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(best <= 1e-8 * r.norm().max(1.0), "root {r} off by {best}");
            }
        }
    }

    #[test]
    fn lumped_pole_function_vanishes_at_the_closed_form_poles() {
        let model = vkds();
        let sys = ModalSystem::new(&model, Lines::Lumped);
        let scale = sys.pole_function(C64::new(0.0, 0.0)).norm();
        for p in lumped_poles(&model) {
            assert!(sys.pole_function(p).norm() < 1e-9 * scale);
        }
    }

    #[test]
    fn distributed_tends_to_lumped_for_short_lines() {
        let mut p = Params::paper();
        p.l_p = 0.01;
        let model = Model::new(Suspension::Kds, p).expect("valid");
        let lumped = ModalSystem::new(&model, Lines::Lumped);
        let dist = ModalSystem::new(&model, Lines::Distributed);
        for s in [C64::new(-3.0, 40.0), C64::new(-20.0, 120.0)] {
            let (a, b) = (lumped.log_abs_det(s), dist.log_abs_det(s));
            assert!((a - b).abs() < 1e-2, "{a} vs {b}");
        }
    }

    #[test]
    fn bad_band_is_an_input_error() {
        let model = vcs();
        for (lo, hi) in [(0.0, 0.0), (-1.0, 5.0), (5.0, 2.0), (0.0, f64::NAN)] {
            let opts = SearchOptions {
                f_lo: lo,
                f_hi: hi,
                ..SearchOptions::default()
            };
            assert!(matches!(
                det_search(&model, Lines::Lumped, &opts),
                Err(KdsError::InvalidInput { .. })
            ));
        }
    }
}

#[cfg(test)]
mod certificate_tests {
    use super::*;
    use crate::params::Params;

    #[test]
    fn without_eigenvalue_seeds_the_landscape_and_pole_seeds_still_certify() {
        let model = Model::new(Suspension::Kds, Params::paper()).expect("paper preset");
        let sys = ModalSystem::new(&model, Lines::Lumped);
        let opts = SearchOptions {
            grid: 16,
            ..SearchOptions::default()
        };
        let res = sys.search(&model, &[], &opts).expect("certified");
        let (eig, _) = eigen(&model).expect("eig");
        let inside = eig.iter().filter(|l| l.norm() <= 2.0 * PI * 30.0).count();
        assert_eq!(res.roots.len(), inside);
    }
}
