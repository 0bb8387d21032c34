//! The certified root search: every root of det(sI − Â(s)) in a natural-frequency band.
//!
//! Seeds come from the lumped eigenvalues, the minima of the log|det| landscape and (on a
//! refinement) the neighbourhoods of the poles of Y(s) and of the roots already found; Newton
//! with Jacobi's derivative polishes them, deflating the roots already known. The argument
//! principle then counts the roots inside the band's contour(s): winding of det T (zeros minus
//! poles) plus the poles, i.e. twice the winding of the entire pole function u(s). A count that
//! differs from the roots found refines the landscape (2×, 4×) before giving up.

use super::characteristic::{Lines, ModalSystem, ONE, ZERO};
use super::landscape::{radius, Landscape, DEFAULT_GRID};
use super::modes::{eigen, is_real, mode_at, Mode};
use crate::error::{KdsError, Result};
use crate::model::Model;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// The band searched when none is given (Hz).
pub const DEFAULT_BAND_HZ: (f64, f64) = (0.0, 30.0);
/// The smallest landscape grid that seeds a search (points per side).
pub const MIN_GRID: usize = 8;
/// Landscape refinements (each doubles the grid) before an uncertified count is an error.
const REFINEMENTS: u32 = 2;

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
            f_lo: DEFAULT_BAND_HZ.0,
            f_hi: DEFAULT_BAND_HZ.1,
            grid: DEFAULT_GRID,
        }
    }
}

impl SearchOptions {
    /// Check the band (finite, 0 ≤ f_lo < f_hi) and the grid (≥ [`MIN_GRID`]).
    pub fn check(&self) -> Result<()> {
        if !(self.f_lo.is_finite() && self.f_hi.is_finite())
            || self.f_lo < 0.0
            || self.f_hi <= self.f_lo
        {
            return Err(KdsError::invalid_input(
                "band_hz",
                format!(
                    "must be finite with 0 <= f_lo < f_hi, got ({}, {})",
                    self.f_lo, self.f_hi
                ),
            ));
        }
        if self.grid < MIN_GRID {
            return Err(KdsError::invalid_input(
                "grid",
                format!("must be >= {MIN_GRID} points per side, got {}", self.grid),
            ));
        }
        Ok(())
    }

    fn region(&self) -> String {
        format!("band {}–{} Hz", self.f_lo, self.f_hi)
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

/// Lumped eigenvalues as seeds, then the certified search.
pub fn det_search(model: &Model, lines: Lines, opts: &SearchOptions) -> Result<SearchResult> {
    opts.check()?;
    let (seeds, _) = eigen(model)?;
    search(&ModalSystem::new(model, lines), model, &seeds, opts)
}

/// Every root of det(sI − Â(s)) with natural frequency in the band, seeded from `seeds`
/// (e.g. the lumped eigenvalues) and from the minima of log|det| on a grid, certified by
/// the argument principle.
pub fn search(
    sys: &ModalSystem,
    model: &Model,
    seeds: &[C64],
    opts: &SearchOptions,
) -> Result<SearchResult> {
    opts.check()?;
    let mut state = Search {
        sys,
        region: opts.region(),
        r_lo: radius(opts.f_lo),
        r_hi: radius(opts.f_hi),
        upper: Vec::new(),
        iters: 0,
    };
    state.seed_from(seeds);
    crate::interrupt::check()?;
    let mut level = 0;
    let count = loop {
        let n = opts.grid << level;
        // Lightly damped line modes of the distributed model sit next to poles of Y, where the
        // landscape's minimum hides beside the pole's spike: seed around each pole too.
        if level > 0 && sys.has_hydraulics() {
            state.seed_around_poles_and_roots(n);
        }
        state.seed_from_landscape(n);
        crate::interrupt::check()?;
        let count = state.count()?;
        if count.total() == count.roots.len() as i64 {
            break count;
        }
        if level == REFINEMENTS {
            return Err(KdsError::Convergence {
                region: state.region,
                reason: format!(
                    "the argument principle counts {} roots (winding {} + {} poles) but the \
                     search found {} (landscape grids up to {n}×{n})",
                    count.total(),
                    count.winding,
                    count.poles,
                    count.roots.len()
                ),
            });
        }
        level += 1;
    };
    let mut modes: Vec<Mode> = count
        .roots
        .iter()
        .filter(|r| r.im >= 0.0)
        .map(|r| mode_at(sys, model, *r))
        .collect();
    modes.sort_by(|a, b| a.eigenvalue.norm().total_cmp(&b.eigenvalue.norm()));
    Ok(SearchResult {
        roots: count.roots,
        modes,
        winding: count.winding,
        poles: count.poles,
        radii: count.radii,
        newton_iterations: state.iters,
    })
}

/// The roots found so far (upper half-plane members) and the work spent.
struct Search<'a> {
    sys: &'a ModalSystem,
    region: String,
    r_lo: f64,
    r_hi: f64,
    upper: Vec<C64>,
    iters: usize,
}

/// The argument-principle count on the band's contour(s), with the roots found inside.
struct Count {
    roots: Vec<C64>,
    winding: i64,
    poles: i64,
    radii: (f64, f64),
}

impl Count {
    fn total(&self) -> i64 {
        self.winding + self.poles
    }
}

impl Search<'_> {
    /// Record a root (its upper member; real roots exactly real) unless already known.
    fn add(&mut self, root: C64) {
        let root = if is_real(root) {
            C64::new(root.re, 0.0)
        } else if root.im < 0.0 {
            root.conj()
        } else {
            root
        };
        let same = |a: C64, b: C64| (a - b).norm() <= 1e-7 * (a.norm().max(b.norm())) + 1e-9;
        if !self.upper.iter().any(|r| same(*r, root)) {
            self.upper.push(root);
        }
    }

    /// Every root found, both members of each pair.
    fn all(&self) -> Vec<C64> {
        let mut v = Vec::new();
        for r in &self.upper {
            v.push(*r);
            if r.im != 0.0 {
                v.push(r.conj());
            }
        }
        v
    }

    /// Newton from `seed`, deflating every root found so far; a converged root is recorded.
    fn polish(&mut self, seed: C64) {
        if crate::interrupt::check().is_err() {
            return;
        }
        let known = self.all();
        if let Some(r) = newton(self.sys, seed, &known, &mut self.iters) {
            self.add(r);
        }
    }

    /// Undeflated Newton from the given seeds near the band (roots well outside are not wanted).
    fn seed_from(&mut self, seeds: &[C64]) {
        for &seed in seeds.iter().filter(|s| s.im >= 0.0 || is_real(**s)) {
            if seed.norm() > 1.5 * self.r_hi + 10.0 || seed.norm() < 0.5 * self.r_lo {
                continue;
            }
            if let Some(r) = newton(self.sys, seed, &[], &mut self.iters) {
                self.add(r);
            }
        }
    }

    /// Seeds on small circles around every pole of Y near the band and every root found: roots
    /// of the two near-identical circuits come in tight clusters, which deflated Newton separates.
    fn seed_around_poles_and_roots(&mut self, n: usize) {
        let mut centres = poles_near(self.sys, self.r_hi, n);
        centres.extend(self.upper.iter().copied());
        for p in centres {
            for (k, size) in [1e-5, 1e-3, 1e-2].iter().enumerate() {
                for q in 0..4 {
                    let angle = PI * (q as f64 / 2.0 + k as f64 / 8.0);
                    self.polish(p + C64::from_polar(size * p.norm().max(1.0), angle));
                }
            }
        }
    }

    /// Deflated Newton from every minimum of the n × n log|det| landscape.
    fn seed_from_landscape(&mut self, n: usize) {
        let sys = self.sys;
        let land = Landscape::of(|s| sys.log_abs_det(s), self.r_hi, n);
        for seed in land.minima() {
            self.polish(seed);
        }
    }

    /// The argument-principle count on radii kept clear of every root found (a root on the
    /// contour breaks the count), and the roots found between them.
    fn count(&self) -> Result<Count> {
        let roots_all = self.all();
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
        let lo = if self.r_lo > 0.0 {
            nudge(self.r_lo)
        } else {
            0.0
        };
        let hi = nudge(self.r_hi);
        let (mut winding, mut poles) = self.windings(hi)?;
        if lo > 0.0 {
            let (w, p) = self.windings(lo)?;
            winding -= w;
            poles -= p;
        }
        let mut roots: Vec<C64> = roots_all
            .into_iter()
            .filter(|r| r.norm() >= lo && r.norm() <= hi)
            .collect();
        roots.sort_by(|a, b| a.norm().total_cmp(&b.norm()).then(a.im.total_cmp(&b.im)));
        Ok(Count {
            roots,
            winding,
            poles,
            radii: (lo, hi),
        })
    }

    /// Winding of det T and the pole count 2 · wind(u) on the circle |s| = r.
    fn windings(&self, r: f64) -> Result<(i64, i64)> {
        crate::interrupt::check()?;
        let sys = self.sys;
        let det_phase = |s: C64| {
            let e = sys.eval_phase(s);
            e.log_abs.is_finite().then_some(e.phase)
        };
        let wind = winding(&det_phase, r, &self.region)?;
        if !sys.has_hydraulics() {
            return Ok((wind, 0));
        }
        let pole_phase = |s: C64| {
            let u = sys.pole_function(s);
            (u.norm() > 0.0 && u.norm().is_finite()).then(|| u / u.norm())
        };
        Ok((wind, 2 * winding(&pole_phase, r, &self.region)?))
    }
}

/// Newton on log det T with deflation of the roots already found. None if it diverges.
fn newton(sys: &ModalSystem, seed: C64, known: &[C64], iters: &mut usize) -> Option<C64> {
    let mut s = seed;
    if is_real(s) {
        s.im = 0.0;
    }
    for _ in 0..80 {
        *iters += 1;
        let e = sys.eval(s);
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

/// Zeros of u (poles of Y) near the band: Newton on u from the minima of log|u| on a grid.
fn poles_near(sys: &ModalSystem, r: f64, n: usize) -> Vec<C64> {
    let mut found: Vec<C64> = Vec::new();
    let land = Landscape::of(|s| sys.pole_function(s).norm().ln(), r, n);
    for mut z in land.minima() {
        for _ in 0..60 {
            let (u, du) = sys.pole_function_and_derivative(z);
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
    found
}

/// Winding number of `phase(s)` (unit complex numbers) around the circle |s| = r, with adaptive
/// refinement wherever the phase turns by more than π/4 between samples.
fn winding<F: Fn(C64) -> Option<C64>>(phase: &F, r: f64, region: &str) -> Result<i64> {
    let failure = |reason: String| KdsError::Convergence {
        region: region.to_string(),
        reason,
    };
    let sample = |t: f64| -> Result<C64> {
        phase(C64::from_polar(r, t)).ok_or_else(|| {
            failure(format!(
                "det T(s) is singular or undefined on the contour |s| = {r:.6e} rad/s"
            ))
        })
    };
    let n0 = 128;
    let mut total = 0.0;
    let mut budget = 200_000usize;
    for k in 0..n0 {
        crate::interrupt::check()?;
        let (t0, t1) = (
            2.0 * PI * k as f64 / n0 as f64,
            2.0 * PI * (k + 1) as f64 / n0 as f64,
        );
        let mut stack = vec![(t0, sample(t0)?, t1, sample(t1)?, 0u32)];
        while let Some((a, pa, b, pb, depth)) = stack.pop() {
            let d = (pb / pa).arg();
            if depth >= 40 {
                return Err(failure(format!(
                    "a root lies on the contour |s| = {r:.6e} rad/s"
                )));
            }
            if d.abs() <= PI / 4.0 {
                total += d;
                continue;
            }
            budget = budget.checked_sub(1).ok_or_else(|| {
                failure("argument-principle refinement exceeded its evaluation budget".into())
            })?;
            if budget % 256 == 0 {
                crate::interrupt::check()?;
            }
            let m = 0.5 * (a + b);
            let pm = sample(m)?;
            stack.push((m, pm, b, pb, depth + 1));
            stack.push((a, pa, m, pm, depth + 1));
        }
    }
    let turns = total / (2.0 * PI);
    let n = turns.round();
    if (turns - n).abs() > 0.05 {
        return Err(failure(format!(
            "winding number {turns:.3} is not an integer"
        )));
    }
    Ok(n as i64)
}
