#pragma once
// Ground truth for tracked features (used by tests/frontend and tools/esvio_track_report).
//
// A feature's landmark is its detection pixel back-projected with the true depth at the
// detection time: p_W = T_C0toW(t_det) * (Z * undistort(uv)). Its true image in later frames is
// the projection of p_W with the true camera poses, so
//   temporal error = |uv_left(t) - project(T_C0toW(t)^-1 p_W)|       (tracked frames, age > 1)
// Stereo matches are judged on their own, independent of temporal drift: the current left pixel
// is back-projected with the current depth and projected into the right camera,
//   stereo error   = |uv_right(t) - project(T_C0toC1 * Z(t) undistort(uv_left(t)))|.
// Depth is bilinear in the raw (distorted) depth image; pixels whose neighbourhood (4 x 4 by
// default) holds no surface or a depth jump (max/min > 1 + depth_edge_ratio) have no ground truth
// (occlusion boundaries, where a time-surface corner is not a 3D point) and are counted, not
// scored.
#include <opencv2/core.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "estimator/core/pose.h"
#include "estimator/core/rig.h"
#include "estimator/frontend/tracked_frame.h"

namespace esvio::frontend::truth {

struct TruthOptions {
  double stereo_tolerance = 2.0;   ///< px: a right match within this of the truth is correct
  double depth_edge_ratio = 0.05;  ///< relative depth jump that marks a depth edge
  /// Half-size of the depth-edge neighbourhood: pixels floor(uv) - r .. floor(uv) + 1 + r
  /// (r = 1: the 4 x 4 around the bilinear cell).
  int edge_radius = 1;

  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

struct Percentiles {
  double mean = 0, p50 = 0, p90 = 0, max = 0;
  std::size_t n = 0;
};

/// Mean, upper median / 90th percentile (core::quantileUpper: element floor(q n) of the sorted
/// values), max.
Percentiles percentiles(std::vector<double> v);

/// Upper ages of the temporal-error bins of TrackQuality::temporal_by_age: 2, 3-5, 6-10,
/// 11-20, 21-40, > 40 frames. An error that grows with age is drift (frame-to-frame KLT on a
/// changing time surface); one that is already there at age 2 is per-frame error.
inline constexpr std::array<int, 5> kTemporalAgeBins = {2, 5, 10, 20, 40};
inline constexpr std::size_t kTemporalAgeBinCount = kTemporalAgeBins.size() + 1;

/// The bin of a sample of this age (age >= 2), and its name: "2", "3-5", ..., "> 40".
std::size_t temporalAgeBin(int age);
std::string temporalAgeBinName(std::size_t bin);

struct TrackQuality {
  Percentiles temporal_error;      ///< px, all (feature, frame) samples with age > 1
  /// The same samples split by the feature's age (kTemporalAgeBins; the last bin is open).
  std::array<Percentiles, kTemporalAgeBinCount> temporal_by_age;
  Percentiles stereo_error;        ///< px, all right matches with ground truth
  double stereo_precision = 0.0;   ///< fraction of stereo_error.n within stereo_tolerance
  double stereo_ratio = 0.0;       ///< right matches / features
  Percentiles track_length;        ///< frames per track (finished and alive)
  double features_per_frame = 0.0;
  std::size_t frames = 0;
  std::size_t tracks = 0;
  std::size_t no_truth = 0;        ///< detections without ground truth (depth edge / no surface)
  /// Samples not scored because the true point is not in view (visibleProjection): a temporal
  /// sample whose landmark has left the image while the track goes on (a track on something
  /// else), a right match whose true point is outside the right image. Scoring them would
  /// measure the lens model far outside its field of view (errors of 10^5 px were seen).
  std::size_t temporal_out_of_view = 0;
  std::size_t stereo_out_of_view = 0;
};

/// The pixel of a camera-frame point when it is in view: in front of the camera, inside the
/// image, and where the lens model is one-to-one (the undistorted pixel gives the point's
/// direction back to 1e-6).
bool visibleProjection(const core::CameraModel& model, const core::Vec3& p_inC, core::Vec2* uv);

/// Depth at a raw pixel (bilinear in a CV_32FC1 depth image), false at depth edges, near the
/// image border or where no surface is hit (non-finite or non-positive depth).
bool depthAt(const cv::Mat& depth, const core::Vec2& uv, double edge_ratio, double* z,
             int edge_radius = 1);

/// One scored observation of a feature, for per-track analysis (esvio_track_report --samples):
/// the error vector tracked minus true, in px. Temporal samples (kind 0) have age > 1; stereo
/// samples (kind 1) are the right match of that frame.
struct ErrorSample {
  uint64_t id = 0;
  std::size_t frame = 0;    ///< index of the frame among those added
  int age = 0;              ///< frames the track has been seen, this one included
  int kind = 0;             ///< 0 temporal (left), 1 stereo (right)
  double u = 0.0, v = 0.0;  ///< the tracked pixel (left for temporal, right for stereo)
  double ex = 0.0, ey = 0.0;
};

class TrackEvaluator {
 public:
  /// Throws std::invalid_argument naming the bad option.
  explicit TrackEvaluator(const core::RigCalibration& rig, const TruthOptions& opt = {});

  /// One frame: true camera poses T_CtoW (left, right) at the frame time and the true left depth
  /// image (CV_32FC1, raw pixels, camera-frame Z) at the frame time. Throws std::invalid_argument
  /// when the depth image is not CV_32FC1 of the left camera's size.
  void addFrame(const TrackedFrame& f, const std::array<core::Pose, 2>& T_CtoW,
                const cv::Mat& depth_left);

  /// Temporal errors of the frames so far (for tests that look at single samples).
  const std::vector<double>& temporalErrors() const { return temporal_; }
  const std::vector<double>& stereoErrors() const { return stereo_; }
  /// Every scored sample with its track and age, in the order scored (kept only after
  /// keepSamples(true): a long run makes millions).
  void keepSamples(bool on) { keep_samples_ = on; }
  const std::vector<ErrorSample>& samples() const { return samples_; }

  TrackQuality summary() const;

 private:
  struct Landmark {
    bool valid = false;
    core::Vec3 p_inW = core::Vec3::Zero();
  };
  core::RigCalibration rig_;
  TruthOptions opt_;
  std::map<uint64_t, Landmark> landmark_;
  std::map<uint64_t, int> length_;
  std::vector<double> temporal_, stereo_;
  std::array<std::vector<double>, kTemporalAgeBinCount> temporal_by_age_;  ///< temporal_ by bin
  std::size_t frames_ = 0, features_ = 0, right_ = 0, no_truth_ = 0;
  std::size_t temporal_out_of_view_ = 0, stereo_out_of_view_ = 0;
  bool keep_samples_ = false;
  std::vector<ErrorSample> samples_;
};

}  // namespace esvio::frontend::truth
