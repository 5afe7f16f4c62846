"""Closed-loop maps of a plant with a linear baseline (thesis Ch. 8 assumptions, Sec. 9.5, 13.1).

Plant ``x' = A x + B u``, output ``y = C x``, baseline ``u_b = R(s) (r - y)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight._lazy import control
from adaptflight.lti import as_ss, as_tf_siso

__all__ = ["BaselineLoop", "baseline_loop"]


@dataclass(frozen=True)
class BaselineLoop:
    """Transfer functions of the baseline loop (SISO ``R``, state dimension ``n``).

    Attributes
    ----------
    T_xr : control.StateSpace
        ``r -> x``, n x 1 (Assumption 8.1.1: ``||T_xr||_L1 < inf``).
    T_ur : control.StateSpace
        ``r -> u_b``, 1 x 1 (Assumption 8.1.2).
    HR : control.StateSpace
        ``H(s) R(s)`` with ``H = (sI - A + B R C)^{-1} B``, n x 1 (Theorem 8.1.3).
    """

    T_xr: control.StateSpace
    T_ur: control.StateSpace
    HR: control.StateSpace


def baseline_loop(A, B, C, R) -> BaselineLoop:
    """Close the loop of ``(A, B, C)`` with the SISO baseline ``R(s)``.

    Parameters
    ----------
    A, B, C : array_like
        Plant, shapes (n, n), (n, 1), (1, n).
    R : control.TransferFunction or control.StateSpace
        Proper SISO baseline.

    Notes
    -----
    With the baseline state ``x_R`` (``x_R' = A_R e + B_R e``, ``u_b = C_R x_R + D_R e``,
    ``e = r - C x``) the closed loop is one state-space model; ``H R`` is the map from ``r`` to
    ``x`` with the loop closed (Theorem 8.1.3's operator), which here equals ``T_xr``: both are
    ``(sI - A + B R C)^{-1} B R``. They are returned separately because Theorem 8.1.3 applies
    ``H R`` to signals other than ``r``.
    """
    A, B, C, _ = as_ss((A, B, C, np.zeros((np.atleast_2d(C).shape[0], np.atleast_2d(B).shape[1]))))
    num, den = as_tf_siso(R, "R")
    Ar, Br, Cr, Dr = as_ss(control.tf(num, den), "R")
    n, nr = A.shape[0], Ar.shape[0]
    # States [x, x_R]; input r; e = r - C x.
    Acl = np.block([[A - B @ Dr @ C, B @ Cr], [-Br @ C, Ar]])
    Bcl = np.vstack([B @ Dr, Br])
    Cx = np.hstack([np.eye(n), np.zeros((n, nr))])
    Cu = np.hstack([-Dr @ C, Cr])
    T_xr = control.ss(Acl, Bcl, Cx, np.zeros((n, 1)))
    T_ur = control.ss(Acl, Bcl, Cu, Dr)
    return BaselineLoop(T_xr, T_ur, T_xr)
