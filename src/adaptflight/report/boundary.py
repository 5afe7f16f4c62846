"""The report's failure-boundary section: for the PX4- and ArduPilot-tuned x500 and
for the thesis vehicle with the thesis's cascade (FS1), the largest loss of one motor's thrust,
payload and 1-cosine gust each controller survives (``adaptflight boundary``), baseline beside
its augmentations. Our results, not the thesis's.
"""

from __future__ import annotations

import html

from adaptflight.scenarios.autopilot import FAMILIES, AutopilotScenario, autopilot_boundary
from adaptflight.scenarios.full_vehicle import FullVehicleScenario, full_vehicle_boundary

__all__ = ["BOUNDARY_STUDIES", "boundary_dict", "boundary_html", "boundary_studies"]

#: (autopilot, family, metric, limit, lo, hi): what the section measures; "thesis" is the thesis
#: vehicle with the thesis's cascade (FS1: the disturbance at 7 s, 15 s).
BOUNDARY_STUDIES = (
    ("px4", "loss", "max_tilt_error_deg", 10.0, 0.0, 1.0),
    ("ardupilot", "loss", "max_tilt_error_deg", 10.0, 0.0, 1.0),
    ("px4", "gust", "horizontal_drift_m", 1.0, 0.0, 20.0),
    ("thesis", "loss", "horizontal_drift_m", 2.0, 0.0, 1.0),
    ("thesis", "payload", "horizontal_drift_m", 2.0, 0.0, 2.0),
    ("thesis", "gust", "horizontal_drift_m", 2.0, 0.0, 25.0),
)
SCHEMES = ("baseline", "l1", "l1pwc", "mrac")


def boundary_studies(progress=None, steps: int = 2) -> list[dict]:
    """Every study of :data:`BOUNDARY_STUDIES` for every scheme (6 s runs, fault at 2 s)."""
    out = []
    total = len(BOUNDARY_STUDIES) * len(SCHEMES)
    i = 0
    for ap, fam, metric, limit, lo, hi in BOUNDARY_STUDIES:
        row = {"autopilot": ap, "family": fam, "metric": metric, "limit": limit, "unit":
               FAMILIES[fam][0], "results": {}}  # fmt: skip
        for s in SCHEMES:
            if progress is not None:
                progress(f"boundary: {ap} {fam} {s}", i, total)
            i += 1
            if ap == "thesis":
                fv = FullVehicleScenario(adaptive=s != "baseline",
                                         scheme="l1" if s == "baseline" else s)  # fmt: skip
                row["results"][s] = full_vehicle_boundary(fv, fam, metric, limit, lo, hi,
                                                          steps=steps)  # fmt: skip
                continue
            sc = AutopilotScenario(autopilot=ap, scheme=s, t_fault=2.0, t_end=6.0)
            row["results"][s] = autopilot_boundary(sc, fam, metric, limit, lo, hi, steps=steps)
        out.append(row)
    return out


def boundary_dict(studies: list[dict]) -> list[dict]:
    """JSON form: per study, per scheme the boundary, its bracket and the text."""
    out = []
    for st in studies:
        res = {
            s: {"value": r.boundary, "bracket": list(r.bracket), "text": r.describe(st["unit"])}
            for s, r in st["results"].items()
        }
        out.append({**{k: v for k, v in st.items() if k != "results"}, "boundary": res})
    return out


def boundary_html(studies: list[dict]) -> str:
    parts = [
        "<h2 id='boundary'>Failure boundaries (our cases)</h2>",
        "<p>The largest disturbance at which the run stays ok within the stated envelope "
        "(batched bisection; <code>adaptflight boundary</code>). px4 / ardupilot: the x500 with "
        "the shipped parameter files, 6 s runs, the disturbance at 2 s; thesis: the thesis "
        "vehicle and cascade of Sec. 13.4 (FS1), the disturbance at 7 s of 15 s.</p>",
        "<table class='checks'><tr><th>autopilot</th><th>disturbance</th><th>envelope</th>"
        + "".join(f"<th>{s}</th>" for s in SCHEMES)
        + "</tr>",
    ]
    for st in studies:
        cells = "".join(
            f"<td>{html.escape(st['results'][s].describe(st['unit']))}</td>" for s in SCHEMES
        )
        parts.append(
            f"<tr><td>{st['autopilot']}</td><td>{html.escape(FAMILIES[st['family']][1])}</td>"
            f"<td>{st['metric']} &le; {st['limit']:g}</td>{cells}</tr>"
        )
    parts.append("</table>")
    return "".join(parts)
