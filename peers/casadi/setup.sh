#!/usr/bin/env sh
# Creates the virtual environment the CasADi peer runs in (never the system Python), and checks
# that gcc is there to compile the C that CasADi generates:
#   sh peers/casadi/setup.sh        (from the repository root)
# It fails loudly (non-zero exit, a message) when the venv, the install or gcc is missing.
set -eu
cd "$(dirname "$0")/../.."
if [ ! -x target/casadi-venv/bin/python ]; then
    python3 -m venv target/casadi-venv || { echo "cannot create target/casadi-venv" >&2; exit 1; }
fi
target/casadi-venv/bin/pip install --quiet -r peers/casadi/requirements.txt \
    || { echo "cannot install casadi into target/casadi-venv" >&2; exit 1; }
target/casadi-venv/bin/python -c "import casadi; print('casadi', casadi.__version__)"
command -v gcc >/dev/null 2>&1 || { echo "gcc not found: the CasADi peer compiles generated C with it" >&2; exit 1; }
gcc --version | head -n 1
