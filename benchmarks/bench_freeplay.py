"""Benchmark: a Fig. 9 sweep with the exact switching scheme vs ``solve_ivp``.

Prints JSON. The sweep is three gaps x ``--speeds`` speeds, each speed
simulated ``--t-sim`` seconds from the end state of the previous one (path
following, the same seeds for both integrators) and analysed over its second
half. The reference integrates the same right-hand side
(:meth:`FreeplayPlant.rhs`) with ``solve_ivp``; its tolerance is the loosest
of a ladder whose LCO RMS amplitudes agree with the exact scheme's to 0.1 %
on a calibration speed set, and is reported. Both run in one process, one
core, in the same invocation. Besides the sweep times (integration, plant
set-up and LCO analysis, as a user runs it) the integrator-only times are
reported.

Usage: ``python benchmarks/bench_freeplay.py [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # tiny matrices: BLAS threads only cost (same for both)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from aeroctl.flutter import flutter_speed  # noqa: E402
from aeroctl.freeplay import FreeplayHinge, FreeplayPlant, FreeplayResponse, edge_initial_state  # noqa: E402
from aeroctl.lco import analyze  # noqa: E402
from aeroctl.model import AeroelasticModel  # noqa: E402

GAPS = (1.15, 1.83, 2.12)


def exact_run(plant, x0, t_sim, dt):
    return plant.simulate(x0, t_sim, dt, beta_bound=100 * plant.hinge.half_width)


def ivp_run(plant, x0, t_sim, dt, method, rtol):
    t = np.arange(int(round(t_sim / dt)) + 1) * dt
    sol = solve_ivp(lambda _, x: plant.rhs(x), (0.0, t[-1]), x0, method=method, t_eval=t,
                    rtol=rtol, atol=rtol * 1e-3)
    x = sol.y if sol.y.shape[1] == len(t) else np.pad(sol.y, ((0, 0), (0, len(t) - sol.y.shape[1])),
                                                      constant_values=np.nan)
    return FreeplayResponse(t=t, x=x, u=0 * t, w=0 * t, freeplay_moment=0 * t,
                            state_names=plant.model.state_names, diverged=not sol.success)


def run_sweep(model, U_f, ratios, t_sim, dt, runner, parts=None):
    """Path-following sweep of all gaps; returns metrics per (gap, ratio) and the time.

    ``parts`` (a dict), if given, receives the time spent in the integrator alone
    (``"integrate"``) and in the plant set-up (``"plant"``); the rest is the LCO analysis.
    """
    out, t0 = {}, time.perf_counter()
    t_int = t_plant = 0.0
    for gap in GAPS:
        hinge = FreeplayHinge.from_deg(gap)
        x_edge = edge_initial_state(model, hinge)
        x0 = x_edge
        for r in ratios:
            t1 = time.perf_counter()
            plant = FreeplayPlant(model, r * U_f, hinge)
            t2 = time.perf_counter()
            res = runner(plant, x0, t_sim, dt)
            t_plant, t_int = t_plant + t2 - t1, t_int + time.perf_counter() - t2
            met = analyze(res, hinge.half_width, 0.5 * t_sim)
            out[(gap, r)] = met
            x0 = x_edge if met.regime in ("decay", "divergent") else res.final_state
    if parts is not None:
        parts.update(integrate=t_int, plant=t_plant)
    return out, time.perf_counter() - t0


def rms_error(a, b):
    """Largest relative RMS difference where the exact run oscillates (inf if the other does not)."""
    err = 0.0
    for key, ma in a.items():
        mb = b[key]
        if ma.regime in ("lco", "nonperiodic"):
            if mb.regime not in ("lco", "nonperiodic"):
                return math.inf
            for dof in ("h", "alpha", "beta"):
                err = max(err, abs(mb.rms[dof] / ma.rms[dof] - 1))
    return err


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="10 speeds, 10 s each (a smoke run)")
    p.add_argument("--speeds", type=int, default=None, help="speeds per gap (default 40)")
    p.add_argument("--t-sim", type=float, default=None, help="simulated seconds per speed (default 20)")
    p.add_argument("--method", default="RK45", choices=("RK45", "DOP853"))
    args = p.parse_args(argv)
    n_speeds = args.speeds or (10 if args.quick else 40)
    t_sim = args.t_sim or (10.0 if args.quick else 20.0)
    dt = 5e-3
    model = AeroelasticModel(kind="rom", M=4)
    U_f = flutter_speed(model).speed_m_s
    ratios = list(np.round(np.linspace(0.2, 0.98, n_speeds), 4))
    p_exact, p_ref = {}, {}
    exact, t_exact = run_sweep(model, U_f, ratios, t_sim, dt, exact_run, p_exact)
    # calibrate the reference tolerance on a few speeds (path-following, one gap)
    calib = [ratios[i] for i in np.linspace(0, len(ratios) - 1, 5).astype(int)]
    chosen = None
    for rtol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
        runner = lambda pl, x, ts, d, rt=rtol: ivp_run(pl, x, ts, d, args.method, rt)  # noqa: E731
        a, _ = run_sweep(model, U_f, calib, t_sim, dt, exact_run)
        b, _ = run_sweep(model, U_f, calib, t_sim, dt, runner)
        if rms_error(a, b) <= 1e-3:
            chosen = rtol
            break
    chosen = chosen or 1e-8
    ref, t_ref = run_sweep(model, U_f, ratios, t_sim, dt,
                           lambda pl, x, ts, d: ivp_run(pl, x, ts, d, args.method, chosen), p_ref)
    print(json.dumps({
        "sweep": {"gaps_deg": list(GAPS), "speeds_per_gap": n_speeds, "t_sim_per_speed_s": t_sim,
                  "U_ratio_range": [ratios[0], ratios[-1]], "model": "rom M=4", "dt_out_s": dt},
        "exact_switching_s": t_exact,
        "solve_ivp_s": t_ref, "solve_ivp_method": args.method, "solve_ivp_rtol": chosen,
        "speedup": t_ref / t_exact,
        "exact_integrate_s": p_exact["integrate"], "solve_ivp_integrate_s": p_ref["integrate"],
        "integrator_speedup": p_ref["integrate"] / p_exact["integrate"],
        "plant_setup_s": p_exact["plant"], "lco_analysis_s": t_exact - p_exact["integrate"] - p_exact["plant"],
        "max_rel_rms_difference": rms_error(exact, ref),
        "regime_agreement": float(np.mean([exact[k].regime == ref[k].regime for k in exact])),
        "target_speedup": 20.0, "meets_target": t_ref / t_exact >= 20.0,
        "cpu_count": os.cpu_count(), "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg")
        else math.nan,
    }, indent=2))


if __name__ == "__main__":
    main()
