"""The certified det search on every kind of valid vehicle the eig method handles (issue 10,
item 12): lossless lines, zero and extreme stiffnesses, each hydraulic and bar parameter at both
ends of its plausible range, random vehicles inside the ranges; the lumped det roots are the
eigenvalues of A (with multiplicity), and distributed lines certify over 0–1000 Hz."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kds
from kds.errors import InvalidParameterError
from kds.parameters import parameter_table

#: Parameters swept to both ends of their plausible range (hydraulics, bars, suspension).
CORNERS = (
    "D d V_c0 H rho E mu l_p d_p R_v V_p P_p P_0 n l_1 l_2 K_h_f K_h_r I_bar "
    "k_sf k_sr c_sf k_t m_uf"
).split()


def _assert_det_roots_are_the_eigenvalues(vehicle: kds.Vehicle, what: str) -> None:
    det = vehicle.modes("det")
    lo, hi = det.info["radii"]
    lam = np.linalg.eigvals(vehicle.linearize().A)
    want = sorted((z for z in lam if lo <= abs(z) <= hi), key=abs)
    got = list(det.roots)
    assert det.winding + det.poles == len(got), what
    assert len(got) == len(want), (what, got, want)
    for z in want:  # matched one to one: a double root must be found twice
        k = int(np.argmin([abs(g - z) for g in got]))
        assert abs(got[k] - z) <= 1e-6 * max(abs(z), 1.0), (what, z, got[k])
        got.pop(k)
    # The modes: one per pair or real root, with multiplicity, like eig's.
    eig = [m for m in vehicle.modes("eig") if lo <= abs(m.eigenvalue) <= hi]
    assert len(det) == len(eig), what
    for m in det:
        assert math.isfinite(m.frequency_hz) and math.isfinite(m.damping_ratio), what
        shares = sum(m.energy.values())
        # A free rigid-body motion (λ = 0 without springs) stores no energy: shares all 0.
        assert shares == pytest.approx(1.0) or (m.eigenvalue == 0 and shares == 0), what


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"R_v": 0.0, "mu": 0.0},  # lossless lines: poles of Y at 0 and on the imaginary axis
        {"R_v": 0.0, "mu": 0.0, "k_sf": 0.0, "k_sr": 0.0},
        {"k_sf": 0.0, "k_sr": 0.0},
        {"K_h_f": 1.0, "K_h_r": 1.0},
        {"K_h_f": 1e8, "K_h_r": 1e8},
        {"H": 1e30},  # no leakage: two zero roots
    ],
    ids=lambda c: ",".join(f"{k}={v:g}" for k, v in c.items()) or "paper",
)
def test_known_hard_kds_vehicles(changes):
    _assert_det_roots_are_the_eigenvalues(kds.Vehicle.paper().replace(**changes), str(changes))


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"k_sf": 0.0, "k_sr": 0.0},  # double zero root (bounce and pitch are free)
        {"k_sf": 0.0, "k_sr": 0.0, "k_arb_f": 0.0, "k_arb_r": 0.0},  # triple
        {"k_sf": 1e8, "k_sr": 1e8, "c_sf": 0.0, "c_sr": 0.0},
    ],
    ids=lambda c: ",".join(f"{k}={v:g}" for k, v in c.items()) or "paper",
)
def test_known_hard_conventional_vehicles(changes):
    vcs = kds.Vehicle.paper("conventional").replace(**changes)
    _assert_det_roots_are_the_eigenvalues(vcs, str(changes))


def test_double_zero_root_is_found_twice():
    vcs = kds.Vehicle.paper("conventional").replace(k_sf=0.0, k_sr=0.0)
    det = vcs.modes("det")
    zeros = [m for m in det if m.eigenvalue == 0]
    assert len(zeros) == 2
    assert all(m.label == "non-oscillatory" and m.damping_ratio == 1.0 for m in zeros)
    # Two independent shapes (bounce and pitch of the free body), not one twice.
    a, b = (np.asarray(m.shape) for m in zeros)
    assert np.linalg.matrix_rank(np.stack([a, b]), tol=1e-6) == 2


def test_every_parameter_corner():
    table = parameter_table()
    paper = kds.Vehicle.paper()
    checked = 0
    for name in CORNERS:
        for value in table.loc[name, "plausible"]:
            try:
                vehicle = paper.replace(**{name: value})
            except InvalidParameterError:
                continue  # e.g. d = 1 m > D: not a valid vehicle
            _assert_det_roots_are_the_eigenvalues(vehicle, f"{name}={value}")
            checked += 1
    assert checked >= 2 * len(CORNERS) - 4


def _draw(rng: np.random.Generator, suspension: str) -> dict[str, float]:
    """Every parameter of `suspension` log-uniform across its plausible range."""
    values = {}
    for name, row in parameter_table().iterrows():
        if row["used_by"] not in ("both", suspension):
            continue
        lo, hi = row["plausible"]
        if name in ("n", "h"):
            values[name] = float(rng.uniform(lo, hi))
        else:
            lo = lo if lo > 0 else hi * 1e-6
            values[name] = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
    return values


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_vehicles_inside_the_plausible_ranges(seed):
    rng = np.random.default_rng(seed)
    for suspension in ("kds", "conventional"):
        paper = kds.Vehicle.paper(suspension)
        for _ in range(200):
            try:
                vehicle = paper.replace(**_draw(rng, suspension))
                break
            except InvalidParameterError:
                continue
        else:
            pytest.fail("no valid draw")
        _assert_det_roots_are_the_eigenvalues(vehicle, f"seed {seed} {suspension}")


def test_distributed_lines_certify_up_to_1000_hz():
    vkds = kds.Vehicle.paper()
    dist = vkds.modes("det", lines="distributed", band_hz=(0, 1000))
    assert dist.winding + dist.poles == len(dist.roots) == 60
    # The body modes barely see the lines' own compliance: close to the lumped ones.
    lumped = {m.label: m for m in vkds.modes("eig") if m.frequency_hz < 3}
    for m in dist:
        if m.label in ("bounce", "pitch", "roll"):
            assert m.frequency_hz == pytest.approx(lumped[m.label].frequency_hz, rel=2e-2)
