#!/usr/bin/env bash
# Reruns every command whose numbers the guide's performance, checks and Python chapters
# quote, in the order they appear there, and keeps what each printed in target/measure/<step>.txt
# (with the date, the commit and the machine at the top of each). Slow: most of it goes to the
# benchmarks, the rebuild timings and the release build of the Python package.
#
#   bench/measure.sh            every step
#   bench/measure.sh compare    only the steps whose names are given:
#                               compare pinocchio trig bench laws scenario scaling chains check rebuild python
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
out="$root/target/measure"
mkdir -p "$out"
steps=("$@")
[ ${#steps[@]} -gt 0 ] || steps=(compare pinocchio trig bench laws scenario scaling chains check rebuild python)

# Writes the header of a step's file and then everything the step prints, to screen and file.
begin() {
    file="$out/$1.txt"
    {
        echo "# $1: $(date -u +%Y-%m-%dT%H:%MZ), commit $(git rev-parse --short HEAD)$(git diff --quiet || echo ' (modified)')"
        echo "# $(nproc) cores, $(uname -m), $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1)"
    } >"$file"
    echo "== $1 -> $file"
}
log() { tee -a "$file"; }

cargo build --release --quiet --bin nmm
nmm="$root/target/release/nmm"
source "$root/bench/callgrind.sh"

# The executable of one of nmm's benches, as cargo reports it: target/release/deps may also hold
# older builds of it under other hashes, which a search by name could pick.
bench_executable() {
    cargo bench --no-run --quiet --bench "$1" --message-format=json | python3 -c '
import json, sys
paths = [m["executable"] for m in map(json.loads, sys.stdin)
         if m.get("reason") == "compiler-artifact" and m.get("executable") and m["target"]["name"] == sys.argv[1]]
print(paths[-1])' "$1"
}

for step in "${steps[@]}"; do
    case "$step" in
    compare)
        # "Against CasADi and a hand-written reference": both tables from one run.
        begin compare
        bench/compare/run.sh --callgrind 2>&1 | log
        ;;
    pinocchio)
        # "Against Pinocchio, on the Panda and the UR5".
        begin pinocchio
        bench/pinocchio/run.sh --callgrind 2>&1 | log
        # Where `f`'s instructions go, function by function.
        for robot in panda ur5; do
            echo "-- where.sh $robot" | log
            bench/pinocchio/where.sh "$robot" 2>&1 | log
        done
        ;;
    trig)
        # "The batched kernel against Trig::Std": every function of every model, f64 and f32.
        begin trig
        cargo run --release --quiet --manifest-path bench/trig/Cargo.toml 2>&1 | log
        # The f32 functions that run found slower, by callgrind's instructions per call of each
        # side: fewer with the kernel means a longer dependent chain, not more work.
        slower=$(sed -n 's/^f32: .*more than 5 %: [0-9]* of them: //p' "$file" |
            python3 -c 'import sys; print(" ".join(" ".join(r.split()[:2]) for r in sys.stdin.read().split(", ") if r.strip() != "none"))')
        [ -z "$slower" ] || bench/trig/instructions.sh f32 $slower 2>&1 | log
        ;;
    bench)
        # "cargo bench": each group on its own, twice; the tables give the lower median.
        begin bench
        for bench in kinematics control; do
            exe=$(bench_executable "$bench")
            for round in 1 2; do
                echo "-- $bench, round $round" | log
                "$exe" --bench 2>&1 | log
            done
        done
        ;;
    laws)
        # "Any model file at run time" and "The pseudoinverse": each law's step of car_2r, and
        # law (10)'s of panda_car, in instructions (callgrind:
        # the bench at 3,000 and at 1,000 iterations, the difference over 2,000).
        begin laws
        exe=$(bench_executable control)
        for b in law5_step law8_step law8_line_search_step law10_step law10_step_f32 law10_step_panda_car; do
            a=$(callgrind_total "$exe" --bench --exact "control::$b" --sample-count 1 --sample-size 3000)
            c=$(callgrind_total "$exe" --bench --exact "control::$b" --sample-count 1 --sample-size 1000)
            echo "$b: $(((a - c) / 2000)) instructions per step" | log
        done
        ;;
    scenario)
        # The paper's law (10) scenario as `nmm run` does it, log included.
        begin scenario
        for round in 1 2 3; do
            /usr/bin/time -f "nmm run scenarios/paper_law10.json: %e s, %M KB" \
                "$nmm" run scenarios/paper_law10.json --out "$out/scenario" 2>&1 | log
        done
        ;;
    scaling)
        # "Scaling": planar arms, spatial chains and every model of models/.
        begin scaling
        "$nmm" scaling 2>&1 | log
        ;;
    chains)
        # Generation of long spatial-pose URDF chains, time and memory, and the refusal.
        begin chains
        for n in 30 45 62; do
            model=$(python3 bench/urdf_chain.py "$n" "$out/chains")
            /usr/bin/time -f "$n joints: %e s, %M KB" "$nmm" ops "$model" 2>&1 >/dev/null | log
        done
        /usr/bin/time -f "200 joints (refused): %e s, %M KB" \
            "$nmm" ops tests/bad_models/too_many_arm_joints.json 2>&1 | log || true
        ;;
    check)
        # "What the checks prove": `nmm check` at the default 500 configurations.
        begin check
        for f in models/*.json tests/near_singular/ur10_cycab.json; do
            /usr/bin/time -f "$f: %e s" "$nmm" check "$f" 2>&1 >/dev/null | log || true
        done
        ;;
    rebuild)
        # Rebuilding nmm after a model file changes, three times each: one of nmm's own, then
        # one of nmm-catalog's and one of nmm-robots' (each rebuilds its crate and nmm's lib).
        begin rebuild
        for model in car_2r cycab_3r panda_car; do
            for round in 1 2 3; do
                touch models/$model.json
                /usr/bin/time -f "touch models/$model.json && cargo build --release: %e s" \
                    cargo build --release --quiet 2>&1 | log
            done
        done
        bench/build_cost.sh models/car_2r.json 2>&1 | log
        ;;
    python)
        # "From Python": the package built in release into a venv, then python/bench.py.
        begin python
        venv="$out/venv"
        [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
        "$venv/bin/pip" install --quiet "./python[test]" casadi==3.8.2 sympy matplotlib
        "$venv/bin/python" python/bench.py 2>&1 | log
        ;;
    *)
        echo "bench/measure.sh: unknown step \`$step\` (known: compare pinocchio trig bench laws scenario scaling chains check rebuild python)" >&2
        exit 2
        ;;
    esac
done
