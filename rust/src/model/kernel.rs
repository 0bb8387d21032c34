//! The nonlinear right-hand side on fixed-size arrays of [`Lanes`]: the hot loop's form of
//! [`Model::rhs`]. Sizes are constants (14 or 32 states), so there are no run-time loop lengths
//! or bounds checks, and `W` runs (each with its own parameters) are evaluated side by side.
//! `Model::rhs` itself calls this with `W = 1`: one formula, wherever it is evaluated.

use super::{Model, BETA, N_INPUTS, P_A1, P_FT, Q_FT, WHEEL};
use crate::lanes::{Lanes, PowerLanes};
use crate::params::Suspension;

/// States of the VCS (7 coordinates and their rates) and of the VKDS (11, their rates, 10
/// hydraulic states).
pub const N_VCS: usize = 14;
pub const N_KDS: usize = 32;

/// The constants one lane of the RHS reads, `W` runs' worth, laid out lane-innermost.
#[derive(Clone, Debug)]
pub(crate) struct Constants<const W: usize, const AVX: bool = false> {
    station_x: [Lanes<W, AVX>; 4],
    station_y: [Lanes<W, AVX>; 4],
    spring_rate: [Lanes<W, AVX>; 4],
    damping: [Lanes<W, AVX>; 4],
    tyre_rate: Lanes<W, AVX>,
    inverse_mass: [Lanes<W, AVX>; 11],
    /// VCS: bar wheel rates per axle.
    bar_rate: [Lanes<W, AVX>; 2],
    /// VKDS.
    half_bar_stiffness: [Lanes<W, AVX>; 4],
    inv_l_1: Lanes<W, AVX>,
    l_2: Lanes<W, AVX>,
    area_top: Lanes<W, AVX>,
    area_bottom: Lanes<W, AVX>,
    mean_pressure: Lanes<W, AVX>,
    inv_mean_pressure: Lanes<W, AVX>,
    bulk_modulus: Lanes<W, AVX>,
    chamber_volume: Lanes<W, AVX>,
    leak_conductance: Lanes<W, AVX>,
    resistance: Lanes<W, AVX>,
    quadratic_loss: Lanes<W, AVX>,
    inv_inertance: Lanes<W, AVX>,
    gas_scale: Lanes<W, AVX>,
    /// (P_a/P_0)^(1/n) of each lane's gas law.
    gas_power: PowerLanes<W, AVX>,
}

impl<const W: usize, const AVX: bool> Constants<W, AVX> {
    /// The constants of `models` (W of them, all of one suspension).
    pub fn new(models: [&Model; W]) -> Self {
        let lane = |f: &dyn Fn(&Model) -> f64| Lanes(std::array::from_fn(|l| f(models[l])));
        let four = |f: &dyn Fn(&Model, usize) -> f64| {
            std::array::from_fn(|i| Lanes(std::array::from_fn(|l| f(models[l], i))))
        };
        Constants {
            station_x: four(&|m, i| m.station_x[i]),
            station_y: four(&|m, i| m.station_y[i]),
            spring_rate: four(&|m, i| m.spring_rate[i]),
            damping: four(&|m, i| m.damping[i]),
            tyre_rate: lane(&|m| m.tyre_rate),
            inverse_mass: std::array::from_fn(|j| {
                Lanes(std::array::from_fn(|l| models[l].inverse_mass[j]))
            }),
            bar_rate: std::array::from_fn(|a| {
                Lanes(std::array::from_fn(|l| models[l].bar_rate[a]))
            }),
            half_bar_stiffness: four(&|m, i| m.half_bar_stiffness[i]),
            inv_l_1: lane(&|m| 1.0 / m.params.l_1),
            l_2: lane(&|m| m.params.l_2),
            area_top: lane(&|m| m.hydraulics.area_top),
            area_bottom: lane(&|m| m.hydraulics.area_bottom),
            mean_pressure: lane(&|m| m.hydraulics.mean_pressure),
            inv_mean_pressure: lane(&|m| 1.0 / m.hydraulics.mean_pressure),
            bulk_modulus: lane(&|m| m.hydraulics.bulk_modulus),
            chamber_volume: lane(&|m| m.hydraulics.chamber_volume),
            leak_conductance: lane(&|m| m.hydraulics.leak_conductance),
            resistance: lane(&|m| m.hydraulics.resistance),
            quadratic_loss: lane(&|m| m.hydraulics.quadratic_loss),
            inv_inertance: lane(&|m| 1.0 / m.hydraulics.inertance),
            gas_power: PowerLanes::new(std::array::from_fn(|l| {
                1.0 / models[l].hydraulics.polytropic_index
            })),
            gas_scale: lane(&|m| m.hydraulics.polytropic_index / m.hydraulics.gas_volume),
        }
    }

    /// Suspension compressions δ_i = z_i − z_bi of coordinates (or, given rates, their rates).
    #[inline(always)]
    fn compressions(&self, q: &[Lanes<W, AVX>]) -> [Lanes<W, AVX>; 4] {
        let mut delta = [Lanes::ZERO; 4];
        for i in 0..4 {
            delta[i] = q[WHEEL + i] - (q[0] + self.station_x[i] * q[1] + self.station_y[i] * q[2]);
        }
        delta
    }

    /// Spring and damper forces k δ + c δ̇ at the stations, compression positive: what the
    /// suspension pushes the body up with.
    #[inline(always)]
    fn station_forces(
        &self,
        delta: &[Lanes<W, AVX>; 4],
        delta_rate: &[Lanes<W, AVX>; 4],
    ) -> [Lanes<W, AVX>; 4] {
        let mut station = [Lanes::ZERO; 4];
        for i in 0..4 {
            station[i] = self.spring_rate[i] * delta[i] + self.damping[i] * delta_rate[i];
        }
        station
    }

    /// Body and wheel forces from the station forces, then accelerations: the part both
    /// suspensions share.
    #[inline(always)]
    fn accelerations<const NQ: usize>(
        &self,
        q: &[Lanes<W, AVX>],
        u: &[Lanes<W, AVX>; N_INPUTS],
        station: &[Lanes<W, AVX>; 4],
        force: &mut [Lanes<W, AVX>; NQ],
        acceleration: &mut [Lanes<W, AVX>],
    ) {
        for i in 0..4 {
            force[0] += station[i];
            force[1] += self.station_x[i] * station[i];
            force[2] += self.station_y[i] * station[i];
            force[WHEEL + i] += -station[i] + self.tyre_rate * (u[i] - q[WHEEL + i]);
        }
        force[2] += u[4];
        for j in 0..NQ {
            acceleration[j] = force[j] * self.inverse_mass[j];
        }
    }

    /// ẋ of the VCS (MODEL.md §1: springs, dampers, tyres, anti-roll bars).
    #[inline(always)]
    pub fn rhs_vcs(
        &self,
        x: &[Lanes<W, AVX>; N_VCS],
        u: &[Lanes<W, AVX>; N_INPUTS],
        dx: &mut [Lanes<W, AVX>; N_VCS],
    ) {
        let (q, v) = x.split_at(7);
        // Element by element: `copy_from_slice` of a few values becomes a memcpy call.
        #[allow(clippy::manual_memcpy)]
        for i in 0..7 {
            dx[i] = v[i];
        }
        let delta = self.compressions(q);
        let delta_rate = self.compressions(v);
        let mut station = self.station_forces(&delta, &delta_rate);
        for axle in 0..2 {
            let (l, r) = (2 * axle, 2 * axle + 1);
            let w = self.bar_rate[axle] * (delta[l] - delta[r]);
            station[l] += w;
            station[r] -= w;
        }
        let mut force = [Lanes::ZERO; 7];
        self.accelerations(q, u, &station, &mut force, &mut dx[7..]);
    }

    /// ẋ of the VKDS (MODEL.md §1–3: half bars, cylinders, lines, accumulators).
    #[inline(always)]
    pub fn rhs_kds(
        &self,
        x: &[Lanes<W, AVX>; N_KDS],
        u: &[Lanes<W, AVX>; N_INPUTS],
        dx: &mut [Lanes<W, AVX>; N_KDS],
    ) {
        const NQ: usize = 11;
        let (q, rest) = x.split_at(NQ);
        let (v, hs) = rest.split_at(NQ);
        #[allow(clippy::manual_memcpy)] // as in rhs_vcs: no memcpy call on the hot path
        for i in 0..NQ {
            dx[i] = v[i];
        }
        let delta = self.compressions(q);
        let delta_rate = self.compressions(v);
        let mut station = self.station_forces(&delta, &delta_rate);
        let mut force = [Lanes::ZERO; NQ];
        for i in 0..4 {
            // Half-bar torque τ_i = K_h,i (δ_i / l_1 − β_i).
            let tau = self.half_bar_stiffness[i] * (delta[i] * self.inv_l_1 - q[BETA + i]);
            station[i] += tau * self.inv_l_1;
            force[BETA + i] += tau;
        }
        let (dq, dh) = dx.split_at_mut(2 * NQ);
        // Written out per axle and accumulator: the loops' bodies are long enough that the
        // compiler keeps them rolled, and the lane arrays then go through memory.
        self.cylinder(0, q, v, hs, &mut force, dh);
        self.cylinder(1, q, v, hs, &mut force, dh);
        self.accumulator(0, hs, dh);
        self.accumulator(1, hs, dh);
        for j in 0..4 {
            let flow = hs[Q_FT + j];
            let drop = hs[P_FT + j] - hs[P_A1 + j % 2];
            dh[Q_FT + j] =
                (drop - self.resistance * flow - self.quadratic_loss * flow * flow.abs())
                    * self.inv_inertance;
        }
        self.accelerations(q, u, &station, &mut force, &mut dq[NQ..]);
    }

    /// The cylinder of `axle` (0 front, 1 rear): its force on the half bars and its chambers'
    /// pressure rates.
    #[inline(always)]
    fn cylinder(
        &self,
        axle: usize,
        q: &[Lanes<W, AVX>],
        v: &[Lanes<W, AVX>],
        hs: &[Lanes<W, AVX>],
        force: &mut [Lanes<W, AVX>; 11],
        dh: &mut [Lanes<W, AVX>],
    ) {
        let (bl, br) = (BETA + 2 * axle, BETA + 2 * axle + 1);
        let stroke = self.l_2 * (q[bl] - q[br]);
        let stroke_rate = self.l_2 * (v[bl] - v[br]);
        let (top, bottom) = (P_FT + 2 * axle, P_FT + 2 * axle + 1);
        let (p_top, p_bottom) = (hs[top], hs[bottom]);
        // Net cylinder force (P_t − P_0) A_t − (P_b − P_0) A_b.
        let f = (p_top - self.mean_pressure) * self.area_top
            - (p_bottom - self.mean_pressure) * self.area_bottom;
        force[bl] -= self.l_2 * f;
        force[br] += self.l_2 * f;
        let v_top = self.chamber_volume - self.area_top * stroke;
        let v_bottom = self.chamber_volume + self.area_bottom * stroke;
        let leak = (p_top - p_bottom) * self.leak_conductance;
        dh[top] = self.bulk_modulus / v_top * (self.area_top * stroke_rate - hs[Q_FT + top] - leak);
        dh[bottom] = self.bulk_modulus / v_bottom
            * (-(self.area_bottom * stroke_rate) - hs[Q_FT + bottom] + leak);
    }

    /// The pressure rate of accumulator `acc`: circuit 1 (acc 0) collects the top chambers
    /// ft, rt, circuit 2 the bottom ones.
    #[inline(always)]
    fn accumulator(&self, acc: usize, hs: &[Lanes<W, AVX>], dh: &mut [Lanes<W, AVX>]) {
        let p_a = hs[P_A1 + acc];
        let inflow = hs[Q_FT + acc] + hs[Q_FT + 2 + acc];
        // n P_a / V_g with V_g = V_g0 (P_0/P_a)^(1/n).
        let volume_ratio = self.gas_power.pow(p_a * self.inv_mean_pressure);
        dh[P_A1 + acc] = self.gas_scale * p_a * volume_ratio * inflow;
    }

    /// The state each lane's model can be evaluated at (finite, chambers not emptied,
    /// pressures positive): one flag per lane.
    #[inline(always)]
    pub fn healthy<const N: usize>(
        &self,
        suspension: Suspension,
        x: &[Lanes<W, AVX>; N],
    ) -> [bool; W] {
        std::array::from_fn(|l| self.lane_healthy(suspension, l, N, |i| x[i].0[l]))
    }

    /// The check of [`Self::healthy`] for lane `l` of a state of `n` values read by `x`: also
    /// the one-run check of `integrate::system::Nonlinear`.
    #[inline(always)]
    pub fn lane_healthy(
        &self,
        suspension: Suspension,
        l: usize,
        n: usize,
        x: impl Fn(usize) -> f64,
    ) -> bool {
        // NaN and ±inf propagate through a sum (physical states cannot overflow it): one
        // reduction instead of a branch per entry.
        let mut sum = 0.0;
        for i in 0..n {
            sum += x(i);
        }
        if !sum.is_finite() {
            return false;
        }
        if suspension == Suspension::Conventional {
            return true;
        }
        let h = 22;
        for axle in 0..2 {
            let stroke = self.l_2.0[l] * (x(BETA + 2 * axle) - x(BETA + 2 * axle + 1));
            let v_top = self.chamber_volume.0[l] - self.area_top.0[l] * stroke;
            let v_bottom = self.chamber_volume.0[l] + self.area_bottom.0[l] * stroke;
            if v_top <= 0.0 || v_bottom <= 0.0 {
                return false;
            }
        }
        (0..6).all(|k| x(h + k) > 0.0)
    }
}

impl Constants<1> {
    /// ẋ of one run given as slices (`n_states` entries of `x` and `dx`, five of `u`): for the
    /// callers that are not the hot loop (the adaptive method, the recorder, `Model::rhs`).
    pub fn rhs_slices(&self, suspension: Suspension, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let mut ul = [Lanes::ZERO; N_INPUTS];
        for (l, &v) in ul.iter_mut().zip(u) {
            l.0[0] = v;
        }
        match suspension {
            Suspension::Conventional => {
                let mut xl = [Lanes::ZERO; N_VCS];
                for (l, &v) in xl.iter_mut().zip(x) {
                    l.0[0] = v;
                }
                let mut dl = [Lanes::ZERO; N_VCS];
                self.rhs_vcs(&xl, &ul, &mut dl);
                for (d, l) in dx.iter_mut().zip(dl) {
                    *d = l.0[0];
                }
            }
            Suspension::Kds => {
                let mut xl = [Lanes::ZERO; N_KDS];
                for (l, &v) in xl.iter_mut().zip(x) {
                    l.0[0] = v;
                }
                let mut dl = [Lanes::ZERO; N_KDS];
                self.rhs_kds(&xl, &ul, &mut dl);
                for (d, l) in dx.iter_mut().zip(dl) {
                    *d = l.0[0];
                }
            }
        }
    }
}
