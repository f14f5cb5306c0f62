#!/usr/bin/env bash
# nmm's `velocity_terms` against Pinocchio 4.1.0 on the same robots: the Panda of
# models/panda_car.json (panda_link0 to panda_hand_tcp, fingers locked by buildReducedModel)
# and the UR5 of models/ur5_car.json (base_link to ee_link, on the same car and mount), each
# on a planar root joint at the model file's mount. Pinocchio computes the tool's pose and its
# world-aligned Jacobian (computeJointJacobians + getFrameJacobian: "bare"), and with the
# conversion to nmm's outputs (log3 of the rotation, the car's J_p G_p column: "converted").
#
# 1. PyPI's `pin==4.1.0` (the C++ library), `cmeel-eigen` and `cmeel-urdfdom-headers` (their
#    headers) into a virtual environment (target/venv, or $PIN_VENV);
# 2. bench.cpp compiled -O3 against it (build.sh), nmm's side built in release;
# 3. both sides' outputs at 200 random configurations compared (they must agree to 1e-12, the
#    rotation vector, whose logarithm loses digits near the angle π, to 1e-10);
# 4. ns per call, each side run twice, alternating; with --callgrind (needs valgrind) the
#    instructions per call: the difference of a 3,000-call and a 1,000-call run over 2,000.
set -euo pipefail
cd "$(dirname "$0")"
venv="${PIN_VENV:-$PWD/target/venv}"
if ! "$venv/bin/python" -c "import pinocchio" 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet pin==4.1.0 cmeel-eigen cmeel-urdfdom-headers
fi
prefix=$("$venv/bin/python" -c "import cmeel, os; print(os.path.join(os.path.dirname(cmeel.__file__), '..', 'cmeel.prefix'))")
[ -x target/bench ] && [ target/bench -nt bench.cpp ] || ./build.sh "$prefix"
cargo build --release --quiet
nmm=target/release/nmm-bench-pinocchio
pin=target/bench

# ROBOT URDF ARM: the comparison for one robot (ARM joints, so ARM + 4 configuration variables).
compare() {
    local robot=$1 urdf=$2 arm=$3
    echo "== $robot"
    python3 - "$arm" <<'PY'
import random, sys
r = random.Random(20261217)
with open("target/configurations.txt", "w") as f:
    for _ in range(200):
        f.write(" ".join(repr(r.uniform(-3, 3)) for _ in range(int(sys.argv[1]) + 4)) + "\n")
PY
    "$nmm" "$robot" values target/configurations.txt >target/nmm_values.txt
    "$pin" "$robot" "$urdf" values target/configurations.txt >target/pinocchio_values.txt
    python3 - "$arm" <<'PY'
import sys
arm = int(sys.argv[1])
rows = lambda f: [list(map(float, l.split())) for l in open(f)]
a, b = rows("target/nmm_values.txt"), rows("target/pinocchio_values.txt")
assert len(a) == len(b) == 200, (len(a), len(b))
jm = 6 + 6 * arm
parts = {"position": range(0, 3), "rotation vector": range(3, 6), "J_m": range(6, jm), "J_p G_p": range(jm, jm + 6)}
worst = {k: max(abs(x[i] - y[i]) for x, y in zip(a, b) for i in r) for k, r in parts.items()}
print("200 configurations; largest differences: " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))
# The logarithm of a rotation loses digits near the angle pi (both sides' formulas do).
assert max(v for k, v in worst.items() if k != "rotation vector") < 1e-12, "the two sides disagree"
assert worst["rotation vector"] < 1e-10, "the two sides' rotation vectors disagree"
PY

    for round in 1 2; do
        "$nmm" "$robot" time 2000
        "$pin" "$robot" "$urdf" time 2000
    done

    if [ "$callgrind" = 1 ]; then
        per_call() {
            local many few
            many=$(callgrind_total "$@" 3000 "${extra[@]}") && few=$(callgrind_total "$@" 1000 "${extra[@]}") || exit 1
            echo $(((many - few) / 2000))
        }
        extra=() && v=$(per_call "$nmm" "$robot" calls)
        extra=(f) && f=$(per_call "$nmm" "$robot" calls)
        extra=(bare) && bare=$(per_call "$pin" "$robot" "$urdf" calls)
        extra=(converted) && converted=$(per_call "$pin" "$robot" "$urdf" calls)
        echo "instructions per call: nmm velocity_terms $v, nmm f $f; Pinocchio bare $bare, converted $converted"
        python3 -c "print(f'nmm/Pinocchio: {$v / $bare:.2f} (bare), {$v / $converted:.2f} (converted)')"
    fi
}

callgrind=0
[ "${1:-}" = "--callgrind" ] && callgrind=1
source ../callgrind.sh
compare panda ../../models/urdf/panda/panda.urdf 7
compare ur5 ../../models/urdf/ur5/ur5_robot.urdf 6
