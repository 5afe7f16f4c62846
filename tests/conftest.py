"""Shared, expensive results computed once per test session (issue 15, item 4).

``reproduction`` runs every reproduction check once (``all_checks(include_tables=True)``); the
CLI tests of ``reproduce`` then format that one result (``use_cached_reproduction``) instead of
recomputing it three times. ``motor_loss`` holds the eight x500 fault runs of
tests/test_autopilot_cases.py.

Both are computed in a second, spawned process while this one runs the other tests (after
collection, only for the results the selected tests use, when the machine has two cores or
more; ``ADAPTFLIGHT_TEST_PREFETCH=0`` turns it off). The fixtures collect them; each result is
deterministic, so where it is computed does not change it.
"""

from __future__ import annotations

import multiprocessing
import os

import pytest


def _reproduction_checks():
    """``(quick, full)``: the judged checks and the same plus every Monte Carlo table cell."""
    from adaptflight.analysis.monte_carlo import monte_carlo_margins
    from adaptflight.report import all_checks
    from adaptflight.report.reproduction import monte_carlo_table_checks

    full = all_checks(include_tables=True)
    mc = {a: monte_carlo_margins(2000, seed=0, axis=a) for a in ("y", "z")}
    n_tables = len(monte_carlo_table_checks(mc))
    return full[: len(full) - n_tables], full


def _motor_loss_runs():
    """The x500 motor-loss case of each autopilot and scheme, ``(autopilot, scheme) ->
    AutopilotOutcome``."""
    from adaptflight.scenarios.autopilot import AutopilotScenario, run_autopilot

    return {
        (ap, s): run_autopilot(AutopilotScenario(autopilot=ap, scheme=s, fault="motor_loss"))
        for ap in ("px4", "ardupilot")
        for s in ("baseline", "l1", "l1pwc", "mrac")
    }


_JOBS = {"motor_loss": _motor_loss_runs, "reproduction": _reproduction_checks}  # in test order
_PENDING: dict = {}
_POOLS: list = []


def pytest_collection_finish(session):
    if (os.cpu_count() or 1) < 2 or os.environ.get("ADAPTFLIGHT_TEST_PREFETCH") == "0":
        return
    used = {name for item in session.items for name in getattr(item, "fixturenames", ())}
    jobs = [name for name in _JOBS if name in used]
    if not jobs:
        return
    pool = multiprocessing.get_context("spawn").Pool(1)
    _POOLS.append(pool)
    for name in jobs:
        _PENDING[name] = pool.apply_async(_JOBS[name])


def pytest_sessionfinish(session, exitstatus):
    for pool in _POOLS:
        pool.terminate()
        pool.join()


def _shared(name: str):
    """The prefetched result ``name`` (its error re-raised here), or computed now."""
    pending = _PENDING.pop(name, None)
    return _JOBS[name]() if pending is None else pending.get()


@pytest.fixture(scope="session")
def reproduction():
    """``(quick, full)``: the judged checks and the same plus every Monte Carlo table cell."""
    return _shared("reproduction")


@pytest.fixture(scope="session")
def motor_loss():
    """The eight x500 motor-loss runs (see :func:`_motor_loss_runs`)."""
    return _shared("motor_loss")


@pytest.fixture
def use_cached_reproduction(reproduction, monkeypatch):
    """``adaptflight reproduce`` formats the session's one reproduction result."""
    import adaptflight.report as report

    quick, full = reproduction

    def cached(include_tables: bool = False, progress=None):
        return list(full if include_tables else quick)

    monkeypatch.setattr(report, "all_checks", cached)
    return reproduction
