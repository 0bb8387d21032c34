"""The paper's analysis, section by section, for ``kds reproduce``.

Every caption is built from the computed results; nothing is hard-coded but the scenario
definitions of MODEL.md §6.

What was asked for (:mod:`kds.reproduce.options`), the parameter table
(:mod:`kds.reproduce.parameters`), the modal section (:mod:`kds.reproduce.modes`), the
manoeuvres, pressure sweep, warp and bump (:mod:`kds.reproduce.time_domain`), the random roads
and ride comfort (:mod:`kds.reproduce.random_roads`) and the page's opening
(:mod:`kds.reproduce.page`) each have their module; :data:`SECTIONS` puts them in page order.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

from kds.identify.report import paper_section
from kds.report import Report, Section, run_report
from kds.reproduce.modes import modal_section
from kds.reproduce.options import Options
from kds.reproduce.page import ASSUMPTIONS, preamble
from kds.reproduce.parameters import parameters_section
from kds.reproduce.random_roads import ride_section, road_psd_section
from kds.reproduce.time_domain import (
    manoeuvre_section,
    pressure_section,
    sweep_pressures,
    warp_bump_section,
)
from kds.simulation import SimulationWarning
from kds.vehicle import Vehicle

__all__ = ["Options", "reproduce", "ASSUMPTIONS", "SECTIONS", "SectionSpec", "sweep_pressures"]


def _always(options: Options) -> bool:
    return True


@dataclass(frozen=True)
class SectionSpec:
    """One section of ``kds reproduce``: its name, its builder, the suspensions it needs and
    when it applies (e.g. ``lambda options: options.toml is None`` for the preset only).

    To add a section, append one to :data:`SECTIONS`.
    """

    name: str
    build: Callable[[dict[str, Vehicle], Options], Section]
    needs: tuple[str, ...] = ()
    when: Callable[[Options], bool] = _always


#: The sections of the report, in page order.
SECTIONS: list[SectionSpec] = [
    SectionSpec("parameters", lambda vehicles, _: parameters_section(vehicles)),
    SectionSpec("modes", modal_section),
    SectionSpec("manoeuvres", manoeuvre_section),
    SectionSpec("pressure", pressure_section, needs=("kds",)),
    SectionSpec("warp_bump", warp_bump_section),
    SectionSpec("road", road_psd_section),
    SectionSpec("ride", ride_section),
    # Identification against Table 1 (issue 13): about the paper's presets only.
    SectionSpec(
        "paper_fit",
        lambda _vehicles, options: paper_section(options.quick),
        when=lambda options: options.toml is None,
    ),
]


def _builder(
    spec: SectionSpec, vehicles: dict[str, Vehicle], options: Options
) -> Callable[[], Section]:
    def build() -> Section:
        return spec.build(vehicles, options)

    build.__name__ = spec.name
    return build


def reproduce(options: Options) -> Report:
    """Run the whole analysis and write the report; see :func:`kds.report.run_report`."""
    vehicles = options.vehicles()
    builders = [
        _builder(spec, vehicles, options)
        for spec in SECTIONS
        if all(n in vehicles for n in spec.needs) and spec.when(options)
    ]
    with warnings.catch_warnings():
        # Simulation warnings (an accumulator below its precharge) are quoted in the captions.
        warnings.simplefilter("ignore", SimulationWarning)
        return run_report(
            "kds: modal and dynamic analysis of a vehicle with kinetic dynamic suspension",
            builders,
            options.out_dir,
            preamble_html=lambda sections: preamble(options, vehicles, sections),
            progress=options.progress,
        )
