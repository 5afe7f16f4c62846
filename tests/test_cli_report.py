"""The reproduction report and the CLI that prints it."""

import json

from typer.testing import CliRunner

from adaptflight.cli import app
from adaptflight.report import Check, nominal_design_checks


def test_check_status_rules():
    assert Check("a", "s", 2.0, 2.05, rel=0.03).status == "match"
    assert Check("a", "s", 2.0, 2.1, rel=0.03).status == "differs"
    assert Check("a", "s", 2.0, 2.09, abs_=0.1).status == "match"
    assert Check("a", "s", 1.2, 250.0, erratum="why").status == "erratum"
    assert Check("a", "s", 2.0, 3.0).ratio == 1.5


def test_nominal_checks_cover_the_tables_and_all_reproduce():
    checks = nominal_design_checks()
    sources = {c.source for c in checks}
    assert {"Table 12.4", "Table 12.5", "Table 12.8", "Sec. 9.5"} <= sources
    # every non-erratum thesis value reproduces within its stated tolerance
    assert [c.item for c in checks if c.status == "differs"] == []
    errata = {c.item for c in checks if c.status == "erratum"}
    assert errata == {"DC-8 ||T_ur||_L1", "DC-8 P[0,0] of A^T P + P A = -I"}


def test_augmentation_checks_label_the_sign_slip():
    from adaptflight.report import augmentation_checks

    rows = {c.item: c for c in augmentation_checks()}
    assert rows["L1 ref. system K threshold, Lambda = 1"].status == "match"
    slip = rows["L1 ref. system K threshold, Lambda = 0.5"]
    assert slip.status == "erratum" and "+0.5 (223.2)" in slip.erratum


def test_cli_reproduce_json(use_cached_reproduction):
    result = CliRunner().invoke(app, ["reproduce", "--json"])
    assert result.exit_code == 0, result.output
    rows = json.loads(result.output)
    assert {"item", "thesis", "ours", "ratio", "status"} <= set(rows[0])
    assert any(r["source"] == "Table 12.4" for r in rows)


def test_every_differing_row_has_a_reason_and_loose_rows_are_marked(reproduction):
    # issue 14: every "differs" row carries its one-line reason; a tolerance of 30 % of the
    # thesis value or more is "loose" (rel >= 0.3, or abs >= 0.3 |thesis|)
    _, full = reproduction
    assert [c.item for c in full if c.status == "differs" and not c.reason] == []
    assert Check("a", "s", 1.0, 1.0, rel=0.3).loose and not Check("a", "s", 1.0, 1.0, rel=0.2).loose
    assert Check("a", "s", 0.1, 0.1, abs_=0.03).loose and not Check("a", "s", 1, 1, abs_=0.1).loose
    assert any(c.loose for c in full) and not all(c.loose for c in full)


def test_report_html_marks_reasons_loose_rows_and_chapters(reproduction, tmp_path):
    from adaptflight.report.html import write_report

    quick, _ = reproduction
    fig = tmp_path / "f.png"
    fig.write_bytes(b"\x89PNG\r\n\x1a\n")  # a stand-in image: only its placement is checked
    html_path, _ = write_report(quick, tmp_path, {"Fig. 13.6: a figure": fig})
    page = html_path.read_text()
    for c in quick:
        if c.status == "differs":
            assert c.reason[:40].replace("'", "&#x27;") in page
    assert 'class="loose"' in page
    # the Ch. 13 figure sits inside the Ch. 13 section, before the next chapter's heading
    ch13, ch14 = page.index("id='ch13'"), page.index("id='ch14'")
    assert ch13 < page.index("Fig. 13.6: a figure") < ch14


def test_cli_reproduce_table_with_monte_carlo_cells(use_cached_reproduction):
    result = CliRunner().invoke(app, ["reproduce", "--tables"])
    assert result.exit_code == 0, result.output
    assert "Table 12.4" in result.output and "erratum" in result.output
    assert "Table 12.13" in result.output and "soft (not judged" in result.output
    assert Check("a", "s", 1.0, 5.0, soft=True).status == "soft"


def test_cli_reproduce_out_in_one_process(use_cached_reproduction, tmp_path, monkeypatch):
    # --jobs 1 (and the default on a one-core machine): checks and figures in this process,
    # through all_figures (here one real figure, to keep the suite fast); the two-process
    # default is exercised by tests/test_report_browser.py's report
    import numpy as np

    import adaptflight.report.figures as fg

    def one(out_dir, svg=True, progress=None):
        return {"Fig. 10.1": fg.plot_reference_norms(f"{out_dir}/l1_reference_norm_vs_K.png",
                                                     K=np.array([200.0, 300.0]))}  # fmt: skip

    monkeypatch.setattr(fg, "all_figures", one)
    res = CliRunner().invoke(app, ["reproduce", "--quick", "--out", str(tmp_path), "--jobs", "1"])
    assert res.exit_code == 0, res.output
    html = (tmp_path / "report.html").read_text()
    assert "Fig. 10.1" in html and (tmp_path / "figures" / "l1_reference_norm_vs_K.png").exists()
