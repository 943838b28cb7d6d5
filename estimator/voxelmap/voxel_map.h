#pragma once
// The voxel map (paper Sec. "Voxel Map Management"): a hash map from voxel to the map points it
// holds. Each map point keeps its feature id, global position, host keyframe and host voxel, plus
// the number of observations of its track (the temporal-consistency rank of the management).
//
// Storage: points live in one slot array (a free list reuses the slots of removed points) and are
// found by id through a flat hash map; a voxel stores the slot numbers of its points inline (up
// to kInlineSlots without allocating). Both hash maps are Abseil's flat_hash_map: open
// addressing with SIMD group probing, 2-5x faster than std::unordered_map's node-based buckets
// on these sizes (bench/voxelmap, VoxelMapLookup). Queries never allocate; insertions allocate
// only when a table grows (amortised) or a voxel overflows its inline slots (management off).
#include <absl/container/flat_hash_map.h>
#include <absl/container/inlined_vector.h>

#include <cstdint>
#include <string>
#include <vector>

#include "estimator/voxelmap/voxel_key.h"

namespace esvio::voxelmap {

struct MapPoint {
  uint64_t id = 0;            ///< feature (track) id
  Vec3 p_FinG = Vec3::Zero();  ///< global position [m]
  double host_time = 0.0;     ///< camera time of the keyframe it was triangulated in
  VoxelKey voxel;             ///< host voxel (voxelKeyOf(p_FinG))
  int observations = 0;       ///< observations of its track so far (both cameras)
  int gate_failures = 0;      ///< consecutive chi-square rejections in the map-point update
  uint64_t sequence = 0;      ///< insertion order (the "sequential" selection baseline)
};

struct VoxelMapOptions {
  double voxel_size = 0.3;  ///< m (indoor; a driving config wants ~1-2 m)
  std::string validate() const;
};

class VoxelMap {
 public:
  static constexpr int kInlineSlots = 8;
  struct Voxel {
    absl::InlinedVector<uint32_t, kInlineSlots> slots;  ///< into the point array
    uint64_t visit_stamp = 0;  ///< last selection pass that visited it (newVisitStamp)
  };

  explicit VoxelMap(const VoxelMapOptions& opt = {});

  const VoxelMapOptions& options() const { return opt_; }
  double voxelSize() const { return opt_.voxel_size; }
  VoxelKey keyOf(const Vec3& p) const { return voxelKeyOf(p, inv_size_); }

  /// Adds a point (no filtering: see PointManager). False if the id exists or p is not finite.
  bool insert(uint64_t id, const Vec3& p_FinG, double host_time, int observations);
  /// Moves a point (after a filter update); re-buckets it when it crossed a voxel boundary.
  bool move(uint64_t id, const Vec3& p_FinG);
  /// Removes a point; its slot is reused by a later insertion.
  bool remove(uint64_t id);

  const MapPoint* find(uint64_t id) const;
  MapPoint* find(uint64_t id);
  const Voxel* voxel(const VoxelKey& k) const;
  Voxel* voxel(const VoxelKey& k);
  const MapPoint& point(uint32_t slot) const { return points_[slot]; }
  MapPoint& point(uint32_t slot) { return points_[slot]; }

  std::size_t size() const { return index_.size(); }
  std::size_t numVoxels() const { return voxels_.size(); }
  /// Calls f(const MapPoint&) for every point, in slot order (deterministic).
  template <class F>
  void forEachPoint(F&& f) const {
    for (std::size_t s = 0; s < points_.size(); ++s)
      if (live_[s]) f(points_[s]);
  }
  /// A stamp no voxel carries yet, for one selection pass (PointSelector): the map hands them out
  /// so that any number of selectors on one map never mistake another pass's marks for theirs.
  uint64_t newVisitStamp() { return ++visit_counter_; }
  /// Reserves room for n points (benchmarks, long runs).
  void reserve(std::size_t n);
  /// Bytes held per point at the current size (tables, slots, voxels), for the benchmark report.
  double bytesPerPoint() const;

 private:
  void unlink(uint32_t slot);
  void link(uint32_t slot);

  VoxelMapOptions opt_;
  double inv_size_;
  std::vector<MapPoint> points_;
  std::vector<uint8_t> live_;
  std::vector<uint32_t> free_;
  absl::flat_hash_map<uint64_t, uint32_t> index_;
  absl::flat_hash_map<VoxelKey, Voxel, VoxelKeyHash> voxels_;
  uint64_t next_sequence_ = 0;
  uint64_t visit_counter_ = 0;
};

}  // namespace esvio::voxelmap
