"""Which of two extremals of the same maneuver is cheaper, to the accuracy of their costs: the label
``lower_local_optimum`` of the disk's (Putkaradze & Rogers Sec. 3.1, (3.18)) and the ball's
(Fig. 3.3, (3.65)) maneuvers, and the obstacle problem's choice between two kinds of extremal.

>>> lower_local_optimum(5.443, 8.096), lower_local_optimum(1.0, 1.0 + 1e-6)
('cold start', 'tie')
>>> cheapest_start([13.10, 14.08]), cheapest_start([17.00, 16.99999])
(0, 0)
"""

from __future__ import annotations

#: Two extremals' costs count as ordered (``lower_local_optimum``) only when they differ by more
#: than this relative to the larger; closer, the label is "tie".  Its size: each cost is an integral
#: over a solve_bvp solution at relative tolerance 1e-6 (ball) or 1e-8 (disk); loosening it a
#: hundredfold moves the cost by 1e-6 relative at most (the chapters' mesh-refinement key numbers;
#: measured 9e-8 on the obstacle course), so 1e-4 is 100 times the cost's own uncertainty.  The
#: extremals compared so far differ by 5 % to 50 %.
COST_ORDER_RTOL = 1e-4


def lower_local_optimum(cost_cold: float, cost_continuation: float) -> str:
    """Which extremal is cheaper: "cold start", "continuation", or "tie" when their costs differ by
    no more than :data:`COST_ORDER_RTOL` (read at call time) relative to the larger."""
    if abs(cost_cold - cost_continuation) <= COST_ORDER_RTOL * max(abs(cost_cold), abs(cost_continuation)):
        return "tie"
    return "cold start" if cost_cold < cost_continuation else "continuation"


def cheapest_start(costs) -> int:
    """Which of several starts' extremals a multistart keeps: the index of the cheapest cost, the
    first start's unless a later one is cheaper than the one kept so far by more than
    :data:`COST_ORDER_RTOL` (read at call time) relative.  So two extremals whose costs cannot be
    ordered keep the earlier start's, and the choice never rests on a difference that rounding
    could reverse.  Raises ValueError on no costs."""
    costs = [float(c) for c in costs]
    if not costs:
        raise ValueError("cheapest_start needs at least one cost; got none")
    keep = 0
    for k, c in enumerate(costs[1:], 1):
        if c < costs[keep] * (1 - COST_ORDER_RTOL):
            keep = k
    return keep
