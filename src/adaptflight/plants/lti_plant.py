"""Generic LTI plant with matched uncertainty (thesis Eq. (8.3)), e.g. the DC-8 short period.

With ``psi(x) = x`` (the default) the plant is linear and advanced exactly over each controller
period; with a nonlinear regressor ``psi`` it is advanced by RK4 substeps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import DimensionError, describe
from adaptflight.lti import as_ss
from adaptflight.plants._integrate import rk4_step
from adaptflight.plants._linear import linear_advance, linear_state, per_run
from adaptflight.signals.events import ParameterChange

__all__ = ["LTIPlant"]


@dataclass(frozen=True, kw_only=True)
class LTIPlant:
    """``x' = A x + B Lambda (u + theta^T psi(x)) + E d``, ``y = C x`` (Eq. (8.3)).

    Parameters
    ----------
    A, B, C : array_like
        Nominal plant, shapes (n, n), (n, m), (p, n).
    Lambda : float or array_like
        Input effectiveness, scalar or per run ``(n_runs,)`` (SISO input) [-].
    theta : array_like, optional
        Matched uncertainty weights ``(N,)`` or per run ``(n_runs, N)``; default 0 (m = 1 only).
    psi : callable, optional
        Regressor ``psi(x) -> (n_runs, N)`` for ``x`` of shape ``(n_runs, n)``; default ``x``.
    E : array_like, optional
        Disturbance input matrix ``(n, q)``; default ``B`` (a matched input disturbance).
    x0 : array_like, optional
        Initial state ``(n,)`` or ``(n_runs, n)``.
    """

    A: object
    B: object
    C: object
    Lambda: object = 1.0
    theta: object = None
    psi: object = None
    E: object = None
    x0: object = None

    def __post_init__(self):
        A, B, C, _ = as_ss(
            (
                self.A,
                self.B,
                self.C,
                np.zeros((np.atleast_2d(self.C).shape[0], np.atleast_2d(self.B).shape[1])),
            ),
            "plant",
        )
        E = B if self.E is None else np.atleast_2d(np.asarray(self.E, float))
        if E.shape[0] != A.shape[0]:
            raise DimensionError(describe("E", f"with {A.shape[0]} rows", E.shape))
        if self.psi is not None and not callable(self.psi):
            raise DimensionError(describe("psi", "a callable psi(x) -> (n_runs, N)", self.psi))
        if self.psi is not None and self.theta is None:
            raise DimensionError(describe("theta", "given with psi", None))
        if self.theta is not None and B.shape[1] != 1:
            raise DimensionError(describe("B", "a single column when theta is given", B.shape))
        object.__setattr__(self, "_mats", (A, B, C, E))

    @property
    def n_inputs(self) -> int:
        return self._mats[1].shape[1]

    @property
    def n_disturbances(self) -> int:
        return self._mats[3].shape[1]

    @property
    def n_outputs(self) -> int:
        return self._mats[2].shape[0]

    def _continuous(self, n_runs: int, lam: np.ndarray, theta: np.ndarray):
        A, B, _, E = self._mats
        n = A.shape[0]
        if B.shape[1] == 1 and self.psi is None:  # psi(x) = x folds theta into A
            Ac = A[None] + lam[:, None, None] * (B[None] @ theta[:, None, :])
        else:  # psi given (added in advance), or multi-input (no matched theta: checked)
            Ac = np.broadcast_to(A, (n_runs, n, n)).copy()
        Bc = np.concatenate(
            [lam[:, None, None] * B[None], np.broadcast_to(E, (n_runs, *E.shape))], axis=2
        )
        return Ac.reshape(n_runs, n, n), Bc

    def init(self, n_runs: int, ts: float, substeps: int = 1) -> dict:
        # linear: advanced exactly over the period; with psi, `substeps` RK4 steps
        A = self._mats[0]
        n = A.shape[0]
        lam = per_run("Lambda", self.Lambda, n_runs)
        x0 = per_run("x0", np.zeros(n) if self.x0 is None else self.x0, n_runs, (n,))
        if self.psi is None:
            theta = per_run(
                "theta", np.zeros(n) if self.theta is None else self.theta, n_runs, (n,)
            )
        else:
            N = np.asarray(self.psi(x0)).shape[1]
            theta = per_run("theta", self.theta, n_runs, (N,))
        Ac, Bc = self._continuous(n_runs, lam, theta)
        st = linear_state(Ac, Bc, ts, x0)
        st.update(Lambda=lam, theta=theta, ts=ts, Ac=Ac, Bc=Bc, substeps=substeps)
        return st

    def output(self, state: dict) -> np.ndarray:
        return state["x"] @ self._mats[2].T

    def advance(self, state: dict, u: np.ndarray, d: np.ndarray) -> dict:
        new = dict(state)
        ud = np.concatenate([u, d], axis=1)
        if self.psi is None:
            new["x"] = linear_advance(state, ud)
            return new
        B = self._mats[1]
        lam, theta = state["Lambda"], state["theta"]
        Ac, Bc = state["Ac"], state["Bc"]
        drive = np.einsum("rij,rj->ri", Bc, ud)
        AcT = Ac[0].T if state["shared"] else None
        lb = lam[:, None] * B[:, 0]

        def f(x):
            unc = np.sum(theta * self.psi(x), axis=1)
            lin = x @ AcT if AcT is not None else np.einsum("rij,rj->ri", Ac, x)
            return lin + drive + unc[:, None] * lb

        x = state["x"]
        h = state["ts"] / state["substeps"]
        for _ in range(state["substeps"]):
            x = rk4_step(f, x, h)
        new["x"] = x
        return new

    def apply_event(self, state: dict, event) -> dict:
        """``ParameterChange`` of ``Lambda`` or ``theta`` (re-discretised exactly)."""
        if not isinstance(event, ParameterChange) or event.name not in ("Lambda", "theta"):
            raise DimensionError(
                describe("event", "a ParameterChange of 'Lambda' or 'theta'", event)
            )
        n_runs = state["x"].shape[0]
        vals = {"Lambda": state["Lambda"], "theta": state["theta"]}
        tail = () if event.name == "Lambda" else (state["theta"].shape[1],)
        cur = vals[event.name]
        vals[event.name] = (
            per_run(event.name, event.value, n_runs, tail)
            if event.value is not None
            else cur * per_run("factor", event.factor, n_runs, tail)
        )
        Ac, Bc = self._continuous(n_runs, vals["Lambda"], vals["theta"])
        new = linear_state(Ac, Bc, state["ts"], state["x"])
        new.update(
            Lambda=vals["Lambda"],
            theta=vals["theta"],
            ts=state["ts"],
            Ac=Ac,
            Bc=Bc,
            substeps=state["substeps"],
        )
        return new
