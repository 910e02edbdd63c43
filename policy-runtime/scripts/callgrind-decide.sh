#!/usr/bin/env bash
# Instructions per Policy::decide() on this host, counted by callgrind.
#
# Runs the decide_driver example (release build) with N = 1000 and N = 2000 decisions and divides
# the difference of the total instruction counts by 1000, which cancels the set-up (building,
# encoding and validating the table). Measures both position paths (local metres and lat/lon).
#
# Usage: policy-runtime/scripts/callgrind-decide.sh   (from anywhere inside the workspace)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here/.."

command -v valgrind >/dev/null || { echo "callgrind-decide: valgrind is not installed" >&2; exit 1; }

cargo build --quiet --release -p policy-runtime --example decide_driver
target_dir="$(cargo metadata --format-version 1 --no-deps | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')"
bin="$target_dir/release/examples/decide_driver"

out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

# Total instructions (Ir) of one run.
count() {
    valgrind --tool=callgrind --callgrind-out-file="$out/cg.$1.$2" "$bin" "$1" "$2" \
        >/dev/null 2>"$out/log.$1.$2"
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$out/log.$1.$2"
}

for mode in local latlon; do
    a="$(count 1000 "$mode")"
    b="$(count 2000 "$mode")"
    echo "decide() [$mode]: $(( (b - a) / 1000 )) instructions per call (Ir $a for N=1000, $b for N=2000)"
done
