"""Quasi-static handling figures: closed forms, a settled simulation, physics, refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kds
from kds import handling, scenarios
from kds.errors import InvalidInputError

VCS = kds.Vehicle.paper("conventional")
VKDS = kds.Vehicle.paper()


def _closed_form_roll_stiffness(v: kds.Vehicle) -> tuple[float, float]:
    """The VCS roll stiffness (N m/rad) and its front share by hand: per axle, springs
    2 k_s t², a solid bar ½ k_a (δ_l − δ_r)² with δ_l − δ_r = −2 t φ (4 k_a t²), in series with
    the tyres 2 k_t t² (a roll moment moves no bounce or pitch: the car is left-right
    symmetric, and the static state has no inertia or damping terms)."""
    p = v.params
    axles = []
    for t, k_s, eta, k_arb in (
        (p["t_f"], p["k_sf"], p["eta_f"], p["k_arb_f"]),
        (p["t_r"], p["k_sr"], p["eta_r"], p["k_arb_r"]),
    ):
        suspension = 2 * t**2 * (k_s + 2 * eta**2 * k_arb)
        tyres = 2 * p["k_t"] * t**2
        axles.append(suspension * tyres / (suspension + tyres))
    return sum(axles), axles[0] / sum(axles)


def test_vcs_roll_stiffness_and_front_share_match_the_closed_form():
    h = handling.handling(VCS)
    stiffness, front = _closed_form_roll_stiffness(VCS)
    assert h.roll_stiffness == pytest.approx(stiffness, rel=1e-9)
    assert h.front_roll_share == pytest.approx(front, rel=1e-9)
    moment = VCS.m_s * VCS.h * scenarios.G  # one g
    assert h.roll_gradient_deg_per_g == pytest.approx(math.degrees(moment / stiffness), rel=1e-9)


def test_vcs_quasi_static_is_the_static_solution():
    # The VCS has no slow mode: the quasi-static state solves A dx = -B u.
    lin = VCS.linearize()
    u = np.array([0.01, -0.02, 0.005, 0.0, 800.0])
    expected = np.linalg.solve(lin.A, -lin.B @ u)
    np.testing.assert_allclose(handling.quasi_static(VCS, u), expected, rtol=1e-8, atol=1e-14)


def test_a_roll_moment_step_settles_on_the_quasi_static_roll():
    # Without leakage the circuit has no slow decay left but its conserved fluid content, so
    # a long linear run of a roll-moment step must end on the quasi-static state.
    tight = VKDS.replace(H=1e17)
    moment = float(tight.core.roll_moment(np.array([0.1 * scenarios.G]))[0])
    expected = handling.quasi_static(tight, [0, 0, 0, 0, moment])
    step = scenarios.from_series([0.0, 0.5, 30.0], roll_moment=[0.0, moment, moment])
    r = tight.simulate(step, method="exact", dynamics="linear", dt=2e-3)
    phi = tight.state_names.index("phi")
    assert r["roll"][-1] == pytest.approx(expected[phi], rel=1e-5)


def test_the_leakage_is_frozen_in_the_quasi_static_state():
    # The preset's leakage (a 4 min decay) changes the quasi-static roll by a few 1e-5 only:
    # it is held, not equalized.
    preset = handling.handling(VKDS).roll_gradient_deg_per_g
    tight = handling.handling(VKDS.replace(H=1e17)).roll_gradient_deg_per_g
    assert preset == pytest.approx(tight, rel=1e-3)


def test_the_interconnection_is_stiff_in_roll_and_soft_in_warp():
    conventional, kds_ = handling.handling(VCS), handling.handling(VKDS)
    assert kds_.roll_stiffness > 1.1 * conventional.roll_stiffness
    assert kds_.roll_gradient_deg_per_g < conventional.roll_gradient_deg_per_g
    assert kds_.warp_stiffness < 0.9 * conventional.warp_stiffness


@pytest.mark.parametrize("vehicle", [VCS, VKDS], ids=["VCS", "VKDS"])
def test_tyre_loads_are_left_right_antisymmetric_and_linear(vehicle):
    h = handling.handling(vehicle, lateral_g=0.4, warp_m=0.02)
    corner, warp = h.tyre_load_ratio_corner, h.tyre_load_ratio_warp
    assert corner["A"] == pytest.approx(-corner["B"], rel=1e-9)
    assert corner["C"] == pytest.approx(-corner["D"], rel=1e-9)
    assert corner["A"] < 0 < corner["B"]  # a left turn: the right wheels load up
    assert warp["A"] > 0 > warp["B"] and warp["D"] > 0 > warp["C"]  # A and D raised
    double = handling.handling(vehicle, lateral_g=0.8, warp_m=0.04)
    assert double.tyre_load_ratio_corner["A"] == pytest.approx(2 * corner["A"], rel=1e-6)
    assert double.tyre_load_ratio_warp["C"] == pytest.approx(2 * warp["C"], rel=1e-6)
    assert double.roll_stiffness == pytest.approx(h.roll_stiffness, rel=1e-9)
    assert h.min_tyre_load_ratio == min([*corner.values(), *warp.values()])


def test_the_table_has_one_column_per_vehicle():
    table = handling.handling_table([handling.handling(VCS), handling.handling(VKDS)])
    assert list(table.columns) == ["conventional", "kds"]
    assert (
        table.loc["roll gradient (deg/g)", "kds"] == handling.handling(VKDS).roll_gradient_deg_per_g
    )


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"lateral_g": 0.0}, "lateral_g"),
        ({"lateral_g": float("nan")}, "lateral_g"),
        ({"warp_m": -0.01}, "warp_m"),
    ],
)
def test_bad_amplitudes_are_refused(kwargs, words):
    with pytest.raises(InvalidInputError, match=words):
        handling.handling(VKDS, **kwargs)


def test_no_roll_moment_no_roll_gradient():
    with pytest.raises(InvalidInputError, match="h"):
        handling.handling(VKDS.replace(h=0.0))


def test_quasi_static_wants_five_inputs():
    with pytest.raises(InvalidInputError, match="5 inputs"):
        handling.quasi_static(VKDS, [0.0, 0.0, 1.0])


# ---- road holding on a random road -----------------------------------------------------------


def test_the_random_road_runs_agree_with_the_exact_spectral_ride_value():
    # The same roads, integrator and channels, read for the body acceleration, against the
    # core's independent spectral integral (Monte-Carlo error of 4 seeds x 10 s: about 2 %).
    (value,) = handling._random_road_rms(
        VKDS, "C", 90.0, ["bounce_acc"], 4, 10.0, 2e-3, 2.0, progress=False
    )
    exact = kds.ride.rms_acceleration(VKDS, "C", 90.0).value
    assert value == pytest.approx(exact, rel=0.05)


def test_tyre_load_rms_scales_with_the_road_amplitude():
    # Class D has 4 times the PSD of C; the same seed is the same road scaled by 2, and the
    # model is linear.
    c = handling.tyre_load_rms(VKDS, "C", 90.0, seeds=2, duration=3.0, progress=False)
    d = handling.tyre_load_rms(VKDS, "D", 90.0, seeds=2, duration=3.0, progress=False)
    for wheel in handling.WHEELS:
        assert d[wheel] == pytest.approx(2 * c[wheel], rel=1e-9)
        assert 0 < c[wheel] < 1


def test_tyre_load_rms_refuses_bad_seeds():
    with pytest.raises(InvalidInputError, match="seeds"):
        handling.tyre_load_rms(VKDS, "C", 90.0, seeds=0)
