"""``make bench`` runs ``python -m benchmarks.run``: its modules (one per area) must import."""

import importlib

import pytest


@pytest.mark.parametrize(
    "name",
    [
        "run",
        "bench_lti",
        "bench_engine",
        "bench_laws",
        "bench_quadrotor",
        "bench_campaign",
        "bench_speed",
        "bench_world",
    ],  # fmt: skip
)
def test_benchmark_module_imports(name):
    mod = importlib.import_module(f"benchmarks.{name}")
    assert callable(getattr(mod, "main", None) or getattr(mod, f"bench_{name[6:]}", None) or
                    getattr(mod, "bench_quadrotor_adaptive", None))  # fmt: skip
