"""The tick prologue the compiled tick loops share (numba): the delay rings' slots and the plant's
parameter segment of the coming tick."""

from __future__ import annotations

from numba import njit

__all__ = []


@njit(cache=True, error_model="numpy", inline="always")
def next_tick(k, wa, am_n, wb, dmax, seg, seg_tick):
    """Advance to tick ``k``: the ring slots ``k % (am_n + 1)`` and ``k % (dmax + 1)`` from the
    previous tick's ``wa``, ``wb`` (counters, not an integer division per tick; -1 before tick 0)
    and the segment ``seg`` of ``seg_tick`` (segment starts, ticks) that tick ``k`` is in."""
    wa = wa + 1 if wa < am_n else 0
    wb = wb + 1 if wb < dmax else 0
    while seg + 1 < seg_tick.size and seg_tick[seg + 1] <= k:
        seg += 1
    return wa, wb, seg
