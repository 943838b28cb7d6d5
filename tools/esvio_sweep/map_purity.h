#pragma once
// Map purity of a run against the simulator's ground truth (esvio_sweep's evaluation step; it
// reads the estimator's outputs and the dataset, and renders the scene: the estimator itself
// knows nothing of this).
//
// Geometric purity: the share of the run's map points (esvio_run's map_points.csv: every point
// registered in the voxel map) that lie on a true surface. A point is judged relative to the
// pose estimate of its last moment, free of the trajectory's drift, and seen from its host frame,
// where it was tracked (so an occluder that later hid it does not count against it):
//   p_I  = T_ItoG_est(t)^-1 p_G                  (t: the moment it left the map, or the end)
//   p_W  = T_ItoW_true(t) p_I                    (its position in the true world)
//   c    = centre of the true left camera at the host frame, u = (p_W - c) / |p_W - c|
//   r    = range of the first true surface along the ray c + s u (ray-cast on the scene meshes)
//   on a true surface  <=>  | |p_W - c| - r | <= max(abs_m, rel * Z),  Z = r (u . z_C) its depth
// The ray-cast renders the scene with the simulator's renderer into a 1 x 1 pinhole image whose
// optical axis is u: the depth of its one pixel is the range along u (exact: the renderer
// computes depth from the triangle's plane, not from the depth buffer).
//
// Noise-born share: the share of map points whose track was born on noise events. The front-end
// detects features on the time surface T(x, t) = exp(-(t - t_last(x)) / eta), whose value at a
// pixel is made by the pixel's latest event alone. So the events under a feature born at pixel
// (u, v) at frame time t are the latest event of each pixel of the detector's support around it
// (Shi-Tomasi block_size window, Sobel 3x3, Gaussian smoothing: radius block_size/2 + 1 +
// smoothing_kernel/2 = 3 px by default), each weighing what it contributes, exp(-(t - t_e) / eta).
// The point's noise share is the weight of noise-labelled events (labels_left.h5: shot, leak,
// hot pixel) over the total; born from noise when it exceeds one half.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "estimator/core/pose.h"
#include "estimator/core/rig.h"

namespace esvio::render {
struct Scene;
}

namespace esvio::tools::sweep {

/// One row of esvio_run's map_points.csv (tools/esvio_run/run_outputs.h).
struct MapPointRecord {
  uint64_t id = 0;
  bool final = false;      ///< still in the map at the end ("final"), else it left ("left")
  double host_time = 0.0;  ///< camera clock
  double t_imu = 0.0;      ///< IMU clock of p_FinG and T_ItoG
  core::Vec3 p_FinG = core::Vec3::Zero();
  int observations = 0;
  core::Pose T_ItoG;
  bool has_birth = false;
  double birth_t = 0.0;  ///< camera clock
  core::Vec2 birth_uv = core::Vec2::Zero();
};

/// Throws io::InputError naming the file and the line for a bad header or row.
std::vector<MapPointRecord> readMapPointsCsv(const std::string& path);

/// First-surface ranges along rays of a scene, with the simulator's renderer (OSMesa).
class SurfaceRaycaster {
 public:
  explicit SurfaceRaycaster(const render::Scene& scene);
  ~SurfaceRaycaster();
  /// Distance from origin_W along the unit direction dir_W to the first surface (+inf: none).
  double range(const core::Vec3& origin_W, const core::Vec3& dir_W);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct PurityOptions {
  double abs_m = 0.02;
  double rel = 0.01;
  std::string validate() const;
};

struct GeometricPurity {
  int64_t points = 0;               ///< rows read
  int64_t evaluated = 0;            ///< with ground truth at both moments
  int64_t within = 0;               ///< on a true surface
  double purity = 0.0;              ///< within / evaluated (NaN when nothing was evaluated)
  double median_abs_error_m = 0.0;  ///< of | |p_W - c| - r | (NaN when nothing was evaluated)
};

/// gt: the dataset's groundtruth.txt (T_ItoW, IMU clock); rig: its calib.yaml (left camera and
/// timeshift_cam_imu). Deterministic.
GeometricPurity geometricPurity(const std::vector<MapPointRecord>& points,
                                const core::Trajectory& gt, const core::RigCalibration& rig,
                                SurfaceRaycaster& raycaster, const PurityOptions& options);

struct NoiseSupportOptions {
  int radius_px = 3;         ///< half size of the square support around the birth pixel
  double eta = 0.010;  ///< time-surface decay [s] (frontend.time_surface.eta; the job runner reads
                       ///< the run's own)
  double max_age_eta = 6.3;  ///< older events weigh < 255 e^-6.3 < 0.5 grey levels: none
  double born_threshold = 0.5;
  std::string validate() const;
};

/// The support radius the detector of these options looks at (see the top of this file).
int detectorSupportRadius(int block_size, int smoothing_kernel);

struct NoiseBirth {
  int64_t evaluated = 0;          ///< points with a birth observation and events under it
  int64_t noise_born = 0;         ///< noise share > born_threshold
  double share_born = 0.0;        ///< noise_born / evaluated (NaN when none)
  double mean_noise_share = 0.0;  ///< mean of the points' noise shares (NaN when none)
};

/// events: the left camera's events_left.h5; labels: labels_left.h5 (same order); width,
/// height: the left camera's sensor. Throws io::InputError for unreadable files.
NoiseBirth noiseBorn(const std::vector<MapPointRecord>& points, const std::string& events_path,
                     const std::string& labels_path, int width, int height,
                     const NoiseSupportOptions& options);

}  // namespace esvio::tools::sweep
