#include "estimator/voxelmap/voxel_map.h"

#include <algorithm>
#include <cmath>

namespace esvio::voxelmap {

std::string VoxelMapOptions::validate() const {
  if (!(voxel_size >= 0.01 && voxel_size <= 100.0)) return "voxel_size: must be in [0.01, 100] m";
  return "";
}

VoxelMap::VoxelMap(const VoxelMapOptions& opt) : opt_(opt), inv_size_(1.0 / opt.voxel_size) {}

void VoxelMap::link(uint32_t slot) {
  MapPoint& m = points_[slot];
  m.voxel = keyOf(m.p_FinG);
  voxels_[m.voxel].slots.push_back(slot);
}

void VoxelMap::unlink(uint32_t slot) {
  auto it = voxels_.find(points_[slot].voxel);
  if (it == voxels_.end()) return;
  auto& s = it->second.slots;
  s.erase(std::find(s.begin(), s.end(), slot));
  // An empty voxel is dropped so that the table holds only occupied space.
  if (s.empty()) voxels_.erase(it);
}

bool VoxelMap::insert(uint64_t id, const Vec3& p_FinG, double host_time, int observations) {
  if (!p_FinG.allFinite() || index_.count(id)) return false;
  uint32_t slot;
  if (!free_.empty()) {
    slot = free_.back();
    free_.pop_back();
  } else {
    slot = static_cast<uint32_t>(points_.size());
    points_.emplace_back();
    live_.push_back(0);
  }
  MapPoint& m = points_[slot];
  m = MapPoint{};
  m.id = id;
  m.p_FinG = p_FinG;
  m.host_time = host_time;
  m.observations = observations;
  m.sequence = next_sequence_++;
  live_[slot] = 1;
  index_.emplace(id, slot);
  link(slot);
  return true;
}

bool VoxelMap::move(uint64_t id, const Vec3& p_FinG) {
  auto it = index_.find(id);
  if (it == index_.end() || !p_FinG.allFinite()) return false;
  MapPoint& m = points_[it->second];
  m.p_FinG = p_FinG;
  if (keyOf(p_FinG) != m.voxel) {
    unlink(it->second);
    link(it->second);
  }
  return true;
}

bool VoxelMap::remove(uint64_t id) {
  auto it = index_.find(id);
  if (it == index_.end()) return false;
  const uint32_t slot = it->second;
  unlink(slot);
  live_[slot] = 0;
  free_.push_back(slot);
  index_.erase(it);
  return true;
}

const MapPoint* VoxelMap::find(uint64_t id) const {
  auto it = index_.find(id);
  return it == index_.end() ? nullptr : &points_[it->second];
}

MapPoint* VoxelMap::find(uint64_t id) {
  auto it = index_.find(id);
  return it == index_.end() ? nullptr : &points_[it->second];
}

const VoxelMap::Voxel* VoxelMap::voxel(const VoxelKey& k) const {
  auto it = voxels_.find(k);
  return it == voxels_.end() ? nullptr : &it->second;
}

VoxelMap::Voxel* VoxelMap::voxel(const VoxelKey& k) {
  auto it = voxels_.find(k);
  return it == voxels_.end() ? nullptr : &it->second;
}

void VoxelMap::reserve(std::size_t n) {
  points_.reserve(n);
  live_.reserve(n);
  index_.reserve(n);
  voxels_.reserve(n / 2);  // a few points share a voxel; an empty voxel slot costs ~65 B
}

double VoxelMap::bytesPerPoint() const {
  if (index_.empty()) return 0.0;
  const double slots = points_.capacity() * (sizeof(MapPoint) + 1.0) + free_.capacity() * 4.0;
  // flat_hash_map: one control byte + one slot per bucket.
  const double index = index_.bucket_count() * (1.0 + sizeof(std::pair<uint64_t, uint32_t>));
  const double vox = voxels_.bucket_count() * (1.0 + sizeof(std::pair<VoxelKey, Voxel>));
  return (slots + index + vox) / static_cast<double>(index_.size());
}

}  // namespace esvio::voxelmap
