"""Benchmarks of issue 15, each a ratio against its peer in the same run: vectorised ZOH vs
scipy's per-matrix expm; one S4 MRAC run vs python-control; the 10k-run campaign shape (time,
peak memory; cold and warm kernel); 1,000 six-DOF L1 runs vs RotorPy; the MRAC gain grid of
10^5 points; ``reproduce --quick``; the CLI's start-up. Each issue-15 row also goes into the
table printed at the end of ``make bench``."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy.linalg as sla

from adaptflight.lti.discrete import expm_batched
from benchmarks.common import best_of, pitch_engine, record


def bench_expm():
    A = np.random.default_rng(0).normal(size=(10_000, 3, 3)) * 0.05
    t_b, E = best_of(lambda: expm_batched(A), repeat=3)
    t_s, R = best_of(lambda: sla.expm(A), repeat=3)
    rel = np.max(np.linalg.norm(E - R, axis=(1, 2)) / np.linalg.norm(R, axis=(1, 2)))
    print(f"ZOH of 10,000 3x3 matrices: vectorised Pade(13) {t_b * 1e3:.1f} ms vs scipy expm "
          f"{t_s * 1e3:.1f} ms -> {t_s / t_b:.1f}x; max relative difference {rel:.1e}")  # fmt: skip


_SHAPE = (
    "import time, numpy as np, dataclasses\n"
    "import adaptflight.scenarios.pitch as P\n"
    "from adaptflight.scenarios import get_scenario, run_pitch_batch, sample_vehicles\n"
    "from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller\n"
    "real = P.SimConfig\n"
    "P.SimConfig = lambda **kw: real(engine='{engine}', **kw)\n"
    "sc = get_scenario('S4')\n"
    "ctrl = pitch_controller(PitchDesign(scheme='mrac'))\n"
    "small = sample_vehicles(np.random.default_rng(1), 4, sc.vehicle)\n"
    "t = time.perf_counter(); run_pitch_batch(sc, ctrl, small); first = time.perf_counter() - t\n"
    "import os\n"
    "mode = os.environ.get('ADAPTFLIGHT_SPECIALISE', 'auto')\n"
    "if {warm_spec} and mode == 'auto':  # load (or compile) the shape's specialised kernel too\n"
    "    os.environ['ADAPTFLIGHT_SPECIALISE'] = 'always'\n"
    "    run_pitch_batch(sc, ctrl, small)\n"
    "    os.environ['ADAPTFLIGHT_SPECIALISE'] = mode\n"
    "veh = sample_vehicles(np.random.default_rng(0), {n}, sc.vehicle)\n"
    "t = time.perf_counter(); met = run_pitch_batch(sc, ctrl, veh); dt = time.perf_counter() - t\n"
    "from benchmarks.common import own_peak_rss_mb\n"
    "rss = own_peak_rss_mb()\n"
    "ok = int((met['status'] == 'ok').sum())\n"
    "print(first, dt, rss, ok, float(np.nanmean(met['max_error_deg'])))\n"
)


def _shape(engine: str, n: int, env=None, warm_spec: bool = True):
    env = None if env is None else {**os.environ, **env}
    cmd = [sys.executable, "-c", _SHAPE.format(engine=engine, n=n, warm_spec=warm_spec)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, env=env).stdout.split()
    return float(out[0]), float(out[1]), float(out[2]), int(out[3]), float(out[4])


def bench_campaign_shape(n: int = 10_000):
    """The 10k campaign shape (S4 MRAC, twins, online metrics), compiled vs numpy, each in its
    own process (peak memory per process); the first small batch of each process is reported
    apart (it loads, or on a cold cache compiles, the generic kernel), and so is the first big
    batch on an empty cache (it compiles the kernel specialised to the shape as well)."""
    with tempfile.TemporaryDirectory() as cache:  # an empty numba cache: the first compiles
        cold_first, cold_big, *_ = _shape("auto", n, {"NUMBA_CACHE_DIR": cache}, warm_spec=False)
    c_first, c_dt, c_rss, c_ok, c_err = _shape("auto", n)
    g_first, g_dt, *_ = _shape("auto", n, {"ADAPTFLIGHT_SPECIALISE": "never"})
    p_first, p_dt, p_rss, p_ok, p_err = _shape("numpy", n)
    record(f"{n} uncertain 20 s MRAC runs (campaign shape), warm", c_dt,
           "numpy engine, same batch", p_dt, "<= 1.5 s")  # fmt: skip
    record("  the same on the generic kernel (not specialised)", g_dt,
           "numpy engine, same batch", p_dt, "-")  # fmt: skip
    record("  first 4-run batch of a process, warm cache", c_first,
           "empty numba cache (compile)", cold_first, "cold make demo < 3 min")  # fmt: skip
    record(f"  first {n}-run batch, empty cache (+ the specialised compile)", cold_big,
           "warm cache", c_dt, "-")  # fmt: skip
    print(f"{n} uncertain 20 s MRAC runs (S4, twins + online metrics): compiled {c_dt:.2f} s "
          f"(generic kernel {g_dt:.2f} s) vs numpy {p_dt:.1f} s -> {p_dt / c_dt:.1f}x (target "
          f"<= 1.5 s); peak RSS {c_rss:.0f} MB / {p_rss:.0f} MB (target < 300 MB); first 4-run "
          f"batch of the process {c_first:.2f} s compiled (kernel load/compile) vs "
          f"{p_first:.2f} s; ok {c_ok}/{p_ok}; mean max error {c_err:.6f} / {p_err:.6f} deg; "
          f"with an empty numba cache the first batch takes {cold_first:.1f} s (compile), "
          f"the first {n}-run batch {cold_big:.1f} s (the specialised compile)")  # fmt: skip


def bench_single_run():
    """One 20 s S3-shape cascade run (no disturbance) against python-control's default
    input_output_response of the same interconnected loop, and one S4 MRAC run compiled vs
    numpy."""
    import math

    from adaptflight._lazy import control
    from adaptflight.scenarios import get_scenario, run_pitch
    from adaptflight.scenarios.cases import get_case, run_case
    from benchmarks.bench_engine import pitch_peer_interconnected

    T = np.linspace(0, 20, 2001)
    U = np.where(T % 10 < 5, math.radians(30), 0.0)
    t_peer, _ = best_of(lambda: control.input_output_response(pitch_peer_interconnected(), T, U),
                        repeat=3)  # fmt: skip
    sc = get_scenario("S3").with_(disturbance=None, t_end=20.0, u_sat=1.0)
    run_pitch(sc)  # warm
    t_one, _ = best_of(lambda: run_pitch(sc), repeat=5)

    case = get_case("pitch-loss-mrac")
    ours = run_case(case)
    t_c, _ = best_of(lambda: run_case(case), repeat=5)
    from benchmarks.bench_engine import pitch_peer_mrac

    def peer_pair():  # the disturbed run and its undisturbed twin, as the case runs them
        return [control.input_output_response(pitch_peer_mrac(lo), T, U) for lo in (0.3, 0.0)]

    t_pm, (r1, r0) = best_of(peer_pair, repeat=3)
    err_ours = ours.metrics["max_error_deg"]
    err_peer = float(np.degrees(np.abs(r1.states[6] - r0.states[6]))[T >= 7.0].max())
    with pitch_engine("numpy"):
        t_n, _ = best_of(lambda: run_case(case), repeat=3)
    print(f"one 20 s pitch cascade run: {t_one * 1e3:.1f} ms vs python-control "
          f"input_output_response {t_peer * 1e3:.0f} ms -> {t_peer / t_one:.0f}x (target >= 10x); "
          f"S4 MRAC case (disturbed + twin run, metrics): compiled {t_c * 1e3:.1f} ms vs numpy "
          f"{t_n * 1e3:.0f} ms -> {t_n / t_c:.0f}x; python-control input_output_response of "
          f"the continuous MRAC loop (twice) {t_pm * 1e3:.0f} ms -> {t_pm / t_c:.0f}x (max "
          f"error {err_peer:.2f} deg there, {err_ours:.2f} deg sampled)")  # fmt: skip
    record("one 20 s S4 MRAC run (+ twin, metrics)", t_c,
           "python-control input_output_response, continuous loop", t_pm, ">= 10x")  # fmt: skip


def _wall(cmd, repeat: int = 3, env=None) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        best = min(best, time.perf_counter() - t0)
    return best


def bench_startup():
    """``adaptflight --help`` and ``list`` as a user's second call runs them: with the modules'
    bytecode cached (``PYTHONDONTWRITEBYTECODE`` unset for these runs; a warm-up call writes
    it), as after a regular install; and with it unset in the peer's runs too."""
    cli = [sys.executable, "-m", "adaptflight.cli"]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    for warm_up in ([*cli, "list"], [sys.executable, "-c", "import control"]):
        subprocess.run(warm_up, check=True, capture_output=True, env=env)
    t_help, t_list = _wall([*cli, "--help"], env=env), _wall([*cli, "list"], env=env)
    t_peer = _wall([sys.executable, "-c", "import control"], env=env)
    t_nopyc = _wall([*cli, "list"])
    print(f"start-up: adaptflight --help {t_help:.2f} s, list {t_list:.2f} s (target < 0.5 s; "
          f"{t_nopyc:.2f} s with this environment's bytecode off); peer 'import control' alone "
          f"{t_peer:.2f} s -> list is {t_peer / t_list:.1f}x faster than that import")  # fmt: skip
    record("adaptflight list (start-up)", t_list, "import control alone", t_peer, "< 0.5 s")


def bench_six_dof_l1(n: int = 1000):
    """1,000 FS1 runs (thesis vehicle, cascade + L1, 50 % loss, 15 s, plant 1 kHz) in one batch,
    against RotorPy's per-run cost (its ``Environment.run``, hummingbird, SE3 controller, hover,
    1 kHz; 2 s of flight timed and scaled to 15 s x ``n``), if RotorPy is installed."""
    from adaptflight.scenarios.full_vehicle import FullVehicleScenario, run_full_vehicle

    sc = FullVehicleScenario()
    run_full_vehicle(sc, n_runs=2)  # warm: load the compiled loop
    t_one, _ = best_of(lambda: run_full_vehicle(sc), repeat=3)
    with pitch_engine("numpy", "adaptflight.scenarios.full_vehicle"):
        t_one_np, _ = best_of(lambda: run_full_vehicle(sc), repeat=3)
    print(
        f"one FS1 run of 15 s, every signal logged: {t_one * 1e3:.0f} ms compiled loop; "
        f"{t_one_np * 1e3:.0f} ms on the generic numpy engine -> {t_one_np / t_one:.1f}x"
    )
    record("one six-DOF L1 run x 15 s (FS1)", t_one, "generic numpy engine", t_one_np, "-")
    t_ours, _ = best_of(lambda: run_full_vehicle(sc, n_runs=n, log=()), repeat=1)
    peer = None
    try:
        from rotorpy.controllers.quadrotor_control import SE3Control
        from rotorpy.environments import Environment
        from rotorpy.trajectories.hover_traj import HoverTraj
        from rotorpy.vehicles.hummingbird_params import quad_params
        from rotorpy.vehicles.multirotor import Multirotor

        def rotorpy_run():
            env = Environment(vehicle=Multirotor(quad_params), controller=SE3Control(quad_params),
                              trajectory=HoverTraj(), sim_rate=1000)  # fmt: skip
            env.run(t_final=2.0, plot=False, animate_bool=False, verbose=False)

        t_rp, _ = best_of(rotorpy_run, repeat=1)
        peer = t_rp / 2.0 * 15.0 * n
    except ImportError:
        pass
    note = "not installed" if peer is None else f"{peer / n:.1f} s per run"
    print(f"{n} six-DOF L1 runs of 15 s (FS1, plant 1 kHz, controller 100 Hz): {t_ours:.2f} s; "
          f"RotorPy per-run cost x {n}: {note}")  # fmt: skip
    record(f"{n} six-DOF L1 runs x 15 s", t_ours, "RotorPy per-run cost x 1000 (scaled)", peer,
           "<= 6 s")  # fmt: skip


def bench_gain_grid(n_axis: int = 18):
    """The MRAC gain grid of ``n_axis^4`` (10^5) points, S4 worst case, compiled, against the
    numpy engine on the 10^4-point grid scaled by the number of points (both batched)."""
    from adaptflight.analysis.tuning import grid_search
    from adaptflight.scenarios.pitch_tuning import disturbance_evaluator, thesis_gain_axes

    ev = disturbance_evaluator("S4")
    axes = thesis_gain_axes("mrac", n=n_axis)
    n_pts = n_axis**4
    small = {k: v[:2] for k, v in axes.items()}
    grid_search(ev, small, "e_inf")  # warm: load the kernel
    prev = os.environ.get("ADAPTFLIGHT_SPECIALISE")
    os.environ["ADAPTFLIGHT_SPECIALISE"] = "always"  # and the one specialised to the grid's shape
    try:
        grid_search(ev, small, "e_inf")
    finally:
        if prev is None:
            del os.environ["ADAPTFLIGHT_SPECIALISE"]
        else:
            os.environ["ADAPTFLIGHT_SPECIALISE"] = prev
    t_c, res = best_of(lambda: grid_search(ev, axes, "e_inf"), repeat=1)
    with pitch_engine("numpy"):
        t_n, _ = best_of(lambda: grid_search(ev, thesis_gain_axes("mrac"), "e_inf"), repeat=1)
    peer = t_n * n_pts / 10**4
    print(
        f"MRAC gain grid, {n_pts} points, S4 worst case, 20 s: {t_c:.1f} s compiled; numpy "
        f"engine {t_n:.1f} s for 10^4 points -> {peer:.0f} s scaled; best {res.best}"
    )
    record(f"MRAC gain grid, {n_pts} points x 20 s", t_c, "numpy engine, 10^4 points scaled",
           peer, "<= 8 s")  # fmt: skip


def bench_reproduce():
    """``adaptflight reproduce --quick --out DIR`` (what ``make demo`` runs), against the same
    command with ``--jobs 1`` (checks and figures one after the other in one process)."""
    cli = [sys.executable, "-m", "adaptflight.cli", "reproduce", "--quick", "--out"]
    with tempfile.TemporaryDirectory() as d:
        t_par = _wall([*cli, f"{d}/a"], repeat=1)
        t_ser = _wall([*cli, f"{d}/b", "--jobs", "1"], repeat=1)
    print(f"reproduce --quick --out: {t_par:.1f} s (figures in a second process) vs --jobs 1 "
          f"{t_ser:.1f} s -> {t_ser / t_par:.2f}x")  # fmt: skip
    record("adaptflight reproduce --quick --out", t_par, "the same with --jobs 1", t_ser,
           "<= 20 s")  # fmt: skip


def bench_suite():
    """``make test``'s suite (``pytest``), timed only with ``ADAPTFLIGHT_BENCH_SUITE=1`` (it takes
    minutes); its peer is the issue's own starting figure, not a measurement of this run."""
    if os.environ.get("ADAPTFLIGHT_BENCH_SUITE") != "1":
        print("make test: not timed here (ADAPTFLIGHT_BENCH_SUITE=1 runs the suite)")
        record("make test (the suite)", float("nan"), "not timed (ADAPTFLIGHT_BENCH_SUITE=1)",
               None, "<= 6 min")  # fmt: skip
        return
    # as `make test` runs it: xdist workers, one test file per worker
    t = _wall([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "auto",
               "--maxprocesses", "4", "--dist", "loadfile"], repeat=1)  # fmt: skip
    print(f"make test's suite: {t / 60:.1f} min")
    record("make test (the suite)", t, "issue 15's starting figure, 7 min", 420.0, "<= 6 min")


def main():
    bench_expm()
    bench_single_run()
    bench_campaign_shape()
    bench_six_dof_l1()
    bench_gain_grid()
    bench_reproduce()
    bench_startup()
    bench_suite()


if __name__ == "__main__":
    main()
