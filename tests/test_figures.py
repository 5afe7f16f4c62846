"""Report figures: the augmented L1 reference-system gain against K (thesis Figs. 10.1, 10.2)."""

import numpy as np
import pytest
from typer.testing import CliRunner

from adaptflight.cli import app
from adaptflight.report.figures import plot_reference_norms, reference_norm_curves


def test_curves_start_at_the_thresholds():
    # Theorem 10.4.2 thresholds on the DC-8 (tests/test_augment.py, docs/reproduction.md): 228.2
    # (stated lambda~ = -0.5), 223.2 (+0.5; thesis 223), 225.7 (Lambda = 1; thesis 225.5), 28.9 and
    # 24.5 (Fig. 10.2; thesis ~25). Each curve is inf just below and finite just above.
    K = np.array([222.5, 224.0, 225.0, 226.5, 228.0, 228.5, 24.0, 25.0, 28.5, 29.5])
    c = reference_norm_curves(K)
    f = {k: np.isfinite(v) for k, v in c.items()}
    assert list(f["Fig. 10.1, Lambda = 0.5, lambda~ = -0.5 (stated)"][4:6]) == [False, True]
    assert list(f["Fig. 10.1, Lambda = 0.5, lambda~ = +0.5 (thesis numbers)"][:2]) == [False, True]
    assert list(f["Fig. 10.1, Lambda = 1"][2:4]) == [False, True]
    assert list(f["Fig. 10.2, true values, lambda~ = -0.5 (stated)"][8:10]) == [False, True]
    assert list(f["Fig. 10.2, true values, lambda~ = +0.5"][6:8]) == [False, True]
    # above the threshold the gain falls with K (Thm 10.4.2: a larger bandwidth, a tighter bound)
    g = reference_norm_curves(np.array([300.0, 1000.0]))
    assert all(v[1] < v[0] < 100 for v in g.values())


def test_figure_file_and_cli(tmp_path, monkeypatch):
    # the figures themselves are drawn by the real all_figures in tests/test_report_browser.py's
    # report (reproduce --out); here the command's own part: its output directory, its SVG flag
    # and its listing (all_figures replaced by one real figure, to keep the suite fast)
    import json

    import adaptflight.report.figures as fg

    p = plot_reference_norms(tmp_path / "a" / "fig.png", K=np.array([200.0, 300.0, 1000.0]))
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    seen = {}

    def one(out_dir, svg=True, progress=None):
        seen["svg"] = svg
        return {"Fig. 10.1": plot_reference_norms(f"{out_dir}/l1_reference_norm_vs_K.png",
                                                  K=np.array([200.0, 300.0]), svg=svg)}  # fmt: skip

    monkeypatch.setattr(fg, "all_figures", one)
    res = CliRunner().invoke(app, ["figures", "--out", str(tmp_path / "b"), "--json"])
    assert res.exit_code == 0, res.output
    assert seen["svg"] is True
    listed = json.loads(res.output)
    assert list(listed) == ["Fig. 10.1"]
    assert (tmp_path / "b" / "l1_reference_norm_vs_K.png").stat().st_size > 10_000
    assert (tmp_path / "b" / "l1_reference_norm_vs_K.svg").exists()


def test_part_ii_and_missing_thesis_figures(tmp_path):
    # issue 17, item 6: each figure is written (PNG and SVG) and shows the quantity its caption
    # names; the data are checked where the thesis gives them.
    from adaptflight.report.figures import (
        plot_backstepping_filter,
        plot_loop_bode,
        plot_rig_thrust_loss,
    )
    from adaptflight.scenarios.pitch_designs import backstepping_filter_design
    from adaptflight.scenarios.rig import ThrottleModel

    for f in (
        plot_loop_bode(tmp_path / "bo.png", "outer", "z", svg=True),
        plot_loop_bode(tmp_path / "bi.png", "inner", "z"),
        plot_backstepping_filter(tmp_path / "bf.png"),
        plot_rig_thrust_loss(tmp_path / "rt.png"),
    ):
        assert f.exists() and f.stat().st_size > 10_000
    assert (tmp_path / "bo.svg").exists()
    # Fig. 14.2 / Eq. (14.6): gamma(0) = 1 exactly; d = -12 % gives about 34 % loss (Sec. 14.2.1)
    tm = ThrottleModel()
    assert tm.gamma(0.0) == pytest.approx(1.0, abs=1e-12)
    assert 1 - tm.gamma(-12.0) ** 2 == pytest.approx(0.34, abs=0.005)
    # Fig. 13.29: the norm is finite (reference system stable) at the thesis's K = 9
    _, norm = backstepping_filter_design([9.0])
    assert np.isfinite(norm[0])


def test_figure_groups_validation_and_report_order(tmp_path):
    # the groups two processes share out (reproduce --out): an unknown group is refused by name
    # before anything is drawn, and results merged from either process come out in report order
    import adaptflight.report.figures as fg
    from adaptflight.errors import ParameterError

    with pytest.raises(ParameterError, match="groups must be one of .*got 'nope'"):
        fg.figure_groups(tmp_path, ["six_dof", "nope"])
    assert not any(tmp_path.iterdir())
    parts = {"laws": {"c": "p3"}, "bode": {"a": "p1", "b": "p2"}, "six_dof": {"d": "p4"}}
    assert list(fg.flatten_figures(parts)) == ["a", "b", "c", "d"]
    res = CliRunner().invoke(app, ["reproduce", "--quick", "--jobs", "0"])
    assert res.exit_code == 2 and "--jobs" in res.output
