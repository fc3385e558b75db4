"""Limit cycles of the freeplay plant.

- :mod:`~aeroctl.lco.metrics`: what a simulated response settles on (regime,
  whole-cycle RMS, Floquet multipliers, transient detection).
- :mod:`~aeroctl.lco.sweep`: path-following airspeed sweeps by simulation (a
  :class:`~aeroctl.freeplay.FreeplayHinge` and airspeeds in m/s).
- :mod:`~aeroctl.lco.shooting`: periodic orbits by Newton shooting on the
  exact flow, with their Floquet multipliers.
- :mod:`~aeroctl.lco.continuation`: branches of periodic orbits in airspeed
  (pseudo-arclength), stability along them; :mod:`~aeroctl.lco.bifurcations`
  locates their bifurcations; :mod:`~aeroctl.lco.switching` switches to the
  branches born at symmetry-breaking and period-doubling points;
  :mod:`~aeroctl.lco.branches` runs several seeds.
- :mod:`~aeroctl.lco.describing`: the one-harmonic describing-function
  predictor of the same branches.
"""

from aeroctl.lco.bifurcations import BifurcationPoint
from aeroctl.lco.branches import BranchSet, hysteresis_interval, trace_branches
from aeroctl.lco.continuation import OrbitBranch, continue_orbit
from aeroctl.lco.describing import compare_with_branch, describing_solutions, equivalent_stiffness
from aeroctl.lco.metrics import (
    DOF,
    REGIMES,
    LcoMetrics,
    analyze,
    floquet_multipliers,
    steady_window,
)
from aeroctl.lco.shooting import PeriodicOrbit, ShootingError, orbit_from_run, shoot
from aeroctl.lco.signals import cycle_rms, poincare_crossings
from aeroctl.lco.sweep import SweepBranch, bifurcation, regime_boundaries, regime_boundaries_ratio, sweep
from aeroctl.lco.switching import switch_branch

__all__ = ["LcoMetrics", "SweepBranch", "REGIMES", "DOF", "poincare_crossings", "cycle_rms", "steady_window",
           "analyze", "floquet_multipliers", "sweep", "bifurcation", "regime_boundaries", "regime_boundaries_ratio",
           "PeriodicOrbit", "ShootingError", "shoot", "orbit_from_run", "BifurcationPoint", "OrbitBranch",
           "continue_orbit", "switch_branch", "BranchSet", "trace_branches", "hysteresis_interval",
           "equivalent_stiffness", "describing_solutions", "compare_with_branch"]
