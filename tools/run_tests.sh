#!/usr/bin/env bash
# Installs the dependencies, builds the project twice (Release with gcc, and clang with
# AddressSanitizer + UndefinedBehaviorSanitizer) and runs the whole test suite in each, in parallel.
# Everything is written below build/. Exit status is non-zero if anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
jobs=$(nproc)

echo "== Release build =="
cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j"$jobs"
(cd build/release && ctest -j"$jobs" --output-on-failure --timeout 900)

echo "== AddressSanitizer + UndefinedBehaviorSanitizer build (clang) =="
# clang, not the Release pass's gcc: a second compiler's diagnostics, and on this code base it
# compiles the sanitizer build 25-45 % faster than gcc (measured file by file, same flags:
# estimator/msckf/updater_msckf.cpp 90 -> 66 s of CPU, tests/msckf/test_msckf_system.cpp 50 -> 29 s,
# estimator/frontend/stereo_tracker.cpp 15 -> 11 s), which keeps the whole run under 30 minutes
# on 2 cores. The test sources themselves are compiled without instrumentation
# (tests/CMakeLists.txt says why).
# -O1: sanitizer builds compile about twice as fast as at -O3 and still run the suite quickly;
# NDEBUG is left unset so assertions are checked too.
# Four UBSan checks are left out of this pass: alignment, null, pointer-overflow and
# object-size instrument every pointer use in Eigen's inlined kernels and made the
# Eigen-heavy files the build's long pole (estimator/msckf/updater_msckf.cpp: 1m58 s of CPU
# with them, 1m18 s without, compiled side by side with gcc). What they check is mostly
# covered here anyway: a null dereference is a SEGV that ASan reports with its stack, and
# out-of-object accesses are ASan's own job; the other UBSan checks (signed overflow, shifts,
# bounds, enum/bool values, vptr, returns, division, builtins) stay on.
ubsan_skip=-fno-sanitize=alignment,null,pointer-overflow,object-size
cmake -S . -B build/asan -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 $ubsan_skip" \
  -DCMAKE_C_FLAGS_RELEASE="-O1 $ubsan_skip" -DESVIO_SANITIZE=ON -DESVIO_BUILD_BENCH=OFF >/dev/null
cmake --build build/asan -j"$jobs"
# The longest system runs (20-60 s each under the sanitizers) are left to the Release stage above
# to keep the whole run under 30 minutes on 2 cores; the same code paths run under the
# sanitizers in the shorter tests of the same suites (DynamicInit.NoiseFree*, MsckfSystem.*,
# EsvioRun.Gt*). Whole test names, anchored: an unanchored name skips every test it is a prefix
# of (DynamicInit.RejectsNoMotion once skipped the garbage-input test
# DynamicInit.RejectsNoMotionTooFewFeaturesAndGarbage, which most needs the sanitizers). A
# trailing "/*" stands for every parameter of a value-parameterised test (ctest names them
# Prefix/Suite.Test/param). Every line defining the list starts with "asan_skip"
# (tests/pipeline/test_ci_skip_list.cpp evaluates them and checks them against the tests).
asan_skip_tests=(DynamicInit.NoisyMovingStartWithinBounds MsckfInit.FullRunFromMovingStartWithAutoInit)
asan_skip_tests+=(EsvioRun.EventsWithGroundTruthInitStayNearTheTrajectory)
asan_skip_tests+=(MsckfSystem.OnlineCalibrationConverges MsckfSystem.NoiseFreeHandheldDriftBelow1cmOver60s)
asan_skip_tests+=(DynamicInit.DrivingStartTiltBelowHalfADegree)
asan_skip_tests+=("Scenes/BundledScene.RendersEveryViewWithFewBlankPixelsAndManyCorners/*")
asan_skip_tests+=("Scenes/BundledScene.SimulatesToADatasetTheReadersLoad/*")
asan_skip_tests+=(BundledScene.StreetDrivingOnGroundTruthTracksWithin005Percent)
asan_skip_tests+=(MapPoints.HandheldAblationMapPointsReduceAte MapPoints.NeesOverTenSeeds)
asan_skip_tests+=(RunFaults.CameraBlackedOutForOneSecondDegradesAndRecovers)
asan_skip_tests+=(RunFaults.EventBurstsAreCappedPerFrameAndCountedExactly)
# Six 2 s event runs of EsvioRun.EventsWithGroundTruthInitStayNearTheTrajectory's kind through
# esvio_sweep (~30 s in Release); the sweep's units and command-line errors stay in.
asan_skip_tests+=(EsvioSweep.CiSweepRunsResumesAndReports)
# More seeds / a second motion of what MsckfSystem.HandheldAteWithPixelAndImuNoise runs (39 s and
# 21 s under the sanitizers).
asan_skip_tests+=(MsckfSystem.DrivingAteWithPixelAndImuNoise MsckfSystem.NeesOfPositionAndOrientationOverSeeds)
# A 0.4 s dense-reference simulation (1079 renders) plus the front-end on both runs, 15 s in
# Release; the simulator's fidelity path stays in (SimFidelity.*), the front-end in tests/frontend.
asan_skip_tests+=(TrackFidelity.FastEventsTrackLikeTheDenseReference)
asan_skip_regex() { local r="${1//./\\.}"; [[ $r == */\* ]] && r="${r%\*}.*"; printf '%s' "$r"; }
asan_skip="^($(for t in "${asan_skip_tests[@]}"; do printf '%s|' "$(asan_skip_regex "$t")"; done))"
asan_skip="${asan_skip%|)})\$"
# A renamed test must not silently drop out of the list: every entry names an existing test.
# (The listing is captured first: with pipefail, `ctest -N | grep -q` fails whenever grep exits
# before ctest has written everything, ctest then dying of SIGPIPE.)
for t in "${asan_skip_tests[@]}"; do
  listing=$(cd build/asan && ctest -N -R "^$(asan_skip_regex "$t")\$")
  if ! grep -q ' Test *#' <<<"$listing"; then
    echo "tools/run_tests.sh: no test '$t' for the sanitizer skip list; update asan_skip_tests" >&2
    exit 1
  fi
done
(cd build/asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest -j"$jobs" --output-on-failure --timeout 1200 -E "$asan_skip")
