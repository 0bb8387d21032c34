"""Modal analysis: eig vs det roots, the argument-principle certificate, labels, the zero root,
distributed → lumped lines, plots, CLI and bad input."""

from __future__ import annotations

import inspect
import json
import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from modal_reference import a_hat_reference

import kds
import kds.cli
from kds import _core, modal
from kds.errors import InvalidInputError, KdsError

BAND = 30.0


@pytest.fixture(scope="module")
def vkds():
    return kds.Vehicle.paper("kds")


@pytest.fixture(scope="module")
def vcs():
    return kds.Vehicle.paper("conventional")


@pytest.fixture(scope="module", params=["kds", "conventional"])
def vehicle(request):
    return kds.Vehicle.paper(request.param)


def _close(a: complex, b: complex, rel: float) -> bool:
    return abs(a - b) <= rel * max(abs(a), abs(b), 1.0)


def test_eig_and_det_roots_agree(vehicle):
    eig = vehicle.modes("eig", band_hz=BAND)
    det = vehicle.modes("det", band_hz=BAND)
    assert len(eig) == len(det) > 0
    for a, b in zip(eig, det, strict=True):
        assert _close(a.eigenvalue, b.eigenvalue, 1e-8), (a.eigenvalue, b.eigenvalue)
        assert a.label == b.label
        # The same shape up to rounding (both normalized to 1 at the largest entry).
        np.testing.assert_allclose(a.shape, b.shape, atol=1e-6)
    # Every eigenvalue of the full A inside the disk is a root (the built-in check of MODEL.md).
    lam = np.linalg.eigvals(vehicle.linearize().A)
    inside = lam[np.abs(lam) <= 2 * math.pi * BAND]
    assert len(det.roots) == len(inside)
    for z in inside:
        assert min(abs(det.roots - z)) <= 1e-6 * max(abs(z), 1.0)


def test_certificate_counts_zeros_minus_poles(vkds, vcs):
    res = vkds.modes("det")
    assert res.winding + res.poles == len(res.roots)
    # The six lumped poles: L s + R = 0 and C_a s (L s + R) + 2 = 0, once per circuit.
    poles = modal.lumped_poles(vkds)
    h = vkds.hydraulic_constants()
    L, R, Ca = h["inertance"], h["resistance"], h["compliance"]
    assert len(poles) == 6
    for p in poles:
        assert min(abs(L * p + R), abs(Ca * p * (L * p + R) + 2)) < 1e-9 * R
    assert res.poles == int(np.sum(np.abs(poles) < 2 * math.pi * 30))
    assert vcs.modes("det").poles == 0
    # A band without the body modes: an annulus, certified on two circles.
    annulus = vkds.modes("det", band_hz=(5.0, 30.0))
    assert [m.label for m in annulus][:4] == [
        "hop-warp",
        "hop-left-right",
        "hop-front-rear",
        "hop-sync",
    ]
    assert annulus.winding + annulus.poles == len(annulus.roots) == 12


def test_a_hat_equals_the_numpy_reference(vehicle):
    for s in (-3 + 40j, 1 + 5j, -50 + 300j, 2.5 - 7j):
        got = modal.a_hat(vehicle, s)
        ref = a_hat_reference(vehicle, s)
        assert got.shape == ref.shape == ((26, 26) if vehicle.suspension == "kds" else (14, 14))
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_log_abs_det_equals_numpy_slogdet_of_the_26x26(vehicle):
    points = np.array([-3 + 40j, 1 + 5j, -50 + 300j, 2.5 - 7j])
    for lines in modal.LINES:
        got = modal.log_abs_det(vehicle, points, lines)
        for s, value in zip(points, got, strict=True):
            A = modal.a_hat(vehicle, s, lines)
            sign, ref = np.linalg.slogdet(s * np.eye(A.shape[0]) - A)
            assert value == pytest.approx(ref, rel=1e-10, abs=1e-8)
    # Any shape in, the same shape out.
    grid = np.linspace(-5, 1, 6)[:, None] + 1j * np.linspace(1, 50, 4)[None, :]
    assert modal.log_abs_det(vehicle, grid).shape == (6, 4)
    assert np.ndim(modal.log_abs_det(vehicle, 1 + 1j)) == 0


def test_one_and_two_threads_give_identical_arrays(vkds):
    s = np.linspace(-150, 10, 40)[:, None] + 1j * np.linspace(0, 190, 30)[None, :]
    for lines in modal.LINES:
        one = modal.log_abs_det(vkds, s, lines, threads=1)
        two = modal.log_abs_det(vkds, s, lines, threads=2)
        assert np.array_equal(one, two)
        assert np.array_equal(modal.dlog_det(vkds, s, lines, 1), modal.dlog_det(vkds, s, lines, 2))
        a, b = (modal.landscape(vkds, 30.0, 40, lines, threads=t) for t in (1, 2))
        assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    for bad in (0, 2000, 1.5, "2"):
        with pytest.raises(InvalidInputError) as err:
            modal.log_abs_det(vkds, s, threads=bad)
        assert err.value.what == "threads"


def test_landscape_is_the_cores_grid(vkds):
    land = modal.landscape(vkds, (2.0, 30.0), n=9)
    r = 2 * math.pi * 30.0
    assert land.radius == r
    assert (land.re[0], land.im[0], land.im[-1]) == (-r, 0.0, r)
    assert land.re[-1] == pytest.approx(0.05 * r, rel=1e-15)
    S = land.re[:, None] + 1j * land.im[None, :]
    assert np.array_equal(land.log_abs_det, modal.log_abs_det(vkds, S))
    with pytest.raises(InvalidInputError):
        modal.landscape(vkds, 30.0, n=1)


def test_constants_come_from_the_core():
    assert modal.LABELS == tuple(_core.MODE_LABELS)
    assert modal.SHAPE_DOFS == tuple(_core.SHAPE_DOFS) == tuple(kds.Vehicle.paper().state_names[:7])
    assert len(modal.SHAPE_SYMBOLS) == len(modal.SHAPE_DOFS)
    assert modal.LINES == tuple(_core.LINE_MODELS) == ("lumped", "distributed")
    assert modal.ENERGY_SHARES == ("body", "wheels", "bars", "fluid")
    assert modal.GRID == _core.SEARCH_GRID
    assert inspect.signature(modal.modes).parameters["grid"].default == _core.SEARCH_GRID
    assert modal.BAND_HZ == _core.SEARCH_BAND_HZ
    assert modal.Mode is _core.Mode and modal.SearchResult is _core.SearchResult


def test_modes_and_search_results_pickle(vkds):
    res = vkds.modes("det")
    raw = _core.modal_search(vkds.core, 0.0, 30.0, "lumped")
    for m in res:
        back = pickle.loads(pickle.dumps(m))
        assert isinstance(back, modal.Mode)
        assert (back.eigenvalue, back.label, back.energy) == (m.eigenvalue, m.label, m.energy)
        assert back.frequency_hz == m.frequency_hz
        assert back.damping_ratio == m.damping_ratio
        assert np.array_equal(back.shape, m.shape)
    back = pickle.loads(pickle.dumps(raw))
    assert np.array_equal(back.roots, raw.roots)
    assert (back.winding, back.poles, back.radii, back.newton_iterations) == (
        raw.winding,
        raw.poles,
        raw.radii,
        raw.newton_iterations,
    )
    assert [m.eigenvalue for m in back.modes] == [m.eigenvalue for m in raw.modes]
    assert "SearchResult(" in repr(raw) and "Mode(" in repr(raw.modes[0])
    again = pickle.loads(pickle.dumps(res))
    assert [m.eigenvalue for m in again] == [m.eigenvalue for m in res]


def test_mode_construction_and_with_eigenvalue(vkds):
    m = next(m for m in vkds.modes("det") if m.label == "roll")
    rebuilt = modal.Mode(m.eigenvalue, list(m.shape), m.label, m.energy)
    assert (rebuilt.frequency_hz, rebuilt.damping_ratio) == (m.frequency_hz, m.damping_ratio)
    assert m.oscillatory
    z = m.eigenvalue * (1 + 1e-3j)
    moved = m.with_eigenvalue(z)
    assert moved.eigenvalue == z and moved.label == "roll"
    assert moved.frequency_hz == abs(z) / (2 * math.pi)
    assert moved.damping_ratio == -z.real / abs(z)
    assert np.array_equal(moved.shape, m.shape)
    for args, what in [
        ((complex("nan"), m.shape, m.label, m.energy), "eigenvalue"),
        ((m.eigenvalue, m.shape[:6], m.label, m.energy), "shape"),
        ((m.eigenvalue, m.shape, "wobble", m.energy), "label"),
        ((m.eigenvalue, m.shape, m.label, {"body": 1.0}), "energy"),
    ]:
        with pytest.raises(InvalidInputError) as err:
            modal.Mode(*args)
        assert err.value.what == what


def test_jacobi_derivative_is_the_derivative_of_log_det(vkds):
    s, h = -2 + 30j, 1e-4
    d = modal.dlog_det(vkds, s)
    f = lambda z: modal.log_abs_det(vkds, z)  # noqa: E731
    assert d.real == pytest.approx((f(s + h) - f(s - h)) / (2 * h), rel=1e-5)
    assert -d.imag == pytest.approx((f(s + 1j * h) - f(s - 1j * h)) / (2 * h), rel=1e-5)


@settings(max_examples=25, deadline=None)
@given(st.floats(-200, 20), st.floats(0.1, 300))
def test_conjugate_symmetry(re, im):
    v = kds.Vehicle.paper()
    a, b = modal.log_abs_det(v, np.array([complex(re, im), complex(re, -im)]))
    assert a == pytest.approx(b, rel=1e-12, abs=1e-9)


def test_vcs_body_modes_are_bounce_roll_pitch(vcs):
    res = vcs.modes("eig")
    body = [m for m in res if m.frequency_hz < 3]
    assert [m.label for m in body] == ["bounce", "roll", "pitch"]
    assert [round(m.frequency_hz, 2) for m in body] == [1.49, 1.53, 1.84]
    wheels = [m for m in res if 5 < m.frequency_hz < 15]
    assert sorted(m.label for m in wheels) == sorted(
        ["hop-sync", "hop-front-rear", "hop-left-right", "hop-warp"]
    )
    for m in res:
        assert sum(m.energy.values()) == pytest.approx(1.0)
        assert m.energy["fluid"] == 0.0


def test_vkds_spectrum_matches_the_known_values(vkds):
    res = vkds.modes("eig")
    f = {m.label: m.frequency_hz for m in res if m.label in ("bounce", "pitch", "roll")}
    assert f["bounce"] == pytest.approx(1.493, abs=2e-3)
    assert f["roll"] == pytest.approx(1.643, abs=2e-3)
    assert f["pitch"] == pytest.approx(1.842, abs=2e-3)
    hydraulic = sorted(m.frequency_hz for m in res if m.frequency_hz > 50)
    assert hydraulic[0] == pytest.approx(103.3, abs=0.2)
    assert hydraulic[-1] == pytest.approx(1695.5, abs=1.0)
    for m in (m for m in res if m.frequency_hz > 50):
        # The energy says which: the 188 and 299 Hz modes are the half-bars' own.
        assert m.label == ("bar" if m.energy["bars"] >= m.energy["fluid"] else "hydraulic")
    assert {m.label for m in res if m.frequency_hz > 50} == {"bar", "hydraulic"}
    # 32 states: every root is accounted for (pairs twice, real roots once).
    assert sum(1 if not m.oscillatory else 2 for m in res) == 32


def test_zero_root_is_non_oscillatory_not_an_error(vkds):
    for method in ("eig", "det"):
        res = vkds.modes(method, band_hz=BAND)
        zero = [m for m in res if m.eigenvalue == 0]
        assert len(zero) == 1, method
        assert zero[0].label == "non-oscillatory"
        assert zero[0].frequency_hz == 0.0 and zero[0].damping_ratio == 1.0
        assert math.isinf(zero[0].time_constant_s)
        slow = [m for m in res if not m.oscillatory and m.eigenvalue != 0]
        assert [m.label for m in slow] == ["leakage"]
        assert slow[0].eigenvalue.real == pytest.approx(-0.0042, abs=1e-4)
        assert slow[0].damping_ratio == 1.0
        assert slow[0].time_constant_s == pytest.approx(-1 / slow[0].eigenvalue.real, rel=1e-12)
    # log|det| at the root itself is far below the landscape around it.
    assert modal.log_abs_det(vkds, 0.0) < modal.log_abs_det(vkds, 1.0) - 10


def test_distributed_lines_tend_to_lumped_as_lines_shorten(vkds):
    """Same l_p in both models: the line's own compliance (∝ l_p) is what the lumped model
    leaves out, so the roots must converge as l_p shrinks."""
    errors = []
    for l_p in (3.0, 0.3, 0.03):
        v = vkds.replace(l_p=l_p)
        lumped = v.modes("det", lines="lumped")
        dist = v.modes("det", lines="distributed")
        assert dist.winding + dist.poles == len(dist.roots) == len(lumped.roots)
        errors.append(
            max(
                abs(a.eigenvalue - b.eigenvalue) / max(abs(a.eigenvalue), 1.0)
                for a, b in zip(lumped, dist, strict=True)
            )
        )
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] > 1e-4  # the long lines do matter ...
    assert errors[2] < 1e-5  # ... and short ones do not


def test_paper_method_reports_its_misses(vkds):
    det = vkds.modes("det")
    paper = vkds.modes("paper")
    assert len(paper) + len(paper.missed) == len(det)
    for m in paper:
        assert min(abs(det.eigenvalues - m.eigenvalue)) < 1e-3 * max(abs(m.eigenvalue), 1.0)


def test_to_frame_is_laid_out_like_table_1(vkds):
    frame = vkds.modes("det").to_frame()
    assert list(frame.index) == [
        "f (Hz)",
        "ζ",
        "τ (s)",
        "z_s",
        "θ",
        "φ",
        "z_A",
        "z_B",
        "z_C",
        "z_D",
    ]
    assert "bounce" in frame.columns and "non-oscillatory" in frame.columns
    # Real roots read as time constants, not as f = 0 and a damping ratio.
    assert list(frame.loc[["f (Hz)", "ζ", "τ (s)"], "non-oscillatory"]) == ["—", "—", "∞"]
    assert frame.loc["τ (s)", "leakage"].endswith("min)")
    assert frame.loc["τ (s)", "bounce"] == "—"
    assert frame.loc["z_s", "bounce"] == "1.00"
    assert "i" in frame.loc["θ", "bounce"]
    assert modal.format_complex(0.56 - 0.21j) == "0.56 − 0.21i"
    numeric = vkds.modes("det").to_frame(numeric=True)
    assert numeric.loc["f (Hz)", "bounce"] == pytest.approx(1.493, abs=1e-3)


def test_plots_return_figures(vkds):
    from matplotlib.figure import Figure

    from kds.plots.modal import landscape, mode_shapes

    res = vkds.modes("det")
    fig = landscape(vkds, n=24, result=res)
    assert isinstance(fig, Figure) and len(fig.axes) >= 2
    assert isinstance(landscape(vkds, n=16, kind="contour", result=res), Figure)
    assert isinstance(mode_shapes(res), Figure)
    with pytest.raises(InvalidInputError) as err:
        landscape(vkds, kind="nope", result=res)
    assert err.value.what == "kind"
    with pytest.raises(InvalidInputError) as err:
        mode_shapes(res, which=[999])
    assert err.value.what == "which"


def test_cli_modes(capsys, tmp_path):
    assert kds.cli.main(["modes", "--suspension", "conventional"]) == 0
    assert "bounce" in capsys.readouterr().out
    assert kds.cli.main(["modes", "--method", "det", "--format", "json", "--band-hz", "12"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["winding"] + doc["poles"] == sum(2 if m["oscillatory"] else 1 for m in doc["modes"])
    assert kds.cli.main(["modes", "--format", "csv", "--method", "det"]) == 0
    assert capsys.readouterr().out.startswith("mode,")
    toml = tmp_path / "v.toml"
    kds.Vehicle.paper().to_toml(toml)
    assert kds.cli.main(["modes", "--toml", str(toml), "--method", "paper"]) == 0
    assert "missed" in capsys.readouterr().out
    assert kds.cli.main(["modes", "--band-hz", "5", "1"]) == 2  # an empty band: a kds error


@pytest.mark.parametrize(
    "band", [(0, 0), (-1, 10), (10, 5), (0, float("nan")), float("inf"), (1, 2, 3)]
)
def test_bad_band_raises(vkds, band):
    for method in ("eig", "det"):
        with pytest.raises(InvalidInputError) as err:
            vkds.modes(method, band_hz=band)
        assert err.value.what == "band_hz"


def test_bad_inputs_raise_kds_errors(vkds):
    with pytest.raises(InvalidInputError):
        modal.log_abs_det(vkds, np.array([1 + 1j, complex("nan")]))
    with pytest.raises(InvalidInputError):
        modal.log_abs_det(vkds, np.array([np.inf]))
    with pytest.raises(InvalidInputError):
        modal.log_abs_det(vkds, [1j], lines="wavy")
    for call, what in [
        (lambda: vkds.modes("magic"), "method"),
        (lambda: vkds.modes("eig", lines="distributed"), "lines"),
        (lambda: vkds.modes("det", lines="wavy"), "lines"),
        (lambda: modal.modes(vkds, "det", grid=2), "grid"),
        (lambda: modal.modes(vkds, "det", grid=48.0), "grid"),
        (lambda: vkds.modes("det").by_label("wobble"), "label"),
        (lambda: modal.log_abs_det(vkds, ["x"]), "s"),
        (lambda: modal.a_hat(vkds, "x"), "s"),
    ]:
        with pytest.raises(InvalidInputError) as err:
            call()
        assert err.value.what == what
    with pytest.raises(KdsError):
        _core.modal_search(vkds.core, 0.0, 30.0, "lumped", 2)
