#pragma once
// Voxel-based point selection (paper Sec. "Voxel-based Point Selection"). Once per frame, after
// the update without map points:
//  1. the current stereo correspondences, triangulated with the updated pose, are the seeds;
//     their voxels are looked up (each distinct seed voxel once);
//  2. around every seed voxel its neighbourhood (radius 2 = the 5x5x5 cube of second-order
//     neighbours) is visited, each voxel at most once per frame (a stamp on the voxel);
//  3. a visited voxel is kept when it intersects the current stereo frustum (its bounding sphere
//     against either camera's view volume);
//  4. map points are drawn from the kept voxels up to a budget, spread over the voxels: every
//     voxel gives its best-observed usable point first, then its second best, and so on.
// The "sequential" baseline of the ablation (paper Table V, w/o voxel-based selection) takes the
// same number of usable points in insertion order instead.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "estimator/voxelmap/voxel_map.h"

namespace esvio::voxelmap {

/// View volume of the stereo rig at one frame: pinhole cameras, depth range [near, far], the image
/// widened by `margin_px` on every side (room for lens distortion).
struct Frustum {
  struct Camera {
    Eigen::Matrix3d R_GtoC = Eigen::Matrix3d::Identity();
    Vec3 p_GinC = Vec3::Zero();  ///< x_C = R_GtoC x_G + p_GinC
    double fx = 1, fy = 1, cx = 0, cy = 0;
    int width = 0, height = 0;
  };
  Camera cam[2];
  int num_cams = 2;
  double near = 0.1, far = 100.0;  ///< m
  double margin_px = 10.0;
  /// True when a sphere (centre c_G, radius r) reaches into the (widened) view pyramid of any
  /// camera: its centre is within r of the inside of all four side planes and of the depth range.
  /// Conservative: a sphere that reaches into the view is never reported out.
  bool intersectsSphere(const Vec3& c_G, double r) const;
};

enum class SelectionMode { kVoxel, kSequential };

struct SelectionOptions {
  SelectionMode mode = SelectionMode::kVoxel;
  int neighbourhood = 2;  ///< voxels on each side: 2 -> 5x5x5 (paper: second-order neighbours)
  int budget = 20;        ///< map points per frame
  bool frustum = true;    ///< keep only voxels intersecting the frustum
  std::string validate() const;
};

struct SelectionStats {
  int seeds = 0;
  int seed_voxels = 0;      ///< distinct occupied-or-not voxels of the seeds
  int visited_voxels = 0;   ///< occupied voxels visited (each once)
  int frustum_voxels = 0;   ///< of those, inside the frustum
  int candidates = 0;       ///< usable points in the kept voxels
  int selected = 0;
};

class PointSelector {
 public:
  explicit PointSelector(const SelectionOptions& opt = {}) : opt_(opt) {}
  const SelectionOptions& options() const { return opt_; }

  /// Appends the selected ids to *out (cleared first). `usable` filters points (e.g. those in the
  /// filter state and observed in the current frame). The map's voxel stamps are written (that is
  /// the only change to it). Allocates nothing once its buffers have grown.
  void select(VoxelMap& map, const std::vector<Vec3>& seeds, const Frustum& frustum,
              const std::function<bool(const MapPoint&)>& usable, std::vector<uint64_t>* out,
              SelectionStats* stats = nullptr);

 private:
  void selectVoxel(VoxelMap& map, const std::vector<Vec3>& seeds, const Frustum& frustum,
                   const std::function<bool(const MapPoint&)>& usable, std::vector<uint64_t>* out,
                   SelectionStats* st);
  void selectSequential(const VoxelMap& map, const std::function<bool(const MapPoint&)>& usable,
                        std::vector<uint64_t>* out, SelectionStats* st);

  static constexpr int64_t kMaxGridCells = 1 << 18;  // 1 MiB of stamps
  SelectionOptions opt_;
  // Scratch, reused across frames.
  std::vector<uint32_t> grid_;  // dense stamp grid over the seeds' box (see selectVoxel)
  uint32_t grid_stamp_ = 0;
  std::vector<VoxelKey> seed_keys_;
  std::vector<uint32_t> cand_;        // point slots, grouped by voxel, best first in a group
  std::vector<uint32_t> group_end_;   // end index in cand_ of every kept voxel
  std::vector<std::pair<uint64_t, uint64_t>> order_;  // (sequence, id)
};

}  // namespace esvio::voxelmap
