"""The Vehicle API: presets, TOML round trip, replace, validation of every kind of bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import kds
from kds.parameters import PARAMETERS, SECTIONS, used_parameters


@pytest.mark.parametrize(("suspension", "n"), [("kds", 32), ("conventional", 14)])
def test_linear_model_has_the_documented_shape(suspension, n):
    lin = kds.Vehicle.paper(suspension).linearize()
    assert lin.A.shape == (n, n)
    assert lin.B.shape == (n, 5)
    assert len(lin.state_names) == n
    assert lin.input_names == ("z_gA", "z_gB", "z_gC", "z_gD", "M_x")
    assert lin.state_names[:3] == ("z_s", "theta", "phi")


def test_paper_preset_has_every_parameter_with_provenance():
    names = [
        "m_s",
        "I_theta",
        "I_phi",
        "a",
        "b",
        "t_f",
        "t_r",
        "m_uf",
        "m_ur",
        "k_sf",
        "k_sr",
        "c_sf",
        "c_sr",
        "k_t",
        "k_arb_f",
        "k_arb_r",
        "eta_f",
        "eta_r",
        "l_1",
        "l_2",
        "K_h_f",
        "K_h_r",
        "I_bar",
        "rho",
        "E",
        "V_p",
        "P_p",
        "P_0",
        "D",
        "d",
        "n",
        "V_c0",
        "l_p",
        "d_p",
        "mu",
        "R_v",
        "K_v",
        "H",
        "h",
    ]
    assert sorted(PARAMETERS) == sorted(names)
    v = kds.Vehicle.paper()
    assert v.m_s == 1558.0 and v.I_theta == 2381.0 and v.I_phi == 600.0
    assert v.k_sf == 36.6e3 and v.P_0 == 40e5 and v.E == 1.4e9
    assert PARAMETERS["m_s"].provenance == "paper"
    assert PARAMETERS["eta_f"].provenance == "identified"
    for spec in PARAMETERS.values():
        assert spec.unit and spec.description and spec.provenance in ("paper", "identified")


def test_derived_hydraulic_constants_match_model_md():
    h = kds.Vehicle.paper().hydraulic_constants()
    assert h["area_top"] == pytest.approx(math.pi * 0.05**2 / 4)
    assert h["area_bottom"] == pytest.approx(math.pi * (0.05**2 - 0.03**2) / 4)
    assert h["pipe_resistance"] == pytest.approx(4.89e8, rel=2e-3)  # MODEL.md: R_p ≈ 4.9e8
    assert h["resistance"] == pytest.approx(2.2e9, rel=0.01)  # R = R_p + R_v ≈ 2.2e9
    assert h["gas_volume"] == pytest.approx(0.65e-3 * 20 / 40)
    assert h["compliance"] == pytest.approx(0.65e-3 * 0.5 / (1.4 * 40e5))


@pytest.mark.parametrize("suspension", ["kds", "conventional"])
def test_toml_round_trip_is_exact(tmp_path, suspension):
    v = kds.Vehicle.paper(suspension).replace(m_s=1234.5678901234567, H=1.0e13 / 3)
    path = tmp_path / "v.toml"
    v.to_toml(path)
    w = kds.Vehicle.from_toml(path)
    assert w == v
    assert w.to_toml() == v.to_toml()


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(0.5, 2.0), min_size=3, max_size=3))
def test_toml_round_trip_holds_for_arbitrary_values(tmp_path_factory, factors):
    v = kds.Vehicle.paper().replace(
        m_s=1558.0 * factors[0], k_t=381e3 * factors[1], V_c0=1e-4 * factors[2]
    )
    path = tmp_path_factory.mktemp("t") / "v.toml"
    v.to_toml(path)
    assert kds.Vehicle.from_toml(path) == v


def test_a_conventional_file_needs_only_its_own_parameters(tmp_path):
    lines = ["[vehicle]", 'suspension = "conventional"']
    for section, names in SECTIONS.items():
        chosen = [n for n in names if n in used_parameters("conventional")]
        if chosen:
            lines.append(f"[{section}]")
            lines += [f"{n} = {PARAMETERS[n].paper_value!r}" for n in chosen]
    path = tmp_path / "vcs.toml"
    path.write_text("\n".join(lines))
    v = kds.Vehicle.from_toml(path)
    assert v.n_states == 14
    with pytest.raises(kds.InvalidParameterError, match="needs"):
        v.replace(suspension="kds")


def _paper_toml(tmp_path, edit):
    text = kds.Vehicle.paper().to_toml()
    path = tmp_path / "v.toml"
    path.write_text(edit(text))
    return path


@pytest.mark.parametrize(
    ("edit", "culprit"),
    [
        (lambda t: t.replace("[body]", "[body]\nI_xx = 600.0"), "I_xx"),
        (lambda t: t.replace("m_s = 1558.0", ""), "m_s"),
        (lambda t: t.replace("m_s = 1558.0", 'm_s = "heavy"'), "m_s"),
        (lambda t: t.replace("[body]", "[body]\nk_t = 1.0").replace("k_t = 381000.0", ""), "k_t"),
    ],
    ids=["unknown-key", "missing-key", "not-a-number", "wrong-section"],
)
def test_bad_toml_keys_are_named(tmp_path, edit, culprit):
    with pytest.raises(kds.InvalidParameterError) as info:
        kds.Vehicle.from_toml(_paper_toml(tmp_path, edit))
    assert info.value.name == culprit
    assert culprit in str(info.value)


def test_unknown_section_and_bad_syntax(tmp_path):
    with pytest.raises(kds.InvalidParameterError, match=r"\[engine\]"):
        kds.Vehicle.from_toml(_paper_toml(tmp_path, lambda t: t + "\n[engine]\npower = 1.0\n"))
    with pytest.raises(kds.InvalidInputError, match="not valid TOML"):
        kds.Vehicle.from_toml(_paper_toml(tmp_path, lambda t: t + "\n= = =\n"))
    with pytest.raises(kds.InvalidParameterError, match="suspension"):
        kds.Vehicle.from_toml(_paper_toml(tmp_path, lambda t: t.replace('suspension = "kds"', "")))


@pytest.mark.parametrize(
    ("name", "value", "words"),
    [
        ("m_s", -1558.0, "must be > 0"),
        ("I_bar", 0.0, "must be > 0"),
        ("E", float("nan"), "finite"),
        ("k_t", float("inf"), "finite"),
        ("c_sf", -1.0, ">= 0"),
        ("P_0", 10e5, "precharge"),
        ("d", 0.05, "< D"),
        ("n", 2.0, "[1, 1.6"),
        ("l_p", 0.0, "> 0"),
        ("d_p", -0.01, "> 0"),
    ],
)
def test_bad_values_raise_value_errors_naming_key_and_value(name, value, words):
    with pytest.raises(kds.InvalidParameterError) as info:
        kds.Vehicle.paper().replace(**{name: value})
    err = info.value
    assert isinstance(err, ValueError) and isinstance(err, kds.KdsError)
    assert err.name == name
    assert words in str(err)
    if not math.isnan(value):
        assert err.value == value


def test_unknown_parameter_and_suspension():
    with pytest.raises(kds.InvalidParameterError, match="I_xx is not a parameter"):
        kds.Vehicle.paper().replace(I_xx=1.0)
    with pytest.raises(kds.InvalidParameterError, match="suspension"):
        kds.Vehicle.paper("hydropneumatic")


def test_p0_equal_to_precharge_is_allowed():
    v = kds.Vehicle.paper().replace(P_0=20e5)
    assert v.P_0 == v.P_p


def test_replace_returns_a_new_vehicle_and_leaves_the_old_one():
    v = kds.Vehicle.paper()
    w = v.replace(P_0=30e5)
    assert v.P_0 == 40e5 and w.P_0 == 30e5
    assert w.replace(suspension="conventional").n_states == 14
    with pytest.raises(AttributeError):
        v.m_s = 1.0
    assert not v.linearize().A.flags.writeable


def test_rhs_and_energy_refuse_bad_states():
    v = kds.Vehicle.paper()
    x = v.equilibrium()
    assert np.all(v.rhs(x) == 0.0)  # equilibrium is an equilibrium
    bad = x.copy()
    bad[5] = np.nan
    with pytest.raises(kds.InvalidInputError, match="z_C"):
        v.rhs(bad)
    with pytest.raises(kds.InvalidInputError, match="length 32"):
        v.rhs(x[:14])
    with pytest.raises(kds.InvalidInputError, match="M_x"):
        v.rhs(x, np.array([0, 0, 0, 0, np.inf]))
    emptied = x.copy()
    emptied[7] = 1.0  # beta_A = 1 rad: 6 cm stroke
    with pytest.raises(kds.InvalidInputError, match="empties a chamber"):
        v.energy(emptied)


def test_unreadable_toml_files_name_the_file(tmp_path):
    missing = tmp_path / "missing.toml"
    with pytest.raises(kds.InvalidInputError, match="missing.toml: cannot read") as info:
        kds.Vehicle.from_toml(missing)
    assert info.value.what == str(missing)
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b'[vehicle]\nsuspension = "kds"\n# caf\xe9\n')
    with pytest.raises(kds.InvalidInputError, match=r"latin.toml, line 3: is not UTF-8"):
        kds.Vehicle.from_toml(latin)
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (kds.vehicle.MAX_TOML_BYTES + 1))
    with pytest.raises(kds.InvalidInputError, match="larger than"):
        kds.Vehicle.from_toml(big)


@pytest.mark.parametrize("value", [True, "12", None, 10**400])
def test_parameters_that_are_not_real_numbers_are_refused_by_name(value):
    with pytest.raises(kds.InvalidParameterError) as info:
        kds.Vehicle.paper().replace(m_s=value)
    assert info.value.name == "m_s"


def test_out_of_range_parameters_carry_their_unit():
    with pytest.raises(kds.InvalidParameterError) as info:
        kds.Vehicle.paper().replace(m_s=-1.0)
    err = info.value
    assert (err.name, err.value, err.unit, err.reason) == ("m_s", -1.0, "kg", "must be > 0")
    assert str(err).endswith("kg")


@pytest.mark.parametrize("name", ["m_s", "k_t", "E", "H", "P_0"])
def test_absurd_magnitudes_are_refused_with_the_plausible_range(name):
    lo, hi = PARAMETERS[name].plausible
    preset = PARAMETERS[name].paper_value
    assert lo <= preset <= hi
    for value in (hi * 10, lo / 10 if lo > 0 else -1.0):
        with pytest.raises(kds.InvalidParameterError) as info:
            kds.Vehicle.paper().replace(**{name: value})
        assert info.value.name == name
