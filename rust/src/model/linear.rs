//! The linear model about static equilibrium, assembled from the quadratic energies (not from
//! the right-hand side), so "linearization = finite differences of the RHS" compares two
//! independent derivations.

use super::{Model, BETA, N_CHAMBERS, N_INPUTS, P_A1, Q_FT, WHEEL};
use crate::params::Suspension;
use nalgebra::DMatrix;

impl Model {
    /// Rows of δ = T q: δ_i = z_i − z_s − x_i θ − y_i φ.
    fn compression_rows(&self) -> DMatrix<f64> {
        let mut t = DMatrix::zeros(4, self.n_q());
        for i in 0..4 {
            t[(i, 0)] = -1.0;
            t[(i, 1)] = -self.station_x[i];
            t[(i, 2)] = -self.station_y[i];
            t[(i, WHEEL + i)] = 1.0;
        }
        t
    }

    pub fn mass_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            self.n_q(),
            self.inverse_mass[..self.n_q()].iter().map(|m| 1.0 / m),
        ))
    }

    /// K from the potential energy ½ qᵀ K q (springs, tyres, bars).
    pub fn stiffness_matrix(&self) -> DMatrix<f64> {
        let t = self.compression_rows();
        let mut k = t.transpose()
            * DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&self.spring_rate))
            * &t;
        for i in 0..4 {
            k[(WHEEL + i, WHEEL + i)] += self.tyre_rate;
        }
        match self.suspension {
            Suspension::Conventional => {
                for axle in 0..2 {
                    let r = t.row(2 * axle) - t.row(2 * axle + 1);
                    k += self.bar_rate[axle] * r.transpose() * r;
                }
            }
            Suspension::Kds => {
                for i in 0..4 {
                    let mut r = t.row(i) / self.params.l_1;
                    r[BETA + i] -= 1.0;
                    k += self.half_bar_stiffness[i] * r.transpose() * r;
                }
            }
        }
        k
    }

    /// C from the dissipation function ½ q̇ᵀ C q̇ (dampers).
    pub fn damping_matrix(&self) -> DMatrix<f64> {
        let t = self.compression_rows();
        t.transpose()
            * DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&self.damping))
            * &t
    }

    /// G (n_q × 4): generalized force per unit gauge pressure of chambers [ft, fb, rt, rb].
    pub fn pressure_force_matrix(&self) -> DMatrix<f64> {
        let mut g = DMatrix::zeros(self.n_q(), if self.is_kds() { N_CHAMBERS } else { 0 });
        if self.is_kds() {
            let (l_2, hy) = (self.params.l_2, &self.hydraulics);
            for axle in 0..2 {
                let (bl, br) = (BETA + 2 * axle, BETA + 2 * axle + 1);
                let (top, bottom) = (2 * axle, 2 * axle + 1);
                g[(bl, top)] = -l_2 * hy.area_top;
                g[(br, top)] = l_2 * hy.area_top;
                g[(bl, bottom)] = l_2 * hy.area_bottom;
                g[(br, bottom)] = -l_2 * hy.area_bottom;
            }
        }
        g
    }

    /// S (4 × n_q): chamber volume-reduction rate per unit q̇ (A_t ẋ_f, −A_b ẋ_f, A_t ẋ_r, −A_b ẋ_r).
    pub fn volume_rate_matrix(&self) -> DMatrix<f64> {
        let mut s = DMatrix::zeros(if self.is_kds() { N_CHAMBERS } else { 0 }, self.n_q());
        if self.is_kds() {
            let (l_2, hy) = (self.params.l_2, &self.hydraulics);
            for axle in 0..2 {
                let (bl, br) = (BETA + 2 * axle, BETA + 2 * axle + 1);
                let (top, bottom) = (2 * axle, 2 * axle + 1);
                s[(top, bl)] = hy.area_top * l_2;
                s[(top, br)] = -hy.area_top * l_2;
                s[(bottom, bl)] = -hy.area_bottom * l_2;
                s[(bottom, br)] = hy.area_bottom * l_2;
            }
        }
        s
    }

    /// H_l (4 × 4): leakage conductance couplings of top and bottom of each cylinder.
    pub fn leakage_matrix(&self) -> DMatrix<f64> {
        let g = self.hydraulics.leak_conductance;
        let mut h = DMatrix::zeros(N_CHAMBERS, N_CHAMBERS);
        for axle in 0..2 {
            let (t, b) = (2 * axle, 2 * axle + 1);
            h[(t, t)] = g;
            h[(b, b)] = g;
            h[(t, b)] = -g;
            h[(b, t)] = -g;
        }
        h
    }

    /// ẋ = A (x − x_eq) + B u about the static equilibrium (K_v = 0, V = V_c0, C_a).
    pub fn linearize(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let (nq, nx) = (self.n_q(), self.n_states());
        let mut a = DMatrix::zeros(nx, nx);
        let mut b = DMatrix::zeros(nx, N_INPUTS);
        let inv_m =
            DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&self.inverse_mass[..nq]));
        a.view_mut((0, nq), (nq, nq)).fill_with_identity();
        a.view_mut((nq, 0), (nq, nq))
            .copy_from(&(-&inv_m * self.stiffness_matrix()));
        a.view_mut((nq, nq), (nq, nq))
            .copy_from(&(-&inv_m * self.damping_matrix()));
        for i in 0..4 {
            b[(nq + WHEEL + i, i)] = self.tyre_rate * self.inverse_mass[WHEEL + i];
        }
        b[(nq + 2, 4)] = self.inverse_mass[2];
        if self.is_kds() {
            let hy = &self.hydraulics;
            let h = self.hydraulic_offset();
            a.view_mut((nq, h), (nq, N_CHAMBERS))
                .copy_from(&(&inv_m * self.pressure_force_matrix()));
            let stiff = hy.bulk_modulus / hy.chamber_volume;
            a.view_mut((h, nq), (N_CHAMBERS, nq))
                .copy_from(&(stiff * self.volume_rate_matrix()));
            a.view_mut((h, h), (N_CHAMBERS, N_CHAMBERS))
                .copy_from(&(-stiff * self.leakage_matrix()));
            for j in 0..N_CHAMBERS {
                a[(h + j, h + Q_FT + j)] = -stiff;
                let (flow, acc) = (h + Q_FT + j, h + P_A1 + j % 2);
                a[(flow, h + j)] = 1.0 / hy.inertance;
                a[(flow, acc)] = -1.0 / hy.inertance;
                a[(flow, flow)] = -hy.resistance / hy.inertance;
                a[(acc, flow)] = 1.0 / hy.compliance;
            }
        }
        (a, b)
    }
}
