#!/usr/bin/env sh
# Creates the virtual environment the SciPy peers run in (never the system Python):
#   sh peers/scipy/setup.sh        (from the repository root)
set -eu
cd "$(dirname "$0")/../.."
if [ ! -x target/peers-venv/bin/python ]; then
    python3 -m venv target/peers-venv
fi
target/peers-venv/bin/pip install --quiet -r peers/scipy/requirements.txt
target/peers-venv/bin/python -c "import numpy, scipy; print('numpy', numpy.__version__, 'scipy', scipy.__version__)"
