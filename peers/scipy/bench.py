"""SciPy's solve_ivp on the paper's case1, the peer of `cargo run --release -p bgdsl-peers --bin peers`.

Reads the export the Rust driver writes (target/peers/case1.json: A, c, x0, the output map of
r4, the output times and the exact modal reference), tunes Radau, BDF and LSODA (rtol and atol
over a grid; the analytic Jacobian, the constant A, given dense and for Radau and BDF also
sparse), and times the fastest setting that meets the target error (docs/CONVENTIONS.md §6: per
output column r4.ux, r4.uy, max |error| over the samples / max |reference|; the worst column)
with time.perf_counter: warm-up, then the median of many runs of the whole solve_ivp call.

Prints one JSON object per method on stdout (read by the Rust driver) and a readable line per
method on stderr. Run it through the project's virtual environment:

    sh peers/scipy/setup.sh
    target/peers-venv/bin/python peers/scipy/bench.py target/peers/case1.json
"""

import argparse
import json
import statistics
import sys
import time

import numpy as np
import scipy
import scipy.sparse
from scipy.integrate import solve_ivp

RTOLS = [1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10]


def load(path):
    with open(path) as f:
        d = json.load(f)
    n = d["n"]
    return {
        "n": n,
        "a": np.array(d["a"], dtype=float).reshape(n, n),
        "c": np.array(d["c"], dtype=float),
        "x0": np.array(d["x0"], dtype=float),
        "out": np.array(d["out"], dtype=float).reshape(2, n),
        "out_offset": np.array(d["out_offset"], dtype=float),
        "t": np.array(d["t"], dtype=float),
        "reference": np.array(d["reference"], dtype=float),
        "atol_scale": np.array(d["atol_scale"], dtype=float),
        "target": d["target"],
    }


def error(r4, reference):
    """Worst column of max |error| / max |reference| (inf when the run failed)."""
    if r4 is None or r4.shape != reference.shape or not np.all(np.isfinite(r4)):
        return float("inf")
    diff = np.max(np.abs(r4 - reference), axis=0)
    scale = np.max(np.abs(reference), axis=0)
    return float(np.max(diff / scale))


def make_run(p, method, jac, rtol, atol):
    """One whole simulation: solve_ivp from x0 over [0, 10] with output at the 101 times."""
    a, c, x0, t = p["a"], p["c"], p["x0"], p["t"]

    def fun(_t, x):
        return a @ x + c

    def run():
        sol = solve_ivp(fun, (t[0], t[-1]), x0, method=method, t_eval=t, jac=jac,
                        rtol=rtol, atol=atol)
        if not sol.success:
            return None, ""
        r4 = (p["out"] @ sol.y).T + p["out_offset"]
        work = f"{sol.nfev} f-evals, {sol.njev} Jacobians, {sol.nlu} LU"
        return r4, work

    return run


def median_time(run, budget, min_runs):
    """Warm-up, then the median of as many runs as fit in `budget` seconds (at least min_runs)."""
    run()
    run()
    samples = []
    start = time.perf_counter()
    while len(samples) < min_runs or (time.perf_counter() - start < budget and len(samples) < 10000):
        t0 = time.perf_counter()
        run()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples), len(samples)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("export")
    ap.add_argument("--budget-ms", type=float, default=1000.0)
    args = ap.parse_args()
    p = load(args.export)
    budget = args.budget_ms / 1000.0
    a_sparse = scipy.sparse.csc_matrix(p["a"])
    variants = [
        ("Radau", "dense", p["a"]),
        ("Radau", "sparse", a_sparse),
        ("BDF", "dense", p["a"]),
        ("BDF", "sparse", a_sparse),
        # LSODA takes the Jacobian only as a callable (an array trips its `jac or ...`).
        ("LSODA", "dense", lambda _t, _x: p["a"]),
    ]
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, python {sys.version.split()[0]}",
          file=sys.stderr)
    for method, storage, jac in variants:
        contender = f"SciPy solve_ivp ({storage} Jacobian)"
        passing, closest = [], None
        for rtol in RTOLS:
            modes = [
                ("per-state", rtol * p["atol_scale"]),
                (f"{rtol * 1e-3:.0e}", rtol * 1e-3),
                (f"{rtol * 1e-4:.0e}", rtol * 1e-4),
            ]
            for label, atol in modes:
                tol = f"rtol {rtol:.0e}, atol {label}"
                run = make_run(p, method, jac, rtol, atol)
                r4, work = run()
                err = error(r4, p["reference"])
                if err <= p["target"]:
                    med, _ = median_time(run, budget / 8, 3)
                    passing.append((med, err, tol, work, run))
                elif closest is None or err < closest[0]:
                    closest = (err, tol, work)
        if passing:
            _, err, tol, work, run = min(passing, key=lambda q: q[0])
            med, runs = median_time(run, budget, 10)
            entry = {"contender": contender, "method": method, "tolerances": tol, "error": err,
                     "median_s": med, "runs": runs, "work": work}
        else:
            err, tol, work = closest
            entry = {"contender": contender, "method": method, "tolerances": tol, "error": err,
                     "median_s": 0.0, "runs": 0, "work": work}
        print(json.dumps(entry))
        sys.stdout.flush()
        print(f"{contender} {method}: {tol}: error {entry['error']:.2e}, "
              f"median {entry['median_s'] * 1e3:.2f} ms over {entry['runs']} runs ({work})",
              file=sys.stderr)


if __name__ == "__main__":
    main()
