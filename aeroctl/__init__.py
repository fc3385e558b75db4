"""aeroctl: control-oriented aeroelastic modelling and flutter suppression.

Public API (physics first; controllers and plotting live in their own
modules and are imported from there).
"""

from aeroctl.aero.loads import AeroLoads, aero_loads, chebyshev_map, deformable_loads, theodorsen_loads
from aeroctl.aero.peters import PetersInflow, finite_state_C, peters_inflow
from aeroctl.aero.theodorsen import flap_functions, theodorsen_C
from aeroctl.flutter import (
    EigenSweep,
    FlutterResult,
    convergence_study,
    eigen_sweep,
    flutter_speed,
    modal_content,
    spectral_abscissa,
)
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, FreeplayResponse, edge_initial_state
from aeroctl.lco import LcoMetrics, SweepBranch, analyze, bifurcation, regime_boundaries, sweep
from aeroctl.lti import to_statespace
from aeroctl.model import MODEL_KINDS, AeroelasticModel
from aeroctl.section import TypicalSection

__version__ = "0.1.0"

__all__ = [
    "AeroLoads", "aero_loads", "chebyshev_map", "deformable_loads", "theodorsen_loads",
    "PetersInflow", "finite_state_C", "peters_inflow", "flap_functions", "theodorsen_C",
    "EigenSweep", "FlutterResult", "convergence_study", "eigen_sweep", "flutter_speed",
    "modal_content", "spectral_abscissa", "to_statespace", "MODEL_KINDS", "AeroelasticModel",
    "TypicalSection", "FreeplayHinge", "FreeplayPlant", "FreeplayResponse", "edge_initial_state",
    "LcoMetrics", "SweepBranch", "analyze", "bifurcation", "regime_boundaries", "sweep",
]
