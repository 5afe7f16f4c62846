"""L1 with the piecewise-constant (sampled) adaptive law (thesis Sec. 7.3, Eq. (7.49)-(7.79)).

Plant ``x' = A_n x + B_m (omega u + f_m) + B_um f_um`` with unmatched uncertainty, regulated
output ``y = C x``. At every controller tick ``k`` (period ``T_s``), Eq. (7.78)::

    e_k     = x_hat_k - x_k
    h_k     = h_{k-1} - e_k,                  h_0 = 0            (modified law; basic: h = 0)
    sigma_k = -Phi^{-1} e^{A_e T_s} e_k + Phi^{-1} h_k
    Phi     = A_e^{-1} (e^{A_e T_s} - I) [B_m, B_um]
    x_hat'  = A_n x_hat + B_m (omega_0 u + sigma_m) + B_um sigma_um + L e              (7.58)
    u(s)    = -K D(s) (omega_0 u + sigma_m + H_m^{-1} H_um sigma_um - K_g r)           (7.59)-(7.60)

``A_e = A_n + L`` (the text's "A_n - L" contradicts (7.78), spec erratum E32); ``Phi`` uses the full
square ``B = [B_m, B_um]`` (E36). No adaptation gain and no projection. The unmatched path
``-K D(s) H_m^{-1}(s) H_um(s)`` is built as one proper transfer function (an improper one is
rejected: ``H_m^{-1} H_um`` alone is not proper in general, E34), for any number of regulated
outputs, through polynomial adjugates (``H_m^-1 H_um = adj(N_m) N_um / det(N_m)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight._lazy import control
from adaptflight._lazy import scipy_linalg as sla
from adaptflight.errors import DimensionError, ParameterError, describe
from adaptflight.laws.validation import positive
from adaptflight.lti import as_ss, spectral_abscissa
from adaptflight.lti.discrete import DiscreteLTI, zoh_discretize

__all__ = ["L1PiecewiseConstant", "pwc_gains"]


def pwc_gains(Ae: np.ndarray, B: np.ndarray, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Gains of the piecewise-constant law, ``sigma_hat = G_e e + G_h h`` (Eq. (7.78), (13.70)):
    ``G_e = -Phi^-1 e^{A_e ts}``, ``G_h = Phi^-1``, ``Phi = A_e^-1 (e^{A_e ts} - I) B`` (``B``
    square, ``(n, n)``)."""
    n = Ae.shape[0]
    eA = sla.expm(Ae * ts)
    Phi_inv = np.linalg.inv(np.linalg.solve(Ae, (eA - np.eye(n)) @ B))
    return -Phi_inv @ eA, Phi_inv


def _numerators(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> list:
    """Polynomial matrix ``N(s)`` with ``C (sI - A)^-1 B = N(s)/det(sI - A)`` (Faddeev-LeVerrier):
    ``adj(sI - A) = sum_k s^(n-1-k) M_k``, ``M_0 = I``, ``M_k = A M_(k-1) + c_k I``."""
    n = A.shape[0]
    c = np.poly(A)
    M = np.eye(n)
    terms = [C @ M @ B]
    for k in range(1, n):
        M = A @ M + c[k] * np.eye(n)
        terms.append(C @ M @ B)
    coef = np.stack(terms)  # (n, p, m), highest power first
    return [
        [
            np.trim_zeros(coef[:, i, j], "f") if np.any(coef[:, i, j]) else np.zeros(1)
            for j in range(B.shape[1])
        ]
        for i in range(C.shape[0])
    ]


def _pdet(N: list) -> np.ndarray:
    """Determinant of a square polynomial matrix (cofactor expansion; small sizes)."""
    m = len(N)
    if m == 1:
        return N[0][0]
    out = np.zeros(1)
    for j in range(m):
        minor = [row[:j] + row[j + 1 :] for row in N[1:]]
        term = np.polymul(N[0][j], _pdet(minor))
        out = np.polyadd(out, term if j % 2 == 0 else -term)
    return out


def _padj(N: list) -> list:
    """Adjugate of a square polynomial matrix."""
    m = len(N)
    if m == 1:
        return [[np.ones(1)]]
    adj = [[None] * m for _ in range(m)]
    for i in range(m):
        for j in range(m):
            minor = [row[:j] + row[j + 1 :] for k, row in enumerate(N) if k != i]
            cof = _pdet(minor)
            adj[j][i] = cof if (i + j) % 2 == 0 else -cof
    return adj


@dataclass(frozen=True, kw_only=True)
class L1PiecewiseConstant:
    """Parameters
    ----------
    A_n, B_m, C : array_like
        ``(n, n)`` Hurwitz, ``(n, m)`` full rank, ``(m, n)``.
    B_um : array_like, optional
        ``(n, n - m)`` with ``B_m^T B_um = 0``; default an orthonormal basis of ``null(B_m^T)``.
    K : float
        Filter gain (``K I``), with ``D(s) = 1/s`` per channel: ``C(s) = omega K/(s + omega K)``.
    omega0 : float
        Nominal input gain ``omega_0``.
    L : array_like, optional
        Predictor error feedback; ``A_n + L`` Hurwitz (default 0).
    K_g : array_like, optional
        Static prefilter (default ``-(C A_n^-1 B_m)^-1``, so ``M(0) = I``).
    law : str
        ``modified`` (Eq. (7.74), error O(T_s^2)) or ``basic`` (Eq. (7.70), O(T_s)).
    ts : float
        ``T_s``, the controller period, s.
    """

    A_n: object
    B_m: object
    C: object
    K: float
    B_um: object = None
    omega0: float = 1.0
    L: object = None
    K_g: object = None
    law: str = "modified"
    ts: float = 0.01

    def __post_init__(self):
        A = np.atleast_2d(np.asarray(self.A_n, float))
        n = A.shape[0]
        if A.shape != (n, n) or not spectral_abscissa(A) < 0:
            raise ParameterError(describe("A_n", "a square Hurwitz matrix", A.tolist()))
        Bm = np.asarray(self.B_m, float).reshape(n, -1)
        m = Bm.shape[1]
        if np.linalg.matrix_rank(Bm) != m:
            raise ParameterError(describe("B_m", "of full column rank", Bm.tolist()))
        Bum = (
            sla.null_space(Bm.T)
            if self.B_um is None
            else np.asarray(self.B_um, float).reshape(n, -1)
        )
        if Bum.shape[1] != n - m or (Bum.size and np.linalg.matrix_rank(np.hstack([Bm, Bum])) != n):
            raise DimensionError(
                describe("B_um", f"({n}, {n - m}) completing B_m to full rank", Bum.shape)
            )
        Cy = np.atleast_2d(np.asarray(self.C, float))
        if Cy.shape != (m, n):
            raise DimensionError(describe("C", f"of shape ({m}, {n})", Cy.shape))
        if self.law not in ("modified", "basic"):
            raise ParameterError(describe("law", "'modified' or 'basic'", self.law))
        positive("K", self.K)
        positive("ts", self.ts)
        positive("omega0", self.omega0)
        Lm = np.zeros((n, n)) if self.L is None else np.atleast_2d(np.asarray(self.L, float))
        Ae = A + Lm
        if not spectral_abscissa(Ae) < 0:
            raise ParameterError(describe("A_n + L", "Hurwitz", Ae.tolist()))
        Bfull = np.hstack([Bm, Bum])
        Ge, Gh = pwc_gains(Ae, Bfull, self.ts)
        Kg = (
            -np.linalg.inv(Cy @ np.linalg.solve(A, Bm))
            if self.K_g is None
            else np.atleast_2d(np.asarray(self.K_g, float))
        )
        # predictor, exact ZOH with u, sigma and x held over the period
        PhiP, GamP = zoh_discretize(Ae, np.eye(n), self.ts)
        # matched path: x_D' = omega0 u + sigma_m - K_g r, u = -K x_D - (unmatched filter)
        unm = None
        if Bum.shape[1]:
            unm = self._unmatched_filters(A, Bm, Bum, Cy)
        object.__setattr__(
            self,
            "_m",
            dict(
                n=n,
                m=m,
                A=A,
                Bm=Bm,
                Bum=Bum,
                B=Bfull,
                L=Lm,
                Ge=Ge,
                Gh=Gh,
                Kg=Kg,
                PhiP=PhiP,
                GamP=GamP,
                unm=unm,
            ),
        )

    def _unmatched_filters(self, A, Bm, Bum, Cy) -> dict:
        """``-K D(s) H_m^-1(s) H_um(s)`` (``D = I/s``) as one proper SISO filter per entry
        ``(i, j)``: ``H_m^-1 H_um = adj(N_m) N_um / det(N_m)`` (the common ``det(sI - A)``
        cancels), so entry ``(i, j)`` is ``K [adj(N_m) N_um]_ij / (s det(N_m))``."""
        Nm = _numerators(A, Bm, Cy)
        Num = _numerators(A, Bum, Cy)
        det = _pdet(Nm)
        zeros = np.roots(det) if np.count_nonzero(det) > 1 else np.zeros(0)
        if zeros.size and np.max(zeros.real) >= 0:
            raise ParameterError(describe("H_m", "minimum phase (Assumption 7.3.5)", zeros))
        adj = _padj(Nm)
        m, q = len(Nm), Bum.shape[1]
        den = np.polymul([1.0, 0.0], det)
        blocks = {}
        for i in range(m):
            for j in range(q):
                num = np.zeros(1)
                for k in range(m):
                    num = np.polyadd(num, np.polymul(adj[i][k], Num[k][j]))
                num = np.trim_zeros(self.K * num, "f")
                if num.size == 0:
                    continue
                if len(num) > len(np.trim_zeros(den, "f")):
                    raise ParameterError(
                        describe(
                            "K D(s) H_m^-1(s) H_um(s)",
                            "proper (C(s) H_m^-1 must be proper)",
                            f"entry ({i}, {j}) of degree {len(num) - 1}/{len(den) - 1}",
                        )
                    )
                tf = control.minreal(control.tf(num, den), verbose=False)
                blocks[(i, j)] = DiscreteLTI(as_ss(tf, "unmatched filter"), self.ts)
        return blocks

    @property
    def n_outputs(self) -> int:
        return self._m["m"]

    @property
    def prefilter_gain(self) -> np.ndarray:
        """``K_g`` in use (given or ``-(C A_n^-1 B_m)^-1``)."""
        return self._m["Kg"]

    def init(self, n_runs: int) -> dict:
        md = self._m
        st = {
            "x_hat": np.zeros((n_runs, md["n"])),
            "h": np.zeros((n_runs, md["n"])),
            "x_d": np.zeros((n_runs, md["m"])),
            "started": np.zeros((n_runs, 1)),
        }
        if md["unm"]:
            st["unm"] = {f"{i},{j}": b.init(n_runs) for (i, j), b in md["unm"].items()}
        return st

    def sigma_hat(self, e: np.ndarray, h: np.ndarray) -> np.ndarray:
        """Eq. (7.78): ``-Phi^-1 e^{A_e T_s} e + Phi^-1 h`` (rows: runs)."""
        md = self._m
        return e @ md["Ge"].T + h @ md["Gh"].T

    def step(self, state: dict, t: float, r: np.ndarray, y: np.ndarray):
        md = self._m
        x = y
        # x_hat(0) = x(0) (Eq. (7.58)): the first measurement initialises the predictor
        x_hat = np.where(state["started"] > 0, state["x_hat"], x)
        e = x_hat - x
        h = state["h"] - e if self.law == "modified" else state["h"]
        sig = self.sigma_hat(e, h)
        m = md["m"]
        s_m, s_um = sig[:, :m], sig[:, m:]
        u = -self.K * state["x_d"]
        new = {"h": h, "started": np.ones_like(state["started"])}
        if md["unm"]:
            new["unm"] = {}
            corr = np.zeros_like(u)
            for (i, j), blk in md["unm"].items():
                key = f"{i},{j}"
                xs, yij = blk.step(state["unm"][key], s_um[:, j : j + 1])
                corr[:, i] += yij[:, 0]
                new["unm"][key] = xs
            u = u - corr
        eta = self.omega0 * u + s_m - r @ md["Kg"].T
        new["x_d"] = state["x_d"] + self.ts * eta  # D = 1/s: exact for eta held
        drive = self.omega0 * u @ md["Bm"].T + sig @ md["B"].T - x @ md["L"].T
        new["x_hat"] = x_hat @ md["PhiP"].T + drive @ md["GamP"].T
        return new, u, {"x_hat": x_hat, "e": e, "sigma": sig}
