#!/usr/bin/env bash
# nmm against CasADi for car_2r: generate CasADi's C from the same model file, compile it
# with gcc -O3, link it into one Rust benchmark next to nmm's generated code, and time both
# on identical inputs. Needs python3 with casadi (installed here if missing) and a C compiler.
set -euo pipefail
cd "$(dirname "$0")"
python3 -c "import casadi" 2>/dev/null || python3 -m pip install --quiet "casadi==3.8.2"
python3 casadi_model.py ../../models/car_2r.json out >/dev/null
CASADI_OUT=out cargo run --release --quiet
