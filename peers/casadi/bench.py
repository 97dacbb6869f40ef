"""CasADi's generated C for case1's right-hand side and Jacobian, the peer of
`cargo run --release -p bgdsl-peers --bin peers`.

Reads the export the Rust driver writes (target/peers/case1.json: A row-major, c, and the
state `x_probe` at which every contender evaluates), builds f(x) = A x + c in CasADi's SX with
A's structural nonzeros only (the exported zeros are exact), and its Jacobian df/dx (CasADi's
own sparsity); generates C for both (`CodeGenerator`), compiles it with
`gcc -O3 -march=native` together with peers/casadi/harness.c, runs the harness and checks its
outputs against numpy's A x + c and A's nonzeros (relative to the max-norm, 1e-12).

Prints one JSON object on stdout (read by the Rust driver): per function the minimum and the
median over the samples of the time per call, and the sizes. Run it through the project's
virtual environment:

    sh peers/casadi/setup.sh
    target/casadi-venv/bin/python peers/casadi/bench.py target/peers/case1.json
"""

import argparse
import json
import os
import subprocess
import sys

import casadi as ca
import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("export")
    ap.add_argument("--out-dir", default=None)
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--calls", type=int, default=2000)
    args = ap.parse_args()
    with open(args.export) as f:
        d = json.load(f)
    n = d["n"]
    a = np.array(d["a"], dtype=float).reshape(n, n)
    c = np.array(d["c"], dtype=float)
    xp = np.array(d["x_probe"], dtype=float)
    out_dir = args.out_dir or os.path.join(os.path.dirname(os.path.abspath(args.export)), "casadi")
    os.makedirs(out_dir, exist_ok=True)

    # A as a sparse DM: only the structural nonzeros enter the expression graph.
    rows, cols = np.nonzero(a)
    sp = ca.Sparsity.triplet(n, n, rows.tolist(), cols.tolist())
    # CasADi stores values in its own (column-compressed) order: take them in that order.
    a_dm = ca.DM(sp, [a[i, j] for i, j in zip(*sp.get_triplet())])
    x = ca.SX.sym("x", n)
    f = ca.mtimes(a_dm, x) + ca.DM(c)
    jac = ca.jacobian(f, x)
    rhs = ca.Function("rhs", [x], [f])
    jac_rhs = ca.Function("jac_rhs", [x], [jac])
    jac_nnz = jac.nnz()

    cwd = os.getcwd()
    os.chdir(out_dir)
    try:
        gen = ca.CodeGenerator("rhs.c", {"with_header": True})
        gen.add(rhs)
        gen.add(jac_rhs)
        gen.generate()
        with open("input.h", "w") as h:
            h.write("#define N %d\n#define JAC_NNZ %d\n" % (n, jac_nnz))
            h.write("static const double X[N] = {%s};\n" % ", ".join(repr(float(v)) for v in xp))
        harness = os.path.join(os.path.dirname(os.path.abspath(__file__)), "harness.c")
        flags = ["-O3", "-march=native"]
        subprocess.run(["gcc", *flags, "-c", "rhs.c", "-o", "rhs.o"], check=True)
        subprocess.run(["gcc", *flags, "-I.", harness, "rhs.o", "-o", "harness"], check=True)
        run = subprocess.run(["./harness", str(args.samples), str(args.calls)],
                             check=True, capture_output=True, text=True)
        gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    finally:
        os.chdir(cwd)
    res = json.loads(run.stdout)

    # The check: CasADi's outputs against A x + c and A's values in CasADi's column order.
    want_f = a @ xp + c
    got_f = np.array(res["derivative"]["out"])
    err_f = np.max(np.abs(got_f - want_f)) / np.max(np.abs(want_f))
    jsp = jac.sparsity()
    want_j = np.array([a[i, j] for i, j in zip(*jsp.get_triplet())])
    got_j = np.array(res["jacobian"]["out"])
    err_j = np.max(np.abs(got_j - want_j)) / np.max(np.abs(want_j))
    if not (err_f <= 1e-12 and err_j <= 1e-12):
        print("CasADi's outputs disagree with A x + c: %.1e, %.1e" % (err_f, err_j), file=sys.stderr)
        sys.exit(1)
    report = {
        "contender": "CasADi %s, gcc -O3 -march=native (%s)" % (ca.__version__, gcc),
        "n": n,
        "nnz_a": int(len(rows)),
        "jac_nnz": int(jac_nnz),
        "check": {"derivative": err_f, "jacobian": err_j},
    }
    for k in ("derivative", "jacobian"):
        r = res[k]
        report[k] = {kk: r[kk] for kk in ("min_s", "median_s", "samples", "calls")}
        print("CasADi %s: min %.1f ns, median %.1f ns per call (%d samples of %d calls)"
              % (k, r["min_s"] * 1e9, r["median_s"] * 1e9, r["samples"], r["calls"]), file=sys.stderr)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
