"""A batched gain search (thesis Sec. 13.2.4 by hand, here one batch per chunk): the MRAC sigma
gain against the observer error in S4, then the most delay-tolerant gains subject to a peak."""

import numpy as np

from adaptflight.analysis.tuning import grid_search
from adaptflight.scenarios.pitch_tuning import delay_margin_evaluator, disturbance_evaluator

axes = {"g1": [1.0], "g2": [1.0], "g3": [1.0], "g4": np.logspace(-2, 1, 8)}
res = grid_search(disturbance_evaluator("S4"), axes, "e_inf")
print("min sup|e|:", res.best, f"{res.best_value:.4f} rad/s")

dist, dm = disturbance_evaluator("S4"), delay_margin_evaluator("mrac", "worst", max_extra=16)
both = grid_search(lambda p: {**dist(p), **dm(p)}, axes, "tdm_s", maximize=True,
                   constraints={"max_error_deg": ("<=", 5.0)})  # fmt: skip
print("max TDM with peak <= 5 deg:", both.best, f"{both.best_value:.3f} s")
