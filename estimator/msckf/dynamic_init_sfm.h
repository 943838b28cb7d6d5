#pragma once
// Dynamic initialiser, internal: stereo structure from motion over the window (step 1 of
// dynamic_initializer.h). W is the left camera of the oldest frame. Every stereo-matched
// feature of a frame is triangulated in its left camera; frame k is posed from the map points
// it sees (RANSAC over 3-point Umeyama hypotheses from the 3D-3D pairs, the previous pose being
// one more hypothesis, scored by pixel reprojection in both cameras, then robust Gauss-Newton),
// and the points it sees are re-intersected with all their views. refine() then runs the
// vision-only bundle adjustment (dynamic_init_ba.h).
#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "estimator/msckf/dynamic_init_geometry.h"
#include "estimator/msckf/dynamic_initializer.h"

namespace esvio::msckf::dyninit {

struct Obs {
  int frame = 0;
  int cam = 0;
  core::Vec2 uv = core::Vec2::Zero();
};

struct Track {
  Vec3 X_W = Vec3::Zero();
  bool has_point = false;
  std::vector<Obs> obs;
};
using TrackMap = std::map<uint64_t, Track>;

struct FrameData {
  double t_cam = 0.0;
  double t_imu = 0.0;
  std::map<uint64_t, StereoUv> uv;
  std::map<uint64_t, Vec3> stereo;  ///< triangulated point in this frame's left camera
  Pose T_WtoC0;
};

class StereoSfm {
 public:
  /// geo and opt are referenced: they must outlive the object.
  StereoSfm(const StereoGeometry& geo, const DynamicInitializerOptions& opt)
      : geo_(geo), opt_(opt) {}

  /// The frames frames[idx[k]] (t_imu = t_cam + shift): their valid observations (camera 0 or 1,
  /// finite pixels, time equal to the frame's) and their stereo points.
  void setFrames(const std::deque<InitFrame>& frames, const std::vector<size_t>& idx, double shift);

  /// Incremental poses of frames 1..n-1 (frame 0 is W). Empty on success, else the reason.
  std::string poseIncrementally();
  /// Camera displacement and rotation angle of the newest frame relative to the oldest.
  void motion(double* translation, double* rotation) const;
  /// refine_rounds of vision-only bundle adjustment (loose gate first, then inlier_px).
  void refine();

  /// Features of frame k whose every observation in k is within inlier_px.
  int frameInliers(int k) const;
  /// Number of points and RMS per pixel coordinate of the observations within inlier_px.
  void reprojection(int* map_points, double* rms_px) const;

  std::vector<FrameData>& frames() { return fd_; }
  const std::vector<FrameData>& frames() const { return fd_; }
  TrackMap& tracks() { return tracks_; }

 private:
  void addFrameObservations(int k);
  std::vector<PoseObs> poseObservations(int k) const;
  void refineTrack(Track& t, double gate, int max_frame) const;

  const StereoGeometry& geo_;
  const DynamicInitializerOptions& opt_;
  std::vector<FrameData> fd_;
  TrackMap tracks_;
};

}  // namespace esvio::msckf::dyninit
