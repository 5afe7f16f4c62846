"""The report's convergence section: every registered case at 2x and 4x its rates.

A case whose metrics move by more than :data:`~adaptflight.scenarios.case_analysis.RATE_TOLERANCE`
is flagged; cases with nothing step-dependent say why they were not rerun.
"""

from __future__ import annotations

import html

from adaptflight.scenarios.case_analysis import RATE_TOLERANCE, RateCheck, check_rate
from adaptflight.scenarios.cases import get_case, list_cases

__all__ = ["convergence_checks", "convergence_html", "convergence_dict"]


def convergence_checks(progress=None, factors: tuple[int, ...] = (2, 4)) -> list[RateCheck]:
    """:func:`check_rate` of every registered case; ``progress(stage, done, total)``."""
    ids = [cid for cid, _ in list_cases()]
    out = []
    for i, cid in enumerate(ids):
        if progress is not None:
            progress(f"convergence: {cid}", i, len(ids))
        out.append(check_rate(get_case(cid), factors))
    return out


def _refined(rc: RateCheck) -> str:
    keys = sorted({k for f, (ov, _) in rc.runs.items() if f != 1 for k in ov} - {"scenario.engine"})
    return ", ".join(keys)


def convergence_dict(checks: list[RateCheck]) -> list[dict]:
    """JSON form: per case the refined settings, the change of every metric, the flags."""
    return [
        {
            "case": rc.case_id,
            "refined": _refined(rc) or None,
            "relative_change": rc.change,
            "flagged": rc.flagged,
            "converged": rc.converged,
            "reason": rc.reason or None,
        }
        for rc in checks
    ]


def convergence_html(checks: list[RateCheck]) -> str:
    """The section: one row per case, flagged rows marked."""
    tol = f"{100 * RATE_TOLERANCE:g} %"
    rows = []
    for rc in checks:
        if rc.reason:
            state, worst = "not rerun", html.escape(rc.reason)
        else:
            state = "NOT converged" if rc.flagged else "converged"
            finite = [v for v in rc.change.values() if v == v]
            worst = f"{100 * max(finite, default=0.0):.3g} %"
            if rc.flagged:
                worst += " (" + ", ".join(html.escape(k) for k in rc.flagged) + ")"
        cls = "differs" if rc.flagged else "match"
        rows.append(
            f"<tr class='{cls}'><td>{html.escape(rc.case_id)}</td>"
            f"<td>{html.escape(_refined(rc))}</td><td>{worst}</td><td>{state}</td></tr>"
        )
    n_flag = sum(bool(rc.flagged) for rc in checks)
    return (
        "<h2 id='convergence'>Convergence in the step</h2>"
        f"<p>Every case rerun at 2x and 4x its rates; a metric that moves by more than {tol} is "
        f"flagged. {n_flag} of {len(checks)} cases flagged.</p>"
        "<table class='checks'><tr><th>case</th><th>refined</th><th>largest change</th>"
        "<th>status</th></tr>" + "".join(rows) + "</table>"
    )
