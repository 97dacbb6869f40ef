"""SciPy's solve_ivp on the whole contact press of the 48 x 16 pad, the peer of
`cargo run --release -p bgdsl-peers --features contact-48x16 --bin contact_peers`.

The right-hand side and the sparse Jacobian are the run-time twin's own, called through the C ABI
of peers/ffi (libbgdsl_peers_ffi.so, loaded with ctypes): no Python reimplementation of the
model. The Jacobian's values come back in the twin's pattern and are summed into a CSC matrix
(scipy.sparse) whose structure is computed once. Radau and BDF get it sparse; LSODA only takes
a dense Jacobian (3138 x 3138), given as a callable.

Reads the export the Rust driver writes (target/peers/contact_press.json: the model, the output
times, the reference outputs, the per-state atol scales, the target error), tunes each method
over rtol (atol per state: rtol * scale, the library's rule) and times the fastest setting that
meets the target error (docs/CONVENTIONS.md §6: per output column, max |error| over the samples
/ max |reference|; the worst column) with time.perf_counter: the median of a few whole
solve_ivp calls. A run over CAP_S seconds is stopped and counted as failed.

Prints one JSON object per method on stdout and a readable line per run on stderr:

    target/peers-venv/bin/python peers/scipy/contact_bench.py target/peers/contact_press.json \
        target/release/libbgdsl_peers_ffi.so
"""

import ctypes
import json
import statistics
import sys
import time

import numpy as np
import scipy
import scipy.sparse
from scipy.integrate import solve_ivp

RTOLS = [1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8]
CAP_S = 120.0

F64P = ctypes.POINTER(ctypes.c_double)
USZP = ctypes.POINTER(ctypes.c_size_t)


class Twin:
    """The twin's scene behind the C ABI."""

    def __init__(self, lib_path, model, scene):
        lib = ctypes.CDLL(lib_path)
        lib.bgdsl_twin_load.restype = ctypes.c_void_p
        lib.bgdsl_twin_load.argtypes = [ctypes.c_char_p, ctypes.c_char_p]
        for name in ["bgdsl_twin_n", "bgdsl_twin_nnz", "bgdsl_twin_n_outputs"]:
            getattr(lib, name).restype = ctypes.c_size_t
            getattr(lib, name).argtypes = [ctypes.c_void_p]
        lib.bgdsl_twin_pattern.argtypes = [ctypes.c_void_p, USZP, USZP]
        lib.bgdsl_twin_initial.argtypes = [ctypes.c_void_p, F64P]
        for name in ["bgdsl_twin_rhs", "bgdsl_twin_jacobian", "bgdsl_twin_outputs"]:
            getattr(lib, name).argtypes = [ctypes.c_void_p, ctypes.c_double, F64P, F64P]
        lib.bgdsl_twin_free.argtypes = [ctypes.c_void_p]
        h = lib.bgdsl_twin_load(model.encode(), scene.encode())
        if not h:
            raise SystemExit(f"contact_bench.py: the twin did not load {model} scene {scene}")
        self.lib, self.h = lib, h
        self.n = lib.bgdsl_twin_n(h)
        self.nnz = lib.bgdsl_twin_nnz(h)
        self.ny = lib.bgdsl_twin_n_outputs(h)
        rows = np.zeros(self.nnz, dtype=np.uintp)
        cols = np.zeros(self.nnz, dtype=np.uintp)
        lib.bgdsl_twin_pattern(h, rows.ctypes.data_as(USZP), cols.ctypes.data_as(USZP))
        # CSC structure over the distinct (row, col) pairs; `slot` maps each pattern entry to
        # its place in the CSC data (repeated pairs add up).
        key = cols.astype(np.int64) * self.n + rows.astype(np.int64)
        uniq, slot = np.unique(key, return_inverse=True)
        self.slot = slot
        self.m = len(uniq)
        self.indices = (uniq % self.n).astype(np.int32)
        ucols = uniq // self.n
        self.indptr = np.searchsorted(ucols, np.arange(self.n + 1)).astype(np.int32)
        self.x0 = np.zeros(self.n)
        lib.bgdsl_twin_initial(h, self.x0.ctypes.data_as(F64P))
        self.vals = np.zeros(self.nnz)

    def rhs(self, t, x):
        x = np.ascontiguousarray(x, dtype=float)
        dx = np.empty(self.n)
        self.lib.bgdsl_twin_rhs(self.h, t, x.ctypes.data_as(F64P), dx.ctypes.data_as(F64P))
        return dx

    def jac_sparse(self, t, x):
        x = np.ascontiguousarray(x, dtype=float)
        self.lib.bgdsl_twin_jacobian(self.h, t, x.ctypes.data_as(F64P),
                                     self.vals.ctypes.data_as(F64P))
        data = np.bincount(self.slot, weights=self.vals, minlength=self.m)
        return scipy.sparse.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))

    def jac_dense(self, t, x):
        return self.jac_sparse(t, x).toarray()

    def outputs(self, t, x):
        x = np.ascontiguousarray(x, dtype=float)
        y = np.empty(self.ny)
        self.lib.bgdsl_twin_outputs(self.h, t, x.ctypes.data_as(F64P), y.ctypes.data_as(F64P))
        return y


def error(rows, reference):
    """Worst column of max |error| / max |reference| (inf when the run failed)."""
    if rows is None or rows.shape != reference.shape or not np.all(np.isfinite(rows)):
        return float("inf")
    diff = np.max(np.abs(rows - reference), axis=0)
    scale = np.max(np.abs(reference), axis=0)
    keep = scale > 0
    return float(np.max(diff[keep] / scale[keep]))


class Timeout(Exception):
    pass


def make_run(tw, t, method, jac, rtol, atol):
    """One whole simulation: solve_ivp from x0 with output at the sample times."""

    def run():
        deadline = time.perf_counter() + CAP_S

        def fun(tt, x):
            if time.perf_counter() > deadline:
                raise Timeout()
            return tw.rhs(tt, x)

        try:
            sol = solve_ivp(fun, (t[0], t[-1]), tw.x0, method=method, t_eval=t, jac=jac,
                            rtol=rtol, atol=atol)
        except Timeout:
            return None, f"stopped after {CAP_S:.0f} s"
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as e:
            # SuperLU's "Factor is exactly singular" (BDF on the barrier's stiff start) and
            # the like: a failed run of this setting, reported, not the end of the study.
            return None, f"failed: {type(e).__name__}: {e}"
        if not sol.success or sol.y.shape[1] != len(t):
            return None, f"failed: {sol.message}"
        rows = np.array([tw.outputs(tk, sol.y[:, k]) for k, tk in enumerate(t)])
        return rows, f"{sol.nfev} f-evals, {sol.njev} Jacobians, {sol.nlu} LU"

    return run


def median_time(run, runs):
    samples = []
    for _ in range(runs):
        t0 = time.perf_counter()
        run()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples), len(samples)


def main():
    export, lib_path = sys.argv[1], sys.argv[2]
    with open(export) as f:
        d = json.load(f)
    tw = Twin(lib_path, d["model"], d["scene"])
    t = np.array(d["t"], dtype=float)
    reference = np.array(d["reference"], dtype=float)
    scale = np.array(d["atol_scale"], dtype=float)
    target = d["target"]
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, python {sys.version.split()[0]}; "
          f"n = {tw.n}, Jacobian {tw.m} nonzeros; target error {target:.2e}", file=sys.stderr)
    variants = [
        ("Radau", "sparse", tw.jac_sparse),
        ("BDF", "sparse", tw.jac_sparse),
        ("LSODA", "dense", tw.jac_dense),
    ]
    for method, storage, jac in variants:
        contender = f"SciPy solve_ivp ({storage} Jacobian, twin via C ABI)"
        passing, closest = [], None
        for rtol in RTOLS:
            tol = f"rtol {rtol:.0e}, atol per-state"
            run = make_run(tw, t, method, jac, rtol, rtol * scale)
            t0 = time.perf_counter()
            rows, work = run()
            wall = time.perf_counter() - t0
            err = error(rows, reference)
            print(f"  {method} {tol}: error {err:.2e}, {wall:.2f} s ({work})", file=sys.stderr)
            if err <= target:
                passing.append((wall, err, tol, work, run))
                break  # tighter tolerances only cost more
            if closest is None or err < closest[0]:
                closest = (err, tol, work)
            if rows is None and "stopped" in work:
                break  # tighter ones would take longer still
        if passing:
            _, err, tol, work, run = min(passing, key=lambda q: q[0])
            med, runs = median_time(run, 3)
            entry = {"contender": contender, "method": method, "tolerances": tol, "error": err,
                     "median_s": med, "runs": runs, "work": work}
        else:
            err, tol, work = closest
            entry = {"contender": contender, "method": method, "tolerances": tol, "error": err,
                     "median_s": 0.0, "runs": 0, "work": work}
        print(json.dumps(entry))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
