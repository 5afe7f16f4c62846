"""The self-contained HTML reproduction report: one page, figures embedded, no network.

``write_report(checks, out_dir, figures)`` writes ``report.html`` (a section per thesis chapter with
thesis value, ours, the deviation and the status of every check; the figures as embedded PNG;
the configuration and versions that produced it) and ``reproduction.json``.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import re
from pathlib import Path

from adaptflight._json import jsonable

__all__ = ["chapter_of", "write_report"]

_CHAPTERS = {
    9: "Ch. 9 - Augmented MRAC with an observer-like reference model (DC-8)",
    10: "Ch. 10 - Augmented L1 with an observer-like predictor (DC-8)",
    12: "Ch. 12 - Quadrotor nominal control and robustness",
    13: "Ch. 13 - Adaptive augmentation of the quadrotor",
    14: "Ch. 14 - Experiments (simulated pitch rig)",
}

_CSS = """
body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1100px;color:#222}
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:2em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;width:100%;font-size:.9em}
th,td{border:1px solid #ddd;padding:3px 6px;text-align:left}
th{background:#f3f3f3}td.num{text-align:right;font-variant-numeric:tabular-nums}
.match{color:#17702e}.differs{color:#a15c00;font-weight:600}.erratum{color:#8a2b8a}
.soft{color:#2b6a8a}figure{margin:1em 0}img{max-width:100%}
.loose{background:#fff3cd;color:#7a5b00;padding:0 4px;border-radius:3px;font-size:.85em}
pre{background:#f7f7f7;padding:.6em;overflow-x:auto;font-size:.85em}
"""

# marks the page as loaded and counts the images that decoded (checked by the browser test)
_JS = """
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  document.body.setAttribute('data-images-ok', String(ok));
  document.body.setAttribute('data-loaded', 'yes');
});
"""


def chapter_of(source: str) -> int | None:
    """Thesis chapter of a check's source (``"Table 13.4"`` -> 13), or None."""
    m = re.search(r"(?:Tables?|Figs?\.|Sec\.|Eq\.|Thm|Theorem)\s*\(?(\d+)\.\d+", source)
    return int(m.group(1)) if m else None


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def _row(c) -> str:
    dev = c.ours - c.thesis
    rel = f"{100 * dev / c.thesis:+.1f} %" if c.thesis else "-"
    if c.erratum:
        note = c.erratum
    elif c.status == "differs":
        note = c.reason or "reason not recorded (see docs/reproduction.md)"
    else:
        note = ""
    tol = html.escape(c.tolerance)
    if c.loose:  # a tolerance of 30 % or more: the match is weak evidence
        tol += ' <span class="loose" title="tolerance of 30 % or more">loose</span>'
    return (
        f"<tr><td>{html.escape(c.item)}</td><td>{html.escape(c.source)}</td>"
        f'<td class="num">{_fmt(c.thesis)}</td><td class="num">{_fmt(c.ours)}</td>'
        f'<td class="num">{_fmt(dev)}</td><td class="num">{rel}</td>'
        f"<td>{tol}</td>"
        f'<td class="{c.status}">{c.status}</td><td class="note">{html.escape(note)}</td></tr>'
    )


def write_report(
    checks,
    out_dir: str | Path,
    figures: dict[str, Path] | None = None,
    meta: dict | None = None,
    convergence: list | None = None,
    boundary: list | None = None,
) -> tuple[Path, Path]:
    """Write ``report.html`` and ``reproduction.json`` into ``out_dir``.

    Parameters
    ----------
    checks : list of Check
    out_dir : path
        Created if missing.
    figures : mapping of caption -> PNG path, optional
        Embedded as base64 (the page needs no other file).
    meta : dict, optional
        Configuration and versions, printed at the end and stored in the JSON.
    convergence : list of RateCheck, optional
        :func:`adaptflight.report.convergence.convergence_checks`: a section flagging the cases
        whose metrics move by more than 2 % at 2x/4x their rates.
    boundary : list, optional
        :func:`adaptflight.report.boundary.boundary_studies`: the failure-boundary section.

    Returns
    -------
    (Path, Path)
        The HTML and JSON files.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    meta = dict(meta or {})
    meta.setdefault("generated", _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"))
    groups: dict[int | None, list] = {}
    for c in checks:
        groups.setdefault(chapter_of(c.source), []).append(c)
    counts = {
        s: sum(c.status == s for c in checks) for s in ("match", "differs", "erratum", "soft")
    }
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<title>adaptflight reproduction report</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>adaptflight: thesis results beside ours</h1>",
        "<p>Thesis: <em>Adaptive control of multirotor UAVs</em>. Each row names where the thesis",
        " prints the value, our value, the deviation and the tolerance of the check; reasons for",
        " every difference are in <code>docs/reproduction.md</code>.</p>",
        f"<p id='summary'>{counts['match']} match, {counts['differs']} differ, "
        f"{counts['erratum']} thesis errata, {counts['soft']} not judged (soft).</p>",
    ]
    head = (
        "<tr><th>item</th><th>source</th><th>thesis</th><th>ours</th><th>ours - thesis</th>"
        "<th>rel.</th><th>tolerance</th><th>status</th><th>note</th></tr>"
    )
    figs: dict[int | None, list] = {}
    for caption, path in (figures or {}).items():
        figs.setdefault(chapter_of(caption), []).append((caption, path))
    for ch in sorted(set(groups) | set(figs), key=lambda k: (k is None, k or 0)):
        title = _CHAPTERS.get(ch, f"Ch. {ch}") if ch is not None else "Other checks and figures"
        parts.append(f"<h2 id='ch{ch or 0}'>{html.escape(title)}</h2>")
        if ch in groups:
            parts.append(f"<table class='checks'>{head}")
            parts += [_row(c) for c in groups[ch]]
            parts.append("</table>")
        for caption, path in figs.get(ch, []):  # each figure in its chapter's section
            data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
            parts.append(
                f"<figure><img alt='{html.escape(caption)}' src='data:image/png;base64,{data}'>"
                f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            )
    if convergence is not None:
        from adaptflight.report.convergence import convergence_html

        parts.append(convergence_html(convergence))
    if boundary is not None:
        from adaptflight.report.boundary import boundary_html

        parts.append(boundary_html(boundary))
    parts.append("<h2>Configuration and versions</h2>")
    parts.append(f"<pre id='meta'>{html.escape(json.dumps(meta, indent=2, default=str))}</pre>")
    parts.append(f"<script>{_JS}</script></body></html>")
    html_path = out / "report.html"
    html_path.write_text("".join(parts), encoding="utf-8")
    json_path = out / "reproduction.json"
    doc = {"meta": meta, "checks": [c.as_dict() for c in checks]}
    if convergence is not None:
        from adaptflight.report.convergence import convergence_dict

        doc["convergence"] = jsonable(convergence_dict(convergence))
    if boundary is not None:
        from adaptflight.report.boundary import boundary_dict

        doc["boundary"] = jsonable(boundary_dict(boundary))
    json_path.write_text(json.dumps(doc, indent=2, default=str))
    return html_path, json_path
