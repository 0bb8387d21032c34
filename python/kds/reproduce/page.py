"""The report page's opening: what was run, the paper beside kds at a glance, the
model's assumptions."""

from __future__ import annotations

import html
from collections.abc import Sequence

from kds import paper
from kds.report import Section
from kds.reproduce.options import Options
from kds.vehicle import Vehicle

#: The model's assumptions, as the report states them.
ASSUMPTIONS = [
    "Small motions about static equilibrium: gravity drops out, angles are small, geometry is "
    "linear (MODEL.md §1–2).",
    "Linear springs, viscous dampers and point-contact tyres of stiffness k_t without damping; "
    "tyres never lift off (a dynamic tyre load ratio below −1 marks where a wheel would).",
    "Lateral manoeuvres enter as the equivalent roll moment M_x = m_s h a_y; no lateral, yaw or "
    "tyre-force dynamics.",
    "VKDS bars: each anti-roll bar is cut in the middle; a half-bar is a torsion spring K_h "
    "between the wheel arm (l_1) and the cylinder arm (l_2), with rotary inertia I_bar.",
    "Hydraulics: barotropic fluid of constant bulk modulus E in the chambers; lumped lines "
    "(inertance ρ l_p/A_p, laminar resistance 128 μ l_p/(π d_p⁴) plus a linear valve R_v, optional "
    "quadratic valve K_v); polytropic accumulators (index n) without the separator stop; "
    "cross-piston leakage 1/H.",
    "Where the paper and MODEL.md differ, MODEL.md is implemented: the paper's stiffness matrix "
    "(its eq. 6) is not symmetric and its hydraulic matrices are not given; its I_xx/I_yy labels "
    "are swapped (pitch 2381, roll 600 kg m²).",
]


def preamble(options: Options, vehicles: dict[str, Vehicle], sections: Sequence[Section]) -> str:
    """The page's opening: what was run, the paper comparison at a glance, the assumptions."""
    source = html.escape(options.toml) if options.toml else "the embedded paper preset"
    items = "".join(f"<li>{html.escape(a)}</li>" for a in ASSUMPTIONS)
    mode = "quick (fewer seeds, coarser grids)" if options.quick else "full"
    by_key = {s.key: s for s in sections}
    parts = [
        f"<p>Vehicle: {source}; suspensions: {', '.join(vehicles)}; run: {mode}. "
        "VCS = conventional springs, dampers and solid anti-roll bars; VKDS = kinetic dynamic "
        "suspension. Paper: " + html.escape(paper.source()) + ".</p>",
        "<h2 id='paper'>The paper beside kds</h2>",
    ]
    if "modes" in by_key and "accuracy" in by_key["modes"].data:
        identified = (
            "The parameters the paper does not give were identified (MODEL.md §5); with them "
            if options.toml is None
            else "For this vehicle (not the paper's preset) "
        )
        parts.append(
            f"<p>Table 1 (<a href='#modes'>modal section</a>): {identified}kds reproduces the "
            "paper's natural frequencies and damping ratios as follows — "
            + html.escape(by_key["modes"].data["accuracy"])
            + ".</p>"
        )
    verdicts = [v for s in sections for v in s.verdicts]
    if verdicts:
        claims = paper.figures()
        rows = "".join(
            f"<tr><td>{v.figure}</td>"
            f"<td class='text'>{html.escape(claims[v.figure].claim or '(inputs only)')}</td>"
            f"<td class='text'><span class='{v.answer}'>{v.answer}</span></td>"
            f"<td class='text'>{html.escape(v.evidence)}</td></tr>"
            for v in sorted(verdicts, key=lambda v: v.figure)
        )
        parts.append(
            "<table><tr><th>Fig.</th><th>the paper's claim</th><th>kds</th>"
            f"<th>computed</th></tr>{rows}</table>"
        )
    parts.append(f"<h2 id='assumptions'>Model assumptions</h2><ul>{items}</ul>")
    return "".join(parts)
