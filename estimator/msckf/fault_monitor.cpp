#include "estimator/msckf/fault_monitor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "estimator/core/so3.h"

namespace esvio::msckf {

std::string FaultOptions::validate() const {
  auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!in(max_featureless_time, 0.0, 3600.0))
    return "max_featureless_time: must be in [0, 3600] s (0 = never)";
  if (!in(max_speed, 1e-3, 1e4)) return "max_speed: must be in [0.001, 1e4] m/s";
  if (!in(max_angular_rate, 1e-3, 1e4)) return "max_angular_rate: must be in [0.001, 1e4] rad/s";
  if (!in(position_slack, 0.0, 1e3)) return "position_slack: must be in [0, 1000] m";
  if (!in(rotation_slack, 0.0, M_PI)) return "rotation_slack: must be in [0, pi] rad";
  return "";
}

void FaultMonitor::start(const ImuState& x) {
  started_ = true;
  t_last_features_ = x.t;
  last_ = x;
}

std::string FaultMonitor::checkFeatures(double t, std::size_t valid_observations) {
  if (!started_) return "";
  const double blind = t - t_last_features_;
  if (valid_observations > 0) t_last_features_ = t;
  if (opt_.max_featureless_time <= 0.0 || !(blind > opt_.max_featureless_time)) return "";
  char msg[160];
  std::snprintf(msg, sizeof msg,
                "no features for %.3f s (bound msckf.faults.max_featureless_time %.3f s)", blind,
                opt_.max_featureless_time);
  return msg;
}

std::string FaultMonitor::checkMotion(const ImuState& x) {
  if (!started_) return "";
  char msg[200];
  const double speed = x.v_IinG.norm();
  if (speed > opt_.max_speed) {
    std::snprintf(msg, sizeof msg, "pose jump: velocity %.4g m/s (bound msckf.faults.max_speed %g)",
                  speed, opt_.max_speed);
    return msg;
  }
  const double dt = std::max(0.0, x.t - last_.t);
  const double dp = (x.p_IinG - last_.p_IinG).norm();
  const double dr = core::logSO3((last_.q_ItoG.conjugate() * x.q_ItoG).toRotationMatrix()).norm();
  const double dp_max = opt_.max_speed * dt + opt_.position_slack;
  const double dr_max = opt_.max_angular_rate * dt + opt_.rotation_slack;
  if (dp > dp_max) {
    std::snprintf(msg, sizeof msg,
                  "pose jump: moved %.3g m in %.3f s (bound msckf.faults.max_speed %g m/s + "
                  "position_slack %g m)",
                  dp, dt, opt_.max_speed, opt_.position_slack);
    return msg;
  }
  if (dr > dr_max) {
    std::snprintf(msg, sizeof msg,
                  "pose jump: turned %.3g rad in %.3f s (bound msckf.faults.max_angular_rate %g "
                  "rad/s + rotation_slack %g rad)",
                  dr, dt, opt_.max_angular_rate, opt_.rotation_slack);
    return msg;
  }
  last_ = x;
  return "";
}

}  // namespace esvio::msckf
