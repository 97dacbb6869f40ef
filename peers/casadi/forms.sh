#!/usr/bin/env sh
# Per-call derivative and Jacobian of case1, bgdsl's generated forms against CasADi's C, side
# by side in one run per build of the no_std probe: the baseline x86-64 target (what the
# workspace builds) and `-C target-cpu=native` (CasADi's C is always gcc -O3 -march=native).
# Needs CasADi's C for case1 (target/peers/casadi/rhs.c, input.h), which
# `cargo run --release -p bgdsl-peers --bin peers` writes (after sh peers/casadi/setup.sh).
#   sh peers/casadi/forms.sh [SAMPLES CALLS]
set -eu
cd "$(dirname "$0")/../.."
cas=target/peers/casadi
[ -f "$cas/rhs.c" ] || { echo "no $cas/rhs.c: run the peers binary first (see above)" >&2; exit 1; }
cargo build --release --manifest-path probe/Cargo.toml --target-dir target/probe
RUSTFLAGS="-C target-cpu=native" cargo build --release --manifest-path probe/Cargo.toml \
    --target-dir target/probe-native
for build in probe probe-native; do
    gcc -O3 -march=native -I"$cas" peers/casadi/forms_harness.c "$cas/rhs.c" \
        "target/$build/release/libbgdsl_probe.a" -Wl,--gc-sections -lm -o "target/$build/forms"
    echo "bgdsl built as target/$build (CasADi: gcc -O3 -march=native):"
    "target/$build/forms" "${1:-200}" "${2:-2000}"
done
