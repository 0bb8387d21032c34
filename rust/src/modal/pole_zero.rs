//! log|det T(s)| for lumped lines from the eigenvalues of A and the poles of Y(s): O(n) a point
//! instead of an LU.
//!
//! For lumped lines F(s) = det T(s) u(s)² is det(sI − A₃₂) times a constant (see
//! `characteristic`), and u(s)² = (L² C_a)² Π_j (s − p_j) over the six poles (three per
//! circuit, [`lumped_poles`]). T(s) → sI as s → ∞ (Y(s) → 0), so det T is monic and the constant
//! is 1:
//!
//! ```text
//!   det T(s) = Π_i (s − λ_i) / Π_j (s − p_j)      (32 eigenvalues, 6 poles; the VCS: 14, none)
//! ```
//!
//! exactly, and log|det T| = Σ log|s − λ_i| − Σ log|s − p_j|. It is used only when the
//! eigenvectors of the balanced A are well conditioned (κ₁(V) ≤
//! [`crate::linear::MAX_EIGENVECTOR_CONDITION`], so the eigenvalues are accurate to ε κ ‖A‖) and
//! when it reproduces the LU of `ModalSystem` at a few points to 1e-10; otherwise, and for
//! distributed lines, the LU is the only path. The certified search never uses it: its roots are
//! confirmed by the argument principle on F evaluated by LU.

use super::characteristic::{lumped_poles, Lines, ModalSystem};
use crate::linear::Eigen;
use crate::model::Model;
use num_complex::Complex64 as C64;

/// Points below which an evaluation keeps to the LU: the eigen-decomposition costs about as
/// much as a hundred LUs.
pub const POLE_ZERO_MIN_POINTS: usize = 128;

/// Factors multiplied before one logarithm: |s − z|² ≤ 1e38 each keeps a product of 8 finite.
const GROUP: usize = 8;

/// The zeros (eigenvalues of A) and poles of det T(s) for lumped lines.
#[derive(Clone, Debug)]
pub struct PoleZero {
    zeros: Vec<C64>,
    poles: Vec<C64>,
}

impl PoleZero {
    /// The factored det T of `model`, or None when it may not be used: distributed lines, an
    /// ill-conditioned eigenvector basis, or a disagreement with the LU of `sys`.
    pub fn new(model: &Model, sys: &ModalSystem, lines: Lines) -> Option<Self> {
        if lines != Lines::Lumped {
            return None;
        }
        let (a, _) = model.linearize();
        let eig = Eigen::new(&a).ok().filter(Eigen::is_well_conditioned)?;
        let factored = PoleZero {
            zeros: eig.values,
            poles: lumped_poles(model),
        };
        factored.agrees_with(sys).then_some(factored)
    }

    /// log|det T(s)| (−∞ at a zero, +∞ at a pole).
    #[inline]
    pub fn log_abs_det(&self, s: C64) -> f64 {
        let poles = log_abs_product(s, &self.poles);
        if poles == f64::NEG_INFINITY {
            return f64::INFINITY;
        }
        log_abs_product(s, &self.zeros) - poles
    }

    /// Equal to the LU's log|det T| to 1e-10 (relative, or absolute below 1) on points across
    /// the left half-plane out to the hydraulic modes.
    fn agrees_with(&self, sys: &ModalSystem) -> bool {
        let points = [
            C64::new(-3.0, 40.0),
            C64::new(-0.5, 7.0),
            C64::new(-40.0, 150.0),
            C64::new(-1.0, 0.0),
            C64::new(-200.0, 1e3),
            C64::new(-30.0, 1.1e4),
            C64::new(5.0, 60.0),
        ];
        points.iter().all(|&s| {
            let (lu, here) = (sys.log_abs_det(s), self.log_abs_det(s));
            lu.is_finite() && (lu - here).abs() <= 1e-10 * lu.abs().max(1.0)
        })
    }
}

/// log Π |s − z| over `zs`: products of [`GROUP`] squared distances, one logarithm each; a
/// group that under- or overflows is summed term by term.
#[inline]
fn log_abs_product(s: C64, zs: &[C64]) -> f64 {
    let mut twice = 0.0;
    for group in zs.chunks(GROUP) {
        let product: f64 = group.iter().map(|z| (s - z).norm_sqr()).product();
        if product.is_normal() {
            twice += product.ln();
        } else {
            twice += group.iter().map(|z| 2.0 * (s - z).norm().ln()).sum::<f64>();
        }
    }
    0.5 * twice
}
