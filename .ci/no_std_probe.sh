#!/usr/bin/env bash
# Builds bgdsl and the generated simulators as a #![no_std] staticlib and links the generated
# derivatives into a C program with --gc-sections. The probe's panic handler calls an
# undefined function, so the link fails if any derivative can panic.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --manifest-path probe/Cargo.toml --target-dir target/probe
cc -O2 probe/main.c target/probe/release/libbgdsl_probe.a -Wl,--gc-sections -o target/probe/probe
target/probe/probe
