#!/usr/bin/env bash
# Where the instructions of nmm's `f` go, for the Panda or the UR5 (bench/pinocchio's nmm side):
# callgrind's instructions of each function, without what it calls, summed over the source
# files its code was inlined from, per call (a 3,000-call run against a 1,000-call one, over
# 2,000). The parts: the sine–cosine kernel, the rotation vector of the logarithm, `f`'s own
# code (its straight-line operations, Shepperd's quaternion inlined into it, the kernel calls'
# arguments and results) and the benchmark's loop.
#
#   bench/pinocchio/where.sh [panda|ur5]
#
# RUSTFLAGS and CARGO_TARGET_DIR apply as to cargo: with RUSTFLAGS="-C target-feature=+avx" and
# a target directory of its own (an absolute path), the same split for code built with AVX everywhere.
set -euo pipefail
cd "$(dirname "$0")"
robot=${1:-panda}
case "$robot" in
panda) model=panda_car ;;
ur5) model=ur5_car ;;
*) echo "usage: bench/pinocchio/where.sh [panda|ur5]" >&2 && exit 2 ;;
esac
cargo build --release --quiet
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
for n in 3000 1000; do
    valgrind --tool=callgrind --callgrind-out-file="$dir/$n" "${CARGO_TARGET_DIR:-target}/release/nmm-bench-pinocchio" "$robot" calls "$n" f \
        >/dev/null 2>"$dir/$n.log" || { echo "callgrind failed: $(tail -n 1 "$dir/$n.log")" >&2 && exit 1; }
    callgrind_annotate --auto=no --threshold=100 "$dir/$n" >"$dir/$n.txt"
done
python3 - "$dir" "$model" <<'PY'
import re, sys
folder, model = sys.argv[1:]
def parts(n):
    """Instructions per function name, summed over the files its code came from."""
    total = {}
    for line in open(f"{folder}/{n}.txt"):
        m = re.match(r"\s*([\d,]+) \([\d. %]+\)\s+\S*?:(\S+)", line)
        if m:
            name = m.group(2)
            total[name] = total.get(name, 0) + int(m.group(1).replace(",", ""))
    return total
many, few = parts(3000), parts(1000)
per_call = {k: (many.get(k, 0) - few.get(k, 0)) / 2000 for k in set(many) | set(few)}
groups = [
    ("sine-cosine kernel", lambda k: "trig::" in k and k != f"models::{model}::f"),
    ("rotation vector", lambda k: "so3::" in k),
    ("f's own code", lambda k: k.endswith(f"models::{model}::f")),
    ("benchmark loop", lambda k: k.endswith("nmm_bench_pinocchio::main")),
]
part = {label: sum(x for k, x in per_call.items() if chosen(k)) for label, chosen in groups}
for label, v in part.items():
    print(f"{label}: {v:.0f}")
total = sum(per_call.values())
print(f"elsewhere: {total - sum(part.values()):.0f}")
print(f"per call in all: {total:.0f}, f without the loop: {total - part['benchmark loop']:.0f}")
PY
