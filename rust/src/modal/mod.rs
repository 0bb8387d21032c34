//! Modal analysis (MODEL.md §4): eigen-modes of the linear model, and the roots of the paper's
//! characteristic function det(sI − Â(s)) with lumped or distributed (transmission-line) lines.
//!
//! - [`characteristic`]: T(s) = sI − Â(s) through the reduced matrix X(s), its stack LU,
//!   Jacobi's derivative, the line models and the poles of Y(s); Â(s) itself.
//! - [`modes`]: the eigen-decomposition of A, the mode at a root, shapes, energy shares, labels.
//! - [`landscape`]: the log|det| grid over the s-plane (its one geometry).
//! - [`pole_zero`]: log|det T| of lumped lines from the eigenvalues of A and the poles of Y.
//! - [`search`]: the certified search (seeding, Newton, argument principle).

pub mod characteristic;
pub mod landscape;
pub mod modes;
pub mod pole_zero;
pub mod search;

pub use characteristic::{a_hat, lumped_poles, Eval, Lines, ModalSystem, MAX_DIM};
pub use landscape::{Landscape, DEFAULT_GRID};
pub use modes::{
    assign_labels, eig_modes, eigen, mode_at, modes_at, EnergyShares, Mode, ModeLabel, SHAPE_DOFS,
    SHAPE_SYMBOLS, ZERO_ROOT,
};
pub use pole_zero::{PoleZero, POLE_ZERO_MIN_POINTS};
pub use search::{det_search, search, SearchOptions, SearchResult, DEFAULT_BAND_HZ, MIN_GRID};

#[cfg(test)]
mod tests;
