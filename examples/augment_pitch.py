"""Augment the quadrotor's untouched pitch baseline with each adaptive scheme of thesis Ch. 13 and
compare them in S4 (30 % thrust loss of motor 1 at 7 s, worst-case vehicle)."""

from adaptflight.scenarios import get_scenario, run_pitch
from adaptflight.scenarios.pitch_designs import PitchDesign, pitch_controller

sc = get_scenario("S4")
print(f"{'scheme':10s} {'reaction s':>10s} {'max deg':>8s} {'avg deg':>8s}")
for scheme in ("baseline", "mrac", "l1", "l1pwc"):
    ctrl = pitch_controller(PitchDesign(scheme=scheme))  # Augmented(cascade, adaptive part)
    m = run_pitch(sc, ctrl).metrics
    rt, mx, av = m["reaction_time_s"], m["max_error_deg"], m["mean_error_deg"]
    print(f"{scheme:10s} {rt:10.2f} {mx:8.2f} {av:8.2f}")
