#!/usr/bin/env bash
# Before and after a change, alternated (numbers for BENCHMARKS.md): the release main job
# (`coordinator run scenarios/harmonic-steer.toml`, one process per unit) and the
# in-process run (`--in-process`) of two builds, ROUNDS times each, in the order
# before, after, before, after, … so that a drift of the machine hits both alike.
# Prints one line per run and the median wall time of each.
#
#   bench/before-after.sh BEFORE_BIN_DIR AFTER_BIN_DIR [ROUNDS] [SCENARIO]
#   e.g. bench/before-after.sh /tmp/before/release target/release 5
set -euo pipefail
before=$1 after=$2 rounds=${3:-5} scenario=${4:-scenarios/harmonic-steer.toml}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
declare -A times
run() { # build mode round
    local bin=$1 mode=$2 k=$3 out="$work/$1-$2-$3" flags=(--rerun off)
    [[ $mode == in-process ]] && flags+=(--in-process)
    local dir=$before
    [[ $bin == after ]] && dir=$after
    local t0 t1
    t0=$(date +%s.%N)
    AGRITRAIN_BIN_DIR=$dir "$dir/coordinator" run "$scenario" --out "$out" "${flags[@]}" >/dev/null
    t1=$(date +%s.%N)
    local wall
    wall=$(echo "$t1 - $t0" | bc)
    times[$bin-$mode]+="$wall "
    printf '%-6s %-12s round %d: %.3f s\n' "$bin" "$mode" "$k" "$wall"
}
for k in $(seq 1 "$rounds"); do
    for mode in distributed in-process; do
        run before "$mode" "$k"
        run after "$mode" "$k"
    done
done
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
for key in before-distributed after-distributed before-in-process after-in-process; do
    printf '%-20s median %.3f s over %d runs\n' "$key" "$(echo "${times[$key]}" | median)" "$rounds"
done
