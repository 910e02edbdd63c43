#!/usr/bin/env bash
# Instructions per Policy::decide() on this host, counted by callgrind.
#
# Runs the decide_driver example (release build) with N = 1000 and N = 2000 decisions and divides
# the difference of the total instruction counts by 1000, which cancels the set-up (building,
# encoding and validating the table). Measures both position paths (local metres and lat/lon).
# With a table image as argument (e.g. the 24-slice stand-in written by
# `SLICED_TABLE_OUT=/tmp/sliced.bin cargo test --release -p tests --test sliced default_stand_in`),
# measures `decide_at` on it instead, the time stepping through every slice.
#
# Usage: policy-runtime/scripts/callgrind-decide.sh [IMAGE]   (from anywhere inside the workspace)
set -euo pipefail
image="${1:+$(realpath "$1")}"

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
    valgrind --tool=callgrind --callgrind-out-file="$out/cg.$1.$2" "$bin" "$1" "$2" ${image:+"$image"} \
        >/dev/null 2>"$out/log.$1.$2"
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$out/log.$1.$2"
}

label="decide()"
[ -n "$image" ] && label="decide_at() on $image"
for mode in local latlon; do
    a="$(count 1000 "$mode")"
    b="$(count 2000 "$mode")"
    echo "${label} [$mode]: $(( (b - a) / 1000 )) instructions per call (Ir $a for N=1000, $b for N=2000)"
done
