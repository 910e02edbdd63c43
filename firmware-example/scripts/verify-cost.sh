#!/usr/bin/env bash
# Cost of Ed25519 table verification on the Cortex-M4F (README, "Signed tables"):
# - flash: `llvm-size -A` of the bench (src/bin/verify_bench.rs) with the verifier and of its baseline
#   (feature verify-bench-baseline: the same binary, only the envelope parse); the difference of .text
#   and .rodata is what the verifier adds;
# - instructions: the bench under QEMU with `-icount shift=0` (one instruction per ns of virtual time),
#   where SysTick on the 25 MHz core clock ticks every 40 instructions (the bench calibrates it on
#   4000 nops), and the stack peak before and after the verification.
# Needs qemu-system-arm and llvm-size (Debian's llvm package, or `rustup component add llvm-tools`).
#
# Usage: firmware-example/scripts/verify-cost.sh
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/../.."
size_tool="$(command -v llvm-size || command -v rust-size || true)"
[ -n "$size_tool" ] || { echo "verify-cost: needs llvm-size" >&2; exit 1; }
elf=target/thumbv7em-none-eabihf/firmware/verify-bench
declare -A text rodata
for variant in verify baseline; do
    features=verify-bench
    [ "$variant" = baseline ] && features=verify-bench,verify-bench-baseline
    cargo build --quiet -p firmware-example --profile firmware --target thumbv7em-none-eabihf \
        --features "$features" --bin verify-bench
    text[$variant]=$("$size_tool" -A "$elf" | awk '$1 == ".text" { print $2 }')
    rodata[$variant]=$("$size_tool" -A "$elf" | awk '$1 == ".rodata" { print $2 }')
    echo "== $variant: .text ${text[$variant]} bytes, .rodata ${rodata[$variant]} bytes"
    timeout 300 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic -icount shift=0 \
        -semihosting-config enable=on,target=native -kernel "$elf"
done
echo "verifier adds: .text $(( text[verify] - text[baseline] )) bytes, .rodata $(( rodata[verify] - rodata[baseline] )) bytes"
