"""Parameter uncertainty of the quadrotor (thesis Sec. 12.1, App. 17.2) and Monte Carlo sampling.

Delta-method moments of a ratio (Eq. (17.12), (17.18)), the moments of ``K = I^{-1}`` and of the
gyroscopic matrix ``H`` (Eq. (12.13)-(12.23)), the 5-sigma bounds of Eq. (12.54), the bounds on the
actuator error ``eta`` (Eq. (12.35)-(12.40)), and truncated sampling for Monte Carlo.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adaptflight.errors import ParameterError, describe

__all__ = [
    "EtaBounds",
    "mrac_parameter_bounds",
    "UncertaintyModel",
    "eta_bounds",
    "ratio_moments",
]


def ratio_moments(mean_x, mean_y, var_x, var_y, cov=0.0):
    """Approximate mean and variance of ``X / Y`` by the delta method.

    Parameters
    ----------
    mean_x, mean_y, var_x, var_y, cov : float or ndarray
        Moments of ``X`` and ``Y`` (broadcast together). ``Y`` must stay away from 0.

    Returns
    -------
    mean, var : float or ndarray

    Notes
    -----
    Eq. (17.12): ``E[X/Y] ~ mu_x/mu_y - Cov/mu_y^2 + mu_x Var(Y)/mu_y^3``;
    Eq. (17.18): ``Var(X/Y) ~ Var(X)/mu_y^2 - 2 mu_x Cov/mu_y^3 + mu_x^2 Var(Y)/mu_y^4``.
    """
    mx, my, vx, vy, c = (np.asarray(v, dtype=float) for v in (mean_x, mean_y, var_x, var_y, cov))
    if np.any(my == 0):
        raise ParameterError(describe("mean_y", "nonzero", mean_y))
    mean = mx / my - c / my**2 + mx * vy / my**3
    var = vx / my**2 - 2 * mx * c / my**3 + mx**2 * vy / my**4
    return mean, var


@dataclass(frozen=True, kw_only=True)
class UncertaintyModel:
    """Statistics of the uncertain quadrotor parameters (thesis Table 12.1, Sec. 12.1.2).

    Attributes
    ----------
    inertia_mean, inertia_std : (3,) float
        ``E[I]``, ``Std[I]`` per axis, kg m^2.
    damping_mean, damping_std : (3,) float
        ``E[A]`` (negative), ``Std[A]``, N m s.
    k_thrust_rel_std : float
        ``sigma_KT / E[K_T]`` (44e-4).
    tau_range : (float, float)
        Motor time constant range, s (uniform, [A]: the distribution is not stated).
    n_sigma : float
        Truncation of the normal distributions (5, Eq. (12.10), (12.12)).
    """

    inertia_mean: tuple[float, float, float] = (0.035, 0.035, 0.050)
    inertia_std: tuple[float, float, float] = (12e-4, 12e-4, 13e-4)
    damping_mean: tuple[float, float, float] = (-0.046, -0.046, -0.019)
    damping_std: tuple[float, float, float] = (24e-4, 24e-4, 10e-4)
    k_thrust_rel_std: float = 44e-4
    tau_range: tuple[float, float] = (0.05, 0.1)
    n_sigma: float = 5.0

    def __post_init__(self):
        for name in ("inertia_mean", "inertia_std", "damping_mean", "damping_std"):
            v = np.asarray(getattr(self, name), float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ParameterError(describe(name, "3 finite numbers", getattr(self, name)))
        if np.any(np.asarray(self.inertia_std) < 0) or np.any(np.asarray(self.damping_std) < 0):
            raise ParameterError(describe("inertia_std/damping_std", ">= 0", self.inertia_std))
        lo, hi = self.tau_range
        if not (0 < lo <= hi):
            raise ParameterError(describe("tau_range", "0 < low <= high (s)", self.tau_range))
        if not self.n_sigma > 0:
            raise ParameterError(describe("n_sigma", "> 0", self.n_sigma))

    # Eq. (12.13)-(12.15)
    @property
    def input_gain_moments(self) -> tuple[np.ndarray, np.ndarray]:
        """``(K_n, sigma_K)`` of ``K = 1/I`` per axis: (28.6, 28.6, 20.0), (0.98, 0.98, 0.52)."""
        m, v = ratio_moments(1.0, self.inertia_mean, 0.0, np.square(self.inertia_std))
        return m, np.sqrt(v)

    # Eq. (12.17)-(12.23)
    @property
    def gyro_moments(self) -> tuple[np.ndarray, np.ndarray]:
        """``(H_n, sigma_H)`` of ``H_ii = (I_j - I_k)/I_i``.

        Thesis values: (-0.43, 0.43, 0) and (0.054, 0.054, 0.034).
        """
        mi = np.asarray(self.inertia_mean)
        si = np.asarray(self.inertia_std)
        j, k = [1, 2, 0], [2, 0, 1]
        num_mean = mi[j] - mi[k]
        num_var = si[j] ** 2 + si[k] ** 2
        # numerator and denominator are independent (they share no inertia element)
        m, v = ratio_moments(num_mean, mi, num_var, si**2)
        return m, np.sqrt(v)

    # Eq. (12.54)
    @property
    def bounds(self) -> dict[str, np.ndarray]:
        """n-sigma bounds: ``|Lambda_K - 1|`` (0.1713, 0.13) and ``|H_delta|`` (0.27, 0.17)."""
        kn, sk = self.input_gain_moments
        _, sh = self.gyro_moments
        return {
            "lambda_K_minus_1": self.n_sigma * sk / kn,
            "H_delta": self.n_sigma * sh,
            "effectiveness_max": np.array(1 + self.n_sigma * self.k_thrust_rel_std),
        }

    def sample(self, rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
        """Draw ``n`` vehicles for Monte Carlo (Sec. 12.3.3).

        Returns
        -------
        dict
            ``inertia`` and ``damping`` of shape ``(n, 3)`` (independent normals truncated at
            ``n_sigma``), ``tau_motor`` ``(n,)`` (uniform on ``tau_range``), ``k_thrust_ratio``
            ``(n,)`` (``K_T/E[K_T]``, truncated normal), i.e. the effectiveness ``lambda``.
        """
        if not isinstance(rng, np.random.Generator):
            raise ParameterError(describe("rng", "a numpy.random.Generator", type(rng).__name__))
        if not (isinstance(n, int | np.integer) and n >= 1):
            raise ParameterError(describe("n", "an integer >= 1", n))
        c = self.n_sigma

        def tn(mean, std, size):
            z = _truncnorm().rvs(-c, c, size=size, random_state=rng)
            return np.asarray(mean) + np.asarray(std) * z

        return {
            "inertia": tn(self.inertia_mean, self.inertia_std, (n, 3)),
            "damping": tn(self.damping_mean, self.damping_std, (n, 3)),
            "tau_motor": rng.uniform(*self.tau_range, size=n),
            "k_thrust_ratio": tn(1.0, self.k_thrust_rel_std, n),
        }


def mrac_parameter_bounds(model: UncertaintyModel | None = None) -> dict[str, np.ndarray]:
    """Intervals of the MRAC parameters ``alpha_1``, ``alpha_2`` per axis (Eq. (13.11), (13.27)).

    ``alpha_2 = 1 - 1/Lambda_K`` with ``|Lambda_K - 1| <= b`` (Eq. (12.54)) and
    ``alpha_1 = alpha_2 A_n + A_delta`` with ``|A_delta| <= n_sigma sigma_A``.

    Returns
    -------
    dict
        ``alpha_1`` and ``alpha_2``, each ``(3, 2)`` rows ``[low, high]`` for X, Y, Z. Thesis:
        ``alpha_2`` Y ``[-0.2068, 0.1463]`` (printed "0.01463", a typo), Z ``[-0.1494, 0.1150]``;
        ``alpha_1`` Y ``[-0.0188, 0.0216]``.
    """
    m = model or UncertaintyModel()
    b = m.bounds["lambda_K_minus_1"]
    kn, sk = m.input_gain_moments
    # the thesis rounds sigma_K to 0.98 / 0.52 and K_n to 28.6 / 20 before taking 5 sigma
    b = m.n_sigma * np.round(sk, 2) / np.round(kn, 1)
    a2 = np.stack([1 - 1 / (1 - b), 1 - 1 / (1 + b)], axis=1)
    an = np.asarray(m.damping_mean)[:, None]
    da = m.n_sigma * np.asarray(m.damping_std)
    ends = a2 * an  # alpha_2 A_n at both ends (A_n < 0 flips the order)
    a1 = np.stack([ends.min(axis=1) - da, ends.max(axis=1) + da], axis=1)
    return {"alpha_1": a1, "alpha_2": a2}


@dataclass(frozen=True)
class EtaBounds:
    """Bounds on the actuator error, as multiples of ``u_sat`` (Eq. (12.36)-(12.40))."""

    conservative: float  # (12.36)
    same_sign: float  # (12.37)
    low_bandwidth: float  # (12.39)
    nominal_model: float  # (12.40), with ||xi|| <= eps u_sat


def eta_bounds(effectiveness_max: float = 1.022, eps: float = 0.2) -> EtaBounds:
    """Bounds of ``||eta||_inf / u_sat`` from Eq. (12.35)-(12.40).

    Parameters
    ----------
    effectiveness_max : float
        ``||lambda||_inf`` (1.022 at 5 sigma, Eq. (12.32)).
    eps : float
        Spurious moment fraction, ``|xi| <= eps |u|``, in [0, 0.2].

    Notes
    -----
    With the stated 1.022 and 0.2 the formulas give 2.222, 1.222, 0.222 and 1.222; the thesis
    prints 2.2022, 1.2022, 0.22, which follow from ``lambda_max = 1.0022`` (docs/reproduction.md).
    """
    if not (np.isfinite(effectiveness_max) and effectiveness_max > 0):
        raise ParameterError(
            describe("effectiveness_max", "a finite number > 0", effectiveness_max)
        )
    if not (0 <= eps <= 1):
        raise ParameterError(describe("eps", "in [0, 1]", eps))
    lam = float(effectiveness_max)
    return EtaBounds(
        conservative=lam + eps + 1.0,
        same_sign=lam + eps,
        low_bandwidth=(lam - 1.0) + eps,
        nominal_model=lam + eps,
    )


def _truncnorm():
    from scipy.stats import truncnorm  # imported on first use (scipy.stats is slow to load)

    return truncnorm
