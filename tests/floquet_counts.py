"""The count rule the continuation tests check: across each step of a branch, the number of Floquet
multipliers outside the unit circle changes only as the events reported in that step allow."""

import numpy as np

#: Multipliers each event moves across the unit circle (a grazing: none of its own).
WEIGHT = {"fold": 1, "period-doubling": 1, "symmetry-breaking": 1, "branch-point": 1, "neimark-sacker": 2,
          "grazing": 0}


def unexplained_steps(branch) -> list:
    """``(k, (before, after), weight)`` of each step ``k`` whose change in the count of multipliers outside the
    circle its events do not account for: more than their weight, or of the other parity (a pair can leave
    and come back within one step)."""
    bad = []
    for k in range(1, len(branch.orbits)):
        n = [int(np.count_nonzero(np.abs(o.map_multipliers) > 1.0)) for o in branch.orbits[k - 1:k + 1]]
        w = sum(WEIGHT[b.type] for b in branch.bifurcations if b.index == k)
        if abs(n[1] - n[0]) > w or (w - abs(n[1] - n[0])) % 2:
            bad.append((k, tuple(n), w))
    return bad
