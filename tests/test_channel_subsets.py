"""Channel subsets: a result derives only the channels asked for, with the values of the full
derivation bit for bit; unknown names are refused with the close matches."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import kds
from kds import scenarios
from kds.errors import InvalidInputError, MemoryLimitError, UnknownChannelError
from kds.simulation import SimResult
from kds.study.metrics import _manoeuvre_metrics

#: (suspension, dynamics, energy): every kind of run whose channels differ.
RUNS = [
    ("kds", "nonlinear", True),
    ("kds", "nonlinear", False),
    ("kds", "linear", False),
    ("conventional", "nonlinear", True),
    ("conventional", "linear", False),
]


def _run(suspension: str, dynamics: str = "nonlinear", energy: bool = False) -> SimResult:
    vehicle = kds.Vehicle.paper(suspension)
    return vehicle.simulate(
        scenarios.fishhook(duration=1.0), t_end=0.3, dynamics=dynamics, energy=energy
    )


def _fresh(result: SimResult) -> SimResult:
    """The same run with nothing derived yet."""
    clone: SimResult = pickle.loads(pickle.dumps(result))
    return clone


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


@pytest.fixture(scope="module")
def runs() -> dict[tuple[str, str, bool], SimResult]:
    return {key: _run(*key) for key in RUNS}


@pytest.mark.parametrize("key", RUNS, ids=["-".join(map(str, k)) for k in RUNS])
def test_each_channel_alone_is_the_full_derivation_bit_for_bit(runs, key):
    result = runs[key]
    full = result.trajectory.channels()
    assert list(full) == result.channels == result.trajectory.channel_names
    assert ("energy_residual" in full) == key[2]
    for name, column in full.items():
        one = _fresh(result)[name]
        assert one.shape == result.t.shape
        np.testing.assert_array_equal(_bits(one), _bits(column), err_msg=name)
    # All of them in one call, in reverse order: the same values, in the order asked.
    names = list(reversed(full))
    selected = _fresh(result).select(names)
    assert list(selected) == names
    for name in names:
        np.testing.assert_array_equal(_bits(selected[name]), _bits(full[name]), err_msg=name)


def test_select_keeps_the_order_asked_once_each_and_caches_read_only_arrays(runs):
    result = _fresh(runs[("kds", "nonlinear", True)])
    got = result.select(["P_a1", "roll", "energy_stored", "roll", "bounce_acc"])
    assert list(got) == ["P_a1", "roll", "energy_stored", "bounce_acc"]
    assert all(not a.flags.writeable for a in got.values())
    # Cached: indexing and a later select return the same arrays, the core is not asked again.
    assert result["roll"] is got["roll"]
    assert result.select(["bounce_acc"])["bounce_acc"] is got["bounce_acc"]
    np.testing.assert_array_equal(got["roll"], result.states[:, result.state_names.index("phi")])
    assert result.select([]) == {}


def test_only_what_is_asked_is_derived_and_counted(runs):
    """The memory limit sees the columns a request derives: under a limit one column fits, the
    roll is derived while every channel, or an acceleration (which needs the 32 derivatives
    while it is derived), is refused."""
    result = _fresh(runs[("kds", "nonlinear", True)])
    n = len(result)
    try:
        kds.set_memory_limit(2 * n * 8)
        assert result["roll"].shape == (n,)
        assert result.select(["roll_rate", "M_h"])["M_h"].shape == (n,)
        with pytest.raises(MemoryLimitError, match="trajectory channels") as info:
            result["roll_acc"]
        assert info.value.bytes == (1 + 32) * n * 8
        with pytest.raises(MemoryLimitError, match="trajectory channels"):
            result.trajectory.channels()
        with pytest.raises(MemoryLimitError):
            result.to_frame()
    finally:
        kds.set_memory_limit(None)
    assert result["roll_acc"].shape == (n,)


def test_listing_the_channels_derives_none(runs):
    vcs = _fresh(runs[("conventional", "linear", False)])
    vkds = _fresh(runs[("kds", "nonlinear", True)])
    try:
        kds.set_memory_limit(1)  # any derivation would be refused
        assert vcs.channels == vcs.trajectory.channel_names
        assert "roll" in vcs and "P_ft" not in vcs and "energy_stored" not in vcs
        assert "P_ft" in vkds and "energy_stored" in vkds
        assert list(vcs) == vcs.channels
    finally:
        kds.set_memory_limit(None)


def test_an_unknown_channel_names_itself_and_its_close_matches(runs):
    result = _fresh(runs[("kds", "nonlinear", False)])
    with pytest.raises(UnknownChannelError) as info:
        result["roll_ratee"]
    err = info.value
    assert isinstance(err, KeyError) and isinstance(err, InvalidInputError)
    assert err.channel == "roll_ratee" and err.what == 'channel "roll_ratee"'
    assert "did you mean roll_rate?" in err.reason
    assert "available: bounce, bounce_rate, bounce_acc" in str(err)
    assert str(err).startswith('channel "roll_ratee": not a channel of this kds vehicle')
    # A bad name in a list is refused as a whole; nothing of it is derived.
    with pytest.raises(UnknownChannelError, match="did you mean tyre_force_A, tyre_force_B"):
        result.select(["roll", "tyre_force"])
    with pytest.raises(UnknownChannelError, match="did not track the energy"):
        result["energy_residual"]
    with pytest.raises(UnknownChannelError, match="no KDS circuits"):
        _fresh(runs[("conventional", "nonlinear", True)])["P_a1"]
    with pytest.raises(InvalidInputError, match=r"single string 'roll' \(use \['roll'\]\)"):
        result.select("roll")
    with pytest.raises(UnknownChannelError, match="not a channel"):
        result.trajectory.channels(["roll", "nope"])


def test_a_result_pickles_with_or_without_derived_channels(runs):
    result = _fresh(runs[("kds", "nonlinear", True)])
    roll = result["roll"]
    clone = pickle.loads(pickle.dumps(result))
    np.testing.assert_array_equal(clone["roll"], roll)
    np.testing.assert_array_equal(clone["energy_residual"], result["energy_residual"])
    # A result pickled before subsets carried None for its (then all-or-nothing) cache.
    state = result.__getstate__()
    state["_derived"] = None
    old = SimResult.__new__(SimResult)
    old.__setstate__(state)
    np.testing.assert_array_equal(old["roll"], roll)


@pytest.mark.parametrize("suspension", kds.SUSPENSIONS)
def test_study_metrics_from_one_subset_equal_those_of_every_channel(suspension):
    result = _run(suspension)
    full = result.trajectory.channels()
    wheels = "ABCD"
    expected = {
        "peak_roll_deg": math.degrees(float(np.max(np.abs(full["roll"])))),
        "peak_roll_rate_deg_s": math.degrees(float(np.max(np.abs(full["roll_rate"])))),
        "peak_deflection_mm": 1e3
        * max(float(np.max(np.abs(full[f"deflection_{w}"]))) for w in wheels),
        "min_tyre_load_ratio": min(float(np.min(full[f"tyre_load_ratio_{w}"])) for w in wheels),
        **{f"peak_tyre_force_{w}": float(np.max(np.abs(full[f"tyre_force_{w}"]))) for w in wheels},
    }
    chambers = [full[c] for c in ("P_ft", "P_fb", "P_rt", "P_rb") if c in full]
    got = _manoeuvre_metrics(_fresh(result))
    peak_pressure = got.pop("peak_pressure_bar")
    assert got == expected
    if suspension == "kds":
        assert peak_pressure == max(float(np.max(np.abs(c))) for c in chambers) / 1e5
    else:
        assert math.isnan(peak_pressure)
