"""Flap controllers: LQR, LQG, H-infinity as ``control.StateSpace`` objects, and CasADi NMPC.

Controllers import the physics modules, never the other way round.
"""

from aeroctl.controllers._base import CONTROLLER_KINDS, MEASURED, FlapController
from aeroctl.controllers.hinf import HINF_DEFAULTS, design_hinf, generalized_plant, hinf_controller
from aeroctl.controllers.lqr import LQG_DEFAULTS, LQR_DEFAULTS, design_lqg, design_lqr, lqr_gain
from aeroctl.controllers.nmpc import FreeplayNMPC, NMPCRun, simulate_nmpc
from aeroctl.controllers.robust import NU_GRID, design_freeplay_robust, robust_first_loss

__all__ = ["CONTROLLER_KINDS", "MEASURED", "FlapController", "HINF_DEFAULTS", "design_hinf", "generalized_plant",
           "hinf_controller", "LQG_DEFAULTS", "LQR_DEFAULTS", "design_lqg", "design_lqr", "lqr_gain", "NU_GRID",
           "design_freeplay_robust", "robust_first_loss", "FreeplayNMPC", "NMPCRun", "simulate_nmpc"]
