//! Modes (MODEL.md §4): eigen-decomposition of the linear A, the mode at a root of det T, and
//! what each mode is — its shape on the seven mechanical coordinates, its stored-energy shares
//! and its label.

use super::characteristic::{Lines, ModalSystem, ZERO};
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
    Bar,
    Hydraulic,
    Leakage,
    NonOscillatory,
}

impl ModeLabel {
    /// Every label, in the order of [`ModeLabel::NAMES`].
    pub const ALL: [ModeLabel; 11] = [
        ModeLabel::Bounce,
        ModeLabel::Pitch,
        ModeLabel::Roll,
        ModeLabel::HopSync,
        ModeLabel::HopFrontRear,
        ModeLabel::HopLeftRight,
        ModeLabel::HopWarp,
        ModeLabel::Bar,
        ModeLabel::Hydraulic,
        ModeLabel::Leakage,
        ModeLabel::NonOscillatory,
    ];
    /// The label names (exported to Python as `MODE_LABELS`).
    pub const NAMES: [&'static str; 11] = [
        "bounce",
        "pitch",
        "roll",
        "hop-sync",
        "hop-front-rear",
        "hop-left-right",
        "hop-warp",
        "bar",
        "hydraulic",
        "leakage",
        "non-oscillatory",
    ];

    /// The label's name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// True for the labels of real roots (no oscillation).
    pub fn is_real_root(self) -> bool {
        matches!(self, ModeLabel::Leakage | ModeLabel::NonOscillatory)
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
        !self.label.is_real_root()
    }

    /// −1/Re λ (s): the time in which a real root decays by 1/e, or the envelope of a pair;
    /// infinite for λ = 0, which never decays.
    pub fn time_constant_s(&self) -> f64 {
        if self.eigenvalue.re == 0.0 {
            f64::INFINITY
        } else {
            -1.0 / self.eigenvalue.re
        }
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

/// The label of a mode from its root, energy shares, kinetic energies and amplitudes; the
/// body and wheel labels are provisional until [`assign_labels`] makes them one-to-one.
fn label_of(lam: C64, e: &EnergyShares, kin: &[f64], v: &ModeVector) -> ModeLabel {
    let wheels = &v.q[WHEEL..WHEEL + 4];
    if is_real(lam) {
        // Fluid moving across the pistons from one circuit to the other: the accumulator
        // pressures move against each other, and the fluid holds the energy.
        let opposed = (v.accumulators[0] * v.accumulators[1].conj()).re < 0.0;
        if lam.norm() >= ZERO_ROOT && e.fluid > 0.5 && opposed {
            ModeLabel::Leakage
        } else {
            ModeLabel::NonOscillatory
        }
    } else if e.bars + e.fluid > 0.5 {
        if e.bars >= e.fluid {
            ModeLabel::Bar
        } else {
            ModeLabel::Hydraulic
        }
    } else if kin[0] + kin[1] + kin[2] >= (0..4).map(|i| kin[WHEEL + i]).sum::<f64>() {
        best_label(&body_scores(kin), &BODY_LABELS)
    } else {
        best_label(&wheel_scores(wheels), &WHEEL_LABELS)
    }
}

/// The body labels, in the order of [`body_scores`].
const BODY_LABELS: [ModeLabel; 3] = [ModeLabel::Bounce, ModeLabel::Pitch, ModeLabel::Roll];
/// The wheel labels, in the order of the sign patterns of [`wheel_scores`].
const WHEEL_LABELS: [ModeLabel; 4] = [
    ModeLabel::HopSync,
    ModeLabel::HopFrontRear,
    ModeLabel::HopLeftRight,
    ModeLabel::HopWarp,
];

/// Shares of the body's kinetic energy in z_s, θ and φ (the inertias act as the lever arms).
fn body_scores(kin: &[f64]) -> Vec<f64> {
    let total: f64 = kin[..3].iter().sum();
    kin[..3]
        .iter()
        .map(|k| if total > 0.0 { k / total } else { 0.0 })
        .collect()
}

/// The share of the wheel motion [A, B, C, D] in each sign pattern (++++, ++−−, +−+−, +−−+):
/// the squared projections on the orthogonal Hadamard basis, summing to 1.
fn wheel_scores(w: &[C64]) -> Vec<f64> {
    const PATTERNS: [[f64; 4]; 4] = [
        [1.0, 1.0, 1.0, 1.0],
        [1.0, 1.0, -1.0, -1.0],
        [1.0, -1.0, 1.0, -1.0],
        [1.0, -1.0, -1.0, 1.0],
    ];
    let norm: f64 = w.iter().map(|c| c.norm_sqr()).sum();
    PATTERNS
        .iter()
        .map(|p| {
            let proj: C64 = p.iter().zip(w).map(|(a, b)| b * *a).sum();
            if norm > 0.0 {
                proj.norm_sqr() / (4.0 * norm)
            } else {
                0.0
            }
        })
        .collect()
}

fn best_label(scores: &[f64], labels: &[ModeLabel]) -> ModeLabel {
    let k = (0..scores.len())
        .max_by(|&i, &j| scores[i].total_cmp(&scores[j]))
        .unwrap_or(0);
    labels[k]
}

/// Makes the body labels (bounce, pitch, roll) and the wheel labels (the four hops) one-to-one
/// among `modes`: each group's labels go to the modes whose shapes fit them best in total, so a
/// design sweep never names two modes "hop-left-right" and none "hop-warp". A group with more
/// modes than labels gives every label once, to the best-fitting modes, and the rest keep their
/// own best label.
pub fn assign_labels(model: &Model, modes: &mut [Mode]) {
    let mass = model.mass_matrix();
    assign_group(modes, &BODY_LABELS, |m| {
        let kin: Vec<f64> = (0..3)
            .map(|j| mass[(j, j)] * m.shape[j].norm_sqr())
            .collect();
        body_scores(&kin)
    });
    assign_group(modes, &WHEEL_LABELS, |m| {
        wheel_scores(&m.shape[WHEEL..WHEEL + 4])
    });
}

/// Gives the modes labelled with one of `labels` those labels one-to-one by `score`.
fn assign_group(modes: &mut [Mode], labels: &[ModeLabel], score: impl Fn(&Mode) -> Vec<f64>) {
    let members: Vec<usize> = (0..modes.len())
        .filter(|&i| labels.contains(&modes[i].label))
        .collect();
    let scores: Vec<Vec<f64>> = members.iter().map(|&i| score(&modes[i])).collect();
    for (&i, choice) in members.iter().zip(one_to_one(&scores)) {
        modes[i].label = labels[choice];
    }
}

/// For each row of `scores` (mode × label) the label it gets: as many rows as possible get
/// distinct labels, and among such assignments the one of largest total score (an exact
/// dynamic programme over the subsets of labels; there are at most four). Rows left without
/// a distinct label take their best one.
fn one_to_one(scores: &[Vec<f64>]) -> Vec<usize> {
    let n = scores.len();
    let k = scores.first().map_or(0, Vec::len);
    let full = 1usize << k;
    // value[i][mask]: best (labels given, score) over rows i.. with the labels in mask taken.
    let mut value = vec![vec![(0usize, 0.0f64); full]; n + 1];
    let mut pick = vec![vec![None; full]; n];
    for i in (0..n).rev() {
        for mask in 0..full {
            let mut best = value[i + 1][mask];
            let mut choice = None;
            for l in (0..k).filter(|l| mask & (1 << l) == 0) {
                let (count, total) = value[i + 1][mask | (1 << l)];
                let candidate = (count + 1, total + scores[i][l]);
                if candidate.0 > best.0 || (candidate.0 == best.0 && candidate.1 > best.1) {
                    best = candidate;
                    choice = Some(l);
                }
            }
            value[i][mask] = best;
            pick[i][mask] = choice;
        }
    }
    let mut mask = 0;
    let mut out = Vec::with_capacity(n);
    for (i, row) in scores.iter().enumerate() {
        match pick[i][mask] {
            Some(l) => {
                mask |= 1 << l;
                out.push(l);
            }
            None => out.push(
                (0..k)
                    .max_by(|&a, &b| row[a].total_cmp(&row[b]))
                    .unwrap_or(0),
            ),
        }
    }
    out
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
    let label = label_of(lam, &energy, &kin, v);
    Mode::new(lam, normalized_shape(q), label, energy)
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
    assign_labels(model, &mut modes);
    Ok(modes)
}

#[cfg(test)]
mod label_tests {
    use super::one_to_one;

    #[test]
    fn one_to_one_takes_the_best_total_not_each_rows_best() {
        // Both rows like label 0 best; the second likes label 1 almost as well.
        let scores = vec![vec![0.9, 0.1], vec![0.8, 0.7]];
        assert_eq!(one_to_one(&scores), vec![0, 1]);
        let scores = vec![vec![0.6, 0.5], vec![0.9, 0.1]];
        assert_eq!(one_to_one(&scores), vec![1, 0]);
    }

    #[test]
    fn more_rows_than_labels_give_every_label_once_and_the_rest_their_best() {
        let scores = vec![vec![0.9, 0.1], vec![0.2, 0.8], vec![0.6, 0.4]];
        assert_eq!(one_to_one(&scores), vec![0, 1, 0]);
        assert!(one_to_one(&[]).is_empty());
    }
}
