//! The coupled mechanical–hydraulic full-car model of MODEL.md sections 1–3.
//!
//! Mechanical coordinates q = [z_s, θ, φ, z_A, z_B, z_C, z_D (, β_A, β_B, β_C, β_D)], the state
//! x = [q, q̇ (, X_H)] with X_H = [P_ft, P_fb, P_rt, P_rb, P_a1, P_a2, q_ft, q_fb, q_rt, q_rb]
//! (absolute pressures). Inputs u = [z_gA, z_gB, z_gC, z_gD, M_x].
//!
//! This file: the derived constants and the state layout. Beside it: `kernel` (the nonlinear
//! right-hand side, written element by element — springs, tyres, bars, cylinders, lines,
//! accumulators — on fixed-size lanes: it is the hot loop), `linear` (the matrices, assembled from the quadratic energies, so the test
//! "linearization = finite differences of the RHS" compares two independent derivations),
//! `energy` (stores and power balance) and `channels` (the derived channels of a history).

mod channels;
mod energy;
pub(crate) mod kernel;
mod linear;

pub use channels::{channel_names, Channels};
pub use energy::{Energy, PowerBalance};

use crate::error::{KdsError, Result};
use crate::params::{invalid_parameter, Params, Suspension};
use std::f64::consts::PI;

/// Standard gravity (m/s²).
pub const GRAVITY: f64 = 9.80665;
pub const N_INPUTS: usize = 5;
pub const STATIONS: [&str; 4] = ["A", "B", "C", "D"];
/// Index of the first wheel coordinate and of the first half-bar rotation in q.
pub const WHEEL: usize = 3;
pub const BETA: usize = 7;
/// Offsets inside the hydraulic block X_H.
pub const P_FT: usize = 0;
pub const P_A1: usize = 4;
pub const Q_FT: usize = 6;
pub const N_HYDRAULIC: usize = 10;
pub const N_CHAMBERS: usize = 4;
/// The largest state (VKDS), for stack buffers.
pub const MAX_STATES: usize = 32;

/// Names of the mechanical coordinates q, in state order.
pub const Q_NAMES: [&str; 11] = [
    "z_s", "theta", "phi", "z_A", "z_B", "z_C", "z_D", "beta_A", "beta_B", "beta_C", "beta_D",
];
const H_NAMES: [&str; N_HYDRAULIC] = [
    "P_ft", "P_fb", "P_rt", "P_rb", "P_a1", "P_a2", "q_ft", "q_fb", "q_rt", "q_rb",
];
pub const INPUT_NAMES: [&str; N_INPUTS] = ["z_gA", "z_gB", "z_gC", "z_gD", "M_x"];
/// The parameter that is the mass (or inertia) of each coordinate of `Q_NAMES`.
const MASS_PARAMETERS: [&str; 11] = [
    "m_s", "I_theta", "I_phi", "m_uf", "m_uf", "m_ur", "m_ur", "I_bar", "I_bar", "I_bar", "I_bar",
];

/// Derived constants of the two fluid circuits (SI).
#[derive(Clone, Debug)]
pub struct Hydraulics {
    /// Top (full-bore) and bottom (annulus) piston areas.
    pub area_top: f64,
    pub area_bottom: f64,
    pub bulk_modulus: f64,
    pub chamber_volume: f64,
    /// Line inertance ρ l_p / A_p and linear resistance R_p + R_v.
    pub inertance: f64,
    pub resistance: f64,
    pub pipe_resistance: f64,
    pub quadratic_loss: f64,
    /// 1/H, the cross-piston leakage conductance.
    pub leak_conductance: f64,
    pub polytropic_index: f64,
    pub mean_pressure: f64,
    pub precharge: f64,
    /// Gas volume at P_0, V_g0 = V_p P_p / P_0, and the linear compliance C_a = V_g0 / (n P_0).
    pub gas_volume: f64,
    pub compliance: f64,
}

impl Hydraulics {
    fn new(p: &Params) -> Self {
        let area_line = PI * p.d_p * p.d_p / 4.0;
        let pipe_resistance = 128.0 * p.mu * p.l_p / (PI * p.d_p.powi(4));
        let gas_volume = p.V_p * p.P_p / p.P_0;
        Hydraulics {
            area_top: PI * p.D * p.D / 4.0,
            area_bottom: PI * (p.D * p.D - p.d * p.d) / 4.0,
            bulk_modulus: p.E,
            chamber_volume: p.V_c0,
            inertance: p.rho * p.l_p / area_line,
            resistance: pipe_resistance + p.R_v,
            pipe_resistance,
            quadratic_loss: p.K_v,
            leak_conductance: 1.0 / p.H,
            polytropic_index: p.n,
            mean_pressure: p.P_0,
            precharge: p.P_p,
            gas_volume,
            compliance: gas_volume / (p.n * p.P_0),
        }
    }

    /// Gas volume of an accumulator at pressure `pressure` (polytropic from V_g0 at P_0).
    pub fn gas_volume_at(&self, pressure: f64) -> f64 {
        self.gas_volume * (self.mean_pressure / pressure).powf(1.0 / self.polytropic_index)
    }

    /// Chamber volumes [top, bottom] at stroke `x`.
    pub fn chamber_volumes(&self, stroke: f64) -> [f64; 2] {
        [
            self.chamber_volume - self.area_top * stroke,
            self.chamber_volume + self.area_bottom * stroke,
        ]
    }

    /// The fluid's compressive "effort" E (exp(p/E) - 1) ≈ p: the energy per unit volume a flow
    /// carries out of a chamber of gauge pressure p (see `Model::power_balance`).
    pub(crate) fn effort(&self, gauge: f64) -> f64 {
        self.bulk_modulus * (gauge / self.bulk_modulus).exp_m1()
    }
}

/// One vehicle, validated and with its derived constants.
#[derive(Clone, Debug)]
pub struct Model {
    pub suspension: Suspension,
    pub params: Params,
    pub station_x: [f64; 4],
    pub station_y: [f64; 4],
    pub spring_rate: [f64; 4],
    pub damping: [f64; 4],
    pub unsprung_mass: [f64; 4],
    pub tyre_rate: f64,
    /// VCS bar wheel rates k_af = η_f² k_arb,f and k_ar = η_r² k_arb,r.
    pub bar_rate: [f64; 2],
    /// VKDS half-bar torsional stiffness per station.
    pub half_bar_stiffness: [f64; 4],
    pub hydraulics: Hydraulics,
    /// 1/m of each coordinate (entries past n_q unused); a fixed array keeps the RHS tight.
    inverse_mass: [f64; 11],
}

impl Model {
    pub fn new(suspension: Suspension, params: Params) -> Result<Self> {
        params.validate(suspension)?;
        let p = &params;
        let mut inverse_mass = [0.0; 11];
        for (inv, m) in inverse_mass
            .iter_mut()
            .zip(Self::mass_diagonal(suspension, p))
        {
            *inv = 1.0 / m;
        }
        Ok(Model {
            suspension,
            station_x: [p.a, p.a, -p.b, -p.b],
            station_y: [p.t_f, -p.t_f, p.t_r, -p.t_r],
            spring_rate: [p.k_sf, p.k_sf, p.k_sr, p.k_sr],
            damping: [p.c_sf, p.c_sf, p.c_sr, p.c_sr],
            unsprung_mass: [p.m_uf, p.m_uf, p.m_ur, p.m_ur],
            tyre_rate: p.k_t,
            bar_rate: [p.eta_f * p.eta_f * p.k_arb_f, p.eta_r * p.eta_r * p.k_arb_r],
            half_bar_stiffness: [p.K_h_f, p.K_h_f, p.K_h_r, p.K_h_r],
            hydraulics: Hydraulics::new(p),
            inverse_mass,
            params,
        })
        .and_then(Model::checked)
    }

    /// The model if every derived quantity is finite (the hydraulic constants, 1/m, the linear
    /// matrices A and B), else an error naming the parameters that form the first one that is
    /// not. Within the plausible ranges none overflows; this is the guarantee that no result
    /// built on them is silently NaN or inf.
    fn checked(self) -> Result<Self> {
        let derived_error = |what: &str, value: f64, from: &str| {
            let first = from.split([',', ' ']).next().unwrap_or(from);
            Err(invalid_parameter(
                first,
                self.params.get(first).unwrap_or(f64::NAN),
                format!(
                    "with the other parameters gives a non-finite {what} ({value:e}); it is \
                     formed from {from}: bring them within their plausible ranges"
                ),
            ))
        };
        for (i, name) in Q_NAMES[..self.n_q()].iter().enumerate() {
            let inv = self.inverse_mass[i];
            if !(inv.is_finite() && inv > 0.0) {
                return derived_error(&format!("1/mass of {name}"), inv, MASS_PARAMETERS[i]);
            }
        }
        if self.is_kds() {
            let h = &self.hydraulics;
            for (what, value, from) in [
                ("piston area", h.area_top.min(h.area_bottom), "D, d"),
                ("line inertance", h.inertance, "rho, l_p, d_p"),
                ("line resistance", h.resistance, "mu, l_p, d_p, R_v"),
                ("leakage conductance", h.leak_conductance, "H"),
                ("gas volume", h.gas_volume, "V_p, P_p, P_0"),
                ("accumulator compliance", h.compliance, "V_p, P_p, P_0, n"),
                (
                    "chamber stiffness E/V_c0",
                    h.bulk_modulus / h.chamber_volume,
                    "E, V_c0",
                ),
            ] {
                if !value.is_finite() {
                    return derived_error(what, value, from);
                }
            }
        }
        let (a, b) = self.linearize();
        let names = self.state_names();
        for (matrix, m) in [("A", &a), ("B", &b)] {
            if let Some(k) = m.iter().position(|v| !v.is_finite()) {
                let (row, col) = (k % m.nrows(), k / m.nrows());
                let col_name = if matrix == "A" {
                    names[col].clone()
                } else {
                    INPUT_NAMES[col].to_string()
                };
                return Err(KdsError::InvalidParameter {
                    name: "parameters".into(),
                    value: m[(row, col)],
                    unit: String::new(),
                    reason: format!(
                        "give a non-finite linear matrix entry {matrix}[{}, {col_name}]: some \
                         parameter is too extreme for the others",
                        names[row]
                    ),
                });
            }
        }
        Ok(self)
    }

    fn mass_diagonal(suspension: Suspension, p: &Params) -> Vec<f64> {
        let mut m = vec![p.m_s, p.I_theta, p.I_phi, p.m_uf, p.m_uf, p.m_ur, p.m_ur];
        if suspension == Suspension::Kds {
            m.extend([p.I_bar; 4]);
        }
        m
    }

    pub fn is_kds(&self) -> bool {
        self.suspension == Suspension::Kds
    }
    /// Number of mechanical coordinates (7 or 11).
    pub fn n_q(&self) -> usize {
        if self.is_kds() {
            11
        } else {
            7
        }
    }
    /// Number of states (14 or 32).
    pub fn n_states(&self) -> usize {
        2 * self.n_q() + if self.is_kds() { N_HYDRAULIC } else { 0 }
    }
    /// Index of the hydraulic block in the state.
    pub fn hydraulic_offset(&self) -> usize {
        2 * self.n_q()
    }

    pub fn state_names(&self) -> Vec<String> {
        let q = &Q_NAMES[..self.n_q()];
        let mut names: Vec<String> = q.iter().map(|s| s.to_string()).collect();
        names.extend(q.iter().map(|s| format!("{s}_dot")));
        if self.is_kds() {
            names.extend(H_NAMES.iter().map(|s| s.to_string()));
        }
        names
    }

    /// Static equilibrium: every displacement, velocity and flow 0, every pressure P_0.
    pub fn equilibrium(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.n_states()];
        if self.is_kds() {
            let h = self.hydraulic_offset();
            x[h..h + 6].fill(self.hydraulics.mean_pressure);
        }
        x
    }

    fn check_len(&self, what: &str, got: usize, want: usize) -> Result<()> {
        if got != want {
            return Err(KdsError::invalid_input(
                what,
                format!(
                    "must have length {want} for the {} vehicle, got {got}",
                    self.suspension.name()
                ),
            ));
        }
        Ok(())
    }

    /// Check that `x` is a state the nonlinear model can be evaluated at: right length,
    /// finite, chambers not emptied, pressures positive.
    pub fn check_state(&self, x: &[f64]) -> Result<()> {
        self.check_len("state", x.len(), self.n_states())?;
        let names = self.state_names();
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(KdsError::invalid_input(
                format!("state {}", names[i]),
                format!("must be finite, got {}", x[i]),
            ));
        }
        if self.is_kds() {
            let h = self.hydraulic_offset();
            for (axle, name) in ["front", "rear"].iter().enumerate() {
                let stroke = self.stroke(x, axle);
                let volumes = self.hydraulics.chamber_volumes(stroke);
                if volumes[0] <= 0.0 || volumes[1] <= 0.0 {
                    return Err(KdsError::invalid_input(
                        format!("{name} cylinder stroke"),
                        format!(
                            "{stroke:.4e} m empties a chamber (volumes {:.3e}, {:.3e} m^3)",
                            volumes[0], volumes[1]
                        ),
                    ));
                }
            }
            for k in 0..6 {
                if x[h + k] <= 0.0 {
                    return Err(KdsError::invalid_input(
                        format!("state {}", names[h + k]),
                        format!("absolute pressure must be > 0 Pa, got {:e}", x[h + k]),
                    ));
                }
            }
        }
        Ok(())
    }

    pub fn check_input(&self, u: &[f64]) -> Result<()> {
        self.check_len("input", u.len(), N_INPUTS)?;
        if let Some(i) = u.iter().position(|v| !v.is_finite()) {
            return Err(KdsError::invalid_input(
                format!("input {}", INPUT_NAMES[i]),
                format!("must be finite, got {}", u[i]),
            ));
        }
        Ok(())
    }

    /// Cylinder stroke x = l_2 (β_left − β_right) of axle 0 (front) or 1 (rear).
    pub fn stroke(&self, x: &[f64], axle: usize) -> f64 {
        self.params.l_2 * (x[BETA + 2 * axle] - x[BETA + 2 * axle + 1])
    }

    /// The wheelbase a + b (m): a road feature reaches the rear wheels (a + b)/v after the
    /// front ones.
    pub fn wheelbase(&self) -> f64 {
        self.params.a + self.params.b
    }

    /// The roll moment M_x = m_s h a_y (N m) of a lateral acceleration a_y (m/s², MODEL.md §2).
    pub fn roll_moment(&self, lateral_acceleration: f64) -> f64 {
        self.params.m_s * self.params.h * lateral_acceleration
    }

    /// Suspension compressions δ_i = z_i − z_bi of `q` (positions or, given q̇, rates).
    #[inline(always)]
    pub fn compressions(&self, q: &[f64]) -> [f64; 4] {
        std::array::from_fn(|i| {
            q[WHEEL + i] - (q[0] + self.station_x[i] * q[1] + self.station_y[i] * q[2])
        })
    }

    /// Half-bar torques τ_i = K_h,i (δ_i / l_1 − β_i) (VKDS).
    #[inline(always)]
    pub fn half_bar_torques(&self, q: &[f64], delta: &[f64; 4]) -> [f64; 4] {
        let inv_l_1 = 1.0 / self.params.l_1;
        std::array::from_fn(|i| self.half_bar_stiffness[i] * (delta[i] * inv_l_1 - q[BETA + i]))
    }

    /// Net cylinder force (P_t − P_0) A_t − (P_b − P_0) A_b of axle 0/1 from absolute pressures.
    #[inline(always)]
    pub fn cylinder_force(&self, p_top: f64, p_bottom: f64) -> f64 {
        let h = &self.hydraulics;
        (p_top - h.mean_pressure) * h.area_top - (p_bottom - h.mean_pressure) * h.area_bottom
    }

    /// The nonlinear right-hand side ẋ = f(x, u). `x` and `dx` have `n_states()` entries and `u`
    /// five; the state must pass `check_state` (integrators check it as they go). The formula
    /// is written once, on lanes, in `kernel` (the hot loop's form); this is its single lane.
    /// Each call builds the kernel's constants (the gas-law tables cost more than an
    /// evaluation): for many evaluations of one model, [`Model::evaluator`].
    pub fn rhs(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.evaluator().rhs(x, u, dx);
    }

    /// The right-hand side of this model with its constants built once.
    pub fn evaluator(&self) -> Evaluator {
        Evaluator {
            suspension: self.suspension,
            kernel: kernel::Constants::new([self]),
        }
    }
}

/// [`Model::rhs`] with the kernel's constants built once, for many evaluations. A snapshot:
/// a change to the model's fields afterwards is not seen (build another).
pub struct Evaluator {
    suspension: Suspension,
    kernel: kernel::Constants<1>,
}

impl Evaluator {
    /// ẋ = f(x, u), as [`Model::rhs`].
    pub fn rhs(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.kernel.rhs_slices(self.suspension, x, u, dx);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vkds() -> Model {
        Model::new(Suspension::Kds, Params::paper()).unwrap()
    }

    #[test]
    fn an_evaluator_is_a_snapshot_of_the_model() {
        let mut model = vkds();
        let mut x = model.equilibrium();
        x[2] = 0.01;
        let u = [0.0, 0.0, 0.0, 0.0, 3000.0];
        let before = model.evaluator();
        let (mut a, mut b) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        before.rhs(&x, &u, &mut a);
        model.rhs(&x, &u, &mut b);
        assert_eq!(a, b);
        model.hydraulics.mean_pressure *= 1.5;
        model.rhs(&x, &u, &mut b);
        before.rhs(&x, &u, &mut a);
        assert_ne!(a, b, "the model's own rhs sees the change");
        model.evaluator().rhs(&x, &u, &mut a);
        assert_eq!(a, b, "a new evaluator sees it too");
    }

    #[test]
    fn non_finite_derived_constants_name_their_parameters() {
        let mut model = vkds();
        model.hydraulics.inertance = f64::INFINITY;
        let err = model.checked().unwrap_err().to_string();
        assert!(
            err.starts_with("rho ") && err.contains("rho, l_p, d_p"),
            "{err}"
        );

        let mut model = vkds();
        model.inverse_mass[7] = f64::INFINITY;
        let err = model.checked().unwrap_err().to_string();
        assert!(err.starts_with("I_bar ") && err.contains("beta_A"), "{err}");

        let mut model = vkds();
        model.tyre_rate = f64::MAX;
        model.spring_rate = [f64::MAX; 4];
        let err = model.checked().unwrap_err().to_string();
        assert!(err.contains("non-finite linear matrix entry A["), "{err}");
    }

    #[test]
    fn every_plausible_corner_gives_finite_matrices() {
        // Each parameter at either end of its plausible range, the others at the preset.
        for spec in crate::params::PARAMETERS {
            for end in [spec.plausible.0, spec.plausible.1] {
                let mut p = Params::paper();
                p.set(spec.name, end).unwrap();
                if p.validate(Suspension::Kds).is_err() {
                    continue; // a relation (d < D, P_0 >= P_p) refuses it up front
                }
                let model = Model::new(Suspension::Kds, p);
                assert!(model.is_ok(), "{} = {end:e}: {:?}", spec.name, model.err());
            }
        }
    }
}
