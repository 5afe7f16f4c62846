"""The vectorised ZOH and the BLAS thread limit (issue 15, item 3)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from adaptflight.lti.discrete import expm_batched, zoh_discretize


@pytest.mark.parametrize("scale", [1e-6, 1e-3, 0.05, 0.3])
def test_expm_batched_agrees_with_scipy_on_tick_sized_matrices(scale):
    # the ZOH of one tick: ||A ts|| well below 1; reference scipy.linalg.expm, bound 1e-14
    # (normwise relative; both are backward stable, so they agree to a few eps here)
    A = np.random.default_rng(1).normal(size=(300, 4, 4)) * scale
    E, R = expm_batched(A), sla.expm(A)
    rel = np.linalg.norm(E - R, axis=(1, 2)) / np.linalg.norm(R, axis=(1, 2))
    assert rel.max() <= 1e-14


def test_expm_batched_large_norms_conditioning_limited():
    # norms up to ~60 (scaling and squaring with s up to 4): the two algorithms differ by the
    # conditioning of e^A times eps (measured 1e-11), bound 1e-9
    A = np.random.default_rng(2).normal(size=(200, 3, 3)) * 20.0
    E, R = expm_batched(A), sla.expm(A)
    rel = np.linalg.norm(E - R, axis=(1, 2)) / np.linalg.norm(R, axis=(1, 2))
    assert rel.max() <= 1e-9


def test_expm_of_known_matrices():
    # analytic: a rotation generator e^{[[0, w], [-w, 0]] t} and a nilpotent Jordan block
    w, t = 3.0, 0.7
    E = expm_batched(np.array([[[0.0, w * t], [-w * t, 0.0]], [[0.0, 1.0], [0.0, 0.0]]]))
    c, s = np.cos(w * t), np.sin(w * t)
    assert np.allclose(E[0], [[c, s], [-s, c]], rtol=0, atol=1e-15)
    assert np.allclose(E[1], [[1.0, 1.0], [0.0, 1.0]], rtol=0, atol=2e-16)


def test_one_run_of_a_batch_is_the_single_run_exactly():
    # DESIGN: sample i of a batch equals a single run with stream i; the ZOH too, bit for bit
    rng = np.random.default_rng(3)
    A, B = rng.normal(size=(50, 3, 3)), rng.normal(size=(50, 3, 2))
    Phi, Gam = zoh_discretize(A, B, 0.01)
    for i in (0, 17, 49):
        p1, g1 = zoh_discretize(A[i], B[i], 0.01)
        assert np.array_equal(p1, Phi[i]) and np.array_equal(g1, Gam[i])


def test_blas_is_limited_inside_the_engine(monkeypatch):
    from threadpoolctl import threadpool_info

    from adaptflight._threads import limited_blas

    with limited_blas():
        assert all(i["num_threads"] == 1 for i in threadpool_info() if i["user_api"] == "blas")
    monkeypatch.setenv("ADAPTFLIGHT_BLAS_THREADS", "0")
    before = [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]
    with limited_blas():  # 0: BLAS left alone
        assert [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"] == before


@pytest.mark.parametrize("scheme", ["baseline", "mrac", "l1", "l1pwc"])
@pytest.mark.parametrize("desired", ["self", "nominal"])
def test_online_batch_metrics_equal_the_offline_ones(scheme, desired):
    # issue 15, item 5: run_pitch_batch computes its metrics online (nothing logged); they equal
    # the offline metrics of run_pitch on the same case to round-off (bound 1e-12 relative)
    from adaptflight.scenarios import get_scenario, run_pitch, run_pitch_batch
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    sc = get_scenario("S4").with_(desired=desired, t_end=12.0)
    ctrl = pitch_controller(PitchDesign(scheme=scheme))
    single = run_pitch(sc, ctrl).metrics
    batch = run_pitch_batch(sc, ctrl, n_runs=1)
    for k, v in single.items():
        assert float(batch[k][0]) == pytest.approx(v, rel=1e-12, abs=1e-14), k


def test_batch_logs_nothing(monkeypatch):
    # the 10k-run campaign shape keeps O(n) memory: the engine is asked for no signal
    import adaptflight.scenarios.pitch as pitch
    from adaptflight.scenarios import get_scenario, run_pitch_batch, sample_vehicles

    seen = []
    real = pitch.simulate

    def spy(loop, cfg, **kw):
        seen.append(cfg.log)
        return real(loop, cfg, **kw)

    monkeypatch.setattr(pitch, "simulate", spy)
    sc = get_scenario("S4").with_(t_end=8.0)
    run_pitch_batch(sc, vehicles=sample_vehicles(np.random.default_rng(0), 50))
    assert seen == [()]
