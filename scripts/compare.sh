#!/usr/bin/env bash
# Compares the JSON and CSV outputs of two deltatol binaries, bit for bit
# (timing fields aside), at 1 and 2 worker threads: every embedded preset,
# variants of them (replicates, common random numbers off, normal and
# triangular draws, a fraction, an adaptive stop, a seed, a partial last
# chunk, many rounds), shard runs merged, and maps of a plain and of a
# calibrated study.
#
#   scripts/compare.sh OLD_BINARY NEW_BINARY
#
# Exit 0 when every output is identical, 1 when one differs (each is named).
# Also checks that each binary gives the same bits on 1 and 2 threads, and
# that the new binary merges the old one's shard states to the same report.
set -euo pipefail

if [[ $# -ne 2 ]]; then
    echo "usage: $0 OLD_BINARY NEW_BINARY" >&2
    exit 2
fi
old=$(realpath "$1")
new=$(realpath "$2")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
failed=0
cases=0

# Runs a deltatol command; exit 1 (a check failed) is an outcome, not an error.
dt() {
    "$@" || [[ $? -eq 1 ]]
}

# The JSON without the fields that depend on the clock or the thread count,
# keys sorted.
normal_json() {
    python3 - "$1" <<'PY'
import json, sys
TIMING = {"seconds", "samples_per_second", "trials_per_second", "threads", "elapsed"}
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in TIMING}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
with open(sys.argv[1]) as f:
    data = json.load(f)
print(json.dumps(strip(data), sort_keys=True, indent=0))
PY
}

# Compares the outputs in directories $1 and $2 (files of the same names).
same() {
    local a=$1 b=$2 what=$3 f
    for f in "$a"/*; do
        f=$(basename "$f")
        case $f in
        *.json)
            if ! cmp -s <(normal_json "$a/$f") <(normal_json "$b/$f"); then
                echo "DIFFERS: $what: $f"
                diff <(normal_json "$a/$f") <(normal_json "$b/$f") | head -8
                failed=1
            fi
            ;;
        *.csv)
            if ! cmp -s "$a/$f" "$b/$f"; then
                echo "DIFFERS: $what: $f"
                failed=1
            fi
            ;;
        esac
    done
}

# run NAME ARGS...: `deltatol ARGS --json --csv` with both binaries at 1 and
# 2 threads; every output must equal the old binary's at 1 thread.
run() {
    local name=$1
    shift
    cases=$((cases + 1))
    local bin t
    for bin in old new; do
        for t in 1 2; do
            mkdir -p "out/$name/$bin-$t"
            dt "${!bin}" "$@" -q --threads "$t" \
                --json "out/$name/$bin-$t/out.json" --csv "out/$name/$bin-$t/out.csv"
        done
    done
    same "out/$name/old-1" "out/$name/old-2" "$name (old binary, 1 vs 2 threads)"
    same "out/$name/old-1" "out/$name/new-1" "$name (1 thread)"
    same "out/$name/old-1" "out/$name/new-2" "$name (2 threads)"
}

# shards NAME PRESET N: the N shards run apart (1 and 2 threads), then merged.
shards() {
    local name=$1 preset=$2 n=$3
    cases=$((cases + 1))
    local bin t i
    for bin in old new; do
        for t in 1 2; do
            local dir="out/$name/$bin-$t"
            mkdir -p "$dir" "states/$name/$bin-$t"
            for ((i = 0; i < n; i++)); do
                dt "${!bin}" run "$preset" -q --threads "$t" --shard "$i/$n" \
                    --state "states/$name/$bin-$t/$i.state"
            done
            dt "${!bin}" merge -q "states/$name/$bin-$t"/*.state \
                --json "$dir/out.json" --csv "$dir/out.csv"
        done
    done
    # the new binary folds the old one's shards
    mkdir -p "out/$name/cross"
    dt "$new" merge -q "states/$name/old-2"/*.state \
        --json "out/$name/cross/out.json" --csv "out/$name/cross/out.csv"
    same "out/$name/old-1" "out/$name/old-2" "$name (old binary, 1 vs 2 threads)"
    same "out/$name/old-1" "out/$name/new-1" "$name (1 thread)"
    same "out/$name/old-1" "out/$name/new-2" "$name (2 threads)"
    same "out/$name/old-1" "out/$name/cross" "$name (old shards, new merge)"
}

# variant NAME PRESET < SCRIPT: the preset as TOML, edited by the Python
# statements SCRIPT on standard input (`sub(pattern, replacement)` on its
# lines; `text` is the whole file), written to NAME.toml.
variant() {
    "$old" presets "$2" >"$1.toml"
    python3 -c '
import re, sys
path = sys.argv[1]
text = open(path).read()
def sub(pattern, repl):
    global text
    new = re.sub(pattern, lambda m: m.expand(repl), text, flags=re.M)
    if new == text:
        sys.exit(f"{path}: no match for {pattern!r}")
    text = new
exec(sys.stdin.read())
open(path, "w").write(text)
' "$1.toml"
}

for preset in $("$old" presets | awk 'NR > 1 && NF { print $1 }'); do
    run "preset-$preset" run "$preset"
done

variant reps thesis <<'PY'
sub(r"^replicates = 1", "replicates = 3")
sub(r"^positions = 100", "positions = 40")
PY
run reps run reps.toml
variant nocrn thesis <<'PY'
sub(r"^common_random_numbers = true", "common_random_numbers = false")
PY
run nocrn run nocrn.toml
variant draws thesis <<'PY'
sub(r'^(parameter = "link_length\[1\]")', r'\1\ndistribution = "normal"')
sub(r'^(parameter = "link_length\[2\]")', r'\1\ndistribution = "triangular"')
sub(r'^(parameter = "platform_radius")', r'\1\ndistribution = "normal"')
sub(r'^(parameter = "rail_radius")', r'\1\ndistribution = "triangular"')
PY
run draws run draws.toml
variant fraction thesis <<'PY'
text += "\n[design]\nruns = 16\n"
PY
run fraction run fraction.toml
variant until thesis <<'PY'
sub(r"^positions = 100", "positions = 4000")
sub(r"^samples = 1000", "samples = 300")
sub(r"^(common_random_numbers = true)",
    r'\1\nuntil = { response = "et", statistic = "p95", tolerance_um = 1.5 }')
PY
run until run until.toml
variant rounds encoders <<'PY'
sub(r"^positions = 100", "positions = 3000")
sub(r"^samples = 1000", "samples = 130")
PY
run rounds run rounds.toml
variant cal-nocrn calibrated <<'PY'
sub(r"^common_random_numbers = true", "common_random_numbers = false")
sub(r"^replicates = 1", "replicates = 2")
sub(r"^samples = 1000", "samples = 300")
sub(r"^positions = 100", "positions = 300")
PY
run cal-nocrn run cal-nocrn.toml
run seed run wrist --seed 7

shards shard-thesis thesis 3
shards shard-calibrated calibrated 2
shards shard-chains chains 5

run map-thesis map thesis --config a
run map-worst map full
run map-calibrated map calibrated --config '(1)'
run map-uncalibrated map calibrated --config abc --uncalibrated
run map-cal-nocrn map cal-nocrn.toml --config a --rings 2 --sectors 6 --layers 3

if [[ $failed -ne 0 ]]; then
    echo "compare: outputs differ (above)"
    exit 1
fi
echo "compare: all $cases cases identical (JSON without timing fields, CSV), 1 and 2 threads"
