"""Benchmarks (``make bench``): each figure is measured in the same run as its baseline.

Targets of issue 3 (engine), peer: python-control's ``input_output_response`` on the same pitch
cascade as a continuous system (default solver):
* one 20 s pitch-axis scenario at least 10x faster than the peer;
* 10,000 uncertain pitch-axis runs of 20 s in one batch under 15 s, peak memory under 2 GB;
* 1,000 6-DOF runs of 15 s (plant 1 kHz, controller 100 Hz) under 60 s.

Targets of issue 4 (adaptive library):
* one adaptive-law step for 10,000 runs with N = 10 regressors under 1 ms;
* one controller step for a single run under 50 us for MRAC and L1 (plain Python objects).

Targets of issue 6 (quadrotor adaptive augmentation):
* the time-delay margin of one scheme in both cases (delays 0 to 0.1 s in 5 ms steps, 40 s
  runs) under 10 s; baseline: the candidates simulated one at a time;
* the full MRAC gain grid (10 values per gain, 10^4 points, worst case, 20 s) under 10 min with
  a progress bar; baseline: the same points as single runs (extrapolated from 20).

Target of issue 7 (campaigns):
* a 100,000-run Monte Carlo campaign on a 2-worker local Dask cluster reaches at least 80 % of
  the in-process batched throughput (same campaign, same machine, measured in the same run).

Targets of issue 2:
* ``l1_norm`` of a 10-state SISO system to rtol 1e-6 in under 20 ms;
* a 500-point parameter sweep of ``l1_norm`` (Fig. 10.1 / 13.6 kind) in under 10 s;
* vectorised margins of 10,000 loops in under 10 s.
Baselines: the ratio against python-control's ``stability_margins`` called in a loop, and against
a fixed-grid trapezoid L1 norm (the "integrate to a fixed time" method, at the step needed for
the same accuracy).
"""

from __future__ import annotations

import time

import control
import numpy as np
import scipy.linalg as sla

from adaptflight.lti import l1_norm, l1_norm_info, loop_margins_batch


def best_of(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def ten_state_system(seed=0):
    np.random.seed(seed)  # noqa: NPY002 (control.rss draws from the global generator)
    while True:
        sys = control.rss(10, 1, 1, strictly_proper=True)
        if np.max(np.linalg.eigvals(sys.A).real) < -0.05:
            return sys


def trapezoid_l1(sys, t_end, n):
    """Fixed-grid reference: |C e^{At} B| sampled on n points of [0, t_end], trapezoid rule."""
    A, B, C = sys.A, sys.B[:, 0], sys.C[0]
    h = t_end / (n - 1)
    Phi = sla.expm(A * h)
    x = B.copy()
    g = np.empty(n)
    for k in range(n):
        g[k] = C @ x
        x = Phi @ x
    return h * (np.abs(g).sum() - 0.5 * (abs(g[0]) + abs(g[-1])))


def _pitch_blocks():
    from adaptflight.controllers.baseline import THESIS_INNER_GAINS, THESIS_OUTER_GAINS
    from adaptflight.plants.quadrotor import nominal_params

    p = nominal_params()
    return p, THESIS_INNER_GAINS["y"], THESIS_OUTER_GAINS["y"]


def pitch_peer_interconnected(u_sat=1.0):
    """The pitch cascade as python-control blocks (prefilter, PD, PID with anti-windup, Pade of
    the 1.5-sample delay, motor lag, plant) joined by ``interconnect``: a continuous model."""
    import math

    from adaptflight.lti import pade

    p, gi, go = _pitch_blocks()
    I, A, tau = p.inertia[1], p.damping[1], p.tau_motor

    def pid_v(x, e):
        return gi.k_p * e + x[0] + gi.k_d * (e - x[1]) / gi.t_f

    def pid_upd(t, x, u, params):
        v = pid_v(x, u[0])
        uc = min(max(v, -u_sat), u_sat)
        return [gi.k_i * u[0] + 0.01 * (uc - v), (u[0] - x[1]) / gi.t_f]

    def pid_out(t, x, u, params):
        return [min(max(pid_v(x, u[0]), -u_sat), u_sat)]

    blocks = [
        control.ss(
            control.tf([2 * math.pi], [1, 2 * math.pi]), inputs="r", outputs="rf", name="pf"
        ),
        control.ss(go.transfer_function(), inputs="eo", outputs="wref", name="pd"),
        control.nlsys(pid_upd, pid_out, inputs="ei", outputs="uc", states=2, name="pid"),
        control.ss(pade(0.015, 1), inputs="uc", outputs="ud", name="delay"),
        control.ss(control.tf([1], [tau, 1]), inputs="ud", outputs="m", name="motor"),
        control.ss(
            [[0, 1], [0, A / I]],
            [[0], [1 / I]],
            np.eye(2),
            0,
            inputs="m",
            outputs=["th", "q"],
            name="plant",
        ),
        control.summing_junction(["rf", "-th"], "eo"),
        control.summing_junction(["wref", "-q"], "ei"),
    ]
    return control.interconnect(blocks, inputs="r", outputs=["th", "q"])


def pitch_peer_fused(u_sat=1.0):
    """The same equations hand-fused into one ``nlsys`` right-hand side (a faster peer)."""
    import math

    p, gi, go = _pitch_blocks()
    I, A, tau = p.inertia[1], p.damping[1], p.tau_motor
    a = 2 / 0.015  # first-order Pade of the 1.5-sample delay

    def upd(t, x, u, params):
        xpf, fo, ii, fi, xd, m, th, q = x
        eo = xpf - th
        ei = go.k_p * eo + go.k_d * (eo - fo) / go.t_f - q
        v = gi.k_p * ei + ii + gi.k_d * (ei - fi) / gi.t_f
        uc = min(max(v, -u_sat), u_sat)
        return [
            2 * math.pi * (u[0] - xpf),
            (eo - fo) / go.t_f,
            gi.k_i * ei + 0.01 * (uc - v),
            (ei - fi) / gi.t_f,
            -a * xd + uc,
            (-uc + 2 * a * xd - m) / tau,
            q,
            (A * q + m) / I,
        ]

    return control.nlsys(upd, None, inputs=1, states=8, outputs=8)


def scalar_loop_pitch(t_end=20.0):
    """The same sampled-data pitch loop as plain Python floats (no numpy in the loop): prefilter,
    PD, PID with anti-windup, 1-sample delay, exact ZOH of the lag + plant at 100 Hz."""
    import math

    from adaptflight.lti.discrete import zoh_discretize
    from adaptflight.plants.quadrotor import worst_case_params

    _, gi, go = _pitch_blocks()
    p = worst_case_params()  # the vehicle of scenario S3
    I, A, tau, lam = p.inertia[1], p.damping[1], p.tau_motor, p.effectiveness
    Ac = np.array([[0, 1, 0], [0, A / I, lam / I], [0, 0, -1 / tau]])
    Phi, Gam = zoh_discretize(Ac, np.array([[0.0], [0.0], [1 / tau]]), 0.01)
    P = Phi.tolist()
    G = Gam[:, 0].tolist()
    epf = math.exp(-2 * math.pi * 0.01)
    x0 = x1 = x2 = 0.0
    xf = fo = fi = ii = u_prev = 0.0
    ts, usat = 0.01, 1.0
    amp = math.radians(30)
    y_last = 0.0
    for k in range(int(round(t_end / ts))):
        t = k * ts
        y_last = x0  # the measurement of the last tick, as the engine logs it
        r = amp if (t % 10) < 5 else 0.0
        rf = xf
        xf = epf * xf + (1 - epf) * r
        eo = rf - x0
        w_ref = go.k_p * eo + go.k_d * (eo - fo) / go.t_f
        fo += (ts / go.t_f) * (eo - fo)
        ei = w_ref - x1
        v = gi.k_p * ei + ii + gi.k_d * (ei - fi) / gi.t_f
        u = min(max(v, -usat), usat)
        ii += ts * (gi.k_i * ei + 0.01 * (u - v))
        fi += (ts / gi.t_f) * (ei - fi)
        ua, u_prev = u_prev, u
        x0, x1, x2 = (
            P[0][0] * x0 + P[0][1] * x1 + P[0][2] * x2 + G[0] * ua,
            P[1][0] * x0 + P[1][1] * x1 + P[1][2] * x2 + G[1] * ua,
            P[2][0] * x0 + P[2][1] * x1 + P[2][2] * x2 + G[2] * ua,
        )
    return y_last


def bench_engine():
    import math
    import subprocess
    import sys

    from adaptflight.scenarios import get_scenario, run_pitch

    T = np.linspace(0, 20, 2001)
    U = np.where(T % 10 < 5, math.radians(30), 0.0)
    blocks = pitch_peer_interconnected()
    t_peer, _ = best_of(lambda: control.input_output_response(blocks, T, U), repeat=3)
    fused = pitch_peer_fused()
    t_fused, _ = best_of(lambda: control.input_output_response(fused, T, U, np.zeros(8)), repeat=3)
    sc = get_scenario("S3").with_(disturbance=None, t_end=20.0, u_sat=1.0)
    t_one, out = best_of(lambda: run_pitch(sc), repeat=5)
    t_scalar, th_scalar = best_of(scalar_loop_pitch, repeat=5)
    assert abs(th_scalar - out.result["y"][0, -1, 0]) < 1e-9  # same equations, same answer
    print(
        f"plain scalar Python loop of the same sampled-data equations: {t_scalar * 1e3:.1f} ms "
        f"(engine / scalar loop time ratio {t_one / t_scalar:.2f})"
    )
    print(
        f"pitch scenario 20 s (cascade, lag, delay, 100 Hz / 2 kHz): {t_one * 1e3:.1f} ms; "
        f"python-control input_output_response on the interconnected blocks "
        f"{t_peer * 1e3:.0f} ms -> {t_peer / t_one:.1f}x (target >= 10x); on a hand-fused "
        f"single nlsys {t_fused * 1e3:.0f} ms -> {t_fused / t_one:.1f}x"
    )
    code = (
        "import time, resource, numpy as np\n"
        "from benchmarks.run import batch_10k\n"
        "t = time.perf_counter(); n_ok = batch_10k(); dt = time.perf_counter() - t\n"
        "rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024\n"
        "print(f'{dt:.3f} {rss:.0f} {n_ok}')\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split()
    dt, rss, n_ok = float(out[0]), float(out[1]), int(out[2])
    print(
        f"10,000 uncertain pitch runs of 20 s, one batch, online metrics: {dt:.2f} s "
        f"(target < 15 s), peak RSS {rss:.0f} MB (target < 2048 MB), {n_ok} ok; "
        f"the peer would need ~{t_peer * 1e4:.0f} s ({t_peer * 1e4 / dt:.0f}x)"
    )
    code6 = (
        "import time\n"
        "from benchmarks.run import batch_6dof\n"
        "t = time.perf_counter(); batch_6dof(); print(time.perf_counter() - t)\n"
    )
    dt6 = float(
        subprocess.run(
            [sys.executable, "-c", code6], capture_output=True, text=True, check=True
        ).stdout
    )
    print(f"1,000 6-DOF runs of 15 s (plant 1 kHz, controller 100 Hz): {dt6:.1f} s (target < 60 s)")


def batch_10k(n=10_000):
    """10,000 uncertain pitch-axis runs (Monte Carlo vehicles), metrics computed online."""
    import math

    from adaptflight.controllers.baseline import CascadeAxisController
    from adaptflight.plants import UncertaintyModel
    from adaptflight.plants.quadrotor import PitchAxisPlant, nominal_params
    from adaptflight.signals import DisturbanceStep, PulseWave
    from adaptflight.sim import Loop, SimConfig, simulate
    from adaptflight.sim.metrics import OnlineMeanAbs, OnlinePeak

    s = UncertaintyModel().sample(np.random.default_rng(0), n)
    plant = PitchAxisPlant(
        params=nominal_params(),
        inertia=s["inertia"][:, 1],
        damping=s["damping"][:, 1],
        tau_motor=s["tau_motor"],
        effectiveness=s["k_thrust_ratio"],
    )
    loop = Loop(
        plant=plant,
        controller=CascadeAxisController(prefilter_bandwidth=2 * math.pi),
        reference=PulseWave(amplitude=math.radians(30)),
        events=(DisturbanceStep(time=7.0, value=-0.077),),
    )
    res = simulate(
        loop,
        SimConfig(t_end=20.0, log=()),
        n_runs=n,
        metrics=(
            OnlinePeak("peak_q", "y", channel=1, t_from=7.0),
            OnlineMeanAbs("mean_u", "u", t_from=7.0, t_to=10.0),
        ),
    )
    return int(res.ok.sum())


def batch_6dof(n=1000):
    from adaptflight.controllers.baseline import HoverController
    from adaptflight.plants.quadrotor import Quadrotor6DOF, nominal_params
    from adaptflight.signals import MotorLoss
    from adaptflight.sim import Loop, SimConfig, simulate

    loop = Loop(
        plant=Quadrotor6DOF(params=nominal_params()),
        controller=HoverController(),
        reference=lambda t: np.stack([np.ones_like(t), 0 * t, 0 * t, 0 * t], 1),
        events=(MotorLoss(time=7.0, motor=1, fraction=0.3),),
    )
    simulate(loop, SimConfig(t_end=15.0, plant_rate=1000, log=()), n_runs=n)


def _controller_step_time(ctrl, plant, ref, t_end=4.0, rate=1000):
    """Mean time of ``ctrl.step`` replayed on the (r, y) of a closed-loop run."""
    from adaptflight.sim import CommandPath, Loop, SimConfig, simulate

    res = simulate(
        Loop(plant=plant, controller=ctrl, reference=ref, command=CommandPath(delay_samples=0)),
        SimConfig(t_end=t_end, controller_rate=rate, plant_rate=rate, log=("r", "y")),
    )
    r, y = res["r"][0], res["y"][0]
    st = ctrl.init(1)
    n = r.shape[0]
    t0 = time.perf_counter()
    for k in range(n):
        st, _, _ = ctrl.step(st, k / rate, r[k : k + 1], y[k : k + 1])
    return (time.perf_counter() - t0) / n


def bench_laws():
    from adaptflight.controllers import DirectMRAC, L1InputGain
    from adaptflight.laws import AdaptiveLaw, BallProjection, SigmaModification
    from adaptflight.plants import LTIPlant

    rng = np.random.default_rng(0)
    n, N = 10_000, 10
    for name, law in (
        ("plain", AdaptiveLaw(gamma=5.0)),
        (
            "projection + sigma-mod",
            AdaptiveLaw(
                gamma=5.0,
                projection=BallProjection(radius=2.0, eps=0.1),
                modifications=(SigmaModification(sigma=0.1),),
            ),
        ),
    ):
        st = law.init(n, np.zeros(N))
        psi = rng.normal(size=(n, N))
        ePB = rng.normal(size=(n, 1))
        t, _ = best_of(
            lambda law=law, st=st, psi=psi, ePB=ePB: law.step(st, 0.01, psi, ePB), repeat=20
        )
        print(f"adaptive-law step, {n} runs x N = {N} ({name}): {t * 1e3:.3f} ms (target < 1 ms)")
    An = np.array([[0.0, 1.0], [-4.0, -2.8]])
    B = np.array([[0.0], [1.0]])
    plant = LTIPlant(A=An, B=B, C=np.eye(2), Lambda=0.6, theta=[1.5, -0.7], x0=[1.0, 0.0])
    ref = lambda t: np.sin(t) + 0.5 * np.sin(3.1 * t)  # noqa: E731
    mrac = DirectMRAC(
        A_n=An,
        B=B,
        K_r=[[4.0]],
        theta_law=AdaptiveLaw(gamma=5.0),
        kr_law=AdaptiveLaw(gamma=5.0),
        ts=1e-3,
    )
    l1 = L1InputGain(
        A_n=An,
        B=B,
        C=[[1.0, 0.0]],
        gamma=1e3,
        K=60.0,
        omega_bounds=(0.05, 1.75),
        theta_radius=3.0,
        sigma_bound=2.0,
        ts=1e-3,
    )
    for name, c in (("direct MRAC", mrac), ("L1 (Sec. 7.2)", l1)):
        dt = min(_controller_step_time(c, plant, ref) for _ in range(3))
        print(f"{name} controller step, single run: {dt * 1e6:.1f} us (target < 50 us)")


def bench_quadrotor_adaptive():
    import math

    from adaptflight.analysis.delay_margin import simulated_delay_margin
    from adaptflight.analysis.tuning import grid_search
    from adaptflight.plants.quadrotor.pitch import PitchAxisPlant
    from adaptflight.scenarios import vehicle
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller
    from adaptflight.scenarios.pitch_tuning import disturbance_evaluator, thesis_gain_axes
    from adaptflight.signals import Step
    from adaptflight.sim import Loop, SimConfig

    ctrl = pitch_controller(PitchDesign(scheme="mrac"), prefilter=False)

    def loop(case):
        return Loop(
            plant=PitchAxisPlant(params=vehicle(case)),
            controller=ctrl,
            reference=Step(amplitude=math.radians(10)),
        )

    cfg = SimConfig(t_end=40.0)

    def both():
        return [
            simulated_delay_margin(loop(c), cfg, max_extra_samples=20, subdivide=2).margin
            for c in ("nominal", "worst")
        ]

    t_tdm, margins = best_of(both, repeat=3)

    def one_at_a_time():  # 21 candidates x 2 cases, each its own simulation
        from dataclasses import replace

        from adaptflight.sim import CommandPath, HeldController, simulate

        for c in ("nominal", "worst"):
            for n in range(21):
                lp = replace(
                    loop(c),
                    controller=HeldController(ctrl, 2),
                    command=CommandPath(delay_samples=2, extra_delay_samples=n),
                )
                simulate(lp, replace(cfg, controller_rate=200, log=("y",)))

    t_seq, _ = best_of(one_at_a_time, repeat=1)
    print(
        f"MRAC time-delay margin, nominal + worst, 21 delays (5 ms) x 40 s: {t_tdm:.2f} s "
        f"(target < 10 s), margins {margins}; one simulation per delay: {t_seq:.2f} s, ratio "
        f"{t_seq / t_tdm:.1f}x"
    )
    ev = disturbance_evaluator("S4")
    t0 = time.perf_counter()
    res = grid_search(ev, thesis_gain_axes("mrac"), "e_inf", progress=True)
    t_grid = time.perf_counter() - t0
    pts = {k: np.full(1, 1.0) for k in ("g1", "g2", "g3", "g4")}
    t_single, _ = best_of(lambda: [ev(pts) for _ in range(20)], repeat=1)
    est = t_single / 20 * res.points["g1"].size
    print(
        f"MRAC gain grid, 10^4 points, S4 worst case, 20 s: {t_grid:.1f} s (target < 600 s), "
        f"best {res.best} sup|e| {res.best_value:.4f} rad/s; single runs: {est:.0f} s "
        f"(extrapolated from 20), ratio {est / t_grid:.1f}x"
    )


def bench_campaign(n_runs=100_000, shard=2500):
    import tempfile

    from distributed import LocalCluster

    from adaptflight.campaigns import CampaignConfig, run_campaign

    cfg = CampaignConfig(
        name="bench", case="pitch-loss-mrac", runs=n_runs, shard_size=shard, seed=1
    )
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        local = run_campaign(cfg, f"{d}/local")
        t_local = time.perf_counter() - t0
        with LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, silence_logs=50,
        ) as cluster:  # fmt: skip
            t0 = time.perf_counter()
            dask = run_campaign(cfg, f"{d}/dask", scheduler=cluster.scheduler_address)
            t_dask = time.perf_counter() - t0
        same = local.table().equals(dask.table())
    print(
        f"campaign, {n_runs} MRAC runs of 20 s (S4, Monte Carlo vehicles): in-process "
        f"{n_runs / t_local:.0f} runs/s ({t_local:.1f} s); 2-worker local Dask "
        f"{n_runs / t_dask:.0f} runs/s ({t_dask:.1f} s): {100 * t_local / t_dask:.0f} % of the "
        f"in-process throughput (target >= 80 %); identical tables: {same}"
    )


def main():
    print("adaptflight benchmarks (best of 5, wall clock, this machine)")
    bench_campaign()
    bench_quadrotor_adaptive()
    bench_laws()
    bench_engine()
    sys = ten_state_system()
    t_l1, info = best_of(lambda: l1_norm_info(sys, rtol=1e-6))
    ref = l1_norm_info(sys, rtol=1e-12).value
    t_end = info.t_end
    # fixed-grid trapezoid with the step that reaches the same accuracy
    n = 1000
    while abs(trapezoid_l1(sys, t_end, n) - ref) > 1e-6 * ref and n < 5_000_000:
        n *= 2
    t_trap, _ = best_of(lambda: trapezoid_l1(sys, t_end, n), repeat=3)
    print(
        f"l1_norm, 10-state SISO, rtol 1e-6: {t_l1 * 1e3:.2f} ms (target < 20 ms); "
        f"error {abs(info.value - ref) / ref:.1e}; fixed-grid trapezoid at equal accuracy "
        f"({n} points): {t_trap * 1e3:.1f} ms, ratio {t_trap / t_l1:.1f}x"
    )

    # 500-point sweep of the L1 filter bandwidth of C(s) = K/(s + K) in a loop with a plant.
    K = np.linspace(1, 500, 500)
    plant = control.tf([1], [1, 1.4, 1])

    def sweep():
        return [l1_norm(control.feedback(plant * control.tf([k], [1, k]), 1)) for k in K]

    t_sweep, vals = best_of(sweep, repeat=1)
    print(
        f"500-point K sweep of ||.||_L1: {t_sweep:.2f} s (target < 10 s); "
        f"{np.isinf(vals).sum()} unstable points"
    )

    rng = np.random.default_rng(1)
    n_loops = 10_000
    poles = rng.uniform(0.5, 30, size=(n_loops, 2))
    k = rng.uniform(5, 100, n_loops)
    den = np.stack([np.polymul([1, 0], np.poly(-p)) for p in poles])
    num = np.zeros_like(den)
    num[:, -1] = k * poles.prod(axis=1)
    delays = rng.uniform(0, 0.03, n_loops)
    t_batch, batch = best_of(lambda: loop_margins_batch((num, den), delay=delays), repeat=1)
    m = 300
    loops = [control.tf(num[i], den[i]) for i in range(m)]
    t_pc, _ = best_of(lambda: [control.stability_margins(L) for L in loops], repeat=1)
    per_pc = t_pc / m
    print(
        f"loop_margins_batch, {n_loops} loops with delay: {t_batch:.2f} s (target < 10 s); "
        f"python-control stability_margins (no delay) {per_pc * 1e3:.2f} ms/loop -> "
        f"{per_pc * n_loops:.1f} s for {n_loops}, ratio {per_pc * n_loops / t_batch:.1f}x"
    )
    assert np.isfinite(batch.phase_margin_deg).all()


if __name__ == "__main__":
    main()
