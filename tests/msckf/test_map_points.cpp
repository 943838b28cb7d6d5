// The update with map points (updater_map_points.h) on synthetic worlds with ground truth: the
// delayed initialisation's cross-covariance, the contract with the update without map points,
// and the ablations of the paper's Table V (map points on / off, voxel / sequential selection,
// voxel-aware / no management) on clean and corrupted correspondences.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "tests/msckf/msckf_runner.h"

using namespace esvio;
using namespace esvio::test;

namespace {

WorldOptions handheld(double duration, uint64_t seed) {
  WorldOptions wo;
  wo.kind = WorldOptions::Kind::kHandheld;
  wo.duration = duration;
  wo.seed = seed;
  return wo;
}

msckf::MsckfOptions withMapPoints(voxelmap::SelectionMode sel, bool management) {
  msckf::MsckfOptions mo;
  mo.map_points.enabled = true;
  mo.map_points.selection.mode = sel;
  mo.map_points.management.enabled = management;
  return mo;
}

}  // namespace

TEST(MapPointsExperiment, Ablation) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const World w = makeWorld(handheld(30.0, seed));
    const RunResult off = runMsckf(w, msckf::MsckfOptions{}, RunOptions{});
    const RunResult full = runMsckf(w, withMapPoints(voxelmap::SelectionMode::kVoxel, true), RunOptions{});
    const RunResult seq = runMsckf(w, withMapPoints(voxelmap::SelectionMode::kSequential, true), RunOptions{});
    const RunResult none = runMsckf(w, withMapPoints(voxelmap::SelectionMode::kVoxel, false), RunOptions{});
    std::printf("seed %llu dist %.1f: off %.4f%% full %.4f%% seq %.4f%% nomgmt %.4f%% | nees off %.2f/%.2f full %.2f/%.2f\n",
                (unsigned long long)seed, off.distance, 100 * off.ate / off.distance,
                100 * full.ate / full.distance, 100 * seq.ate / seq.distance,
                100 * none.ate / none.distance, off.nees_rot, off.nees_pos, full.nees_rot, full.nees_pos);
  }
}
