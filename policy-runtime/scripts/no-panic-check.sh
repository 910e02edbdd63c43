#!/usr/bin/env bash
# Link-time check that no panic is reachable from policy-runtime's flight API on the Cortex-M4F.
#
# Builds no-panic-check/ (a no_std thumbv7em-none-eabihf binary whose panic handler calls an
# undefined symbol) with LTO. It links only if the optimiser removed every panic path from the
# calls it makes: Policy::from_bytes, decide, decide_at, quantise, command_at, entry, Table::check,
# the time-sliced SlicedPolicy::from_bytes, decide_at, slice_at, entry_at, command_at,
# SlicedTable::check and entry, AnyPolicy::from_bytes, decide_at, quantise and its accessors, the Grid methods, sector_of,
# SlicedTable::timeline_entry, pack_entries, pack_bits, unpack_entry, unpack_bits, the signed envelope's parse, header and key_id, ... (Table::encode and SlicedTable::encode are host-side and left out:
# postcard's varint writer keeps an unreachable bounds check.)
#
# Usage: policy-runtime/scripts/no-panic-check.sh
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here/../no-panic-check"

rustup target list --installed | grep -qx thumbv7em-none-eabihf \
    || rustup target add thumbv7em-none-eabihf

if cargo build --quiet --release --target thumbv7em-none-eabihf 2>"${TMPDIR:-/tmp}/no-panic-check.log"; then
    echo "no-panic-check: OK, no panic path is reachable from the flight API"
else
    if grep -q PANIC_IS_REACHABLE "${TMPDIR:-/tmp}/no-panic-check.log"; then
        echo "no-panic-check: FAILED, a panic path is reachable (see below)" >&2
    fi
    cat "${TMPDIR:-/tmp}/no-panic-check.log" >&2
    exit 1
fi
