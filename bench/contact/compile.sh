#!/bin/sh
# Compile cost of the generated contact scenes (docs/CONTACT.md, "The cost of contact"): for
# each mesh, a fresh one-file crate under target/contact-compile/ whose main expands
# `bgdsl::model!(file = "models/contact/hertz_MESH.bg")` and calls the press scene's derivative
# and Jacobian, built by `cargo build --release` (macro expansion + rustc) after a warm-up
# build of bgdsl into the same target folder, so the time is that of the model alone.
#   sh bench/contact/compile.sh [6x2 24x8 48x16 96x32]   (from the repository root)
# Prints one markdown row per mesh: states, Jacobian nonzeros, wall seconds, peak memory.
set -eu
root=$(pwd)
meshes=${*:-6x2 24x8 48x16}
work="$root/target/contact-compile"
export CARGO_TARGET_DIR="$work/target"
mkdir -p "$work"
project() { # $1: folder, $2: the model file or "" for the warm-up
    mkdir -p "$1/src"
    cat > "$1/Cargo.toml" <<EOT
[package]
name = "contact-compile-$(basename "$1" | tr 'x' '-')"
version = "0.0.0"
edition = "2024"
publish = false

[dependencies]
bgdsl = { path = "$root/bgdsl", default-features = false, features = ["macros"] }

[workspace]
EOT
    cp "$root/Cargo.lock" "$1/Cargo.lock"
    if [ -z "$2" ]; then
        echo 'fn main() { println!("{}", core::hint::black_box(1.0f64)); }' > "$1/src/main.rs"
    else
        cat > "$1/src/main.rs" <<EOT
bgdsl::model!(scenes = [press], file = "$2");
fn main() {
    use hertz::press as s;
    let x = [0.0; s::N];
    let mut dx = [0.0; s::N];
    let mut jac = [0.0; s::JAC_NNZ];
    s::derivative(0.0, core::hint::black_box(&x), &[-1e-3], &mut dx);
    s::jacobian(0.0, core::hint::black_box(&x), &[-1e-3], &mut jac);
    println!("{} {} {}", s::N, s::JAC_NNZ, core::hint::black_box(dx[0] + jac[0]));
}
EOT
    fi
}
project "$work/warmup" ""
(cd "$work/warmup" && cargo build --release --offline --quiet)
echo "| mesh | states | Jacobian nonzeros | cargo build --release s | peak memory MB |"
echo "| --- | ---: | ---: | ---: | ---: |"
for m in $meshes; do
    dir="$work/hertz_$m"
    sed "s/^model hertz_$m /model hertz /" "$root/models/contact/hertz_$m.bg" > "$work/hertz_$m.bg"
    project "$dir" "$work/hertz_$m.bg"
    rm -rf "$CARGO_TARGET_DIR/release/.fingerprint/contact-compile-hertz_$(echo "$m" | tr 'x' '-')"-*
    start=$(date +%s.%N)
    /usr/bin/time -f "%M" -o "$work/mem_$m" sh -c "cd '$dir' && cargo build --release --offline --quiet"
    end=$(date +%s.%N)
    out=$("$CARGO_TARGET_DIR/release/contact-compile-hertz_$(echo "$m" | tr 'x' '-')")
    set -- $out
    echo "| $m | $1 | $2 | $(printf "%.1f" "$(echo "$end - $start" | bc)") | $(( $(tail -1 "$work/mem_$m") / 1024 )) |"
done
