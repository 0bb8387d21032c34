"""``kds modes`` and ``kds spectrum``: natural frequencies, damping ratios and mode
shapes, and the eigenvalues of the linear model."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from kds import modal
from kds.cli._parser import Formatter, add_vehicle_options, nonnegative, vehicles_of


def _modes(args: argparse.Namespace) -> int:
    (vehicle,) = vehicles_of(args)
    band = args.band if len(args.band) > 1 else args.band[0]
    result = modal.modes(vehicle, method=args.method, band_hz=band, lines=args.lines)
    if args.format == "json":
        print(result.to_json())
    elif args.format == "csv":
        print(result.to_frame().to_csv(), end="")
    else:
        band_text = (
            "all" if result.band_hz is None else f"{result.band_hz[0]:g}-{result.band_hz[1]:g} Hz"
        )
        print(
            f"{vehicle.suspension} vehicle, method {result.method}, {result.lines} lines, "
            f"band {band_text}"
        )
        if result.winding is not None:
            print(
                f"certificate: winding {result.winding} + poles {result.poles} = "
                f"{result.winding + (result.poles or 0)} roots, found {len(result.roots)}"
            )
        if result.method == "paper":
            print(
                f"Nelder-Mead missed {len(result.missed)} of the certified roots: "
                + ", ".join(f"{z:.4g}" for z in result.missed)
            )
        print(result.to_frame().to_string())
    return 0


def add_modes(sub: Any) -> None:
    modes = sub.add_parser(
        "modes",
        help="natural frequencies, damping ratios and mode shapes (the paper's Table 1)",
        formatter_class=Formatter,
    )
    add_vehicle_options(modes, default="kds", both=False)
    modes.add_argument(
        "--method",
        choices=modal.METHODS,
        default="eig",
        help="eig: eigenvalues of A; det: certified roots of det(sI - A(s)); paper: the "
        "paper's Nelder-Mead",
    )
    modes.add_argument(
        "--lines",
        choices=modal.LINES,
        default="lumped",
        help="line model of the pipes (distributed: det and paper only)",
    )
    modes.add_argument("--format", choices=("table", "csv", "json"), default="table", help="output")
    modes.add_argument(
        "--band",
        "--band-hz",  # its former name
        type=nonnegative,
        nargs="+",
        default=list(modal.BAND_HZ),
        metavar="F",
        help="natural-frequency band in Hz: F_HI or F_LO F_HI (the paper's)",
    )
    modes.set_defaults(run=_modes)


#: An eigenvalue this small relative to the largest is a zero root (a conserved quantity).
_ZERO_ROOT = 1e-9


def _spectrum(args: argparse.Namespace) -> int:
    for vehicle in vehicles_of(args):
        lam = vehicle.linearize().eigenvalues()
        zero = _ZERO_ROOT * float(np.max(np.abs(lam)))
        print(f"{vehicle.suspension} vehicle: {vehicle.n_states} states, linear spectrum")
        print(f"  {'f (Hz)':>10}  {'zeta':>8}  {'tau (s)':>10}  {'Re (1/s)':>12}  {'Im (1/s)':>12}")
        for value in lam:
            if value.imag < 0:
                continue
            if abs(value) <= zero:  # not a mode: a quantity the model conserves
                print(f"  {'-':>10}  {'-':>8}  {'inf':>10}  {0.0:12.4g}  {0.0:12.4g}  zero root")
            elif value.imag == 0:  # non-oscillatory: a decay of time constant tau
                tau = -1.0 / value.real
                print(f"  {'-':>10}  {'-':>8}  {tau:10.4g}  {value.real:12.4g}  {0.0:12.4g}  real")
            else:
                f_hz = abs(value) / (2 * np.pi)
                zeta = -value.real / abs(value)
                print(
                    f"  {f_hz:10.3f}  {zeta:8.4f}  {'-':>10}  {value.real:12.4g}  "
                    f"{value.imag:12.4g}"
                )
        print()
    return 0


def add_spectrum(sub: Any) -> None:
    spectrum = sub.add_parser(
        "spectrum",
        help="eigenvalues of the linear model: f (Hz) and damping ratio, or a time constant",
        formatter_class=Formatter,
    )
    add_vehicle_options(spectrum)
    spectrum.set_defaults(run=_spectrum)
