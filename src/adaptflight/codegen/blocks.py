"""Block descriptions of the exportable controllers: the explicit parameter and state layout of
each component, and the C statements of its step.

A :class:`Block` holds named parameter arrays (the design's numbers, read from the validated
controller), named state arrays with their initial values, and the C code of one step written
against those names. The code is a statement-by-statement transcription of the Python ``step``
of the same component (same operations, same order where the order matters), so the double build
reproduces the Python controller to round-off. Anything without a transcription raises
:class:`ExportError` naming the component.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from adaptflight.errors import ParameterError
from adaptflight.validate import unimplemented_options

__all__ = ["Block", "ExportError", "Field", "block_of"]


class ExportError(ParameterError):
    """A controller (or one of its parts) that cannot be exported to C, with the reason."""


@dataclass
class Field:
    """One named array of a block: its values (parameters) or initial values (state)."""

    name: str
    values: np.ndarray
    doc: str = ""
    integer: bool = False

    @property
    def size(self) -> int:
        return int(np.asarray(self.values).size)


@dataclass
class Block:
    """A component in C: parameters, state, and its step.

    ``code`` is C that reads ``P->{prefix}{name}`` (parameters), ``S->{prefix}{name}`` (current
    state, updated in place on a working copy), the input arrays ``ub`` (``n_in``) and ``x``
    (``n_x``), the reference ``r`` (``n_r``, standalone controllers), and writes ``ua``
    (``n_out``: ``u_a``, or ``u`` of a standalone controller), ``est`` (``n_est`` estimates), ``onb`` (``n_est``
    flags: the estimate sits on its projection bound), ``err`` and ``xh`` (``n_x``: prediction
    error and predicted state). Helper functions of the runtime (``af_*``) may be used.
    """

    kind: str
    prefix: str
    n_in: int
    n_x: int
    n_out: int
    n_est: int
    params: list[Field] = field(default_factory=list)
    state: list[Field] = field(default_factory=list)
    code: str = ""
    equations: str = ""
    est_names: list[str] = field(default_factory=list)
    n_r: int = 0
    standalone: bool = False


def _affine(fn, n: int, what: str) -> tuple[np.ndarray, np.ndarray]:
    """``fn(x) = M x + c`` (ExportError if the map is not affine: it has no C transcription)."""
    from adaptflight.controllers.augment.predictor import affine_coefficients

    try:
        mc = affine_coefficients(fn, n)
    except Exception as exc:  # a user callable that fails on probe inputs
        raise ExportError(f"{what}: could not be evaluated for export ({exc})") from None
    if mc is None:
        raise ExportError(f"{what}: not affine in its argument (M x + c); only affine maps are "
                          "exported")  # fmt: skip
    return mc


# -- the adaptive law ------------------------------------------------------------------------


def _law(law, N: int, pfx: str, theta: str, psi: str, ePB: str, e: str, n_e: int, tag: str,
         step: str = "P->ts[0]"):  # fmt: skip
    """Parameters and C of ``AdaptiveLaw.step`` for a single-column estimate ``theta`` (N,).

    Covered: a constant gain (scalar, diagonal or matrix), interval or ball projection, a dead
    zone, sigma- and e-modification. Returns (params, code, bound-flag code).
    """
    from adaptflight.laws import (
        IntervalProjection,
        SigmaModification,
    )

    name = f"{tag} law"
    if getattr(law, "memory", None) is not None:
        raise ExportError(f"{name}: a memory term ({type(law.memory).__name__}) is not covered")
    if law.gain is not None:
        raise ExportError(f"{name}: a time-varying gain ({type(law.gain).__name__}) is not covered")
    if law.run_gamma is not None:
        raise ExportError(
            f"{name}: run_gamma (a gain grid, one gain per run) cannot be exported; build the "
            "design with the gains of the one run to fly"
        )
    # the modification, dead-zone and projection kinds and the projection's mode: the allow-list
    _refuse_unimplemented(law, _c_law_spec(), name)
    proj = law.projection
    P = []
    g = law.scalar_gain
    scalar_gain = g is not None
    if isinstance(proj, IntervalProjection):
        P.append(Field(f"{pfx}g", law.gain_diagonal(N), "adaptation gain (diagonal)"))
    elif scalar_gain:
        P.append(Field(f"{pfx}g", np.array([g]), "adaptation gain (scalar)"))
    else:
        P.append(Field(f"{pfx}G", law.gain_matrix(N), "adaptation gain matrix (row-major)"))
    lines = [f"{{ real y[{N}], dth[{N}];"]  # the block's own i
    lines.append(f"  for (i = 0; i < {N}; ++i) y[i] = -({psi})[i] * ({ePB});")
    if law.dead_zone is not None:
        dz = law.dead_zone
        P += [
            Field(f"{pfx}dz_e0", np.array([dz.e0]), "dead-zone size"),
            Field(
                f"{pfx}dz_delta",
                np.array([1.0 if dz.delta is None else dz.delta]),
                "dead-zone ramp delta (1: the hard zone of Eq. (6.3))",
            ),
        ]
        lines.append(
            f"  {{ real en = af_norm({n_e}, {e}); real mu;"
            f" if (P->{pfx}dz_delta[0] >= R_(1.0)) mu = (en > P->{pfx}dz_e0[0]) ? R_(1.0) : R_(0.0);"
            f" else mu = AF_FMIN(AF_FMAX((en - P->{pfx}dz_delta[0] * P->{pfx}dz_e0[0]) /"
            f" ((R_(1.0) - P->{pfx}dz_delta[0]) * P->{pfx}dz_e0[0]), R_(0.0)), R_(1.0));"
            f" for (i = 0; i < {N}; ++i) y[i] = y[i] * mu; }}"
        )
    for k, m in enumerate(law.modifications):
        P.append(Field(f"{pfx}sig{k}", np.array([m.sigma]), type(m).__name__))
        if isinstance(m, SigmaModification):
            lines.append(
                f"  for (i = 0; i < {N}; ++i) y[i] = y[i] + (-P->{pfx}sig{k}[0] * ({theta})[i]);"
            )
        else:  # e-modification: -sigma |e^T P B| theta
            lines.append(
                f"  {{ real a = AF_FABS({ePB}); for (i = 0; i < {N}; ++i)"
                f" y[i] = y[i] + (-P->{pfx}sig{k}[0] * a * ({theta})[i]); }}"
            )

    def gain_times(src: str, dst: str) -> str:
        if isinstance(proj, IntervalProjection) or scalar_gain:
            gi = f"P->{pfx}g[i]" if isinstance(proj, IntervalProjection) else f"P->{pfx}g[0]"
            return f"  for (i = 0; i < {N}; ++i) {dst}[i] = {gi} * {src}[i];"
        return f"  af_mv({N}, {N}, P->{pfx}G, {src}, {dst});"

    bound = ""
    if proj is None:
        lines.append(gain_times("y", "dth"))
        contain = ""
    elif isinstance(proj, IntervalProjection):
        c, tm, lo, hi, inner = (
            np.broadcast_to(a, (N, 1))[:, 0].copy() for a in proj.bounds((N, 1))
        )
        P += [
            Field(f"{pfx}c", c, "projection centre"),
            Field(f"{pfx}tm", tm, "projection half-width theta_max"),
            Field(f"{pfx}lo", lo, "lower bound"),
            Field(f"{pfx}hi", hi, "upper bound"),
            Field(f"{pfx}inner", inner, "half-width of Omega_0"),
            Field(f"{pfx}eps", np.array([proj.eps]), "projection tolerance"),
        ]
        lines.append(gain_times("y", "dth"))
        lines.append(
            f"  for (i = 0; i < {N}; ++i) {{ real d = ({theta})[i] - P->{pfx}c[i];"
            f" if (AF_FABS(d) > P->{pfx}inner[i]) {{"
            f" real tm2 = P->{pfx}tm[i] * P->{pfx}tm[i];"
            f" real f = ((R_(1.0) + P->{pfx}eps[0]) * d * d - tm2) / (P->{pfx}eps[0] * tm2);"
            f" if (f > R_(0.0) && y[i] * d > R_(0.0)) dth[i] = dth[i] * (R_(1.0) - f); }} }}"
        )
        contain = (
            f"  for (i = 0; i < {N}; ++i) ({theta})[i] ="
            f" AF_FMIN(AF_FMAX(({theta})[i], P->{pfx}lo[i]), P->{pfx}hi[i]);"
        )
        bound = (
            f"for (i = 0; i < {N}; ++i) onb[{{off}} + i] = (unsigned char)"
            f"(({theta})[i] <= P->{pfx}lo[i] || ({theta})[i] >= P->{pfx}hi[i]);"
        )
    else:  # ball, one column
        cb, tm, tm2 = proj.geometry((N, 1))
        P += [
            Field(f"{pfx}c", cb[:, 0].copy(), "ball centre"),
            Field(f"{pfx}tm", tm.copy(), "ball radius theta_max"),
            Field(f"{pfx}tm2", tm2.copy(), "theta_max^2"),
            Field(f"{pfx}eps", np.array([proj.eps]), "projection tolerance"),
        ]
        gf = "gf"
        lines.append(gain_times("y", "dth"))
        lines.append(
            f"  {{ real d[{N}], n2 = R_(0.0); for (i = 0; i < {N}; ++i) {{"
            f" d[i] = ({theta})[i] - P->{pfx}c[i]; n2 = n2 + d[i] * d[i]; }}"
            f" if (n2 * (R_(1.0) + P->{pfx}eps[0]) > P->{pfx}tm2[0]) {{"
            f" real {gf}[{N}], ggf[{N}], push = R_(0.0), den = R_(0.0), corr = R_(0.0);"
            f" real f = ((R_(1.0) + P->{pfx}eps[0]) * n2 - P->{pfx}tm2[0]) /"
            f" (P->{pfx}eps[0] * P->{pfx}tm2[0]);"
            f" for (i = 0; i < {N}; ++i) {gf}[i] = ((R_(2.0) * (R_(1.0) + P->{pfx}eps[0])) /"
            f" (P->{pfx}eps[0] * P->{pfx}tm2[0])) * d[i];"
            + gain_times(gf, "ggf")
            + f" for (i = 0; i < {N}; ++i) {{ push = push + y[i] * ggf[i];"
            f" den = den + {gf}[i] * ggf[i]; }}"
            f" if (f > R_(0.0) && push > R_(0.0)) corr = push * f / (den > R_(0.0) ? den : R_(1.0));"
            f" for (i = 0; i < {N}; ++i) dth[i] = dth[i] - ggf[i] * corr; }} }}"
        )
        contain = (
            f"  {{ real d[{N}], n2 = R_(0.0); for (i = 0; i < {N}; ++i) {{"
            f" d[i] = ({theta})[i] - P->{pfx}c[i]; n2 = n2 + d[i] * d[i]; }}"
            f" if (n2 > P->{pfx}tm2[0]) {{ real sc = P->{pfx}tm[0] / AF_SQRT(n2);"
            f" for (i = 0; i < {N}; ++i) ({theta})[i] = P->{pfx}c[i] + d[i] * sc; }} }}"
        )
        bound = (
            f"{{ real n2 = R_(0.0); for (i = 0; i < {N}; ++i) {{ real d = ({theta})[i] -"
            f" P->{pfx}c[i]; n2 = n2 + d * d; }} for (i = 0; i < {N}; ++i)"
            f" onb[{{off}} + i] = (unsigned char)(n2 >= P->{pfx}tm2[0] * (R_(1.0) - R_(1e-12))); }}"
        )
    lines.append(f"  for (i = 0; i < {N}; ++i) ({theta})[i] = ({theta})[i] + {step} * dth[i];")
    if contain:
        lines.append(contain)
    lines.append("}")
    return P, "\n".join(lines), bound


def _predictor_params(m: dict, pfx: str, what: str) -> list[Field]:
    """The observer/predictor of the augmented schemes (``validated_predictor`` of the controllers)."""
    return [
        Field(f"{pfx}Phi", m["PhiT"].T.copy(), "exp((A + L) ts)"),
        Field(f"{pfx}Gam", m["GamT"].T.copy(), f"ZOH input matrix of the {what}"),
        Field(f"{pfx}B", m["B"][:, 0].copy(), "B"),
        Field(f"{pfx}L", m["L"].copy(), f"{what} gain L"),
        Field(f"{pfx}PB", m["PB"][:, 0].copy(), "P B"),
    ]


def _predictor_pre(pfx: str, n: int, scale: str = "") -> str:
    """x_hat(0) = x(0), ``e = x_hat - x``, ``ePB = e^T P B`` (times ``scale``)."""
    return f"""
  for (i = 0; i < {n}; ++i) xh0[i] = S->{pfx}started[0] ? S->{pfx}xh[i] : x[i];
  for (i = 0; i < {n}; ++i) e[i] = xh0[i] - x[i];
  ePB = af_dot({n}, e, P->{pfx}PB){scale};"""


def _predictor_post(pfx: str, n: int, drive: str) -> str:
    """``x_hat+ = Phi x_hat + Gam (B drive - L x)`` (exact ZOH), then the outputs."""
    return f"""
  af_mv({n}, {n}, P->{pfx}L, x, t1);
  for (i = 0; i < {n}; ++i) drive[i] = ({drive}) * P->{pfx}B[i] - t1[i];
  af_mv({n}, {n}, P->{pfx}Phi, xh0, t1);
  af_mv({n}, {n}, P->{pfx}Gam, drive, t2);
  for (i = 0; i < {n}; ++i) S->{pfx}xh[i] = t1[i] + t2[i];
  S->{pfx}started[0] = 1;
  ua[0] = ua0;
  for (i = 0; i < {n}; ++i) {{ err[i] = e[i]; xh[i] = xh0[i]; }}
"""


# -- components -------------------------------------------------------------------------------


def _mrac(ctrl, pfx: str) -> Block:
    from adaptflight.controllers import AugmentedMRAC  # noqa: F401  (documentation)

    if ctrl.law_substeps != 1:
        raise ExportError(
            f"AugmentedMRAC.law_substeps = {ctrl.law_substeps}: the sub-stepped observer and "
            "laws are simulated but not exported yet; export with law_substeps = 1"
        )
    m = ctrl._m
    n = m["n"]
    M, c = _affine(ctrl.psi, n, "AugmentedMRAC.psi")
    N = M.shape[0]
    b = Block("AugmentedMRAC", pfx, n_in=1, n_x=n, n_out=1, n_est=N + 1)
    b.equations = "Eq. (9.5)-(9.10), laws (9.45)/(9.46)"
    b.est_names = [f"theta[{i}]" for i in range(N)] + ["lambda"]
    b.params = _predictor_params(m, pfx, "observer") + [
        Field(f"{pfx}M", M, "regressor psi(x) = M x + c"),
        Field(f"{pfx}c", c, "regressor offset"),
        Field(f"{pfx}sgn", np.array([float(ctrl.lambda_sign)]), "lambda_sign"),
    ]
    b.state = [
        Field(f"{pfx}started", np.array([0]), "x_hat initialised from x", integer=True),
        Field(f"{pfx}xh", np.zeros(n), "observer state x_hat"),
        Field(f"{pfx}th", m["th0"][:, 0].copy(), "theta_hat"),
        Field(f"{pfx}lam", np.array([ctrl.lambda0]), "lambda_hat"),
    ]
    pt, bt, ct = _law(ctrl.theta_law, N, f"{pfx}tl_", f"S->{pfx}th", "psi", "ePB", "e", n, "theta")
    pl, bl, cl = _law(ctrl.lambda_law, 1, f"{pfx}ll_", f"S->{pfx}lam", "ubv", "ePB", "e", n,
                      "lambda")  # fmt: skip
    b.params += pt + pl
    b_theta = ct.replace("{off}", "0") or f"for (i = 0; i < {N}; ++i) onb[i] = 0;"
    b_lam = cl.replace("{off}", str(N)) or f"onb[{N}] = 0;"
    post = _predictor_post(pfx, n, "ub[0]")
    if m["error_bound"] is not None:  # the observer's state bound around the measurement
        b.params.append(Field(f"{pfx}eb", m["error_bound"].copy(), "|x_hat - x| bound"))
        post = post.replace("  S->" + f"{pfx}started[0] = 1;", _clip_to_x(pfx, n)
                            + f"  S->{pfx}started[0] = 1;")  # fmt: skip
    b.code = f"""
  real e[{n}], xh0[{n}], psi[{N}], ubv[1], drive[{n}], t1[{n}], t2[{n}], ePB, ua0;
  int i;{_predictor_pre(pfx, n, f" * P->{pfx}sgn[0]")}
  af_mv({N}, {n}, P->{pfx}M, x, psi);
  for (i = 0; i < {N}; ++i) psi[i] = psi[i] + P->{pfx}c[i];
  ua0 = -S->{pfx}lam[0] * ub[0] - af_dot({N}, psi, S->{pfx}th);
  ubv[0] = ub[0];
  for (i = 0; i < {N}; ++i) est[i] = S->{pfx}th[i];
  est[{N}] = S->{pfx}lam[0];
  {b_theta}
  {b_lam}
{bt}
{bl}{post}"""
    return b


def _clip_to_x(pfx: str, n: int, var: str = "S->{pfx}xh") -> str:
    """``x_hat`` clipped to ``x +- eb`` (``np.minimum(np.maximum(v, x - eb), x + eb)``)."""
    v = var.format(pfx=pfx)
    return (
        f"  for (i = 0; i < {n}; ++i) {v}[i] = AF_FMIN(AF_FMAX({v}[i], x[i] - P->{pfx}eb[i]),"
        f" x[i] + P->{pfx}eb[i]);\n"
    )


def _l1(ctrl, pfx: str) -> Block:
    if ctrl.sign != "corrected":
        raise ExportError(
            "AugmentedL1.sign = 'printed' is the thesis's sign slip (positive feedback, it "
            "diverges); it is not a design and is not exported"
        )
    m = ctrl._m
    n = m["n"]
    N = n + 3
    law = m["law"]
    if law.memory is not None:
        raise ExportError(f"AugmentedL1.memory ({type(law.memory).__name__}) is not covered")
    ns = int(ctrl.law_substeps)
    implicit = ctrl.law_integrator == "implicit"
    b = Block("AugmentedL1", pfx, n_in=1, n_x=n, n_out=1, n_est=N)
    b.equations = "Eq. (10.6)-(10.12) (predictor, filter, element-wise projected laws)"
    if ns > 1 or implicit:
        b.equations += f"; {ns} law sub-step(s) per period" + (
            ", implicit law step (error at the step's end)" if implicit else ""
        )
    b.est_names = ["omega", "lambda"] + [f"theta[{i}]" for i in range(n)] + ["sigma"]
    nd = m["DphiT"].shape[0]
    b.params = _predictor_params(m, pfx, "predictor") + [
        Field(f"{pfx}K", np.array([ctrl.K]), "filter gain K"),
        Field(f"{pfx}a", np.array([m["a"]]), "exp(-K h) (mode C), h the law step"),
        Field(f"{pfx}Dphi", m["DphiT"].T.copy(), "ZOH of D(s): state matrix"),
        Field(f"{pfx}Dgam", m["DgamT"].T[:, 0].copy(), "ZOH of D(s): input"),
        Field(f"{pfx}Dc", m["DcT"].T[0].copy(), "output of D(s)"),
        Field(f"{pfx}h", np.array([ctrl.law_ts]), "law step h = ts / law_substeps, s"),
    ]
    if implicit:
        b.params += [
            Field(f"{pfx}GB", m["GamB"].copy(), "Gam B (implicit law step)"),
            Field(f"{pfx}c1", np.array([m["c1"]]), "(P B) . (Gam B) (implicit law step)"),
        ]
    b.state = [
        Field(f"{pfx}started", np.array([0]), "x_hat initialised from x", integer=True),
        Field(f"{pfx}xh", np.zeros(n), "predictor state x_hat"),
        Field(f"{pfx}p", m["p0"].copy(), "[omega, lambda, theta..., sigma]_hat"),
        Field(f"{pfx}ua", np.zeros(1), "u_a (filter output)"),
        Field(f"{pfx}xd", np.zeros(nd), "state of D(s)"),
    ]
    bounded = ""
    if m["u_a_bound"] is not None:  # anti-windup: the filter state gives the clipped output
        b.params.append(Field(f"{pfx}uab", m["u_a_bound"].copy(), "|u_a| bound"))
        back = ""
        if ctrl.mode == "KD":
            b.params.append(Field(f"{pfx}Dcc", np.array([m["Dcc"]]), "Dc . Dc"))
            back = (f"\n      for (i = 0; i < {nd}; ++i) S->{pfx}xd[i] = S->{pfx}xd[i] - "
                    f"((y - yc) / P->{pfx}Dcc[0]) * P->{pfx}Dc[i];")  # fmt: skip
        bounded += f"""
    {{ real y = S->{pfx}ua[0], yc = AF_FMIN(AF_FMAX(y, -P->{pfx}uab[0]), P->{pfx}uab[0]);{back}
      S->{pfx}ua[0] = yc; }}"""
    if m["error_bound"] is not None:
        b.params.append(Field(f"{pfx}eb", m["error_bound"].copy(), "|x_hat - x| bound"))
        bounded += "\n" + _clip_to_x(pfx, n, "xk").rstrip("\n").replace("  for", "    for", 1)
    pl, code_law, bound = _law(law, N, f"{pfx}pl_", f"S->{pfx}p", "reg", "ePB", "e", n, "p",
                               step=f"P->{pfx}h[0]")  # fmt: skip
    b.params += pl
    b_p = bound.replace("{off}", "0") or f"for (i = 0; i < {N}; ++i) onb[i] = 0;"
    if ctrl.mode == "KD":
        filt = f"""
  {{ real t3[{nd}];
    af_mv({nd}, {nd}, P->{pfx}Dphi, S->{pfx}xd, t3);
    for (i = 0; i < {nd}; ++i) S->{pfx}xd[i] = t3[i] - P->{pfx}K[0] * eta * P->{pfx}Dgam[i];
    S->{pfx}ua[0] = af_dot({nd}, P->{pfx}Dc, S->{pfx}xd); }}"""
    else:
        filt = f"""
  {{ real v = -(eta - p0[0] * uak) / p0[0];
    S->{pfx}ua[0] = P->{pfx}a[0] * uak + (R_(1.0) - P->{pfx}a[0]) * v; }}"""
    if implicit:  # X0 = Phi xk + Gam (B (ub + eta) - L x); s = PB.(X0 - x) / (1 + h q c1)
        gsum = f"P->{pfx}pl_g[i]" if law_field_is_vector(pl, f"{pfx}pl_g") else f"P->{pfx}pl_g[0]"
        pre_law = f"""
    af_mv({n}, {n}, P->{pfx}L, x, t1);
    for (i = 0; i < {n}; ++i) drive[i] = (ub[0] + eta) * P->{pfx}B[i] - t1[i];
    af_mv({n}, {n}, P->{pfx}Phi, xk, t1);
    af_mv({n}, {n}, P->{pfx}Gam, drive, t2);
    for (i = 0; i < {n}; ++i) {{ xnew[i] = t1[i] + t2[i]; t1[i] = xnew[i] - x[i]; }}
    {{ real q = R_(0.0);
      for (i = 0; i < {N}; ++i) q = q + {gsum} * reg[i] * reg[i];
      ePB = af_dot({n}, t1, P->{pfx}PB) / (R_(1.0) + P->{pfx}h[0] * q * P->{pfx}c1[0]); }}"""
        post_law = f"""
    {{ real eta1 = af_dot({N}, S->{pfx}p, reg);
      for (i = 0; i < {n}; ++i) xk[i] = xnew[i] + (eta1 - eta) * P->{pfx}GB[i]; }}"""
    else:
        pre_law = ""
        post_law = f"""
    af_mv({n}, {n}, P->{pfx}L, x, t1);
    for (i = 0; i < {n}; ++i) drive[i] = (ub[0] + eta) * P->{pfx}B[i] - t1[i];
    af_mv({n}, {n}, P->{pfx}Phi, xk, t1);
    af_mv({n}, {n}, P->{pfx}Gam, drive, t2);
    for (i = 0; i < {n}; ++i) xk[i] = t1[i] + t2[i];"""
    b.code = f"""
  real e[{n}], xh0[{n}], xk[{n}], xnew[{n}], reg[{N}], p0[{N}], drive[{n}], t1[{n}], t2[{n}];
  real ePB, eta, ua0, uak;
  int i, k;{_predictor_pre(pfx, n)}
  ua0 = S->{pfx}ua[0];
  for (i = 0; i < {N}; ++i) est[i] = S->{pfx}p[i];
  {b_p}
  for (i = 0; i < {n}; ++i) {{ xk[i] = xh0[i]; err[i] = e[i]; xh[i] = xh0[i]; }}
  (void)xnew;
  for (k = 0; k < {ns}; ++k) {{  /* law sub-steps: x and u_b held over the period */
    uak = S->{pfx}ua[0];
    if (k > 0) {{
      for (i = 0; i < {n}; ++i) e[i] = xk[i] - x[i];
      ePB = af_dot({n}, e, P->{pfx}PB);
    }}
    reg[0] = uak; reg[1] = ub[0];
    for (i = 0; i < {n}; ++i) reg[2 + i] = x[i];
    reg[{N - 1}] = R_(1.0);
    for (i = 0; i < {N}; ++i) p0[i] = S->{pfx}p[i];
    eta = af_dot({N}, p0, reg);{pre_law}
{code_law}
{filt}{post_law}{bounded}
  }}
  for (i = 0; i < {n}; ++i) S->{pfx}xh[i] = xk[i];
  S->{pfx}started[0] = 1;
  ua[0] = ua0;
"""
    return b


def law_field_is_vector(fields: list[Field], name: str) -> bool:
    """Whether the law's gain field ``name`` holds one value per element."""
    return any(f.name == name and f.size > 1 for f in fields)


def _pwc(ctrl, pfx: str) -> Block:
    m = ctrl._m
    n = m["n"]
    Mg, cg = _affine(ctrl.g, n, "AugmentedL1PiecewiseConstant.g")
    if not (np.allclose(Mg, np.eye(n), rtol=0, atol=0) and not cg.any()):
        raise ExportError("AugmentedL1PiecewiseConstant.g: only the identity g_n(u_b) = u_b is "
                          "covered")  # fmt: skip
    b = Block("AugmentedL1PiecewiseConstant", pfx, n_in=n, n_x=n, n_out=n, n_est=n)
    b.equations = "Eq. (13.65)-(13.72) (piecewise-constant law, C(s) = K/(s + K))"
    b.est_names = [f"zeta[{i}]" for i in range(n)]
    b.params = [
        Field(f"{pfx}Phi", m["PhiT"].T.copy(), "exp((A + L) ts)"),
        Field(f"{pfx}Gam", m["GamT"].T.copy(), "ZOH input matrix of the predictor"),
        Field(f"{pfx}B", m["B"].copy(), "B (square)"),
        Field(f"{pfx}L", m["L"].copy(), "predictor gain L"),
        Field(f"{pfx}Ge", m["Ge"].copy(), "G_e = -Phi^-1 e^(A_e ts)"),
        Field(f"{pfx}Gh", m["Gh"].copy(), "G_h = Phi^-1"),
        Field(f"{pfx}a", np.array([m["a"]]), "exp(-K ts)"),
    ]
    zb, eb, ub_ = m["zeta_bound"], m["error_bound"], m["u_a_bound"]
    if zb is not None:
        b.params += [
            Field(f"{pfx}zb", zb, "bound on |zeta_hat| (per component)"),
            Field(f"{pfx}GhInv", m["GhInv"].copy(), "G_h^-1 (anti-windup of h)"),
        ]
    if eb is not None:
        b.params.append(Field(f"{pfx}eb", eb, "bound on |x_hat - x| after the update"))
    if ub_ is not None:
        b.params.append(Field(f"{pfx}uab", ub_, "bound on |u_a| (filter state)"))
    if zb is not None or eb is not None or ub_ is not None:
        b.equations += "; bounds on zeta_hat (h anti-windup), x_hat - x and u_a"
    b.state = [
        Field(f"{pfx}started", np.array([0]), "x_hat initialised from x", integer=True),
        Field(f"{pfx}xh", np.zeros(n), "predictor state x_hat"),
        Field(f"{pfx}h", np.zeros(n), "h_k"),
        Field(f"{pfx}ua", np.zeros(n), "u_a (filter output)"),
    ]
    clip_zeta = (
        ""
        if zb is None
        else f"""
  {{ int hit = 0; real zc;
    for (i = 0; i < {n}; ++i) {{
      zc = AF_FMIN(AF_FMAX(zeta[i], -P->{pfx}zb[i]), P->{pfx}zb[i]);
      if (zc != zeta[i]) hit = 1;
      zeta[i] = zc; }}
    if (hit) {{ for (i = 0; i < {n}; ++i) s1[i] = zeta[i] - t1[i];
      af_mv({n}, {n}, P->{pfx}GhInv, s1, S->{pfx}h); }} }}"""
    )
    clip_xh = (
        ""
        if eb is None
        else f"""
  for (i = 0; i < {n}; ++i)
    S->{pfx}xh[i] = AF_FMIN(AF_FMAX(S->{pfx}xh[i], x[i] - P->{pfx}eb[i]), x[i] + P->{pfx}eb[i]);"""
    )
    clip_ua = (
        ""
        if ub_ is None
        else f"""
  for (i = 0; i < {n}; ++i)
    S->{pfx}ua[i] = AF_FMIN(AF_FMAX(S->{pfx}ua[i], -P->{pfx}uab[i]), P->{pfx}uab[i]);"""
    )
    b.code = f"""
  real e[{n}], xh0[{n}], zeta[{n}], ua0[{n}], s1[{n}], drive[{n}], t1[{n}], t2[{n}];
  int i;
  for (i = 0; i < {n}; ++i) xh0[i] = S->{pfx}started[0] ? S->{pfx}xh[i] : x[i];
  for (i = 0; i < {n}; ++i) e[i] = xh0[i] - x[i];
  for (i = 0; i < {n}; ++i) S->{pfx}h[i] = S->{pfx}h[i] - e[i];
  af_mv({n}, {n}, P->{pfx}Ge, e, t1);
  af_mv({n}, {n}, P->{pfx}Gh, S->{pfx}h, t2);
  for (i = 0; i < {n}; ++i) zeta[i] = t1[i] + t2[i];{clip_zeta}
  for (i = 0; i < {n}; ++i) {{ ua0[i] = S->{pfx}ua[i]; s1[i] = ub[i] + ua0[i] + zeta[i]; }}
  af_mv({n}, {n}, P->{pfx}B, s1, t1);
  af_mv({n}, {n}, P->{pfx}L, x, t2);
  for (i = 0; i < {n}; ++i) drive[i] = t1[i] - t2[i];
  af_mv({n}, {n}, P->{pfx}Phi, xh0, t1);
  af_mv({n}, {n}, P->{pfx}Gam, drive, t2);
  for (i = 0; i < {n}; ++i) S->{pfx}xh[i] = t1[i] + t2[i];{clip_xh}
  for (i = 0; i < {n}; ++i)
    S->{pfx}ua[i] = P->{pfx}a[0] * ua0[i] - (R_(1.0) - P->{pfx}a[0]) * zeta[i];{clip_ua}
  S->{pfx}started[0] = 1;
  for (i = 0; i < {n}; ++i) {{ ua[i] = ua0[i]; est[i] = zeta[i]; err[i] = e[i]; xh[i] = xh0[i];
    onb[i] = 0; }}
"""
    return b


def _lti_fields(pfx: str, dlti, doc: str):
    """Parameters of a :class:`~adaptflight.lti.discrete.DiscreteLTI` (``x' = Phi x + Gam u``,
    ``y = C x + D u``), SISO, and the C of one step from ``uin`` to ``yout``."""
    Phi, Gam, C, D = dlti.matrices
    if Gam.shape[1] != 1 or C.shape[0] != 1:
        raise ExportError(f"{doc}: only SISO filters are covered")
    nf = Phi.shape[0]
    params = [
        Field(f"{pfx}Phi", Phi.copy() if nf else np.zeros(1), f"{doc}: ZOH state matrix"),
        Field(f"{pfx}Gam", Gam[:, 0].copy() if nf else np.zeros(1), f"{doc}: ZOH input"),
        Field(f"{pfx}C", C[0].copy() if nf else np.zeros(1), f"{doc}: output row"),
        Field(f"{pfx}D", np.array([float(D[0, 0])]), f"{doc}: feedthrough"),
    ]
    state = [Field(f"{pfx}x", np.zeros(max(nf, 1)), f"{doc}: state")]
    if nf == 0:
        code = f"yout = P->{pfx}D[0] * uin;"
    else:
        code = (
            f"{{ real tf[{nf}]; int jf; yout = af_dot({nf}, P->{pfx}C, S->{pfx}x) + P->{pfx}D[0] * uin;"
            f" af_mv({nf}, {nf}, P->{pfx}Phi, S->{pfx}x, tf);"
            f" for (jf = 0; jf < {nf}; ++jf) S->{pfx}x[jf] = tf[jf] + P->{pfx}Gam[jf] * uin; }}"
        )
    return params, state, code


def _mrac_actuator(ctrl, pfx: str) -> Block:
    base, F = ctrl._parts
    m = base._m
    n = m["n"]
    M, c = _affine(ctrl.psi, n, "AugmentedMRACActuator.psi")
    N = M.shape[0]
    b = Block("AugmentedMRACActuator", pfx, n_in=1, n_x=n, n_out=1, n_est=N + 1)
    b.equations = "Eq. (9.27)-(9.33) (observer on F(s) u_b, xi_hat)"
    b.est_names = [f"theta[{i}]" for i in range(N)] + ["xi"]
    fp, fs, fcode = _lti_fields(f"{pfx}F_", F, "nominal actuator F(s)")
    b.params = _predictor_params(m, pfx, "observer") + [
        Field(f"{pfx}M", M, "regressor psi(x) = M x + c"),
        Field(f"{pfx}c", c, "regressor offset"),
        *fp,
    ]
    b.state = [
        Field(f"{pfx}started", np.array([0]), "x_hat initialised from x", integer=True),
        Field(f"{pfx}xh", np.zeros(n), "observer state x_hat"),
        Field(f"{pfx}th", m["th0"][:, 0].copy(), "theta_hat"),
        Field(f"{pfx}xi", np.zeros(1), "xi_hat"),
        *fs,
    ]
    pt, bt, ct = _law(ctrl.theta_law, N, f"{pfx}tl_", f"S->{pfx}th", "psi", "ePB", "e", n, "theta")
    px, bx, cx = _law(ctrl.xi_law, 1, f"{pfx}xl_", f"S->{pfx}xi", "one", "ePB", "e", n, "xi")
    b.params += pt + px
    b_theta = ct.replace("{off}", "0")
    b_xi = cx.replace("{off}", str(N))
    b.code = f"""
  real e[{n}], xh0[{n}], psi[{N}], one[1], drive[{n}], t1[{n}], t2[{n}], ePB, ua0, Fb, uin, yout;
  int i;
  uin = ub[0];
  {fcode}
  Fb = yout;{_predictor_pre(pfx, n)}
  af_mv({N}, {n}, P->{pfx}M, x, psi);
  for (i = 0; i < {N}; ++i) psi[i] = psi[i] + P->{pfx}c[i];
  ua0 = -af_dot({N}, psi, S->{pfx}th) - S->{pfx}xi[0];
  one[0] = R_(1.0);
  for (i = 0; i < {N}; ++i) est[i] = S->{pfx}th[i];
  est[{N}] = S->{pfx}xi[0];
  {b_theta}
  {b_xi}
{bt}
{bx}{_predictor_post(pfx, n, "Fb")}"""
    return b


def _direct_mrac(ctrl, pfx: str) -> Block:
    A, B, Kr, P, Phi, Gam, Lm = ctrl._m
    n, mm = B.shape
    if mm != 1:
        raise ExportError("DirectMRAC: only a single input (B of one column) is covered")
    M, c = _affine(ctrl.psi, n, "DirectMRAC.psi")
    N = M.shape[0]
    nr = Kr.shape[1]
    th0 = np.zeros(N) if ctrl.theta0 is None else np.asarray(ctrl.theta0, float).reshape(N)
    kr0 = np.zeros(nr) if ctrl.kr0 is None else np.asarray(ctrl.kr0, float).reshape(nr)
    b = Block("DirectMRAC", pfx, n_in=0, n_x=n, n_out=1, n_est=N + nr, n_r=nr, standalone=True)
    b.equations = "Eq. (4.19)-(4.31) (reference model, u = -theta^T psi + K_r^T r, laws)"
    b.est_names = [f"theta[{i}]" for i in range(N)] + [f"k_r[{i}]" for i in range(nr)]
    b.params = [
        Field(f"{pfx}Phi", Phi.copy(), "exp((A_n + L) ts)"),
        Field(f"{pfx}Gam", Gam.copy(), "ZOH input matrix of the reference model"),
        Field(f"{pfx}BKr", (B @ Kr).copy(), "B K_r (reference input of the model)"),
        Field(f"{pfx}L", Lm.copy(), "model error feedback L"),
        Field(f"{pfx}PB", (P @ B)[:, 0].copy(), "P B"),
        Field(f"{pfx}M", M, "regressor psi(x) = M x + c"),
        Field(f"{pfx}c", c, "regressor offset"),
    ]
    b.state = [
        Field(f"{pfx}xn", np.zeros(n), "reference model state x_n"),
        Field(f"{pfx}th", th0, "theta_hat"),
        Field(f"{pfx}kr", kr0, "K_r_hat"),
    ]
    pt, bt, ct = _law(ctrl.theta_law, N, f"{pfx}tl_", f"S->{pfx}th", "psi", "ePB", "e", n, "theta")
    b.params += pt
    b_theta = ct.replace("{off}", "0") or f"for (i = 0; i < {N}; ++i) onb[i] = 0;"
    if ctrl.kr_law is not None:
        pk, bk, ck = _law(ctrl.kr_law, nr, f"{pfx}kl_", f"S->{pfx}kr", "mr", "ePB", "e", n, "k_r")
        b.params += pk
        b_kr = ck.replace("{off}", str(N)) or f"for (i = 0; i < {nr}; ++i) onb[{N} + i] = 0;"
    else:
        bk, b_kr = "", f"for (i = 0; i < {nr}; ++i) onb[{N} + i] = 0;"
    b.code = f"""
  real e[{n}], psi[{N}], mr[{nr}], drive[{n}], t1[{n}], t2[{n}], ePB, u0;
  int i;
  for (i = 0; i < {n}; ++i) e[i] = S->{pfx}xn[i] - x[i];
  ePB = af_dot({n}, e, P->{pfx}PB);
  af_mv({N}, {n}, P->{pfx}M, x, psi);
  for (i = 0; i < {N}; ++i) psi[i] = psi[i] + P->{pfx}c[i];
  u0 = -af_dot({N}, psi, S->{pfx}th) + af_dot({nr}, r, S->{pfx}kr);
  for (i = 0; i < {nr}; ++i) mr[i] = -r[i];
  (void)mr; /* the regressor of the k_r law, when there is one */
  for (i = 0; i < {N}; ++i) est[i] = S->{pfx}th[i];
  for (i = 0; i < {nr}; ++i) est[{N} + i] = S->{pfx}kr[i];
  {b_theta}
  {b_kr}
  for (i = 0; i < {n}; ++i) xh[i] = S->{pfx}xn[i];
{bt}
{bk}
  af_mv({n}, {nr}, P->{pfx}BKr, r, t1);
  af_mv({n}, {n}, P->{pfx}L, x, t2);
  for (i = 0; i < {n}; ++i) drive[i] = t1[i] - t2[i];
  af_mv({n}, {n}, P->{pfx}Gam, drive, t1);
  af_mv({n}, {n}, P->{pfx}Phi, S->{pfx}xn, t2);
  for (i = 0; i < {n}; ++i) S->{pfx}xn[i] = t2[i] + t1[i];
  ua[0] = u0;
  for (i = 0; i < {n}; ++i) err[i] = e[i];
"""
    return b


def _l1pwc_standalone(ctrl, pfx: str) -> Block:
    md = ctrl._m
    n, m = md["n"], md["m"]
    if md["unm"]:
        raise ExportError(
            "L1PiecewiseConstant: the unmatched-uncertainty filters (n > m) are not covered; "
            "export a fully actuated design (B_m square)"
        )
    b = Block("L1PiecewiseConstant", pfx, n_in=0, n_x=n, n_out=m, n_est=n, n_r=m, standalone=True)
    b.equations = "Eq. (7.58)-(7.78) (piecewise-constant law, D(s) = 1/s)"
    b.est_names = [f"sigma[{i}]" for i in range(n)]
    b.params = [
        Field(f"{pfx}Phi", md["PhiP"].copy(), "exp((A_n + L) ts)"),
        Field(f"{pfx}Gam", md["GamP"].copy(), "ZOH input matrix of the predictor"),
        Field(f"{pfx}Bm", md["Bm"].copy(), "B_m"),
        Field(f"{pfx}B", md["B"].copy(), "[B_m, B_um]"),
        Field(f"{pfx}L", md["L"].copy(), "predictor gain L"),
        Field(f"{pfx}Ge", md["Ge"].copy(), "G_e"),
        Field(f"{pfx}Gh", md["Gh"].copy(), "G_h"),
        Field(f"{pfx}Kg", md["Kg"].copy(), "prefilter K_g"),
        Field(f"{pfx}K", np.array([ctrl.K]), "filter gain K"),
        Field(f"{pfx}w0", np.array([ctrl.omega0]), "omega_0"),
    ]
    b.state = [
        Field(f"{pfx}started", np.array([0]), "x_hat initialised from x", integer=True),
        Field(f"{pfx}xh", np.zeros(n), "predictor state x_hat"),
        Field(f"{pfx}h", np.zeros(n), "h_k"),
        Field(f"{pfx}xd", np.zeros(m), "filter state x_D"),
    ]
    h_update = f"S->{pfx}h[i] = S->{pfx}h[i] - e[i];" if ctrl.law == "modified" else ""
    b.code = f"""
  real e[{n}], xh0[{n}], sig[{n}], u0[{m}], w[{n}], drive[{n}], t1[{n}], t2[{n}], kr[{m}];
  int i;
  for (i = 0; i < {n}; ++i) xh0[i] = S->{pfx}started[0] ? S->{pfx}xh[i] : x[i];
  for (i = 0; i < {n}; ++i) {{ e[i] = xh0[i] - x[i]; {h_update} }}
  af_mv({n}, {n}, P->{pfx}Ge, e, t1);
  af_mv({n}, {n}, P->{pfx}Gh, S->{pfx}h, t2);
  for (i = 0; i < {n}; ++i) sig[i] = t1[i] + t2[i];
  for (i = 0; i < {m}; ++i) u0[i] = -P->{pfx}K[0] * S->{pfx}xd[i];
  af_mv({m}, {m}, P->{pfx}Kg, r, kr);
  for (i = 0; i < {m}; ++i)
    S->{pfx}xd[i] = S->{pfx}xd[i] + P->ts[0] * (P->{pfx}w0[0] * u0[i] + sig[i] - kr[i]);
  for (i = 0; i < {m}; ++i) w[i] = P->{pfx}w0[0] * u0[i];
  af_mv({n}, {m}, P->{pfx}Bm, w, t1);
  af_mv({n}, {n}, P->{pfx}B, sig, t2);
  for (i = 0; i < {n}; ++i) drive[i] = t1[i] + t2[i];
  af_mv({n}, {n}, P->{pfx}L, x, t1);
  for (i = 0; i < {n}; ++i) drive[i] = drive[i] - t1[i];
  af_mv({n}, {n}, P->{pfx}Phi, xh0, t1);
  af_mv({n}, {n}, P->{pfx}Gam, drive, t2);
  for (i = 0; i < {n}; ++i) S->{pfx}xh[i] = t1[i] + t2[i];
  S->{pfx}started[0] = 1;
  for (i = 0; i < {m}; ++i) ua[i] = u0[i];
  for (i = 0; i < {n}; ++i) {{ est[i] = sig[i]; err[i] = e[i]; xh[i] = xh0[i]; onb[i] = 0; }}
"""
    return b


def _axiswise(ctrl, pfx: str) -> list[Block]:
    blocks = []
    for i, part in enumerate(ctrl.parts):
        b = block_of(part, f"{pfx}a{i}_")
        if (b.n_in, b.n_x, b.n_out) != (1, 1, 1):
            raise ExportError(f"AxisWise part {i} ({b.kind}): only single-input, single-state "
                              "parts are covered")  # fmt: skip
        blocks.append(b)
    return blocks


def _refuse_unimplemented(obj, spec: dict, name: str) -> None:
    """ExportError naming every option of ``obj`` the C export does not implement (the
    allow-list of :func:`adaptflight.validate.unimplemented_options`: a field the export was
    never taught about is refused, never ignored)."""
    why = unimplemented_options(obj, spec, name, "the C export")
    if why:
        raise ExportError("; ".join(why))


def _c_law_spec() -> dict:
    """The options of ``AdaptiveLaw`` the C law step implements (a constant gain; the interval
    and ball projections; the dead zone; sigma- and e-modification)."""
    from adaptflight.laws import (
        BallProjection,
        DeadZone,
        EModification,
        IntervalProjection,
        SigmaModification,
    )

    fields = dict.fromkeys

    def mode(m):
        return None if m == "estimate_in_prior" else f"{m!r} is not covered"

    return {
        "gamma": None,
        "projection": {IntervalProjection: {**fields(("low", "high", "eps")), "mode": mode},
                       BallProjection: {**fields(("radius", "center", "eps")), "mode": mode}},
        "dead_zone": {DeadZone: fields(("e0", "delta"))},
        "modifications": {SigmaModification: fields(("sigma",)),
                          EModification: fields(("sigma",))},
    }  # fmt: skip


def _c_kinds() -> dict:
    """Each exported block kind: the fields its C transcription implements (their values are
    checked where the block is transcribed; the laws by :func:`_c_law_spec`; ``hedge`` and
    ``memory`` are absent: not covered) and its transcription. Exact types: a subclass may
    override the step."""
    from adaptflight.controllers import (
        AugmentedL1,
        AugmentedL1PiecewiseConstant,
        AugmentedMRAC,
        AugmentedMRACActuator,
        DirectMRAC,
        L1PiecewiseConstant,
    )

    return {
        AugmentedL1: (("A", "B", "K", "gammas", "omega_bounds", "lambda_bounds", "theta_bounds",
                       "sigma_bound", "L", "Q", "eps", "omega0", "ts", "mode", "sign", "D",
                       "law_substeps", "law_integrator", "lambda0", "theta0", "error_bound",
                       "u_a_bound"), _l1),
        AugmentedMRAC: (("A", "B", "theta_law", "lambda_law", "L", "Q", "psi", "theta0",
                         "lambda0", "lambda_sign", "P", "ts", "law_substeps", "error_bound"),
                        _mrac),
        AugmentedMRACActuator: (("A", "B", "F", "theta_law", "xi_law", "L", "Q", "psi", "ts"),
                                _mrac_actuator),
        AugmentedL1PiecewiseConstant: (("A", "B", "K", "L", "g", "ts", "zeta_bound",
                                        "error_bound", "u_a_bound"), _pwc),
        DirectMRAC: (("A_n", "B", "K_r", "theta_law", "kr_law", "L", "psi", "Q", "theta0",
                      "kr0", "ts"), _direct_mrac),
        L1PiecewiseConstant: (("A_n", "B_m", "C", "K", "B_um", "omega0", "L", "K_g", "law",
                               "ts"), _l1pwc_standalone),
    }  # fmt: skip


def block_of(ctrl, pfx: str = "", *, for_export: bool = True) -> Block:
    """The :class:`Block` of an adaptive part (ExportError for an uncovered component).

    ``for_export`` is kept for callers that only read the layout (the compiled simulation)."""
    if getattr(ctrl, "hedge", None) is not None:
        raise ExportError(f"{type(ctrl).__name__}.hedge: hedging is not covered by the C export")
    kind = _c_kinds().get(type(ctrl))
    if kind is not None:
        fields, transcribe = kind
        _refuse_unimplemented(ctrl, dict.fromkeys(fields), type(ctrl).__name__)
        return transcribe(ctrl, pfx)
    raise ExportError(
        f"{type(ctrl).__name__}: not covered by the C export (covered: AugmentedMRAC, "
        "AugmentedMRACActuator, AugmentedL1, AugmentedL1PiecewiseConstant, AxisWise of those, "
        "with ActuatorModel and Augmented(engage=..., channels=...); DirectMRAC and "
        "L1PiecewiseConstant standalone)"
    )
