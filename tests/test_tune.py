"""Tuning under guarantees (issue 13, item 4): Optuna TPE over design fields, batched, with hard
constraints (the sampled law's stability always among them), resumable, from a TOML file."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from adaptflight.analysis.tuning import Dimension, grid_search, optimize
from adaptflight.cli import app
from adaptflight.scenarios.pitch_tuning import (
    design_evaluator,
    disturbance_evaluator,
    thesis_gain_axes,
)


def test_tpe_recovers_the_grid_optimum_with_ten_times_fewer_runs(monkeypatch):
    # the generic kernel: the grid's 2,500-run chunks would compile a specialised one (about 50 s
    # on a fresh machine's cache; tests/test_specialised_kernel.py covers that kernel)
    monkeypatch.setenv("ADAPTFLIGHT_SPECIALISE", "never")
    # Sec. 13.2.4 search: 10 log-spaced values in [1e-4, 10] per MRAC gain, worst case S4,
    # minimise sup |e|. The full grid (10^4 simulated runs) gives 0.3118 rad/s at its corner
    # (10, 10, -, 10); TPE with 1,000 runs (10x fewer) must come within 2 % of it. The criterion
    # is flat (Gamma_3 multiplies f = 0 on one axis; the thesis's rounded (1, 1, 1, 5) gives
    # 0.336, 8 % above), so a 2 % band separates "found the optimum region" from "did not".
    grid = grid_search(disturbance_evaluator("S4", "mrac"), thesis_gain_axes("mrac"), "e_inf")
    space = [Dimension(k, 1e-4, 10.0, log=True) for k in ("g1", "g2", "g3", "g4")]
    res = optimize(design_evaluator("S4", "mrac"), space, "e_inf", n_trials=1000, batch=50,
                   constraints={"sampled_radius": ("<", 1.0)})  # fmt: skip
    assert grid.feasible.size == 10 * res.n_evaluations
    assert res.best_value <= 1.02 * grid.best_value, (res.best_value, grid.best_value)
    assert res.metrics["sampled_radius"][res.best_index] < 1.0


def test_observer_gain_search_of_sec_13_2_3():
    # Sec. 13.2.3: L chosen "to optimize the L-infinity norm of e in the integer space (0, 50]"
    # with the worst-case vehicle. The integer grid (50 runs) against TPE with 20 runs: the same
    # optimum. Ours is L = -50, the edge of the space: sup |e| falls monotonically with |L|
    # (0.336 at -14, 0.132 at -50 in S4), so the thesis's -14 does not reproduce on this
    # criterion (see test below and docs/reproduction.md).
    ev = design_evaluator("S4", "mrac")
    L = -np.arange(1, 51, dtype=float)
    full = ev({"L": L})
    grid_best = float(L[int(np.argmin(full["e_inf"]))])
    res = optimize(ev, [Dimension("L", -50, -1, integer=True)], "e_inf", n_trials=20, batch=5)
    assert res.best["L"] == grid_best == -50.0
    assert np.all(np.diff(full["e_inf"][9:]) < 0)  # monotone beyond L = -10


@pytest.mark.xfail(
    strict=True,
    reason="Sec. 13.2.3: the thesis's L = -14 minimises sup|e|; ours falls monotonically with "
    "|L| up to the edge -50 (0.336 -> 0.132 rad/s in S4); the tracking error instead is "
    "smallest near L = -9 (docs/reproduction.md)",
)
def test_thesis_observer_gain_is_the_sup_e_optimum():
    ev = design_evaluator("S4", "mrac")
    L = -np.arange(1, 51, dtype=float)
    assert float(L[int(np.argmin(ev({"L": L})["e_inf"]))]) == -14.0


def test_constraints_are_hard_and_infeasible_studies_say_so():
    ev = design_evaluator("S3", "mrac")
    space = [Dimension("g4", 0.1, 200.0, log=True)]
    res = optimize(ev, space, "e_inf", n_trials=30, batch=10,
                   constraints={"sampled_radius": ("<", 1.0)})  # fmt: skip
    # sigma's largest stable gain at 100 Hz is 57.5 (analysis.sampled): the best feasible point
    # is below it whatever sup |e| does above it
    assert res.best["g4"] < 57.5 and res.feasible.sum() < res.n_evaluations
    none = optimize(ev, space, "e_inf", n_trials=10, batch=10,
                    constraints={"max_error_deg": ("<", 0.0)})  # fmt: skip
    assert none.best_index == -1 and none.best == {} and np.isnan(none.best_value)


def test_study_resumes_from_its_storage(tmp_path):
    db = f"sqlite:///{tmp_path / 's.db'}"
    ev = design_evaluator("S3", "mrac")
    space = [Dimension("g4", 0.1, 50.0, log=True)]
    first = optimize(ev, space, "e_inf", n_trials=10, batch=5, storage=db)
    again = optimize(ev, space, "e_inf", n_trials=20, batch=5, storage=db)
    assert first.n_evaluations == 10 and again.n_evaluations == 20
    assert np.array_equal(again.points["g4"][:10], first.points["g4"])


def test_tune_cli_and_bad_files(tmp_path):
    good = tmp_path / "t.toml"
    good.write_text(
        'case = "pitch-load-mrac"\ntrials = 10\nbatch = 5\n[space]\n'
        "g4 = {low = 0.1, high = 20.0, log = true}\n"
    )
    res = CliRunner().invoke(app, ["tune", str(good), "--json"])
    assert res.exit_code == 0, res.output
    for text, needle in [
        ('case = "pitch-load-baseline"\n[space]\nK = {low = 1.0, high = 2.0}\n', "case"),
        ('case = "pitch-load-mrac"\n', "space"),
        ('case = "pitch-load-mrac"\n[space]\nspeed = {low = 1.0, high = 2.0}\n', "space.speed"),
        ('case = "pitch-load-mrac"\n[space]\ng1 = {low = 2.0, high = 1.0}\n', "low < high"),
        ('case = "pitch-load-mrac"\n[space]\ng1 = {low = 0.0, high = 1.0, log = true}\n', "log"),
        ('case = "pitch-load-mrac"\nobjective = "speed"\n[space]\ng1 = {low = 1, high = 2}\n',
         "objective"),
        ('case = "pitch-load-mrac"\n[space]\ng1 = {low = 1, high = 2}\n[constraints]\n'
         'e_inf = ["~", 1]\n', "constraints.e_inf"),
        ('case = "pitch-load-mrac"\ntrials = 0\n[space]\ng1 = {low = 1, high = 2}\n', "trials"),
        ('case = "pitch-load-mrac"\ncolour = 1\n[space]\ng1 = {low = 1, high = 2}\n', "colour"),
    ]:  # fmt: skip
        bad = tmp_path / "b.toml"
        bad.write_text(text)
        out = CliRunner().invoke(app, ["tune", str(bad)])
        assert out.exit_code == 2 and needle in out.output and "Traceback" not in out.output, (
            text, out.output,
        )  # fmt: skip


def test_a_resumed_study_must_have_its_configuration(tmp_path):
    # a study is keyed on its search space, objective, direction and constraints: resumed with
    # another one it is refused before any trial is stored (was: a KeyError after storing 4
    # trials of the new space, or a minimising study silently continued to maximise)
    import optuna

    from adaptflight.errors import ParameterError

    db = f"sqlite:///{tmp_path / 's.db'}"
    ev = design_evaluator("S3", "mrac")
    space = [Dimension("g4", 0.1, 50.0, log=True)]
    optimize(ev, space, "e_inf", n_trials=5, batch=5, storage=db)
    for kw, field in (
        (dict(space=[Dimension("g4", 0.1, 60.0, log=True)]), "space"),
        (dict(space=[Dimension("g1", 0.1, 50.0, log=True)]), "space"),
        (dict(space=[Dimension("g4", 1.0, 50.0, integer=True)]), "space"),
        (dict(objective="max_error_deg"), "objective"),
        (dict(maximize=True), "direction"),
        (dict(constraints={"max_error_deg": ("<=", 5.0)}), "constraints"),
    ):
        args = {"space": space, "objective": "e_inf", **kw}
        sp, obj = args.pop("space"), args.pop("objective")
        with pytest.raises(ParameterError, match=f"started with another {field}"):
            optimize(ev, sp, obj, n_trials=10, batch=5, storage=db, **args)
    study = optuna.load_study(study_name="adaptflight", storage=db)
    assert len(study.get_trials()) == 5  # nothing was stored by the refused runs


def test_a_bad_storage_is_refused_with_the_remedy(tmp_path):
    from adaptflight.scenarios.pitch_tuning import load_tune_file

    text = ('case = "pitch-load-mrac"\ntrials = 5\nbatch = 5\nstorage = "{s}"\n[space]\n'
            "g4 = {{low = 0.1, high = 20.0, log = true}}\n")  # fmt: skip
    (tmp_path / "adir").mkdir()
    (tmp_path / "notsqlite.db").write_text("hello, not a database\n")
    for storage, needle in (("adir", "is a directory"), ("notsqlite.db", "is not an SQLite file"),
                            ("missing/dir/s.db", "cannot create")):  # fmt: skip
        f = tmp_path / "t.toml"
        f.write_text(text.format(s=storage))
        out = CliRunner().invoke(app, ["tune", str(f)])
        assert out.exit_code == 2 and needle in out.output, (storage, out.output)
        assert "Traceback" not in out.output
    assert load_tune_file(f).storage == "missing/dir/s.db"
