#!/usr/bin/env sh
# The FMI and state-space checks (docs/FMI.md, docs/CONTROL.md), run by .ci/run as its own
# step: exports three FMUs, writes reference runs with bgsim (simulate, linearize), then
# checks them with FMPy and python-control in the venv of peers/fmpy/setup.sh. Fails loudly (non-zero exit) when the
# venv cannot be made, an export fails or any check fails; nothing is skipped.
#   sh peers/fmpy/check.sh [--figure docs/figures/bode_r4uy.png]     (from the repository root)
set -eu
cd "$(dirname "$0")/../.."
sh peers/fmpy/setup.sh
cargo build --release -q -p bgsim
B=target/release/bgsim
O=target/fmu-check
mkdir -p "$O"
$B fmu models/fingertip.bg --scene case1 -o "$O/case1.fmu"
$B fmu models/fingertip_driven.bg --scene driven -o "$O/driven.fmu"
$B fmu models/mass_spring_damper.bg --scene driven -o "$O/msd_driven.fmu"
$B simulate models/fingertip.bg --scene case1 --method exact --t-end 10 --dt-out 0.1 --csv "$O/case1_exact.csv"
$B simulate models/fingertip.bg --scene case3_damped --method exact --t-end 10 --dt-out 0.1 --csv "$O/case3_damped_exact.csv"
# The driven pad under the held input table of peers/fmpy/driven_input.csv (docs/FMI.md): the
# reference for the FMU under FMPy with the same table. `exact` refuses a scene driven through
# --input, so rodas4 at a tight tolerance; it restarts at the table's rows (breakpoints).
cp peers/fmpy/driven_input.csv "$O/driven_input.csv"
$B simulate models/fingertip_driven.bg --scene driven --input "$O/driven_input.csv" --input-hold \
    --method rodas4 --rtol 1e-10 --t-end 10 --dt-out 0.1 --csv "$O/driven_input_rodas4.csv"
$B linearize models/fingertip_driven.bg --scene driven --json "$O/driven.json" --npz "$O/driven.npz"
target/fmpy-venv/bin/python peers/fmpy/check.py "$O" "$@"
