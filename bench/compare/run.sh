#!/usr/bin/env bash
# nmm against CasADi for car_2r: generate CasADi's C from the same model file, compile it
# with gcc -O3, link it into one Rust benchmark next to nmm's generated code, and time both
# on identical inputs. Needs python3 with casadi (installed here if missing) and a C compiler.
#
#   ./run.sh              the timing table
#   ./run.sh --callgrind  also instructions per call of each side (nmm, CasADi and the hand-written
#                         reference in src/hand.rs), from two callgrind runs
#                         (1,000 and 3,000 calls; the difference cancels the set-up). Needs valgrind.
#
# NMM_AVX=off runs nmm's baseline code only (no AVX copies of the laws or the trigonometry);
# CFLAGS=-mavx (read by the cc crate) builds CasADi's C for AVX too.
set -euo pipefail
cd "$(dirname "$0")"
python3 -c "import casadi" 2>/dev/null || python3 -m pip install --quiet "casadi==3.8.2"
python3 casadi_model.py ../../models/car_2r.json out >/dev/null
CASADI_OUT=out cargo run --release --quiet
if [[ "${1:-}" == "--callgrind" ]]; then
    bin=target/release/nmm-compare
    source ../callgrind.sh
    instructions() { # side name calls
        CASADI_OUT=out callgrind_total "$bin" --count "$1" "$2" "$3"
    }
    echo
    echo "| function | nmm instructions/call | CasADi instructions/call | hand-written instructions/call | nmm/CasADi | nmm/hand |"
    echo "|---|---|---|---|---|---|"
    for f in f jbar gp dgp_dphi a b h grad_h acceleration_terms law10_step law8_step; do
        per_call() {
            local many few
            many=$(instructions "$1" "$f" 3000) && few=$(instructions "$1" "$f" 1000) || exit 1
            echo $(((many - few) / 2000))
        }
        ours=$(per_call nmm) && theirs=$(per_call casadi) && hand=$(per_call hand) || exit 1
        if (( hand > 100 )); then
            echo "| $f | $ours | $theirs | $hand | $(python3 -c "print(f'{$ours / $theirs:.2f}')") | $(python3 -c "print(f'{$ours / $hand:.2f}')") |"
        else
            echo "| $f | $ours | $theirs | - | $(python3 -c "print(f'{$ours / $theirs:.2f}')") | - |"
        fi
    done
fi
