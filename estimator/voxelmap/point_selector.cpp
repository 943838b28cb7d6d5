#include "estimator/voxelmap/point_selector.h"

#include <algorithm>
#include <cmath>

namespace esvio::voxelmap {

std::string SelectionOptions::validate() const {
  if (neighbourhood < 0 || neighbourhood > 5) return "neighbourhood: must be in [0, 5]";
  if (budget < 0 || budget > 100000) return "budget: must be in [0, 100000]";
  return "";
}

bool Frustum::intersectsSphere(const Vec3& c_G, double r) const {
  for (int i = 0; i < num_cams; ++i) {
    const Camera& c = cam[i];
    const Vec3 p = c.R_GtoC * c_G + c.p_GinC;
    if (p.z() + r < near || p.z() - r > far) continue;
    // Side planes of the pyramid through the optical centre: x = a z with a at the widened image
    // edges. The signed distance of p to the plane x - a z = 0 is (x - a z) / sqrt(1 + a^2); the
    // sphere is out when it is entirely beyond one plane. (A bound on the projected radius such
    // as f r / (z - r) holds on the axis only: off axis the image of a sphere is stretched.)
    const double left = (-margin_px - c.cx) / c.fx, right = (c.width + margin_px - c.cx) / c.fx;
    const double top = (-margin_px - c.cy) / c.fy, bottom = (c.height + margin_px - c.cy) / c.fy;
    if ((p.x() - right * p.z()) > r * std::sqrt(1.0 + right * right)) continue;
    if ((left * p.z() - p.x()) > r * std::sqrt(1.0 + left * left)) continue;
    if ((p.y() - bottom * p.z()) > r * std::sqrt(1.0 + bottom * bottom)) continue;
    if ((top * p.z() - p.y()) > r * std::sqrt(1.0 + top * top)) continue;
    return true;
  }
  return false;
}

void PointSelector::select(VoxelMap& map, const std::vector<Vec3>& seeds, const Frustum& frustum,
                           const std::function<bool(const MapPoint&)>& usable,
                           std::vector<uint64_t>* out, SelectionStats* stats) {
  out->clear();
  SelectionStats local;
  SelectionStats* st = stats ? stats : &local;
  *st = SelectionStats{};
  if (opt_.mode == SelectionMode::kSequential)
    selectSequential(map, usable, out, st);
  else
    selectVoxel(map, seeds, frustum, usable, out, st);
  st->selected = static_cast<int>(out->size());
}

void PointSelector::selectVoxel(VoxelMap& map, const std::vector<Vec3>& seeds,
                                const Frustum& frustum,
                                const std::function<bool(const MapPoint&)>& usable,
                                std::vector<uint64_t>* out, SelectionStats* st) {
  const uint64_t stamp = map.newVisitStamp();
  st->seeds = static_cast<int>(seeds.size());
  seed_keys_.clear();
  for (const Vec3& p : seeds)
    if (p.allFinite()) seed_keys_.push_back(map.keyOf(p));
  // Distinct seed voxels, in first-seen order (deterministic, no hashing of the scratch).
  {
    std::size_t n = 0;
    for (std::size_t i = 0; i < seed_keys_.size(); ++i) {
      bool dup = false;
      // Seeds of one frame fall into few voxels; the sort-free check is cheaper than a set up
      // to a few hundred seeds.
      for (std::size_t j = 0; j < n && !dup; ++j) dup = seed_keys_[j] == seed_keys_[i];
      if (!dup) seed_keys_[n++] = seed_keys_[i];
    }
    seed_keys_.resize(n);
  }
  st->seed_voxels = static_cast<int>(seed_keys_.size());
  cand_.clear();
  group_end_.clear();
  const int R = opt_.neighbourhood;
  const double half_diag = 0.5 * std::sqrt(3.0) * map.voxelSize();
  // The neighbourhoods of nearby seed voxels overlap (~10 lookups per distinct key in a room).
  // When the seeds' bounding box (grown by R) is small, a dense stamp grid over it lets every
  // key be looked up in the hash map once; a scene spread over a larger box falls back to a
  // lookup per neighbour (the voxel stamps still visit each voxel once).
  VoxelKey lo = seed_keys_.empty() ? VoxelKey{} : seed_keys_[0], hi = lo;
  for (const VoxelKey& k : seed_keys_) {
    lo = {std::min(lo.x, k.x), std::min(lo.y, k.y), std::min(lo.z, k.z)};
    hi = {std::max(hi.x, k.x), std::max(hi.y, k.y), std::max(hi.z, k.z)};
  }
  const int64_t bx = int64_t(hi.x) - lo.x + 1 + 2 * R, by = int64_t(hi.y) - lo.y + 1 + 2 * R,
                bz = int64_t(hi.z) - lo.z + 1 + 2 * R;
  const bool use_grid = !seed_keys_.empty() && bx * by * bz <= kMaxGridCells;
  if (use_grid) {
    if (grid_.size() < static_cast<std::size_t>(bx * by * bz)) grid_.resize(bx * by * bz, 0);
    if (++grid_stamp_ == 0) {  // wrapped: forget every old mark
      std::fill(grid_.begin(), grid_.end(), 0u);
      grid_stamp_ = 1;
    }
  }
  for (const VoxelKey& s : seed_keys_)
    for (int dx = -R; dx <= R; ++dx)
      for (int dy = -R; dy <= R; ++dy)
        for (int dz = -R; dz <= R; ++dz) {
          const VoxelKey k = s.offset(dx, dy, dz);
          if (use_grid) {
            const int64_t cell = ((int64_t(k.z) - lo.z + R) * by + (int64_t(k.y) - lo.y + R)) * bx +
                                 (int64_t(k.x) - lo.x + R);
            if (grid_[cell] == grid_stamp_) continue;
            grid_[cell] = grid_stamp_;
          }
          VoxelMap::Voxel* v = map.voxel(k);
          if (!v || v->visit_stamp == stamp) continue;
          v->visit_stamp = stamp;
          ++st->visited_voxels;
          if (opt_.frustum &&
              !frustum.intersectsSphere(voxelCenter(k, map.voxelSize()), half_diag))
            continue;
          ++st->frustum_voxels;
          const std::size_t b = cand_.size();
          for (uint32_t slot : v->slots)
            if (usable(map.point(slot))) cand_.push_back(slot);
          if (cand_.size() == b) continue;
          // Best observed first; ties by insertion order (deterministic).
          std::sort(cand_.begin() + b, cand_.end(), [&](uint32_t a, uint32_t c) {
            const MapPoint &pa = map.point(a), &pc = map.point(c);
            return pa.observations != pc.observations ? pa.observations > pc.observations
                                                      : pa.sequence < pc.sequence;
          });
          group_end_.push_back(static_cast<uint32_t>(cand_.size()));
        }
  st->candidates = static_cast<int>(cand_.size());
  // Round robin over the kept voxels: rank 0 of every voxel, then rank 1, ...
  const std::size_t budget = static_cast<std::size_t>(opt_.budget);
  for (uint32_t rank = 0; out->size() < budget; ++rank) {
    bool any = false;
    uint32_t begin = 0;
    for (uint32_t end : group_end_) {
      if (begin + rank < end) {
        any = true;
        out->push_back(map.point(cand_[begin + rank]).id);
        if (out->size() >= budget) break;
      }
      begin = end;
    }
    if (!any) break;
  }
}

void PointSelector::selectSequential(const VoxelMap& map,
                                     const std::function<bool(const MapPoint&)>& usable,
                                     std::vector<uint64_t>* out, SelectionStats* st) {
  // Insertion order is sequence order (slots are reused, so slot order is not).
  order_.clear();
  map.forEachPoint([&](const MapPoint& m) {
    if (usable(m)) order_.emplace_back(m.sequence, m.id);
  });
  st->candidates = static_cast<int>(order_.size());
  std::sort(order_.begin(), order_.end());
  const std::size_t n = std::min(order_.size(), static_cast<std::size_t>(opt_.budget));
  for (std::size_t i = 0; i < n; ++i) out->push_back(order_[i].second);
}

}  // namespace esvio::voxelmap
