#!/bin/sh
# Which methods run the contact scenes (docs/CONTACT.md, "Which methods run contact"): every
# method of `bgsim methods` on every contact scene of models/, at its defaults (rtol 1e-6, the
# fixed-step methods at the output interval and at 1 ms), each scored against a tight
# reference (rodas5 at rtol 1e-11) with the error of docs/CONVENTIONS.md §6 (the worst
# column of max |error| / max |reference|); a run that fails prints its error's first line.
#   sh bench/contact/methods.sh [BGSIM]   (from the repository root; BGSIM defaults to
#   target/release/bgsim, built by `cargo build --release -p bgsim`)
set -u
bgsim=${1:-target/release/bgsim}
out=target/contact-methods
mkdir -p "$out"
py=python3
scenes="contact_cylinder:paper contact_cylinder_neo:paper contact_punch:press contact_punch:undamped \
contact_roller:press contact_slide:slide contact_rolling:roll"
echo "| scene | method | outcome |"
echo "| --- | --- | --- |"
for entry in $scenes; do
    model=${entry%%:*}
    scene=${entry#*:}
    ref="$out/${model}_${scene}_ref.csv"
    "$bgsim" simulate "models/$model.bg" --scene "$scene" --method rodas5 --rtol 1e-11 \
        --max-steps 10000000 --csv "$ref" 2>/dev/null || { echo "| $model $scene | reference | failed |"; continue; }
    for method in $("$bgsim" methods); do
        for dt in default 0.001; do
            case $method in
                rk4|trapezoid|midpoint|verlet) ;;
                *) [ "$dt" = default ] || continue ;;
            esac
            opt=""
            [ "$dt" = default ] || opt="--dt $dt"
            csv="$out/${model}_${scene}_${method}_$dt.csv"
            rm -f "$csv"
            if err=$("$bgsim" simulate "models/$model.bg" --scene "$scene" --method "$method" \
                $opt --csv "$csv" 2>&1); then
                score=$("$py" - "$ref" "$csv" <<'EOT'
import csv, sys
def load(p):
    with open(p) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]
h, ref = load(sys.argv[1])
h2, run = load(sys.argv[2])
worst, name = 0.0, ""
for j in range(1, len(h)):
    scale = max(abs(r[j]) for r in ref)
    if scale == 0.0:
        continue
    e = max(abs(a[j] - b[j]) for a, b in zip(ref, run)) / scale
    if e > worst:
        worst, name = e, h[j]
gap = [k for k, c in enumerate(h) if c.endswith("min_gap")]
g = min(r[gap[0]] for r in run) if gap else float("nan")
print(f"runs: error {worst:.1e} ({name}), smallest sampled gap {g:.2e} m")
EOT
)
                echo "| $model $scene | $method${opt:+ $opt} | $score |"
            else
                line=$(printf '%s\n' "$err" | grep -m1 ': error:' | sed 's/^.*: error: integration with `[a-z0-9]*` failed: //; s/; [^;]* was left untouched//; s/|/\\|/g')
                echo "| $model $scene | $method${opt:+ $opt} | fails: $line |"
            fi
        done
    done
done
