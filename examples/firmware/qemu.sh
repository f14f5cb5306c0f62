#!/usr/bin/env bash
# The firmware on emulated chips, checked against the PC. Exits non-zero on any failure.
#
# 1. Cortex-M4F (QEMU mps2-an386, single-precision FPU): car_2r in f32 under laws (5), (8)
#    and (10)+(11), each unlimited and within the model file's limits, and ackermann_2r under
#    law (10) within its wheels' limits with every motor's command, 30,001 steps each.
# 2. Cortex-M7 (QEMU mps2-an500, double-precision FPU): justin_7dof in f64, law (10) within
#    its limits.
# 3. A mutated M4F build whose FPU square root is one ulp high: the comparison must fail.
#
# For each chip: the image is built, its code size and static stack per control step read
# by size.py, the image run in QEMU with -icount shift=0 (one instruction per virtual ns;
# the firmware measures instructions, stack and budgets itself), and every step it wrote
# compared bit for bit with the same loop run on this machine (host/).
# Needs qemu-system-arm, rustup's thumbv7em-none-eabihf target and llvm-tools.
set -euo pipefail
cd "$(dirname "$0")"
here=$PWD
host_triple=$(rustc -vV | sed -n 's/^host: //p')
out=target/qemu
mkdir -p "$out"

cargo build --quiet --release --manifest-path host/Cargo.toml --target "$host_triple"
compare="$here/host/target/$host_triple/release/firmware-host"

# run CHIP MACHINE CPU ELF: the image in QEMU, its output in $out/CHIP/chip.out.
run() {
    local chip=$1 machine=$2 cpu=$3 elf=$4
    rm -rf "${out:?}/$chip" && mkdir -p "$out/$chip"
    local status=0
    (cd "$out/$chip" && timeout 600 qemu-system-arm -machine "$machine" -cpu "$cpu" -nographic \
        -monitor none -serial none -semihosting-config enable=on,target=native -icount shift=0 \
        -kernel "$here/$elf" >chip.out 2>&1) || status=$?
    cat "$out/$chip/chip.out"
    if [ "$status" -eq 124 ]; then
        echo "FAILED $chip: no exit within 600 s (a hang)"
    fi
    return "$status"
}

# bound CHIP: every measured stack within size.py's static estimate.
bound() {
    local chip=$1
    python3 - "$out/$chip/chip.out" "$out/$chip/size.txt" <<'PY'
import sys
measured = {w[1]: int(w[w.index("stack_max") + 1]) for w in (l.split() for l in open(sys.argv[1])) if w[:1] == ["case"]}
static = {w[1]: int(w[5]) for w in (l.split() for l in open(sys.argv[2])) if w[:1] == ["step"]}
bad = [f"{c}: measured {m} B, static estimate {static.get(c)} B" for c, m in measured.items() if static.get(c, -1) < m]
for c, m in measured.items():
    print(f"{c:<28} stack measured {m} B, static estimate {static.get(c)} B")
if bad or not measured:
    sys.exit("FAILED: a static stack estimate is below the measured stack (or nothing measured): " + "; ".join(bad))
PY
}

m4f_steps=(car_2r_law5 car_2r_law5_limited car_2r_law8 car_2r_law8_limited car_2r_law10 car_2r_law10_limited
    ackermann_2r_law10_limited)

echo "== Cortex-M4F (mps2-an386): car_2r, f32, laws (5), (8), (10), unlimited and limited; ackermann_2r, law (10), wheel limits"
cargo build --quiet --release --features qemu --bin emulated
m4f=target/thumbv7em-none-eabihf/release/emulated
run m4f mps2-an386 cortex-m4 "$m4f"
python3 size.py "$m4f" $(printf -- '--step %s ' "${m4f_steps[@]}") >"$out/m4f/size.txt"
grep '^step' "$out/m4f/size.txt"
bound m4f
"$compare" m4f "$out/m4f"

echo "== Cortex-M7 (mps2-an500): justin_7dof, f64, law (10) limited"
m7_flags="-C link-arg=-Tlink.x -C target-cpu=cortex-m7"
CARGO_TARGET_DIR=target/m7 RUSTFLAGS="$m7_flags" cargo build --quiet --release --features qemu,m7 --bin emulated
m7=target/m7/thumbv7em-none-eabihf/release/emulated
run m7 mps2-an500 cortex-m7 "$m7"
python3 size.py "$m7" --step justin_7dof_law10_limited --mcpu cortex-m7 --f64 >"$out/m7/size.txt"
grep '^step' "$out/m7/size.txt"
bound m7
"$compare" m7 "$out/m7"

echo "== Mutated Cortex-M4F build: square root one ulp high; the comparison must fail"
CARGO_TARGET_DIR=target/mutated RUSTFLAGS="-C link-arg=-Tlink.x --cfg nmm_mutate_sqrt" \
    cargo build --quiet --release --features qemu --bin emulated
run mutated mps2-an386 cortex-m4 target/mutated/thumbv7em-none-eabihf/release/emulated >/dev/null
if "$compare" m4f "$out/mutated" >"$out/mutated/compare.txt"; then
    echo "FAILED: the mutated square root went unnoticed"
    exit 1
fi
grep -c '^FAILED' "$out/mutated/compare.txt" | sed 's/^/mutated build: cases that differ from the host: /'
echo "qemu.sh: all emulated checks passed"
