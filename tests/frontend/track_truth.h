#pragma once
// Ground truth for tracked features, shared by the front-end tests and esvio_track_report.
//
// A feature's landmark is its detection pixel back-projected with the true depth at the
// detection time: p_W = T_C0toW(t_det) * (Z * undistort(uv)). Its true image in later frames is
// the projection of p_W with the true camera poses, so
//   temporal error = |uv_left(t) - project(T_C0toW(t)^-1 p_W)|       (tracked frames, age > 1)
// Stereo matches are judged on their own, independent of temporal drift: the current left pixel
// is back-projected with the current depth and projected into the right camera,
//   stereo error   = |uv_right(t) - project(T_C0toC1 * Z(t) undistort(uv_left(t)))|.
// Depth is bilinear in the raw (distorted) depth image; pixels whose 3x3 neighbourhood holds no
// surface or a depth jump (max/min > 1 + depth_edge_ratio) have no ground truth (occlusion
// boundaries, where a time-surface corner is not a 3D point) and are counted, not scored.
#include <opencv2/core.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <vector>

#include "estimator/core/rig.h"
#include "estimator/frontend/tracked_frame.h"

namespace esvio::frontend::truth {

struct TruthOptions {
  double stereo_tolerance = 2.0;   ///< px: a right match within this of the truth is correct
  double depth_edge_ratio = 0.05;  ///< relative depth jump that marks a depth edge
};

struct Percentiles {
  double mean = 0, p50 = 0, p90 = 0, max = 0;
  std::size_t n = 0;
};

inline Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  p.n = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  double s = 0;
  for (double x : v) s += x;
  p.mean = s / v.size();
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))]; };
  p.p50 = at(0.5);
  p.p90 = at(0.9);
  p.max = v.back();
  return p;
}

struct TrackQuality {
  Percentiles temporal_error;      ///< px, all (feature, frame) samples with age > 1
  Percentiles stereo_error;        ///< px, all right matches with ground truth
  double stereo_precision = 0.0;   ///< fraction of stereo_error.n within stereo_tolerance
  double stereo_ratio = 0.0;       ///< right matches / features
  Percentiles track_length;        ///< frames per track (finished and alive)
  double features_per_frame = 0.0;
  std::size_t frames = 0;
  std::size_t tracks = 0;
  std::size_t no_truth = 0;        ///< detections without ground truth (depth edge / no surface)
};

/// Depth at a raw pixel (bilinear), false at depth edges or where no surface is hit.
inline bool depthAt(const cv::Mat& depth, const core::Vec2& uv, double edge_ratio, double* z) {
  const int x0 = static_cast<int>(std::floor(uv.x())), y0 = static_cast<int>(std::floor(uv.y()));
  if (x0 < 1 || y0 < 1 || x0 + 2 >= depth.cols || y0 + 2 >= depth.rows) return false;
  float lo = std::numeric_limits<float>::infinity(), hi = 0.0f;
  for (int y = y0 - 1; y <= y0 + 2; ++y)
    for (int x = x0 - 1; x <= x0 + 2; ++x) {
      const float d = depth.at<float>(y, x);
      if (!std::isfinite(d) || d <= 0.0f) return false;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  if (hi > lo * (1.0 + edge_ratio)) return false;
  const double ax = uv.x() - x0, ay = uv.y() - y0;
  *z = (1 - ay) * ((1 - ax) * depth.at<float>(y0, x0) + ax * depth.at<float>(y0, x0 + 1)) +
       ay * ((1 - ax) * depth.at<float>(y0 + 1, x0) + ax * depth.at<float>(y0 + 1, x0 + 1));
  return true;
}

class TrackEvaluator {
 public:
  explicit TrackEvaluator(const core::RigCalibration& rig, const TruthOptions& opt = {})
      : rig_(rig), opt_(opt) {}

  /// One frame: true camera poses T_CtoW (left, right) at the frame time and the true left depth
  /// image (CV_32FC1, raw pixels, camera-frame Z) at the frame time.
  void addFrame(const TrackedFrame& f, const std::array<core::Pose, 2>& T_CtoW,
                const cv::Mat& depth_left) {
    ++frames_;
    features_ += f.features.size();
    const core::Pose T_WtoC0 = T_CtoW[0].inverse();
    const core::Pose T_C0toC1 = T_CtoW[1].inverse() * T_CtoW[0];
    for (const TrackedFeature& feat : f.features) {
      length_[feat.id] = feat.age;
      auto it = landmark_.find(feat.id);
      if (it == landmark_.end()) {
        Landmark lm;
        core::Vec2 xn;
        double z = 0;
        if (rig_.cam[0].model.undistort(feat.uv[0], &xn) &&
            depthAt(depth_left, feat.uv[0], opt_.depth_edge_ratio, &z)) {
          lm.valid = true;
          lm.p_inW = T_CtoW[0] * core::Vec3(xn.x() * z, xn.y() * z, z);
        } else {
          ++no_truth_;
        }
        it = landmark_.emplace(feat.id, lm).first;
      } else if (it->second.valid) {
        core::Vec2 uv;
        if (rig_.cam[0].model.project(T_WtoC0 * it->second.p_inW, &uv))
          temporal_.push_back((uv - feat.uv[0]).norm());
      }
      if (feat.has_right) {
        ++right_;
        core::Vec2 xn, uv1;
        double z = 0;
        if (rig_.cam[0].model.undistort(feat.uv[0], &xn) &&
            depthAt(depth_left, feat.uv[0], opt_.depth_edge_ratio, &z) &&
            rig_.cam[1].model.project(T_C0toC1 * core::Vec3(xn.x() * z, xn.y() * z, z), &uv1))
          stereo_.push_back((uv1 - feat.uv[1]).norm());
      }
    }
  }

  /// Temporal errors of the frames so far (for tests that look at single samples).
  const std::vector<double>& temporalErrors() const { return temporal_; }
  const std::vector<double>& stereoErrors() const { return stereo_; }

  TrackQuality summary() const {
    TrackQuality q;
    q.temporal_error = percentiles(temporal_);
    q.stereo_error = percentiles(stereo_);
    std::size_t good = 0;
    for (double e : stereo_) good += e <= opt_.stereo_tolerance;
    q.stereo_precision = stereo_.empty() ? 0.0 : static_cast<double>(good) / stereo_.size();
    q.stereo_ratio = features_ ? static_cast<double>(right_) / features_ : 0.0;
    std::vector<double> len;
    for (const auto& [id, n] : length_) len.push_back(n);
    q.track_length = percentiles(len);
    q.frames = frames_;
    q.tracks = length_.size();
    q.features_per_frame = frames_ ? static_cast<double>(features_) / frames_ : 0.0;
    q.no_truth = no_truth_;
    return q;
  }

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
  std::size_t frames_ = 0, features_ = 0, right_ = 0, no_truth_ = 0;
};

}  // namespace esvio::frontend::truth
