#!/bin/sh
# What one model costs a user's build: a scratch crate (target/build-cost) whose build.rs
# generates MODEL alone with nmm_codegen::Builder and whose library calls the four fused
# functions the laws use, in f64 (generic code compiles where it is instantiated). Built once
# (dependencies), then rebuilt after the model file is touched, three times: the codegen in
# the build script and the module's compilation.
#
#   bench/build_cost.sh models/panda_car.json [release|dev]
set -eu
model=${1:?usage: bench/build_cost.sh MODEL.json [release|dev]}
profile=${2:-release}
root=$(cd "$(dirname "$0")/.." && pwd)
dir=$root/target/build-cost
rm -rf "$dir/models" && mkdir -p "$dir/models" "$dir/src"
cp "$model" "$dir/models/"
# A URDF arm's file, where the model names one.
urdf=$(sed -n 's/.*"urdf": *"\([^"]*\)".*/\1/p' "$model")
if [ -n "$urdf" ]; then
    mkdir -p "$dir/models/$(dirname "$urdf")"
    cp "$(dirname "$model")/$urdf" "$dir/models/$urdf"
fi
cat > "$dir/Cargo.toml" <<TOML
[package]
name = "build-cost"
version = "0.0.0"
edition = "2021"
publish = false

[dependencies]
nmm-runtime = { path = "$root/runtime" }

[build-dependencies]
nmm-codegen = { path = "$root/codegen" }

[workspace]
TOML
cat > "$dir/build.rs" <<'RS'
fn main() {
    nmm_codegen::Builder::new().model("models").build();
}
RS
name=$(sed -n 's/^ *"name": *"\([^"]*\)".*/\1/p' "$model" | head -1)
cat > "$dir/src/lib.rs" <<RS
//! One generated model, and a use of what a controller calls.
#![no_std]
#![allow(missing_docs)]
pub mod models {
    include!(concat!(env!("OUT_DIR"), "/nmm_models.rs"));
}
use models::$name as m;
use nmm_runtime::nalgebra::SVector;
use nmm_runtime::Kinematics;

/// The fused functions of laws (5), (8) and (10) in f64.
pub fn terms(q: &SVector<f64, { m::NQ }>, u_m: &SVector<f64, { m::NM }>, u_p: &SVector<f64, { m::MP }>) {
    let robot = m::Model::<f64>::default();
    core::hint::black_box(robot.velocity_terms(q));
    core::hint::black_box(robot.gradient_terms(q));
    core::hint::black_box(robot.bounded_gradient_terms(q));
    core::hint::black_box(robot.acceleration_terms(q, u_m, u_p));
}
RS
cp "$root/Cargo.lock" "$dir/Cargo.lock"
flag=""
[ "$profile" = release ] && flag=--release
cd "$dir"
cargo build -q $flag
for run in 1 2 3; do
    touch "models/$(basename "$model")"
    start=$(date +%s.%N)
    cargo build -q $flag
    end=$(date +%s.%N)
    echo "$(basename "$model") ($profile) rebuild $run: $(echo "$end - $start" | bc) s"
done
