#!/usr/bin/env bash
# Installs the dependencies, builds the tools, and runs the main job on the bundled default:
# evaluates the example trajectory pair in examples/ (ATE/RPE table, JSON and a top-view plot in
# build/example/). Once the simulator lands this script also simulates and runs the estimator.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j"$(nproc)" --target esvio_eval
mkdir -p build/example
build/release/bin/esvio_eval --gt examples/gt.tum --est examples/est.tum --align se3 \
  --json build/example/eval.json --plot build/example/trajectory.png
echo "wrote build/example/eval.json and build/example/trajectory.png"
