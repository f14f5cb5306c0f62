#!/usr/bin/env bash
# Compiles bench.cpp against the Pinocchio of PyPI's `pin` wheel (header-only use of the
# algorithms, -O3, with the compile definitions of Pinocchio's CMake target).
set -euo pipefail
cd "$(dirname "$0")"
prefix="$1"
mkdir -p target
g++ -O3 -std=c++17 -DNDEBUG \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
    -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 \
    -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 \
    -I"$prefix/include" -I"$prefix/include/eigen3" -I"$prefix/include/urdfdom_headers" -I"$prefix/include/urdfdom" \
    bench.cpp -o target/bench -L"$prefix/lib" -lpinocchio_default -lpinocchio_parsers -Wl,-rpath,"$prefix/lib"
