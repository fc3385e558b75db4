"""Unsteady thin-airfoil aerodynamics: exact Theodorsen theory, Peters' finite-state
inflow, and the generalized loads of the deformable airfoil."""
