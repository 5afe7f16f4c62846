"""The mechanisms the Ch. 13 table checks rest on, checked tightly (issue 33): the table's
+-60-70 % tolerances would not notice an off-by-one in the command delay line or another
reaction-time definition, so they are pinned here.

* The command delay line of the Ch. 13 loop (scenario S4: the thesis pitch axis with its
  one-sample command delay, ``extra_delay_samples`` added by the delay-margin searches): the
  applied command is the controller's command exactly ``delay_samples + extra`` ticks earlier,
  zero before, on the numpy and on the compiled engine (the definition of a d-sample delay).
* The reaction time (thesis Sec. 13.2.5): the time from the disturbance's onset to the peak of
  the error, the first peak on a tie, the onset itself if the error peaks there.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from adaptflight.scenarios import get_scenario
from adaptflight.scenarios.pitch import run_pitch
from adaptflight.sim.metrics import reaction_time


@pytest.mark.parametrize("extra", [0, 1, 3])
@pytest.mark.parametrize("engine", ["numpy", "compiled"])
def test_the_command_delay_line_counts_its_ticks(extra, engine, monkeypatch):
    import adaptflight.scenarios.pitch as pitch

    real = pitch.SimConfig
    monkeypatch.setattr(pitch, "SimConfig", lambda **kw: real(**kw, engine=engine))
    sc = dataclasses.replace(get_scenario("S4"), t_end=8.0)
    res = run_pitch(sc, extra_delay_samples=extra).result
    d = sc.delay_samples + extra
    u, ua = res["u"][:, :, 0], res["u_applied"][:, :, 0]
    assert np.abs(u).max() > 0  # a command that moves, so a shift would show
    np.testing.assert_array_equal(ua[:, d:], u[:, : u.shape[1] - d])
    np.testing.assert_array_equal(ua[:, :d], 0.0)


def test_the_reaction_time_is_onset_to_the_first_peak_of_the_error():
    t = np.arange(0, 10, 0.01)
    t0 = 2.0
    e = np.where(t >= t0, np.exp(-((t - 3.25) ** 2)), 0.0)  # peaks 1.25 s after the onset
    assert reaction_time(t, e[None], t0)[0] == pytest.approx(1.25, abs=1e-12)
    # the peak of |error|, so a negative excursion counts; on a tie, the first
    e2 = np.where(t >= t0, -np.exp(-((t - 4.0) ** 2)), 0.0)
    assert reaction_time(t, e2[None], t0)[0] == pytest.approx(2.0, abs=1e-12)
    flat = np.where(t >= t0, 1.0, 0.0)
    assert reaction_time(t, flat[None], t0)[0] == pytest.approx(0.0, abs=1e-12)
    # the error before the onset is not looked at
    early = np.where(t < t0, 5.0, 0.0) + np.where(t >= 6.0, 0.5, 0.0)
    assert reaction_time(t, early[None], t0)[0] == pytest.approx(4.0, abs=1e-12)
