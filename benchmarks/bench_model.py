"""Benchmark: build a model and find its flutter speed; a 1,000-speed eigenvalue sweep.

Prints JSON with median wall times [s] and, as a baseline measured in the same
run, the time of 1,000 bare ``numpy.linalg.eigvals`` calls on matrices of the
same size, so the ratio ``sweep / bare_eigvals`` is machine-independent.

    python benchmarks/bench_model.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from aeroctl.flutter import flutter_speed
from aeroctl.model import AeroelasticModel


def _median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args(argv)
    out = {}
    for kind, M in (("peters", None), ("rom", 4), ("rom-sc", 2)):
        model = AeroelasticModel(kind=kind, M=M)
        speeds = np.linspace(1.0, 40.0, 1000)
        A = model.state_matrices(20.0)[0]
        rng = np.random.default_rng(0)
        mats = [A + 1e-9 * rng.standard_normal(A.shape) for _ in range(1000)]
        t_build_flutter = _median_time(lambda: flutter_speed(AeroelasticModel(kind=kind, M=M)), args.repeat)
        t_sweep = _median_time(lambda: model.eigenvalues(speeds), args.repeat)
        t_bare = _median_time(lambda: [np.linalg.eigvals(m) for m in mats], args.repeat)
        out[kind] = {"n_states": A.shape[0], "build_and_flutter_s": t_build_flutter,
                     "sweep_1000_s": t_sweep, "bare_eigvals_1000_s": t_bare,
                     "sweep_over_bare_ratio": t_sweep / t_bare}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
