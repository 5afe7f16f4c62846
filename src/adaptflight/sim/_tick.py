"""The tick bookkeeping the compiled tick loops share (numba): ring slots kept as counters (no
integer division per tick) and the plant's parameter segment of the coming tick."""

from __future__ import annotations

from adaptflight._numba import njit

__all__ = []


@njit(cache=True, error_model="numpy", inline="always")
def next_slot(w, top):
    """The counter after ``w`` of a ring of ``top + 1`` slots: ``(w + 1) % (top + 1)`` for
    ``-1 <= w <= top`` (``-1`` before the first step), without a division. A delay line of
    ``top`` steps writes at slot ``w`` and reads the oldest entry at ``next_slot(w, top)``."""
    return w + 1 if w < top else 0


@njit(cache=True, error_model="numpy", inline="always")
def next_tick(k, wb, dmax, seg, seg_tick):
    """Advance to tick ``k``: the command delay ring's slot ``k % (dmax + 1)`` from the previous
    tick's ``wb`` and the segment ``seg`` of ``seg_tick`` (segment starts, ticks) that tick ``k``
    is in."""
    wb = next_slot(wb, dmax)
    while seg + 1 < seg_tick.size and seg_tick[seg + 1] <= k:
        seg += 1
    return wb, seg
