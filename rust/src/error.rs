//! The one error type of the core. Every variant names the culprit (parameter or state),
//! its value and the limit it broke, so a user can act on the message alone.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum KdsError {
    /// A vehicle parameter is out of its physical range (or not finite). `unit` is the
    /// parameter's SI unit from the catalogue ("" when the name is not a parameter).
    #[error("{name} {reason}, got {value:e}{}", unit_suffix(unit))]
    InvalidParameter {
        name: String,
        value: f64,
        unit: String,
        reason: String,
    },
    /// A state, input signal, option or array handed to the core is unusable.
    #[error("{what}: {reason}")]
    InvalidInput { what: String, reason: String },
    /// A channel asked of a history that does not have it: a typo, a hydraulic channel of a
    /// conventional vehicle, an energy channel of a run that did not track the energy.
    /// `reason` says which, with the closest names and every available one.
    #[error("channel {name:?}: {reason}")]
    UnknownChannel { name: String, reason: String },
    /// A time integration cannot go on (blow-up, emptied chamber, step too large ...).
    #[error("integration failed at t = {t:.6} s (dt = {dt:.3e} s): {reason}")]
    Integration { t: f64, dt: f64, reason: String },
    /// An iterative search (root finding, contour count) did not converge or certify.
    #[error("{region}: {reason}")]
    Convergence { region: String, reason: String },
    /// A request would need more memory than the limit of [`crate::limits`]; `bytes` is the
    /// estimate (a float: it may exceed any integer), `limit` the limit in force.
    #[error(
        "{what}: the request needs {} ({bytes:.3e} bytes), above the memory limit of {} \
         (set KDS_MEMORY_LIMIT or kds.set_memory_limit to change it)",
        crate::limits::human_bytes(*bytes),
        crate::limits::human_bytes(*limit as f64)
    )]
    TooLarge {
        what: String,
        bytes: f64,
        limit: u64,
    },
    /// The caller cancelled the call (Ctrl-C) through its [`crate::interrupt`] token.
    #[error("interrupted")]
    Interrupted,
}

pub type Result<T> = std::result::Result<T, KdsError>;

fn unit_suffix(unit: &str) -> String {
    if unit.is_empty() || unit == "1" {
        String::new()
    } else {
        format!(" {unit}")
    }
}

impl KdsError {
    pub fn invalid_input(what: impl Into<String>, reason: impl Into<String>) -> Self {
        KdsError::InvalidInput {
            what: what.into(),
            reason: reason.into(),
        }
    }
}
