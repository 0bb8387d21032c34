//! The characteristic matrix T(s) = sI − Â(s) of MODEL.md §4 and its determinant.
//!
//! Evaluation. The 26×26 T(s) (14×14 for the VCS) is never formed: the column operation
//! "velocity column += s · position column" removes the q̇ block exactly (T is
//! [[sI, −I, 0], [M⁻¹K, sI + M⁻¹C, −M⁻¹G], [0, −ẼS, sI + Ẽ(Y + H_l)]]), leaving
//!
//! ```text
//!   det T(s) = det(M⁻¹) det(Ẽ) det X(s),   X(s) = [[ s²M + sC + K,  −G              ],
//!                                                  [ −s S,          sV_c0/E + Y(s) + H_l ]]
//! ```
//!
//! (n_q + 4 = 15 unknowns, 7 for the VCS), LU-factorized on the stack. Jacobi's formula
//! d/ds log det T = tr(X⁻¹ X′) gives the Newton step of the root search.
//!
//! Poles. Y(s) of one circuit is (d/b) I₂ − J₂ / u(s) with u = b w, w = 2a + b C_a s, where
//! [a b; c d] is the transmission matrix chamber → accumulator of one line (valve included).
//! det T has a simple pole (per circuit) at every zero of u; for lumped lines
//! u = (Ls + R)(2 + (Ls + R) C_a s), i.e. the poles 2 y_p + y_a = 0 and L s + R = 0.
//!
//! The entire function F(s) = det T(s) · u(s)². On the sum and difference of a circuit's two
//! chambers Y acts as α − 2β = (2c + d C_a s)/w and α = d/b (a d − b c = 1), so multiplying the
//! sum row by w and the difference row by b leaves a matrix X̃(s) without poles, and
//! det X̃ = 4 u² det X. Every evaluation factorizes X̃: F is finite at the poles of Y (a root
//! of F may sit on one: the lossless line's s = 0), its zeros are the eigenvalues of the 32×32
//! A for lumped lines (F = det(sI − A₃₂) · const) and the winding of F on a contour counts the
//! roots inside; det T = F / u² is recovered for `log_abs_det` and the landscape.
//!
//! Scaling. The pressure columns are scaled by σ = √(k_t Z), Z = |R + L ω_t| the line's
//! impedance at the wheel-hop frequency ω_t = √(k_t/m_u) (positive even for lossless lines), and
//! the transformed rows so that pivots compare like with like; every constant factor is added
//! back, so `log_abs_det` is log|det T(s)| of the 26×26 matrix itself.

use super::pole_zero::PoleZero;
use crate::error::{KdsError, Result};
use crate::model::{Model, N_CHAMBERS, WHEEL};
use nalgebra::DMatrix;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// Largest size of X(s): 11 mechanical coordinates + 4 chamber pressures.
pub const MAX_DIM: usize = 15;
type Mat = [[C64; MAX_DIM]; MAX_DIM];
pub(super) const ZERO: C64 = C64 { re: 0.0, im: 0.0 };
pub(super) const ONE: C64 = C64 { re: 1.0, im: 0.0 };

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
    /// Every line model, in the order of [`Lines::NAMES`].
    pub const ALL: [Lines; 2] = [Lines::Lumped, Lines::Distributed];
    /// The names `parse` accepts (exported to Python as `LINE_MODELS`).
    pub const NAMES: [&'static str; 2] = ["lumped", "distributed"];

    /// The model's name, as `parse` accepts it.
    pub fn name(self) -> &'static str {
        match self {
            Lines::Lumped => "lumped",
            Lines::Distributed => "distributed",
        }
    }

    /// The line model called `name`.
    pub fn parse(name: &str) -> Result<Self> {
        Lines::ALL
            .into_iter()
            .find(|l| l.name() == name)
            .ok_or_else(|| {
                KdsError::invalid_input(
                    "lines",
                    format!("must be 'lumped' or 'distributed', got '{name}'"),
                )
            })
    }
}

/// Transmission matrix [P_c; Q_c] = [[a, b], [c, d]] [P_acc; Q_acc] of one line and its
/// derivatives in s.
#[derive(Clone, Copy, Debug)]
struct TwoPort {
    a: C64,
    b: C64,
    c: C64,
    d: C64,
    da: C64,
    db: C64,
    dc: C64,
    dd: C64,
}

/// One circuit at s, pole-free: the difference row's factor b and entry d, the sum row's
/// factor w = 2a + b C_a s and entry w (α − 2β) = 2c + d C_a s, each with its s-derivative.
#[derive(Clone, Copy, Debug)]
struct Circuit {
    b: C64,
    d: C64,
    w: C64,
    y_sum: C64,
    db: C64,
    dd: C64,
    dw: C64,
    dy_sum: C64,
}

/// The circuit admittance Y = α I₂ − β J₂ of one circuit at s and the accumulator transfer
/// P_acc = γ (P_j + P_k).
#[derive(Clone, Copy, Debug)]
pub(super) struct Admittance {
    pub alpha: C64,
    pub beta: C64,
    pub gamma: C64,
}

/// The matrices of X(s), copied out of the model once.
#[derive(Clone, Debug)]
pub struct ModalSystem {
    pub(super) n_q: usize,
    n_p: usize,
    lines: Lines,
    mass: [f64; 11],
    damping: [[f64; 11]; 11],
    stiffness: [[f64; 11]; 11],
    /// G (n_q × 4) and S (4 × n_q) of the model.
    g: [[f64; 4]; 11],
    s: [[f64; 11]; 4],
    leak: [[f64; 4]; 4],
    /// V_c0/E (m³/Pa), C_a (m³/Pa) and L (Pa s²/m³): the fluid's share of a mode's energy.
    pub(super) chamber_compliance: f64,
    pub(super) acc_compliance: f64,
    pub(super) inertance: f64,
    resistance: f64,
    valve_resistance: f64,
    /// Per unit length: series inertance ρ/A_p, series resistance R_p/l_p, shunt compliance A_p/E.
    line_length: f64,
    unit_inertance: f64,
    unit_resistance: f64,
    unit_compliance: f64,
    /// Pressure-column scaling σ, the scalings of the difference and sum rows of X̃, and log of
    /// the constant factor of F = det T u² over det X̃.
    sigma: f64,
    diff_row_scale: f64,
    sum_row_scale: f64,
    log_scale: f64,
    /// det T from the eigenvalues and poles, when attached ([`ModalSystem::with_pole_zero`]).
    pole_zero: Option<PoleZero>,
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
                for (r, a) in row[k + 1..n].iter_mut().zip(&row_k[k + 1..n]) {
                    *r -= f * a;
                }
            }
        }
    }
    (log_abs, phase)
}

/// Solve (LU) x = P b in place, for the factors of `lu`.
fn lu_solve(m: &Mat, n: usize, perm: &[usize; MAX_DIM], b: &[C64; MAX_DIM]) -> [C64; MAX_DIM] {
    let mut x = [ZERO; MAX_DIM];
    for (xi, &p) in x.iter_mut().zip(perm).take(n) {
        *xi = b[p];
    }
    for i in 0..n {
        let acc = (0..i).fold(x[i], |acc, j| acc - m[i][j] * x[j]);
        x[i] = acc;
    }
    for i in (0..n).rev() {
        let acc = (i + 1..n).fold(x[i], |acc, j| acc - m[i][j] * x[j]);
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
    /// X(s) of `model` with the line model `lines`.
    pub fn new(model: &Model, lines: Lines) -> Self {
        let n_q = model.n_q();
        let mut sys = ModalSystem {
            n_q,
            n_p: 0,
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
            diff_row_scale: 1.0,
            sum_row_scale: 1.0,
            log_scale: 0.0,
            pole_zero: None,
        };
        let (m, c, k) = (
            model.mass_matrix(),
            model.damping_matrix(),
            model.stiffness_matrix(),
        );
        for i in 0..n_q {
            sys.mass[i] = m[(i, i)];
            sys.log_scale -= m[(i, i)].ln();
            for j in 0..n_q {
                sys.damping[i][j] = c[(i, j)];
                sys.stiffness[i][j] = k[(i, j)];
            }
        }
        if model.is_kds() {
            sys.set_hydraulics(model);
        }
        sys
    }

    /// The same system, with log|det T| taken from the eigenvalues of A and the poles of Y
    /// when that is exact and well conditioned (lumped lines; see [`PoleZero`]): for many
    /// points (a landscape), where the one eigen-decomposition pays. Everything else (F, its
    /// phase and derivative, the search) stays on the LU.
    pub fn with_pole_zero(mut self, model: &Model) -> Self {
        self.pole_zero = PoleZero::new(model, &self, self.lines);
        self
    }

    /// Whether log|det T| comes from the eigenvalues and poles (else from the LU).
    pub fn uses_pole_zero(&self) -> bool {
        self.pole_zero.is_some()
    }

    /// Copy the hydraulic blocks (G, S, H_l), the line and accumulator constants and the
    /// pressure scaling out of a KDS model.
    fn set_hydraulics(&mut self, model: &Model) {
        let (g, s, h) = (
            model.pressure_force_matrix(),
            model.volume_rate_matrix(),
            model.leakage_matrix(),
        );
        let (hy, p) = (&model.hydraulics, &model.params);
        self.n_p = N_CHAMBERS;
        for i in 0..self.n_q {
            for j in 0..N_CHAMBERS {
                self.g[i][j] = g[(i, j)];
                self.s[j][i] = s[(j, i)];
            }
        }
        for (i, row) in self.leak.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = h[(i, j)];
            }
        }
        self.chamber_compliance = hy.chamber_volume / hy.bulk_modulus;
        self.acc_compliance = hy.compliance;
        self.inertance = hy.inertance;
        self.resistance = hy.resistance;
        self.valve_resistance = hy.resistance - hy.pipe_resistance;
        let area = PI * p.d_p * p.d_p / 4.0;
        self.line_length = p.l_p;
        self.unit_inertance = p.rho / area;
        self.unit_resistance = hy.pipe_resistance / p.l_p;
        self.unit_compliance = area / hy.bulk_modulus;
        // The line impedance at the wheel-hop frequency: the resistance alone is 0 for lossless
        // lines (R_v = μ = 0), which made σ = 0 and every X singular.
        let wheel_hop = (model.tyre_rate / self.mass[WHEEL]).sqrt();
        let impedance = hy.resistance.hypot(hy.inertance * wheel_hop);
        self.sigma = (model.tyre_rate * impedance).sqrt();
        // The difference row carries b ≈ Z, the sum row w ≈ 2 at low frequency.
        self.diff_row_scale = self.sigma / impedance;
        self.sum_row_scale = self.sigma / 2.0;
        let circuits = (self.n_p / 2) as f64;
        self.log_scale -= self.n_p as f64 * (self.chamber_compliance.ln() + self.sigma.ln())
            + circuits * (self.diff_row_scale.ln() + self.sum_row_scale.ln())
            + 4f64.ln();
    }

    /// Size of X(s): n_q + 4 (KDS) or n_q.
    pub fn dim(&self) -> usize {
        self.n_q + self.n_p
    }

    /// Whether the vehicle has the KDS circuits (and so Y(s) and its poles).
    pub fn has_hydraulics(&self) -> bool {
        self.n_p > 0
    }

    fn two_port(&self, s: C64) -> TwoPort {
        match self.lines {
            Lines::Lumped => TwoPort {
                a: ONE,
                b: self.inertance * s + self.resistance,
                c: ZERO,
                d: ONE,
                da: ZERO,
                db: C64::new(self.inertance, 0.0),
                dc: ZERO,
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
                    c: ys,
                    d: ch,
                    da: dch * dg + rv * dys,
                    db: dzs + rv * dch * dg,
                    dc: dys,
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
    pub(super) fn pole_function_and_derivative(&self, s: C64) -> (C64, C64) {
        let t = self.two_port(s);
        let ca = self.acc_compliance;
        let w = 2.0 * t.a + t.b * ca * s;
        let dw = 2.0 * t.da + t.db * ca * s + t.b * ca;
        (t.b * w, t.db * w + t.b * dw)
    }

    /// One circuit's pole-free row factors and entries at s.
    fn circuit(&self, s: C64) -> Circuit {
        let t = self.two_port(s);
        let ca = self.acc_compliance;
        Circuit {
            b: t.b,
            d: t.d,
            w: 2.0 * t.a + t.b * ca * s,
            y_sum: 2.0 * t.c + t.d * ca * s,
            db: t.db,
            dd: t.dd,
            dw: 2.0 * t.da + t.db * ca * s + t.b * ca,
            dy_sum: 2.0 * t.dc + t.dd * ca * s + t.d * ca,
        }
    }

    /// One circuit's admittance at s, with the accumulator transfer.
    pub(super) fn admittance(&self, s: C64) -> Admittance {
        let t = self.two_port(s);
        let w = 2.0 * t.a + t.b * self.acc_compliance * s;
        Admittance {
            alpha: t.d / t.b,
            beta: ONE / (t.b * w),
            gamma: ONE / w,
        }
    }

    /// Fill the scaled X̃(s) (and X̃'(s) when `deriv`) into the leading dim×dim blocks.
    fn fill(&self, s: C64, x: &mut Mat, dx: Option<&mut Mat>) {
        let nq = self.n_q;
        let s2 = s * s;
        for (i, row) in x.iter_mut().enumerate().take(nq) {
            let coefficients = self.damping[i].iter().zip(&self.stiffness[i]);
            for (v, (c, k)) in row.iter_mut().zip(coefficients).take(nq) {
                *v = s * c + k;
            }
            row[i] += s2 * self.mass[i];
        }
        let circuit = self.has_hydraulics().then(|| self.circuit(s));
        if let Some(c) = &circuit {
            self.fill_hydraulic(s, c, x, false);
        }
        if let Some(d) = dx {
            for (i, row) in d.iter_mut().enumerate().take(nq) {
                for (v, c) in row.iter_mut().zip(&self.damping[i]).take(nq) {
                    *v = C64::new(*c, 0.0);
                }
                row[i] += 2.0 * s * self.mass[i];
            }
            if let Some(c) = &circuit {
                self.fill_hydraulic(s, c, d, true);
            }
        }
    }

    /// The hydraulic blocks of X̃(s) (or of X̃'(s) when `deriv`): the columns −G σ, and per
    /// circuit (chambers k, k + 2) the sum row × w and the difference row × b of the pressure
    /// rows [−s S, s V_c0/E + Y + H_l], scaled.
    fn fill_hydraulic(&self, s: C64, c: &Circuit, x: &mut Mat, deriv: bool) {
        let (nq, np, sig) = (self.n_q, self.n_p, self.sigma);
        for (row, g) in x.iter_mut().zip(&self.g).take(nq) {
            for (v, g) in row[nq..nq + np].iter_mut().zip(g) {
                *v = if deriv { ZERO } else { C64::new(-g * sig, 0.0) };
            }
        }
        for k in 0..np / 2 {
            // (row, signs on chambers k and k + 2, factor, its entry on the circuit, row scale)
            let rows = [
                (k, 1.0, c.w, c.dw, c.y_sum, c.dy_sum, self.sum_row_scale),
                (k + 2, -1.0, c.b, c.db, c.d, c.dd, self.diff_row_scale),
            ];
            for (r, sign, f, df, y, dy, scale) in rows {
                let combine = |m_k: f64, m_k2: f64| m_k + sign * m_k2;
                let row = &mut x[nq + r];
                for (j, v) in row[..nq].iter_mut().enumerate() {
                    let s_j = combine(self.s[k][j], self.s[k + 2][j]) * scale;
                    *v = -s_j * if deriv { df * s + f } else { f * s };
                }
                for j in 0..np {
                    let leak = combine(self.leak[k][j], self.leak[k + 2][j]);
                    let on_circuit = if j == k {
                        1.0
                    } else if j == k + 2 {
                        sign
                    } else {
                        0.0
                    };
                    let cc = self.chamber_compliance;
                    let e = if deriv {
                        df * leak + on_circuit * (df * s * cc + f * cc + dy)
                    } else {
                        f * leak + on_circuit * (f * s * cc + y)
                    };
                    row[nq + j] = e * (scale * sig);
                }
            }
        }
    }

    /// LU of X̃(s): log|F|, its phase, and d/ds log F = tr(X̃⁻¹ X̃') when `deriv`.
    fn factor(&self, s: C64, deriv: bool) -> Eval {
        let n = self.dim();
        let mut x = [[ZERO; MAX_DIM]; MAX_DIM];
        let mut perm = [0usize; MAX_DIM];
        let mut trace = ZERO;
        if deriv {
            let mut dx = [[ZERO; MAX_DIM]; MAX_DIM];
            self.fill(s, &mut x, Some(&mut dx));
            let (log_abs, phase) = lu(&mut x, n, &mut perm);
            if log_abs.is_finite() {
                // tr(X̃⁻¹ X̃') column by column: entry j of X̃⁻¹ (column j of X̃').
                trace = (0..n).fold(ZERO, |acc, j| {
                    let col: [C64; MAX_DIM] = std::array::from_fn(|i| dx[i][j]);
                    acc + lu_solve(&x, n, &perm, &col)[j]
                });
            }
            return Eval {
                log_abs: log_abs + self.log_scale,
                phase,
                dlog: trace,
            };
        }
        self.fill(s, &mut x, None);
        let (log_abs, phase) = lu(&mut x, n, &mut perm);
        Eval {
            log_abs: log_abs + self.log_scale,
            phase,
            dlog: trace,
        }
    }

    /// F(s) = det T(s) u(s)², entire: log|F| (−∞ at an exact root), its phase and d/ds log F.
    /// Its zeros are the roots the search finds (for lumped lines: the eigenvalues of A).
    pub fn eval_entire(&self, s: C64) -> Eval {
        self.factor(s, true)
    }

    /// log|F| and its phase, without the derivative (the argument principle's samples).
    pub fn eval_entire_phase(&self, s: C64) -> Eval {
        self.factor(s, false)
    }

    /// det T = F / u² from F (log|det T| = +∞ at a pole of Y).
    fn divide_poles(&self, s: C64, f: Eval, deriv: bool) -> Eval {
        if !self.has_hydraulics() {
            return f;
        }
        let (u, du) = self.pole_function_and_derivative(s);
        if u == ZERO {
            let inf = f64::INFINITY;
            return Eval {
                log_abs: inf,
                phase: ONE,
                dlog: C64::new(inf, inf),
            };
        }
        let unit = u / u.norm();
        Eval {
            log_abs: f.log_abs - 2.0 * u.norm().ln(),
            phase: f.phase / (unit * unit),
            dlog: if deriv { f.dlog - 2.0 * du / u } else { ZERO },
        }
    }

    /// log|det(sI − Â(s))| (−∞ at an exact root, +∞ at a pole of Y).
    pub fn log_abs_det(&self, s: C64) -> f64 {
        match &self.pole_zero {
            Some(factored) => factored.log_abs_det(s),
            None => self.eval_phase(s).log_abs,
        }
    }

    /// log|det T| and its phase, without the derivative.
    pub fn eval_phase(&self, s: C64) -> Eval {
        self.divide_poles(s, self.factor(s, false), false)
    }

    /// log|det T|, its phase and d/ds log det T = tr(T⁻¹ T') (Jacobi's formula, on X̃, less
    /// 2 u'/u).
    pub fn eval(&self, s: C64) -> Eval {
        self.divide_poles(s, self.factor(s, true), true)
    }

    /// Null vector [q; p] of X at a root s (one step of inverse iteration), p in Pa.
    pub(super) fn null_vector(&self, s: C64) -> [C64; MAX_DIM] {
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
        self.unscale(&mut v);
        v
    }

    /// Pressures back in Pa, after the largest component was scaled to 1.
    fn unscale(&self, v: &mut [C64; MAX_DIM]) {
        for c in v.iter_mut().take(self.dim()).skip(self.n_q) {
            *c *= self.sigma;
        }
    }

    /// `m` independent null vectors of X̃ at a root of multiplicity m (the right singular
    /// vectors of the m smallest singular values); the one of [`ModalSystem::null_vector`] for
    /// a simple root when it is finite.
    pub(super) fn null_vectors(&self, s: C64, m: usize) -> Vec<[C64; MAX_DIM]> {
        let n = self.dim();
        if m <= 1 {
            let v = self.null_vector(s);
            // Inverse iteration overflows on an exactly singular pivot: then the SVD's vector.
            if v.iter()
                .take(n)
                .all(|c| c.re.is_finite() && c.im.is_finite())
            {
                return vec![v];
            }
        }
        let mut x = [[ZERO; MAX_DIM]; MAX_DIM];
        self.fill(s, &mut x, None);
        let svd = DMatrix::from_fn(n, n, |i, j| x[i][j]).svd(false, true);
        let Some(v_t) = svd.v_t else {
            return vec![self.null_vector(s); m.max(1)];
        };
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
        order
            .into_iter()
            .take(m.clamp(1, n))
            .map(|k| {
                let mut v = [ZERO; MAX_DIM];
                for (j, c) in v.iter_mut().enumerate().take(n) {
                    *c = v_t[(k, j)].conj();
                }
                let big = v.iter().map(|c| c.norm()).fold(0.0, f64::max);
                for c in v.iter_mut().take(n) {
                    *c /= big;
                }
                self.unscale(&mut v);
                v
            })
            .collect()
    }

    /// The line flows (chamber → line) of a mode [q; p] at s, from each chamber's continuity
    /// V_c0/E s p = S s q − H_l p − Q: valid at a pole of Y as well.
    pub(super) fn line_flows(&self, s: C64, q: &[C64], p: &[C64; 4]) -> [C64; 4] {
        std::array::from_fn(|i| {
            let displaced: C64 = self.s[i].iter().zip(q).map(|(a, b)| *a * b).sum();
            let leaked: C64 = self.leak[i].iter().zip(p).map(|(a, b)| *a * b).sum();
            s * displaced - s * self.chamber_compliance * p[i] - leaked
        })
    }
}

/// The paper's Â(s) itself (26×26 for the VKDS: the linear A without the line flows and
/// accumulator pressures, whose effect is the chamber admittance Y(s) of `lines`; the 14×14 A
/// for the VCS). For checks and for users; the search never forms it.
pub fn a_hat(model: &Model, lines: Lines, s: C64) -> DMatrix<C64> {
    let (a, _) = model.linearize();
    if !model.is_kds() {
        return a.map(|v| C64::new(v, 0.0));
    }
    let h = model.hydraulic_offset();
    let n = h + N_CHAMBERS;
    let mut out = DMatrix::from_fn(n, n, |i, j| C64::new(a[(i, j)], 0.0));
    // A's pressure block is −Ẽ H_l; Â's is −Ẽ (Y(s) + H_l).
    let stiff = model.hydraulics.bulk_modulus / model.hydraulics.chamber_volume;
    let y = ModalSystem::new(model, lines).admittance(s);
    for i in 0..N_CHAMBERS {
        for j in 0..N_CHAMBERS {
            let mut v = ZERO;
            if i % 2 == j % 2 {
                v -= y.beta;
            }
            if i == j {
                v += y.alpha;
            }
            out[(h + i, h + j)] -= stiff * v;
        }
    }
    out
}

/// The poles of det T for lumped lines (per circuit: L s + R = 0 and C_a s (L s + R) + 2 = 0;
/// each appears twice, once per circuit).
pub fn lumped_poles(model: &Model) -> Vec<C64> {
    if !model.is_kds() {
        return Vec::new();
    }
    let hy = &model.hydraulics;
    let (l, r, ca) = (hy.inertance, hy.resistance, hy.compliance);
    // s² + (R/L) s + 2/(L C_a) = 0: the root of larger magnitude by the formula, the other by
    // Vieta (product 2/(L C_a)), so a strongly overdamped pair loses no digits to cancellation.
    let disc = C64::new(r * r / (l * l) - 8.0 / (l * ca), 0.0).sqrt();
    let far = C64::new(-r / (2.0 * l), 0.0) - disc / 2.0;
    let near = if far == ZERO {
        ZERO
    } else {
        C64::new(2.0 / (l * ca), 0.0) / far
    };
    let one = [C64::new(-r / l, 0.0), near, far];
    one.iter().chain(one.iter()).copied().collect()
}
