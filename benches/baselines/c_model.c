/* The nonlinear full-car model and its RK4 loop in plain C: the baseline a speed-minded user
 * would write by hand. Same arithmetic as rust/src/model/mod.rs (Model::rhs) and
 * rust/src/integrate/rk4.rs, operation for operation; the input is the piecewise-linear signal
 * of rust/src/signal.rs evaluated at t, t + dt/2 and t + dt. No per-step health check.
 *
 * Compiled at bench time by c_model.py (gcc -O3 -march=native -ffp-contract=off -fopenmp):
 * contraction to FMA is off so the C port rounds as the Rust core does.
 *
 * Constants: the packed array of model_constants.py (offsets below, keep them in step).
 */
#include <math.h>
#include <string.h>

enum {
    STATION_X = 0, STATION_Y = 4, SPRING_RATE = 8, DAMPING = 12, HALF_BAR_STIFFNESS = 16,
    INVERSE_MASS = 20, TYRE_RATE = 31, BAR_RATE = 32, INV_L_1 = 34, L_2 = 35, AREA_TOP = 36,
    AREA_BOTTOM = 37, BULK_MODULUS = 38, CHAMBER_VOLUME = 39, RESISTANCE = 40,
    QUADRATIC_LOSS = 41, LEAK_CONDUCTANCE = 42, INV_N = 43, GAS_SCALE = 44, INV_INERTANCE = 45,
    MEAN_PRESSURE = 46, IS_KDS = 47, N_CONSTANTS = 48
};
enum { N_INPUTS = 5, WHEEL = 3, BETA = 7, MAX_STATES = 32 };

int kds_n_constants(void) { return N_CONSTANTS; }

static inline void hydraulic_rhs(const double *restrict c, const double *restrict x,
                                 double *restrict force, double *restrict dx) {
    const int h = 22;
    const double l_2 = c[L_2], p_0 = c[MEAN_PRESSURE], e = c[BULK_MODULUS];
    const double v_0 = c[CHAMBER_VOLUME], a_t = c[AREA_TOP], a_b = c[AREA_BOTTOM];
    for (int axle = 0; axle < 2; axle++) {
        const int bl = BETA + 2 * axle, br = BETA + 2 * axle + 1;
        const double stroke = l_2 * (x[bl] - x[br]);
        const double stroke_rate = l_2 * (x[11 + bl] - x[11 + br]);
        const int top = 2 * axle, bottom = 2 * axle + 1;
        const double p_top = x[h + top], p_bottom = x[h + bottom];
        const double f = (p_top - p_0) * a_t - (p_bottom - p_0) * a_b;
        force[bl] -= l_2 * f;
        force[br] += l_2 * f;
        const double v_top = v_0 - a_t * stroke, v_bottom = v_0 + a_b * stroke;
        const double leak = (p_top - p_bottom) * c[LEAK_CONDUCTANCE];
        dx[h + top] = e / v_top * (a_t * stroke_rate - x[h + 6 + top] - leak);
        dx[h + bottom] = e / v_bottom * (-a_b * stroke_rate - x[h + 6 + bottom] + leak);
    }
    for (int acc = 0; acc < 2; acc++) {
        const double p_a = x[h + 4 + acc];
        const double inflow = x[h + 6 + acc] + x[h + 8 + acc];
        const double volume_ratio = exp(log(p_a / p_0) * c[INV_N]);
        dx[h + 4 + acc] = c[GAS_SCALE] * p_a * volume_ratio * inflow;
    }
    for (int j = 0; j < 4; j++) {
        const double flow = x[h + 6 + j];
        const double drop = x[h + j] - x[h + 4 + j % 2];
        dx[h + 6 + j] = (drop - c[RESISTANCE] * flow - c[QUADRATIC_LOSS] * flow * fabs(flow))
                        * c[INV_INERTANCE];
    }
}

/* dx = f(x, u); nq = 11 (VKDS) or 7 (VCS), a constant after inlining. */
static inline void rhs_n(const int nq, const double *restrict c, const double *restrict x,
                         const double *restrict u, double *restrict dx) {
    double force[11] = {0};
    double delta[4], station[4];
    for (int j = 0; j < nq; j++) dx[j] = x[nq + j];
    for (int i = 0; i < 4; i++) {
        const double sx = c[STATION_X + i], sy = c[STATION_Y + i];
        delta[i] = x[WHEEL + i] - (x[0] + sx * x[1] + sy * x[2]);
        const double rate = x[nq + WHEEL + i] - (x[nq] + sx * x[nq + 1] + sy * x[nq + 2]);
        station[i] = c[SPRING_RATE + i] * delta[i] + c[DAMPING + i] * rate;
    }
    if (nq == 7) {
        for (int axle = 0; axle < 2; axle++) {
            const int l = 2 * axle, r = 2 * axle + 1;
            const double w = c[BAR_RATE + axle] * (delta[l] - delta[r]);
            station[l] += w;
            station[r] -= w;
        }
    } else {
        const double inv_l_1 = c[INV_L_1];
        for (int i = 0; i < 4; i++) {
            const double tau = c[HALF_BAR_STIFFNESS + i] * (delta[i] * inv_l_1 - x[BETA + i]);
            station[i] += tau * inv_l_1;
            force[BETA + i] += tau;
        }
        hydraulic_rhs(c, x, force, dx);
    }
    for (int i = 0; i < 4; i++) {
        force[0] += station[i];
        force[1] += c[STATION_X + i] * station[i];
        force[2] += c[STATION_Y + i] * station[i];
        force[WHEEL + i] += -station[i] + c[TYRE_RATE] * (u[i] - x[WHEEL + i]);
    }
    force[2] += u[4];
    for (int j = 0; j < nq; j++) dx[nq + j] = force[j] * c[INVERSE_MASS + j];
}

void kds_rhs(const double *c, const double *x, const double *u, double *dx) {
    if (c[IS_KDS] != 0.0) rhs_n(11, c, x, u, dx);
    else rhs_n(7, c, x, u, dx);
}

/* Cursor::seek: the segment holding t searched from `segment`; -1 before the first sample. */
static inline long seek(const double *times, long n_samples, long segment, double t) {
    if (t < times[0]) return -1;
    if (segment < 0) segment = 0;
    while (segment > 0 && t < times[segment]) segment--;
    while (segment < n_samples - 1 && t >= times[segment + 1]) segment++;
    return segment;
}

static inline void input_at(const double *times, const double *values, const double *slopes,
                            long segment, double t, double *u) {
    if (segment < 0) {
        for (int k = 0; k < N_INPUTS; k++) u[k] = values[k];
        return;
    }
    const double dt = t - times[segment];
    for (int k = 0; k < N_INPUTS; k++)
        u[k] = values[segment * N_INPUTS + k] + dt * slopes[segment * N_INPUTS + k];
}

static inline void rk4_n(const int nq, const double *restrict c, const double *times,
                         const double *values, const double *slopes, long n_samples, double dt,
                         long steps, long stride, const double *x0, double *restrict out) {
    const int n = nq == 11 ? 32 : 14;
    double x[MAX_STATES], k1[MAX_STATES], k2[MAX_STATES], k3[MAX_STATES], k4[MAX_STATES];
    double stage[MAX_STATES], u0[N_INPUTS], uh[N_INPUTS], u1[N_INPUTS];
    memcpy(x, x0, sizeof(double) * n);
    memcpy(out, x, sizeof(double) * n);
    long row = 1, segment = 0;
    for (long step = 0; step < steps; step++) {
        const double t = step * dt;
        const double tm = t + 0.5 * dt, t1 = (step + 1) * dt;
        segment = seek(times, n_samples, segment, t);
        input_at(times, values, slopes, segment, t, u0);
        segment = seek(times, n_samples, segment, tm);
        input_at(times, values, slopes, segment, tm, uh);
        segment = seek(times, n_samples, segment, t1);
        input_at(times, values, slopes, segment, t1, u1);
        rhs_n(nq, c, x, u0, k1);
        for (int i = 0; i < n; i++) stage[i] = x[i] + 0.5 * dt * k1[i];
        rhs_n(nq, c, stage, uh, k2);
        for (int i = 0; i < n; i++) stage[i] = x[i] + 0.5 * dt * k2[i];
        rhs_n(nq, c, stage, uh, k3);
        for (int i = 0; i < n; i++) stage[i] = x[i] + dt * k3[i];
        rhs_n(nq, c, stage, u1, k4);
        for (int i = 0; i < n; i++) x[i] += dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        if ((step + 1) % stride == 0 || step + 1 == steps) {
            memcpy(out + row * n, x, sizeof(double) * n);
            row++;
        }
    }
}

/* Fixed-step RK4 from t = 0; out (samples x n) receives t = 0, every stride steps, the end. */
void kds_rk4(const double *c, const double *times, const double *values, const double *slopes,
             long n_samples, double dt, long steps, long stride, const double *x0, double *out) {
    if (c[IS_KDS] != 0.0) rk4_n(11, c, times, values, slopes, n_samples, dt, steps, stride, x0, out);
    else rk4_n(7, c, times, values, slopes, n_samples, dt, steps, stride, x0, out);
}

/* kds_rk4 of each run k (its constants c + k N_CONSTANTS, input values + k n_samples 5,
 * x0 + k n, out + k samples n), the runs shared among `threads` OpenMP threads. */
void kds_rk4_batch(long runs, const double *c, const double *times, const double *values,
                   const double *slopes, long n_samples, double dt, long steps, long stride,
                   const double *x0, double *out, long samples, int threads) {
    const int n = c[IS_KDS] != 0.0 ? 32 : 14;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
    for (long k = 0; k < runs; k++) {
        kds_rk4(c + k * N_CONSTANTS, times, values + k * n_samples * N_INPUTS,
                slopes + k * n_samples * N_INPUTS, n_samples, dt, steps, stride, x0 + k * n,
                out + k * samples * n);
    }
}
