//! Cooperative cancellation of long calls (Ctrl-C). The core never sees a signal: a caller that
//! wants a call to be stoppable runs it with a token ([`with_token`]), sets the token from
//! outside (the Python binding does, when `PyErr_CheckSignals` reports a SIGINT), and every long
//! loop calls [`check`] often enough (about every millisecond of work) to return
//! [`KdsError::Interrupted`] soon after. [`crate::parallel::in_pool`] hands the caller's token to
//! its threads, so parallel work stops too. Without a token, [`check`] never fails.

use crate::error::{KdsError, Result};
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A cancellation flag shared by the caller and the threads doing its work.
pub type Token = Arc<AtomicBool>;

thread_local! {
    static CURRENT: RefCell<Option<Token>> = const { RefCell::new(None) };
}

/// Run `work` on this thread with `token` as the current token, restoring the previous one after.
pub fn with_token<R>(token: Token, work: impl FnOnce() -> R) -> R {
    struct Restore(Option<Token>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let previous = self.0.take();
            CURRENT.with(|c| *c.borrow_mut() = previous);
        }
    }
    let _restore = Restore(CURRENT.with(|c| c.borrow_mut().replace(token)));
    work()
}

/// The token this thread works under, if any (what a new pool's threads inherit).
pub fn current() -> Option<Token> {
    CURRENT.with(|c| c.borrow().clone())
}

/// Make `token` the current token of this thread for the rest of its life (a pool thread's
/// start handler).
pub(crate) fn adopt(token: Option<Token>) {
    CURRENT.with(|c| *c.borrow_mut() = token);
}

/// `Err(Interrupted)` once the current token is set; cheap (a thread-local read and a relaxed
/// atomic load), but loops whose iterations take well under a microsecond should call it every
/// few hundred iterations.
#[inline]
pub fn check() -> Result<()> {
    let cancelled = CURRENT.with(|c| {
        c.borrow()
            .as_ref()
            .is_some_and(|t| t.load(Ordering::Relaxed))
    });
    if cancelled {
        Err(KdsError::Interrupted)
    } else {
        Ok(())
    }
}

/// How many iterations of a loop of ~1 µs iterations to run between two [`check`]s.
pub const CHECK_EVERY: usize = 256;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_fails_only_under_a_set_token() {
        assert!(check().is_ok());
        let token: Token = Arc::new(AtomicBool::new(false));
        with_token(token.clone(), || {
            assert!(check().is_ok());
            token.store(true, Ordering::Relaxed);
            assert_eq!(check(), Err(KdsError::Interrupted));
        });
        assert!(check().is_ok(), "the token must not outlive with_token");
    }

    /// Run `work` under a token that is already set: a call that honours it fails at once.
    fn under_a_set_token<R>(work: impl FnOnce() -> Result<R>) -> Result<R> {
        with_token(Arc::new(AtomicBool::new(true)), work)
    }

    #[test]
    fn a_set_token_stops_simulate_the_monte_carlo_and_the_landscape() {
        use crate::integrate::{simulate, Dynamics, Method, SimOptions};
        use crate::modal::{Landscape, Lines, ModalSystem};
        use crate::ride::{monte_carlo_rms, MonteCarlo, RideSystem, Weighting};
        use crate::road::{Road, SpatialPsd, BAND};
        use crate::signal::InputSignal;
        use crate::{Model, Params, Suspension};
        let model = Model::new(Suspension::Kds, Params::paper()).unwrap();
        let input = InputSignal::zero(0.0, 1.0).unwrap();
        for method in [Method::Rk4, Method::Adaptive] {
            let mut o = SimOptions::new(method, Dynamics::Nonlinear, 1.0, 1e-3);
            o.dt = Some(1e-4);
            assert_eq!(
                under_a_set_token(|| simulate(&model, &input, &o)),
                Err(KdsError::Interrupted),
                "{method:?}"
            );
            // The same run without the token completes: the token does not stick.
            assert!(simulate(&model, &input, &o).is_ok());
        }
        let sys = RideSystem::new(&model, None).unwrap();
        let road = Road::new(SpatialPsd::iso('C').unwrap(), BAND, 20.0, None).unwrap();
        let opts = MonteCarlo::new(0.002, 1.0, 0.5).unwrap();
        let mc = || monte_carlo_rms(&sys, &road, Weighting::Wk, &opts, &[1, 2, 3], Some(2));
        assert_eq!(under_a_set_token(mc), Err(KdsError::Interrupted));
        let modal = ModalSystem::new(&model, Lines::Lumped);
        let land =
            || crate::parallel::in_pool(Some(2), || Landscape::log_abs_det(&modal, 30.0, 64))?;
        assert!(matches!(
            under_a_set_token(land),
            Err(KdsError::Interrupted)
        ));
        assert_eq!(land().unwrap().values.len(), 64 * 64);
    }

    #[test]
    fn pool_threads_inherit_the_token() {
        use rayon::prelude::*;
        let token: Token = Arc::new(AtomicBool::new(true));
        let failures = with_token(token, || {
            crate::parallel::in_pool(Some(2), || {
                (0..64).into_par_iter().filter(|_| check().is_err()).count()
            })
        })
        .expect("pool");
        assert_eq!(failures, 64);
    }
}
