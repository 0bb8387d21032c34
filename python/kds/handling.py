"""Quasi-static handling figures of a vehicle: roll gradient, roll and warp stiffness, the
tyre load ratios of a steady corner and of a road warp.

All come from the linear model of MODEL.md §4 (``ẋ = A (x − x_eq) + B u``), at the
**quasi-static** state of a constant input ``u``: the state once the body, wheel, bar and
line transients have decayed (seconds), before the modes slower than
:data:`SLOW_TIME_CONSTANT` have moved. Those slow modes are the VKDS circuit's: the pressure
equalization through the cross-piston leakage (a time constant of about 4 min in the preset)
and the conserved fluid content (a zero root). Left to run for hours, the leakage would
equalize each cylinder's chambers and the interconnection would carry no roll moment; a
steady corner lasts seconds, so the quasi-static values are the ones a driver feels and a
tilt-table or steady-state cornering test measures. The VCS has no slow mode: its
quasi-static state is the static solution ``A Δx = −B u``.

How: ``A`` is balanced (a diagonal similarity, so pressures in Pa and strokes in m are on
comparable scales), reduced to a real Schur form ordered fast-first,
``A = Z [[T11, T12], [0, T22]] Zᵀ``; the slow coordinates ``Z2ᵀ Δx`` are held at their
equilibrium value 0 and the fast ones solve ``T11 y1 = −Z1ᵀ B u`` (a singular perturbation:
the slow modes are frozen on the fast time scale). A linear simulation of a roll-moment step
settles on this state within seconds (tested). Forces, moments and load ratios at that state
are the core's channels (:mod:`kds.simulation`), so no formula of the model is repeated here.

Definitions (SI; angles in rad unless the name says deg):

- roll gradient: body roll (deg) per g of steady lateral acceleration, the roll moment
  ``M_x = m_s h a_y`` of MODEL.md §6;
- roll stiffness: ``M_x / φ``, the body's roll to the ground, tyres included (the suspension
  and the tyres in series);
- front roll share: the front axle's part of the lateral load transfer,
  ``t_f ΔF_front / (t_f ΔF_front + t_r ΔF_rear)`` with ``ΔF`` the left − right tyre force;
- warp stiffness: the body's twisting moment (the ``warp_moment`` channel) per radian of road
  warp ``θ_w = w / t_f + w / t_r`` under the paper's warp (``z_gA = z_gD = w``,
  ``z_gB = z_gC = −w``), tyres included;
- tyre load ratio: the dynamic tyre force over the static wheel load (the
  ``tyre_load_ratio_*`` channels; −1 is a wheel about to lift).

On a random road the same ratio fluctuates; :func:`tyre_load_rms` is its RMS per wheel (the
road-holding measure), by Monte Carlo: ISO 8608 roads synthesized per seed
(:func:`kds.road.wheel_inputs`) drive the linear model, stepped exactly
(``method="exact"``: a first-order hold of the sampled road is exact), and the core's
``tyre_load_ratio_*`` channels are averaged after a warm-up. (The core's ride integrals give
the body acceleration only; this composes its road synthesis, integrator and channels.)

>>> import kds
>>> from kds import handling
>>> h = handling.handling(kds.Vehicle.paper())
>>> round(h.roll_gradient_deg_per_g, 2)
7.14
>>> h.roll_stiffness > handling.handling(kds.Vehicle.paper("conventional")).roll_stiffness
True
>>> rms = handling.tyre_load_rms(kds.Vehicle.paper(), "C", 90.0, seeds=2, duration=4.0)
>>> sorted(rms), bool(0.2 < rms["A"] < 0.6)
(['A', 'B', 'C', 'D'], True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from scipy.linalg import matrix_balance, schur

from kds import _core, road, scenarios
from kds import _validation as check
from kds._progress import bar
from kds.errors import InvalidInputError
from kds.ride import DEFAULT_DT, DEFAULT_WARMUP
from kds.road import RoadSpectrum
from kds.scenarios import G
from kds.vehicle import Vehicle

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "DEFAULT_LATERAL_G",
    "DEFAULT_WARP_M",
    "SLOW_TIME_CONSTANT",
    "WHEELS",
    "Handling",
    "handling",
    "handling_table",
    "quasi_static",
    "tyre_load_rms",
]

_F64 = npt.NDArray[np.float64]

#: Modes slower than this (s) are frozen in the quasi-static state (see the module docstring).
SLOW_TIME_CONSTANT = 60.0
#: Default steady lateral acceleration of the corner whose tyre loads are reported (g): the
#: paper's fishhook amplitude.
DEFAULT_LATERAL_G = 0.5
#: Default road warp amplitude w (m): the paper's warp input (eq. 27).
DEFAULT_WARP_M = 0.03
#: The wheel stations: A front left, B front right, C rear left, D rear right.
WHEELS = ("A", "B", "C", "D")
#: Default roads of :func:`tyre_load_rms`: with the default record, a 95 % interval of about
#: ±1.3 % (a front wheel, class C, 90 km/h; measured over 16 seeds).
DEFAULT_TYRE_LOAD_SEEDS = 8
#: Default record per road of :func:`tyre_load_rms` (s), after the warm-up.
DEFAULT_TYRE_LOAD_DURATION = 20.0
#: Cosines per track of its roads: 8 times fewer than the default, as fast to synthesize as
#: the run is to step, and still resolving the band 1000-fold.
TYRE_LOAD_COMPONENTS = 2048
#: Signs of the paper's road warp at A, B, C, D (as :func:`kds.scenarios.warp`).
_WARP_SIGNS = np.array([1.0, -1.0, -1.0, 1.0])


def quasi_static(vehicle: Vehicle, u: npt.ArrayLike) -> _F64:
    """The quasi-static deviation ``Δx`` of the state from equilibrium under a constant input.

    Parameters
    ----------
    vehicle : kds.Vehicle
    u : array_like
        The five inputs ``[z_gA, z_gB, z_gC, z_gD, M_x]`` (m, N m).

    Returns
    -------
    ndarray
        ``Δx`` (the state minus ``x_eq``), with the modes slower than
        :data:`SLOW_TIME_CONSTANT` left at equilibrium.

    Examples
    --------
    >>> import kds
    >>> from kds.handling import quasi_static
    >>> vcs = kds.Vehicle.paper("conventional")
    >>> dx = quasi_static(vcs, [0.01, 0.01, 0.01, 0.01, 0.0])   # the road 1 cm up
    >>> round(float(dx[vcs.state_names.index("z_s")]), 6)         # the body follows
    0.01
    """
    lin = vehicle.linearize()
    inputs = check.vector("u", u)
    if inputs.size != lin.B.shape[1]:
        raise InvalidInputError.of(
            "u", f"must hold {lin.B.shape[1]} inputs {list(lin.input_names)}, got {inputs.size}"
        )
    balanced, (scale, _) = matrix_balance(lin.A, permute=False, separate=True)
    slowest_rate = 1.0 / SLOW_TIME_CONSTANT
    t, z, n_fast = schur(
        balanced, output="real", sort=lambda re, im: math.hypot(re, im) >= slowest_rate
    )
    forcing = z.T @ ((lin.B @ inputs) / scale)
    fast = np.linalg.solve(t[:n_fast, :n_fast], -forcing[:n_fast])
    deviation: _F64 = scale * (z[:, :n_fast] @ fast)
    return deviation


#: The channels :func:`handling` reads of a quasi-static state.
_HANDLING_CHANNELS = [
    "roll",
    "warp_moment",
    *(f"{c}_{i}" for c in ("tyre_force", "tyre_load_ratio") for i in WHEELS),
]


def _channels(vehicle: Vehicle, u: _F64) -> dict[str, float]:
    """The core's channels :func:`handling` reads at the quasi-static state under ``u`` (a
    one-sample trajectory)."""
    n = vehicle.n_states
    x = (vehicle.equilibrium() + quasi_static(vehicle, u)).reshape(1, n)
    # Linear dynamics: the state is the linear model's quasi-static one.
    trajectory = _core.Trajectory(
        vehicle.core,
        np.zeros(1),
        x,
        u.reshape(1, -1).copy(),
        np.zeros((1, u.size)),
        None,
        [],
        (0, 0, 0, 0.0, 0.0),
        None,
        "linear",
    )
    channels = trajectory.channels(_HANDLING_CHANNELS)
    return {name: float(values[0]) for name, values in channels.items()}


@dataclass(frozen=True)
class Handling:
    """Quasi-static handling figures of one vehicle (see :mod:`kds.handling`).

    Attributes
    ----------
    suspension : str
    roll_gradient_deg_per_g : float
        Body roll per g of steady lateral acceleration (deg/g).
    roll_stiffness : float
        ``M_x / φ`` to the ground, tyres included (N m/rad).
    front_roll_share : float
        Front axle's share of the lateral load transfer (0..1).
    warp_stiffness : float
        Body twisting moment per radian of road warp, tyres included (N m/rad).
    lateral_g : float
        The corner of ``tyre_load_ratio_corner`` (g).
    warp_m : float
        The road warp amplitude of ``tyre_load_ratio_warp`` (m).
    tyre_load_ratio_corner : dict
        Tyre load ratio of each wheel (A, B, C, D) in that steady corner (left turn: the
        right wheels B, D load up).
    tyre_load_ratio_warp : dict
        Tyre load ratio of each wheel on that warp (A and D raised).
    """

    suspension: str
    roll_gradient_deg_per_g: float
    roll_stiffness: float
    front_roll_share: float
    warp_stiffness: float
    lateral_g: float
    warp_m: float
    tyre_load_ratio_corner: dict[str, float]
    tyre_load_ratio_warp: dict[str, float]

    @property
    def min_tyre_load_ratio(self) -> float:
        """The lowest tyre load ratio of the corner and the warp (−1: a wheel lifts)."""
        ratios = [*self.tyre_load_ratio_corner.values(), *self.tyre_load_ratio_warp.values()]
        return min(ratios)


def handling(
    vehicle: Vehicle,
    lateral_g: float = DEFAULT_LATERAL_G,
    warp_m: float = DEFAULT_WARP_M,
) -> Handling:
    """Roll gradient, roll and warp stiffness and tyre load ratios of ``vehicle``.

    Parameters
    ----------
    vehicle : kds.Vehicle
    lateral_g : float
        Steady lateral acceleration (g, > 0) of the corner whose tyre load ratios are given;
        the stiffnesses and the gradient do not depend on it (the model is linear).
    warp_m : float
        Road warp amplitude w (m, > 0) of the warp whose tyre load ratios are given.

    Returns
    -------
    Handling

    Raises
    ------
    InvalidInputError
        A lateral acceleration or warp that is not finite and > 0, or a vehicle without roll
        moment (h = 0: no roll gradient).
    """
    a_y = check.positive("lateral_g", lateral_g, "g") * G
    w = check.positive("warp_m", warp_m, "m")
    moment = float(vehicle.core.roll_moment(np.array([a_y]))[0])
    if moment == 0.0:
        raise InvalidInputError.of(
            "h", "is 0: a lateral acceleration puts no roll moment on the body (no roll gradient)"
        )
    corner = _channels(vehicle, np.array([0.0, 0.0, 0.0, 0.0, moment]))
    roll = corner["roll"]
    front = vehicle.t_f * (corner["tyre_force_A"] - corner["tyre_force_B"])
    rear = vehicle.t_r * (corner["tyre_force_C"] - corner["tyre_force_D"])
    warped = _channels(vehicle, np.append(w * _WARP_SIGNS, 0.0))
    warp_angle = w / vehicle.t_f + w / vehicle.t_r
    return Handling(
        suspension=vehicle.suspension,
        roll_gradient_deg_per_g=math.degrees(roll) / (a_y / G),
        roll_stiffness=moment / roll,
        front_roll_share=front / (front + rear),
        warp_stiffness=warped["warp_moment"] / warp_angle,
        lateral_g=a_y / G,
        warp_m=w,
        tyre_load_ratio_corner={i: corner[f"tyre_load_ratio_{i}"] for i in WHEELS},
        tyre_load_ratio_warp={i: warped[f"tyre_load_ratio_{i}"] for i in WHEELS},
    )


def handling_table(figures: list[Handling]) -> pd.DataFrame:
    """The figures of several vehicles as a table, one column per vehicle (its suspension)."""
    import pandas as pd

    rows: dict[str, dict[str, float]] = {}
    for h in figures:
        column = {
            "roll gradient (deg/g)": h.roll_gradient_deg_per_g,
            "roll stiffness (N m/rad)": h.roll_stiffness,
            "front share of roll moment": h.front_roll_share,
            "warp stiffness (N m/rad)": h.warp_stiffness,
        }
        for i in WHEELS:
            column[f"tyre load ratio {i}, {h.lateral_g:g} g corner"] = h.tyre_load_ratio_corner[i]
        for i in WHEELS:
            column[f"tyre load ratio {i}, {1e3 * h.warp_m:g} mm warp"] = h.tyre_load_ratio_warp[i]
        rows[h.suspension] = column
    return pd.DataFrame(rows)


def tyre_load_rms(
    vehicle: Vehicle,
    road_class: str | RoadSpectrum,
    speed_kmh: float,
    seeds: int = DEFAULT_TYRE_LOAD_SEEDS,
    duration: float = DEFAULT_TYRE_LOAD_DURATION,
    *,
    dt: float = DEFAULT_DT,
    warmup: float = DEFAULT_WARMUP,
    progress: bool = True,
) -> dict[str, float]:
    """RMS dynamic tyre load ratio of each wheel on an ISO 8608 road at constant speed.

    Monte Carlo over road seeds 0..seeds−1 (see :mod:`kds.handling`): the RMS over all seeds'
    records of the dynamic tyre force over the static wheel load.

    Parameters
    ----------
    vehicle : kds.Vehicle
    road_class : str or RoadSpectrum
        "A".."H" or the paper's names.
    speed_kmh : float
        km/h.
    seeds : int
        Roads (>= 1).
    duration : float
        Recorded time per road (s), after ``warmup``.
    dt : float
        Step and road sample spacing (s).
    warmup : float
        Discarded start (s): each run starts at equilibrium.
    progress : bool
        A tqdm bar over the seeds on a terminal.

    Returns
    -------
    dict
        Wheel (A, B, C, D) to RMS ratio (dimensionless; a ratio near 1/3 or more means the
        wheel often loses a third of its load).
    """
    channels = [f"tyre_load_ratio_{w}" for w in WHEELS]
    values = _random_road_rms(
        vehicle, road_class, speed_kmh, channels, seeds, duration, dt, warmup, progress
    )
    return dict(zip(WHEELS, values))


def _random_road_rms(
    vehicle: Vehicle,
    road_class: str | RoadSpectrum,
    speed_kmh: float,
    channels: list[str],
    seeds: int,
    duration: float,
    dt: float,
    warmup: float,
    progress: bool,
) -> list[float]:
    """The RMS of each channel over the records of ``seeds`` synthesized roads."""
    count = check.integer("seeds", seeds, 1, 10_000)
    record = check.positive("duration", duration, "s")
    settle = check.nonnegative("warmup", warmup, "s")
    step = check.positive("dt", dt, "s")
    squares = np.zeros(len(channels))
    samples = 0
    for seed in bar(range(count), progress=progress, desc="random road", unit="road", leave=False):
        wheels = road.wheel_inputs(
            vehicle,
            road_class,
            speed_kmh,
            settle + record,
            step,
            seed,
            n_components=TYRE_LOAD_COMPONENTS,
        )
        run = vehicle.simulate(
            scenarios.from_series(wheels.t, road=wheels.z),
            method="exact",
            dynamics="linear",
            dt=step,
        )
        kept = run.t >= settle - 1e-9
        values = np.stack([run[name][kept] for name in channels])
        squares += np.sum(values**2, axis=1)
        samples += values.shape[1]
    return [float(np.sqrt(total / samples)) for total in squares]
