"""Shared, expensive results computed once per test session (issue 15, item 4), and numba's
compile cache warmed once before the xdist workers start.

``reproduction`` runs every reproduction check once (``all_checks(include_tables=True)``); the
CLI tests of ``reproduce`` then format that one result (``use_cached_reproduction``) instead of
recomputing it three times.
"""

from __future__ import annotations

import pytest


def pytest_configure(config):
    """With xdist workers, compile numba's kernels once, before the workers start
    (:mod:`adaptflight.warm`), instead of once in every worker on a cold cache."""
    if hasattr(config, "workerinput") or not config.getoption("numprocesses", None):
        return  # a worker, or a plain serial session (it compiles as it goes)
    from adaptflight.warm import warm_all

    warm_all()


@pytest.fixture(scope="session")
def reproduction():
    """``(quick, full)``: the judged checks and the same plus every Monte Carlo table cell."""
    from adaptflight.analysis.monte_carlo import monte_carlo_margins
    from adaptflight.report import all_checks
    from adaptflight.report.reproduction import monte_carlo_table_checks

    mc = {a: monte_carlo_margins(2000, seed=0, axis=a) for a in ("y", "z")}
    full = all_checks(include_tables=True, mc=mc)
    n_tables = len(monte_carlo_table_checks(mc))
    return full[: len(full) - n_tables], full


@pytest.fixture
def use_cached_reproduction(reproduction, monkeypatch):
    """``adaptflight reproduce`` formats the session's one reproduction result."""
    import adaptflight.report as report

    quick, full = reproduction

    def cached(include_tables: bool = False, progress=None):
        return list(full if include_tables else quick)

    monkeypatch.setattr(report, "all_checks", cached)
    return reproduction
