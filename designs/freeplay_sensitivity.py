"""Regime boundaries of the freeplay plant under modelling choices the paper leaves open.

Produces the sensitivity table of ``designs/freeplay.md`` (gap +/-2.12 deg,
ROM M = 4, U/U_f = 0.10..1.06 step 0.02, up and down path-following sweeps):

    python designs/freeplay_sensitivity.py > sensitivity.json
"""

import json

import numpy as np

from aeroctl.flutter import flutter_speed
from aeroctl.freeplay import PAPER_GAPS_DEG, FreeplayHinge
from aeroctl.lco import regime_boundaries_ratio, sweep
from aeroctl.model import AeroelasticModel
from aeroctl.section import TypicalSection


def main():
    ratios = np.round(np.arange(0.10, 1.061, 0.02), 3)
    undamped = TypicalSection().replace(zeta_h=0.0, zeta_alpha=0.0, zeta_beta=0.0)
    variants = {
        "series flap loads, n = 10 (default)": AeroelasticModel(kind="rom", M=4),
        "series flap loads, n = 40": AeroelasticModel(kind="rom", M=4, n=40),
        "exact flap loads (Theodorsen)": AeroelasticModel(kind="rom", M=4, flap_loads="exact"),
        "no structural damping": AeroelasticModel(undamped, kind="rom", M=4),
    }
    hinge = FreeplayHinge.from_deg(PAPER_GAPS_DEG[-1])
    out = {}
    for name, model in variants.items():
        U_f = flutter_speed(model).speed_m_s
        out[name] = {"U_f_m_s": U_f}
        for direction in ("up", "down"):
            edges = regime_boundaries_ratio(sweep(model, hinge, ratios * U_f, direction=direction, U_f=U_f))
            out[name][direction] = {k: None if r is None else round(r, 6) for k, r in edges.items()}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
