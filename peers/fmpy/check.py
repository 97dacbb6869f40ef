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


def held_signals(table, names):
    """FMPy's input signals for a held (zero-order-hold) table: FMPy interpolates linearly
    between rows and, at a time given twice, sets the value of the later row (`after_event`),
    so every row after the first is preceded by the previous row's values at its own time.
    Between rows the signal is then constant, and at a row's time it has that row's value
    (right-continuous), as `bgsim simulate --input-hold` reads the same table."""
    rows = [table[0]]
    for prev, row in zip(table, table[1:]):
        rows.append((row[0],) + tuple(prev[1:]))
        rows.append(tuple(row))
    signals = np.zeros(len(rows), dtype=[("time", np.float64)] + [(n, np.float64) for n in names])
    for k, row in enumerate(rows):
        signals[k] = row
    return signals


def driven(out):
    with open(f"{out}/driven_input.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, table = rows[0], [tuple(float(v) for v in r) for r in rows[1:]]
    assert header[0] == "t", header
    md = read_model_description(f"{out}/driven.fmu")
    inputs = sorted(v.name for v in md.modelVariables if v.causality == "input")
    assert sorted(header[1:]) == inputs, (header, inputs)
    res = fmpy.simulate_fmu(
        f"{out}/driven.fmu",
        fmi_type="CoSimulation",
        stop_time=10.0,
        output_interval=0.1,
        input=held_signals(table, header[1:]),
        output=["r4.ux", "r4.uy"],
    )
    ref = read_csv(f"{out}/driven_input_rodas4.csv")
    t = ref["t"]
    same_grid = len(res) == len(t) and np.max(np.abs(res["time"] - t)) < 1e-9
    if not same_grid:
        check("driven fingertip CS grid", False, f"{len(res)} rows vs {len(t)}")
        return
    errs = {c: rel_error(res[c], ref[c]) for c in ["r4.ux", "r4.uy"]}
    err = max(errs.values())
    check(
        "driven fingertip CS with a held input table vs bgsim simulate --input TABLE --input-hold",
        err <= DRIVEN_TOL,
        f"worst column error {err:.3e} (r4.ux {errs['r4.ux']:.2e}, r4.uy {errs['r4.uy']:.2e}; "
        f"tolerance {DRIVEN_TOL:g}: the FMU's exact steps vs rodas4 at rtol 1e-10)",
    )


# The FMU steps `exact` (the zero-order-hold map, exact up to rounding with the input held
# over each communication step); the reference is rodas4 at rtol 1e-10 with the default
# per-state absolute tolerances, so the difference is rodas4's global error over the 10 s
# run (9e-12 measured, 2026-12-20). 1e-9 allows that global error ten times rtol, and is
# eight orders below what a wrong input semantics gives (the table's jumps one
# communication step late: 9e-2; the table interpolated linearly by FMPy: 0.6).
DRIVEN_TOL = 1e-9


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
