"""The modal event-driven run (ROMs) against the general expm / Taylor path of the same plant."""

import numpy as np
import pytest

import aeroctl.freeplay as fp
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, edge_initial_state
from aeroctl.model import AeroelasticModel

GAP = FreeplayHinge.from_deg(2.12)


def general(plant):
    """The same plant with the modal forms switched off (the Peters-model path)."""
    other = FreeplayPlant(plant.model, plant.U, plant.hinge)
    other._modal = None
    return other


def test_modal_forms_only_where_well_conditioned(rom4):
    assert FreeplayPlant(rom4, 12.0, GAP)._modal is not None
    assert FreeplayPlant(AeroelasticModel(kind="peters"), 12.0, GAP)._modal is None


@pytest.mark.parametrize("ratio,hinge,u,w", [
    (0.3, GAP, None, None),
    (0.7, GAP, None, None),
    (0.6, FreeplayHinge(-0.02, 0.05), 0.01, 0.2),  # asymmetric gap with hinge moment and gust
    (0.6, FreeplayHinge.preloaded(0.03, 0.5, 100.0), None, None),
])
def test_modal_run_equals_general_path(rom4, U_f, ratio, hinge, u, w):
    plant = FreeplayPlant(rom4, ratio * U_f, hinge)
    x0 = edge_initial_state(rom4, hinge)
    a = plant.simulate(x0, 5.0, 0.005, u=u, gust=w)
    b = general(plant).simulate(x0, 5.0, 0.005, u=u, gust=w)
    assert a.n_switches == b.n_switches > 20
    assert np.abs(a.x - b.x).max() < 1e-9 * np.abs(b.x).max()


def test_modal_crossings_are_exact_to_rounding(rom4, U_f, monkeypatch):
    """At every located crossing the guard function vanishes to the rounding of its modal sum."""
    found = []
    locate = fp._locate_modal

    def spy(W, lam, rho, hi, tau, h):
        root = locate(W, lam, rho, hi, tau, h)
        terms = W[0] * np.exp(lam * root)
        found.append((abs(terms.sum().real), np.abs(terms).sum()))
        return root

    monkeypatch.setattr(fp, "_locate_modal", spy)
    plant = FreeplayPlant(rom4, 0.7 * U_f, GAP)
    res = plant.simulate(edge_initial_state(rom4, GAP), 3.0, 0.005)
    assert len(found) >= res.n_switches > 50
    for g, scale in found:  # |g(tau*)| at the rounding level of its modal sum
        assert g <= 64 * np.finfo(float).eps * scale


def test_divergent_run_stops_like_general_path(rom4, U_f):
    plant = FreeplayPlant(rom4, 1.05 * U_f, GAP)
    x0 = edge_initial_state(rom4, GAP)
    bound = 20 * GAP.half_width
    a = plant.simulate(x0, 20.0, 0.005, beta_bound=bound)
    b = general(plant).simulate(x0, 20.0, 0.005, beta_bound=bound)
    assert a.diverged and b.diverged
    assert len(a.t) == len(b.t) < 4001
    assert a.n_switches == b.n_switches
    assert np.abs(a.x - b.x).max() < 1e-9 * np.abs(b.x).max()
