#!/usr/bin/env sh
# Creates the virtual environment of the FMI and state-space checks (never the system Python):
#   sh peers/fmpy/setup.sh        (from the repository root)
# Fails (non-zero exit) when the environment cannot be made: the check must not be skipped.
set -eu
cd "$(dirname "$0")/../.."
if [ ! -x target/fmpy-venv/bin/python ]; then
    python3 -m venv target/fmpy-venv
fi
target/fmpy-venv/bin/pip install --quiet --disable-pip-version-check -r peers/fmpy/requirements.txt
target/fmpy-venv/bin/python -c "import numpy, scipy, fmpy, control, matplotlib; print('numpy', numpy.__version__, 'scipy', scipy.__version__, 'fmpy', fmpy.__version__, 'control', control.__version__)"
