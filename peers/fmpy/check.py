"""External checks of `bgsim fmu` (FMPy) and `bgsim linearize` (python-control).

Run by peers/fmpy/check.sh, which exports the FMUs and writes the reference runs into DIR:
    target/fmpy-venv/bin/python peers/fmpy/check.py DIR [--figure PNG]

Every check prints one line, PASS or FAIL with its figure; the last line is
'N passed, N failed' and the exit status is 1 when any check failed.
"""

import csv
import ctypes
import math
import sys

import numpy as np
import scipy.linalg

import fmpy
import fmpy.validation
from fmpy import read_model_description, extract
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

RESULTS = []


def check(name, ok, detail):
    RESULTS.append(ok)
    print(f"{'PASS' if ok else 'FAIL'} {name}: {detail}", flush=True)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return {h: data[:, i] for i, h in enumerate(header)}


def rel_error(got, ref):
    """the CONVENTIONS §6 metric: max |error| over the samples / max |reference| of the column."""
    return float(np.max(np.abs(got - ref)) / np.max(np.abs(ref)))


def validate(out):
    for fmu in ["case1.fmu", "driven.fmu", "msd_driven.fmu"]:
        problems = fmpy.validation.validate_fmu(f"{out}/{fmu}")
        check(f"validate_fmu {fmu}", problems == [], "no problems" if not problems else problems)


def case1(out):
    ref = read_csv(f"{out}/case1_exact.csv")
    t = ref["t"]
    for kind, tol, extra in [
        ("CoSimulation", 1e-8, {}),
        ("ModelExchange", 1e-5, {"relative_tolerance": 1e-10}),
    ]:
        res = fmpy.simulate_fmu(
            f"{out}/case1.fmu",
            fmi_type=kind,
            start_time=0.0,
            stop_time=10.0,
            output_interval=0.1,
            output=["r4.ux", "r4.uy"],
            **extra,
        )
        same_grid = len(res) == len(t) and np.max(np.abs(res["time"] - t)) < 1e-9
        if not same_grid:
            check(f"case1 {kind} grid", False, f"{len(res)} rows vs {len(t)}")
            continue
        err = max(rel_error(res[c], ref[c]) for c in ["r4.ux", "r4.uy"])
        how = "exact steps" if kind == "CoSimulation" else "FMPy's CVODE, rtol 1e-10"
        check(
            f"case1 {kind} vs bgsim simulate --method exact",
            err <= tol,
            f"worst r4 column error {err:.3e} (tolerance {tol:g}, {how})",
        )


def zoh_reference(npz, table_t, table_u, t, outputs):
    """x_{k+1} = e^{A h} x_k + (int_0^h e^{A s} ds)(B u(t_k) + c), outputs C x + D u + e,
    from the exported affine model (exact for a linear scene), with u held over each step at
    the table's value at t_k (linear interpolation), as an FMI master sets it."""
    A, B, C, D = npz["A"], npz["B"], npz["C"], npz["D"]
    x0, u0, f0, y0 = npz["x0"], npz["u0"], npz["f0"], npz["y0"]
    c = f0 - A @ x0 - B @ u0
    e = y0 - C @ x0 - D @ u0
    n = A.shape[0]
    h = t[1] - t[0]
    # Van Loan: expm([[A, I], [0, 0]] h) = [[Phi, Gamma], [0, I]].
    big = np.zeros((2 * n, 2 * n))
    big[:n, :n] = A
    big[:n, n:] = np.eye(n)
    ex = scipy.linalg.expm(big * h)
    phi, gam = ex[:n, :n], ex[:n, n:]
    names = list(npz["outputs"])
    rows = [names.index(o) for o in outputs]
    x = np.zeros(n)
    ys = []
    for k, tk in enumerate(t):
        u = np.array([np.interp(tk, table_t, col) for col in table_u])
        ys.append((C @ x + D @ u + e)[rows])
        x = phi @ x + gam @ (B @ u + c)
    return np.array(ys)


def driven(out):
    npz = np.load(f"{out}/driven.npz")
    inputs = list(npz["inputs"])
    table_t = np.array([0.0, 2.0, 4.0, 6.0, 10.0])
    uy = np.array([0.0, -1e-3, -1e-3, 5e-4, 5e-4])
    ux = np.array([0.0, 0.0, 2e-4, 2e-4, 0.0])
    cols = {"load[r4.x]": ux, "load[r4.y]": uy}
    signals = np.zeros(
        len(table_t), dtype=[("time", np.float64)] + [(name, np.float64) for name in inputs]
    )
    signals["time"] = table_t
    for name in inputs:
        signals[name] = cols[name]
    res = fmpy.simulate_fmu(
        f"{out}/driven.fmu",
        fmi_type="CoSimulation",
        stop_time=10.0,
        output_interval=0.1,
        input=signals,
        output=["r4.ux", "r4.uy"],
    )
    ref = zoh_reference(npz, table_t, [cols[name] for name in inputs], res["time"], ["r4.ux", "r4.uy"])
    err = max(rel_error(res[c], ref[:, i]) for i, c in enumerate(["r4.ux", "r4.uy"]))
    check(
        "driven fingertip CS with an input table vs the exact ZOH discretization of the .npz",
        err <= 1e-8,
        f"worst column error {err:.3e} (tolerance 1e-8)",
    )


def nan_input(out):
    path = f"{out}/driven.fmu"
    md = read_model_description(path)
    unzipdir = extract(path)
    vr = next(v.valueReference for v in md.modelVariables if v.causality == "input")
    messages = []

    def logger(env, name, status, category, message):
        messages.append((status, message.decode("utf-8", "replace")))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="nan",
    )
    fmu.instantiate(callbacks=callbacks)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    status = None
    try:
        fmu.setReal([vr], [float("nan")])
        status = 0
    except FMICallException as e:
        status = e.status
    # The instance is still usable: a step with the last valid input succeeds.
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
    fmu.terminate()
    fmu.freeInstance()
    logged = [m for s, m in messages if s == 3 and "NaN" in m]
    check(
        "an input set to NaN",
        status == 3 and len(logged) == 1,
        f"fmi2SetReal returned {status} (fmi2Error = 3); logged: {logged[:1]}",
    )


def control_checks(out, figure):
    import control

    npz = np.load(f"{out}/driven.npz")
    A, B, C, D = npz["A"], npz["B"], npz["C"], npz["D"]
    sys_ = control.ss(A, B, C, D)
    poles = np.sort(np.real(control.poles(sys_)))
    imag = float(np.max(np.abs(np.imag(control.poles(sys_)))))
    fastest, slowest = poles[0], poles[-1]
    # docs/STABILITY.md and the README: real, from -999.957 to -0.0432629 1/s.
    e1 = abs(fastest - (-999.957)) / 999.957
    e2 = abs(slowest - (-0.0432629)) / 0.0432629
    check(
        "python-control poles of the damped pad",
        e1 <= 1e-6 and e2 <= 1e-6 and imag == 0.0,
        f"{fastest:.6f} ... {slowest:.8f} (relative errors {e1:.2e}, {e2:.2e}; largest |Im| {imag:g})",
    )
    outputs = list(npz["outputs"])
    inputs = list(npz["inputs"])
    j, k = outputs.index("r4.uy"), inputs.index("load[r4.y]")
    sub = control.ss(A, B[:, [k]], C[[j], :], D[[j], [k]])
    ref = read_csv(f"{out}/case3_damped_exact.csv")
    t = ref["t"]
    resp = control.step_response(sub, T=t)
    y = -1e-3 * np.squeeze(resp.outputs)
    err = rel_error(y, ref["r4.uy"])
    check(
        "python-control step response (-0.001 N at r4.y) vs bgsim simulate case3_damped",
        err <= 1e-8,
        f"r4.uy error {err:.3e} (tolerance 1e-8)",
    )
    dc = float(np.squeeze(control.dcgain(sub)))
    static = -2.19573e-3 / -0.01  # case1's static deflection of r4 per newton (README)
    check(
        "python-control DC gain r4.uy / load[r4.y] vs the static deflection",
        abs(dc - static) / static <= 1e-5,
        f"{dc:.6e} m/N vs {static:.6e} (5 digits in the README)",
    )
    if figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        w = np.logspace(-3, 4, 600)
        mag, phase, w = control.frequency_response(sub, w)
        mag, phase = np.squeeze(mag), np.squeeze(phase)
        fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
        ax1.loglog(w, mag)
        ax1.set_ylabel("|r4.uy / load[r4.y]|  (m/N)")
        ax1.set_title("Damped fingertip pad (R = 10 N s/m): Bode plot of r4.uy / load[r4.y]")
        ax1.grid(True, which="both", alpha=0.3)
        ax2.semilogx(w, np.degrees(np.unwrap(phase)))
        ax2.set_ylabel("phase (deg)")
        ax2.set_xlabel("angular frequency (rad/s)")
        ax2.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        tmp = figure + ".tmp.png"
        fig.savefig(tmp, dpi=110)
        import os

        os.replace(tmp, figure)
        print(f"wrote {figure}")


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    out = sys.argv[1]
    figure = sys.argv[3] if len(sys.argv) > 3 and sys.argv[2] == "--figure" else None
    for step in [validate, case1, driven, nan_input]:
        try:
            step(out)
        except Exception as e:  # a crash of a check is a failure, never a skip
            check(step.__name__, False, f"raised {type(e).__name__}: {e}")
    try:
        control_checks(out, figure)
    except Exception as e:
        check("control_checks", False, f"raised {type(e).__name__}: {e}")
    passed = sum(RESULTS)
    failed = len(RESULTS) - passed
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed or not RESULTS else 0)


if __name__ == "__main__":
    main()
