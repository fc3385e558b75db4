"""Benchmark: limit-cycle branches by continuation vs the time-simulation up/down sweep.

Prints JSON. Both cover the same airspeed range (``--lo``..``--hi`` U/U_f,
ROM M = 4, gap +/-2.12 deg) in one run, on the same machine and load:

* **sweep**: :func:`aeroctl.lco.sweep` up and down at ``--speeds`` speeds
  (the library defaults: 20 s transient + 20 s analysed per speed, runs
  still nonperiodic continued), as used for paper Figs. 9-10. It finds the
  stable motions only, and the jump and hysteresis only to the step.
* **continuation**: :func:`aeroctl.lco.branches.trace_branches` from the
  seeds, every point with its Floquet multipliers, every bifurcation
  located; it adds the unstable cycles and the exact fold and stability
  boundaries. Seeds run ``--t-settle`` seconds (20 s: the same seed orbits
  as the library's 40 s to 1e-12, shooting converging from the shorter run).

The ratio to look at is ``speedup`` (sweep time / continuation time), and
``speedup_cpu`` (the same in process CPU time, less sensitive to other
load on a shared machine); the absolute times move with the machine's load.

``figs_9_10`` (with ``--figs-9-10``) adds the paper's other two gaps (1.15
and 1.83 deg): the sweeps must run again for each gap, while a symmetric
gap's branches scale exactly (:meth:`OrbitBranch.scaled`), so the one
continuation serves all three. It is the cost of reproducing Figs. 9-10,
reported beside the one-gap comparison above, not instead of it.
``corrections`` counts the corrector runs per route (segment flow of a known
switching sequence, or the exact plant where the sequence changed). ``OMP_NUM_THREADS=1`` for both.

Usage: ``python benchmarks/bench_continuation.py [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # tiny matrices: BLAS threads only cost (same for both)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from aeroctl.flutter import flutter_speed  # noqa: E402
from aeroctl.freeplay import FreeplayHinge  # noqa: E402
from aeroctl.lco import regime_boundaries_ratio, sweep  # noqa: E402
from aeroctl.lco.branches import hysteresis_interval, trace_branches  # noqa: E402
from aeroctl.model import AeroelasticModel  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="20 speeds, 10 s + 10 s per speed")
    ap.add_argument("--speeds", type=int, default=40)
    ap.add_argument("--lo", type=float, default=0.1)
    ap.add_argument("--hi", type=float, default=1.05)
    ap.add_argument("--gap-deg", type=float, default=2.12)
    ap.add_argument("--ds-max", type=float, default=0.1, help="largest continuation step (library default 0.1)")
    ap.add_argument("--figs-9-10", action="store_true",
                    help="also sweep the gaps 1.15 and 1.83 deg and scale the branches to them")
    ap.add_argument("--t-settle", type=float, default=20.0,
                    help="seed run length [s] (library default 40; 20 s gives the same seed orbits to 1e-12 here)")
    args = ap.parse_args(argv)
    speeds = 20 if args.quick else args.speeds
    t_part = 10.0 if args.quick else 20.0
    model = AeroelasticModel(kind="rom", M=4)
    U_f = flutter_speed(model).speed_m_s
    ratios = np.round(np.linspace(args.lo, args.hi, speeds), 6)

    hinge = FreeplayHinge.from_deg(args.gap_deg)
    t0, c0 = time.perf_counter(), time.process_time()
    sweeps = [sweep(model, hinge, ratios * U_f, direction=d, U_f=U_f, t_transient=t_part, t_record=t_part)
              for d in ("up", "down")]
    t_sweep, c_sweep = time.perf_counter() - t0, time.process_time() - c0

    t0, c0 = time.perf_counter(), time.process_time()
    found = trace_branches(model, hinge, [0.3 * U_f, 0.4 * U_f, 0.5 * U_f], args.lo * U_f, args.hi * U_f,
                           t_settle=args.t_settle, ds_max=args.ds_max)
    t_cont, c_cont = time.perf_counter() - t0, time.process_time() - c0

    free = flutter_speed(model.with_(flap_stiffness=0.0)).speed_m_s
    hyst = hysteresis_interval(found.branches, free)
    branches = []
    for b in found.branches:
        its = b.iterations[b.iterations > 0]
        branches.append({"points": len(b.orbits), "unstable_points": int(np.count_nonzero(~b.stable)),
                         "U_ratio_range": [float(b.U.min() / U_f), float(b.U.max() / U_f)],
                         "newton_iterations_per_point": float(its.mean()), "newton_iterations_max": int(its.max()),
                         "bifurcations": [[x.type, round(x.U / U_f, 6)] for x in b.bifurcations],
                         "end_reasons": list(b.end_reasons), "corrections": dict(b.corrections)})
    n_points = sum(br["points"] for br in branches)
    out = {
        "model": "rom M=4", "gap_deg": args.gap_deg, "U_f_m_s": U_f, "U_ratio_range": [args.lo, args.hi],
        "sweep": {"speeds": speeds, "directions": 2, "seconds_per_speed": 2 * t_part, "time_s": t_sweep,
                  "cpu_s": c_sweep,
                  "step_U_ratio": float(ratios[1] - ratios[0]),
                  "boundaries_up": regime_boundaries_ratio(sweeps[0]),
                  "boundaries_down": regime_boundaries_ratio(sweeps[1])},
        "continuation": {"branches": branches, "points": n_points, "time_s": t_cont,
                         "cpu_s": c_cont, "ds_max": args.ds_max, "seed_t_settle_s": args.t_settle,
                         "time_per_point_s": t_cont / n_points,
                         "newton_iterations_per_point": float(np.mean(np.concatenate(
                             [b.iterations[b.iterations > 0] for b in found.branches]))),
                         "hysteresis_U_ratio": None if hyst is None else [hyst[0] / U_f, hyst[1] / U_f],
                         "seeds": [{"U_ratio": s["U"] / U_f, "status": s["status"]} for s in found.seeds]},
        "speedup": t_sweep / t_cont,
        "speedup_cpu": c_sweep / c_cont,
        "speedup_per_point": (t_sweep / (2 * speeds)) / (t_cont / n_points),
        "target_speedup": 10.0,
    }
    if args.figs_9_10:
        out["figs_9_10"] = _three_gaps(model, U_f, ratios, t_part, args.gap_deg, found, c_sweep, c_cont)
    print(json.dumps(out, indent=2))


def _three_gaps(model, U_f, ratios, t_part, gap_deg, found, c_sweep, c_cont):
    """The sweeps of the other two gaps of Figs. 9-10 against scaling the branches (CPU seconds)."""
    others = [g for g in (1.15, 1.83, 2.12) if abs(g - gap_deg) > 1e-9]
    c0 = time.process_time()
    for g in others:
        for d in ("up", "down"):
            sweep(model, FreeplayHinge.from_deg(g), ratios * U_f, direction=d, U_f=U_f, t_transient=t_part,
                  t_record=t_part)
    c_more = time.process_time() - c0
    c0 = time.process_time()
    scaled = [[b.scaled(g / gap_deg) for b in found.branches] for g in others]
    c_scale = time.process_time() - c0
    return {"gaps_deg": [gap_deg] + others, "sweep_cpu_s": c_sweep + c_more, "continuation_cpu_s": c_cont + c_scale,
            "scaled_branches": sum(len(s) for s in scaled),
            "speedup_cpu": (c_sweep + c_more) / (c_cont + c_scale)}


if __name__ == "__main__":
    main()
