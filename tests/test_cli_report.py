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


def test_cli_reproduce_json():
    result = CliRunner().invoke(app, ["reproduce", "--json"])
    assert result.exit_code == 0, result.output
    rows = json.loads(result.output)
    assert {"item", "thesis", "ours", "ratio", "status"} <= set(rows[0])
    assert any(r["source"] == "Table 12.4" for r in rows)


def test_cli_reproduce_table_with_monte_carlo_cells():
    result = CliRunner().invoke(app, ["reproduce", "--tables"])
    assert result.exit_code == 0, result.output
    assert "Table 12.4" in result.output and "erratum" in result.output
    assert "Table 12.13" in result.output and "soft (not judged" in result.output
    assert Check("a", "s", 1.0, 5.0, soft=True).status == "soft"
