#include "simulator/events/adaptive_sampler.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace esvio::sim {

std::string AdaptiveSamplingOptions::validate() const {
  if (!(max_log_change > 0.0) || !std::isfinite(max_log_change)) return "max_log_change: must be > 0";
  if (!(max_pixel_motion > 0.0) || !std::isfinite(max_pixel_motion))
    return "max_pixel_motion: must be > 0";
  if (!(min_rate_hz > 0.0) || !std::isfinite(min_rate_hz)) return "min_rate_hz: must be > 0";
  if (!(max_rate_hz >= min_rate_hz) || !std::isfinite(max_rate_hz))
    return "max_rate_hz: must be >= min_rate_hz";
  return "";
}

AdaptiveSampler::AdaptiveSampler(const AdaptiveSamplingOptions& options) : opt_(options) {
  const std::string err = opt_.validate();
  if (!err.empty()) throw std::invalid_argument("AdaptiveSamplingOptions." + err);
}

double AdaptiveSampler::nextInterval(double max_abs_dlogI_dt, double max_pixel_speed) const {
  double dt = 1.0 / opt_.min_rate_hz;
  if (max_abs_dlogI_dt > 0.0) dt = std::min(dt, opt_.max_log_change / max_abs_dlogI_dt);
  if (max_pixel_speed > 0.0) dt = std::min(dt, opt_.max_pixel_motion / max_pixel_speed);
  return std::max(dt, 1.0 / opt_.max_rate_hz);
}

double AdaptiveSampler::maxLogRate(const cv::Mat& L0, const cv::Mat& L1, double dt) {
  if (L0.size() != L1.size() || L0.type() != L1.type())
    throw std::invalid_argument("AdaptiveSampler::maxLogRate: images differ in size or type");
  if (!(dt > 0.0)) throw std::invalid_argument("AdaptiveSampler::maxLogRate: dt must be > 0");
  cv::Mat diff;
  cv::absdiff(L0, L1, diff);
  double max_val = 0.0;
  cv::minMaxLoc(diff, nullptr, &max_val);
  return max_val / dt;
}

}  // namespace esvio::sim
