//! Modes (MODEL.md §4): eigen-decomposition of the linear A, the mode at a root of det T, and
//! what each mode is — its shape on the seven mechanical coordinates, its stored-energy shares
//! and its label.

use super::characteristic::{Lines, ModalSystem, ONE, ZERO};
use crate::error::{KdsError, Result};
use crate::linear::balance;
use crate::model::{Model, BETA, P_A1, Q_FT, WHEEL};
use crate::params::Suspension;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// The coordinates of a mode shape (m, rad, rad, m, m, m, m): the first seven of the model's
/// mechanical coordinates.
pub const SHAPE_DOFS: [&str; 7] = {
    let q = crate::model::Q_NAMES;
    [q[0], q[1], q[2], q[3], q[4], q[5], q[6]]
};
/// The same coordinates as the paper's Table 1 prints them.
pub const SHAPE_SYMBOLS: [&str; 7] = ["z_s", "θ", "φ", "z_A", "z_B", "z_C", "z_D"];

/// |λ| (1/s) below which a root is the exact zero of fluid-volume conservation.
pub const ZERO_ROOT: f64 = 1e-9;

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
    /// Every label, in the order of [`ModeLabel::NAMES`].
    pub const ALL: [ModeLabel; 9] = [
        ModeLabel::Bounce,
        ModeLabel::Pitch,
        ModeLabel::Roll,
        ModeLabel::HopSync,
        ModeLabel::HopFrontRear,
        ModeLabel::HopLeftRight,
        ModeLabel::HopWarp,
        ModeLabel::Hydraulic,
        ModeLabel::NonOscillatory,
    ];
    /// The label names (exported to Python as `MODE_LABELS`).
    pub const NAMES: [&'static str; 9] = [
        "bounce",
        "pitch",
        "roll",
        "hop-sync",
        "hop-front-rear",
        "hop-left-right",
        "hop-warp",
        "hydraulic",
        "non-oscillatory",
    ];

    /// The label's name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The label called `name`.
    pub fn parse(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|l| l.name() == name)
            .ok_or_else(|| {
                KdsError::invalid_input(
                    "label",
                    format!("must be one of {}, got '{name}'", Self::NAMES.join(", ")),
                )
            })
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

impl EnergyShares {
    /// The names of the four shares, in the order of [`EnergyShares::values`].
    pub const NAMES: [&'static str; 4] = ["body", "wheels", "bars", "fluid"];

    /// The shares in the order of [`EnergyShares::NAMES`].
    pub fn values(&self) -> [f64; 4] {
        [self.body, self.wheels, self.bars, self.fluid]
    }

    /// The shares from values in the order of [`EnergyShares::NAMES`].
    pub fn from_values([body, wheels, bars, fluid]: [f64; 4]) -> Self {
        EnergyShares {
            body,
            wheels,
            bars,
            fluid,
        }
    }
}

/// One mode: a complex pair (its upper member) or a real root.
#[derive(Clone, Debug)]
pub struct Mode {
    /// λ, with Im λ ≥ 0 (the upper member of a pair).
    pub eigenvalue: C64,
    pub frequency_hz: f64,
    /// −Re λ / |λ|; 1 for λ = 0 (the limit of a decaying real root: finite, as every number
    /// a mode reports).
    pub damping_ratio: f64,
    /// On [z_s, θ, φ, z_A, z_B, z_C, z_D], 1 at the largest-magnitude entry.
    pub shape: [C64; 7],
    pub label: ModeLabel,
    pub energy: EnergyShares,
}

impl Mode {
    /// The mode with eigenvalue λ: natural frequency |λ|/2π and damping ratio −Re λ/|λ| follow.
    pub fn new(eigenvalue: C64, shape: [C64; 7], label: ModeLabel, energy: EnergyShares) -> Self {
        let norm = eigenvalue.norm();
        Mode {
            eigenvalue,
            frequency_hz: norm / (2.0 * PI),
            damping_ratio: if norm > 0.0 {
                -eigenvalue.re / norm
            } else {
                1.0
            },
            shape,
            label,
            energy,
        }
    }

    /// This mode's shape, label and energy shares at another eigenvalue (the paper method's
    /// Nelder–Mead roots carry the matching certified mode's).
    pub fn with_eigenvalue(&self, eigenvalue: C64) -> Self {
        Mode::new(eigenvalue, self.shape, self.label, self.energy)
    }

    /// True for a complex pair.
    pub fn is_oscillatory(&self) -> bool {
        self.label != ModeLabel::NonOscillatory
    }
}

/// The amplitudes of one mode: q (n_q), chamber gauge pressures, accumulator pressures, line flows.
struct ModeVector {
    q: [C64; 11],
    chambers: [C64; 4],
    accumulators: [C64; 2],
    flows: [C64; 4],
}

impl ModeVector {
    fn zero() -> Self {
        ModeVector {
            q: [ZERO; 11],
            chambers: [ZERO; 4],
            accumulators: [ZERO; 2],
            flows: [ZERO; 4],
        }
    }
}

/// A root is real when its imaginary part is at rounding level.
pub(super) fn is_real(s: C64) -> bool {
    s.im.abs() <= 1e-9 * s.norm() || s.im == 0.0
}

/// The mode at root s of det T: null vector of X, then the line flows and accumulator pressures.
pub fn mode_at(sys: &ModalSystem, model: &Model, s: C64) -> Mode {
    modes_at(sys, model, s, 1).remove(0)
}

/// The `m` modes at a root of multiplicity m (one per independent null vector of X).
pub fn modes_at(sys: &ModalSystem, model: &Model, s: C64, m: usize) -> Vec<Mode> {
    let nq = sys.n_q;
    sys.null_vectors(s, m)
        .iter()
        .map(|v| {
            let mut mv = ModeVector::zero();
            mv.q[..nq].copy_from_slice(&v[..nq]);
            if sys.has_hydraulics() {
                mv.chambers.copy_from_slice(&v[nq..nq + 4]);
                mv.flows = sys.line_flows(s, &mv.q[..nq], &mv.chambers);
                let gamma = sys.admittance(s).gamma;
                for c in 0..2 {
                    let sum = mv.chambers[c] + mv.chambers[c + 2];
                    // γ = 1/w is infinite only at a pole of the accumulator node itself.
                    mv.accumulators[c] = if gamma.is_finite() { gamma * sum } else { ZERO };
                }
            }
            build_mode(model, s, &mv, sys)
        })
        .collect()
}

/// Kinetic energy ½ m_j |λ q_j|² of each mechanical coordinate.
fn kinetic(model: &Model, lam: C64, q: &[C64]) -> Vec<f64> {
    let m = model.mass_matrix();
    q.iter()
        .enumerate()
        .map(|(j, x)| 0.5 * m[(j, j)] * (lam * x).norm_sqr())
        .collect()
}

/// The stored-energy shares of a mode (normalized to sum 1 when the total is positive).
fn energy_shares(model: &Model, v: &ModeVector, kin: &[f64], sys: &ModalSystem) -> EnergyShares {
    let q = &v.q[..model.n_q()];
    let delta: [C64; 4] = std::array::from_fn(|i| {
        q[WHEEL + i] - (q[0] + model.station_x[i] * q[1] + model.station_y[i] * q[2])
    });
    let mut e = EnergyShares {
        body: kin[0] + kin[1] + kin[2],
        ..EnergyShares::default()
    };
    for (i, d) in delta.iter().enumerate() {
        e.body += 0.5 * model.spring_rate[i] * d.norm_sqr();
        e.wheels += kin[WHEEL + i] + 0.5 * model.tyre_rate * q[WHEEL + i].norm_sqr();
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
                e.bars += kin[BETA + i]
                    + 0.5 * model.half_bar_stiffness[i] * (d / l_1 - q[BETA + i]).norm_sqr();
            }
            let sum_sq = |z: &[C64]| z.iter().map(|p| p.norm_sqr()).sum::<f64>();
            e.fluid = 0.5 * sys.chamber_compliance * sum_sq(&v.chambers)
                + 0.5 * sys.acc_compliance * sum_sq(&v.accumulators)
                + 0.5 * sys.inertance * sum_sq(&v.flows);
        }
    }
    let total = e.body + e.wheels + e.bars + e.fluid;
    if total > 0.0 && total.is_finite() {
        e.body /= total;
        e.wheels /= total;
        e.bars /= total;
        e.fluid /= total;
    }
    e
}

/// The first seven coordinates, divided by the first entry within 1e-6 of the largest: ties
/// (z_C = −z_D ...) are common and two methods must pick the same entry.
fn normalized_shape(q: &[C64]) -> [C64; 7] {
    let mut shape: [C64; 7] = std::array::from_fn(|j| q[j]);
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
    shape
}

/// The label of a mode from its root, energy shares and kinetic energies.
fn label_of(real: bool, e: &EnergyShares, kin: &[f64], wheels: &[C64]) -> ModeLabel {
    if real {
        ModeLabel::NonOscillatory
    } else if e.bars + e.fluid > 0.5 {
        ModeLabel::Hydraulic
    } else if kin[0] + kin[1] + kin[2] >= (0..4).map(|i| kin[WHEEL + i]).sum::<f64>() {
        // Body modes by the largest kinetic energy: θ, φ weighted by their inertia (lever arm).
        if kin[0] >= kin[1] && kin[0] >= kin[2] {
            ModeLabel::Bounce
        } else if kin[1] >= kin[2] {
            ModeLabel::Pitch
        } else {
            ModeLabel::Roll
        }
    } else {
        wheel_pattern(wheels)
    }
}

fn build_mode(model: &Model, lam: C64, v: &ModeVector, sys: &ModalSystem) -> Mode {
    let q = &v.q[..model.n_q()];
    let kin = kinetic(model, lam, q);
    let energy = energy_shares(model, v, &kin, sys);
    let real = is_real(lam);
    // The fluid-volume root is exactly 0; eig and Newton return it at rounding level.
    let lam = if lam.norm() < ZERO_ROOT {
        ZERO
    } else if real {
        C64::new(lam.re, 0.0)
    } else {
        lam
    };
    let label = label_of(real, &energy, &kin, &q[WHEEL..WHEEL + 4]);
    Mode::new(lam, normalized_shape(q), label, energy)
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
        let mut mv = ModeVector::zero();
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
