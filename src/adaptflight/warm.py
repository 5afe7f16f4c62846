"""Load or compile the numba kernels ahead of their first use.

On a cold cache each kernel compiles in 10-30 s. A test session on several worker processes
would compile every kernel in every worker; ``python -m adaptflight.warm`` instead compiles
them once, split over two processes, before the workers start (``tests/conftest.py``), and the
workers load them from numba's cache. Each group runs a tiny simulation of the loops whose
kernels it compiles, so the compiled signatures are exactly those the library uses. It runs
registered scenarios, so it sits above them (with the command line), not in the engine.
"""

from __future__ import annotations

import subprocess
import sys

__all__ = ["GROUPS", "warm", "warm_all"]


def _l1_norm():
    import numpy as np

    from adaptflight.lti import l1_norm

    l1_norm((-np.eye(1), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1))))


def _linear():
    from adaptflight.scenarios.cases import get_case, run_case, with_overrides

    run_case(with_overrides(get_case("pitch-load-l1"), {"scenario.t_end": 7.5}))
    _l1_norm()


def _full_vehicle():
    from adaptflight.scenarios.full_vehicle import FullVehicleScenario, run_full_vehicle

    run_full_vehicle(FullVehicleScenario(t_loss=0.1, t_end=0.2))


def _six_dof():
    from adaptflight.scenarios.cases import get_case, run_case, with_overrides

    _full_vehicle()
    # the generic 6-DOF path: the plant's own advance, the compiled autopilot stacks and
    # per-axis parts
    for cid in ("px4-motorloss-l1", "ardupilot-motorloss-l1"):
        case = with_overrides(get_case(cid), {"scenario.t_fault": 0.1, "scenario.t_end": 0.2})
        run_case(case)


#: The kernels by group: the linear-plant loop and the L1 norm's chunk loop; the full
#: vehicle's loop and the 6-DOF pieces (the autopilot stacks, the per-axis parts); the full
#: vehicle's loop alone and the L1 norm's alone (parts of the others, for ``reproduce``).
GROUPS = {"linear": _linear, "six_dof": _six_dof, "full_vehicle": _full_vehicle,
          "l1_norm": _l1_norm}  # fmt: skip
_DISJOINT = ("linear", "six_dof")  # every kernel once: what warm_all compiles


def warm(group: str) -> None:
    """Compile (or load) the kernels of ``group`` (a key of :data:`GROUPS`) in this process;
    nothing without numba (there is nothing to compile, and the runs would be numpy work)."""
    from adaptflight.sim.loop import numba_available

    if numba_available():
        GROUPS[group]()


def warm_all(timeout: float = 600.0) -> bool:
    """Warm every group, one process each, concurrently; True if all succeeded. A failure is
    not an error here: the kernels then compile where they are first used."""
    procs = [subprocess.Popen([sys.executable, "-m", "adaptflight.warm", g],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for g in _DISJOINT]  # fmt: skip
    ok = True
    for p in procs:
        try:
            ok &= p.wait(timeout=timeout) == 0
        except subprocess.TimeoutExpired:
            p.kill()
            ok = False
    return ok


if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1] not in GROUPS:
        sys.exit(f"usage: python -m adaptflight.warm {{{','.join(GROUPS)}}}")
    warm(sys.argv[1])
