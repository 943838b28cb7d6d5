#!/usr/bin/env bash
# The README's first command: installs the dependencies, builds the three tools it needs, simulates
# a short hand-held sequence with events and the default noise, runs the estimator on the events
# (automatic initialisation) and scores it against the simulator's ground truth.
#
#   scene       scenes/desk.yaml (desk in a 3 x 3 x 2.5 m room)
#   rig         rpg preset: stereo 240 x 180 event cameras + 1 kHz IMU
#   motion      the hand-held generator, 8 s, seed 1
#   noise       default preset (threshold mismatch 3 %, shot / leak / hot pixels, 50 us jitter)
#   rendering   --interpolation warp --supersampling 1 (motion-compensated event synthesis: ~7x
#               cheaper than the dense default on this machine, simulator/README.md)
#   estimator   esvio_run --init auto (the filter's own static/dynamic initialisation), defaults
#
# Nothing is precomputed: every file under build/example/ is made by this run. It prints the ATE,
# the per-module timing table (the paper's Table III), the simulated distance and where the plot
# is. Environment: ESVIO_EXAMPLE_DURATION (s, default 8), ESVIO_EXAMPLE_SEED (default 1).
set -euo pipefail
cd "$(dirname "$0")/.."
t_start=$(date +%s)
duration=${ESVIO_EXAMPLE_DURATION:-8}
seed=${ESVIO_EXAMPLE_SEED:-1}

bash tools/install_deps.sh
# The same build folder as tools/run_tests.sh (same generator, same options), but only the
# targets this job runs: the tests and benchmarks are not built.
cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j"$(nproc)" --target esvio_sim esvio_run esvio_eval
t_built=$(date +%s)

B=build/release/bin
OUT=build/example
mkdir -p "$OUT"
echo "== simulating ${duration} s: desk scene, rpg rig (240x180), hand-held, default noise, seed ${seed} =="
"$B/esvio_sim" --scene scenes/desk.yaml --rig rpg --trajectory handheld --duration "$duration" \
  --noise default --seed "$seed" --interpolation warp --supersampling 1 \
  --out "$OUT/dataset" --overwrite --quiet
t_simulated=$(date +%s)

echo "== estimating on the events (esvio_run --init auto) =="
# 0 = complete, 3 = complete with faults (said on stderr): both leave a result to show.
status=0
"$B/esvio_run" --dataset "$OUT/dataset" --out "$OUT/run" --init auto --quiet || status=$?
if [ "$status" -ne 0 ] && [ "$status" -ne 3 ]; then
  echo "run_example: esvio_run failed (exit $status)" >&2
  exit "$status"
fi
t_run=$(date +%s)

"$B/esvio_eval" --gt "$OUT/dataset/groundtruth.txt" --est "$OUT/run/trajectory.txt" \
  --align posyaw --json "$OUT/eval.json" --plot "$OUT/trajectory.png" >/dev/null

# The simulated distance: the length of the whole ground-truth path (the ATE lines above give
# the part after the initialisation, which is what is scored).
distance=$(awk '!/^#/ && NF >= 8 { if (n++) d += sqrt(($2-x)^2 + ($3-y)^2 + ($4-z)^2);
                                   x = $2; y = $3; z = $4 } END { printf "%.2f", d }' \
  "$OUT/dataset/groundtruth.txt")
t_end=$(date +%s)
echo "== result =="
echo "simulated distance ${distance} m in ${duration} s (whole ground truth)"
echo "ATE and timing: ${OUT}/run/summary.json; per-frame timing: ${OUT}/run/timing.csv"
echo "plot (top view, estimate after posyaw alignment vs ground truth): ${OUT}/trajectory.png"
echo "wall time: build $((t_built - t_start)) s, simulation $((t_simulated - t_built)) s," \
  "estimation $((t_run - t_simulated)) s, total $((t_end - t_start)) s"
exit "$status"
