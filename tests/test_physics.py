"""The model's physics, checked against closed forms and invariants independent of its code."""

import numpy as np
import pytest

import kds


def _mirror_invariant_subspace_basis(lin):
    """States of a left–right symmetric motion: φ = 0, z_A = z_B, z_C = z_D, β_A = β_B,
    β_C = β_D, no stroke, hence no pressure change and no flow."""
    names = lin.state_names
    idx = {n: i for i, n in enumerate(names)}
    basis = []
    for group in (
        ["z_s"],
        ["theta"],
        ["z_A", "z_B"],
        ["z_C", "z_D"],
        ["beta_A", "beta_B"],
        ["beta_C", "beta_D"],
    ):
        for suffix in ("", "_dot"):
            cols = [idx[g + suffix] for g in group if g + suffix in idx]
            if cols:
                v = np.zeros(len(names))
                v[cols] = 1.0
                basis.append(v)
    return np.array(basis).T


@pytest.mark.parametrize("suspension", ["kds", "conventional"])
def test_symmetric_bounce_input_cannot_roll_the_body(suspension):
    lin = kds.Vehicle.paper(suspension).linearize()
    V = _mirror_invariant_subspace_basis(lin)
    # A maps the symmetric subspace into itself, and symmetric road inputs enter it.
    P = V @ np.linalg.pinv(V)
    residual = (np.eye(len(P)) - P) @ lin.A @ V
    assert np.abs(residual).max() <= 1e-12 * np.abs(lin.A).max()
    u_sym = np.array([1.0, 1.0, 0.7, 0.7, 0.0])
    assert np.abs((np.eye(len(P)) - P) @ lin.B @ u_sym).max() <= 1e-12 * np.abs(lin.B).max()
    assert np.abs(P @ lin.B @ u_sym).max() > 0


def _roll_stiffness_closed_form_vcs(v):
    """Two axles in parallel; per axle, springs + bar in series with the tyres."""

    def series(k1, k2):
        return k1 * k2 / (k1 + k2)

    k_af, k_ar = v.eta_f**2 * v.k_arb_f, v.eta_r**2 * v.k_arb_r
    return 2 * v.t_f**2 * series(v.k_sf + 2 * k_af, v.k_t) + 2 * v.t_r**2 * series(
        v.k_sr + 2 * k_ar, v.k_t
    )


def test_vcs_quasi_static_roll_stiffness_equals_the_closed_form():
    v = kds.Vehicle.paper("conventional")
    lin = v.linearize()
    load = np.zeros(7)
    load[2] = 1000.0  # N m of roll moment
    q = np.linalg.solve(lin.K, load)
    assert load[2] / q[2] == pytest.approx(_roll_stiffness_closed_form_vcs(v), rel=1e-12)
    # and the linear model's steady state under M_x agrees
    x = np.linalg.solve(lin.A, -lin.B @ np.array([0, 0, 0, 0, 1000.0]))
    assert x[2] == pytest.approx(q[2], rel=1e-10)


def _roll_stiffness_closed_form_vkds(v):
    """Leak-free static roll stiffness from the reduced energy of an antisymmetric roll φ:
    per axle k_s δ² + K_h (δ/l_1 − β)² + k_t w² with δ = w − t φ, plus the fluid energy
    ½ (A_t² + A_b²)(x_f + x_r)² / C_1 of the two circuits (C_1 = 2 V_c0/E + C_a, x = 2 l_2 β)."""
    h = v.hydraulic_constants()
    c1 = 2 * v.V_c0 / v.E + h["compliance"]
    k_h = (h["area_top"] ** 2 + h["area_bottom"] ** 2) / c1
    # energy = ½ zᵀ H z over z = [φ, w_f, w_r, β_f, β_r]; roll stiffness = Schur complement.
    H = np.zeros((5, 5))
    for axle, (t, k_s, K_h) in enumerate([(v.t_f, v.k_sf, v.K_h_f), (v.t_r, v.k_sr, v.K_h_r)]):
        w, b = 1 + axle, 3 + axle
        d = np.zeros(5)  # δ = w − t φ
        d[w], d[0] = 1.0, -t
        r = d / v.l_1
        r[b] -= 1.0
        e_w = np.zeros(5)
        e_w[w] = 1.0
        # two wheels per axle, each ½ k δ²: 2 k in the Hessian
        H += 2 * k_s * np.outer(d, d) + 2 * K_h * np.outer(r, r) + 2 * v.k_t * np.outer(e_w, e_w)
    x = np.zeros(5)
    x[3], x[4] = 2 * v.l_2, 2 * v.l_2
    H += k_h * np.outer(x, x)
    return H[0, 0] - H[0, 1:] @ np.linalg.solve(H[1:, 1:], H[1:, 0])


def test_vkds_quasi_static_roll_stiffness_equals_the_closed_form():
    # H → ∞: on a manoeuvre's time scale the 1e13 Pa s/m³ leak (time constant ~10 min) is shut.
    v = kds.Vehicle.paper().replace(H=1e30)
    lin = v.linearize()
    n = lin.n_states
    # Scale states to comparable sizes, then solve A x = −B u together with the two conserved
    # fluid volumes (left null space of A) held at zero.
    scale = np.ones(n)
    for i, name in enumerate(lin.state_names):
        scale[i] = 1e5 if name.startswith("P_") else 1e-5 if name.startswith("q_") else 1e-2
    A = lin.A * scale[None, :] / scale[:, None]
    b = -(lin.B @ np.array([0, 0, 0, 0, 1000.0])) / scale
    _, sv, vt = np.linalg.svd(A.T)
    null_left = vt[sv < 1e-9 * sv[0]]
    assert len(null_left) == 2, "leak-free: each circuit conserves its fluid volume"
    xs, *_ = np.linalg.lstsq(np.vstack([A, null_left]), np.concatenate([b, [0, 0]]), rcond=None)
    phi = xs[2] * scale[2]
    assert 1000.0 / phi == pytest.approx(_roll_stiffness_closed_form_vkds(v), rel=1e-8)
    # the KDS is much stiffer in roll than its bars alone would be without the circuits
    assert 1000.0 / phi > _roll_stiffness_closed_form_vcs(kds.Vehicle.paper("conventional"))


def test_a_locked_cylinder_is_one_solid_bar_of_half_the_stiffness():
    """β_A = β_B (x_f = 0) and β_C = β_D, with the bar inertia condensed out, must give the VCS
    stiffness with bar wheel rates K_h/(2 l_1²) (torsional K_h/2 seen through the arm l_1)."""
    v = kds.Vehicle.paper()
    K = v.linearize().K
    T = np.zeros((11, 9))
    T[:7, :7] = np.eye(7)
    T[7, 7] = T[8, 7] = 1.0
    T[9, 8] = T[10, 8] = 1.0
    Kc = T.T @ K @ T
    K_locked = Kc[:7, :7] - Kc[:7, 7:] @ np.linalg.solve(Kc[7:, 7:], Kc[7:, :7])
    equivalent = kds.Vehicle.paper("conventional").replace(
        eta_f=1.0, eta_r=1.0, k_arb_f=v.K_h_f / (2 * v.l_1**2), k_arb_r=v.K_h_r / (2 * v.l_1**2)
    )
    np.testing.assert_allclose(K_locked, equivalent.linearize().K, rtol=1e-12, atol=1e-6)


@pytest.mark.parametrize("suspension", ["kds", "conventional"])
def test_linearization_equals_finite_differences_through_python(suspension):
    v = kds.Vehicle.paper(suspension)
    lin = v.linearize()
    x0 = v.equilibrium()
    n = len(x0)
    J = np.zeros((n, n))
    for j, name in enumerate(lin.state_names):
        h = 10.0 if name.startswith("P_") else 1e-9 if name.startswith("q_") else 1e-6
        e = np.zeros(n)
        e[j] = h
        J[:, j] = (v.rhs(x0 + e) - v.rhs(x0 - e)) / (2 * h)
    row_scale = np.abs(lin.A).max(axis=1, keepdims=True)
    assert np.abs(J - lin.A).max(axis=None) <= 1e-6 * row_scale.max()
    assert np.all(np.abs(J - lin.A) <= 1e-6 * row_scale)


@pytest.mark.parametrize("suspension", ["kds", "conventional"])
def test_mass_damping_stiffness_structure(suspension):
    lin = kds.Vehicle.paper(suspension).linearize()
    for name in ("M", "C", "K"):
        m = getattr(lin, name)
        np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-12 * np.abs(m).max())
        assert np.linalg.eigvalsh(m).min() >= -1e-9 * np.abs(m).max(), name
    assert np.linalg.eigvalsh(lin.K).min() > 0
    np.testing.assert_array_equal(lin.S, -lin.G.T)


def test_linear_spectrum_is_stable_with_one_exact_zero():
    lam = kds.Vehicle.paper().linearize().eigenvalues()
    # the zero root: the total fluid volume is conserved (leakage joins the two circuits)
    assert abs(lam[0]) < 1e-9
    assert np.all(lam[1:].real < 0)
    f_max = np.abs(lam).max() / (2 * np.pi)
    assert 1.6e3 < f_max < 1.8e3  # MODEL.md: lightly damped modes near 1.7 kHz
