#pragma once
// Voxel-aware point management (paper Sec. "Voxel-aware Point Management"): new map points are
// registered in the voxel map through three cascaded filters against event noise, each with its
// own switch and counters:
//  1. temporal consistency: a batch of newcomers is ranked by the number of observations of its
//     track (most persistently tracked first), so a voxel keeps its most persistent points;
//     tracks with fewer than `min_observations` are refused outright (noise makes short tracks);
//  2. spatial proximity: a newcomer within `min_distance` of a point already in the map (its own
//     voxel and the 26 around it, so that the test does not stop at a voxel face) is refused;
//  3. voxel capacity: at most `capacity` points per voxel (paper: 5). A full voxel refuses the
//     newcomer (kReject, the paper's rule and the default) or, with kReplaceWeaker, the newcomer
//     takes the place of the voxel's least-observed point when its track is strictly longer.
// With `enabled = false` (ablation "w/o voxel-aware management") every newcomer is registered.
#include <cstdint>
#include <string>
#include <vector>

#include "estimator/voxelmap/voxel_map.h"

namespace esvio::voxelmap {

enum class FullVoxelPolicy { kReject, kReplaceWeaker };

struct ManagementOptions {
  bool enabled = true;
  bool temporal_consistency = true;
  int min_observations = 6;  ///< observations of the track (both cameras) to be registered
  bool proximity_culling = true;
  double min_distance = 0.05;  ///< m
  bool capacity_limit = true;
  int capacity = 5;  ///< points per voxel
  FullVoxelPolicy full_voxel = FullVoxelPolicy::kReject;
  std::string validate() const;
};

struct ManagementStats {
  uint64_t candidates = 0;
  uint64_t accepted = 0;
  uint64_t rejected_temporal = 0;
  uint64_t rejected_proximity = 0;
  uint64_t rejected_capacity = 0;
  uint64_t replaced = 0;  ///< points evicted by a stronger newcomer (kReplaceWeaker)
  void add(const ManagementStats& o);
};

struct Candidate {
  uint64_t id = 0;
  Vec3 p_FinG = Vec3::Zero();
  double host_time = 0.0;
  int observations = 0;
};

enum class Decision { kAccepted, kTemporal, kProximity, kCapacity, kInvalid };
const char* toString(Decision d);

class PointManager {
 public:
  explicit PointManager(const ManagementOptions& opt = {}) : opt_(opt) {}
  const ManagementOptions& options() const { return opt_; }

  /// Registers `batch` into `map`. decisions (optional) receives one entry per candidate in the
  /// batch's order; evicted (optional) the ids of map points removed by kReplaceWeaker (the
  /// caller drops them from the filter state). Counters accumulate into *stats.
  void registerBatch(VoxelMap& map, const std::vector<Candidate>& batch,
                     std::vector<Decision>* decisions, std::vector<uint64_t>* evicted,
                     ManagementStats* stats);

 private:
  bool tooClose(const VoxelMap& map, const Vec3& p) const;
  ManagementOptions opt_;
  std::vector<int> order_;  // scratch
};

}  // namespace esvio::voxelmap
