"""Benchmarks of the batched engine (issue 3): one pitch run vs python-control, 10,000 uncertain
runs, 1,000 six-DOF runs."""

from __future__ import annotations

import control
import numpy as np

from benchmarks.common import best_of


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
        "import time, numpy as np\n"
        "from benchmarks.bench_engine import batch_10k\n"
        "from benchmarks.common import own_peak_rss_mb\n"
        "t = time.perf_counter(); n_ok = batch_10k(); dt = time.perf_counter() - t\n"
        "rss = own_peak_rss_mb()\n"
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
        "from benchmarks.bench_engine import batch_6dof\n"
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


def pitch_peer_mrac(loss: float = 0.3, t_loss: float = 7.0):
    """Scenario S4 with the augmented MRAC (Sec. 13.2) as one hand-fused continuous ``nlsys``:
    the peer of issue 15's first row. Same vehicle (worst case), cascade, design (observer,
    laws, interval projections, software actuator model) and motor loss as
    ``run_pitch(get_scenario("S4"), pitch_controller(PitchDesign(scheme="mrac")))``; the delays
    are first-order Pade and the laws continuous, so it is the continuous counterpart of the
    sampled loop, not its twin. ``loss = 0`` is the undisturbed twin run."""
    import math

    from adaptflight.plants.quadrotor import worst_case_params
    from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

    ctrl = pitch_controller(PitchDesign(scheme="mrac"))
    ad, gi, go = ctrl.adaptive, ctrl.baseline.inner, ctrl.baseline.outer
    a_n, b_n, ell = float(ad.A[0][0]), float(ad.B[0][0]), float(ad.L[0][0])
    pb = b_n / (-2.0 * (a_n + ell))  # P B with (A + L) P + P (A + L) = -1
    th_lo, th_hi = ad.theta_law.projection.low, ad.theta_law.projection.high
    la_lo, la_hi = ad.lambda_law.projection.low[0], ad.lambda_law.projection.high[0]
    g_th, g_la = ad.theta_law.gamma, ad.lambda_law.gamma[0]
    tau_m = ctrl.input_model.tau
    p = worst_case_params()
    I, A, tau, eff = p.inertia[1], p.damping[1], p.tau_motor, p.effectiveness
    arm = p.arm / math.sqrt(2.0)
    a = 2 / 0.015  # first-order Pade of the 1.5-sample delay (command path and model)

    def proj(v, rate, lo, hi):  # interval projection: no rate out of the box
        return 0.0 if (v >= hi and rate > 0) or (v <= lo and rate < 0) else rate

    def upd(t, x, u, params):
        xpf, fo, ii, fi, xd, m, th, q, gd, gb, xh, a1, sg, lam = x
        eo = xpf - th
        ei = go.k_p * eo + go.k_d * (eo - fo) / go.t_f - q
        ub = gi.k_p * ei + ii + gi.k_d * (ei - fi) / gi.t_f
        ub_seen = -ub + 2 * a * gd  # the software actuator model's delay ...
        u_a = -lam * gb - a1 * q - sg  # ... and lag give gb; psi = [q, 1]
        uc = ub + u_a
        on = t >= t_loss
        e_eff = eff * (1 - loss / 4) if on else eff
        d = -loss * arm * p.mass * p.g / 4 if on else 0.0
        epb = (xh - q) * pb
        return [
            2 * math.pi * (u[0] - xpf),
            (eo - fo) / go.t_f,
            gi.k_i * ei,
            (ei - fi) / gi.t_f,
            -a * xd + uc,
            (-uc + 2 * a * xd - m) / tau,
            q,
            (A * q + e_eff * m + d) / I,
            -a * gd + ub,
            (ub_seen - gb) / tau_m,
            a_n * xh + b_n * gb + ell * (xh - q),
            proj(a1, -g_th[0] * epb * q, th_lo[0], th_hi[0]),
            proj(sg, -g_th[1] * epb, th_lo[1], th_hi[1]),
            proj(lam, -g_la * epb * gb, la_lo, la_hi),
        ]

    return control.nlsys(upd, None, inputs=1, states=14, outputs=14)
