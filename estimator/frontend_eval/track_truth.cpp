#include "estimator/frontend_eval/track_truth.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "estimator/core/order_statistics.h"

namespace esvio::frontend::truth {

std::string TruthOptions::validate() const {
  if (!(std::isfinite(stereo_tolerance) && stereo_tolerance > 0.0))
    return "stereo_tolerance: must be positive";
  if (!(std::isfinite(depth_edge_ratio) && depth_edge_ratio >= 0.0))
    return "depth_edge_ratio: must be >= 0";
  if (edge_radius < 1 || edge_radius > 32) return "edge_radius: must be in 1..32";
  return "";
}

std::size_t temporalAgeBin(int age) {
  std::size_t bin = 0;
  while (bin < kTemporalAgeBins.size() && age > kTemporalAgeBins[bin]) ++bin;
  return bin;
}

std::string temporalAgeBinName(std::size_t bin) {
  const auto& up = kTemporalAgeBins;
  if (bin >= up.size()) return "> " + std::to_string(up.back());
  const int lo = bin == 0 ? 2 : up[bin - 1] + 1;
  return lo == up[bin] ? std::to_string(lo) : std::to_string(lo) + "-" + std::to_string(up[bin]);
}

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  p.n = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  double s = 0;
  for (double x : v) s += x;
  p.mean = s / static_cast<double>(v.size());
  p.p50 = core::quantileUpper(v, 0.5);
  p.p90 = core::quantileUpper(v, 0.9);
  p.max = v.back();
  return p;
}

bool visibleProjection(const core::CameraModel& model, const core::Vec3& p_inC, core::Vec2* uv) {
  if (!model.project(p_inC, uv)) return false;
  if (!(uv->x() >= 0.0 && uv->y() >= 0.0 && uv->x() <= model.width() - 1.0 &&
        uv->y() <= model.height() - 1.0))
    return false;
  // Far off axis a polynomial lens model folds back (the distorted radius shrinks again), and a
  // point outside the field of view lands inside the image; the inverse then finds the inner
  // radius, not the point's.
  const core::Vec2 xn_true = p_inC.head<2>() / p_inC.z();
  core::Vec2 xn;
  return model.undistort(*uv, &xn) && (xn - xn_true).norm() <= 1e-6 * (1.0 + xn_true.norm());
}

bool depthAt(const cv::Mat& depth, const core::Vec2& uv, double edge_ratio, double* z,
             int edge_radius) {
  if (!std::isfinite(uv.x()) || !std::isfinite(uv.y())) return false;
  const int x0 = static_cast<int>(std::floor(uv.x())), y0 = static_cast<int>(std::floor(uv.y()));
  const int r = std::max(1, edge_radius);
  if (x0 < r || y0 < r || x0 + 1 + r >= depth.cols || y0 + 1 + r >= depth.rows) return false;
  float lo = std::numeric_limits<float>::infinity(), hi = 0.0f;
  for (int y = y0 - r; y <= y0 + 1 + r; ++y)
    for (int x = x0 - r; x <= x0 + 1 + r; ++x) {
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

TrackEvaluator::TrackEvaluator(const core::RigCalibration& rig, const TruthOptions& opt)
    : rig_(rig), opt_(opt) {
  if (const std::string e = opt_.validate(); !e.empty())
    throw std::invalid_argument("TruthOptions." + e);
}

void TrackEvaluator::addFrame(const TrackedFrame& f, const std::array<core::Pose, 2>& T_CtoW,
                              const cv::Mat& depth_left) {
  if (depth_left.type() != CV_32FC1 || depth_left.cols != rig_.cam[0].model.width() ||
      depth_left.rows != rig_.cam[0].model.height())
    throw std::invalid_argument("TrackEvaluator::addFrame: depth_left must be CV_32FC1 of the left "
                                "camera's size");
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
          depthAt(depth_left, feat.uv[0], opt_.depth_edge_ratio, &z, opt_.edge_radius)) {
        lm.valid = true;
        lm.p_inW = T_CtoW[0] * core::Vec3(xn.x() * z, xn.y() * z, z);
      } else {
        ++no_truth_;
      }
      it = landmark_.emplace(feat.id, lm).first;
    } else if (it->second.valid) {
      core::Vec2 uv;
      if (visibleProjection(rig_.cam[0].model, T_WtoC0 * it->second.p_inW, &uv)) {
        const core::Vec2 e = feat.uv[0] - uv;
        temporal_.push_back(e.norm());
        temporal_by_age_[temporalAgeBin(feat.age)].push_back(temporal_.back());
        if (keep_samples_)
          samples_.push_back(
              {feat.id, frames_ - 1, feat.age, 0, feat.uv[0].x(), feat.uv[0].y(), e.x(), e.y()});
      } else {
        ++temporal_out_of_view_;
      }
    }
    if (feat.has_right) {
      ++right_;
      core::Vec2 xn, uv1;
      double z = 0;
      if (rig_.cam[0].model.undistort(feat.uv[0], &xn) &&
          depthAt(depth_left, feat.uv[0], opt_.depth_edge_ratio, &z, opt_.edge_radius)) {
        if (visibleProjection(rig_.cam[1].model, T_C0toC1 * core::Vec3(xn.x() * z, xn.y() * z, z),
                              &uv1)) {
          const core::Vec2 e = feat.uv[1] - uv1;
          stereo_.push_back(e.norm());
          if (keep_samples_)
            samples_.push_back(
                {feat.id, frames_ - 1, feat.age, 1, feat.uv[1].x(), feat.uv[1].y(), e.x(), e.y()});
        } else {
          ++stereo_out_of_view_;
        }
      }
    }
  }
}

TrackQuality TrackEvaluator::summary() const {
  TrackQuality q;
  q.temporal_error = percentiles(temporal_);
  for (std::size_t b = 0; b < kTemporalAgeBinCount; ++b)
    q.temporal_by_age[b] = percentiles(temporal_by_age_[b]);
  q.stereo_error = percentiles(stereo_);
  std::size_t good = 0;
  for (double e : stereo_) good += e <= opt_.stereo_tolerance;
  q.stereo_precision = stereo_.empty() ? 0.0 : static_cast<double>(good) / stereo_.size();
  q.stereo_ratio = features_ ? static_cast<double>(right_) / features_ : 0.0;
  std::vector<double> len;
  len.reserve(length_.size());
  for (const auto& [id, n] : length_) len.push_back(n);
  q.track_length = percentiles(len);
  q.frames = frames_;
  q.tracks = length_.size();
  q.features_per_frame = frames_ ? static_cast<double>(features_) / frames_ : 0.0;
  q.no_truth = no_truth_;
  q.temporal_out_of_view = temporal_out_of_view_;
  q.stereo_out_of_view = stereo_out_of_view_;
  return q;
}

}  // namespace esvio::frontend::truth
