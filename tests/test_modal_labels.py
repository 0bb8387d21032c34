"""Mode labels and the display of real roots: one-to-one labels across a design sweep, bar
modes apart from hydraulic ones, the leakage root's time constant, and no ζ = −1 at zero."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import kds
from kds import modal

BODY = ("bounce", "pitch", "roll")
HOPS = ("hop-sync", "hop-front-rear", "hop-left-right", "hop-warp")


@pytest.mark.parametrize("P_0", [20e5, 30e5, 40e5, 60e5])
@pytest.mark.parametrize("V_p", [0.3e-3, 0.65e-3, 1.0e-3])
def test_a_design_sweep_names_each_body_and_hop_mode_once(P_0, V_p):
    vkds = kds.Vehicle.paper().replace(P_0=P_0, V_p=V_p)
    for method in ("eig", "det"):
        result = vkds.modes(method, band_hz=30.0)
        for name in BODY + HOPS:
            assert result.labels.count(name) == 1, (method, name, result.labels)
        assert all(m.damping_ratio >= 0.0 for m in result)


PATTERNS = np.array([[1, 1, 1, 1], [1, 1, -1, -1], [1, -1, 1, -1], [1, -1, -1, 1]])


@pytest.mark.parametrize("suspension", ["kds", "conventional"])
def test_labels_are_the_best_one_to_one_fit_of_the_shapes(suspension):
    vehicle = kds.Vehicle.paper(suspension)
    result = vehicle.modes("eig", band_hz=30.0)
    inertia = np.array([vehicle.params["m_s"], vehicle.params["I_theta"], vehicle.params["I_phi"]])
    for names, fit in (
        (BODY, lambda shape: inertia * np.abs(shape[:3]) ** 2),
        (
            HOPS,
            lambda shape: np.abs(PATTERNS @ shape[3:]) ** 2 / (4 * np.sum(np.abs(shape[3:]) ** 2)),
        ),
    ):
        group = [m for m in result if m.label in names]
        assert len(group) == len(names)
        scores = np.array([fit(np.asarray(m.shape)) for m in group])
        if names == BODY:
            scores = scores / scores.sum(axis=1, keepdims=True)
        given = sum(scores[i, names.index(m.label)] for i, m in enumerate(group))
        # No other one-to-one assignment fits the shapes better (all permutations).
        best = max(
            sum(scores[i, j] for i, j in enumerate(perm))
            for perm in itertools.permutations(range(len(names)))
        )
        assert given == pytest.approx(best, abs=1e-12)


def test_the_vcs_hops_keep_the_papers_order():
    labels = [m.label for m in kds.Vehicle.paper("conventional").modes("eig") if m.frequency_hz > 5]
    assert labels == ["hop-front-rear", "hop-left-right", "hop-sync", "hop-warp"]


def test_a_mode_whose_energy_is_in_the_bars_is_a_bar_mode():
    vkds = kds.Vehicle.paper()
    modes = vkds.modes("eig")
    bars = [m for m in modes if m.label == "bar"]
    assert bars and all(m.energy["bars"] >= m.energy["fluid"] for m in bars)
    assert all(m.energy["fluid"] > m.energy["bars"] for m in modes if m.label == "hydraulic")
    # The two axle modes near 13.5 and 21 Hz, once called hydraulic, hold more of their
    # energy in the half-bars than in the fluid.
    low = [m for m in bars if m.frequency_hz < 30]
    assert [round(m.frequency_hz, 1) for m in low] == [13.5, 21.0]
    assert all(m.energy["bars"] + m.energy["fluid"] > 0.5 for m in low)
    assert all(m.energy["bars"] > m.energy["fluid"] for m in low)


def test_the_leakage_root_is_the_cross_piston_equalisation():
    vkds = kds.Vehicle.paper()
    taus = []
    for H in (1e13, 2e13):
        leak = vkds.replace(H=H).modes("eig").by_label("leakage")
        assert len(leak) == 1
        taus.append(leak[0].time_constant_s)
    # τ ∝ H: the circuits equalise through the leakage resistance (about 4 min on the preset).
    assert taus[0] == pytest.approx(237.0, rel=0.01)
    assert taus[1] / taus[0] == pytest.approx(2.0, rel=0.01)
    text = modal.describe(vkds.modes("eig").by_label("leakage")[0])
    assert "τ = 237 s (4.0 min)" in text and "leakage" in text


def test_zero_roots_never_read_as_negative_damping():
    cases = [
        kds.Vehicle.paper(),
        kds.Vehicle.paper().replace(H=1e15),
        kds.Vehicle.paper("conventional").replace(k_sf=0.0, k_sr=0.0),
    ]
    for vehicle in cases:
        for method in ("eig", "det"):
            for m in vehicle.modes(method, band_hz=30.0):
                assert m.damping_ratio >= 0.0, (vehicle, method, m)
                if not m.oscillatory:
                    assert m.time_constant_s > 0.0
                    assert "ζ" not in modal.describe(m)
    zero = [m for m in kds.Vehicle.paper().modes("eig") if m.eigenvalue == 0][0]
    assert math.isinf(zero.time_constant_s)
    assert "fluid volume is conserved" in modal.describe(zero)
