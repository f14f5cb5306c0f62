#!/usr/bin/env bash
# Instructions per call of generated functions with nmm's kernel and with Trig::Std, by
# callgrind (the difference of a 4,000-call and a 2,000-call run over 2,000): what the timings
# of bench/trig cannot tell apart, more work or a longer chain of dependent instructions.
#
#   bench/trig/instructions.sh f32 car_2r grad_h_bounded [MODEL FUNCTION ...]
set -euo pipefail
cd "$(dirname "$0")"
scalar=${1:?usage: bench/trig/instructions.sh f64|f32 MODEL FUNCTION [MODEL FUNCTION ...]}
shift
[ $# -ge 2 ] && [ $(($# % 2)) -eq 0 ] || { echo "usage: bench/trig/instructions.sh f64|f32 MODEL FUNCTION [MODEL FUNCTION ...]" >&2; exit 2; }
source ../callgrind.sh
cargo build --release --quiet
bench=target/release/nmm-bench-trig
while [ $# -gt 0 ]; do
    model=$1 function=$2
    shift 2
    line="$model $function ($scalar), instructions per call:"
    for side in batched std; do
        many=$(callgrind_total "$bench" calls "$model" "$function" "$side" "$scalar" 4000)
        few=$(callgrind_total "$bench" calls "$model" "$function" "$side" "$scalar" 2000)
        line="$line $side $(((many - few) / 2000))"
    done
    echo "$line"
done
