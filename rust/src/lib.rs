//! kds — the plain-Rust core: vehicle parameters, the coupled mechanical–hydraulic model,
//! integrators, modal search and road synthesis. No PyO3 outside `python/` (feature `python`).

pub mod error;
pub mod integrate;
pub mod interrupt;
pub(crate) mod lanes;
pub mod limits;
pub mod linear;
pub mod modal;
pub mod model;
pub mod parallel;
pub mod params;
pub mod ride;
pub mod road;
pub mod signal;

#[cfg(feature = "python")]
mod python;

pub use error::{KdsError, Result};
pub use model::Model;
pub use params::{Params, Suspension};
