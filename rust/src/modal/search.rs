//! The certified root search: every root of det(sI − Â(s)) in a natural-frequency band.
//!
//! The search works on F(s) = det T(s) u(s)², entire (no poles of Y), whose zeros are the
//! roots: for lumped lines exactly the eigenvalues of A, including those that sit on a pole of
//! Y (the lossless line's s = 0). Seeds come from the lumped eigenvalues, polished by Newton
//! with Jacobi's derivative on the LU of F; when the argument principle (below) finds no more
//! roots than these, the search is done (the usual case for lumped lines, ~1 ms for the VKDS).
//! Otherwise the minima of log|F| landscapes seed deflated Newton (deflating the roots known). Each root is certified by the argument principle on a small circle around it, which
//! gives its multiplicity (a double root at 0 for zero springs; a cluster of the two
//! near-identical circuits' roots counts as such). The argument principle on the band's
//! contour(s) then counts every root inside (the winding of F: winding of det T, zeros minus
//! poles, plus the 2 · wind(u) poles); a contour that meets a root moves off it. A count that
//! differs from the roots found refines: seeds around the roots, finer landscapes (2×, 4×) and
//! landscapes on the sub-bands whose own count disagrees, before giving up with the sub-band.

use super::characteristic::{Lines, ModalSystem, ONE, ZERO};
use super::landscape::{radius, Landscape, DEFAULT_GRID};
use super::modes::{eigen, is_real, modes_at, Mode};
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
    /// Landscape grid (points per side) for extra seeds, when the eigenvalue seeds miss roots.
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
/// (e.g. the lumped eigenvalues) and from the minima of log|F| on a grid, certified by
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
        roots: Vec::new(),
        iters: 0,
    };
    // The finest landscape the refinements may ask for, before any of it is allocated.
    let finest = (opts.grid as f64) * f64::from(1u32 << REFINEMENTS);
    crate::limits::reserve("search landscape points", finest * finest, 8)?;
    state.seed_from(seeds);
    crate::interrupt::check()?;
    // The seeds may already hold every root (for lumped lines the eigenvalues are the roots):
    // the count on the LU of F says so or not, independently of how they were found. A count
    // that fails (an unknown root on the contour) or disagrees goes on to the landscapes.
    let seeded = state.count().ok().filter(|c| c.total() == c.found());
    let mut level = 0;
    let count = loop {
        if let Some(count) = seeded {
            break count;
        }
        let n = opts.grid << level;
        if level > 0 {
            state.seed_around_roots();
        }
        state.seed_from_landscape(n, state.r_hi);
        crate::interrupt::check()?;
        let mut count = state.count()?;
        if level > 0 && count.total() != count.found() {
            // Finer grids on the sub-bands whose own count disagrees.
            for (lo, hi) in state.deficient_sub_bands(&count)? {
                state.seed_from_annulus(n, lo, hi);
                crate::interrupt::check()?;
            }
            count = state.count()?;
        }
        if count.total() == count.found() {
            break count;
        }
        if level == REFINEMENTS {
            let where_ = match state.deficient_sub_bands(&count)?.first() {
                Some((lo, hi)) => format!(
                    ", missing between {:.4} and {:.4} Hz",
                    lo / (2.0 * PI),
                    hi / (2.0 * PI)
                ),
                None => String::new(),
            };
            return Err(KdsError::Convergence {
                region: state.region,
                reason: format!(
                    "the argument principle counts {} roots (winding {} + {} poles) but the \
                     search found {} (landscape grids up to {n}×{n}){where_}; a larger grid, \
                     another band or lines='lumped' may certify it",
                    count.total(),
                    count.winding,
                    count.poles,
                    count.found()
                ),
            });
        }
        level += 1;
    };
    let mut modes: Vec<Mode> = Vec::new();
    for root in state.roots.iter().filter(|r| count.contains(r.z)) {
        modes.extend(modes_at(sys, model, root.z, root.multiplicity()));
    }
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

/// Relative radius of the circle that certifies one root (and so merges a cluster below it).
const CLUSTER: f64 = 1e-6;

/// One root found (its upper member; real roots exactly real), with the circle |s − z| = ρ that
/// certified its multiplicity (zeros of F inside).
#[derive(Clone, Copy, Debug)]
struct Root {
    z: C64,
    certified: Option<(f64, usize)>,
}

impl Root {
    /// The certified multiplicity (1 until certified).
    fn multiplicity(&self) -> usize {
        self.certified.map_or(1, |(_, m)| m)
    }

    /// Both members of the root, each as often as its multiplicity.
    fn members(&self) -> impl Iterator<Item = C64> + '_ {
        let pair = if self.z.im != 0.0 {
            vec![self.z, self.z.conj()]
        } else {
            vec![self.z]
        };
        (0..self.multiplicity()).flat_map(move |_| pair.clone())
    }
}

/// The roots found so far and the work spent.
struct Search<'a> {
    sys: &'a ModalSystem,
    region: String,
    r_lo: f64,
    r_hi: f64,
    roots: Vec<Root>,
    iters: usize,
}

/// The argument-principle count on the band's contour(s), with the roots found inside.
struct Count {
    /// Every root inside, both members, with multiplicity, sorted by |s|.
    roots: Vec<C64>,
    winding: i64,
    poles: i64,
    radii: (f64, f64),
}

impl Count {
    fn total(&self) -> i64 {
        self.winding + self.poles
    }

    fn found(&self) -> i64 {
        self.roots.len() as i64
    }

    fn contains(&self, z: C64) -> bool {
        z.norm() >= self.radii.0 && z.norm() <= self.radii.1
    }
}

impl Search<'_> {
    /// Where Newton gives up: well beyond the band's outer contour.
    fn limit(&self) -> f64 {
        2.0 * self.r_hi + 10.0
    }

    /// Record a candidate root unless a known root (or its certifying circle) already holds it.
    fn add(&mut self, root: C64) {
        let root = if is_real(root) {
            C64::new(root.re, 0.0)
        } else if root.im < 0.0 {
            root.conj()
        } else {
            root
        };
        let same = |r: &Root| {
            let d = (r.z - root).norm();
            d <= 1e-7 * (r.z.norm().max(root.norm())) + 1e-9
                || r.certified.is_some_and(|(rho, _)| d < rho)
        };
        if !self.roots.iter().any(same) {
            self.roots.push(Root {
                z: root,
                certified: None,
            });
        }
    }

    /// Every root found, both members, with multiplicity (the deflation of Newton).
    fn all(&self) -> Vec<C64> {
        self.roots.iter().flat_map(Root::members).collect()
    }

    /// Newton from `seed`, deflating every root found so far; a converged root is recorded.
    fn polish(&mut self, seed: C64) {
        if crate::interrupt::check().is_err() {
            return;
        }
        let known = self.all();
        if let Some(r) = newton(self.sys, seed, &known, self.limit(), &mut self.iters) {
            self.add(r);
        }
    }

    /// Undeflated Newton from the given seeds near the band (roots well outside are not wanted).
    fn seed_from(&mut self, seeds: &[C64]) {
        for &seed in seeds.iter().filter(|s| s.im >= 0.0 || is_real(**s)) {
            if seed.norm() > 1.5 * self.r_hi + 10.0 || seed.norm() < 0.5 * self.r_lo {
                continue;
            }
            if let Some(r) = newton(self.sys, seed, &[], self.limit(), &mut self.iters) {
                self.add(r);
            }
        }
    }

    /// Seeds on small circles around every root found: roots of the two near-identical
    /// circuits come in tight clusters, which deflated Newton separates.
    fn seed_around_roots(&mut self) {
        let centres: Vec<C64> = self.roots.iter().map(|r| r.z).collect();
        for p in centres {
            for (k, size) in [1e-5, 1e-3, 1e-2].iter().enumerate() {
                for q in 0..4 {
                    let angle = PI * (q as f64 / 2.0 + k as f64 / 8.0);
                    self.polish(p + C64::from_polar(size * p.norm().max(1.0), angle));
                }
            }
        }
    }

    /// Deflated Newton from every minimum of the n × n log|F| landscape of radius r.
    fn seed_from_landscape(&mut self, n: usize, r: f64) {
        let sys = self.sys;
        let land = Landscape::of(|s| sys.eval_entire_phase(s).log_abs, r, n);
        for seed in land.minima() {
            self.polish(seed);
        }
    }

    /// Deflated Newton from the minima of an n × n log|F| grid on the upper half of the annulus
    /// lo ≤ |s| ≤ hi, in polar coordinates (angle π/2 … π + a margin to the right).
    fn seed_from_annulus(&mut self, n: usize, lo: f64, hi: f64) {
        let sys = self.sys;
        let point = |i: usize, j: usize| {
            let t = |k: usize| k as f64 / (n - 1) as f64;
            let rad = lo + (hi - lo) * t(i);
            C64::from_polar(rad, PI * (0.45 + 0.55 * t(j)))
        };
        let values: Vec<f64> = (0..n * n)
            .map(|k| sys.eval_entire_phase(point(k / n, k % n)).log_abs)
            .collect();
        let at = |i: usize, j: usize| values[i * n + j];
        for i in 1..n - 1 {
            for j in 1..n {
                // Column n − 1 is the real axis: its neighbour beyond is the mirror image.
                let jj = |dj: i64| {
                    let k = j as i64 + dj;
                    if k >= n as i64 {
                        n - 2
                    } else {
                        k as usize
                    }
                };
                let v = at(i, j);
                let minimum = (-1i64..=1).all(|di| {
                    (-1i64..=1)
                        .all(|dj| (di == 0 && dj == 0) || v <= at((i as i64 + di) as usize, jj(dj)))
                });
                if minimum {
                    self.polish(point(i, j));
                }
            }
        }
    }

    /// Certify every root near the band that is not yet certified, or whose circle now reaches
    /// a neighbour: its multiplicity is the winding of F on a small circle around it (0: not a
    /// root, dropped).
    fn certify_roots(&mut self) {
        let (lo, hi) = (0.99 * self.r_lo, 1.01 * self.r_hi);
        let mut k = 0;
        while k < self.roots.len() {
            let root = self.roots[k];
            if root.z.norm() < lo || root.z.norm() > hi {
                k += 1;
                continue;
            }
            // Disjoint circles: at most 0.3 × the distance to any other root or own conjugate.
            let mut gap = f64::INFINITY;
            for (j, other) in self.roots.iter().enumerate() {
                if j != k {
                    gap = gap
                        .min((other.z - root.z).norm())
                        .min((other.z.conj() - root.z).norm());
                }
            }
            if root.z.im != 0.0 {
                gap = gap.min(2.0 * root.z.im);
            }
            let rho = (CLUSTER * root.z.norm().max(1.0)).min(0.3 * gap);
            if root.certified.is_some_and(|(r, _)| r <= rho) {
                k += 1;
                continue;
            }
            let sys = self.sys;
            let phase = |s: C64| {
                let e = sys.eval_entire_phase(s);
                e.log_abs.is_finite().then_some(e.phase)
            };
            // A circle through another (unknown) root fails: try smaller ones.
            let counted = [1.0, 0.37, 0.11]
                .iter()
                .find_map(|f| winding(&phase, root.z, rho * f, 16, &self.region).ok());
            match counted {
                Some(0) => {
                    self.roots.remove(k);
                }
                Some(m) => {
                    self.roots[k].certified = Some((rho, m.max(1) as usize));
                    k += 1;
                }
                None => k += 1,
            }
        }
    }

    /// A radius near r clear of every root found (by more than its certifying circle), moving
    /// outward (`outward`) or inward so that a root on the band edge stays in the band.
    fn clear_radius(&self, r: f64, outward: bool) -> f64 {
        let mut r = r;
        for _ in 0..64 {
            let blocking = self.roots.iter().find(|z| {
                let rho = z
                    .certified
                    .map_or(CLUSTER * z.z.norm().max(1.0), |(rho, _)| rho);
                (z.z.norm() - r).abs() <= 2.0 * rho + 1e-9 * r
            });
            match blocking {
                None => break,
                Some(z) => {
                    let rho = z
                        .certified
                        .map_or(CLUSTER * z.z.norm().max(1.0), |(rho, _)| rho);
                    let step = 3.0 * rho + 1e-8 * r;
                    r = if outward {
                        z.z.norm() + step
                    } else {
                        (z.z.norm() - step).max(0.0)
                    };
                }
            }
        }
        r
    }

    /// Windings on a circle near r clear of the roots: moved a little further each time an
    /// unknown root or a pole of Y meets it.
    fn windings_near(&self, r: f64, outward: bool) -> Result<(f64, i64, i64)> {
        let mut r = self.clear_radius(r, outward);
        let mut last = None;
        for k in 0..6 {
            match self.windings(r) {
                Ok((w, p)) => return Ok((r, w, p)),
                Err(e) => last = Some(e),
            }
            let step = 1e-4 * (k + 1) as f64 * r;
            r = self.clear_radius(if outward { r + step } else { r - step }, outward);
        }
        Err(last.unwrap_or_else(|| KdsError::Convergence {
            region: self.region.clone(),
            reason: "no contour clear of the roots".into(),
        }))
    }

    /// The argument-principle count on radii kept clear of every root found (a root on the
    /// contour breaks the count), and the roots found between them.
    fn count(&mut self) -> Result<Count> {
        self.certify_roots();
        let (hi, mut winding, mut poles) = self.windings_near(self.r_hi, true)?;
        let mut lo = 0.0;
        if self.r_lo > 0.0 {
            let (r, w, p) = self.windings_near(self.r_lo, false)?;
            lo = r;
            winding -= w;
            poles -= p;
        }
        let mut roots: Vec<C64> = self
            .all()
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

    /// The sub-bands (radii, rad/s) of the counted band, in eighths, that hold fewer roots found
    /// than their own count.
    fn deficient_sub_bands(&self, count: &Count) -> Result<Vec<(f64, f64)>> {
        let (lo, hi) = count.radii;
        let parts = 8;
        let mut edges = vec![lo];
        for k in 1..parts {
            let (r, _, _) = self.windings_near(lo + (hi - lo) * k as f64 / parts as f64, true)?;
            edges.push(r.clamp(lo, hi));
        }
        edges.push(hi);
        let mut inner = 0;
        let mut out = Vec::new();
        for pair in edges.windows(2) {
            let outer = if pair[1] >= hi {
                count.total()
            } else {
                let (w, p) = self.windings(pair[1])?;
                w + p
            };
            let found = count
                .roots
                .iter()
                .filter(|z| z.norm() > pair[0] && z.norm() <= pair[1])
                .count() as i64;
            if outer - inner != found {
                out.push((pair[0], pair[1]));
            }
            inner = outer;
        }
        Ok(out)
    }

    /// Winding of F on the circle |s| = r, split as that of det T (zeros minus poles) and the
    /// pole count 2 · wind(u).
    fn windings(&self, r: f64) -> Result<(i64, i64)> {
        crate::interrupt::check()?;
        let sys = self.sys;
        let entire_phase = |s: C64| {
            let e = sys.eval_entire_phase(s);
            e.log_abs.is_finite().then_some(e.phase)
        };
        let total = winding(&entire_phase, ZERO, r, 128, &self.region)?;
        if !sys.has_hydraulics() {
            return Ok((total, 0));
        }
        let pole_phase = |s: C64| {
            let u = sys.pole_function(s);
            (u.norm() > 0.0 && u.norm().is_finite()).then(|| u / u.norm())
        };
        let poles = 2 * winding(&pole_phase, ZERO, r, 128, &self.region)?;
        Ok((total - poles, poles))
    }
}

/// Newton on log F with deflation of the roots already found. None if it diverges; a point
/// where the steps stalled small (a multiple root) is returned too, for the certifying circle
/// to accept or reject.
fn newton(
    sys: &ModalSystem,
    seed: C64,
    known: &[C64],
    limit: f64,
    iters: &mut usize,
) -> Option<C64> {
    let mut s = seed;
    if is_real(s) {
        s.im = 0.0;
    }
    let mut last_step = f64::INFINITY;
    for _ in 0..80 {
        *iters += 1;
        let e = sys.eval_entire(s);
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
        // Far outside the band: not a root wanted, and each step there is wasted work.
        if !(s.re.is_finite() && s.im.is_finite()) || s.norm() > limit {
            return None;
        }
        last_step = step.norm();
        if last_step <= 1e-13 * s.norm() + 1e-14 {
            return Some(s);
        }
    }
    (last_step <= CLUSTER * 0.1 * s.norm().max(1.0)).then_some(s)
}

/// Winding number of `phase(s)` (unit complex numbers) around the circle |s − centre| = r,
/// from n0 samples with adaptive refinement wherever the phase turns by more than π/4 between
/// samples.
fn winding<F: Fn(C64) -> Option<C64>>(
    phase: &F,
    centre: C64,
    r: f64,
    n0: usize,
    region: &str,
) -> Result<i64> {
    let failure = |reason: String| KdsError::Convergence {
        region: region.to_string(),
        reason,
    };
    let sample = |t: f64| -> Result<C64> {
        phase(centre + C64::from_polar(r, t)).ok_or_else(|| {
            failure(format!(
                "det T(s) is singular or undefined on the contour |s − {centre}| = {r:.6e} rad/s"
            ))
        })
    };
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
                    "a root lies on the contour |s − {centre}| = {r:.6e} rad/s"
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
