"""The cost of the world's effects (issue 16) on FS1 (the thesis vehicle, 15 s, plant 1 kHz,
controller 100 Hz, L1 on): each effect against the plain FS1 measured in the same run, one run
and a batch of 20 (per-run intensities of one family)."""

from __future__ import annotations

from dataclasses import replace

from benchmarks.common import best_of


def bench_world():
    from adaptflight.scenarios.full_vehicle import (
        FullVehicleScenario,
        run_full_vehicle,
        run_full_vehicle_family,
    )

    plain = FullVehicleScenario()
    variants = {
        "plain FS1": plain,
        "+ drag and an 8 m/s gust": replace(plain, gust=8.0),
        "+ IMU noise and the Mahony estimator": replace(plain, sensors=True),
        "+ motor limits, saturation fed back": replace(plain, motor_limits=True),
        "+ 0.5 kg payload": replace(plain, payload_mass=0.5),
    }
    t0 = None
    print("World effects on FS1 (15 s, one run, L1 on); ratio to the plain run:")
    for name, sc in variants.items():
        t, _ = best_of(lambda sc=sc: run_full_vehicle(sc), repeat=3)
        t0 = t if t0 is None else t0
        print(f"  {name:40s} {t:6.2f} s  {t / t0:5.2f}x")
    import numpy as np

    base_t = None
    print("Batches of 20 runs (one family, intensities in one batch), ratio to the loss family:")
    for fam, xs in (("loss", np.linspace(0.0, 0.5, 20)), ("gust", np.linspace(0.0, 10.0, 20)),
                    ("turbulence", np.linspace(0.0, 2.0, 20)),
                    ("noise", np.linspace(0.0, 5.0, 20)),
                    ("payload", np.linspace(0.0, 1.0, 20))):  # fmt: skip
        t, _ = best_of(lambda fam=fam, xs=xs: run_full_vehicle_family(plain, fam, xs), repeat=1)
        base_t = t if base_t is None else base_t
        print(f"  {fam:12s} {t:6.2f} s  {t / base_t:5.2f}x  ({t / 20 * 1e3:.0f} ms per run)")


if __name__ == "__main__":
    bench_world()
