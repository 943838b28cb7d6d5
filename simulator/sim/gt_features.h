#pragma once
// Ground-truth feature tracks on the real scene geometry, for testing the filter without the
// event front-end (as OpenVINS' simulator does, but on rendered meshes instead of a random point
// cloud). At each frame both cameras render depth; a tracked 3D point is observed by a camera when
// it projects inside the image and the rendered depth at that pixel agrees with its own depth (so
// occluded points are not seen). Where the left image lacks features (an empty cell of a grid),
// a new point is made by back-projecting a random pixel with its rendered depth.
#include <cstdint>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "estimator/core/rig.h"
#include "estimator/io/gt_features_csv.h"
#include "simulator/motion/se3_spline.h"
#include "simulator/render/renderer.h"

namespace esvio::sim {

struct GtFeatureOptions {
  double rate = 20.0;                ///< frames per second
  int grid_cols = 8, grid_rows = 6;  ///< one new point per empty cell of the left image
  int max_per_cell = 3;              ///< a cell with this many tracked features gets no new point
  double pixel_noise = 0.0;          ///< px, Gaussian noise added to every observation
  double depth_tolerance = 0.01;     ///< visible when |Z - Z_rendered| <= tol * Z + 5 mm
  double border = 4.0;               ///< px kept free at the image edges
  /// An empty cell first takes a known point that is visible there again (the oldest), as a
  /// repeatable corner detector re-detects a corner it has seen before: ids come back when the
  /// camera returns to a place. Off: every new track is a new point.
  bool redetect = false;
  uint64_t seed = 1;
  std::string validate() const;
};

/// The file's types (estimator/io/gt_features_csv.h, which also writes and reads them):
/// observation (id, cam, noisy uv, uv_true) and frame (t_imu: the trajectory's clock, obs).
using GtFeatureObservation = io::GtFeatureObservation;
using GtFeatureFrame = io::GtFeatureFrame;

class GtFeatureTracker {
 public:
  /// The scene is uploaded by the constructor and need not outlive it.
  GtFeatureTracker(const core::RigCalibration& rig, const render::Scene& scene,
                   const GtFeatureOptions& options);
  ~GtFeatureTracker();

  /// Frames at t0, t0 + 1/rate, ... <= t1 along T_ItoW = trajectory.pose(t).
  std::vector<GtFeatureFrame> run(const Se3Spline& trajectory, double t0, double t1);
  /// Every point made so far: id -> p_FinW.
  const std::map<uint64_t, core::Vec3>& points() const { return points_; }
  /// Tracks that took up a known point again (redetect), so far.
  uint64_t redetected() const { return redetected_; }

 private:
  bool observe(int cam, const core::Pose& T_CtoW, const cv::Mat& depth, const core::Vec3& p_W,
               core::Vec2* uv) const;

  core::RigCalibration rig_;
  GtFeatureOptions opt_;
  std::shared_ptr<render::GlContext> gl_;
  std::unique_ptr<render::Renderer> renderer_;
  std::mt19937_64 rng_;
  std::map<uint64_t, core::Vec3> points_;
  std::vector<uint64_t> active_;
  uint64_t next_id_ = 0;
  uint64_t redetected_ = 0;
};

/// Wrong correspondences, as event noise and repetitive texture make them: a fraction of the
/// tracks is chosen, and each slides off its point at a random frame after birth (probability
/// slide_probability per frame; a short track may end first) and stays off by a random 3-10 px
/// in one camera, from then to its end. A track is an id's run of consecutive frames. A left
/// observation pushed outside the image (border) ends the track there; a right one is dropped for
/// that frame. uv_true is left as it is, so the difference uv - uv_true tells which observations
/// are wrong.
struct GtCorruptionOptions {
  double fraction = 0.0;  ///< share of the tracks that are corrupted, in [0, 1]
  double min_offset = 3.0, max_offset = 10.0;  ///< px
  double slide_probability = 0.2;              ///< per frame, once corrupted and not yet slid
  uint64_t seed = 1;
  std::string validate() const;
};
struct GtCorruptionStats {
  uint64_t tracks = 0;            ///< an id's runs of consecutive frames
  uint64_t corrupted_tracks = 0;  ///< chosen to slide (some end before they do)
  uint64_t slid_tracks = 0;       ///< made wrong
  uint64_t observations = 0, corrupted_observations = 0, dropped_observations = 0;
};
/// Corrupts frames in place (deterministic for a seed) and says how much.
GtCorruptionStats corruptGtTracks(std::vector<GtFeatureFrame>* frames,
                                  const core::RigCalibration& rig, double border,
                                  const GtCorruptionOptions& options);

}  // namespace esvio::sim
