"""LTI analysis: norms (L1, H2, H-inf), Lyapunov, margins and delay margins, delays and ZOH, PE.

Accepts python-control ``StateSpace``/``TransferFunction`` objects and plain ``(A, B, C, D)``
tuples; continuous time, SI units.
"""

from adaptflight.lti._convert import as_ss, as_tf_siso, is_hurwitz, spectral_abscissa
from adaptflight.lti.delay import delay_response, pade, zoh_lag, zoh_response
from adaptflight.lti.discrete import DelayLine, DiscreteLTI, saturate, zoh_discretize
from adaptflight.lti.excitation import excitation, excitation_profile
from adaptflight.lti.lyapunov import lyapunov
from adaptflight.lti.margins import (
    Margins,
    MarginsBatch,
    OpenLoopUnstableWarning,
    loop_margins,
    loop_margins_batch,
)
from adaptflight.lti.norms import (
    L1Norm,
    h2_norm,
    h2_norm_sq,
    hinf_norm,
    l1_norm,
    l1_norm_bound,
    l1_norm_info,
)

__all__ = [
    "DelayLine",
    "DiscreteLTI",
    "saturate",
    "zoh_discretize",
    "L1Norm",
    "Margins",
    "OpenLoopUnstableWarning",
    "MarginsBatch",
    "as_ss",
    "as_tf_siso",
    "delay_response",
    "excitation",
    "excitation_profile",
    "h2_norm",
    "h2_norm_sq",
    "hinf_norm",
    "is_hurwitz",
    "l1_norm",
    "l1_norm_bound",
    "l1_norm_info",
    "loop_margins",
    "loop_margins_batch",
    "lyapunov",
    "pade",
    "spectral_abscissa",
    "zoh_lag",
    "zoh_response",
]
