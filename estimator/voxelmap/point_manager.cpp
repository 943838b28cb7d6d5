#include "estimator/voxelmap/point_manager.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace esvio::voxelmap {

std::string ManagementOptions::validate() const {
  if (min_observations < 0 || min_observations > 100000)
    return "min_observations: must be in [0, 100000]";
  if (!(min_distance >= 0.0 && min_distance <= 10.0)) return "min_distance: must be in [0, 10] m";
  if (capacity < 1 || capacity > 1000) return "capacity: must be in [1, 1000]";
  return "";
}

void ManagementStats::add(const ManagementStats& o) {
  candidates += o.candidates;
  accepted += o.accepted;
  rejected_temporal += o.rejected_temporal;
  rejected_proximity += o.rejected_proximity;
  rejected_capacity += o.rejected_capacity;
  replaced += o.replaced;
}

const char* toString(Decision d) {
  switch (d) {
    case Decision::kAccepted: return "accepted";
    case Decision::kTemporal: return "temporal consistency";
    case Decision::kProximity: return "spatial proximity";
    case Decision::kCapacity: return "voxel capacity";
    case Decision::kInvalid: return "invalid";
  }
  return "?";
}

bool PointManager::tooClose(const VoxelMap& map, const Vec3& p) const {
  const double d2 = opt_.min_distance * opt_.min_distance;
  const VoxelKey k = map.keyOf(p);
  // Only the 3x3x3 block can hold a point within min_distance when min_distance <= voxel size;
  // a larger distance widens the block.
  const int R = std::max(1, static_cast<int>(std::ceil(opt_.min_distance / map.voxelSize())));
  for (int dx = -R; dx <= R; ++dx)
    for (int dy = -R; dy <= R; ++dy)
      for (int dz = -R; dz <= R; ++dz) {
        const VoxelMap::Voxel* v = map.voxel(k.offset(dx, dy, dz));
        if (!v) continue;
        for (uint32_t s : v->slots)
          if ((map.point(s).p_FinG - p).squaredNorm() < d2) return true;
      }
  return false;
}

void PointManager::registerBatch(VoxelMap& map, const std::vector<Candidate>& batch,
                                 std::vector<Decision>* decisions, std::vector<uint64_t>* evicted,
                                 ManagementStats* stats) {
  ManagementStats st;
  std::vector<Decision> local;
  std::vector<Decision>& dec = decisions ? *decisions : local;
  dec.assign(batch.size(), Decision::kInvalid);
  if (evicted) evicted->clear();
  st.candidates = batch.size();
  order_.resize(batch.size());
  std::iota(order_.begin(), order_.end(), 0);
  const bool on = opt_.enabled;
  if (on && opt_.temporal_consistency)
    std::stable_sort(order_.begin(), order_.end(), [&](int a, int b) {
      return batch[a].observations > batch[b].observations;
    });
  for (int i : order_) {
    const Candidate& c = batch[i];
    if (!c.p_FinG.allFinite() || map.find(c.id)) continue;  // kInvalid
    if (on && opt_.temporal_consistency && c.observations < opt_.min_observations) {
      dec[i] = Decision::kTemporal;
      ++st.rejected_temporal;
      continue;
    }
    if (on && opt_.proximity_culling && opt_.min_distance > 0.0 && tooClose(map, c.p_FinG)) {
      dec[i] = Decision::kProximity;
      ++st.rejected_proximity;
      continue;
    }
    if (on && opt_.capacity_limit) {
      const VoxelMap::Voxel* v = map.voxel(map.keyOf(c.p_FinG));
      if (v && static_cast<int>(v->slots.size()) >= opt_.capacity) {
        // The weakest resident: fewest observations, newest on ties.
        const MapPoint* weakest = nullptr;
        for (uint32_t s : v->slots) {
          const MapPoint& m = map.point(s);
          if (!weakest || m.observations < weakest->observations ||
              (m.observations == weakest->observations && m.sequence > weakest->sequence))
            weakest = &m;
        }
        if (opt_.full_voxel == FullVoxelPolicy::kReplaceWeaker &&
            c.observations > weakest->observations) {
          const uint64_t gone = weakest->id;
          map.remove(gone);
          if (evicted) evicted->push_back(gone);
          ++st.replaced;
        } else {
          dec[i] = Decision::kCapacity;
          ++st.rejected_capacity;
          continue;
        }
      }
    }
    if (map.insert(c.id, c.p_FinG, c.host_time, c.observations)) {
      dec[i] = Decision::kAccepted;
      ++st.accepted;
    }
  }
  if (stats) stats->add(st);
}

}  // namespace esvio::voxelmap
